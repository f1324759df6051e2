"""The flexible chain models: protocol, SymPy Lagrangian, rigid limit, energy
balance, step convergence, small vs large, static start, failures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexarm import kinematics
from flexarm.arm import Arm, Limits, Link, ModelOptions, Payload
from flexarm.config import load_preset
from flexarm.dynamics import flexible, rigid
from flexarm.dynamics.flexible import build_chain
from flexarm.errors import SimulationError
from flexarm.models import Model, Trajectory, get_model
from flexarm.profiles import Trapezoid

DESIGN = np.array([0.25, 0.75, 0.25, 0.75])


def table3(G=1.6e10, **over):
    items = [("links.shear_modulus", G)] + list(over.items())
    return load_preset("paper-table3", overrides=items)


def motion(sc, n=401, duration=None):
    arm, task = sc.arm, sc.task
    q0 = kinematics.inverse(arm.lengths, np.array(task.start), task.elbow)
    q1 = kinematics.inverse(arm.lengths, np.array(task.goal), task.elbow)
    return Trajectory.from_profile(Trapezoid(2), DESIGN, q0, q1, duration or task.duration, n)


def run(kind, sc, traj=None, **opts):
    model = get_model(replace(sc.model, kind=kind, **opts))
    return model.prescribed(sc.arm, traj if traj is not None else motion(sc))


@pytest.mark.parametrize("kind", ["small", "large"])
def test_protocol(kind):
    sc = table3()
    traj = motion(sc)
    model = get_model(replace(sc.model, kind=kind))
    assert isinstance(model, Model) and model.name == kind
    r = model.prescribed(sc.arm, traj)
    N = len(traj.t)
    assert r.tau.shape == (N, 2) and r.tip.shape == (N, 2) and r.deflection.shape == (N, 2)
    assert r.qf.shape == (N, 16)
    np.testing.assert_allclose(r.q, traj.q)
    np.testing.assert_allclose(r.rigid_tip, kinematics.forward(sc.arm.lengths, traj.q))
    np.testing.assert_allclose(r.deflection, r.qf[:, [6, 14]])
    assert {"kinetic", "strain", "gravity"} <= set(r.energy)
    assert r.info["elements"] == (4, 4) and r.info["steps"] == 2000
    # the deformed tip sits a few mm from the rigid one (link 2 sags ~3.7 mm)
    off = np.hypot(*(r.tip - r.rigid_tip).T)
    assert 1e-3 < off.max() < 2e-2
    assert np.all(np.isfinite(r.tau))


def _sympy_chain(q_num, dq_num, par):
    """M and h (velocity + gravity terms) of a 2-link, 1-element-per-link chain
    with complete kinematics, rotary inertia and a tip mass, from the Lagrangian."""
    sp = pytest.importorskip("sympy")
    x = sp.symbols("x")
    q = sp.symbols("th1 th2 w1 p1 w2 p2")
    dq = sp.symbols("dth1 dth2 dw1 dp1 dw2 dp2")
    th1, th2, w1, p1, w2, p2 = q
    l1, l2, rA, rI, mt, It, g = par

    def R(a, v):
        return sp.Matrix([sp.cos(a) * v[0] - sp.sin(a) * v[1], sp.sin(a) * v[0] + sp.cos(a) * v[1]])

    def dot(e):
        if isinstance(e, sp.MatrixBase):
            return sp.Matrix([dot(ei) for ei in e])
        return sum(sp.diff(e, qi) * dqi for qi, dqi in zip(q, dq, strict=True))

    phi2 = th1 + th2 + p1
    P1 = R(th1, [x, x / l1 * w1])
    r2 = R(th1, [l1, w1])
    P2 = r2 + R(phi2, [x, x / l2 * w2])
    tip = r2 + R(phi2, [l2, w2])
    om1 = dot(th1 + x / l1 * p1)
    om2 = dot(phi2 + x / l2 * p2)
    v1, v2, vt = dot(P1), dot(P2), dot(tip)
    T = (sp.integrate(rA / 2 * (v1.dot(v1)) + rI / 2 * om1**2, (x, 0, l1))
         + sp.integrate(rA / 2 * (v2.dot(v2)) + rI / 2 * om2**2, (x, 0, l2))
         + mt / 2 * vt.dot(vt) + It / 2 * dot(phi2 + p2) ** 2)
    V = (sp.integrate(rA * g * P1[1], (x, 0, l1)) + sp.integrate(rA * g * P2[1], (x, 0, l2))
         + mt * g * tip[1])
    subs = dict(zip(q, q_num, strict=True)) | dict(zip(dq, dq_num, strict=True))
    Tq = [sp.diff(T, a) for a in dq]
    M = np.array([[float(sp.diff(Ti, b).subs(subs)) for b in dq] for Ti in Tq])
    h = np.array([float((sum(sp.diff(Ti, qj) * dqj for qj, dqj in zip(q, dq, strict=True))
                         - sp.diff(T, qi) + sp.diff(V, qi)).subs(subs))
                  for Ti, qi in zip(Tq, q, strict=True)])
    return M, h


@pytest.mark.parametrize("kinematics_", ["complete", "paper"])
def test_mass_matrix_and_forces_against_sympy_lagrangian(kinematics_, rng):
    par = (0.4, 1.6, 7.5, 1.56e-3, 2.0, 0.3, 9.81)
    l1, l2, rA, rI, mt, It, g = par
    links = tuple(Link(length=length, area=1.0, density=rA, second_moment=rI / rA,
                       youngs_modulus=1e9, shear_modulus=1e9, elements=1) for length in (l1, l2))
    arm = Arm(links=links, limits=Limits((3, 3), (10, 10), (230, 230)),
              payload=Payload(mass=mt, inertia=It), gravity=g)
    ch = build_chain(arm, ModelOptions(kind="large", kinematics=kinematics_,
                                       rotary_inertia=True), True)
    qn = rng.normal(size=6) * np.array([1, 1, 0.05, 0.05, 0.05, 0.05])
    dqn = rng.normal(size=6)
    M, h, _ = ch.inertia(qn, dqn)
    if kinematics_ == "complete":
        Ms, hs = _sympy_chain(qn, dqn, par)
    else:  # paper kinematics: the same Lagrangian without psi_1 in phi_2 and psi_2 at the tip
        q2 = qn.copy()
        Ms, hs = _sympy_chain_paper(qn, dqn, par)
        del q2
    np.testing.assert_allclose(M, Ms, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(h, hs, rtol=1e-10, atol=1e-9)


def _sympy_chain_paper(q_num, dq_num, par):
    sp = pytest.importorskip("sympy")
    x = sp.symbols("x")
    q = sp.symbols("th1 th2 w1 p1 w2 p2")
    dq = sp.symbols("dth1 dth2 dw1 dp1 dw2 dp2")
    th1, th2, w1, p1, w2, p2 = q
    l1, l2, rA, rI, mt, It, g = par

    def B(a, xx, w):  # eq. (2.4)
        return sp.Matrix([xx * sp.cos(a) - w * sp.sin(a), xx * sp.sin(a) + w * sp.cos(a)])

    def dot(e):
        if isinstance(e, sp.MatrixBase):
            return sp.Matrix([dot(ei) for ei in e])
        return sum(sp.diff(e, qi) * dqi for qi, dqi in zip(q, dq, strict=True))

    P1 = B(th1, x, x / l1 * w1)
    P2 = B(th1, l1, w1) + B(th1 + th2, x, x / l2 * w2)
    tip = B(th1, l1, w1) + B(th1 + th2, l2, w2)
    om1 = dot(th1 + x / l1 * p1)
    om2 = dot(th1 + th2 + x / l2 * p2)
    v1, v2, vt = dot(P1), dot(P2), dot(tip)
    T = (sp.integrate(rA / 2 * (v1.dot(v1)) + rI / 2 * om1**2, (x, 0, l1))
         + sp.integrate(rA / 2 * (v2.dot(v2)) + rI / 2 * om2**2, (x, 0, l2))
         + mt / 2 * vt.dot(vt) + It / 2 * dot(th1 + th2) ** 2)
    V = (sp.integrate(rA * g * P1[1], (x, 0, l1)) + sp.integrate(rA * g * P2[1], (x, 0, l2))
         + mt * g * tip[1])
    subs = dict(zip(q, q_num, strict=True)) | dict(zip(dq, dq_num, strict=True))
    Tq = [sp.diff(T, a) for a in dq]
    M = np.array([[float(sp.diff(Ti, b).subs(subs)) for b in dq] for Ti in Tq])
    h = np.array([float((sum(sp.diff(Ti, qj) * dqj for qj, dqj in zip(q, dq, strict=True))
                         - sp.diff(T, qi) + sp.diff(V, qi)).subs(subs))
                  for Ti, qi in zip(Tq, q, strict=True)])
    return M, h


@pytest.mark.parametrize("kind", ["small", "large"])
def test_rigid_limit(kind):
    """Very stiff links reproduce the rigid model's torques."""
    sc = table3(**{"links.youngs_modulus": 3e14, "links.shear_modulus": 1.6e14})
    traj = motion(sc)
    r = run(kind, sc, traj)
    tr = rigid.inverse_dynamics(sc.arm, traj.q, traj.dq, traj.ddq)
    assert np.abs(r.tau - tr).max() <= 1e-4 * np.abs(tr).max()
    assert np.abs(r.tip - r.rigid_tip).max() < 1e-6


@pytest.mark.parametrize(("kind", "G", "damping"), [
    ("large", 1.6e10, (0.0, 0.0)), ("large", 1.6e10, (2.0, 1e-4)),
    ("small", 1.6e6, (0.0, 0.0)), ("large", 1.6e6, (1.0, 1e-3))])
def test_energy_balance(kind, G, damping):
    """int tau . theta_dot dt = Delta(kinetic + strain + gravity) + dissipated."""
    sc = table3(G=G)
    traj = motion(sc, n=2001)
    r = run(kind, sc, traj, damping_mass=damping[0], damping_stiffness=damping[1],
            kinematics="complete", rotary_inertia=True)
    P = (r.tau * traj.dq).sum(1)
    W = np.concatenate([[0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(traj.t))])
    E = r.energy["kinetic"] + r.energy["strain"] + r.energy["gravity"]
    D = r.energy.get("dissipated", np.zeros_like(E))
    if damping[0] > 0:
        assert D[-1] > 0
    err = np.abs(W - (E - E[0]) - D).max() / np.abs(W).max()
    assert err <= 1e-4


def test_time_step_convergence():
    """Second-order convergence of the tip deflection in the step size."""
    sc = table3(G=1.6e6)
    traj = motion(sc, n=201)
    ref = run("large", sc, traj, time_step=2.5e-4).deflection
    errs = [np.abs(run("large", sc, traj, time_step=dt).deflection - ref).max()
            for dt in (2e-3, 1e-3, 5e-4)]
    assert errs[2] < errs[1] < errs[0]
    assert errs[0] / errs[1] > 3.0 and errs[1] / errs[2] > 3.0
    assert errs[2] < 1e-3 * np.abs(ref).max()


def test_small_and_large_models():
    """Agree at small amplitude, differ at large ones.

    Small amplitude: g / 100 and a 4x slower motion (deflections ~0.1 mm).
    At the paper's motion (~4 mm) the axial Green strain E0 = w_x^2/2 of the
    large model (no axial displacement) already changes torques by ~5 %;
    without it (axial_strain = "none") the two agree to ~1e-5."""
    sc = table3(G=1.6e10, gravity=0.0981)
    traj = motion(sc, duration=8.0)
    rs, rl = run("small", sc, traj), run("large", sc, traj)
    assert np.abs(rs.tau - rl.tau).max() < 1e-4 * np.abs(rs.tau).max()
    assert np.abs(rs.deflection - rl.deflection).max() < 1e-4 * np.abs(rs.deflection).max()
    sc = table3(G=1.6e10)
    rs, rn = run("small", sc), run("large", sc, axial_strain="none")
    assert np.abs(rs.tau - rn.tau).max() < 1e-4 * np.abs(rs.tau).max()
    sc = table3(G=1.6e6)
    rs, rl = run("small", sc, shear="paper"), run("large", sc, shear="paper")
    d = np.abs(rs.deflection - rl.deflection).max() / np.abs(rs.deflection).max()
    assert d > 0.05


def test_static_start_and_undeformed_start():
    sc = table3(G=1.6e10)
    arm = sc.arm
    q0 = kinematics.inverse(arm.lengths, np.array(sc.task.start), sc.task.elbow)
    t = np.linspace(0, 0.5, 101)
    hold = Trajectory(t=t, q=np.tile(q0, (101, 1)), dq=np.zeros((101, 2)), ddq=np.zeros((101, 2)))
    model = get_model(replace(sc.model, kind="large"))
    r = model.prescribed(arm, hold)
    qf, _ = model.static_state(arm, q0)
    assert np.abs(r.qf - qf).max() < 1e-12
    # torques then equal the static ones, and match the rigid gravity torques closely
    np.testing.assert_allclose(r.tau, np.tile(r.tau[0], (101, 1)), atol=1e-9)
    np.testing.assert_allclose(r.tau[0], rigid.gravity(arm, q0), rtol=1e-2)
    ru = get_model(replace(sc.model, kind="large", initial="undeformed")).prescribed(arm, hold)
    assert np.abs(ru.qf[0]).max() == 0.0
    # released from undeformed, link 2 swings about the static sag: up to ~2x it
    d2 = ru.deflection[:, 1] / qf[-2]
    assert 1.7 < d2.max() < 2.2


def test_failure_raises_simulation_error(monkeypatch):
    sc = table3(G=1.6e6)
    monkeypatch.setattr(flexible, "MAX_NEWTON", 1)
    with pytest.raises(SimulationError) as exc:
        run("large", sc, newton_tol=1e-14)
    assert 0.0 <= exc.value.time < 2.0


def test_divergence_raises_simulation_error():
    """Absurd motion of a floppy arm: the state blows up -> SimulationError, no garbage."""
    sc = table3(**{"links.youngs_modulus": 1e5, "links.shear_modulus": 1e5})
    traj = motion(sc, duration=0.2)
    with pytest.raises(SimulationError):
        run("large", sc, traj)


def test_open_loop_replays_rigid_torques():
    sc = table3(G=1.6e10)
    traj = motion(sc)
    tau = rigid.inverse_dynamics(sc.arm, traj.q, traj.dq, traj.ddq)
    stiff = table3(**{"links.youngs_modulus": 3e14, "links.shear_modulus": 1.6e14})
    m = get_model(replace(sc.model, kind="large"))
    r = m.open_loop(stiff.arm, traj.t, tau, traj.q[0])
    assert np.abs(r.tip - kinematics.forward(sc.arm.lengths, traj.q)).max() < 2e-3
    r = m.open_loop(sc.arm, traj.t, tau, traj.q[0])
    miss = np.hypot(*(r.tip[-1] - np.array(sc.task.goal)))
    assert 1e-3 < miss < 0.5
    np.testing.assert_allclose(r.tau, tau)
