"""Rigid links on elastic joints: Spong's model (issue 24, item 1).

Each joint is a motor coupled to its link by a torsional spring k_i (gearbox stiffness,
``joints.stiffness``) with damping d_i (``joints.damping``); every motor quantity is
reflected to the link side (motor angle q_m = rotor angle / n, rotor inertia
J_m = n^2 J_rotor, ``joints.motor_inertia``). With theta the link-side angles
(Spong 1987, the reduced model with the rotor's gyroscopic coupling neglected):

.. math::

    M(\\theta) \\ddot\\theta + C(\\theta, \\dot\\theta) + Q(\\theta)
        = K (q_m - \\theta) + D (\\dot q_m - \\dot\\theta), \\qquad
    \\tau_m = J_m \\ddot q_m + K (q_m - \\theta) + D (\\dot q_m - \\dot\\theta)
              + \\tau_f(\\dot q_m),

M, C, Q the rigid arm's (:mod:`flexarm.dynamics.rigid`, eq. 3.1) and tau_f the joint
friction (:mod:`flexarm.dynamics.friction`). The planned motion is the motor side's,
prescribed as for rigid joints; the link side is a dynamic coordinate, integrated by
scipy's DOP853 (rtol 1e-9) from the static equilibrium at the start pose
(K (q_m - theta) = Q(theta), at rest). The motor side between the samples is the
quintic Hermite interpolant of (q_m, q_m_dot, q_m_ddot)
(:func:`flexarm.profiles.piecewise.hermite_coefficients`), exact for a motion whose
pieces are the samples' (and within the interpolation error otherwise).

The :class:`~flexarm.dynamics.protocol.Response` carries the motor angles as ``q``, the
motor torque as ``tau``, the link-side tip as ``tip`` (``rigid_tip`` the tip at the motor
angles), and the link-side angles as ``qlink`` (shape (N, m)); ``info["elastic_joints"]``.
Validated against the closed-form frequency sqrt(k / J_link) and an independent SymPy
Lagrangian (``tests/dynamics/test_elastic_joints.py``). Flexible links with elastic joints
are not implemented.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.integrate import solve_ivp

from flexarm import kinematics
from flexarm.arm import Arm
from flexarm.dynamics import rigid
from flexarm.dynamics.protocol import Response, Trajectory
from flexarm.errors import SimulationError

__all__ = ["elastic_prescribed", "static_link_angles"]

#: Link rate, rad/s, above which the simulation counts as diverged.
MAX_RATE = 1e3


def static_link_angles(arm: Arm, qm: np.ndarray, iterations: int = 50) -> np.ndarray:
    """Link-side angles theta of the arm at rest with motors at ``qm``: K (qm - theta) =
    Q(theta), by Newton's method (a finite-difference Jacobian of Q), shape (m,), rad."""
    k = np.asarray(arm.joints.stiffness, float)
    qm = np.asarray(qm, float)
    th = qm - rigid.gravity(arm, qm) / k
    for _ in range(iterations):
        r = k * (qm - th) - rigid.gravity(arm, th)
        if np.max(np.abs(r)) <= 1e-12 * (1.0 + np.max(np.abs(k * qm))):
            break
        h = 1e-7
        J = np.stack([(rigid.gravity(arm, th + h * e) - rigid.gravity(arm, th - h * e)) / (2 * h)
                      for e in np.eye(qm.size)], axis=-1)
        th = th + np.linalg.solve(np.diag(k) + J, r)
    return th


def elastic_prescribed(arm: Arm, traj: Trajectory, rtol: float = 1e-9,
                       atol: float = 1e-11) -> Response:
    """Response of rigid links on elastic joints to a prescribed motor motion.

    Parameters
    ----------
    arm : Arm
        With ``joints.stiffness`` set.
    traj : Trajectory
        The motor side q_m (reflected), samples of shape (N, m); starts at rest.

    Returns
    -------
    Response
        Module docstring.
    """
    from flexarm.dynamics.friction import with_friction
    from flexarm.profiles.piecewise import hermite_coefficients

    m = arm.n_links
    k, d, Jm = arm.joints.elastic_arrays(m)
    t = np.asarray(traj.t, float)
    qm, vm, am = (np.asarray(a, float) for a in (traj.q, traj.dq, traj.ddq))
    coef = (hermite_coefficients(t, qm, vm, am) if t.size >= 2
            else np.zeros((1, m, 6)))                          # (N - 1, m, 6)

    lengths, masses = arm.lengths, arm.masses
    mt, it, g = float(arm.payload.mass), float(arm.payload.inertia), float(arm.gravity)

    def rhs(time: float, y: np.ndarray) -> np.ndarray:
        return _rhs(time, y, t, coef, k, d, lengths, masses, g, mt, it)

    def runaway(time: float, y: np.ndarray) -> float:
        return MAX_RATE - float(np.max(np.abs(y[m:])))

    runaway.terminal = True  # type: ignore[attr-defined]
    th0 = static_link_angles(arm, qm[0])
    y0 = np.concatenate([th0, vm[0]])
    if t.size < 2:
        th, w = th0[None], vm[:1]
    else:
        sol = solve_ivp(rhs, (t[0], t[-1]), y0, t_eval=t, method="DOP853", rtol=rtol,
                        atol=atol, events=runaway)
        if sol.status == 1:
            raise SimulationError(f"elastic-joint simulation diverged (a link rate exceeded "
                                  f"{MAX_RATE:g} rad/s)", float(sol.t_events[0][0]))
        if not sol.success or sol.y.shape[1] != t.size:
            raise SimulationError(f"elastic-joint simulation failed: {sol.message}",
                                  float(sol.t[-1]) if np.size(sol.t) else float(t[0]))
        th, w = sol.y[:m].T, sol.y[m:].T
    spring = k * (qm - th) + d * (vm - w)
    tau = with_friction(arm.joints, vm, Jm * am + spring)
    tip = kinematics.forward(arm.lengths, th)
    ke, pe = rigid.energy(arm, th, w)
    strain = 0.5 * np.sum(k * (qm - th) ** 2, axis=-1)
    return Response(t=t, q=qm, dq=vm, ddq=am, tau=tau, tip=tip,
                    rigid_tip=kinematics.forward(arm.lengths, qm),
                    deflection=np.zeros_like(qm), qf=np.zeros((t.size, 0)), qlink=th,
                    energy={"kinetic": ke, "gravity": pe, "strain": strain},
                    info={"model": "rigid", "elastic_joints": True,
                          "integrator": f"DOP853 (rtol {rtol:g})"})


@numba.njit(cache=True)
def chain_mass_bias(th, w, lengths, masses, g, mt, it):
    """M(theta) and h = C + Q of a planar chain of uniform rods with a tip payload.

    The same arm as :mod:`flexarm.dynamics.rigid` (rod inertia m l^2 / 12 about the
    centre, tip point mass mt with rotary inertia it, gravity g along -z), written with
    the Jacobians of the centres and the tip: ``M = sum m J^T J + I J_w^T J_w`` and
    ``h = sum m J^T (a0 + g e_z)``, a0 the centres' accelerations at zero joint
    acceleration (centripetal only, planar). Scalar loops for one state (the elastic
    joints' ODE right-hand side); checked against the batched RNEA in the tests.

    Returns
    -------
    M : array, shape (m, m)
    h : array, shape (m,)
    """
    m = th.size
    phi = np.cumsum(th)
    om = np.cumsum(w)
    px = np.zeros(m + 1)
    pz = np.zeros(m + 1)
    for i in range(m):
        px[i + 1] = px[i] + lengths[i] * np.cos(phi[i])
        pz[i + 1] = pz[i] + lengths[i] * np.sin(phi[i])
    M = np.zeros((m, m))
    h = np.zeros(m)
    ax = 0.0     # acceleration of joint i at zero joint acceleration
    az = 0.0
    for i in range(m + 1):
        if i < m:
            s = 0.5 * lengths[i]
            mass = masses[i]
            inertia = masses[i] * lengths[i] ** 2 / 12.0
            body = i
            cx = px[i] + s * np.cos(phi[i])
            cz = pz[i] + s * np.sin(phi[i])
            acx = ax - s * om[i] ** 2 * np.cos(phi[i])
            acz = az - s * om[i] ** 2 * np.sin(phi[i])
        else:                                   # the tip payload on the last link
            mass = mt
            inertia = it
            body = m - 1
            cx, cz = px[m], pz[m]
            acx, acz = ax, az
        for j in range(body + 1):
            jx, jz = -(cz - pz[j]), cx - px[j]
            h[j] += mass * (jx * acx + jz * (acz + g))
            for kk in range(body + 1):
                kx, kz = -(cz - pz[kk]), cx - px[kk]
                M[j, kk] += mass * (jx * kx + jz * kz) + inertia
        if i < m:
            ax -= lengths[i] * om[i] ** 2 * np.cos(phi[i])
            az -= lengths[i] * om[i] ** 2 * np.sin(phi[i])
    return M, h


@numba.njit(cache=True)
def _rhs(time, y, t, coef, k, d, lengths, masses, g, mt, it):
    """d/dt (theta, theta_dot) of the link side (module docstring), motor side from the
    quintic Hermite coefficients ``coef`` (N - 1, m, 6) on the sample times t."""
    m = k.size
    i = np.searchsorted(t, time, side="right") - 1
    i = min(max(i, 0), t.size - 2)
    s = time - t[i]
    out = np.empty(2 * m)
    f = np.empty(m)
    th = y[:m]
    w = y[m:]
    M, h = chain_mass_bias(th, w, lengths, masses, g, mt, it)
    for j in range(m):
        c = coef[i, j]
        q = ((((c[5] * s + c[4]) * s + c[3]) * s + c[2]) * s + c[1]) * s + c[0]
        v = (((5 * c[5] * s + 4 * c[4]) * s + 3 * c[3]) * s + 2 * c[2]) * s + c[1]
        f[j] = k[j] * (q - th[j]) + d[j] * (v - w[j]) - h[j]
        out[j] = w[j]
    out[m:] = np.linalg.solve(M, f)
    return out
