"""Rigid dynamics against an independent SymPy Lagrangian and an energy balance."""

from functools import cache

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from flexarm.arm import Arm, Limits, Link, Payload
from flexarm.dynamics import rigid


def make_arm(lengths, masses, mt=0.0, it=0.0, g=9.81):
    links = tuple(Link(length=l_, area=1e-3, density=mm / (1e-3 * l_), second_moment=1e-8,
                       youngs_modulus=1e10, shear_modulus=1e9) for l_, mm in
                  zip(lengths, masses, strict=True))
    n = len(lengths)
    return Arm(links=links, limits=Limits([1.0] * n, [1.0] * n, [1.0] * n),
               payload=Payload(mt, it), gravity=g)


@cache
def lagrangian_model(m: int):
    """tau(q, dq, ddq) from a SymPy Lagrangian: the rods' kinetic energy is the
    integral of 1/2 rho |v(s)|^2 along each centerline (no lumped formulas)."""
    q = sp.symbols(f"q1:{m + 1}")
    dq = sp.symbols(f"dq1:{m + 1}")
    ddq = sp.symbols(f"ddq1:{m + 1}")
    L = sp.symbols(f"l1:{m + 1}", positive=True)
    mass = sp.symbols(f"m1:{m + 1}", positive=True)
    mt, it, g, s = sp.symbols("mt it g s", real=True)
    t = sp.symbols("t")
    qt = [sp.Function(f"th{i}")(t) for i in range(m)]
    phi = [sum(qt[: i + 1]) for i in range(m)]
    base = sp.Matrix([0, 0])
    T = 0
    V = 0
    for i in range(m):
        e = sp.Matrix([sp.cos(phi[i]), sp.sin(phi[i])])
        p = base + s * e
        v = p.diff(t)
        rho = mass[i] / L[i]
        T += sp.integrate(sp.Rational(1, 2) * rho * (v.T * v)[0], (s, 0, L[i]))
        V += sp.integrate(rho * g * p[1], (s, 0, L[i]))
        base = base + L[i] * e
    vt = base.diff(t)
    T += sp.Rational(1, 2) * mt * (vt.T * vt)[0] + sp.Rational(1, 2) * it * sum(
        qd.diff(t) for qd in qt) ** 2
    V += mt * g * base[1]
    Lag = T - V
    taus = []
    for i in range(m):
        expr = sp.diff(sp.diff(Lag, qt[i].diff(t)), t) - sp.diff(Lag, qt[i])
        taus.append(expr)
    subs = {}
    for i in range(m):
        subs[qt[i].diff(t, 2)] = ddq[i]
    for i in range(m):
        subs[qt[i].diff(t)] = dq[i]
    for i in range(m):
        subs[qt[i]] = q[i]
    taus = [tt.subs(subs) for tt in taus]
    return sp.lambdify((q, dq, ddq, L, mass, mt, it, g), taus, "numpy")


@pytest.mark.parametrize("m", [1, 2, 3])
def test_inverse_dynamics_matches_sympy_lagrangian(m, rng):
    f = lagrangian_model(m)
    lengths = rng.uniform(0.3, 1.5, m)
    masses = rng.uniform(0.5, 10, m)
    mt, it = 1.7, 0.05
    arm = make_arm(lengths, masses, mt, it)
    for _ in range(20):
        q, dq, ddq = (rng.uniform(-3, 3, m) for _ in range(3))
        ref = np.array(f(q, dq, ddq, lengths, masses, mt, it, 9.81), dtype=float)
        got = rigid.inverse_dynamics(arm, q, dq, ddq)
        scale = np.abs(ref).max()
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * scale)


def test_vectorized_over_leading_axes(rng):
    arm = make_arm([0.4, 1.6], [3, 12], 1.5)
    q, dq, ddq = (rng.uniform(-2, 2, (4, 7, 2)) for _ in range(3))
    batch = rigid.inverse_dynamics(arm, q, dq, ddq)
    for a in range(4):
        for b in range(7):
            np.testing.assert_allclose(batch[a, b],
                                       rigid.inverse_dynamics(arm, q[a, b], dq[a, b], ddq[a, b]),
                                       rtol=1e-14, atol=1e-12)


def test_payload_is_affine_and_override_matches(rng):
    arm = make_arm([0.4, 1.6], [3, 12])
    q, dq, ddq = (rng.uniform(-2, 2, (50, 2)) for _ in range(3))
    t0 = rigid.inverse_dynamics(arm, q, dq, ddq, payload_mass=0.0)
    t1 = rigid.inverse_dynamics(arm, q, dq, ddq, payload_mass=1.0)
    t3 = rigid.inverse_dynamics(arm, q, dq, ddq, payload_mass=3.0)
    np.testing.assert_allclose(t3, t0 + 3 * (t1 - t0), rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(t3, rigid.inverse_dynamics(arm.with_payload(3.0), q, dq, ddq),
                               rtol=1e-14, atol=1e-12)


def test_mass_matrix_symmetric_positive(rng):
    arm = make_arm([0.5, 0.4, 0.3], [2, 1.5, 1], 0.5, 0.01)
    M = rigid.mass_matrix(arm, rng.uniform(-3, 3, (30, 3)))
    np.testing.assert_allclose(M, np.swapaxes(M, -1, -2), atol=1e-13)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_kinetic_energy_equals_half_dq_M_dq(rng):
    arm = make_arm([0.5, 0.4, 0.3], [2, 1.5, 1], 0.5, 0.01)
    q, dq = rng.uniform(-3, 3, (30, 3)), rng.uniform(-3, 3, (30, 3))
    ke, _ = rigid.energy(arm, q, dq)
    M = rigid.mass_matrix(arm, q)
    np.testing.assert_allclose(ke, 0.5 * np.einsum("ni,nij,nj->n", dq, M, dq), rtol=1e-12)


@pytest.mark.parametrize("m", [2, 3])
def test_free_motion_conserves_energy(m):
    arm = make_arm([0.4, 1.6, 0.7][:m], [3, 12, 2][:m], 1.5, 0.02)
    y0 = np.concatenate([np.linspace(-1.2, 0.9, m), np.linspace(0.5, -1.0, m)])

    def rhs(_t, y):
        return np.concatenate([y[m:], rigid.forward_dynamics(arm, y[:m], y[m:], np.zeros(m))])

    sol = solve_ivp(rhs, (0, 3.0), y0, method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=np.linspace(0, 3, 301))
    ke, pe = rigid.energy(arm, sol.y[:m].T, sol.y[m:].T)
    e = ke + pe
    swing = ke.max() - ke.min()
    # the motion is not trivial: several joules move between kinetic and potential
    assert swing > 5.0
    assert np.abs(e - e[0]).max() < 1e-8 * swing


def test_open_loop_under_inverse_dynamics_torques_retraces_motion():
    """Replaying the inverse-dynamics torques reproduces the motion; the only error
    is the cubic interpolation of the torque samples, which vanishes as they are refined."""
    arm = make_arm([0.4, 1.6], [3, 12], 1.5)
    errs = []
    for n in (51, 101, 201, 401):
        t = np.linspace(0, 1, n)
        q = np.column_stack([np.sin(2 * t), 0.5 * np.cos(3 * t)])
        dq = np.column_stack([2 * np.cos(2 * t), -1.5 * np.sin(3 * t)])
        ddq = np.column_stack([-4 * np.sin(2 * t), -4.5 * np.cos(3 * t)])
        tau = rigid.inverse_dynamics(arm, q, dq, ddq)
        qs, _, _ = rigid.simulate_torques(arm, t, tau, q[0], dq[0])
        errs.append(np.abs(qs - q).max())
    assert np.all(np.diff(errs) < 0), errs
    assert errs[-1] < errs[0] / 100, errs
    assert errs[-1] < 1e-7, errs
