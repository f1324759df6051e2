import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from flexarm.errors import ConfigError
from flexarm.profiles import Quintic, Spline, Trapezoid, get_profile

Q0 = np.array([-1.4455, 1.6961])
Q1 = np.array([-0.4240, 1.4455])


def families():
    return [Trapezoid(2), Spline(2), Spline(2, parameterization="via"), Quintic(2)]


def design(rng, prof, n=8):
    if prof.n_params == 0:
        return np.zeros((n, 0))
    return prof.repair(rng.uniform(0.05, 0.95, (n, prof.n_params)))


@pytest.mark.parametrize("prof", families(), ids=lambda p: repr(p))
def test_boundary_values_and_rest(prof, rng):
    x = design(rng, prof)
    q, dq, ddq = prof.evaluate(x, np.array([0.0, 1.0]), Q0, Q1)
    np.testing.assert_allclose(q[:, 0], np.broadcast_to(Q0, q[:, 0].shape), atol=1e-14)
    np.testing.assert_allclose(q[:, 1], np.broadcast_to(Q1, q[:, 1].shape), atol=1e-14)
    np.testing.assert_allclose(dq, 0.0, atol=1e-12)


@pytest.mark.parametrize("prof", families(), ids=lambda p: repr(p))
def test_derivatives_against_finite_differences(prof, rng):
    x = design(rng, prof, 5)
    z = np.linspace(0.003, 0.997, 400)
    h = 1e-6
    q, dq, ddq = prof.evaluate(x, z, Q0, Q1)
    qp, dqp, _ = prof.evaluate(x, z + h, Q0, Q1)
    qm, dqm, _ = prof.evaluate(x, z - h, Q0, Q1)
    # skip the few samples within h of a blend point / knot
    ok = np.abs((qp - 2 * q + qm) / h**2 - ddq) < 1e-2 * (1 + np.abs(ddq))
    assert ok.mean() > 0.97
    np.testing.assert_allclose(((qp - qm) / (2 * h))[ok], dq[ok], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(((dqp - dqm) / (2 * h))[ok], ddq[ok], rtol=1e-5, atol=1e-4)


def test_trapezoid_continuity_at_blends(rng):
    prof = Trapezoid(2)
    x = np.array([[0.2, 0.7, 0.35, 0.5]])
    for j, zeta in ((0, 0.2), (0, 0.7), (1, 0.35), (1, 0.5)):
        e = 1e-9
        a = prof.evaluate(x, np.array([zeta - e]), Q0, Q1)
        b = prof.evaluate(x, np.array([zeta + e]), Q0, Q1)
        for k in range(3):
            assert abs(a[k][0, 0, j] - b[k][0, 0, j]) < 1e-6


def test_trapezoid_matches_eq_4_1_formula():
    """Direct transcription of eq. (4.1) at a few points."""
    za, zb, d = 0.3, 0.6, 2.0
    c = 1 / (1 + zb - za)

    def ref(z):
        if z < za:
            return d * c * (2 * z**3 / za**2 - z**4 / za**3)
        if z < zb:
            return d * c * (2 * z - za)
        return d * (1 - c * (2 * (1 - z) ** 3 / (1 - zb) ** 2 - (1 - z) ** 4 / (1 - zb) ** 3))

    z = np.array([0.1, 0.29, 0.45, 0.61, 0.9])
    q, _, _ = Trapezoid(1).evaluate(np.array([[za, zb]]), z, [0.0], [d])
    np.testing.assert_allclose(q[0, :, 0], [ref(v) for v in z], rtol=1e-14)


def test_trapezoid_cruise_velocity_and_zero_end_acceleration():
    prof = Trapezoid(1)
    q, dq, ddq = prof.evaluate(np.array([[0.25, 0.75]]), np.array([0, 0.5, 1]), [0.0], [1.0])
    assert dq[0, 1, 0] == pytest.approx(2 / 1.5)
    np.testing.assert_allclose(ddq[0, [0, 2], 0], 0.0, atol=1e-12)


@pytest.mark.parametrize("param", ["blend", "via"])
def test_spline_matches_scipy_clamped_cubic(param, rng):
    prof = Spline(2, parameterization=param)
    x = design(rng, prof, 6)
    z = np.linspace(0, 1, 301)
    q, dq, ddq = prof.evaluate(x, z, Q0, Q1)
    t, y = prof.knots(x, Q0, Q1)
    for b in range(x.shape[0]):
        for j in range(2):
            cs = CubicSpline(t[b, j], y[b, j], bc_type="clamped")
            np.testing.assert_allclose(q[b, :, j], cs(z), atol=1e-12)
            np.testing.assert_allclose(dq[b, :, j], cs(z, 1), atol=1e-10)
            np.testing.assert_allclose(ddq[b, :, j], cs(z, 2), atol=1e-8)


def test_spline_blend_passes_through_trapezoid_corners():
    x = np.array([[0.2, 0.7, 0.3, 0.6]])
    sp = Spline(2)
    tr = Trapezoid(2)
    for j, (za, zb) in enumerate(((0.2, 0.7), (0.3, 0.6))):
        zs = np.array([za, zb])
        a = sp.evaluate(x, zs, Q0, Q1)[0][0, :, j]
        b = tr.evaluate(x, zs, Q0, Q1)[0][0, :, j]
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_spline_with_equal_knots_is_defined():
    q, dq, ddq = Spline(1).evaluate(np.array([[0.5, 0.5]]), np.linspace(0, 1, 11), [0.0], [1.0])
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(ddq))


def test_invalid_design_raises():
    with pytest.raises(ConfigError, match="za <= zb"):
        Trapezoid(2).evaluate(np.array([[0.8, 0.2, 0.2, 0.5]]), np.array([0.5]), Q0, Q1)
    with pytest.raises(ConfigError, match="needs 4 values"):
        Trapezoid(2).validate([0.2, 0.5])
    with pytest.raises(ConfigError):
        get_profile("bezier", 2)


def test_repair_sorts_pairs():
    x = Trapezoid(2).repair(np.array([[0.8, 0.2, 0.3, 0.6]]))
    np.testing.assert_array_equal(x, [[0.2, 0.8, 0.3, 0.6]])


def test_batch_equals_single(rng):
    prof = Trapezoid(2)
    x = design(rng, prof, 4)
    z = np.linspace(0, 1, 50)
    qb = prof.evaluate(x, z, Q0, Q1)[2]
    for b in range(4):
        np.testing.assert_array_equal(qb[b], prof.evaluate(x[b], z, Q0, Q1)[2][0])
