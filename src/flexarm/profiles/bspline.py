"""Free-form clamped B-spline profile with K free control points per joint (issue 11).

Per joint j the motion is a clamped B-spline of degree p = 5 in normalized time
zeta in [0, 1],

.. math:: q_j(\\zeta) = \\sum_{i=0}^{n-1} N_{i,p}(\\zeta)\\, P_{j,i},

on the uniform knot vector with end multiplicity p + 1 (``knots``). Degree 5
makes q four times continuously differentiable: velocity, acceleration, jerk
and snap are continuous, so the joint torque (a function of q, q', q'') is C2
in time and the flexible links are not excited by torque steps.

Rest to rest: the first two and the last two control points are fixed at q0
and q1 (q(0) = q0, q(1) = q1, q'(0) = q'(1) = 0, since q'(0) is proportional
to P_1 - P_0); with ``smooth_ends=True`` three at each end (also q''(0) =
q''(1) = 0). Between them are the K free control points per joint, so
n = K + 4 (K + 6 with smooth ends) and the curve has n - p polynomial pieces.

Design vector
-------------
The free control points as fractions of the motion,
``c_{j,k} = (P_{j,k} - q0_j) / (q1_j - q0_j)``, joint-major
``(c1_1, ..., c1_K, c2_1, ..., c2_K, ...)``; names ``c{j}_{k}``. The same box
``[-0.5, 1.5]`` (:data:`BOUNDS`) fits every task: a control point may
overshoot the start or the goal by half the motion. A joint with q1 = q0 has
``P = q0`` whatever c (the motion of a joint that does not move stays zero).
There is no ordering constraint (``order_margin`` is +inf); ``repair`` clips
to the box; ``validate`` accepts any finite vector of the right length (as
``simulate --params``).

Nested refinements: the pieces have width 1/S, S = K - 1 (K + 1 with smooth
ends), so the spline of K points is exactly representable with K' points when
S' is a multiple of S, e.g. K' = 2K - 1 (:meth:`BSpline.refine`, knot
insertion). K = 4, 6, 8 are *not* nested (S = 3, 5, 7).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from flexarm.errors import ConfigError

from .base import Profile, as_batch
from .piecewise import PiecewisePoly

__all__ = ["BOUNDS", "DEGREE", "BSpline", "basis_power_coefficients"]

DEGREE = 5
"""Polynomial degree p of the B-spline (C4)."""

BOUNDS = (-0.5, 1.5)
"""Box of every normalized control point c = (P - q0)/(q1 - q0)."""


@lru_cache(maxsize=64)
def basis_power_coefficients(n: int, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Local power-basis coefficients of the clamped uniform B-spline basis.

    By the Cox-de Boor recursion in the local variable u = zeta - t_s of each
    span s (no zero-width spans: the clamped ends are skipped).

    Parameters
    ----------
    n : int
        Number of control points, >= p + 1.
    p : int
        Degree.

    Returns
    -------
    breaks : array, shape (S + 1,)
        Distinct knots 0, 1/S, ..., 1 with S = n - p.
    M : array, shape (S, p + 1, n)
        ``M[s, d, i]``: coefficient of ``u**d`` of basis function N_{i,p} on span s.
    """
    S = n - p
    breaks = np.linspace(0.0, 1.0, S + 1)
    t = np.concatenate([np.zeros(p), breaks, np.ones(p)])      # length n + p + 1
    M = np.zeros((S, p + 1, n))
    for s in range(S):
        mu = s + p                                  # t[mu] <= zeta < t[mu + 1]
        ts = t[mu]
        # N[i] for degree k as a (p + 1)-coefficient polynomial in u
        N = {mu: np.eye(p + 1)[0]}
        for k in range(1, p + 1):
            new = {}
            for i in range(mu - k, mu + 1):
                acc = np.zeros(p + 1)
                if i in N and t[i + k] > t[i]:
                    # (zeta - t_i)/(t_{i+k} - t_i) N_{i,k-1}, zeta - t_i = u + (ts - t_i)
                    a = N[i]
                    acc += ((ts - t[i]) * a + np.concatenate([[0.0], a[:-1]])) / (t[i + k] - t[i])
                if i + 1 in N and t[i + k + 1] > t[i + 1]:
                    # (t_{i+k+1} - zeta)/(t_{i+k+1} - t_{i+1}) N_{i+1,k-1}
                    b = N[i + 1]
                    acc += ((t[i + k + 1] - ts) * b - np.concatenate([[0.0], b[:-1]])) \
                        / (t[i + k + 1] - t[i + 1])
                new[i] = acc
            N = new
        for i, c in N.items():
            M[s, :, i] = c
    M.setflags(write=False)
    breaks.setflags(write=False)
    return breaks, M


@dataclass(frozen=True)
class BSpline(Profile):
    """Clamped quintic B-spline per joint with K free control points (module docstring).

    Parameters
    ----------
    n_joints : int
    control_points : int
        K, free control points per joint, 2 <= K <= 200 (1 <= K with smooth ends).
    smooth_ends : bool
        Also zero end accelerations (three fixed control points at each end).
    """

    control_points: int = 8
    smooth_ends: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        K = self.control_points
        lo = 1 if self.smooth_ends is True else 2
        if isinstance(K, bool) or not isinstance(K, (int, np.integer)) or not lo <= K <= 200:
            raise ConfigError("--control-points", K, f"must be an integer in [{lo}, 200]")
        if not isinstance(self.smooth_ends, (bool, np.bool_)):
            raise ConfigError("--smooth-ends", self.smooth_ends, "must be true or false")

    # -- layout ----------------------------------------------------------------------
    @property
    def n_fixed(self) -> int:
        """Control points fixed at each end (2, or 3 with smooth ends)."""
        return 3 if self.smooth_ends else 2

    @property
    def n_control(self) -> int:
        """Total control points per joint, n = K + 2 n_fixed."""
        return int(self.control_points) + 2 * self.n_fixed

    @property
    def n_params(self) -> int:
        return int(self.control_points) * self.n_joints

    @property
    def param_names(self) -> list[str]:
        return [f"c{j + 1}_{k + 1}" for j in range(self.n_joints)
                for k in range(int(self.control_points))]

    def knots(self) -> np.ndarray:
        """Full clamped knot vector, shape (n + p + 1,)."""
        br, _ = basis_power_coefficients(self.n_control, DEGREE)
        return np.concatenate([np.zeros(DEGREE), br, np.ones(DEGREE)])

    # -- the design vector -----------------------------------------------------------
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """[-0.5, 1.5] for every normalized control point, each shape (n_params,)."""
        return np.full(self.n_params, BOUNDS[0]), np.full(self.n_params, BOUNDS[1])

    def validate(self, X: np.ndarray) -> np.ndarray:
        """Finite design vectors of length K m, shape (B, K m)."""
        return as_batch(X, self.n_params)

    def normalized_control_points(self, X: np.ndarray) -> np.ndarray:
        """All n normalized control points (fixed ends included), shape (B, m, n)."""
        X = self.validate(X)
        B, m, K, e = X.shape[0], self.n_joints, int(self.control_points), self.n_fixed
        return np.concatenate([np.zeros((B, m, e)), X.reshape(B, m, K), np.ones((B, m, e))],
                              axis=-1)

    def control_points_of(self, X: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Control points in joint angles, P = q0 + (q1 - q0) c, shape (B, m, n)."""
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        return q0[None, :, None] + d[None, :, None] * self.normalized_control_points(X)

    # -- the motion -------------------------------------------------------------------
    def pieces(self, X, q0, q1):
        """The exact S = n - p quintic pieces per joint (local powers).

        Returns
        -------
        PiecewisePoly
            breaks (B, m, S + 1) uniform, coef (B, m, S, 6).
        """
        P = self.control_points_of(X, q0, q1)                       # (B, m, n)
        br, M = basis_power_coefficients(self.n_control, DEGREE)
        coef = np.einsum("sdi,bmi->bmsd", M, P)
        breaks = np.broadcast_to(br, P.shape[:2] + br.shape).copy()
        return PiecewisePoly(breaks, coef)

    # -- fitting and refinement --------------------------------------------------------
    def fit(self, zeta: np.ndarray, q: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Least-squares design vector of samples of a motion (warm starts).

        The fixed end control points stay at q0 / q1; the free ones minimize
        sum_k |q(zeta_k) - q_k|^2 per joint, then are clipped to the bounds.

        Parameters
        ----------
        zeta : array, shape (N,)
            Normalized times, N >= K, covering [0, 1].
        q : array, shape (N, m)
            Joint angles there.
        q0, q1 : array, shape (m,)

        Returns
        -------
        array, shape (K m,)
        """
        zeta = np.asarray(zeta, dtype=float)
        q = np.asarray(q, dtype=float).reshape(zeta.size, self.n_joints)
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        A = self.design_matrix(zeta)                               # (N, n)
        e, K = self.n_fixed, int(self.control_points)
        free = A[:, e:e + K]
        end = A[:, -e:].sum(axis=1)
        safe = np.where(d != 0, d, 1.0)
        rhs = (q - q0) / safe - end[:, None]                       # (N, m)
        c, *_ = np.linalg.lstsq(free, rhs, rcond=None)             # (K, m)
        c = np.where(d != 0, c, 0.5)
        lo, hi = self.bounds()
        return np.clip(c.T.reshape(-1), lo, hi)

    def design_matrix(self, zeta: np.ndarray) -> np.ndarray:
        """Basis values N_{i,p}(zeta), shape (N, n)."""
        zeta = np.asarray(zeta, dtype=float)
        br, M = basis_power_coefficients(self.n_control, DEGREE)
        S = br.size - 1
        s = np.clip(np.searchsorted(br, zeta, side="right") - 1, 0, S - 1)
        u = zeta - br[s]
        powers = u[:, None] ** np.arange(DEGREE + 1)               # (N, p + 1)
        return np.einsum("nd,ndi->ni", powers, M[s])

    def refine(self, X: np.ndarray) -> tuple[BSpline, np.ndarray]:
        """The same motions with 2 S pieces: K' = 2K - 1 (2K + 1 with smooth ends).

        Exact knot insertion at the midpoints of the pieces (the refined basis
        spans the coarse one), computed by interpolating the coarse spline at
        n' Greville-like points.

        Returns
        -------
        profile : BSpline
            With K' free control points.
        X' : array, shape (B, K' m)
        """
        X = self.validate(X)
        S = self.n_control - DEGREE
        K2 = 2 * S + DEGREE - 2 * self.n_fixed
        fine = BSpline(self.n_joints, control_points=K2, smooth_ends=self.smooth_ends)
        zeta = np.linspace(0.0, 1.0, 8 * fine.n_control)
        Ac = self.design_matrix(zeta)
        Af = fine.design_matrix(zeta)
        C = self.normalized_control_points(X)                       # (B, m, n)
        vals = np.einsum("ni,bmi->bmn", Ac, C)
        e = fine.n_fixed
        free = Af[:, e:e + K2]
        rhs = vals - Af[:, -e:].sum(axis=1)
        sol = np.linalg.lstsq(free, rhs.reshape(-1, zeta.size).T, rcond=None)[0]  # (K2, B m)
        return fine, sol.T.reshape(X.shape[0], -1)
