"""Motor limits and joint friction (issue 24, items 3 and 4): the torque-speed and power
margins against a brute-force scan, friction against hand computation, DLCC under them."""

import math

import numpy as np
import pytest

from flexarm.arm import Arm, Joints, Limits, Link
from flexarm.cli import main
from flexarm.config import load_preset
from flexarm.dynamics import rigid
from flexarm.dynamics.protocol import Trajectory
from flexarm.errors import ConfigError
from flexarm.models import get_model
from flexarm.planning import make
from flexarm.planning.problems import joint_endpoints
from flexarm.profiles import get_profile
from flexarm.simulation import simulate

TABLE = [[0.0, 300.0], [1.5, 260.0], [4.0, 0.0]]        # joint 1: a measured curve
LINE = [280.0, 5.0]                                      # joint 2: stall 280 N m, 5 rad/s
SETS = [("limits.torque_speed", [TABLE, LINE]), ("limits.power", [250.0, 150.0]),
        ("joints.viscous", [2.0, 1.0]), ("joints.coulomb", [3.0, 2.0])]
X = np.array([0.2, 0.7, 0.3, 0.6])


def envelope_by_hand(speed, table):
    """Piecewise-linear envelope, one segment at a time (no np.interp)."""
    out = np.full(speed.shape, table[-1][1], dtype=float)
    for (s0, t0), (s1, t1) in zip(table[:-1], table[1:], strict=True):
        inside = (speed >= s0) & (speed <= s1)
        out[inside] = t0 + (t1 - t0) * (speed[inside] - s0) / (s1 - s0)
    return out


def friction_by_hand(dq, b, c, w=0.01):
    return b * dq + c * np.tanh(dq / w)


def brute_force(sc, x, T, mass, n=200_001):
    """Motor torque and rates of the exact motion on n uniform samples."""
    q0, q1 = joint_endpoints(sc)
    pp = get_profile("trapezoid", 2).pieces(x[None], q0, q1)
    t = np.linspace(0.0, T, n)
    q, dq, ddq = (a[0] for a in pp.evaluate(t[None] / T))
    dq, ddq = dq / T, ddq / T**2
    arm = sc.arm.with_payload(mass)
    tau0 = rigid.inverse_dynamics(arm, q, dq, ddq)
    tau = tau0 + np.stack([friction_by_hand(dq[:, j], (2.0, 1.0)[j], (3.0, 2.0)[j])
                           for j in range(2)], -1)
    return t, q, dq, ddq, tau


def test_torque_speed_and_power_margins_match_a_brute_force_scan():
    sc = load_preset("paper-table3", SETS)
    res = simulate(sc, "trapezoid", X)
    got = {m.name: m for m in res.margins}
    t, q, dq, _, tau = brute_force(sc, X, sc.task.duration, 0.0)
    env = np.stack([envelope_by_hand(np.abs(dq[:, 0]), TABLE),
                    envelope_by_hand(np.abs(dq[:, 1]), [[0, LINE[0]], [LINE[1], 0]])], -1)
    stall = np.array([300.0, 280.0])
    ts = (env - np.abs(tau)) / stall
    k, j = np.unravel_index(np.argmin(ts), ts.shape)
    m = got["torque_speed"]
    # the run's adapted grid against 2e5 uniform samples: within the 0.1 % of the grid
    # refinement study (constraints module docstring), at the same place
    assert m.value == pytest.approx(ts[k, j], abs=1e-3)
    assert m.joint == j + 1 and abs(m.time - t[k]) < 0.01
    assert m.unit == "N m" and m.limit == pytest.approx(env[k, j], rel=2e-3)
    p = np.abs(tau * dq) / np.array([250.0, 150.0])
    k, j = np.unravel_index(np.argmax(p), p.shape)
    m = got["power"]
    assert m.value == pytest.approx(1 - p[k, j], abs=1e-3)
    assert m.joint == j + 1 and abs(m.time - t[k]) < 0.01 and m.unit == "W"
    # the torque margin sees the motor torque (friction included)
    r = np.abs(tau) / 230.0
    assert got["torque"].value == pytest.approx(1 - r.max(), abs=1e-3)


def test_friction_against_hand_computation_rigid_and_flexible():
    link = Link(length=1.0, area=1e-3, density=2700.0, second_moment=1e-8,
                youngs_modulus=7e10, shear_modulus=2.6e10, elements=2)
    joints = Joints(viscous=(2.0,), coulomb=(3.0,))
    arm = Arm(links=(link,), limits=Limits((3.0,), (10.0,), (230.0,)), gravity=0.0,
              joints=joints)
    t = np.linspace(0.0, 1.0, 101)
    for v in (0.5, 0.005, -0.02):
        traj = Trajectory(t=t, q=(v * t)[:, None], dq=np.full((101, 1), v),
                          ddq=np.zeros((101, 1)))
        tau = get_model("rigid").prescribed(arm, traj).tau
        # one link, constant rate, no gravity: the link needs no torque; friction only
        np.testing.assert_allclose(tau[:, 0], 2.0 * v + 3.0 * math.tanh(v / 0.01),
                                   rtol=1e-13, atol=1e-13)
    assert 2.0 * 0.005 + 3.0 * math.tanh(0.5) == pytest.approx(1.3963514718, rel=1e-9)
    # flexible model: the same friction on top of its joint torque
    traj = Trajectory(t=t, q=(0.3 * t**2)[:, None], dq=(0.6 * t)[:, None],
                      ddq=np.full((101, 1), 0.6))
    small = get_model("small")
    plain = small.prescribed(Arm(links=(link,), limits=arm.limits, gravity=0.0), traj)
    rough = small.prescribed(arm, traj)
    np.testing.assert_allclose(rough.tau - plain.tau,
                               friction_by_hand(traj.dq, 2.0, 3.0), rtol=1e-12, atol=1e-12)


def test_dlcc_under_motor_limits_matches_the_brute_force_mass():
    """m* of one design: the search against the largest m for which every sample meets
    |tau_0 + m tau_1| <= min(tau_max, tau_env(|qdot|), P / |qdot|) (linear in m)."""
    sc = load_preset("paper-table3", SETS)
    pb = make(sc, "dlcc", "trapezoid")
    assert not pb.closed_form and pb.con_names[-2:] == ("torque_speed", "power")
    F, G = pb.evaluate(X[None])
    c = pb.candidate(X)
    T = sc.task.duration
    _, _, dq, _, tau0 = brute_force(sc, X, T, 0.0)
    tau1 = brute_force(sc, X, T, 1.0)[4] - tau0
    env = np.stack([envelope_by_hand(np.abs(dq[:, 0]), TABLE),
                    envelope_by_hand(np.abs(dq[:, 1]), [[0, LINE[0]], [LINE[1], 0]])], -1)
    with np.errstate(divide="ignore"):
        lim = np.minimum(np.minimum(230.0, env), np.array([250.0, 150.0]) / np.abs(dq))
    up = np.where(tau1 > 0, (lim - tau0) / tau1, (-lim - tau0) / tau1)
    m_brute = up.min()
    assert -F[0] == pytest.approx(m_brute, rel=2e-3)
    assert c.feasible and c.value == pytest.approx(-F[0])
    assert min(m.value for m in c.margins if m.name in pb.con_names) == \
        pytest.approx(0.0, abs=2e-3)


def test_min_time_under_motor_limits_is_feasible_and_binding():
    sc = load_preset("paper-table3", SETS)
    pb = make(sc, "min-time", "trapezoid", payload=2.0)
    c = pb.candidate(X)
    assert c.feasible
    binding = min(c.margins, key=lambda m: m.value if m.name in pb.con_names else np.inf)
    assert binding.value == pytest.approx(0.0, abs=2e-3)
    # a little faster is infeasible
    resp = pb.simulate(X, c.duration * 0.99, 2.0)
    assert pb.phi_of(resp, c.duration * 0.99, 2.0) < 0


@pytest.mark.parametrize("sets, text", [
    ([("limits.torque_speed", [[[0, 300], [5, 100], [4, 0]], LINE])],
     "speeds must increase strictly: 4 rad/s after 5 rad/s"),
    ([("limits.torque_speed", [[[1, 300], [5, 0]], LINE])], "the first speed must be 0"),
    ([("limits.torque_speed", [-5, 3])], "must be a positive number"),
    ([("limits.power", -1)], "must be a positive number"),
    ([("joints.viscous", [1.0, -2.0])], "must be zero or positive"),
    ([("joints.coulomb_width", 0)], "must be a positive number"),
    ([("joints.name", ["a", "a"])], "must be distinct"),
])
def test_bad_motor_inputs(sets, text, capsys, tmp_path):
    with pytest.raises(ConfigError, match=text):
        load_preset("paper-table3", sets)
    import json
    argv = ["simulate", "--preset", "paper-table3", "--params", "0.2,0.7,0.3,0.6",
            "--out", str(tmp_path / "o")]
    for key, value in sets:
        argv += ["--set", f"{key}={json.dumps(value)}"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert text in err and err.count("\n") == 1 and not (tmp_path / "o").exists()


def test_open_loop_with_friction_is_refused(tmp_path):
    sc = load_preset("paper-table3", [("joints.viscous", 1.0)])
    from flexarm.simulation import TorqueTable

    with pytest.raises(ConfigError, match="does not model joint friction"):
        simulate(sc, torques=TorqueTable(t=[0.0, 1.0], tau=[[0.0, 0.0], [0.0, 0.0]]))
