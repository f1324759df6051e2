"""End-to-end tests of `flexarm plan` and `flexarm compare` (small budgets)."""

import json

import numpy as np
import pytest

from flexarm import kinematics
from flexarm.cli import main
from flexarm.config import load_preset
from flexarm.dynamics import rigid
from flexarm.models import Trajectory
from flexarm.profiles import get_profile


def run(args, capsys):
    code = main(args)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_plan_dlcc_rigid_writes_consistent_files(tmp_path, capsys):
    out = tmp_path / "p"
    code, stdout, err = run(["plan", "--preset", "paper-table3", "--objective", "dlcc",
                             "--model", "rigid", "--budget", "150", "--seed", "3",
                             "--out", str(out)], capsys)
    assert code == 0, err
    res = json.loads((out / "result.json").read_text())
    for key in ("objective", "value", "unit", "x", "feasible", "margins", "nfev", "wall_s"):
        assert key in res
    assert res["objective"] == "dlcc" and res["unit"] == "kg" and res["feasible"]
    assert len(res["x"]) == 4 and res["nfev"] == 150
    # independent re-check: the optimal motion with m_tip = value meets tau_max, and a
    # slightly heavier payload does not
    sc = load_preset("paper-table3")
    q0 = kinematics.inverse(sc.arm.lengths, sc.task.start, 1)
    q1 = kinematics.inverse(sc.arm.lengths, sc.task.goal, 1)
    traj = Trajectory.from_profile(get_profile("trapezoid", 2), res["x"], q0, q1, 2.0, 20001)
    tau = rigid.inverse_dynamics(sc.arm, traj.q, traj.dq, traj.ddq, payload_mass=res["value"])
    assert np.abs(tau).max() <= 230.0 * (1 + 1e-3)
    tau_heavy = rigid.inverse_dynamics(sc.arm, traj.q, traj.dq, traj.ddq,
                                       payload_mass=res["value"] * 1.01)
    assert np.abs(tau_heavy).max() > 230.0
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert data[-1, 0] == pytest.approx(2.0)
    for f in ("config.toml", "convergence.png", "torques.png", "summary.txt"):
        assert (out / f).exists(), f
    assert "DLCC" in stdout


def test_plan_min_time_rigid(tmp_path, capsys):
    out = tmp_path / "t"
    code, _, err = run(["plan", "--preset", "paper-table3", "--objective", "min-time",
                        "--model", "rigid", "--payload", "1.5", "--budget", "100",
                        "--optimizer", "hs", "--no-plots", "-q", "--out", str(out)], capsys)
    assert code == 0, err
    res = json.loads((out / "result.json").read_text())
    assert res["unit"] == "s" and res["feasible"]
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert data[-1, 0] == pytest.approx(res["value"])
    assert np.abs(data[:, 7:9]).max() <= 230 * (1 + 1e-3)
    assert np.abs(data[:, 3:5]).max() <= 3 * (1 + 1e-3)


def test_plan_same_seed_same_answer(tmp_path, capsys):
    vals = []
    for k in range(2):
        out = tmp_path / f"s{k}"
        assert run(["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget",
                    "60", "--optimizer", "hs", "--seed", "7", "--no-plots", "-q",
                    "--out", str(out)], capsys)[0] == 0
        vals.append(json.loads((out / "result.json").read_text())["x"])
    assert vals[0] == vals[1]


def test_compare_writes_table(tmp_path, capsys):
    out = tmp_path / "c"
    code, stdout, err = run(["compare", "--preset", "paper-table3", "--objective", "dlcc",
                             "--optimizers", "hs,random", "--seeds", "2", "--budget", "40",
                             "--out", str(out)], capsys)
    assert code == 0, err
    rows = (out / "compare.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[0].startswith("optimizer,")
    info = json.loads((out / "compare.json").read_text())
    for row in info["rows"]:
        assert row["best"] >= row["median"] >= row["worst"]     # dlcc: larger is better
    assert (out / "convergence.png").exists() and (out / "config.toml").exists()


@pytest.mark.parametrize("args,needle", [
    (["plan", "--preset", "paper-table3", "--objective", "dlcc", "--payload", "2",
      "--out", "X"], "--payload"),
    (["plan", "--preset", "paper-table3", "--objective", "dlcc", "--optimizer", "pso",
      "--out", "X"], "pso"),
    (["plan", "--preset", "paper-table3", "--objective", "min-time", "--duration", "1",
      "--out", "X"], "--duration"),
    (["plan", "--preset", "paper-table3", "--objective", "dlcc", "--budget", "0",
      "--out", "X"], "--budget"),
    (["plan", "--preset", "paper-table3", "--objective", "dlcc", "--resume", "nothere"],
     "--resume"),
    (["plan", "--preset", "paper-table3", "--objective", "fastest", "--out", "X"],
     "fastest"),
    (["compare", "--preset", "paper-table3", "--objective", "dlcc", "--optimizers", "hs,zz",
      "--out", "X"], "zz"),
])
def test_plan_user_errors(tmp_path, capsys, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(args, capsys)
    assert code == 2 and needle in err and "Traceback" not in err
    assert err.strip().count("\n") == 0
    assert list(tmp_path.iterdir()) == []


THREE_LINKS = """
name = "three-link"
[[links]]
length = 0.5
area = 2.5e-3
density = 2700.0
second_moment = 5.2e-7
youngs_modulus = 7.0e10
shear_modulus = 2.6e10
[[links]]
length = 0.4
area = 2.0e-3
density = 2700.0
second_moment = 3e-7
youngs_modulus = 7.0e10
shear_modulus = 2.6e10
[[links]]
length = 0.3
area = 1.5e-3
density = 2700.0
second_moment = 1e-7
youngs_modulus = 7.0e10
shear_modulus = 2.6e10
[payload]
mass = 0.5
[limits]
velocity = 3.0
acceleration = 10.0
torque = [120.0, 60.0, 30.0]
[task]
start = [0.9, 0.2]
goal = [0.3, 0.8]
duration = 1.5
"""


def test_three_link_arm_plans_and_simulates(tmp_path, capsys):
    cfg_file = tmp_path / "three.toml"
    cfg_file.write_text(THREE_LINKS)
    out = tmp_path / "p3"
    code, _, err = run(["plan", "--config", str(cfg_file), "--objective", "dlcc",
                        "--budget", "200", "--no-plots", "-q", "--out", str(out)], capsys)
    assert code == 0, err
    res = json.loads((out / "result.json").read_text())
    assert len(res["x"]) == 6 and res["feasible"]
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    # tip columns follow 4 blocks of 3 joints: start and goal reached by the rigid chain
    np.testing.assert_allclose(data[0, 13:15], [0.9, 0.2], atol=1e-9)
    np.testing.assert_allclose(data[-1, 13:15], [0.3, 0.8], atol=1e-9)
    sim = tmp_path / "s3"
    code, _, err = run(["simulate", "--config", str(cfg_file), "--model", "small", "--params",
                        ",".join(f"{v}" for v in res["x"]), "--no-plots", "-q",
                        "--out", str(sim)], capsys)
    assert code == 0, err
    head = (sim / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert head[-5:] == ["defl1", "defl2", "defl3", "rigid_tip_x", "rigid_tip_z"]


def test_plan_optimizer_settings(tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = run(["plan", "--preset", "paper-table3", "--objective", "dlcc",
                        "--optimizer", "hs", "--opt", "bw=0.01", "--opt", "batch_size=5",
                        "--budget", "60", "--no-plots", "-q", "--out", str(out)], capsys)
    assert code == 0, err
    settings = json.loads((out / "result.json").read_text())["settings"]["optimizer_settings"]
    assert settings["bw"] == 0.01 and settings["batch_size"] == 5
    code, _, err = run(["plan", "--preset", "paper-table3", "--objective", "dlcc",
                        "--optimizer", "hs", "--opt", "bw=7", "--out", str(tmp_path / "x")],
                       capsys)
    assert code == 2 and "bw" in err and not (tmp_path / "x").exists()
