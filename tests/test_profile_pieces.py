"""PiecewisePoly view of every profile family, exact extrema and the adapted grid."""
import numpy as np
import pytest

from flexarm.profiles import (
    PROFILES,
    PiecewisePoly,
    Quintic,
    Spline,
    Trapezoid,
    adapted_grid,
    get_profile,
    real_roots_in,
)

Q0 = np.array([-1.4455, 1.6961])
Q1 = np.array([-0.4235, 1.4455])


def families():
    return [Trapezoid(2), Spline(2), Spline(2, parameterization="via"), Quintic(2)]


def designs(rng, prof, n=20):
    if prof.n_params == 0:
        return np.zeros((n, 0))
    x = prof.repair(rng.uniform(0.0, 1.0, (n, prof.n_params)))
    # corner cases: tiny blends, za = zb
    x[0] = [3e-4, 1 - 3e-4] * prof.n_joints
    x[1] = [0.4, 0.4, 0.6, 0.6]
    x[2] = [3e-4, 3e-4, 1 - 3e-4, 1 - 3e-4]
    return x


@pytest.mark.parametrize("prof", families(), ids=repr)
def test_pieces_match_evaluate(prof, rng):
    x = designs(rng, prof)
    pp = prof.pieces(x, Q0, Q1)
    z = np.concatenate([np.broadcast_to(np.linspace(0, 1, 3001), (len(x), 3001)),
                        np.broadcast_to(rng.uniform(0, 1, 500), (len(x), 500)),
                        adapted_grid(pp, 16)], axis=1)     # every piece sampled
    ref = prof.evaluate(x, z, Q0, Q1)
    got = pp.evaluate(z)
    for a, b in zip(got, ref, strict=True):
        scale = np.max(np.abs(b), axis=1, keepdims=True) + 1.0   # relative to the peak
        assert np.max(np.abs(a - b) / scale) < 1e-12


def test_quintic_pieces_closed_form():
    z = np.linspace(0, 1, 101)
    q, dq, ddq = Quintic(2).pieces(np.zeros((3, 0)), Q0, Q1).evaluate(z)
    D = Q1 - Q0
    zz = z[:, None]
    np.testing.assert_allclose(q[1], Q0 + D * (10 * zz**3 - 15 * zz**4 + 6 * zz**5), atol=1e-14)
    np.testing.assert_allclose(ddq[2], D * (60 * zz - 180 * zz**2 + 120 * zz**3), atol=1e-12)


def test_piecewise_poly_shapes_and_derivative():
    pp = Trapezoid(2).pieces(np.array([[0.2, 0.7, 0.3, 0.3]]), Q0, Q1)
    assert pp.breaks.shape == (1, 2, 4) and pp.coef.shape == (1, 2, 3, 5)
    assert Spline(2).pieces(np.array([0.2, 0.7, 0.3, 0.5]), Q0, Q1).coef.shape == (1, 2, 3, 4)
    assert Quintic(2).pieces(None, Q0, Q1).coef.shape == (1, 2, 1, 6)
    d = pp.derivative()
    z = np.linspace(0, 1, 101)
    np.testing.assert_allclose(d.value(z), pp.evaluate(z)[1], atol=1e-12)
    with pytest.raises(ValueError):
        PiecewisePoly(np.array([[[0.0, 0.7, 0.5, 1.0]]]), np.zeros((1, 1, 3, 2)))


def test_adapted_grid_rule():
    pp = Trapezoid(2).pieces(np.array([[0.2, 0.7, 0.2, 0.2]]), Q0, Q1)
    z = adapted_grid(pp, 4)
    K = np.sort(np.array([0, 0.2, 0.7, 1, 0, 0.2, 0.2, 1.0]))
    ref = [K[i] + (K[i + 1] - K[i]) * k / 4 for i in range(len(K) - 1) for k in range(4)] + [1.0]
    assert z.shape == (1, (2 * 4 - 1) * 4 + 1)
    np.testing.assert_array_equal(z[0], np.array(ref))
    assert np.all(np.diff(z) >= 0)


def test_real_roots_against_numpy(rng):
    coef = rng.normal(size=(200, 5))
    coef[:20, 4] = 0.0           # degenerate leading terms
    coef[20:30, 3:] = 0.0
    w = rng.uniform(0.1, 3.0, 200)
    got = real_roots_in(coef, w)
    for i in range(200):
        r = np.roots(coef[i, ::-1][np.argmax(coef[i, ::-1] != 0):])
        r = np.sort(r[(np.abs(r.imag) < 1e-9) & (r.real > 0) & (r.real < w[i])].real)
        g = np.sort(got[i][np.isfinite(got[i])])
        np.testing.assert_allclose(g, r, rtol=1e-9, atol=1e-12)


def _brute(pp, n=1_000_001):
    """max |q|, |q'|, |q''| on 1e6 uniform samples, shape (B, m) each (one design at a time)."""
    z = np.linspace(0.0, 1.0, n)
    out = []
    for b in range(pp.breaks.shape[0]):
        one = PiecewisePoly(pp.breaks[b:b + 1], pp.coef[b:b + 1])
        out.append([np.abs(a[0]).max(axis=0) for a in one.evaluate(z)])
    return [np.array(k) for k in zip(*out, strict=True)]


def test_trapezoid_peaks_closed_form_and_brute_force(rng):
    prof = Trapezoid(2)
    x = designs(rng, prof, 6)
    pp = prof.pieces(x, Q0, Q1)
    D = np.abs(Q1 - Q0)
    za, zb = x[:, 0::2], x[:, 1::2]
    c = 1 / (1 + zb - za)
    v, zv = pp.derivative().peak_abs()
    a, za_ = pp.derivative().derivative().peak_abs()
    np.testing.assert_allclose(v, 2 * c * D, rtol=1e-12)
    np.testing.assert_allclose(a, 3 * c * D / np.minimum(za, 1 - zb), rtol=1e-11)
    bq, bv, ba = _brute(pp)
    assert np.all(v >= bv * (1 - 1e-12)) and np.all(v <= bv * (1 + 1e-6))
    # the brute force misses a narrow blend's peak by at most its sampling error
    assert np.all(a >= ba * (1 - 1e-12)) and np.all(a <= ba * (1 + 1e-2))
    lo, hi, _, _ = pp.extrema()
    np.testing.assert_allclose(lo.min(-1), np.broadcast_to(np.minimum(Q0, Q1), (6, 2)),
                               atol=1e-12)
    np.testing.assert_allclose(hi.max(-1), np.broadcast_to(np.maximum(Q0, Q1), (6, 2)),
                               atol=1e-12)


@pytest.mark.parametrize("prof", [Spline(2), Spline(2, parameterization="via"), Quintic(2)],
                         ids=repr)
def test_generic_extrema_against_brute_force(prof, rng):
    x = designs(rng, prof, 6)[3:]
    pp = prof.pieces(x, Q0, Q1)
    bq, bv, ba = _brute(pp)
    lo, hi, zlo, zhi = pp.extrema()
    ex_q = np.maximum(np.abs(lo), np.abs(hi)).max(-1)
    for got, ref in ((ex_q, bq), (pp.derivative().peak_abs()[0], bv),
                     (pp.derivative().derivative().peak_abs()[0], ba)):
        assert np.all(got >= ref * (1 - 1e-12))
        # a peak between two brute-force samples (h = 1e-6) is missed by <= h max|q'''|
        np.testing.assert_allclose(got, ref, rtol=2e-5)
    # the reported location reproduces the value
    v, zz = pp.derivative().peak_abs()
    vq = np.abs(pp.derivative().value(zz.reshape(-1)[None, :].repeat(len(x), 0)))
    # (B, B*m, m) -> pick diagonal entries
    B, m = v.shape
    picked = vq[np.arange(B)[:, None], np.arange(B)[:, None] * m + np.arange(m), np.arange(m)]
    np.testing.assert_allclose(picked, v, rtol=1e-9)


def test_registry_and_design_vector_ownership():
    assert set(PROFILES) >= {"trapezoid", "spline", "quintic"}
    t = get_profile("trapezoid", 2)
    np.testing.assert_array_equal(t.repair(np.array([[0.7, 0.2, 0.5, 0.6]])),
                                  [[0.2, 0.7, 0.5, 0.6]])
    om = t.order_margin(np.array([[0.2, 0.7, 0.5, 0.6]]))["order"]
    assert om[0][0] == pytest.approx(0.1) and om[2][0] == 1
    assert np.isposinf(Quintic(2).order_margin(np.zeros((3, 0)))["order"][0]).all()
