"""DLCC and minimum-time problems against bisections on m_tip and T."""
import numpy as np
import pytest
from planning_helpers import preset, random_designs, small_scenario
from scipy.integrate import simpson

from flexarm.dynamics import rigid
from flexarm.planning import TipInertia, make


def _torque_ok(pb, x, T, mass):
    traj = pb.trajectory(x, T)
    tau = rigid.inverse_dynamics(pb.arm_with(mass), traj.q, traj.dq, traj.ddq)
    return bool(np.all(np.abs(tau) <= pb.scenario.arm.limits.torque))


def _bisect(pred, lo, hi, n=60):
    """Largest value with pred true, pred(lo) true, pred(hi) false."""
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if pred(mid) else (lo, mid)
    return lo


@pytest.mark.parametrize("profile", ["trapezoid", "spline"])
@pytest.mark.parametrize("inertia", [None, TipInertia(constant=0.01, radius=0.1)])
def test_closed_form_rigid_dlcc_matches_bisection_on_mass(profile, inertia):
    sc = preset()
    pb = make(sc, "dlcc", profile, tip_inertia=inertia, min_samples=401)
    X = random_designs(np.random.default_rng(5), 8, lo=0.1, hi=0.9)
    mb = pb.rigid_mass_bounds(X)
    for b, x in enumerate(X):
        m_hi = mb["m_hi"][b]
        if not _torque_ok(pb, x, 2.0, 0.0):
            assert m_hi < 0 or mb["m_lo"][b] > 0
            continue
        ref = _bisect(lambda m, x=x: _torque_ok(pb, x, 2.0, m), 0.0, 100.0)
        assert m_hi == pytest.approx(ref, abs=1e-9)


def test_rigid_dlcc_at_the_optimum_has_torque_margin_zero(table3):
    pb = make(table3, "dlcc", "trapezoid")
    c = pb.candidate(np.array([0.25, 0.75, 0.25, 0.75]))
    tq = {m.name: m for m in c.margins}["torque"]
    assert c.feasible and abs(tq.value) < 1e-12
    assert tq.joint == c.info["binding_joint"]
    assert tq.time == pytest.approx(c.info["binding_time"])


def test_static_holding_bound(table3):
    """m* can never exceed the static holding limit at the start (rest, q_ddot = 0)."""
    pb = make(table3, "dlcc", "trapezoid")
    Q0 = rigid.gravity(table3.arm, pb.q0)
    Q1 = rigid.gravity(table3.arm, pb.q0, payload_mass=1.0) - Q0
    static = np.min((np.array(table3.arm.limits.torque) - Q0) / Q1)
    assert static == pytest.approx((230 - 97.85475) / 15.696, rel=1e-6)
    X = random_designs(np.random.default_rng(0), 200, lo=0.05, hi=0.95)
    assert np.all(pb.rigid_mass_bounds(X)["m_hi"] <= static + 1e-9)


def test_searched_dlcc_equals_closed_form_on_rigid(table3):
    pb = make(table3, "dlcc", "trapezoid", min_samples=401)
    pb.closed_form = False
    for x in random_designs(np.random.default_rng(2), 3, lo=0.15, hi=0.85):
        ref = pb.rigid_mass_bounds(x)["m_hi"][0]
        m, info = pb.flexible_mass(x)
        assert m == pytest.approx(ref, abs=2e-4)
        assert m <= ref + 1e-12 or pb.phi(x, 2.0, m) >= 0


def test_searched_min_time_equals_bands_on_rigid(table3):
    pb = make(table3, "min-time", "trapezoid", payload=1.5, min_samples=401)
    X = random_designs(np.random.default_rng(4), 4, lo=0.15, hi=0.85)
    tb = pb.bands(X)
    pb.closed_form = False
    for b, x in enumerate(X):
        T, info = pb.flexible_time(x)
        assert T == pytest.approx(tb.T_min[b], abs=2e-5)
    F, G = pb.evaluate(X[:2])
    pb.closed_form = True
    F2, G2 = pb.evaluate(X[:2])
    assert np.allclose(F, F2, atol=2e-5)


def test_flexible_dlcc_root_matches_bisection():
    sc = small_scenario()
    pb = make(sc, "dlcc", "trapezoid", min_samples=401,
              problem_options={"mass_tol": 1e-3})
    x = np.array([0.3, 0.7, 0.3, 0.7])
    m, info = pb.flexible_mass(x)
    assert np.isfinite(m) and pb.phi(x, 2.0, m) >= 0
    lo, hi = info["bracket"]
    ref = _bisect(lambda mm: pb.phi(x, 2.0, mm) >= 0, lo, hi, n=14)
    assert m == pytest.approx(ref, abs=2 * (hi - lo) / 2**14 + 2e-3)
    # flexibility lowers the capacity below the rigid closed form here
    assert m < pb.rigid_mass_bounds(x)["m_hi"][0] + 1e-6


def test_flexible_min_time_is_feasible_and_minimal():
    sc = small_scenario()
    pb = make(sc, "min-time", "trapezoid", payload=1.5, min_samples=401,
              problem_options={"time_tol": 1e-3})
    x = np.array([0.3, 0.7, 0.3, 0.7])
    T, info = pb.flexible_time(x)
    assert np.isfinite(T)
    assert pb.phi(x, T, 1.5) >= 0
    Tk = max(pb.bands(x).T_v[0], pb.bands(x).T_A[0])
    if T > Tk + 2e-3:
        assert pb.phi(x, T - 2e-3, 1.5) < 0


def test_min_effort_peak_and_integral(table3):
    x = np.array([[0.25, 0.75, 0.25, 0.75]])
    pk = make(table3, "min-effort", "trapezoid", payload=1.5)
    F, G = pk.evaluate(x)
    # reference: the rigid inverse dynamics of the same motion on a 4x finer grid
    from flexarm.models import Trajectory
    from flexarm.planning.problems import joint_endpoints
    from flexarm.profiles import Trapezoid

    q0, q1 = joint_endpoints(table3)
    fine = Trajectory.from_profile(Trapezoid(2), x[0], q0, q1, 2.0, 8001)
    tau = rigid.inverse_dynamics(table3.arm.with_payload(1.5), fine.q, fine.dq, fine.ddq)
    assert F[0] == pytest.approx(np.abs(tau / 230).max(), rel=1e-5)  # peak |tau_i|/tau_max
    it = make(table3, "min-effort", "trapezoid", payload=1.5, effort="integral")
    # independent quadrature: Simpson's rule on the finer grid (the problem uses the
    # trapezoidal rule on 2001 samples; the two differ by O(h^2) ~ 1e-7 relative here)
    ref = simpson(((tau / 230) ** 2).sum(1), x=fine.t) / 2.0
    assert it.evaluate(x)[0][0] == pytest.approx(ref, rel=1e-6)


def test_problems_pickle(table3):
    import pickle
    pb = make(table3, "dlcc", "spline")
    _ = pb.model
    pb2 = pickle.loads(pickle.dumps(pb))
    X = random_designs(np.random.default_rng(1), 3)
    assert np.array_equal(pb.evaluate(X)[0], pb2.evaluate(X)[0])


def test_min_time_rejects_at_once_an_arm_that_cannot_hold_the_goal():
    """With the printed G = 1.6e6 the small arm sags more than epsilon at the goal at rest
    (tests/test_preset_shear_modulus.py): every design is infeasible, decided without a
    search over T."""
    from flexarm.arm import ModelOptions
    from flexarm.config import load_preset

    sc = load_preset("paper-table3", [("links.shear_modulus", 1.6e6)])
    sc = type(sc)(arm=sc.arm, task=sc.task, model=ModelOptions(kind="small"))
    pb = make(sc, "min-time", "trapezoid", payload=1.5)
    T, info = pb.flexible_time(np.array([0.3, 0.7, 0.3, 0.7]))
    assert np.isnan(T)
    assert info["static_goal_error"] > sc.task.tolerance
    assert info["n_sim"] <= 1


@pytest.mark.parametrize("profile", ["trapezoid", "spline"])
@pytest.mark.parametrize("settle", [0.0, 0.3])
def test_phi_is_the_worse_of_the_torque_and_end_point_margins(profile, settle):
    """phi (torque and end point only) equals the same two of all the response's margins."""
    from dataclasses import replace

    sc = small_scenario()
    sc = replace(sc, task=replace(sc.task, settle_time=settle))
    pb = make(sc, "dlcc", profile, min_samples=201)
    X = random_designs(np.random.default_rng(11), 3, lo=0.1, hi=0.9)
    for x in pb.repair(X):
        for T, m in ((2.0, 0.0), (2.0, 3.0), (1.2, 6.0)):
            resp = pb.simulate(x, T, m)
            bm = pb.response_margins(x, resp, T, m)
            ref = min(bm.value["torque"][0], bm.value["endpoint"][0])
            assert pb.phi(x, T, m) == ref
            assert pb.phi_of(resp, T, m) == ref
