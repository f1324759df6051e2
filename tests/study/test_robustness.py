"""Sensitivity curves (issue 23, part 2): ``flexarm robustness`` against brute-force
re-simulation of the same motion on scenarios built from absolute config overrides."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.config import load_preset
from flexarm.simulation import simulate

# a cheap flexible scenario: small model, 2 elements per link, 4 ms steps, 501 samples
CHEAP = [("model.kind", "small"), ("links.elements", 2), ("model.time_step", 0.004),
         ("model.grid", 501), ("payload.mass", 3.0)]
PARAMS = "0.66,0.91,0.75,0.84"


@pytest.fixture(scope="module")
def flexible_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("rob")
    run = root / "sim"
    sets = [x for k, v in CHEAP for x in ("--set", f"{k}={v}")]
    assert main(["simulate", "--preset", "table3-physical", *sets, "--params", PARAMS,
                 "--no-plots", "-q", "--out", str(run)]) == 0
    out = root / "rob"
    assert main(["robustness", str(run), "--vary", "links.stiffness=0.8:1.2:3",
                 "--vary", "payload.mass=0.5:1.5:2", "--workers", "2", "--out", str(out),
                 "-q"]) == 0
    return run, out


def _brute(overrides):
    sc = load_preset("table3-physical", CHEAP + overrides)
    sim = simulate(sc, "trapezoid", np.array([float(v) for v in PARAMS.split(",")]))
    worst = min(sim.margins, key=lambda m: m.value)
    return {"residual_amplitude": sim.hold.residual_amplitude,
            "peak_torque": float(np.max(sim.peak_torque / np.asarray(sc.arm.limits.torque))),
            "worst_margin": worst.value, "worst_constraint": worst.name,
            "feasible": sim.feasible}


def test_sensitivity_rows_equal_brute_force_resimulation(flexible_run):
    _, out = flexible_run
    rows = list(csv.DictReader((out / "robustness.csv").open()))
    assert [(r["key"], float(r["factor"])) for r in rows] == [
        ("links.stiffness", 0.8), ("links.stiffness", 1.0), ("links.stiffness", 1.2),
        ("payload.mass", 0.5), ("payload.mass", 1.5)]
    base = load_preset("table3-physical")
    E, G = base.arm.links[0].youngs_modulus, base.arm.links[0].shear_modulus
    checks = {
        ("links.stiffness", 0.8): [("links.youngs_modulus", 0.8 * E),
                                   ("links.shear_modulus", 0.8 * G)],
        ("links.stiffness", 1.2): [("links.youngs_modulus", 1.2 * E),
                                   ("links.shear_modulus", 1.2 * G)],
        ("payload.mass", 1.5): [("payload.mass", 4.5)],
    }
    for r in rows:
        ov = checks.get((r["key"], float(r["factor"])))
        if ov is None:
            continue
        ref = _brute(ov)
        for col in ("residual_amplitude", "peak_torque", "worst_margin"):
            assert float(r[col]) == pytest.approx(ref[col], rel=1e-9), col
        assert r["worst_constraint"] == ref["worst_constraint"]
        assert (r["feasible"] == "True") == ref["feasible"]
    # the model error moves the residual: a softer arm vibrates more at the same motion
    stiff = {float(r["factor"]): float(r["residual_amplitude"]) for r in rows
             if r["key"] == "links.stiffness"}
    assert stiff[0.8] > stiff[1.2]
    data = json.loads((out / "robustness.json").read_text())
    assert data["limits"]["settle_band"] == pytest.approx(0.02)
    assert data["nominal"]["worst_margin"] == data["rows"][1]["worst_margin"]
    assert (out / "robustness.png").is_file()


def test_a_plan_run_is_resimulated_with_its_payload(tmp_path, table3):
    from flexarm.perturb import FactorRange
    from flexarm.study.robustness import load_motion, sensitivity

    run = tmp_path / "plan"
    assert main(["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget", "40",
                 "--no-plots", "-q", "--out", str(run)]) == 0
    plan = json.loads((run / "result.json").read_text())
    motion = load_motion(run)
    assert motion.scenario.arm.payload.mass == plan["payload"]
    res = sensitivity(motion, [FactorRange("payload.mass", 0.9, 1.1, 3, "--vary")])
    c = res.curves("payload.mass")
    # the plan's DLCC torque margin, sampled on a finer grid by simulate
    assert c["peak_torque"][1] == pytest.approx(1 - plan["margins"]["torque"]["value"],
                                                abs=1e-5)
    assert c["peak_torque"][0] < c["peak_torque"][1] < c["peak_torque"][2]


@pytest.mark.parametrize("vary, text", [
    ("payload.mass=1.2:0.8:3", "LO <= HI"),
    ("payload.mass=0:1:3", "> 0"),
    ("nonsense.key=0.8:1.2:3", "unknown key"),
    ("model.kind=0.8:1.2:3", "not a numeric"),
    ("payload.mass=0.8:1.2", "KEY=LO:HI:N"),
])
def test_bad_vary_is_a_one_line_error(tmp_path, capsys, flexible_run, vary, text):
    run, _ = flexible_run
    out = tmp_path / "o"
    assert main(["robustness", str(run), "--vary", vary, "--out", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and text in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_run_dir_without_result(tmp_path, capsys):
    assert main(["robustness", str(tmp_path), "--vary", "payload.mass=0.8:1.2:3",
                 "--out", str(tmp_path / "o"), "-q"]) == 2
    assert "result.json" in capsys.readouterr().err


def test_robustness_writes_its_report_with_the_curves(flexible_run, tmp_path):
    """report.html of a robustness run: the four sensitivity curves, each key a trace with
    the values of robustness.csv, the limits drawn; --no-report skips it; ``flexarm report``
    takes the directory."""
    import json
    import re

    run, out = flexible_run
    page = (out / "report.html").read_text()
    figs = json.loads(re.search(r"<script>window\.FLEXARM = (.*?);</script>", page,
                                re.S).group(1))["figures"]
    for col in ("residual_amplitude", "settling_time", "peak_torque", "worst_margin"):
        assert f"fig-robust-{col}" in page
    rows = list(csv.DictReader((out / "robustness.csv").open()))
    fig = next(f for f in figs if f["id"] == "fig-robust-peak_torque")
    stiff = next(t for t in fig["data"] if t["name"] == "links.stiffness")
    want = [float(r["peak_torque"]) for r in rows if r["key"] == "links.stiffness"]
    np.testing.assert_allclose(stiff["y"], want, rtol=1e-5)
    assert any(t["name"].startswith("limit") and t["y"] == [1.0, 1.0] for t in fig["data"])
    quiet = tmp_path / "q"
    assert main(["robustness", str(run), "--vary", "payload.mass=0.9:1.1:2", "--no-report",
                 "--out", str(quiet), "-q"]) == 0
    assert (quiet / "robustness.json").is_file() and not (quiet / "report.html").exists()
    assert main(["report", str(quiet)]) == 0 and (quiet / "report.html").is_file()
