"""plan/compare/reproduce accept --workers dask[:N] and --scheduler (issue 13 item 1)."""

import json

import pytest

from flexarm.cli import main

PLAN = ["plan", "--preset", "paper-table3", "--objective", "min-time", "--model", "rigid",
        "--payload", "1.5", "--budget", "60", "--seed", "3", "--no-plots", "-q"]


def test_plan_on_a_dask_local_cluster_equals_the_serial_run(tmp_path):
    assert main(PLAN + ["--out", str(tmp_path / "serial")]) == 0
    assert main(PLAN + ["--workers", "dask:2", "--out", str(tmp_path / "dask")]) == 0
    a = json.loads((tmp_path / "serial" / "result.json").read_text())
    b = json.loads((tmp_path / "dask" / "result.json").read_text())
    assert a["x"] == b["x"] and a["value"] == b["value"]


@pytest.mark.parametrize("args,needle", [
    (["--workers", "0"], "--workers"),
    (["--workers", "many"], "--workers"),
    (["--scheduler", "127.0.0.1:8786"], "--scheduler"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "not both"),
])
def test_bad_executor_options_exit_2(tmp_path, capsys, args, needle):
    out = tmp_path / "o"
    assert main(PLAN + args + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and not out.exists()


def test_unreachable_scheduler_is_an_error_at_start_up(tmp_path, capsys):
    out = tmp_path / "o"
    # port 9 (discard) on loopback: nothing listens there
    assert main(PLAN + ["--scheduler", "tcp://127.0.0.1:9", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "scheduler" in err and "Traceback" not in err and not out.exists()
