"""Multi-fidelity planning (issue 12, target 2): the short root searches agree with the
problems' own Brent searches, and a multi-fidelity plan reports what the full model
verified.

Cheap models only (small model, 1 element per link, 4 ms step, 201 samples): the
point is the agreement of two independent root searches and the verification, not
the flexible physics.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.errors import ConfigError
from flexarm.planning import make, plan
from flexarm.planning import multifidelity as mf

DESIGNS = np.array([[0.643, 0.9078, 0.6766, 0.6768],     # near the flexible DLCC optimum
                    [0.4954, 0.609, 0.4519, 0.452],      # near the min-time optimum
                    [0.25, 0.75, 0.3, 0.8]])


@pytest.fixture(scope="module")
def cheap():
    sc = load_preset("paper-table3")
    sc = replace(sc, model=replace(sc.model, kind="small"))
    return mf.coarse_scenario(sc, mf.Fidelity(elements=1, time_step=4e-3, grid=201))


@pytest.mark.parametrize("i", range(len(DESIGNS)))
def test_fast_mass_matches_brent(cheap, i):
    x = DESIGNS[i]
    ref = make(cheap, "dlcc", "trapezoid", min_samples=201, problem_options={"mass_tol": 1e-5})
    m_ref, _ = ref.flexible_mass(x)
    pb = make(cheap, "dlcc", "trapezoid", min_samples=201)
    tol = 1e-3
    m, n = mf.fast_mass(pb, x, tol)
    assert m_ref - tol - 1e-5 <= m <= m_ref + 1e-5
    assert pb.phi(x, pb.duration, m) >= 0          # the reported end is feasible
    assert n < ref.n_sim                            # and cheaper
    # started at a guess (a neighbour's m*): the same answer from any guess, good or bad,
    # and no more simulations from a good one (on average fewer: docs/performance.md)
    for g in (m_ref, 1.003 * m_ref, 0.997 * m_ref, 1.3 * m_ref, 0.5 * m_ref, 1e-3, 1e4):
        mg, ng = mf.fast_mass(pb, x, tol, guess=g)
        assert m_ref - tol - 1e-5 <= mg <= m_ref + 1e-5, g
        assert pb.phi(x, pb.duration, mg) >= 0
        if abs(g / m_ref - 1) < 0.005:
            assert ng <= n, (g, ng, n)


@pytest.mark.parametrize("i", range(len(DESIGNS)))
def test_fast_time_matches_brent(cheap, i):
    x = DESIGNS[i]
    ref = make(cheap, "min-time", "trapezoid", min_samples=201,
               problem_options={"time_tol": 1e-6})
    T_ref, _ = ref.flexible_time(x)
    pb = make(cheap, "min-time", "trapezoid", min_samples=201)
    tol = 1e-4
    T, n = mf.fast_time(pb, x, tol)
    assert math.isfinite(T_ref) and math.isfinite(T)
    assert T_ref - 1e-6 <= T <= T_ref + tol + 1e-6
    assert pb.phi(x, T, pb.payload) >= 0
    for g in (T_ref, 1.003 * T_ref, 0.997 * T_ref, 1.3 * T_ref, 0.5 * T_ref, 50.0):
        Tg, ng = mf.fast_time(pb, x, tol, guess=g)
        assert T_ref - 1e-6 <= Tg <= T_ref + tol + 1e-6, g
        assert pb.phi(x, Tg, pb.payload) >= 0
        if abs(g / T_ref - 1) < 0.005:
            assert ng <= n, (g, ng, n)


@pytest.mark.parametrize("objective", ["dlcc", "min-time"])
def test_multifidelity_plan_is_verified_on_the_full_model(cheap, objective):
    settings = mf.MultiFidelity(fidelity=mf.Fidelity(elements=1, time_step=8e-3, grid=101),
                                screen_budget=8, rigid_budget=200, ridge=3, starts=2,
                                local_evals=4, polish_evals=4)
    res = plan(cheap, objective, "trapezoid", seed=0, multifidelity=settings,
               min_samples=201)
    assert res.settings["fidelity"] == "multi"
    assert {"screen_value", "polish_nfev", "rigid_x"} <= set(res.info)
    assert res.nfev == 8 + res.info["polish_nfev"] + res.info.get("local_nfev", 0)
    # the local searches ran from distinct starts, their results were re-ranked on the
    # full model, and the polish started from the best of them: the verified value
    # (Brent, 1e-4 kg / 1e-5 s) is no worse than that start's estimate (1e-3 / 1e-4)
    assert 1 <= len(res.info["local"]) <= 2
    ranked = [r[-1] for r in res.info["rerank"]]
    tol = settings.polish_tol(objective)
    if objective == "dlcc":
        assert res.value >= max(ranked) - tol - 1e-4
    else:
        assert res.value <= min(ranked) + tol + 1e-5
    # an independent re-check of the reported design on the full (target) model
    full = make(cheap, objective, "trapezoid", min_samples=201)
    cand = full.candidate(res.x)
    assert res.feasible and cand.feasible
    assert res.value == pytest.approx(cand.value, rel=1e-12)
    assert all(mg.value >= -1e-9 for mg in res.margins)


def test_warm_start_is_a_start_of_the_local_searches(cheap):
    """plan(x0=...) keeps the pipeline: the warm start seeds the screening and is the
    first start of the local searches; the result is verified on the full model."""
    settings = mf.MultiFidelity(fidelity=mf.Fidelity(elements=1, time_step=8e-3, grid=101),
                                screen_budget=8, rigid_budget=200, ridge=3, starts=2,
                                local_evals=4, polish_evals=4)
    x0 = np.array([0.3, 0.8, 0.35, 0.75])
    res = plan(cheap, "dlcc", "trapezoid", seed=0, multifidelity=settings, min_samples=201,
               x0=x0)
    assert res.settings["fidelity"] == "multi"
    assert res.info["starts"][0] == pytest.approx(x0.tolist(), abs=0)
    cand = make(cheap, "dlcc", "trapezoid", min_samples=201).candidate(res.x)
    assert res.feasible and res.value == pytest.approx(cand.value, rel=1e-12)


def test_fidelity_options_rejected(cheap):
    with pytest.raises(ConfigError, match="fidelity"):
        plan(cheap, "dlcc", "trapezoid", fidelity="fast")
    with pytest.raises(ConfigError, match="multi applies"):
        plan(cheap, "min-effort", "trapezoid", fidelity="multi")
    with pytest.raises(ConfigError, match="fidelity.elements"):
        mf.Fidelity(elements=0)
    with pytest.raises(ConfigError, match="multifidelity.screen_budget"):
        mf.MultiFidelity(screen_budget=0)


class _Quadratic:
    """A problem with a known landscape: F = |x - c|^2, feasible where x0 <= 0.5."""

    n_var, n_con = 2, 1
    xl, xu = np.zeros(2), np.ones(2)
    con_names = ["g"]

    def repair(self, X):
        return np.clip(np.atleast_2d(X), 0, 1)

    def evaluate(self, X):
        X = np.atleast_2d(X)
        return (np.sum((X - 0.3) ** 2, axis=1), (X[:, :1] - 0.5))


def test_archive_keeps_the_distinct_best_feasible_designs():
    a = mf.Archive(_Quadratic())
    X = np.array([[0.3, 0.3], [0.31, 0.3], [0.9, 0.3], [0.45, 0.3], [0.3, 1.2]])
    F, G = a.evaluate(X)
    # the infeasible design (x0 = 0.9) is not kept; the out-of-box one is repaired to (0.3, 1)
    assert [x.tolist() for x, _ in a.seen] == [[0.3, 0.3], [0.31, 0.3], [0.45, 0.3], [0.3, 1.0]]
    top = a.top(3, min_dist=0.05)
    # (0.31, 0.3) is within 0.05 of the better (0.3, 0.3): skipped
    assert [x.tolist() for x in top] == [[0.3, 0.3], [0.45, 0.3], [0.3, 1.0]]
    assert [f for _, f in a.ranked(2)] == pytest.approx([0.0, 0.0225])
    assert a.top(1, 0.05)[0].tolist() == [0.3, 0.3]


def test_cover_spreads_over_the_near_optimal_set():
    """Archive.cover against a brute-force farthest-point construction on a grid of a
    known landscape: only designs within the band, each pick the feasible near-optimal
    design farthest (max norm) from everything taken before it, none closer than
    min_dist to another."""
    a = mf.Archive(_Quadratic())
    g = np.linspace(0, 0.5, 11)                 # feasible half (x0 <= 0.5) of the box
    X = np.array([[u, v] for u in g for v in np.linspace(0, 1, 21)])
    a.evaluate(X)
    band = 0.5
    # the band is relative to the best F (0 here): shift the landscape to F + 1 (best 1,
    # the band F <= 1.5)
    a.seen = [(x, f + 1.0) for x, f in a.seen]
    near = np.array([x for x, f in a.seen if f <= 1.5])
    chosen = [np.array([0.3, 0.3])]
    got = a.cover(5, band, chosen, min_dist=0.05)
    assert len(got) == 5
    taken = list(chosen)
    for y in got:
        assert any(np.array_equal(y, z) for z in near)              # inside the band
        d = np.array([min(np.max(np.abs(z - t)) for t in taken) for z in near])
        assert min(np.max(np.abs(y - t)) for t in taken) == pytest.approx(d.max())
        assert d.max() >= 0.05
        taken.append(y)
    # with nothing chosen, the best design comes first
    assert a.cover(1, band)[0] == pytest.approx([0.3, 0.3], abs=1e-15)
    # a wide min_dist stops early instead of returning designs closer than it
    assert len(a.cover(50, band, chosen, min_dist=0.2)) < 50
    assert a.cover(0, band) == [] and mf.Archive(_Quadratic()).cover(3, band) == []


def test_survey_mass_is_the_root_of_the_line_through_two_masses(cheap):
    """survey_mass against a stub margin: exact for an affine phi (root found in closed
    form from two evaluations at fixed masses), and close to the bracketed Brent m* on
    the cheap flexible model, whose margin is nearly affine in m."""
    pb = make(cheap, "dlcc", "spline", min_samples=201)
    x = pb.repair(np.array([0.39, 0.94, 0.1, 0.95]))[0]
    calls = []
    real_phi = pb.phi
    pb.phi = lambda x_, T, m: calls.append(m) or 0.6 - 0.1 * m       # root at 6 kg
    F, G = mf.survey_mass(pb, x, 5.0)
    assert F == pytest.approx(-6.0, rel=1e-12) and np.all(G <= 0)
    assert sorted(calls) == [0.0, 5.0]                     # two fixed masses
    pb.phi = lambda x_, T, m: -0.1                          # infeasible with no payload
    F, G = mf.survey_mass(pb, x, 5.0)
    assert F == 0.0 and G[pb.con_names.index("torque")] == 1.0
    pb.phi = real_phi
    ref = make(cheap, "dlcc", "spline", min_samples=201, problem_options={"mass_tol": 1e-5})
    for y in DESIGNS:
        y = pb.repair(y)[0]
        m_ref, _ = ref.flexible_mass(y)
        F, _ = mf.survey_mass(pb, y, 0.92 * m_ref)
        assert -F == pytest.approx(m_ref, rel=0.02)


class _Ridge(mf.SurveyProblem):
    """A known 4-D landscape in place of the survey model: a broad hill F = -1 + |x - a|^2
    and, far from it, a narrow ridge (0.04 wide in x3) 5 % higher."""

    def __init__(self):
        self.n_var, self.n_con, self.con_names = 4, 1, ["g"]
        self.xl, self.xu = np.zeros(4), np.ones(4)
        self.seen, self.m_ref, self.n, self.problem = [], 1.0, 0, self

    def repair(self, X):
        return np.clip(np.atleast_2d(X), 0, 1)

    def value(self, x, guess=None):
        self.n += 1
        hill = -1.0 + np.sum((x - [0.9, 0.9, 0.9, 0.9]) ** 2)
        ridge = -1.05 * np.exp(-((x[2] - 0.1) / 0.04) ** 2) + 0.5 * np.sum(
            (x[[0, 1, 3]] - [0.4, 0.9, 0.9]) ** 2)
        return float(min(hill, ridge)), np.array([-1.0])


def test_survey_local_searches_reach_a_narrow_ridge():
    """The survey against a brute-force grid minimum of a landscape where the better
    optimum sits on a narrow ridge far from the broad one (scipy's DE with 420
    evaluations ends on the hill for 4 of seeds 0-4): for every seed, its best design is
    on the ridge, past the hill's best (-1) by more than half the gap to the grid's best;
    it evaluates at most n + starts * evals designs. (Reaching the optimum is the later
    stages' job.)"""
    g = np.linspace(0, 1, 11)
    probe = _Ridge()
    grid = np.array(np.meshgrid(g, g, np.linspace(0, 0.2, 41), g)).reshape(4, -1).T
    best = min(probe.value(x)[0] for x in grid)
    assert best < -1.04                                     # the ridge beats the hill
    for seed in range(5):
        sp = _Ridge()
        found, n = mf.survey(sp, 128, 8, 40, 0.15, 0.05, np.random.default_rng(seed))
        assert n == sp.n <= 128 + 8 * 40
        F = sp.value(found[0])[0]
        assert abs(found[0][2] - 0.1) < 0.03, (seed, found[0])
        assert F < -1.0 + 0.5 * (best + 1.0), (seed, F, best)
    # the same seed gives the same designs
    a = mf.survey(_Ridge(), 32, 2, 10, 0.15, 0.05, np.random.default_rng(3))[0]
    b = mf.survey(_Ridge(), 32, 2, 10, 0.15, 0.05, np.random.default_rng(3))[0]
    assert all(np.array_equal(u, v) for u, v in zip(a, b, strict=True))


def test_survey_runs_for_the_spline_dlcc_only():
    m = mf.MultiFidelity()
    assert m.scaled_survey(60, "dlcc", "spline") == (mf.SURVEY, m.survey_starts,
                                                     m.survey_evals)
    assert m.scaled_survey(60, "dlcc", "trapezoid") == (0, 0, 0)
    assert m.scaled_survey(60, "min-time", "spline") == (0, 0, 0)
    assert m.scaled_survey(15, "dlcc", "spline") == (64, 3, 10)        # a quarter
    forced = mf.MultiFidelity(survey=40)
    assert forced.scaled_survey(60, "dlcc", "trapezoid") == (40, forced.survey_starts,
                                                             forced.survey_evals)
    assert mf.MultiFidelity(survey=0).scaled_survey(60, "dlcc", "spline") == (0, 0, 0)
    with pytest.raises(ConfigError, match="multifidelity.survey"):
        mf.MultiFidelity(survey=-1)
    with pytest.raises(ConfigError, match="multifidelity.survey_fidelity"):
        mf.MultiFidelity(survey_fidelity=None)


def test_spline_plan_estimates_the_survey_designs(cheap):
    """A spline DLCC plan runs the survey and its designs compete for the starts; the
    result is verified on the full (target) model."""
    settings = mf.MultiFidelity(fidelity=mf.Fidelity(elements=1, time_step=8e-3, grid=101),
                                screen_budget=8, rigid_budget=200, ridge=2, cover=0, starts=2,
                                local_evals=4, polish_evals=4, survey=16, survey_starts=2,
                                survey_evals=6)
    res = plan(cheap, "dlcc", "spline", seed=0, multifidelity=settings, min_samples=201)
    assert 1 <= len(res.info["survey"]) <= 2 and res.info["survey_n_sim"] > 0
    cand = make(cheap, "dlcc", "spline", min_samples=201).candidate(res.x)
    assert res.feasible and res.value == pytest.approx(cand.value, rel=1e-12)
