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
