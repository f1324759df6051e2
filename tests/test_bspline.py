"""The ``bspline`` profile family (issue 11, part 2) and its exact-gradient rigid planning."""

import json

import numpy as np
import pytest
import scipy.interpolate as si

from flexarm.cli import main
from flexarm.config import load_preset, parse_override
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError
from flexarm.optim import minimize
from flexarm.planning import evaluate_candidate, make, plan
from flexarm.planning.smooth import epigraph_nlp
from flexarm.profiles import BSpline, Quintic, get_profile

Q0 = np.array([0.3, -1.0])
Q1 = np.array([1.2, 0.5])


def scipy_motion(prof, x, zeta, q0=Q0, q1=Q1):
    """q, q', q'' (N, m) of one design vector by scipy.interpolate.BSpline."""
    P = prof.control_points_of(x, q0, q1)[0]                    # (m, n)
    t = prof.knots()
    out = []
    for d in range(3):
        out.append(np.stack([si.BSpline(t, P[j], 5)(zeta, d) for j in range(P.shape[0])], -1))
    return out


@pytest.mark.parametrize("smooth", [False, True])
@pytest.mark.parametrize("K", [2, 5, 8, 13])
def test_pieces_match_scipy_and_end_conditions(K, smooth):
    prof = get_profile("bspline", 2, control_points=K, smooth_ends=smooth)
    assert prof.n_control == K + (6 if smooth else 4)
    rng = np.random.default_rng(K)
    X = rng.uniform(-0.5, 1.5, (3, prof.n_params))
    z = np.concatenate([np.linspace(0, 1, 777), prof.knots()])
    q, dq, ddq = prof.evaluate(X, z, Q0, Q1)
    pp = prof.pieces(X, Q0, Q1)
    assert pp.shape == (3, 2, prof.n_control - 5, 5)
    for b in range(3):
        ref = scipy_motion(prof, X[b], z)
        for mine, theirs in zip((q, dq, ddq), ref, strict=True):
            scale = 1 + np.abs(theirs).max()
            np.testing.assert_allclose(mine[b], theirs, rtol=0, atol=1e-10 * scale)
    q, dq, ddq = prof.evaluate(X, np.array([0.0, 1.0]), Q0, Q1)
    np.testing.assert_array_equal(q[:, 0], np.broadcast_to(Q0, (3, 2)))   # exact
    np.testing.assert_allclose(q[:, 1], np.broadcast_to(Q1, (3, 2)), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(dq[:, 0], 0.0)
    np.testing.assert_allclose(dq[:, 1], 0.0, atol=1e-12 * (1 + np.abs(ddq).max()))
    if smooth:
        np.testing.assert_array_equal(ddq[:, 0], 0.0)
        np.testing.assert_allclose(ddq[:, 1], 0.0, atol=1e-11 * (1 + np.abs(ddq).max()))
    else:
        assert np.all(np.abs(ddq[:, 0]) > 0)     # free end accelerations


def test_exact_extrema_of_the_pieces_match_brute_force():
    """Peak |q'|, |q''| from the pieces' roots vs scipy's BSpline on 400001 samples."""
    prof = BSpline(2, control_points=7)
    X = np.random.default_rng(3).uniform(-0.5, 1.5, (4, prof.n_params))
    pp = prof.pieces(X, Q0, Q1)
    z = np.linspace(0, 1, 400001)
    for b in range(4):
        _, dq, ddq = scipy_motion(prof, X[b], z)
        for got, ref in ((pp.derivative().peak_abs()[0][b], np.abs(dq).max(0)),
                         (pp.derivative().derivative().peak_abs()[0][b], np.abs(ddq).max(0))):
            assert np.all(got >= ref * (1 - 1e-12))
            np.testing.assert_allclose(got, ref, rtol=1e-8)


def test_design_vector_bounds_repair_validate_and_names():
    prof = BSpline(2, control_points=3)
    assert prof.n_params == 6
    assert prof.param_names == ["d1_1", "d1_2", "d1_3", "d2_1", "d2_2", "d2_3"]
    lo, hi = prof.bounds()                          # no task: +-pi offsets
    np.testing.assert_array_equal(lo, -np.pi)
    np.testing.assert_array_equal(hi, np.pi)
    X = np.array([[-4.0, 0.3, 9.0, 0.1, 0.2, 3.2]])
    np.testing.assert_array_equal(prof.repair(X), [[-np.pi, 0.3, np.pi, 0.1, 0.2, np.pi]])
    assert np.isposinf(prof.order_margin(X)["order"][0][0])
    with pytest.raises(ConfigError, match="needs 6 values"):
        prof.validate(np.zeros(5))
    with pytest.raises(ConfigError, match="finite"):
        prof.validate([0, 0, np.nan, 0, 0, 0])
    # joint-major layout: the first K values move joint 1 only
    x = np.full(6, 0.5)
    x2 = x.copy()
    x2[1] = 0.9
    z = np.linspace(0, 1, 50)
    a, b = prof.evaluate(x, z, Q0, Q1)[0], prof.evaluate(x2, z, Q0, Q1)[0]
    assert np.abs(a[0, :, 0] - b[0, :, 0]).max() > 1e-3
    np.testing.assert_array_equal(a[0, :, 1], b[0, :, 1])


def test_zero_offsets_are_the_quintic_and_offsets_are_radians():
    """d = 0 is the quintic q0 + (q1 - q0) s(z); d moves each joint by radians, the same
    whatever its travel (a joint with q1 = q0 moves: the offsets are not fractions)."""
    z = np.linspace(0, 1, 201)
    for smooth in (False, True):
        prof = BSpline(2, control_points=6, smooth_ends=smooth)
        got = prof.evaluate(np.zeros(prof.n_params), z, Q0, Q1)
        want = Quintic(2).evaluate(None, z, Q0, Q1)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_allclose(g, w, rtol=0, atol=1e-12 * (1 + np.abs(w).max()))
        x = np.random.default_rng(2).uniform(-1, 1, prof.n_params)
        # the same offsets on two tasks: the motions differ by the quintics only
        q_a = prof.evaluate(x, z, Q0, Q1)[0][0]
        q_b = prof.evaluate(x, z, Q0, Q0)[0][0]        # no travel on either joint
        s = Quintic(2).evaluate(None, z, np.zeros(2), Q1 - Q0)[0][0]
        np.testing.assert_allclose(q_a - q_b, s, rtol=0, atol=1e-12)
        assert np.abs(q_b - Q0).max() > 0.1                 # zero travel, it moves
        # independent reference: scipy's BSpline of the control points
        for mine, theirs in zip(prof.evaluate(x, z, Q0, Q0), scipy_motion(prof, x, z, Q0, Q0),
                                strict=True):
            np.testing.assert_allclose(mine[0], theirs, rtol=0, atol=1e-10)


def test_box_from_the_task_position_limits_and_singularity_band(table3):
    """Bound to a task, the box keeps every control point in the joint range (given) or the
    singularity band (inner joints), else +-pi about the quintic's control point."""
    pb = make(table3, "dlcc", "bspline", control_points=5)
    prof = pb.profile
    assert prof.task is not None and np.allclose(prof.task.q0, pb.q0)
    lo, hi = prof.bounds()
    base = prof.control_points_of(np.zeros(prof.n_params), pb.q0, pb.q1)[0][:, 2:7]   # (m, K)
    np.testing.assert_allclose(lo[:5], -np.pi)                  # joint 1: no limit
    np.testing.assert_allclose(hi[:5], np.pi)
    s = table3.task.singularity_margin
    k = np.floor(pb.q0[1] / np.pi)
    np.testing.assert_allclose(lo[5:] + base[1], k * np.pi + s, atol=1e-12)
    np.testing.assert_allclose(hi[5:] + base[1], (k + 1) * np.pi - s, atol=1e-12)
    lim = ((-2.0, 0.5), (0.2, 2.9))
    sc = load_preset("paper-table3", [parse_override(f"limits.position={list(map(list, lim))}")])
    pb = make(sc, "dlcc", "bspline", control_points=5)
    lo, hi = pb.profile.bounds()
    P_lo = pb.profile.control_points_of(lo, pb.q0, pb.q1)[0][:, 2:7]
    P_hi = pb.profile.control_points_of(hi, pb.q0, pb.q1)[0][:, 2:7]
    np.testing.assert_allclose(P_lo[0], -2.0, atol=1e-12)
    np.testing.assert_allclose(P_hi[0], 0.5, atol=1e-12)
    band_lo = max(0.2, k * np.pi + s)
    band_hi = min(2.9, (k + 1) * np.pi - s)
    np.testing.assert_allclose(P_lo[1], band_lo, atol=1e-12)
    np.testing.assert_allclose(P_hi[1], band_hi, atol=1e-12)
    # every motion of the box stays in the range (convex hull), brute force
    rng = np.random.default_rng(0)
    X = lo + rng.random((200, lo.size)) * (hi - lo)
    X[:100] = np.where(rng.random((100, lo.size)) < 0.5, lo, hi)     # corners
    q = pb.profile.evaluate(X, np.linspace(0, 1, 301), pb.q0, pb.q1)[0]
    assert q[..., 0].min() >= -2.0 - 1e-12 and q[..., 0].max() <= 0.5 + 1e-12
    assert q[..., 1].min() >= band_lo - 1e-12 and q[..., 1].max() <= band_hi + 1e-12


@pytest.mark.parametrize("bad", [1, 0, 201, 2.5, True, "8"])
def test_bad_control_points_are_config_errors(bad):
    with pytest.raises(ConfigError, match="--control-points"):
        get_profile("bspline", 2, control_points=bad)
    with pytest.raises(ConfigError, match="profile bspline options"):
        get_profile("bspline", 2, knots=3)


def test_fit_reproduces_the_quintic_exactly():
    """Every quintic polynomial with zero end slopes is in the spline space (p = 5)."""
    prof = BSpline(2, control_points=6)
    z = np.linspace(0, 1, 301)
    ref = Quintic(2).evaluate(None, z, Q0, Q1)
    x = prof.fit(z, ref[0][0], Q0, Q1)
    zz = np.linspace(0, 1, 1001)
    got = prof.evaluate(x, zz, Q0, Q1)
    want = Quintic(2).evaluate(None, zz, Q0, Q1)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-10 * (1 + np.abs(w).max()))


@pytest.mark.parametrize("K", [4, 5])
def test_refine_is_knot_insertion(K):
    """K -> 2K - 1 by refine() equals FITPACK's knot insertion (scipy.interpolate.insert)."""
    prof = BSpline(2, control_points=K)
    rng = np.random.default_rng(7)
    x = rng.uniform(-0.5, 1.5, prof.n_params)
    fine, xf = prof.refine(x)
    assert fine.control_points == 2 * K - 1
    P = prof.control_points_of(x, Q0, Q1)[0]
    br = np.linspace(0, 1, prof.n_control - 5 + 1)
    Pf = fine.control_points_of(xf, Q0, Q1)[0]
    for j in range(2):
        tck = (prof.knots(), np.concatenate([P[j], np.zeros(6)]), 5)
        for mid in 0.5 * (br[:-1] + br[1:]):
            tck = si.insert(mid, tck)
        np.testing.assert_allclose(tck[0], fine.knots(), atol=1e-15)
        np.testing.assert_allclose(tck[1][:fine.n_control], Pf[j], atol=1e-10)


# -- planning ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def table3():
    return load_preset("paper-table3")


def test_exact_gradient_nlp_jacobian_matches_central_differences(table3):
    for objective, kw in (("dlcc", {"duration": 2.0}), ("min-time", {"payload": 1.5})):
        pb = make(table3, objective, "bspline", control_points=5, **kw)
        nlp = epigraph_nlp(pb)
        y = nlp.lift(np.random.default_rng(1).uniform(0, 1, pb.n_var))
        y[-1] = 2.0 if objective == "dlcc" else 1.5
        c, J = nlp.constraints(y)
        h = 1e-6
        Jfd = np.empty_like(J)
        for i in range(nlp.n):
            e = np.zeros(nlp.n)
            e[i] = h
            Jfd[:, i] = (nlp.constraints(y + e)[0] - nlp.constraints(y - e)[0]) / (2 * h)
        np.testing.assert_allclose(J, Jfd, rtol=0, atol=1e-6 * np.abs(J).max())
    # at v = m*(x) of the closed form (whose grid contains the NLP's) no NLP torque
    # constraint is violated and the tightest is active
    pb = make(table3, "dlcc", "bspline", control_points=5)
    nlp = epigraph_nlp(pb)
    z = np.linspace(0, 1, 201)
    x = pb.profile.fit(z, Quintic(2).evaluate(None, z, pb.q0, pb.q1)[0][0], pb.q0, pb.q1)
    y = nlp.lift(x)
    assert y[-1] > 1 and y[-1] == pytest.approx(pb.solve(x)[0], rel=1e-15)
    c, _ = nlp.constraints(y)
    assert -1e-12 <= c.min() <= 1e-3
    assert epigraph_nlp(make(table3, "dlcc", "trapezoid")) is None       # not affine
    sm = load_preset("paper-table3", [parse_override('model.kind="small"')])
    assert epigraph_nlp(make(sm, "dlcc", "bspline")) is None             # not rigid


@pytest.mark.parametrize("name", ["hs", "ihs", "ghs", "de", "slsqp", "random"])
def test_plan_rigid_every_optimizer(table3, name):
    budget = {"de": 90, "slsqp": 60}.get(name, 40)
    r = plan(table3, "dlcc", "bspline", optimizer=name, budget=budget, seed=1,
             control_points=3, duration=2.0)
    assert r.feasible and r.value > 0 and r.nfev <= budget
    assert r.param_names[0] == "d1_1" and r.profile_options == {"control_points": 3}
    again = evaluate_candidate(table3, "dlcc", "bspline", r.x, duration=2.0, control_points=3)
    assert again.feasible and again.value == pytest.approx(r.value, rel=1e-12)


def test_exact_slsqp_optimum_rechecked_independently(table3):
    """DLCC K = 5 by exact-gradient SLSQP; re-check with scipy's BSpline on 20001 samples."""
    r = plan(table3, "dlcc", "bspline", optimizer="slsqp", budget=400, seed=0,
             control_points=5, duration=2.0, optimizer_settings={"exact_starts": 2})
    assert r.feasible and r.value > 6.8258           # beats the trapezoid's verified optimum
    pb = make(table3, "dlcc", "bspline", control_points=5)
    z = np.linspace(0, 1, 20001)
    q, dq, ddq = scipy_motion(pb.profile, r.x, z, pb.q0, pb.q1)
    for mass, ok in ((r.value, True), (1.01 * r.value, False)):
        tau = rigid.inverse_dynamics(table3.arm, q, dq / 2.0, ddq / 4.0, payload_mass=mass)
        hold = rigid.gravity(table3.arm, np.stack([pb.q0, pb.q1]), payload_mass=mass)
        peak = max(np.abs(tau).max(0)[j] / 230.0 for j in range(2))
        peak = max(peak, np.abs(hold).max() / 230.0)
        assert (peak <= 1 + 1e-6) == ok


def test_refined_optimum_keeps_its_value_on_the_finer_problem(table3):
    """K = 4 -> 7 (S = 3 -> 6) is exact knot insertion: the K = 4 optimum, refined, has the
    same m* on the K = 7 problem whose adapted grid has half the samples per piece (the
    same sample times: 128 per piece of 1/3, 64 per piece of 1/6)."""
    r = plan(table3, "dlcc", "bspline", optimizer="slsqp", budget=400, seed=0,
             control_points=4, starts="quintic", optimizer_settings={"exact_starts": 1})
    assert r.feasible
    fine, x7 = BSpline(2, control_points=4).refine(r.x)
    assert fine.control_points == 7
    p7 = make(table3, "dlcc", "bspline", control_points=7, problem_options={"per_piece": 64})
    assert p7.candidate(x7[0]).value == pytest.approx(r.value, rel=1e-12)


def test_small_model_plan_tiny_budget():
    sc = load_preset("paper-table3", [parse_override(s) for s in (
        'model.kind="small"', "links.shear_modulus=1.6e10", "links.elements=2")])
    pb = make(load_preset("paper-table3"), "dlcc", "bspline", control_points=3)
    z = np.linspace(0, 1, 201)
    x0 = pb.profile.fit(z, Quintic(2).evaluate(None, z, pb.q0, pb.q1)[0][0], pb.q0, pb.q1)
    r = plan(sc, "dlcc", "bspline", optimizer="random", budget=1, seed=0, control_points=3,
             x0=x0, optimizer_settings={"batch_size": 1}, fidelity="full")
    np.testing.assert_array_equal(r.x, x0)            # the warm start is what was evaluated
    assert r.feasible and 0 < r.value < 10 and r.n_model_evals > 3
    rigid_m = pb.solve(x0)[0]
    assert abs(r.value - rigid_m) < 0.2 * rigid_m    # flexible m* near the rigid one


# -- x0 (warm start) in the optimizer layer ----------------------------------------------------
class Sphere:
    """min sum (x - 0.3)^2 on [-1, 1]^3, recording every evaluated row."""

    n_var, n_con = 3, 0
    xl, xu = -np.ones(3), np.ones(3)

    def __init__(self):
        self.seen = []

    def evaluate(self, X):
        self.seen.append(np.array(X))
        return ((X - 0.3) ** 2).sum(1), np.zeros((X.shape[0], 0))


@pytest.mark.parametrize("name", ["hs", "ihs", "ghs", "de", "slsqp", "random"])
def test_minimize_x0_is_evaluated_first(name):
    x0 = np.array([[0.3, 0.3, 0.3], [0.9, -0.9, 0.0]])
    pb = Sphere()
    res = minimize(pb, name, budget=60, seed=0, x0=x0)
    first = np.concatenate(pb.seen)[:2] if name != "slsqp" else np.concatenate(pb.seen)[:1]
    # (DE maps its population to [0, 1] and back: rounding only)
    np.testing.assert_allclose(first, x0[:first.shape[0]], rtol=0, atol=1e-15)
    assert res.fun <= 1e-30
    np.testing.assert_allclose(res.x, x0[0], rtol=0, atol=1e-15)
    with pytest.raises(ConfigError, match="x0"):
        minimize(Sphere(), name, budget=10, seed=0, x0=np.zeros(2))


def test_x0_keeps_the_hs_random_stream():
    """HS with x0: the memory rows after the warm start are the same draws as without."""
    a, b = Sphere(), Sphere()
    minimize(a, "hs", budget=12, seed=3)
    minimize(b, "hs", budget=12, seed=3, x0=np.zeros(3))
    A, B = np.concatenate(a.seen), np.concatenate(b.seen)
    np.testing.assert_array_equal(A[1:10], B[1:10])
    np.testing.assert_array_equal(B[0], 0.0)


# -- CLI -----------------------------------------------------------------------------------
def test_cli_plan_and_simulate_bspline(tmp_path, capsys):
    out = tmp_path / "p"
    code = main(["plan", "--preset", "paper-table3", "--objective", "min-time", "--model",
                 "rigid", "--payload", "1.5", "--profile", "bspline", "--control-points", "4",
                 "--smooth-ends", "--optimizer", "slsqp", "--budget", "120", "--no-plots",
                 "-q", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    res = json.loads((out / "result.json").read_text())
    assert res["feasible"] and len(res["x"]) == 8
    params = ",".join(repr(v) for v in res["x"])
    sim = tmp_path / "s"
    code = main(["simulate", "--preset", "paper-table3", "--model", "rigid", "--profile",
                 "bspline", "--control-points", "4", "--smooth-ends", "--params", params,
                 "--duration", repr(res["value"]), "--payload", "1.5", "--no-plots", "-q",
                 "--out", str(sim)])
    assert code == 0, capsys.readouterr().err
    s = json.loads((sim / "result.json").read_text())
    assert s["profile_options"] == {"control_points": 4, "smooth_ends": True}
    assert s["margins"]["torque"]["value"] >= -1e-9
    assert min(m["value"] for m in s["margins"].values() if m["value"] is not None) >= -1e-9


@pytest.mark.parametrize("args, msg", [
    (["--profile", "trapezoid", "--control-points", "5"], "only applies to --profile bspline"),
    (["--profile", "spline", "--smooth-ends"], "only applies to --profile bspline"),
    (["--profile", "bspline", "--control-points", "1"], "must be an integer in"),
])
def test_cli_bad_profile_options_exit_2(tmp_path, capsys, args, msg):
    out = tmp_path / "bad"
    code = main(["plan", "--preset", "paper-table3", "--objective", "dlcc", "--model", "rigid",
                 "--budget", "5", "--out", str(out), *args])
    err = capsys.readouterr().err
    assert code == 2 and msg in err and "Traceback" not in err
    assert not out.exists()
    code = main(["simulate", "--preset", "paper-table3", "--model", "rigid", "--profile",
                 "bspline", "--params", "0.1,0.2", "--out", str(out)])
    assert code == 2 and "needs 16 values" in capsys.readouterr().err
