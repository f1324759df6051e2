"""Bad inputs of simulate, plan, sweep and pareto (issue 22, part 10): each test failed
before its fix."""

from __future__ import annotations

import pytest

from flexarm import io
from flexarm.cli import main
from flexarm.errors import ConfigError

SIM = ["simulate", "--preset", "paper-table3", "--model", "rigid", "--no-plots", "-q"]
PARAMS = ["--params", "0.25,0.75,0.25,0.75"]
LONG = "x" * 300


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


# ----------------------------------------------------------------------------- 3. tracebacks
@pytest.mark.parametrize("value", ["1e300", "-1e300", "1e16"])
def test_simulate_torques_beyond_the_config_bound_are_refused(tmp_path, capsys, value):
    # before: AttributeError in the rigid forward simulation ('list' has no 'size')
    csv = tmp_path / "t.csv"
    csv.write_text(f"t,tau1,tau2\n0,0,0\n0.5,0,{value}\n1,0,0\n")
    out = tmp_path / "s"
    assert main(SIM + ["--torques", str(csv), "--out", str(out)]) == 2
    err = _err(capsys)
    assert f"--torques {csv}" in err and "row 2" in err and "tau2" in err and "1e+15" in err
    assert not out.exists()


def test_simulate_torques_at_the_config_bound_still_run(tmp_path, capsys):
    csv = tmp_path / "t.csv"
    csv.write_text("t,tau1,tau2\n0,0,0\n0.5,1e15,0\n1,0,0\n")
    assert main(SIM + ["--torques", str(csv), "--out", str(tmp_path / "s")]) == 2
    assert "diverged" in _err(capsys)  # a simulation error, not a refused input


@pytest.mark.parametrize("args", [
    SIM + PARAMS + ["--out", LONG],
    SIM + PARAMS + ["--out", f"{LONG}/inner"],
    SIM + PARAMS + ["--out", "x" * 240],          # fits NAME_MAX, not its staging name
    ["plan", "--preset", "paper-table3", "--model", "rigid", "--objective", "dlcc",
     "--out", LONG],
    ["plan", "--preset", "paper-table3", "--model", "rigid", "--objective", "dlcc",
     "--resume", LONG],
    ["bound", "--preset", "paper-table3", "--objective", "dlcc", "--out", LONG],
    ["sweep", "--preset", "paper-table3", "--model", "rigid", "--simulate", *PARAMS,
     "--vary", "duration=1.5,2", "--out", LONG],
    ["sweep", "--preset", "paper-table3", "--model", "rigid", "--simulate", *PARAMS,
     "--vary", "duration=1.5,2", "--resume", LONG],
    ["pareto", "--preset", "paper-table3", "--model", "rigid", "--payloads", "1,2",
     "--out", LONG],
])
def test_out_name_longer_than_name_max_is_a_user_error(tmp_path, capsys, monkeypatch, args):
    # before: OSError [Errno 36] File name too long, with a traceback
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = _err(capsys)
    assert "bytes long" in err and "255" in err and ("--out" in err or "--resume" in err)
    assert "(300 characters)" in err or "(240 characters)" in err  # the name, shortened
    assert list(tmp_path.iterdir()) == []


def test_longest_allowed_out_name_is_written(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    name = "y" * (255 - io.STAGE_EXTRA)
    assert main(SIM + PARAMS + ["--out", name]) == 0
    assert (tmp_path / name / "result.json").is_file()
    with pytest.raises(ConfigError, match="at most 237"):
        io.check_output_dir(name + "y")


# ----------------------------------------------------------------------------- 6. messages
def test_messages_show_numpy_scalars_as_plain_values():
    # before (numpy 2): "tau1 = np.float64(nan) is not a finite number"
    import numpy as np

    from flexarm.errors import InfeasibleTaskError, SimulationError

    exc = ConfigError("--torques t.csv", np.float64("nan"),
                      "tau1 = np.float64(nan) is not a finite number; np.int64(3) rows, "
                      "np.True_, np.float32(1.5)")
    text = str(exc)
    assert text == ("--torques t.csv = nan: tau1 = nan is not a finite number; 3 rows, True, "
                    "1.5")
    assert str(ConfigError("x", np.array([1.0, np.nan]), "ok")) == "x = [1.0, nan]: ok"
    assert str(ConfigError("x", np.int64(2), "ok")) == "x = 2: ok"
    assert str(SimulationError("diverged at np.float64(0.5)", np.float64(1))) == \
        "diverged at 0.5 (at t = 1 s)"
    assert "np." not in str(InfeasibleTaskError("T = np.float64(inf)"))


def test_cli_prints_plain_values(tmp_path, capsys, monkeypatch):
    import numpy as np

    import flexarm.cli as cli_mod

    def boom(*a, **k):
        raise ConfigError("--duration", np.float64("nan"), f"got {np.float64('nan')!r}"
                          " (np.float64(nan))")

    monkeypatch.setattr(cli_mod, "_load_scenario", boom)
    assert main(SIM + PARAMS + ["--out", str(tmp_path / "s")]) == 2
    err = _err(capsys)
    assert "np." not in err and "--duration = nan" in err
