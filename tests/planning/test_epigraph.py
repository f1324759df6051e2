"""The epigraph local search (:mod:`flexarm.planning.epigraph`, issue 12).

* its sampled margins are the reference margins' values at the same samples;
* on the rigid model it reaches the optimum of the closed form, found by DE on that
  closed form (an independent evaluation: the epigraph search simulates the motion
  and samples the torque; the closed form bounds it exactly on the adapted grid);
* on a flexible model it climbs the spline's narrow DLCC ridge, where the
  Nelder-Mead of the same start stops part-way (the ridge's top on this model,
  ~6.62 kg, from 21 x 21 slices in ``docs/performance.md``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.errors import ConfigError, SimulationError
from flexarm.optim import minimize
from flexarm.planning import epigraph as ep
from flexarm.planning import make
from flexarm.planning import multifidelity as mf


def _cheap(kind="small", settle=None):
    sc = load_preset("paper-table3")
    sc = replace(sc, model=replace(sc.model, kind=kind))
    if settle is not None:
        sc = replace(sc, task=replace(sc.task, settle_time=settle))
    return mf.coarse_scenario(sc, mf.Fidelity(elements=1, time_step=8e-3, grid=201))


@pytest.mark.parametrize("settle", [0.0, 0.3])
@pytest.mark.parametrize("objective", ["dlcc", "min-time"])
def test_sampled_margins_are_the_reference_margins_at_the_samples(objective, settle):
    sc = _cheap(settle=settle)
    pb = make(sc, objective, "trapezoid", min_samples=201,
              payload=1.5 if objective == "min-time" else None)
    if objective == "dlcc":         # near the flexible optima of each objective
        x, T, mass = np.array([0.643, 0.9078, 0.6766, 0.6768]), pb.duration, 5.0
    else:
        x, T, mass = np.array([0.4954, 0.609, 0.4519, 0.452]), 0.9, 1.5
    c = ep.sampled_margins(pb, x, T, mass)
    resp = pb.simulate(x, T, mass)
    ref = {k: float(v[0]) for k, v in pb.response_margins(x, resp, T, mass).value.items()}
    lim = np.asarray(sc.arm.limits.torque)
    times = ep.sample_times(pb, T)
    # the fixed times are response samples: the uniform grid and the simulated hold
    idx = np.searchsorted(resp.t, times)
    assert np.allclose(resp.t[idx], times, rtol=0, atol=1e-12)
    k = ep._blocks(times.size).size
    m = lim.size
    torque = 1 - np.abs(resp.tau[idx]) / lim                        # (K, m)
    for j in range(m):
        blocks = c[j * k:(j + 1) * k]
        assert blocks.min() == pytest.approx(torque[:, j].min(), abs=1e-12)
        assert np.all(np.isin(blocks, torque[:, j]))
    holding = c[m * k:m * k + 2 * m]
    assert np.allclose(holding, (1 - np.abs(pb.holding_torques(mass)) / lim).ravel(),
                       rtol=0, atol=1e-14)
    # a subset of the reference's samples: never below its torque margin, and the same
    # where the binding sample is on the uniform grid or a rest pose
    sampled_torque = min(c[:m * k].min(), holding.min())
    assert sampled_torque >= ref["torque"] - 1e-12
    assert sampled_torque == pytest.approx(ref["torque"], abs=2e-3)
    n_end = 1 + (times.size - pb.zeta.size)
    endpoint = c[m * k + 2 * m:m * k + 2 * m + n_end]
    assert endpoint.min() == pytest.approx(ref["endpoint"], abs=1e-12)
    static = c[m * k + 2 * m + n_end:]
    names = [n for n in pb.con_names if n not in ("torque", "endpoint")]
    for name, value in zip(names, static, strict=False):
        assert value == pytest.approx(ref[name], abs=1e-12) or math.isinf(ref[name]), name
    if objective == "min-time":                 # the kinematic time bounds, last
        tb = pb.bands(x[None])
        assert static[-2:] == pytest.approx([1 - tb.T_v[0] / T, 1 - tb.T_A[0] / T])


def test_a_failed_simulation_violates_every_sampled_margin(monkeypatch):
    pb = make(_cheap(), "dlcc", "trapezoid", min_samples=201)
    x = np.array([0.643, 0.9078, 0.6766, 0.6768])
    good = ep.sampled_margins(pb, x, pb.duration, 5.0)

    def fail(*a, **k):
        raise SimulationError("diverged", 0.5)

    monkeypatch.setattr(pb, "simulate", fail)
    bad = ep.sampled_margins(pb, x, pb.duration, 5.0)
    n_static = len([n for n in pb.con_names if n not in ("torque", "endpoint")])
    assert bad.shape == good.shape
    assert np.all(bad[:-n_static] == -1.0)
    assert np.array_equal(bad[-n_static:], good[-n_static:])


def test_nothing_searched_without_budget_or_start_value():
    pb = make(_cheap(), "dlcc", "trapezoid", min_samples=201)
    x = np.array([0.643, 0.9078, 0.6766, 0.6768])
    assert ep.epigraph_search(pb, x, 5.0, 0, 0.02) == ([], 0)
    assert ep.epigraph_search(pb, x, 5.0, 6, 0.02) == ([], 0)       # < n_var + 3
    assert ep.epigraph_search(pb, x, math.nan, 10, 0.02) == ([], 0)
    eff = make(_cheap(), "min-effort", "trapezoid", min_samples=201)
    with pytest.raises(ValueError, match="min-effort"):
        ep.epigraph_search(eff, x, 1.0, 10, 0.02)


@pytest.mark.parametrize("objective, x0", [("dlcc", [0.68, 0.90, 0.90, 0.96]),
                                           ("min-time", [0.47, 0.64, 0.42, 0.47])])
def test_reaches_the_rigid_closed_form_optimum(objective, x0):
    """From a design 0.9-4.6 % off, the epigraph search on the simulated rigid motion
    reaches the optimum that DE finds on the closed form (8000 evaluations)."""
    sc = load_preset("paper-table3")
    pb = make(sc, objective, "trapezoid", payload=1.5 if objective == "min-time" else None)
    ref = minimize(pb, "de", budget=8000, seed=0)
    x0 = np.array(x0)
    F0 = float(pb.evaluate(x0[None])[0][0])
    sign = -1.0 if objective == "dlcc" else 1.0
    assert F0 > ref.fun + 0.005 * abs(ref.fun)           # a start 0.5 % worse at least
    designs, n = ep.epigraph_search(pb, x0, sign * F0, 120, 0.02)
    assert 1 <= len(designs) <= 2 and n <= 120
    F = min(float(pb.evaluate(y[None])[0][0]) for y, _ in designs)
    assert F == pytest.approx(ref.fun, rel=5e-4)
    # the design's own value (closed form) agrees with the searched v
    F_v = [sign * v for _, v in designs]
    assert min(F_v) == pytest.approx(F, rel=2e-3)


def test_climbs_the_spline_ridge_where_nelder_mead_stops():
    """The spline's flexible DLCC ridge (large model, screening fidelity): from the
    design where the pipeline's Nelder-Mead stopped for seed 0 (zb2 = 0.72), the
    epigraph search reaches the top of the ridge (zb2 ~ 0.98, ~6.62 kg on this model);
    Nelder-Mead from the same start, with as many simulations, stays below."""
    sc = load_preset("paper-table3")
    sc = replace(sc, model=replace(sc.model, kind="large"))
    fid = mf.Fidelity()
    pb = make(mf.coarse_scenario(sc, fid), "dlcc", "spline", min_samples=fid.grid,
              problem_options={"per_piece": fid.per_piece})
    x0 = np.array([0.349584, 0.952797, 0.088831, 0.719416])
    m0, _ = mf.fast_mass(pb, x0, 1e-3)
    n0 = pb.n_sim
    designs, n = ep.epigraph_search(pb, x0, m0, mf.MultiFidelity().epigraph_evals, 0.02)
    n_epi = pb.n_sim - n0
    best = max(mf.fast_mass(pb, y, 1e-3, guess=v)[0] for y, v in designs)
    assert best > 6.60 > m0 + 0.05
    # COBYLA ends slightly outside its constraints; the kinematic ones are backed off, so
    # every design is within the exact kinematic limits (at the top of this ridge the
    # acceleration limit at t = T binds)
    for y, _ in designs:
        assert np.all(pb.static_g(y, pb.duration) <= 0)
    n0 = pb.n_sim
    _, F_nm, _ = mf.polish(pb, x0, 1e-3, 40, 0.03)
    assert pb.n_sim - n0 >= n_epi                        # no fewer simulations
    assert -F_nm < best - 0.03


def test_pipeline_settings_are_validated():
    with pytest.raises(ConfigError, match="multifidelity.polish_method"):
        mf.MultiFidelity(polish_method="simplex")
    with pytest.raises(ConfigError, match="multifidelity.epigraph_evals"):
        mf.MultiFidelity(epigraph_evals=-1)
    with pytest.raises(ConfigError, match="multifidelity.epigraph_step"):
        mf.MultiFidelity(epigraph_step=0)
    assert mf.MultiFidelity().polish_radius == 0.005
    assert mf.MultiFidelity(polish_method="nelder-mead").polish_radius == 0.01
    assert mf.MultiFidelity(polish_step=0.02).polish_radius == 0.02
    assert mf.MultiFidelity().scaled_epigraph(16) == 32
    assert mf.MultiFidelity(epigraph_evals=0).scaled_epigraph(60) == 0
