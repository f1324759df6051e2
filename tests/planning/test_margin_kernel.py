"""The compiled kinematic margins (``planning._margin_kernel``) are bitwise the numpy ones.

``evaluate`` of the rigid closed forms takes its exact kinematic margin values from one
compiled pass instead of :func:`exact_kinematic_margins` (issue 12 target 3: a one-row
call was ~1.5 ms of numpy overhead). A search must take the same decisions with it, so
every value is compared bit for bit (``tobytes``, NaN included) with the numpy path:
on random piecewise polynomials of every supported degree (position limits, zero-width
pieces, joints passing a multiple of pi), and through ``evaluate`` on the paper's
problems against the same call with the compiled pass switched off.
"""

import numpy as np
import pytest
from planning_helpers import preset

from flexarm.arm import Limits, Task
from flexarm.planning import _margin_kernel as mk
from flexarm.planning import make
from flexarm.planning.constraints import exact_kinematic_margins
from flexarm.planning.timescale import kinematic_times
from flexarm.profiles import PiecewisePoly, real_roots_in


def _same(a, b):
    a, b = np.ascontiguousarray(a, float), np.ascontiguousarray(b, float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _random_pp(rng, B, m, P, D):
    inner = np.sort(rng.random((B, m, P - 1)), axis=-1)
    inner[rng.random((B, m, P - 1)) < 0.1] = 0.0          # zero-width pieces
    inner = np.sort(inner, axis=-1)
    breaks = np.concatenate([np.zeros((B, m, 1)), inner, np.ones((B, m, 1))], axis=-1)
    coef = rng.normal(size=(B, m, P, D + 1)) * 10.0 ** rng.integers(-3, 2, (B, m, P, D + 1))
    coef[..., 0] += rng.uniform(-4, 4, (B, m, 1))           # angles around +-pi, 0
    coef[rng.random((B, m, P)) < 0.15, 1:] = 0.0            # constant pieces
    if D >= 2:
        coef[rng.random((B, m, P)) < 0.15, 1] = 0.0         # a double root at the piece start
    return PiecewisePoly(breaks, coef)


@pytest.mark.parametrize("D", [0, 1, 2, 3, 4])
@pytest.mark.parametrize("position", [None, ((-2.0, 2.5), (-3.0, 3.0), (-1.0, 1.0))])
def test_static_values_bitwise_equal_the_numpy_margins(D, position):
    rng = np.random.default_rng(D)
    m = 3
    lim = Limits(velocity=(3.0, 2.0, 4.0), acceleration=(10.0, 7.0, 5.0),
                 torque=(1.0, 1.0, 1.0), position=position)
    task = Task(start=(1.0, 0.0), goal=(0.0, 1.0), singularity_margin=0.05)
    pp = _random_pp(rng, 400, m, 4, D)
    T = rng.uniform(0.3, 3.0, 400)
    got = mk.static_values(pp, T, lim, task)
    ref = exact_kinematic_margins(pp, T, lim, task)
    for k in ("position", "velocity", "acceleration", "singularity"):
        assert _same(got[k], ref[k][0]), k
    Tv, TA = kinematic_times(pp, lim.velocity, lim.acceleration)
    assert _same(got["T_v"], Tv) and _same(got["T_A"], TA)
    assert _same(got["q_end"], pp.value(np.ones((400, 1)))[:, 0])
    if D >= 1:   # some inner joints pass a multiple of pi (the crossing branch is exercised)
        assert np.any(got["singularity"] == -1.0)


def test_degree_above_the_compiled_pass_is_left_to_numpy():
    pp = _random_pp(np.random.default_rng(0), 3, 2, 3, mk.MAX_DEGREE + 1)
    lim = Limits(velocity=(1.0, 1.0), acceleration=(1.0, 1.0), torque=(1.0, 1.0))
    assert mk.static_values(pp, 1.0, lim, Task(start=(1, 0), goal=(0, 1))) is None


def test_cubic_roots_bitwise_equal_real_roots_in():
    rng = np.random.default_rng(3)
    K = 20000
    c = rng.normal(size=(K, 4)) * 10.0 ** rng.integers(-8, 4, (K, 4))
    c[rng.random(K) < 0.2, 3] = 0.0                       # lower effective degrees
    c[rng.random(K) < 0.1, 2:] = 0.0
    c[rng.random(K) < 0.05, 3] = 1e-20
    dbl = rng.random(K) < 0.2
    c[dbl, :2] = 0.0                                      # double roots at 0
    w = rng.random(K)
    w[rng.random(K) < 0.05] = 0.0
    assert _same(mk._cubic_roots_in(c, w), real_roots_in(c, w))
    c4, w4 = c.reshape(100, 2, 100, 4), w.reshape(100, 2, 100)
    assert _same(mk._cubic_roots_in(c4, w4), real_roots_in(c4, w4))


@pytest.mark.parametrize("profile", ["trapezoid", "spline"])
@pytest.mark.parametrize("objective,name", [("dlcc", "paper-table3"),
                                            ("min-time", "paper-table3"),
                                            ("min-effort", "paper-table3"),
                                            ("min-effort", "paper-table2")])
def test_evaluate_is_bitwise_the_numpy_margin_path(profile, objective, name, monkeypatch):
    kw = {"payload": 1.5} if objective in ("min-time", "min-effort") else {}
    pb = make(preset(name), objective, profile, **kw)
    rng = np.random.default_rng(7)
    X = pb.xl + rng.random((300, pb.n_var)) * (pb.xu - pb.xl)
    X = np.vstack([X, np.tile(pb.xl, (3, 1)), np.tile(pb.xu, (3, 1)),
                   np.repeat(X[:3, ::2], 2, axis=1)])      # bounds, za = zb
    one = [pb.evaluate(x[None]) for x in X]                 # HS: one row per call
    F, G = pb.evaluate(X)
    monkeypatch.setattr(mk, "MAX_DEGREE", -1)              # the numpy margins
    F0, G0 = pb.evaluate(X)
    assert _same(F, F0) and _same(G, G0)
    assert _same(np.concatenate([f for f, _ in one]), F0)
    assert _same(np.concatenate([g for _, g in one]), G0)


@pytest.mark.parametrize("profile", ["trapezoid", "spline", "bspline"])
def test_static_g_of_one_design_is_bitwise_the_numpy_path(profile, monkeypatch):
    """static_g (the root searches' check of the margins that need no simulation) takes
    the compiled values; against the same call with the compiled pass switched off."""
    pb = make(preset(), "dlcc", profile, min_samples=201)
    rng = np.random.default_rng(4)
    X = pb.repair(np.vstack([pb.xl + rng.random((12, pb.n_var)) * (pb.xu - pb.xl),
                             0.5 * (pb.xl + pb.xu)]))
    Ts = (2.0, 0.9, 0.35, 6.0)
    fast = [pb.static_g(x, T) for x in X for T in Ts]
    monkeypatch.setattr(mk, "static_values", lambda *a, **k: None)
    ref = [pb.static_g(x, T) for x in X for T in Ts]
    assert all(_same(a, b) for a, b in zip(fast, ref, strict=True))
    assert any(np.any(a > 0) for a in ref) and any(np.all(a <= 0) for a in ref)
