import json

import numpy as np
import pytest

from flexarm.cli import main


def run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_presets_lists_all(capsys):
    code, out, _ = run(["presets"], capsys)
    assert code == 0
    assert out.count("\n") == 3
    assert all(n in out for n in ("paper-table3", "paper-table2", "table3-physical"))


def test_simulate_rigid_writes_files(tmp_path, capsys):
    out = tmp_path / "sim"
    code, _, err = run(["simulate", "--preset", "paper-table3", "--model", "rigid",
                        "--params", "0.25,0.75,0.25,0.75", "--payload", "1.5",
                        "--out", str(out)], capsys)
    assert code == 0, err
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[:11] == ["t", "q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "tau1", "tau2",
                           "tip_x", "tip_z"]
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    res = json.loads((out / "result.json").read_text())
    # peak torque in the JSON is the peak of the CSV column
    assert res["peak_torque"] == pytest.approx(np.abs(data[:, 7:9]).max(axis=0), rel=1e-8)
    # the tip starts and ends at the task points
    np.testing.assert_allclose(data[0, 9:11], [1.6, 0.0], atol=1e-9)
    np.testing.assert_allclose(data[-1, 9:11], [1.2, 1.2], atol=1e-9)
    assert res["scenario"]["payload"]["mass"] == 1.5
    assert (out / "config.toml").exists() and (out / "torques.png").exists()


def test_simulate_open_loop_replays_rigid_torques(tmp_path, capsys):
    a = tmp_path / "a"
    assert run(["simulate", "--preset", "paper-table3", "--params", "0.25,0.75,0.25,0.75",
                "--no-plots", "--samples", "2001", "--out", str(a)], capsys)[0] == 0
    b = tmp_path / "b"
    code, _, err = run(["simulate", "--preset", "paper-table3", "--torques",
                        str(a / "timeseries.csv"), "--no-plots", "--out", str(b)], capsys)
    assert code == 0, err
    pa = np.loadtxt(a / "timeseries.csv", delimiter=",", skiprows=1)
    pb = np.loadtxt(b / "timeseries.csv", delimiter=",", skiprows=1)
    assert np.abs(pa[:, 1:3] - pb[:, 1:3]).max() < 1e-3


@pytest.mark.parametrize("args,needle", [
    (["simulate", "--preset", "nope", "--out", "X"], "unknown preset"),
    (["simulate", "--preset", "paper-table3", "--params", "0.8,0.2,0.2,0.5", "--out", "X"],
     "za <= zb"),
    (["simulate", "--preset", "paper-table3", "--params", "0.2,0.5", "--out", "X"],
     "needs 4 values"),
    (["simulate", "--preset", "paper-table3", "--set", "task.elbow=3", "--params",
      "0.2,0.5,0.2,0.5", "--out", "X"], "task.elbow"),
    (["simulate", "--config", "missing.toml", "--params", "0.2,0.5,0.2,0.5", "--out", "X"],
     "cannot be read"),
    (["simulate", "--preset", "paper-table3", "--torques", "missing.csv", "--out", "X"],
     "cannot be read"),
    (["simulate", "--params", "0.2,0.5,0.2,0.5", "--out", "X"], "exactly one"),
    (["simulate", "--preset", "paper-table3", "--bogus"], "bogus"),
])
def test_user_errors_exit_2_one_line_no_output(tmp_path, capsys, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(args, capsys)
    assert code == 2
    assert needle in err
    assert err.strip().count("\n") == 0
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_console_script_exit_code(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "flexarm", "simulate", "--preset", "nope",
                           "--out", str(tmp_path / "x")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.startswith("flexarm: error:")
    assert not (tmp_path / "x").exists()
