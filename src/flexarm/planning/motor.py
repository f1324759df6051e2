"""Jerk and motor limits of a motion (issue 24, items 2 and 3).

Margins in the convention of :mod:`flexarm.planning.constraints` (>= 0 satisfied,
tightest time and joint reported):

========================  ==============================================  ============
name                      margin                                          tightest at
========================  ==============================================  ============
``jerk``                  1 - max |d3q_i/dt3| / k_j,i  (exact on the       t, joint
                          pieces: roots of q'''' in every piece)
``torque_speed``          min (tau_env,i(|q_dot_i|) - |tau_i|) / tau_s,i   t, joint
                          (tau_s,i the stall torque, the envelope at 0)
``power``                 1 - max |tau_i q_dot_i| / P_max,i                t, joint
========================  ==============================================  ============

The torque-speed margin is a difference normalized by the stall torque rather than a
ratio, so that it stays finite and continuous where the envelope reaches 0 (beyond the
no-load speed). ``tau`` is the motor torque (with the joint friction of ``[joints]``).

A margin is only present when its limit is set (``limits.jerk``, ``limits.torque_speed``,
``limits.power``); without them every problem and its fast rigid path are unchanged.
"""

from __future__ import annotations

import numpy as np

from flexarm.arm import Arm, Limits

__all__ = ["MOTOR_MARGINS", "extra_constraints", "jerk_margin", "jerk_time",
           "motor_margins", "needs_search", "torque_envelope"]

MOTOR_MARGINS = ("torque_speed", "power")
"""Margins of the motor limits (sampled with the torque)."""


def jerk_peaks(pp) -> tuple[np.ndarray, np.ndarray]:
    """Exact max_zeta |q'''_j| per candidate and joint, and where (:class:`PiecewisePoly`).

    Returns
    -------
    peak, zeta : arrays, shape (B, m)
        In rad (zeta units: divide by T^3 for rad/s^3).
    """
    return pp.derivative().derivative().derivative().peak_abs()


def jerk_margin(pp, T, limits: Limits) -> dict:
    """Jerk margin 1 - max_j peak|d3q_j/dt3| / k_j,j, exact between samples.

    The extrema of q''' on each polynomial piece are at the piece ends or at real roots
    of q'''' inside it (:meth:`flexarm.profiles.PiecewisePoly.extrema`); the time
    derivative is q''' / T^3 (zeta = t / T).

    Parameters
    ----------
    pp : PiecewisePoly
        breaks (B, m, P + 1).
    T : float or array, shape (B,)
        Transfer times, s.
    limits : Limits
        With ``jerk`` set.

    Returns
    -------
    dict
        ``{"jerk": (value, time, joint, quantity, limit)}``, arrays shape (B,).
    """
    B = pp.breaks.shape[0]
    T = np.broadcast_to(np.asarray(T, dtype=float), (B,))
    kj = np.asarray(limits.jerk, dtype=float)
    peak, z = jerk_peaks(pp)
    r = peak / T[:, None] ** 3 / kj
    j = np.argmax(r, axis=1)
    b = np.arange(B)
    return {"jerk": (1.0 - r[b, j], z[b, j] * T, j, peak[b, j] / T**3, kj[j])}


def jerk_time(pp, k_j) -> np.ndarray:
    """T_J = (max_j peak|q'''_j| / k_j,j)^(1/3): the smallest T meeting the jerk limit.

    Returns
    -------
    array, shape (B,), s
    """
    peak, _ = jerk_peaks(pp)
    return np.cbrt(np.max(peak / np.asarray(k_j, dtype=float), axis=1))


def torque_envelope(limits: Limits, speed: np.ndarray) -> np.ndarray:
    """tau_env,j(|q_dot_j|), shape of ``speed`` (..., m), N m.

    Linear between the table's points, the last torque beyond the last speed.
    """
    speed = np.abs(np.asarray(speed, dtype=float))
    out = np.empty_like(speed)
    for j, table in enumerate(limits.torque_speed):
        s, tq = np.array(table, dtype=float).T
        out[..., j] = np.interp(speed[..., j], s, tq)
    return out


def _tightest(score: np.ndarray, t: np.ndarray):
    """argmax over (N, m) of score (B, N, m): value, time, joint, sample index."""
    B, N, m = score.shape
    flat = score.reshape(B, N * m)
    k = np.argmax(flat, axis=1)
    it, j = np.divmod(k, m)
    b = np.arange(B)
    return flat[b, k], np.broadcast_to(t, (B, N))[b, it], j, it


def motor_margins(t: np.ndarray, dq: np.ndarray, tau: np.ndarray, limits: Limits) -> dict:
    """Torque-speed and power margins of sampled motions (module table).

    Parameters
    ----------
    t : array, shape (N,) or (B, N)
        Times, s.
    dq : array, shape (B, N, m)
        Joint rates, rad/s.
    tau : array, shape (B, N, m)
        Motor torques, N m.
    limits : Limits

    Returns
    -------
    dict
        ``{name: (value, time, joint, quantity, limit)}``, arrays (B,), for those of
        "torque_speed" (quantity |tau|, limit the envelope there) and "power" (quantity
        |tau q_dot|, W) whose limit is set.
    """
    dq = np.asarray(dq, dtype=float)
    tau = np.asarray(tau, dtype=float)
    t = np.asarray(t, dtype=float)
    B = dq.shape[0]
    b = np.arange(B)
    out = {}
    if limits.torque_speed is not None:
        env = torque_envelope(limits, dq)
        stall = np.array([tab[0][1] for tab in limits.torque_speed], dtype=float)
        short, tt, j, it = _tightest((np.abs(tau) - env) / stall, t)
        out["torque_speed"] = (-short, tt, j, np.abs(tau[b, it, j]), env[b, it, j])
    if limits.power is not None:
        pmax = np.asarray(limits.power, dtype=float)
        p = np.abs(tau * dq)
        ratio, tt, j, it = _tightest(p / pmax, t)
        out["power"] = (1.0 - ratio, tt, j, p[b, it, j], pmax[j])
    return out


def needs_search(arm: Arm) -> bool:
    """True if the rigid closed forms do not cover the arm: motor limits, friction or
    elastic joints (the torque is then no longer h / T^2 + Q, nor its limit a constant;
    elastic joints make the rigid arm a dynamic model)."""
    lim = arm.limits
    return lim.torque_speed is not None or lim.power is not None or \
        arm.joints.has_friction or arm.joints.elastic


def extra_constraints(arm: Arm, fixed_time: bool) -> tuple[str, ...]:
    """Names of the margins the arm's extra limits add to a problem's constraints.

    ``jerk`` joins the problems at a fixed T (``fixed_time``; those that choose T meet it
    through the time bound T_J instead, as the velocity through T_v); the motor margins
    join every problem.
    """
    lim = arm.limits
    out = ("jerk",) if lim.jerk is not None and fixed_time else ()
    return out + tuple(n for n in MOTOR_MARGINS if getattr(lim, n) is not None)
