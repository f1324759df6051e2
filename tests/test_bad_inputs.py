"""User mistakes give one clean line and exit code 2, in every command (issue 9, item 4)."""

import json
import os
import stat
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.cli import main
from flexarm.errors import ConfigError, SimulationError

PARAMS = "0.25,0.75,0.25,0.75"
SIM = ["simulate", "--preset", "paper-table3", "--no-plots"]


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def clean_error(code, err, *needles):
    """Exit 2, one line on stderr starting with 'flexarm: error:', naming every needle."""
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("flexarm: error:"), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def write_csv(path, rows, header="t,tau1,tau2"):
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


@pytest.fixture
def forbid_compute(monkeypatch):
    """Any simulation or plan is a test failure: errors must come before computing."""
    import flexarm.planning.api
    import flexarm.report.reproduce
    import flexarm.simulation

    def boom(*a, **k):
        raise AssertionError("computation started before the --out check")

    monkeypatch.setattr(flexarm.simulation, "simulate", boom)
    monkeypatch.setattr(flexarm.planning.api, "plan", boom)
    monkeypatch.setattr(flexarm.report.reproduce, "reproduce", boom)


# ------------------------------------------------------------------ --out checked first
@pytest.mark.parametrize("command", [
    SIM + ["--params", PARAMS],
    ["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget", "5"],
    ["compare", "--preset", "paper-table3", "--objective", "dlcc", "--seeds", "1"],
    ["reproduce"],
])
@pytest.mark.parametrize("where", ["proc", "under-file", "empty"])
def test_uncreatable_out_is_refused_before_computing(command, where, tmp_path, capsys,
                                                     forbid_compute):
    afile = tmp_path / "afile"
    afile.write_text("x")
    out = {"proc": "/proc/flexarm-x/y", "under-file": str(afile / "sub"), "empty": ""}[where]
    code, _, err = run(command + ["--out", out], capsys)
    clean_error(code, err, "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]  # nothing half-written


# ------------------------------------------------------------------ --torques files
@pytest.mark.parametrize("model", ["rigid", "small"])
@pytest.mark.parametrize("rows,needles", [
    ([[0, 1, 1], [0.5, "nan", 1], [1, 1, 1]], ["row 2", "tau1", "nan"]),
    ([[0, 1, 1], [0.5, 1, "inf"], [1, 1, 1]], ["row 2", "tau2", "inf"]),
    ([[0, 1, 1]], ["1 data row", "at least 2 rows"]),
    ([[0, 1, 1], [0.5, 1, 1], [0.5, 1, 1]], ["row 3", "increase strictly"]),
    ([[0.1, 1, 1], [0.5, 1, 1]], ["row 1", "first time must be 0"]),
])
def test_bad_torque_rows_same_message_for_rigid_and_flexible(model, rows, needles, tmp_path,
                                                             capsys):
    f = write_csv(tmp_path / "tau.csv", rows)
    out = tmp_path / "o"
    code, _, err = run(SIM + ["--model", model, "--torques", f, "--out", out], capsys)
    line = clean_error(code, err, f"--torques {f}", *needles)
    assert not out.exists()
    # the same line whichever model is selected
    other = "small" if model == "rigid" else "rigid"
    code2, _, err2 = run(SIM + ["--model", other, "--torques", f, "--out", out], capsys)
    assert code2 == 2 and err2.strip() == line


@pytest.mark.parametrize("model", ["rigid", "small"])
def test_overflowing_torques_name_file_and_row(model, tmp_path, capsys):
    # 1e6 N m on arms rated 230 N m: the motion runs away within the first interval
    f = write_csv(tmp_path / "huge.csv", [[0, 1e6, 1e6], [0.5, 1e6, 1e6], [1, 1e6, 1e6]])
    out = tmp_path / "o"
    code, _, err = run(SIM + ["--model", model, "--torques", f, "--out", out], capsys)
    clean_error(code, err, f"--torques {f}", "diverged after row 1 of the torques")
    assert not out.exists()


def test_torque_file_problems_name_the_option(tmp_path, capsys):
    cases = {
        "missing.csv": None,
        "empty.csv": "t,tau1,tau2\n",
        "cols.csv": "t,tau1\n0,1\n1,1\n",
        "text.csv": "t,tau1,tau2\n0,a,b\n",
        "three.csv": "t,tau1,tau2,tau3\n0,1,1,1\n1,1,1,1\n",  # a 3-joint file, 2-link arm
        "binary.csv": b"t,tau1,tau2\n\xff\xfe,1\n",
    }
    for name, text in cases.items():
        path = tmp_path / name
        if isinstance(text, bytes):
            path.write_bytes(text)
        elif text is not None:
            path.write_text(text)
        code, _, err = run(SIM + ["--torques", path, "--out", tmp_path / "o"], capsys)
        clean_error(code, err, f"--torques {path}")


def test_params_with_torques_is_an_error(tmp_path, capsys):
    f = write_csv(tmp_path / "tau.csv", [[0, 1, 1], [1, 1, 1]])
    code, _, err = run(SIM + ["--torques", f, "--params", PARAMS, "--out", tmp_path / "o"],
                       capsys)
    clean_error(code, err, "--params", "--torques")


# ------------------------------------------------------------------ numbers
@pytest.mark.parametrize("samples", ["0", "1", "-5"])
def test_samples_out_of_range_is_an_error(samples, tmp_path, capsys):
    code, _, err = run(SIM + ["--params", PARAMS, "--samples", samples, "--out", tmp_path / "o"],
                       capsys)
    clean_error(code, err, "--samples", samples)


@pytest.mark.parametrize("args,needles", [
    (["--set", "gravity=1e308"], ["gravity", "magnitude"]),
    (["--set", "links.density=1e308"], ["links.1.density", "magnitude"]),
    (["--set", "links.2.length=1e200"], ["links.2.length", "magnitude"]),
    (["--payload", "1e308"], ["--payload", "magnitude"]),
    (["--duration", "-1"], ["--duration"]),
    (["--duration", "nan"], ["--duration", "finite"]),
    (["--elements", "0"], ["--elements"]),
    (["--set", "links.2.length=-1"], ["links.2.length", "positive"]),
    (["--set", 'limits.torque="230"'], ["limits.torque", "'230'", "not a string"]),
])
def test_bad_numbers_name_what_the_user_typed(args, needles, tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = run(SIM + ["--params", PARAMS, *args, "--out", out], capsys)
    clean_error(code, err, *needles)
    assert not out.exists()


def test_string_for_a_list_in_a_config_file(tmp_path):
    text = cfg.dump_toml(cfg.load_preset("paper-table3")).replace(
        "torque = [230.0, 230.0]", 'torque = "230"')
    assert 'torque = "230"' in text
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match="limits.torque.*not a string"):
        cfg.load_config(path)


def test_overflow_in_the_library_is_an_error_not_inf(table3):
    """A scenario that passes validation but overflows (T = 1e-300 s) is refused."""
    import dataclasses

    from flexarm.simulation import simulate

    sc = dataclasses.replace(table3, task=dataclasses.replace(table3.task, duration=1e-300))
    with np.errstate(all="raise"):  # and no numpy warning escapes
        with pytest.raises(SimulationError, match="overflow"):
            simulate(sc, "trapezoid", [0.25, 0.75, 0.25, 0.75])


# ------------------------------------------------------------------ plan options
@pytest.fixture
def fake_plan(monkeypatch):
    """Record the keyword arguments the CLI passes to flexarm.planning.api.plan (its
    settings objects: problem, search, run)."""
    import flexarm.planning.api

    seen = {}

    def fake(*args, **kwargs):
        seen.update(kwargs)
        raise ConfigError("fake-plan", None, "stopped after recording the call")

    monkeypatch.setattr(flexarm.planning.api, "plan", fake)
    return seen


def test_mass_max_is_passed_to_plan(fake_plan, tmp_path, capsys):
    code, _, err = run(["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget",
                        "5", "--mass-max", "2500", "--out", tmp_path / "o"], capsys)
    assert "fake-plan" in err and fake_plan["problem"].options["mass_max"] == 2500.0


@pytest.mark.parametrize("args,needles", [
    (["--objective", "dlcc", "--mass-max", "0"], ["--mass-max", "positive"]),
    (["--objective", "dlcc", "--mass-max", "-3"], ["--mass-max", "positive"]),
    (["--objective", "dlcc", "--mass-max", "nan"], ["--mass-max"]),
    (["--objective", "min-time", "--mass-max", "5"], ["--mass-max", "dlcc"]),
    (["--objective", "dlcc", "--optimizer", "hs", "--opt", "bw=-1"], ["--opt bw", "-1"]),
    (["--objective", "dlcc", "--optimizer", "hs", "--opt", "novalue"], ["--opt", "novalue"]),
    (["--objective", "dlcc", "--optimizer", "hs", "--opt", "nope=1"], ["--opt nope"]),
    (["--objective", "dlcc", "--mass-max", "1e300"], ["--mass-max", "at most"]),
    (["--objective", "dlcc", "--optimizer", "cma-es"], ["--optimizer", "cma-es"]),
    (["--objective", "dlcc", "--duration", "-1"], ["--duration", "positive"]),
    (["--objective", "dlcc", "--duration", "nan"], ["--duration"]),
    (["--objective", "dlcc", "--duration", "1e308"], ["--duration", "at most"]),
    (["--objective", "dlcc", "--seed", "-1"], ["--seed"]),
])
def test_plan_option_errors(args, needles, fake_plan, tmp_path, capsys):
    code, _, err = run(["plan", "--preset", "paper-table3", "--budget", "5", *args, "--out",
                        tmp_path / "o"], capsys)
    clean_error(code, err, *needles)
    assert fake_plan == {}


def test_workers_are_capped_with_a_note(fake_plan, tmp_path, capsys):
    cpus = len(os.sched_getaffinity(0))
    # DE evaluates popsize * n_var = 15 * 4 = 60 designs at once: the CPUs are the cap
    code, _, err = run(["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget",
                        "5", "--workers", "1000", "--out", tmp_path / "o"], capsys)
    assert fake_plan["run"].workers == min(cpus, 60)
    assert "--workers 1000 capped" in err
    # classic Harmony Search improvises one harmony at a time: one worker is all it can use
    fake_plan.clear()
    run(["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget", "5",
         "--optimizer", "hs", "--workers", "2", "--out", tmp_path / "o"], capsys)
    assert fake_plan["run"].workers == 1


def test_compare_workers_capped_and_unknown_optimizer(monkeypatch, tmp_path, capsys):
    import flexarm.report.compare

    seen = {}

    def fake(*args, **kwargs):
        seen.update(kwargs)
        return "table"

    monkeypatch.setattr(flexarm.report.compare, "run_compare", fake)
    base = ["compare", "--preset", "paper-table3", "--objective", "dlcc", "--seeds", "1",
            "--budget", "5", "--quiet", "--out", tmp_path / "o"]
    assert run(base + ["--workers", "999"], capsys)[0] == 0
    assert seen["workers"] <= len(os.sched_getaffinity(0))
    code, _, err = run(base + ["--optimizers", "hs,bogus"], capsys)
    clean_error(code, err, "--optimizers", "bogus")


# ------------------------------------------------------------------ config.toml round trip
HOSTILE = ['a\nb', 'say "hi"', "back\\slash", 'tab\there', "nul\x00ctl\x1f\x7f",
           "'single' and \"\"\"triple\"\"\"", "unicode: ζ τ ✓", "trailing\\", "\r\n", ""]


@pytest.mark.parametrize("name", HOSTILE)
def test_dumped_toml_loads_back_with_hostile_names(name, table3, tmp_path):
    import dataclasses

    sc = dataclasses.replace(table3, arm=dataclasses.replace(table3.arm, name=name))
    text = cfg.dump_toml(sc)
    assert tomllib.loads(text)["name"] == name  # an independent TOML reader agrees
    path = tmp_path / "config.toml"
    path.write_text(text, encoding="utf-8")
    assert cfg.load_config(path) == sc


def test_cli_written_config_loads_back(tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = run(SIM + ["--params", PARAMS, "--set", 'name="x\\ny \\"q\\" \\\\"',
                              "--out", out], capsys)
    assert code == 0, err
    sc = cfg.load_config(out / "config.toml")
    assert sc.arm.name == 'x\ny "q" \\'
    assert json.loads((out / "result.json").read_text())["scenario"]["name"] == sc.arm.name


# ------------------------------------------------------------------ reused --out
def test_reused_out_drops_stale_figures(tmp_path, capsys):
    out = tmp_path / "o"
    (tmp_path / "o").mkdir()
    (out / "notes.txt").write_text("mine")  # not written by flexarm: kept
    base = ["simulate", "--preset", "paper-table3", "--params", PARAMS, "--samples", "101",
            "--out", out]
    assert run(base, capsys)[0] == 0
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs
    assert run(base + ["--format", "svg"], capsys)[0] == 0
    assert not list(out.glob("*.png"))
    assert sorted(p.stem for p in out.glob("*.svg")) == sorted(n[:-4] for n in pngs)
    assert run(base + ["--no-plots"], capsys)[0] == 0
    assert not list(out.glob("*.svg"))
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "config.toml", "notes.txt", "report.html", "result.json", "shapes.npz",
        "timeseries.csv"]


@pytest.mark.parametrize("mask", [0o022, 0o002])
def test_output_files_follow_the_umask(mask, tmp_path, capsys):
    old = os.umask(mask)
    try:
        out = tmp_path / "o"
        assert run(SIM + ["--params", PARAMS, "--samples", "11", "--out", out], capsys)[0] == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~mask
    for f in ("result.json", "timeseries.csv", "config.toml"):
        assert stat.S_IMODE((out / f).stat().st_mode) == 0o666 & ~mask, f


# ------------------------------------------------------------------ every command
@pytest.mark.parametrize("args,needles", [
    (["presets", "--bogus"], ["--bogus"]),
    (SIM + ["--params", "nan,0.75,0.25,0.75"], ["--params"]),
    (SIM + ["--params", "0.25,0.75"], ["--params", "4"]),
    (SIM + ["--params", "a,b"], ["--params"]),
    (SIM + ["--profile", "quintic", "--params", "1"], ["--params"]),
    (SIM + ["--model", "elastic", "--params", PARAMS], ["--model", "elastic"]),
    (SIM + ["--params", PARAMS, "--set", "links.3.length=1"], ["links.3.length"]),
    (SIM + ["--params", PARAMS, "--set", "task.start=[1,2,3]"], ["task.start"]),
    (SIM + ["--params", PARAMS, "--set", "model.grid=1e400"], ["model.grid"]),
    (SIM + ["--params", PARAMS, "--set", "links.elements=99999999999999999999999"],
     ["links.1.elements"]),
    (["simulate", "--config", "no-such.toml", "--params", PARAMS], ["--config"]),
    (["plan", "--preset", "paper-table3", "--objective", "dlcc", "--workers", "0"],
     ["--workers"]),
    (["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget", "0"],
     ["--budget"]),
    (["plan", "--preset", "paper-table3", "--objective", "dlcc", "--profile", "quintic"],
     ["--profile"]),
    (["compare", "--preset", "paper-table3", "--objective", "dlcc", "--seeds", "0"],
     ["--seeds"]),
    (["reproduce", "--workers", "0"], ["--workers"]),
    (["reproduce", "--optimizer", "xx"], ["--optimizer"]),
    (["reproduce", "--seed", "-2"], ["--seed"]),
    (["reproduce", "--set", "links.length=nan"], ["links.1.length"]),
])
def test_every_command_rejects_bad_inputs_cleanly(args, needles, tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = run(args + ["--out", out] if args[0] != "presets" else args, capsys)
    clean_error(code, err, *needles)
    assert not out.exists()


def test_bad_config_file_is_named_as_given(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("x")
    code, _, err = run(["simulate", "--config", bad, "--params", PARAMS, "--out",
                        tmp_path / "o"], capsys)
    clean_error(code, err, f"--config {bad}", "not valid TOML")


# ------------------------------------------------------------------ structure
def test_flexible_models_do_not_import_the_model_registry_module():
    """The model protocol lives below the models: no import cycle (issue 9, item 5)."""
    code = ("import sys, flexarm.dynamics.flexible as f; "
            "assert 'flexarm.models' not in sys.modules, 'flexible imports flexarm.models'; "
            "from flexarm.dynamics.protocol import MODELS; "
            "assert {'small', 'large'} <= set(MODELS)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    subprocess.run([sys.executable, "-c", code], check=True, env=env)
    from flexarm.dynamics import protocol
    from flexarm.models import Model, Response, Trajectory, get_model

    assert (Trajectory, Response, Model) == (protocol.Trajectory, protocol.Response,
                                             protocol.Model)
    assert isinstance(get_model("small"), Model)


@pytest.mark.parametrize("objective,kw,match", [
    ("dlcc", {"duration": 1e308}, "duration = 1e\\+308: must have a magnitude of at most"),
    ("dlcc", {"duration": float("nan")}, "duration = nan: must be a finite number"),
    ("dlcc", {"duration": 0.0}, "duration = 0.0: must be a positive number"),
    ("min-time", {"payload": float("inf")}, "payload = inf: must be a finite number"),
    ("min-time", {"payload": -1.0}, "payload = -1.0: must be zero or positive"),
])
def test_library_plan_rejects_what_the_config_rejects(objective, kw, match):
    """plan() from Python checks T and the payload as the config and the command line do
    (before: duration=1e308 overflowed inside the rigid dynamics)."""
    from flexarm.planning import plan

    with pytest.raises(ConfigError, match=match):
        plan(cfg.load_preset("paper-table3"), objective, "trapezoid", budget=5, seed=0, **kw)
