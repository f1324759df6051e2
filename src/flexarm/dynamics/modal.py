"""Locked-joint modes of a flexible arm and damping set by a modal damping ratio.

With the joints held at a pose, the flexible coordinates q_f of eq. (5.2)
vibrate about the static equilibrium with the linearized equations

.. math:: M_{ff} \\ddot{\\delta} + D \\dot{\\delta} + K_{ff} \\delta = 0,

where M_ff is the flexible block of the mass matrix at the pose (payload
included) and K_ff the flexible block of the elastic tangent. The natural
frequencies solve the symmetric generalized eigenproblem
``K_ff phi = omega^2 M_ff phi``.

Stiffness-proportional Rayleigh damping ``D = beta K_0`` (K_0: the linear
stiffness at q_f = 0, the matrix the integrator damps with, see
:class:`flexarm.dynamics.flexible.FlexibleModel`) gives mode i the damping
ratio ``zeta_i = beta omega_i / 2`` when K_ff = K_0 (small deflections), so
``model.damping_ratio = zeta_d`` sets ``beta = 2 zeta_d / omega_1`` with
omega_1 the first locked-joint frequency at the start pose, payload on.
Higher modes are damped more (zeta_i = zeta_d omega_i / omega_1), which is
what stiffness-proportional damping does.

Without rotary inertia M_ff is singular (the section rotations psi carry no
mass); those directions are static condensation candidates. They are removed
here by condensing K onto the massive coordinates (Guyan reduction, exact for
massless coordinates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from flexarm.errors import ConfigError, SimulationError

__all__ = ["LockedModes", "locked_modes", "stiffness_damping_for_ratio"]


@dataclass(frozen=True)
class LockedModes:
    """Locked-joint modes at one pose.

    Attributes
    ----------
    omega : array, shape (k,)
        Natural circular frequencies, rad/s, ascending.
    frequency : array, shape (k,)
        omega / (2 pi), Hz.
    shapes : array, shape (n_f, k)
        Mode shapes in the flexible coordinates (mass normalized on the massive part).
    """

    omega: np.ndarray
    frequency: np.ndarray
    shapes: np.ndarray

    @property
    def first_period(self) -> float:
        """Period of the first mode, s."""
        return float(2 * np.pi / self.omega[0])


def _condense(M: np.ndarray, K: np.ndarray, tol: float = 1e-12):
    """Guyan-condense K onto the coordinates with mass; returns (M_r, K_r, T)."""
    d = np.abs(np.diag(M))
    massive = d > tol * max(float(d.max()), 1e-300)
    if np.all(massive):
        return M, K, np.eye(M.shape[0])
    a = np.flatnonzero(massive)
    b = np.flatnonzero(~massive)
    # massless block: K_bb delta_b + K_ba delta_a = 0
    Kbb = K[np.ix_(b, b)]
    Kba = K[np.ix_(b, a)]
    X = -np.linalg.solve(Kbb, Kba)
    T = np.zeros((M.shape[0], a.size))
    T[a, np.arange(a.size)] = 1.0
    T[b, :] = X
    return T.T @ M @ T, T.T @ K @ T, T


def locked_modes(model, arm, q_joint, *, linear: bool = True) -> LockedModes:
    """Natural frequencies of ``arm`` with the joints locked at ``q_joint``.

    Parameters
    ----------
    model : FlexibleModel
        A small or large model (its options select kinematics and rotary inertia).
    arm : Arm
        The arm with its payload.
    q_joint : array, shape (m,)
        Joint angles, rad.
    linear : bool
        True: stiffness K_0 at q_f = 0 (the matrix damped by ``damping_stiffness``);
        False: the elastic tangent at the static equilibrium.

    Returns
    -------
    LockedModes
    """
    ch = model.chain(arm)
    m = ch.m
    q = np.zeros(ch.n)
    q[:m] = np.asarray(q_joint, dtype=float)
    try:
        qf, _ = model.static_state(arm, q_joint, ch)
    except SimulationError:
        qf = np.zeros(ch.nf)
    q[m:] = qf
    M, _, _ = ch.inertia(q, np.zeros(ch.n))
    if linear:
        K = model.damping_matrix(ch)
    else:
        _, K, _ = ch.elastic(q)
        K = K[m:, m:]
    Mff = 0.5 * (M[m:, m:] + M[m:, m:].T)
    K = 0.5 * (K + K.T)
    Mr, Kr, T = _condense(Mff, K)
    w2, V = linalg.eigh(Kr, Mr)
    if not np.all(np.isfinite(w2)) or w2[0] <= 0:
        raise SimulationError("locked-joint modes: the stiffness is not positive definite", 0.0)
    omega = np.sqrt(w2)
    return LockedModes(omega=omega, frequency=omega / (2 * np.pi), shapes=T @ V)


def stiffness_damping_for_ratio(model, arm, q_joint, ratio: float) -> float:
    """Stiffness-proportional Rayleigh coefficient beta giving mode 1 the damping ratio.

    Parameters
    ----------
    ratio : float
        zeta_d in [0, 1).

    Returns
    -------
    float
        beta = 2 zeta_d / omega_1, s.
    """
    if not (0.0 <= ratio < 1.0):
        raise ConfigError("model.damping_ratio", ratio, "must be in [0, 1)")
    if ratio == 0.0:
        return 0.0
    w1 = float(locked_modes(model, arm, q_joint).omega[0])
    return 2.0 * ratio / w1
