"""Bad inputs of ``flexarm sweep`` (issue 22, part 10): each test failed before its fix."""

from __future__ import annotations

import json
import shutil

import pytest

from flexarm.cli import main
from flexarm.study.sweep import read_sweep_csv

SWEEP = ["sweep", "--preset", "paper-table3", "--model", "rigid", "--simulate", "--params",
         "0.25,0.75,0.25,0.75", "--vary", "duration=1.5,2", "--no-plots", "-q"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "sw"
    assert main(SWEEP + ["--out", str(out)]) == 0
    return out


def _copy(finished, tmp_path):
    out = tmp_path / "sw"
    shutil.copytree(finished, out)
    return out


# ----------------------------------------------------------------------------- 3. tracebacks
@pytest.mark.parametrize("text,needle", [
    ("{", "sweep.json cannot be read"),
    ("", "sweep.json cannot be read"),
    ("[1, 2]", "holds a JSON list"),
    ("\"x\"", "holds a JSON str"),
])
def test_resume_over_a_corrupted_sweep_json_is_a_user_error(finished, tmp_path, capsys, text,
                                                            needle):
    # before: JSONDecodeError / AttributeError tracebacks
    out = _copy(finished, tmp_path)
    (out / "sweep.json").write_text(text)
    before = sorted(p.name for p in out.rglob("*"))
    assert main(SWEEP + ["--resume", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and "--resume" in err and "Traceback" not in err
    assert sorted(p.name for p in out.rglob("*")) == before


@pytest.mark.parametrize("text", [
    "{", "[]", "{}", '{"row": 5}', '{"row": {"index": "x"}}', '{"row": {"index": true}}',
    '{"row": {"index": 1, "status": "ok"}}',                  # columns missing
    '{"row": {"index": 7, "status": "ok"}}',                  # another point's index
])
def test_resume_over_a_corrupted_point_json_runs_that_point_again(finished, tmp_path, capsys,
                                                                  text):
    # before: TypeError / KeyError / ValueError tracebacks
    out = _copy(finished, tmp_path)
    good = json.loads((finished / "points" / "0001" / "point.json").read_text())
    (out / "points" / "0001" / "point.json").write_text(text)
    assert main(SWEEP + ["--resume", str(out)]) == 0
    assert "Traceback" not in capsys.readouterr().err
    rows = read_sweep_csv(out / "sweep.csv")
    assert [r["index"] for r in rows] == ["0", "1"] and all(r["status"] == "ok" for r in rows)
    again = json.loads((out / "points" / "0001" / "point.json").read_text())
    assert again["row"]["value"] == good["row"]["value"]


def test_resume_ignores_a_stray_point_json_of_no_point(finished, tmp_path, capsys):
    # before: a complete row with index 7 in a sweep of 2 points became a third row of
    # sweep.csv
    out = _copy(finished, tmp_path)
    rec = json.loads((out / "points" / "0001" / "point.json").read_text())
    rec["row"]["index"] = 7
    (out / "points" / "0007").mkdir()
    (out / "points" / "0007" / "point.json").write_text(json.dumps(rec))
    assert main(SWEEP + ["--resume", str(out)]) == 0
    rows = read_sweep_csv(out / "sweep.csv")
    assert [r["index"] for r in rows] == ["0", "1"]


# ----------------------------------------------------------------------------- 5. sizes
SIM_SWEEP = ["sweep", "--preset", "paper-table3", "--model", "rigid", "--simulate",
             "--params", "0.25,0.75,0.25,0.75", "--no-plots", "-q"]


@pytest.mark.parametrize("varies,needles", [
    # before: numpy's MemoryError / ValueError from linspace, with a traceback
    (["duration=1:3:100000000000"], ["N = 100,000,000,000 values", "10,000"]),
    (["duration=1:3:10001"], ["N = 10,001 values", "MAX_POINTS"]),
    # before: a million scenarios built and checked for over 10 minutes with no output
    (["duration=1:3:1000", "payload=0:2:1000"],
     ["1,000 (duration) x 1,000 (payload)", "1,000,000 points", "10,000"]),
])
def test_sweep_larger_than_max_points_is_refused_at_once(tmp_path, capsys, varies, needles):
    import time

    from flexarm.study import sweep as sw

    out = tmp_path / "q"
    args = SIM_SWEEP + [a for v in varies for a in ("--vary", v)] + ["--out", str(out)]
    t0 = time.perf_counter()
    assert main(args) == 2
    assert time.perf_counter() - t0 < 5.0
    err = capsys.readouterr().err
    assert "--vary" in err and "Traceback" not in err
    for needle in needles:
        assert needle in err
    assert not out.exists() and sw.MAX_POINTS == 10_000


def test_sweep_at_max_points_is_accepted_and_checked_quickly():
    import time

    from flexarm.study.sweep import MAX_POINTS, SweepSpec, parse_vary

    spec = SweepSpec(source="preset:paper-table3", sets=(("model.kind", "rigid"),),
                     varies=(parse_vary("duration=1:3:100"), parse_vary("payload=0:2:100")),
                     mode="simulate", params=(0.25, 0.75, 0.25, 0.75))
    assert spec.n_points == MAX_POINTS
    t0 = time.perf_counter()
    scs = spec.scenarios()
    assert len(scs) == MAX_POINTS
    assert time.perf_counter() - t0 < 120  # 5 ms a point before, ~1.3 ms now
    from flexarm import config as cfg

    p = spec.points()[4321]
    assert scs[4321] == cfg.load_preset("paper-table3", [
        ("model.kind", "rigid"), ("task.duration", p["duration"]), ("payload.mass",
                                                                     p["payload"])])


# ----------------------------------------------------------------------------- 6. messages
@pytest.mark.parametrize("varies,needle", [
    # before: "--vary = 'task.foo=1': task.foo = 1: unknown key ..."
    (["task.foo=1,2"], "--vary task.foo = 1: unknown key"),
    (["duration=1,-2"], "--vary duration (task.duration) = -2.0: must be a positive number"),
    (["duration=1,2", "links.elements=2,x"],
     "--vary links.elements (links.1.elements) = 'x': must be an integer"),
    (["links.2.elements=2,0"], "--vary links.2.elements = 0: must be an integer"),
])
def test_sweep_bad_vary_value_names_the_varied_key(tmp_path, capsys, varies, needle):
    out = tmp_path / "q"
    args = SIM_SWEEP + [a for v in varies for a in ("--vary", v)] + ["--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and not out.exists()


def test_sweep_plan_and_simulate_together_is_an_error(tmp_path, capsys):
    # before: the later flag won silently (a simulate sweep, or a plan sweep)
    for flags in (["--plan", "--simulate"], ["--simulate", "--plan"]):
        out = tmp_path / "q"
        assert main(["sweep", "--preset", "paper-table3", *flags, "--objective", "dlcc",
                     "--vary", "duration=1,2", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert "--plan/--simulate" in err and "not both" in err and not out.exists()
