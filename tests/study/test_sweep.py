"""flexarm sweep: parsing, validation before running, identical results across executors,
resume, a failed point, Ctrl-C, and the values against direct simulations and plans."""

import json

import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.cli import main
from flexarm.errors import ConfigError
from flexarm.executors import DaskExecutor, ProcessExecutor
from flexarm.models import Trajectory, get_model
from flexarm.planning.problems import joint_endpoints
from flexarm.profiles import get_profile
from flexarm.study.sweep import (
    SweepSpec,
    load_points,
    parse_vary,
    read_sweep_csv,
    run_sweep,
    split_values,
)

X = (0.25, 0.75, 0.3, 0.7)
SIM = ["--preset", "paper-table3", "--simulate", "--model", "small",
       "--params", ",".join(map(str, X)), "--no-plots", "-q"]


def _spec(*varies, mode="simulate", **kw):
    base = {"sets": (("model.kind", "small"),), "params": X} if mode == "simulate" else {}
    base.update(kw)
    return SweepSpec(source="preset:paper-table3", varies=tuple(parse_vary(v) for v in varies),
                     mode=mode, **base)


def _values(rows):
    """Every column but the wall time."""
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


# ------------------------------------------------------------------ parsing and validation
def test_parse_vary_forms():
    v = parse_vary("duration=1:3:5")
    assert v.key == "task.duration" and v.label == "duration"
    np.testing.assert_array_equal(v.values, np.linspace(1, 3, 5))
    assert parse_vary("payload=0,0.5").key == "payload.mass"
    assert parse_vary("links.elements=2,4").values == (2, 4)
    assert parse_vary("model.kind=rigid,small").values == ("rigid", "small")
    assert parse_vary("limits.torque=[100,50],[120,60]").values == ([100, 50], [120, 60])
    assert parse_vary("duration=2:2:1").values == (2.0,)
    assert split_values("1,[2,3],'a,b'") == ["1", "[2,3]", "'a,b'"]


@pytest.mark.parametrize("text, match", [
    ("duration", "KEY=V1,V2"), ("=1,2", "KEY=V1,V2"), ("duration=", "KEY=V1,V2"),
    ("duration=1:3", "KEY=V1,V2"), ("duration=1:3:x", "LO:HI:N"), ("duration=1:3:0", "N >= 2"),
    ("duration=1:3:1", "N >= 2"), ("duration=1,,2", "empty value"), ("duration=1,1", "twice"),
])
def test_parse_vary_errors(text, match):
    with pytest.raises(ConfigError, match=match):
        parse_vary(text)


@pytest.mark.parametrize("args, match", [
    (["--vary", "duration=1:2"], "--vary"),
    (["--vary", "task.speed=1,2"], "task.speed"),
    (["--vary", "duration=1,-1"], "task.duration"),
    (["--vary", "duration=1,2", "--vary", "task.duration=3"], "varied twice"),
    (["--vary", "links.elements=2,4", "--params", "0.2,0.8"], "--params"),
    (["--vary", "duration=1,2", "--workers", "zero"], "--workers"),
    (["--vary", "duration=1,2", "--scheduler", "localhost:8786"], "--scheduler"),
])
def test_cli_errors_before_anything_runs(tmp_path, capsys, args, match):
    out = tmp_path / "sw"
    argv = ["sweep", *SIM, "--out", str(out), *args]
    if "--params" in args:  # replace the default design vector
        i = argv.index("--params")
        del argv[i:i + 2]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and match in err and "Traceback" not in err
    assert not out.exists()


def test_cli_plan_mode_errors(tmp_path, capsys):
    out = str(tmp_path / "sw")
    base = ["sweep", "--preset", "paper-table3", "--out", out, "-q"]
    assert main([*base, "--plan", "--objective", "dlcc", "--vary", "payload=0,1"]) == 2
    assert "dlcc finds the largest tip mass" in capsys.readouterr().err
    assert main([*base, "--plan", "--objective", "min-time", "--vary", "duration=1,2"]) == 2
    assert main([*base, "--plan", "--vary", "duration=1,2"]) == 2
    assert "--objective" in capsys.readouterr().err
    assert main([*base, "--vary", "duration=1,2"]) == 2
    assert "--plan or --simulate" in capsys.readouterr().err
    assert main([*base, "--plan", "--objective", "dlcc", "--optimizer", "pso",
                 "--vary", "duration=1,2"]) == 2
    assert not (tmp_path / "sw").exists()


# ------------------------------------------------------------------ values are right
def _direct_ratio(duration, payload, refine=1):
    """Independent path: load the scenario, run the model on a uniform grid ``refine`` times
    finer than the config's, peak |tau| / tau_max."""
    sc = cfg.load_preset("paper-table3", [("model.kind", "small"), ("task.duration", duration),
                                          ("payload.mass", payload)])
    prof = get_profile("trapezoid", 2)
    q0, q1 = joint_endpoints(sc)
    n = (sc.model.grid - 1) * refine + 1
    traj = Trajectory.from_profile(prof, np.array(X), q0, q1, duration, n)
    resp = get_model(sc.model).prescribed(sc.arm, traj)
    return float(np.max(np.abs(resp.tau).max(axis=0) / np.array(sc.arm.limits.torque)))


def test_simulate_sweep_matches_direct_simulations(tmp_path):
    spec = _spec("duration=1.5,2.5", "payload=0,0.8")
    rows = run_sweep(spec, tmp_path / "sw", plots=True)
    assert [(r["duration"], r["payload"]) for r in rows] == [(1.5, 0), (1.5, 0.8), (2.5, 0),
                                                           (2.5, 0.8)]
    assert all(r["status"] == "ok" for r in rows)
    # flexarm.simulate samples the peak on its own adapted grid (2593 samples here); the raw
    # model on the config's uniform grid (2001) gives 3e-6 relative difference, on a 32x finer
    # one 3.7e-5: the peak's sampling error, which is what the bound below allows
    for r in (rows[0], rows[3]):
        ref = _direct_ratio(r["duration"], r["payload"], refine=32)
        assert abs(r["value"] / ref - 1) < 1e-4
        assert abs(r["value"] / _direct_ratio(r["duration"], r["payload"]) - 1) < 1e-5
    # the csv holds the same numbers, exactly (repr round trip)
    csv = read_sweep_csv(tmp_path / "sw" / "sweep.csv")
    assert [float(c["value"]) for c in csv] == [r["value"] for r in rows]
    assert (tmp_path / "sw" / "sweep_value.png").stat().st_size > 0
    assert (tmp_path / "sw" / "sweep_heatmap.png").stat().st_size > 0
    p3 = tmp_path / "sw" / "points" / "0003"
    assert {"point.json", "result.json", "timeseries.csv", "config.toml"} <= {
        f.name for f in p3.iterdir()}
    # the point's config reproduces the point
    sc = cfg.load_config(p3 / "config.toml")
    assert sc.task.duration == 2.5 and sc.arm.payload.mass == 0.8


def test_plan_sweep_matches_direct_plans(tmp_path):
    from flexarm.planning.api import plan

    spec = _spec("duration=1.5,2.5", mode="plan", objective="dlcc", budget=60, seed=3)
    rows = run_sweep(spec, tmp_path / "sw", plots=False)
    for r in rows:
        sc = cfg.load_preset("paper-table3", [("task.duration", r["duration"])])
        direct = plan(sc, "dlcc", "trapezoid", optimizer="de", seed=3, budget=60)
        assert r["value"] == direct.value and r["feasible"] == direct.feasible
        assert r["active"] == "+".join(direct.active)
    assert rows[1]["value"] > rows[0]["value"]  # slower motion, heavier payload


# ------------------------------------------------------------------ executors, bitwise
def test_identical_csv_serial_processes_dask(tmp_path):
    spec = _spec("duration=1.5,2.0,2.5", "payload=0,0.8")
    a = run_sweep(spec, tmp_path / "a", plots=False)
    with ProcessExecutor(2) as ex:
        b = run_sweep(spec, tmp_path / "b", workers=ex, plots=False)
    with DaskExecutor(n_workers=2) as ex:
        c = run_sweep(spec, tmp_path / "c", workers=ex, plots=False)
    assert _values(a) == _values(b) == _values(c)
    csv = [_values(read_sweep_csv(tmp_path / d / "sweep.csv")) for d in "abc"]
    assert csv[0] == csv[1] == csv[2]
    for d in "bc":  # the per-point files are the same bytes too
        assert (tmp_path / d / "points" / "0004" / "timeseries.csv").read_bytes() == \
            (tmp_path / "a" / "points" / "0004" / "timeseries.csv").read_bytes()


# ------------------------------------------------------------------ failures, resume, Ctrl-C
def test_failed_point_is_recorded_and_the_sweep_goes_on(tmp_path, capsys):
    out = tmp_path / "sw"
    code = main(["sweep", *SIM[:-1], "--vary", "model.newton_tol=1e-10,1e-30,1e-9",
                 "--out", str(out)])
    assert code == 0
    rows = read_sweep_csv(out / "sweep.csv")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert "SimulationError" in rows[1]["error"] and "Newton" in rows[1]["error"]
    assert rows[1]["value"] == "" and rows[0]["value"] != ""
    rec = json.loads((out / "points" / "0001" / "point.json").read_text())
    assert "Traceback" in rec["traceback"]
    cap = capsys.readouterr()
    assert "2 ok" in cap.out and "1 failed" in cap.out
    assert "point 1 failed: SimulationError" in cap.err


def test_resume_skips_finished_points(tmp_path):
    spec = _spec("duration=1.5,2.0,2.5,3.0")
    full = run_sweep(spec, tmp_path / "full", plots=False)

    calls = []

    def stop_after_two(done, total, row):
        calls.append(row["index"])
        if len(calls) == 2:
            raise KeyboardInterrupt

    out = tmp_path / "sw"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, plots=False, progress=stop_after_two)
    # Ctrl-C kept the finished points: their directories and csv rows
    assert sorted(load_points(out)) == [0, 1]
    assert [int(r["index"]) for r in read_sweep_csv(out / "sweep.csv")] == [0, 1]
    assert not list((out / "points").glob(".*partial*"))
    kept = (out / "points" / "0000" / "timeseries.csv").stat().st_mtime_ns
    with pytest.raises(ConfigError, match="already holds a sweep"):
        run_sweep(spec, out, plots=False)
    with pytest.raises(ConfigError, match="different sweep"):
        run_sweep(_spec("duration=1.5,2.0"), out, resume=True, plots=False)
    seen = []
    rows = run_sweep(spec, out, resume=True, plots=False,
                     progress=lambda d, t, r: seen.append(r["index"]))
    assert sorted(seen) == [2, 3]  # only the missing points ran
    assert (out / "points" / "0000" / "timeseries.csv").stat().st_mtime_ns == kept
    assert _values(rows) == _values(full)
    assert _values(read_sweep_csv(out / "sweep.csv")) == \
        _values(read_sweep_csv(tmp_path / "full" / "sweep.csv"))


def test_cli_resume(tmp_path):
    out = tmp_path / "sw"
    args = ["sweep", *SIM, "--vary", "duration=1.5,2.5"]
    assert main([*args, "--out", str(out)]) == 0
    assert main([*args, "--resume", str(out)]) == 0
    assert len(read_sweep_csv(out / "sweep.csv")) == 2
    assert main(["sweep", *SIM, "--vary", "duration=1.5,3", "--resume", str(out)]) == 2
    assert main(["sweep", *SIM, "--vary", "duration=1", "--resume", str(tmp_path / "no")]) == 2


def test_cli_workers_dask_and_processes_match_serial(tmp_path):
    args = ["sweep", *SIM, "--vary", "payload=0,0.8,1.6"]
    for name, w in (("s", "1"), ("p", "2"), ("d", "dask:2")):
        assert main([*args, "--workers", w, "--out", str(tmp_path / name)]) == 0
    got = [_values(read_sweep_csv(tmp_path / n / "sweep.csv")) for n in "spd"]
    assert got[0] == got[1] == got[2] and len(got[0]) == 3
