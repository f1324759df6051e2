"""plan() for every objective and model; PlanResult serialization; the study script."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from planning_helpers import small_scenario

from flexarm.planning import DEFAULT_BUDGETS, evaluate_candidate, plan

REQUIRED = {"objective", "value", "unit", "x", "feasible", "margins", "nfev", "wall_s",
            "settings"}


@pytest.mark.parametrize("objective,unit", [("dlcc", "kg"), ("min-time", "s"),
                                            ("min-effort", "1")])
@pytest.mark.parametrize("profile", ["trapezoid", "spline"])
def test_plan_rigid_small_budget(table3, objective, unit, profile):
    r = plan(table3, objective, profile, budget=300, payload=None if objective == "dlcc"
             else 1.5)
    assert r.unit == unit and r.feasible and np.isfinite(r.value)
    d = r.to_dict()
    assert REQUIRED <= set(d)
    json.dumps(d)
    assert d["x"] == pytest.approx(list(r.x)) and len(d["x"]) == 4
    assert r.response is not None and r.response.tau.shape == r.trajectory.q.shape
    if objective != "min-effort":
        assert r.active, "some constraint must bind at an optimum"
    assert "margins" in r.summary()
    # the optimizer's history is monotone and ends at the reported optimum
    hb = r.history_best[np.isfinite(r.history_best)]
    assert np.all(np.diff(hb) >= -1e-12) if objective == "dlcc" else np.all(np.diff(hb) <= 1e-12)
    assert hb[-1] == pytest.approx(r.value, rel=1e-9)


def test_plan_same_seed_same_answer(table3):
    a = plan(table3, "min-time", "trapezoid", budget=200, payload=1.5, seed=3)
    b = plan(table3, "min-time", "trapezoid", budget=200, payload=1.5, seed=3)
    assert np.array_equal(a.x, b.x) and a.value == b.value


@pytest.mark.parametrize("objective", ["dlcc", "min-time", "min-effort"])
def test_plan_flexible_tiny_budget(objective):
    sc = small_scenario()
    r = plan(sc, objective, "trapezoid", budget=8, payload=1.5 if objective != "dlcc" else None,
             optimizer="random", problem_options={"mass_tol": 1e-2} if objective == "dlcc"
             else ({"time_tol": 1e-3} if objective == "min-time" else None), min_samples=401)
    assert r.n_model_evals >= 8 and r.response is not None and r.response.qf.shape[1] > 0
    json.dumps(r.to_dict())
    c = evaluate_candidate(sc, objective, "trapezoid", r.x, payload=r.payload,
                           min_samples=401)
    assert c.feasible == r.feasible


def test_default_budgets_cover_all():
    for obj in ("dlcc", "min-time", "min-effort"):
        for kind in ("rigid", "flexible"):
            assert DEFAULT_BUDGETS[(obj, kind)] > 0


def test_paper_tables_script_tiny(tmp_path):
    root = Path(__file__).resolve().parents[2]
    sys.path.insert(0, str(root / "studies"))
    try:
        import paper_tables
    finally:
        sys.path.pop(0)
    out = tmp_path / "tables.md"
    rows = paper_tables.main([str(out), "--budget", "200", "--grid", "4", "--models", "rigid",
                              "--profiles", "trapezoid"])
    assert out.exists() and out.with_suffix(".csv").exists()
    assert {r["objective"] for r in rows} == {"dlcc", "min-time"}
