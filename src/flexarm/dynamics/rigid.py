"""Rigid-link dynamics of a planar m-link chain in the vertical X-Z plane.

Links are uniform slender rods (mass on the centerline only, as eq. 2.3 with
w = 0: the rod's inertia about its centre is m l^2 / 12), the payload a point
mass m_tip with rotary inertia I_tip at the tip. Gravity acts along -Z.

The equations of motion are those of eq. (3.1) with no flexible coordinates,

.. math:: M(q) \\ddot q + C(q, \\dot q) + Q(q) = \\tau .

Inverse dynamics use the recursive Newton-Euler algorithm, vectorized over any
leading axes (time samples, candidates). M, C and Q are obtained from it.
"""

from __future__ import annotations

import operator

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from flexarm.arm import Arm

__all__ = [
    "energy",
    "forward_dynamics",
    "gravity",
    "inverse_dynamics",
    "mass_matrix",
    "simulate_torques",
]


def _params(arm: Arm, payload_mass, payload_inertia):
    lengths = arm.lengths
    masses = arm.masses
    mt = arm.payload.mass if payload_mass is None else payload_mass
    it = arm.payload.inertia if payload_inertia is None else payload_inertia
    return lengths, masses, np.asarray(mt, dtype=float), np.asarray(it, dtype=float)


def _perp(v: np.ndarray) -> np.ndarray:
    """Rotate (x, z) by +90 degrees: omega x v for a unit out-of-plane omega."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _mul(a, b):
    """a * b, complex by complex in real arithmetic, so that the result is reproducible.

    numpy's complex multiply (and square) has a SIMD loop that rounds
    ``re*im' + im*re'`` with a fused multiply-add and a scalar loop that does not,
    and picks one per call by a conservative address-range overlap test of the
    operands (an output allocated right after an input counts as overlapping): the
    last bit of a product then depends on where the heap placed the arrays. The
    complex-step derivatives (imaginary parts) of :mod:`flexarm.planning.smooth`
    inherited that, and SLSQP amplified it into different iterates from run to run.
    A real operand is multiplied as is (its zero imaginary part makes both loops exact).
    """
    if not (np.iscomplexobj(a) and np.iscomplexobj(b)):
        return a * b
    ar, ai, br, bi = np.real(a), np.imag(a), np.real(b), np.imag(b)
    out = np.empty(np.broadcast_shapes(np.shape(a), np.shape(b)), dtype=np.result_type(a, b))
    out.real = ar * br - ai * bi
    out.imag = ar * bi + ai * br
    return out


def _cross(a: np.ndarray, b: np.ndarray, mul=operator.mul) -> np.ndarray:
    return mul(a[..., 0], b[..., 1]) - mul(a[..., 1], b[..., 0])


def inverse_dynamics(arm: Arm, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                     payload_mass: float | np.ndarray | None = None,
                     payload_inertia: float | np.ndarray | None = None,
                     gravity: float | None = None) -> np.ndarray:
    """Joint torques tau = M(q) q_ddot + C(q, q_dot) + Q(q) (eq. 3.1, rigid).

    Parameters
    ----------
    arm : Arm
    q, dq, ddq : array, shape (..., m)
        Joint angles, rates and accelerations.
    payload_mass, payload_inertia : float or array broadcastable to (...), optional
        Override the arm's payload (used by the DLCC problem).
    gravity : float, optional
        Override the arm's gravity.

    Returns
    -------
    array, shape (..., m)
        Joint torques, N m, counter-clockwise positive.
    """
    lengths, masses, mt, it = _params(arm, payload_mass, payload_inertia)
    g = arm.gravity if gravity is None else gravity
    # complex inputs are kept (complex-step derivatives, flexarm.planning.smooth)
    dt = np.result_type(*(np.asarray(a) for a in (q, dq, ddq)), float)
    q, dq, ddq = np.broadcast_arrays(*(np.asarray(a, dtype=dt) for a in (q, dq, ddq)))
    m = q.shape[-1]
    mul = _mul if np.iscomplexobj(q) else operator.mul
    phi = np.cumsum(q, -1)
    om = np.cumsum(dq, -1)
    al = np.cumsum(ddq, -1)
    e = np.stack([np.cos(phi), np.sin(phi)], -1)         # (..., m, 2) link directions
    # forward pass: acceleration of each joint, with gravity as a base acceleration +g z
    a = np.zeros(q.shape[:-1] + (2,), dtype=dt)
    a[..., 1] = g
    a_joint = []
    a_com = []
    for i in range(m):
        r = lengths[i] * e[..., i, :]
        w2 = om[..., i, None] ** 2 if mul is operator.mul else mul(om[..., i, None],
                                                                     om[..., i, None])
        a_joint.append(a)
        a_com.append(a + mul(al[..., i, None], _perp(0.5 * r)) - mul(w2 * 0.5, r))
        a = a + mul(al[..., i, None], _perp(r)) - mul(w2, r)
    a_tip = a
    # backward pass: force and moment transmitted through each joint
    f = mt[..., None] * a_tip                            # force on the payload
    n = it * al[..., m - 1]                              # moment about the tip
    tau = np.empty(q.shape, dtype=dt)
    for i in reversed(range(m)):
        r = lengths[i] * e[..., i, :]
        rc = 0.5 * r
        inertia_c = masses[i] * lengths[i] ** 2 / 12.0
        fi = masses[i] * a_com[i]
        n = n + inertia_c * al[..., i] + _cross(rc, fi, mul) + _cross(r, f, mul)
        f = f + fi
        tau[..., i] = n
    return tau


def gravity(arm: Arm, q: np.ndarray, **kw) -> np.ndarray:
    """Gravity vector Q(q), shape (..., m)."""
    z = np.zeros_like(np.asarray(q, dtype=float))
    return inverse_dynamics(arm, q, z, z, **kw)


def _bias_and_mass(arm: Arm, q: np.ndarray, dq: np.ndarray, **kw):
    """h = C(q, q_dot) + Q(q) and M(q) from one batched RNEA call.

    The rows (q, dq, 0), (q, 0, 0) and (q, 0, e_j), j = 1..m, are stacked on a new
    axis: h is row 0 and M[:, j] = row j+2 - row 1 (the gravity terms cancel).

    Returns
    -------
    h : array, shape (..., m)
    M : array, shape (..., m, m)
    """
    q = np.asarray(q, dtype=float)
    dq = np.broadcast_to(np.asarray(dq, dtype=float), q.shape)
    m = q.shape[-1]
    lead = q.shape[:-1]
    qq = np.broadcast_to(q[..., None, :], lead + (m + 2, m))
    vv = np.zeros(lead + (m + 2, m))
    vv[..., 0, :] = dq
    aa = np.zeros(lead + (m + 2, m))
    aa[..., 2:, :] = np.eye(m)
    kw = {k: (np.asarray(v)[..., None] if k.startswith("payload") and v is not None else v)
          for k, v in kw.items()}
    rows = inverse_dynamics(arm, qq, vv, aa, **kw)
    return rows[..., 0, :], np.swapaxes(rows[..., 2:, :] - rows[..., 1:2, :], -1, -2)


def mass_matrix(arm: Arm, q: np.ndarray, **kw) -> np.ndarray:
    """Mass matrix M(q), shape (..., m, m), symmetric positive definite."""
    kw = dict(kw)
    kw["gravity"] = 0.0
    q = np.asarray(q, dtype=float)
    return _bias_and_mass(arm, q, np.zeros_like(q), **kw)[1]


def energy(arm: Arm, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic and gravitational potential energy, each shape (...).

    Computed from the link kinematics directly (not from M), as an
    independent check of the equations of motion.
    """
    lengths, masses, mt, it = _params(arm, None, None)
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    phi = np.cumsum(q, -1)
    om = np.cumsum(dq, -1)
    p = np.zeros(q.shape[:-1] + (2,))
    v = np.zeros(q.shape[:-1] + (2,))
    ke = np.zeros(q.shape[:-1])
    pe = np.zeros(q.shape[:-1])
    for i in range(q.shape[-1]):
        e = np.stack([np.cos(phi[..., i]), np.sin(phi[..., i])], -1)
        r = lengths[i] * e
        vc = v + om[..., i, None] * _perp(0.5 * r)
        ke += 0.5 * masses[i] * (vc**2).sum(-1) + 0.5 * masses[i] * lengths[i] ** 2 / 12 \
            * om[..., i] ** 2
        pe += masses[i] * arm.gravity * (p[..., 1] + 0.5 * r[..., 1])
        p = p + r
        v = v + om[..., i, None] * _perp(r)
    ke += 0.5 * mt * (v**2).sum(-1) + 0.5 * it * om[..., -1] ** 2
    pe += mt * arm.gravity * p[..., 1]
    return ke, pe


def forward_dynamics(arm: Arm, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Joint accelerations M^-1 (tau - C - Q), shape (..., m)."""
    h, M = _bias_and_mass(arm, q, dq)
    return np.linalg.solve(M, (np.asarray(tau, dtype=float) - h)[..., None])[..., 0]


#: Joint rate, rad/s, above which an open-loop rigid simulation counts as diverged.
MAX_RATE = 1e3


def simulate_torques(arm: Arm, t: np.ndarray, tau: np.ndarray, q0: np.ndarray,
                     dq0: np.ndarray, rtol: float = 1e-10,
                     atol: float = 1e-12) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Open-loop forward simulation under torques tabulated at times t.

    The torque samples are interpolated by a not-a-knot cubic spline.

    Parameters
    ----------
    t : array, shape (N,)
    tau : array, shape (N, m)
    q0, dq0 : array, shape (m,)

    Returns
    -------
    q, dq, ddq : arrays, shape (N, m)
    """
    t = np.asarray(t, dtype=float)
    tau = np.asarray(tau, dtype=float)
    m = len(q0)

    # A C2 cubic interpolant of the samples: a piecewise-linear one would put a kink
    # at every sample and force the adaptive integrator into tiny steps.
    torque = CubicSpline(t, tau, axis=0) if len(t) > 3 else (
        lambda time: np.array([np.interp(time, t, tau[:, j]) for j in range(m)]))

    def rhs(time: float, y: np.ndarray) -> np.ndarray:
        qq, vv = y[:m], y[m:]
        return np.concatenate([vv, forward_dynamics(arm, qq, vv, torque(time))])

    def runaway(time: float, y: np.ndarray) -> float:
        return MAX_RATE - float(np.max(np.abs(y[m:])))

    runaway.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (t[0], t[-1]), np.concatenate([q0, dq0]), t_eval=t, method="DOP853",
                    rtol=rtol, atol=atol, events=runaway)
    from flexarm.errors import SimulationError

    if sol.status == 1:
        raise SimulationError(f"rigid forward simulation diverged (a joint rate exceeded "
                              f"{MAX_RATE:g} rad/s)", float(sol.t_events[0][0]))
    if not sol.success or not np.all(np.isfinite(sol.y)):
        raise SimulationError(f"rigid forward simulation failed: {sol.message}",
                              float(sol.t[-1]) if np.size(sol.t) else float(t[0]))
    q = sol.y[:m].T
    dq = sol.y[m:].T
    ddq = forward_dynamics(arm, q, dq, tau)
    return q, dq, ddq
