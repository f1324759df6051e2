"""Robust plans (issue 23, part 1): a plan on a set of model errors, re-checked at every
corner and at random interior points, against each model's own closed form."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.perturb import FactorRange, scaled
from flexarm.planning.api import make, plan
from flexarm.planning.robust import ModelSet
from flexarm.simulation import simulate

RANGES = (FactorRange("payload.mass", 0.9, 1.1), FactorRange("links.density", 0.8, 1.2))


def test_model_set_is_nominal_corners_and_seeded_sobol_points():
    ms = ModelSet(RANGES, samples=5, seed=3)
    f = ms.factors()
    assert len(f) == 1 + 4 + 5
    assert f[0] == {"payload.mass": 1.0, "links.density": 1.0}
    assert {(a["payload.mass"], a["links.density"]) for a in f[1:5]} == {
        (0.9, 0.8), (0.9, 1.2), (1.1, 0.8), (1.1, 1.2)}
    inner = np.array([[a["payload.mass"], a["links.density"]] for a in f[5:]])
    assert np.all((inner >= [0.9, 0.8]) & (inner <= [1.1, 1.2]))
    assert ModelSet(RANGES, samples=5, seed=3).factors() == f
    assert ModelSet(RANGES, samples=5, seed=4).factors() != f


@pytest.fixture(scope="module")
def robust_dlcc(table3):
    return plan(table3, "dlcc", "trapezoid", budget=300, seed=2,
                robust=ModelSet(RANGES, samples=2, seed=0))


@pytest.fixture(scope="module")
def table3():
    from flexarm.config import load_preset

    return load_preset("paper-table3")


def _model_margins(sc, x, T, mass):
    pb = make(sc, "dlcc", "trapezoid")
    bm = pb.rigid_margins(np.asarray(x)[None], T, mass)
    return {m.name: m.value for m in bm.record(0)}


def test_robust_dlcc_is_feasible_at_every_corner_and_inside(robust_dlcc, table3):
    res = robust_dlcc
    assert res.feasible and res.value > 0
    rec = res.info["robust"]
    m = res.value
    rng = np.random.default_rng(7)
    inside = [{"payload.mass": a, "links.density": b}
              for a, b in zip(rng.uniform(0.9, 1.1, 5), rng.uniform(0.8, 1.2, 5), strict=True)]
    worst = {}
    for i, f in enumerate(rec["models"] + inside):
        sc = scaled(table3, {"links.density": f["links.density"]})
        g = _model_margins(sc, res.x, res.duration, m * f["payload.mass"])
        assert min(g.values()) >= -1e-9, (f, g)        # the plan's feasibility tolerance
        for k, v in g.items():
            if i < len(rec["models"]) and (k not in worst or v < worst[k][0]):
                worst[k] = (v, i)
        if i >= len(rec["models"]):
            # an independent re-simulation (simulate's own, finer grid) inside the box
            sim = simulate(replace(sc, arm=sc.arm.with_payload(m * f["payload.mass"])),
                           "trapezoid", res.x)
            assert sim.feasible, [mg for mg in sim.margins if not mg.satisfied]
    # the reported worst margin of each constraint is the smallest over the models, and
    # the model it names has that margin
    for k, (v, _) in worst.items():
        rep = rec["worst_margins"][k]
        assert rep["value"] == pytest.approx(v, abs=1e-12)
        f = rec["models"][rep["model"]]
        assert rep["factors"] == f
        again = _model_margins(scaled(table3, {"links.density": f["links.density"]}), res.x,
                               res.duration, m * f["payload.mass"])[k]
        assert again == pytest.approx(v, abs=1e-12)


def test_robust_dlcc_value_is_the_payload_every_model_carries(robust_dlcc, table3):
    # each model's own closed-form m* at the same design, divided by its payload factor
    res = robust_dlcc
    per = []
    for f in res.info["robust"]["models"]:
        pb = make(scaled(table3, {"links.density": f["links.density"]}), "dlcc", "trapezoid")
        m_hi = pb.rigid_mass_bounds(res.x[None])["m_hi"][0]
        per.append(m_hi / f["payload.mass"])
    assert res.value == pytest.approx(min(per), rel=1e-9)
    nominal = plan(table3, "dlcc", "trapezoid", budget=300, seed=2)
    assert res.value < nominal.value          # robustness costs payload


def test_robust_min_effort_is_the_worst_model(table3):
    ms = ModelSet((FactorRange("links.density", 0.8, 1.2),), seed=0)
    sc = replace(table3, arm=table3.arm.with_payload(2.0))
    res = plan(sc, "min-effort", "spline", budget=200, seed=0, robust=ms)
    vals = [make(scaled(sc, {"links.density": f["links.density"]}), "min-effort",
                 "spline").solve(res.x)[0] for f in res.info["robust"]["models"]]
    assert res.value == pytest.approx(max(vals), rel=1e-9)
    assert res.info["robust"]["worst_margins"]["torque"]["factors"]["links.density"] == 1.2


PLAN = ["plan", "--preset", "paper-table3", "--budget", "10", "-q"]


@pytest.mark.parametrize("args, text", [
    (["--objective", "dlcc", "--robust", "payload.mass=1.1:0.9"], "LO <= HI"),
    (["--objective", "dlcc", "--robust", "payload.mass=0:1.1"], "> 0"),
    (["--objective", "dlcc", "--robust", "links.nonsense=0.9:1.1"], "unknown key"),
    (["--objective", "dlcc", "--robust", "model.kind=0.9:1.1"], "not a numeric"),
    (["--objective", "dlcc", "--robust-samples", "4"], "needs --robust"),
    (["--objective", "min-time", "--robust", "payload.mass=0.9:1.1"], "not supported yet"),
    (["--objective", "dlcc", "--model", "small", "--robust", "links.stiffness=0.9:1.1"],
     "multi-fidelity"),
])
def test_bad_robust_inputs_are_one_line_errors(tmp_path, capsys, args, text):
    out = tmp_path / "o"
    assert main(PLAN + args + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and text in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_robust_plan_writes_the_worst_margins(tmp_path, capsys):
    import json

    out = tmp_path / "r"
    assert main(["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget", "30",
                 "--robust", "payload.mass=0.9:1.1", "--robust-samples", "2", "--no-plots",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "robust over 5 models (2 Sobol samples)" in text
    rec = json.loads((out / "result.json").read_text())["info"]["robust"]
    assert len(rec["models"]) == 5 and rec["n_models"] == 5
    assert rec["worst_margins"]["torque"]["factors"] == {"payload.mass": 1.1}
    assert rec["infeasible_models"] == []


def test_payload_only_robust_dlcc_is_the_nominal_optimum_over_the_largest_factor(table3):
    # with payload.mass x [0.9, 1.1] alone, F_robust = max(-m/0.9, -m, -m/1.1) = F / 1.1 for
    # every design and G is the nominal one: DE (comparisons only) takes the same path, and
    # the robust value is exactly the nominal optimum's payload over 1.1
    ms = ModelSet((FactorRange("payload.mass", 0.9, 1.1),))
    rob = plan(table3, "dlcc", "trapezoid", budget=200, seed=5, robust=ms)
    nom = plan(table3, "dlcc", "trapezoid", budget=200, seed=5)
    np.testing.assert_array_equal(rob.x, nom.x)
    assert rob.value == pytest.approx(nom.value / 1.1, rel=1e-12)
    assert rob.info["robust"]["worst_margins"]["torque"]["factors"] == {"payload.mass": 1.1}


def test_sweep_plans_every_point_robustly(tmp_path, table3):
    import json

    out = tmp_path / "sw"
    assert main(["sweep", "--preset", "paper-table3", "--plan", "--objective", "dlcc",
                 "--vary", "task.duration=1.8,2.2", "--robust", "payload.mass=0.9:1.1",
                 "--budget", "60", "-q", "--no-plots", "--out", str(out)]) == 0
    rows = (out / "sweep.csv").read_text().splitlines()[1:]
    ms = ModelSet((FactorRange("payload.mass", 0.9, 1.1),))
    for row, T in zip(rows, (1.8, 2.2), strict=True):
        sc = replace(table3, task=replace(table3.task, duration=T))
        ref = plan(sc, "dlcc", "trapezoid", budget=60, seed=0, robust=ms)
        assert float(row.split(",")[2]) == pytest.approx(ref.value, rel=1e-12)
    spec = json.loads((out / "sweep.json").read_text())
    assert spec["robust"] == ["payload.mass=0.9:1.1"]


def test_sweep_robust_bad_key_is_refused_up_front(tmp_path, capsys):
    out = tmp_path / "sw"
    assert main(["sweep", "--preset", "paper-table3", "--plan", "--objective", "dlcc",
                 "--vary", "task.duration=1.8,2.2", "--robust", "links.nope=0.9:1.1",
                 "-q", "--out", str(out)]) == 2
    assert "unknown key" in capsys.readouterr().err
    assert not out.exists()
