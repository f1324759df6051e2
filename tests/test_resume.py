"""`flexarm plan --resume` refuses a different problem and any unusable checkpoint (issue 9.2).

Every case goes through :func:`flexarm.cli.main` and checks the exit code and
the one-line message; rigid runs with a small budget keep this fast.
"""

import json

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.optim.checkpoint import CHECKPOINT_NAME

BASE = ["plan", "--preset", "paper-table3", "--objective", "dlcc", "--model", "rigid",
        "--no-plots", "-q"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished 200-evaluation DE run (checkpoint written at the end)."""
    d = tmp_path_factory.mktemp("resume") / "run"
    assert main(BASE + ["--budget", "200", "--out", str(d)]) == 0
    assert (d / ".checkpoint" / CHECKPOINT_NAME).is_file()
    return d


def _err_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0] and "aborted" not in err[0]
    return err[0]


@pytest.mark.parametrize("extra, expect", [
    (["--seed", "1"], "the checkpoint is for seed 0, this run asks seed 1"),
    (["--profile", "spline"], "the checkpoint is for profile trapezoid, this run asks profile "
                              "spline"),
    (["--set", "limits.torque=100"], "scenario.limits.torque [230.0, 230.0], this run asks "
                                     "scenario.limits.torque [100.0, 100.0]"),
    (["--optimizer", "hs"], "the checkpoint is for optimizer de, this run asks optimizer hs"),
    (["--opt", "popsize=10"], "settings.popsize 15, this run asks settings.popsize 10"),
    (["--duration", "1.5"], "the checkpoint is for duration 2.0, this run asks duration 1.5"),
])
def test_resume_refuses_a_different_run(run_dir, capsys, extra, expect):
    before = (run_dir / "result.json").read_bytes()
    rc = main(BASE + ["--budget", "300", "--resume", str(run_dir)] + extra)
    line = _err_line(capsys)
    assert rc == 2
    assert line.startswith(f"flexarm: error: --resume {run_dir}: ") and expect in line, line
    assert (run_dir / "result.json").read_bytes() == before  # nothing rewritten


def test_resume_refuses_another_preset_and_objective(run_dir, capsys):
    args = ["plan", "--preset", "paper-table2", "--objective", "dlcc", "--model", "rigid",
            "--no-plots", "-q", "--budget", "300", "--resume", str(run_dir)]
    assert main(args) == 2
    assert "the checkpoint is for" in _err_line(capsys)
    args = [a if a != "dlcc" else "min-time" for a in BASE]
    assert main(args + ["--budget", "300", "--resume", str(run_dir)]) == 2
    assert "the checkpoint is for objective dlcc, this run asks objective min-time" in \
        _err_line(capsys)


def test_resume_with_a_larger_budget_equals_the_uninterrupted_run(run_dir, tmp_path):
    import shutil

    d = tmp_path / "cont"
    shutil.copytree(run_dir, d)
    assert main(BASE + ["--budget", "400", "--resume", str(d)]) == 0
    assert main(BASE + ["--budget", "400", "--out", str(tmp_path / "fresh")]) == 0
    a = json.loads((d / "result.json").read_text())
    b = json.loads((tmp_path / "fresh" / "result.json").read_text())
    assert a["nfev"] == b["nfev"] == 400
    assert a["x"] == b["x"] and a["value"] == b["value"]


def _corrupt(path, how):
    data = path.read_bytes()
    if how == "empty":
        path.write_bytes(b"")
    elif how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "flipped":  # bytes changed inside a stored member: zip CRC fails
        buf = bytearray(data)
        mid = len(buf) // 3
        buf[mid:mid + 8] = bytes(b ^ 0xFF for b in buf[mid:mid + 8])
        path.write_bytes(bytes(buf))
    elif how == "text":
        path.write_text("hello, I am not a checkpoint\n")
    elif how == "foreign-npz":
        with path.open("wb") as fh:
            np.savez(fh, a=np.arange(3))
    elif how == "npy":
        with path.open("wb") as fh:
            np.save(fh, np.arange(3))
    elif how == "foreign-meta":
        with path.open("wb") as fh:
            np.savez(fh, meta=np.array(json.dumps({"hello": 1})), hist_best=np.zeros(0),
                     hist_time=np.zeros(0))
    elif how == "bad-json":
        with path.open("wb") as fh:
            np.savez(fh, meta=np.array("{not json"))
    elif how == "bad-rng":
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays["meta"]))
        meta["rng_state"] = {"bit_generator": "nonsense"}
        arrays["meta"] = np.array(json.dumps(meta))
        with path.open("wb") as fh:
            np.savez(fh, **arrays)


@pytest.mark.parametrize("how, expect", [
    ("empty", "the checkpoint file is empty"),
    ("truncated", "truncated or corrupted"),
    ("flipped", "truncated or corrupted"),
    ("text", "truncated or corrupted"),
    ("foreign-npz", "not a flexarm checkpoint"),
    ("npy", "not a flexarm checkpoint"),
    ("foreign-meta", "not a flexarm checkpoint"),
    ("bad-json", "meta record is corrupted"),
    ("bad-rng", "the checkpoint is inconsistent"),
])
def test_unusable_checkpoint_is_a_one_line_error(run_dir, tmp_path, capsys, how, expect):
    import shutil

    d = tmp_path / "run"
    shutil.copytree(run_dir, d)
    _corrupt(d / ".checkpoint" / CHECKPOINT_NAME, how)
    rc = main(BASE + ["--budget", "300", "--resume", str(d)])
    line = _err_line(capsys)
    assert rc == 2 and line.startswith(f"flexarm: error: --resume {d}: ") and expect in line, \
        line


def test_resume_without_checkpoint_file(run_dir, tmp_path, capsys):
    (tmp_path / "x" / ".checkpoint").mkdir(parents=True)
    assert main(BASE + ["--resume", str(tmp_path / "x")]) == 2
    assert "holds no checkpoint" in _err_line(capsys)
