"""Rigid links on elastic joints, Spong's model (issue 24, item 1): the closed-form joint
frequency and an independent SymPy Lagrangian integrated by scipy."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from flexarm.arm import Arm, Joints, Limits, Link, Payload
from flexarm.dynamics.elastic import static_link_angles
from flexarm.dynamics.protocol import Trajectory
from flexarm.errors import ConfigError
from flexarm.models import get_model


def rod(length, mass):
    area = 1e-3
    return Link(length=length, area=area, density=mass / (area * length), second_moment=1e-8,
                youngs_modulus=7e10, shear_modulus=2.6e10)


def quintic(t, T, d):
    """Rest-to-rest quintic of amplitude d over [0, T], held after; q, q', q''."""
    s = np.clip(t / T, 0.0, 1.0)
    q = d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    v = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    a = d * (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return q, np.where(t < T, v, 0.0), np.where(t < T, a, 0.0)


def test_single_joint_free_vibration_matches_sqrt_k_over_J():
    """Horizontal plane, motor held after a quick move: the link rings at sqrt(k / J_link),
    J_link = m l^2 / 3 about the joint (closed form), to 0.5 % (it comes to ~1e-5)."""
    mass, length, k = 3.0, 1.2, 2.0e4
    arm = Arm(links=(rod(length, mass),), limits=Limits((3.0,), (10.0,), (230.0,)),
              gravity=0.0, joints=Joints(stiffness=(k,)))
    t = np.arange(0, 1.2 + 1e-12, 5e-4)
    q, v, a = (x[:, None] for x in quintic(t, 0.05, 0.1))
    resp = get_model("rigid").prescribed(arm, Trajectory(t=t, q=q, dq=v, ddq=a))
    assert resp.info["elastic_joints"]
    delta = (resp.qlink - resp.q)[:, 0]
    hold = t > 0.1
    tt, dd = t[hold], delta[hold]
    cross = np.nonzero(np.sign(dd[:-1]) != np.sign(dd[1:]))[0]
    tz = tt[cross] - dd[cross] * (tt[cross + 1] - tt[cross]) / (dd[cross + 1] - dd[cross])
    period = 2 * np.mean(np.diff(tz))
    omega_closed = np.sqrt(k / (mass * length**2 / 3))
    assert cross.size > 20
    assert 2 * np.pi / period == pytest.approx(omega_closed, rel=5e-3)
    assert 2 * np.pi / period == pytest.approx(omega_closed, rel=1e-4)    # what it does
    # no damping: the spring and link energy is conserved during the hold
    e = resp.energy["kinetic"][hold] + resp.energy["strain"][hold]
    assert np.ptp(e) <= 1e-6 * e.mean()


def lagrangian_reference(arm, T, d, t_eval):
    """2 rigid rods on elastic joints by a SymPy Lagrangian, integrated by scipy LSODA."""
    th = sp.symbols("th1 th2")
    w = sp.symbols("w1 w2")
    acc = sp.symbols("a1 a2")
    qm = sp.symbols("qm1 qm2")
    vm = sp.symbols("vm1 vm2")
    (l1, l2), (m1, m2) = arm.lengths, arm.masses
    mt, it, g = arm.payload.mass, arm.payload.inertia, arm.gravity
    k, dmp, _ = arm.joints.elastic_arrays(2)
    tsym = sp.Symbol("t")
    f = [sp.Function(f"f{i}")(tsym) for i in range(2)]
    p1, p2 = f[0], f[0] + f[1]
    c1 = sp.Matrix([l1 / 2 * sp.cos(p1), l1 / 2 * sp.sin(p1)])
    e1 = sp.Matrix([l1 * sp.cos(p1), l1 * sp.sin(p1)])
    c2 = e1 + sp.Matrix([l2 / 2 * sp.cos(p2), l2 / 2 * sp.sin(p2)])
    e2 = e1 + sp.Matrix([l2 * sp.cos(p2), l2 * sp.sin(p2)])

    def ke(mass, pos, inertia, phi):
        v = pos.diff(tsym)
        return mass * (v.T * v)[0] / 2 + inertia * phi.diff(tsym) ** 2 / 2

    K = ke(m1, c1, m1 * l1**2 / 12, p1) + ke(m2, c2, m2 * l2**2 / 12, p2) + ke(mt, e2, it, p2)
    V = g * (m1 * c1[1] + m2 * c2[1] + mt * e2[1])
    L = K - V
    subs = {}
    for i in range(2):
        subs[f[i].diff(tsym, 2)] = acc[i]
    for i in range(2):
        subs[f[i].diff(tsym)] = w[i]
    for i in range(2):
        subs[f[i]] = th[i]
    eqs = []
    for i in range(2):
        e = sp.diff(L.diff(f[i].diff(tsym)), tsym) - L.diff(f[i])
        force = k[i] * (qm[i] - th[i]) + dmp[i] * (vm[i] - w[i])
        eqs.append(sp.expand((e - force).subs(subs)))
    M = sp.Matrix(2, 2, lambda i, j: eqs[i].coeff(acc[j]))
    rest = sp.Matrix([eqs[i].subs({acc[0]: 0, acc[1]: 0}) for i in range(2)])
    Mf = sp.lambdify((th,), M, "numpy")
    rf = sp.lambdify((th, w, qm, vm), rest, "numpy")

    def motor(time):
        q, v, _ = quintic(np.array(time), T, d)       # shapes (2,)
        return arm_q0 + q, v

    def rhs(time, y):
        qq, vv = motor(time)
        return np.concatenate([y[2:], np.linalg.solve(np.array(Mf(y[:2]), float),
                                                      -np.array(rf(y[:2], y[2:], qq, vv),
                                                                float).ravel())])

    arm_q0 = ARM_Q0
    y0 = np.concatenate([static_link_angles(arm, arm_q0), [0.0, 0.0]])
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), y0, t_eval=t_eval, method="LSODA",
                    rtol=1e-11, atol=1e-12)
    assert sol.success
    return sol.y[:2].T, sol.y[2:].T


ARM_Q0 = np.array([-0.9, 1.3])


def test_two_link_arm_matches_a_sympy_lagrangian():
    joints = Joints(stiffness=(8e3, 5e3), damping=(4.0, 2.0), motor_inertia=(0.3, 0.1))
    arm = Arm(links=(rod(0.5, 4.0), rod(0.8, 2.5)), limits=Limits((3, 3), (10, 10), (230, 230)),
              payload=Payload(mass=0.7, inertia=0.02), gravity=9.81, joints=joints)
    T, d = 0.5, np.array([0.8, -0.6])
    t = np.arange(0.0, 0.6 + 1e-12, 1e-3)
    q, v, a = quintic(t[:, None], T, d)
    q = q + ARM_Q0
    resp = get_model("rigid").prescribed(arm, Trajectory(t=t, q=q, dq=v, ddq=a))
    th_ref, w_ref = lagrangian_reference(arm, T, d, t)
    np.testing.assert_allclose(resp.qlink, th_ref, rtol=0, atol=2e-8)
    # the motor torque from the reference's link motion, by hand
    k, dm, jm = (np.array(x) for x in ((8e3, 5e3), (4.0, 2.0), (0.3, 0.1)))
    tau_ref = jm * a + k * (q - th_ref) + dm * (v - w_ref)
    np.testing.assert_allclose(resp.tau, tau_ref, rtol=0, atol=2e-4 * np.abs(tau_ref).max())
    assert np.abs(q - th_ref).max() > 1e-3         # the joints do deflect
    # at rest at the start the motors hold gravity through the springs
    np.testing.assert_allclose(resp.tau[0], k * (q[0] - th_ref[0]), rtol=1e-9)


def test_bad_elastic_inputs():
    with pytest.raises(ConfigError, match="joints.stiffness\\[0\\] = -1.0: must be a positive"):
        Joints(stiffness=(-1.0,))
    with pytest.raises(ConfigError, match="needs joints.stiffness"):
        Joints(damping=(1.0,))
    with pytest.raises(ConfigError, match="must have 2 entries"):
        Arm(links=(rod(0.5, 1), rod(0.5, 1)), limits=Limits((3, 3), (10, 10), (230, 230)),
            joints=Joints(stiffness=(1e4,)))


def test_simulate_writes_the_link_side_and_simulates_the_hold(tmp_path):
    from flexarm import io
    from flexarm.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--preset", "paper-table3", "--params", "0.2,0.7,0.3,0.6",
                 "--set", "joints.stiffness=2e4", "--set", "task.settle_time=0.3",
                 "--set", "model.grid=201", "--no-plots", "-q", "--out", str(out)]) == 0
    header, data = io.read_timeseries(out / "timeseries.csv")
    for c in ("qlink1", "qlink2", "spring1", "spring2"):
        assert c in header
    col = {h: data[:, i] for i, h in enumerate(header)}
    np.testing.assert_allclose(col["spring1"], col["q1"] - col["qlink1"], atol=2e-9)
    import json

    res = json.loads((out / "result.json").read_text())
    assert res["hold"]["hold_simulated"] is True
    assert res["hold"]["residual_amplitude"] > 0                 # the joints ring on
    # the torque is the spring's: k (q - qlink) at rest at the start (motor inertia 0)
    np.testing.assert_allclose(col["tau1"][0], 2e4 * col["spring1"][0], rtol=1e-6)


def test_the_compiled_chain_matches_the_batched_rnea():
    from flexarm.dynamics import rigid
    from flexarm.dynamics.elastic import chain_mass_bias

    arm = Arm(links=(rod(0.5, 4.0), rod(0.8, 2.5), rod(0.3, 1.0)),
              limits=Limits((3,) * 3, (10,) * 3, (230,) * 3),
              payload=Payload(mass=0.7, inertia=0.02), gravity=9.81)
    rng = np.random.default_rng(4)
    for _ in range(5):
        th, w = rng.normal(size=3), rng.normal(size=3)
        h, M = rigid._bias_and_mass(arm, th, w)
        M2, h2 = chain_mass_bias(th, w, arm.lengths, arm.masses, 9.81, 0.7, 0.02)
        np.testing.assert_allclose(M2, M, rtol=0, atol=1e-12)
        np.testing.assert_allclose(h2, h, rtol=0, atol=1e-12)
