"""Kinematics of a planar serial chain with rigid links (eq. 5.3).

Angles: joint i turns link i relative to link i-1, counter-clockwise; link i's
absolute angle is phi_i = theta_1 + ... + theta_i (ERRATA item 7). Points are
(x, z) in the vertical plane, z up. Every function broadcasts over leading axes.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from flexarm.errors import ConfigError, InfeasibleTaskError

__all__ = [
    "forward",
    "ik_numeric",
    "ik_two_link",
    "inverse",
    "jacobian",
    "joint_positions",
    "singularity_band",
    "singularity_distance",
]


def joint_positions(lengths: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Positions of the joints and the tip.

    Parameters
    ----------
    lengths : array, shape (m,)
    q : array, shape (..., m)
        Joint angles, rad.

    Returns
    -------
    array, shape (..., m + 1, 2)
        Base (origin), joints 2..m and tip, (x, z) in m.
    """
    lengths = np.asarray(lengths, dtype=float)
    phi = np.cumsum(np.asarray(q, dtype=float), axis=-1)
    seg = lengths * np.stack([np.cos(phi), np.sin(phi)], axis=-1).swapaxes(-1, -2)
    pts = np.cumsum(seg, axis=-1).swapaxes(-1, -2)
    zero = np.zeros(pts.shape[:-2] + (1, 2))
    return np.concatenate([zero, pts], axis=-2)


def forward(lengths: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Tip position X_e (eq. 5.3 for two links).

    Parameters
    ----------
    lengths : array, shape (m,)
    q : array, shape (..., m)

    Returns
    -------
    array, shape (..., 2)
    """
    lengths = np.asarray(lengths, dtype=float)
    phi = np.cumsum(np.asarray(q, dtype=float), axis=-1)
    return np.stack([(lengths * np.cos(phi)).sum(-1), (lengths * np.sin(phi)).sum(-1)], -1)


def jacobian(lengths: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Tip Jacobian d X_e / d q.

    Parameters
    ----------
    lengths : array, shape (m,)
    q : array, shape (..., m)

    Returns
    -------
    array, shape (..., 2, m)
    """
    lengths = np.asarray(lengths, dtype=float)
    phi = np.cumsum(np.asarray(q, dtype=float), axis=-1)
    cx = lengths * np.cos(phi)
    sz = lengths * np.sin(phi)
    # column j: sum over links k >= j
    dx = -np.flip(np.cumsum(np.flip(sz, -1), -1), -1)
    dz = np.flip(np.cumsum(np.flip(cx, -1), -1), -1)
    return np.stack([dx, dz], axis=-2)


def singularity_distance(q: np.ndarray) -> np.ndarray:
    """Distance of theta_2..theta_m from the nearest of 0 and +-pi.

    Parameters
    ----------
    q : array, shape (..., m)

    Returns
    -------
    array, shape (..., m - 1)
        In [0, pi/2], rad; 0 at a singular (stretched or folded) configuration.
    """
    inner = np.asarray(q, dtype=float)[..., 1:]
    r = np.mod(inner, np.pi)
    return np.minimum(r, np.pi - r)


def singularity_band(q0: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The band of theta_2..theta_m that holds the start pose, shrunk by the margin.

    ``(k pi + margin, (k + 1) pi - margin)`` with ``k = floor(q0_j / pi)``: the open
    interval between the singular angles on either side of the start.

    Parameters
    ----------
    q0 : array, shape (m,)
        Start joint angles, rad.
    margin : float
        Singularity margin s, rad.

    Returns
    -------
    lo, hi : arrays, shape (m - 1,)
    """
    k = np.floor(np.asarray(q0, dtype=float)[1:] / np.pi)
    return k * np.pi + margin, (k + 1) * np.pi - margin


def ik_two_link(l1: float, l2: float, point: np.ndarray, elbow: int) -> np.ndarray:
    """Closed-form inverse kinematics of a two-link arm.

    Parameters
    ----------
    l1, l2 : float
        Link lengths, m.
    point : array, shape (2,)
        Tip (x, z), m.
    elbow : {+1, -1}
        Sign of theta_2.

    Returns
    -------
    array, shape (2,)
        (theta_1, theta_2), rad, with theta_1 in (-pi, pi].

    Raises
    ------
    InfeasibleTaskError
        If the point is out of reach.
    """
    if elbow not in (1, -1):
        raise ConfigError("task.elbow", elbow, "must be +1 or -1")
    x, z = (float(v) for v in point)
    r2 = x * x + z * z
    c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if c2 > 1.0 + 1e-12 or c2 < -1.0 - 1e-12:
        raise InfeasibleTaskError(f"point ({x:g}, {z:g}) is out of reach of links "
                                  f"{l1:g} m and {l2:g} m")
    c2 = min(1.0, max(-1.0, c2))
    s2 = elbow * np.sqrt(max(0.0, 1.0 - c2 * c2))
    t2 = float(np.arctan2(s2, c2))
    t1 = float(np.arctan2(z, x) - np.arctan2(l2 * s2, l1 + l2 * c2))
    t1 = float(np.angle(np.exp(1j * t1)))
    return np.array([t1, t2])


def ik_numeric(lengths: np.ndarray, point: np.ndarray, seed: np.ndarray,
               tol: float = 1e-14) -> np.ndarray:
    """Numerical inverse kinematics of an m-link chain.

    The m - 2 extra freedoms are resolved by staying closest to ``seed``:
    minimize ``|q - seed|^2`` subject to ``X_e(q) = point``, solved as a
    least-squares problem on the tip error with a small regularization that is
    switched off for the final refinement.

    Parameters
    ----------
    lengths : array, shape (m,)
    point : array, shape (2,)
    seed : array, shape (m,)
        Reference configuration (sets the elbow branch and the redundancy).
    tol : float
        Required tip error, m.

    Returns
    -------
    array, shape (m,)
    """
    lengths = np.asarray(lengths, dtype=float)
    point = np.asarray(point, dtype=float)
    seed = np.asarray(seed, dtype=float)
    weight = 1e-3

    def residual(q: np.ndarray, w: float) -> np.ndarray:
        return np.concatenate([forward(lengths, q) - point, w * (q - seed)])

    def jac(q: np.ndarray, w: float) -> np.ndarray:
        return np.vstack([jacobian(lengths, q), w * np.eye(len(q))])

    q = least_squares(residual, seed, jac=jac, args=(weight,), xtol=1e-15, ftol=1e-15,
                      gtol=1e-15).x
    # Newton refinement on the tip error only (minimum-norm step keeps q near seed).
    for _ in range(50):
        err = point - forward(lengths, q)
        if np.linalg.norm(err) <= tol:
            break
        q = q + np.linalg.pinv(jacobian(lengths, q)) @ err
    err = float(np.linalg.norm(point - forward(lengths, q)))
    if err > max(tol, 1e-12) * 10:
        raise InfeasibleTaskError(f"numerical inverse kinematics did not reach "
                                  f"({point[0]:g}, {point[1]:g}): error {err:.3g} m")
    return q


def inverse(lengths: np.ndarray, point: np.ndarray, elbow: int,
            seed: np.ndarray | None = None) -> np.ndarray:
    """Inverse kinematics for any m: closed form for m = 2, numerical otherwise.

    For m = 1 the point must lie on the circle of radius l_1. For m > 2 the
    default seed is a configuration bent by ``elbow * pi / (2 m)`` at every
    inner joint, aimed at the point.
    """
    lengths = np.asarray(lengths, dtype=float)
    m = len(lengths)
    if m == 2 and seed is None:
        return ik_two_link(lengths[0], lengths[1], point, elbow)
    if m == 1:
        r = float(np.hypot(*point))
        if abs(r - lengths[0]) > 1e-9:
            raise InfeasibleTaskError(f"a one-link arm only reaches radius {lengths[0]:g} m")
        return np.array([float(np.arctan2(point[1], point[0]))])
    if seed is None:
        seed = np.full(m, elbow * np.pi / (2 * m))
        seed[0] = 0.0
        tip = forward(lengths, seed)
        seed[0] = float(np.arctan2(point[1], point[0]) - np.arctan2(tip[1], tip[0]))
    return ik_numeric(lengths, point, seed)
