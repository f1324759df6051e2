"""Gradients of the sampled flexible margins and the gradient route (issue 20, part 3).

Reference for the gradients: central differences of the same margins from the
model's own simulation (:func:`margin_values`: the fast integrator, a separate code
path with its own Newton iteration) at newton_tol = 1e-13, in every design variable,
T and the tip mass; the values are checked against
:func:`flexarm.planning.epigraph.sampled_margins` (the COBYLA search's margins; with
few samples its blocks hold one sample each). On table3-physical (0.1 s hold, 1 %
modal damping: the damping coefficient moves with the tip mass) the mass derivative
is Richardson-extrapolated central differences at 1e-3 kg: the modal eigenproblem
behind the damping coefficient is noisy at ~1e-12 relative, which makes differences
at smaller steps inaccurate. Measured: 1e-9 to 2e-8 relative to the largest
derivative; asserted 1e-6.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.config import load_preset, parse_override
from flexarm.planning import plan
from flexarm.planning.api import make
from flexarm.planning.epigraph import sampled_margins
from flexarm.planning.flexible_gradients import affine_path, flexible_margins, margin_values


def _problem(preset: str, kind: str, objective: str = "dlcc", tol: float = 1e-13,
             duration: float = 0.6, step: float = 1e-3, **kw):
    ov = [f'model.kind="{kind}"', f"model.newton_tol={tol}", "links.elements=2",
          f"task.duration={duration}", "model.grid=61", f"model.time_step={step}"]
    if preset == "table3-physical":
        ov.append("task.settle_time=0.105")       # 11 hold intervals of 9.5 ms
    sc = load_preset(preset, [parse_override(o) for o in ov])
    return make(sc, objective, "bspline", control_points=4, min_samples=61, **kw)


@pytest.mark.parametrize("preset,kind", [("paper-table3", "small"), ("paper-table3", "large"),
                                         ("table3-physical", "small"),
                                         ("table3-physical", "large")])
def test_margin_gradients_match_central_differences(preset, kind):
    pb = _problem(preset, kind)
    path = affine_path(pb)
    x = 0.05 * np.random.default_rng(0).standard_normal(pb.n_var)
    T, mass = 0.6, 1.0
    fm = flexible_margins(pb, path, x, T, mass)
    assert np.abs(margin_values(pb, x, T, mass) - fm.c).max() <= 1e-10
    # the same margins as the COBYLA search's at the uniform grid (its blocks: 1 sample)
    c_ref = sampled_margins(pb, x, T, mass)
    resp = pb.simulate(x, T, mass)
    on_grid = np.isin(np.round(resp.t / T, 12), np.round(pb.zeta, 12))
    on_grid[resp.t > T * (1 + 1e-12)] = True
    m = pb.scenario.arm.limits.torque
    k = on_grid.sum()
    assert np.abs(c_ref[:2 * k] - fm.c[:2 * resp.t.size].reshape(2, -1)[:, on_grid].ravel()
                  ).max() <= 1e-10
    assert len(m) == 2
    if preset == "table3-physical":
        assert fm.names.count("endpoint") == 12              # T and the hold's 11 samples

    def f(x, T, m):
        return margin_values(pb, x, T, m)

    # 1 - |tau| / tau_max has a kink at tau = 0: rows with |tau| > 5 % of the limit
    # keep their sign within the differences' steps
    smooth = fm.c < 0.95

    for i in range(pb.n_var):
        e = np.zeros(pb.n_var)
        e[i] = 1e-5
        fd = (f(x + e, T, mass) - f(x - e, T, mass)) / 2e-5
        assert np.abs(fd - fm.dx[:, i])[smooth].max() <= 1e-6 * np.abs(fd).max(), i
    fd = (f(x, T + 1e-6, mass) - f(x, T - 1e-6, mass)) / 2e-6
    assert np.abs(fd - fm.dT)[smooth].max() <= 1e-6 * np.abs(fd).max()
    h = 1e-3
    fd = (8 * (f(x, T, mass + h) - f(x, T, mass - h))
          - (f(x, T, mass + 2 * h) - f(x, T, mass - 2 * h))) / (12 * h)
    assert np.abs(fd - fm.dm)[smooth].max() <= 1e-6 * np.abs(fd).max()


def test_no_affine_path_for_the_trapezoid():
    sc = load_preset("paper-table3", [parse_override('model.kind="small"')])
    pb = make(sc, "dlcc", "trapezoid")
    assert affine_path(pb) is None
    assert pb.smooth_nlp() is None


def test_gradient_route_reaches_a_local_optimum():
    pb = _problem("table3-physical", "small", tol=1e-10, duration=1.0)
    sc = pb.scenario
    res = plan(sc, "dlcc", "bspline", control_points=4, min_samples=61)
    assert res.settings["search"] == "gradient" and "gradient" in res.info["search"]
    assert res.settings["optimizer"] == "slsqp" and res.feasible
    assert res.value >= pb.solve(np.zeros(pb.n_var))[0]      # the quintic, one of its starts
    # brute force around the optimum: no random step of 1e-3 rad carries 1e-4 more
    rng = np.random.default_rng(1)
    for _ in range(6):
        d = rng.standard_normal(pb.n_var)
        v = pb.solve(pb.repair(res.x + 1e-3 * d / np.linalg.norm(d))[0])[0]
        if np.isfinite(v):
            assert v <= res.value * (1 + 1e-4)
    # another optimizer, or fidelity="multi"/"full", does not take the route
    assert "search" not in plan(sc, "dlcc", "bspline", control_points=4, min_samples=61,
                                optimizer="random", budget=3).settings
