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
The free control points as joint angles: offsets in radians from the quintic
rest-to-rest motion along the joint-space segment between the poses,

.. math:: P_{j,i} = q_{0,j} + (q_{1,j} - q_{0,j})\\, c_i + d_{j,i},

where c_i are the control points of the quintic 10 z^3 - 15 z^4 + 6 z^5 in this
spline space (:func:`quintic_control_points`; a single quintic lies in every
space of degree 5, with c = 0 at the fixed start points and 1 at the fixed goal
points). Joint-major ``(d1_1, ..., d1_K, d2_1, ..., d2_K, ...)``; names
``d{j}_{k}``. So d = 0 is the quintic, q(z) = q0 + (q1 - q0) s(z) + sum_k
N_k(z) d_k, and the offsets do not depend on the travel: a joint with q1 = q0
moves too.

The box (:meth:`BSpline.bounds`): without a task, ``[-pi, pi]``
(:data:`DEFAULT_SPAN`). Bound to a task with :meth:`BSpline.for_task` (the
planning problem does it), joint j's control points are kept in its absolute
range ``[lo_j, hi_j]`` on each side where that is finite (``limits.position``,
and the singularity band of an inner joint), else within ``DEFAULT_SPAN`` of
the quintic's control point. A clamped B-spline lies in the convex hull of its
control points, so a motion whose control points are in the box stays in the
range; the exact kinematic margins check the motion itself in any case. There
is no ordering constraint (``order_margin`` is +inf); ``repair`` clips to the
box; ``validate`` accepts any finite vector of the right length (as
``simulate --params``).

Nested refinements: the pieces have width 1/S, S = K - 1 (K + 1 with smooth
ends), so the spline of K points is exactly representable with K' points when
S' is a multiple of S, e.g. K' = 2K - 1 (:meth:`BSpline.refine`, knot
insertion). K = 4, 6, 8 are *not* nested (S = 3, 5, 7). Knot insertion maps
the offsets linearly and independently of the poses (the quintic is in every
space) by convex combinations, so a refined design vector stays in the box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import ClassVar

import numpy as np

from flexarm.errors import ConfigError

from .base import Profile, as_batch
from .piecewise import PiecewisePoly

__all__ = ["DEFAULT_SPAN", "DEGREE", "BSpline", "JointBox", "basis_power_coefficients",
           "quintic_control_points"]

DEGREE = 5
"""Polynomial degree p of the B-spline (C4)."""

DEFAULT_SPAN = math.pi
"""Half-width, rad, of the box of an offset d whose joint range is not finite: a
control point may sit up to half a turn off the quintic's, so every joint may fold
through any angle (the motion itself is checked by the exact kinematic margins)."""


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


@lru_cache(maxsize=64)
def quintic_control_points(n: int, p: int = DEGREE) -> np.ndarray:
    """Control points c of the quintic s(z) = 10 z^3 - 15 z^4 + 6 z^5 in the space of n points.

    A polynomial of degree <= p lies in every clamped spline space of degree p,
    so s is represented exactly (interpolation at n distinct points; checked).
    c[0] = c[1] = c[2] = 0 and c[-3:] = 1, since s, s', s'' vanish at both ends.

    Returns
    -------
    array, shape (n,)
    """
    br, M = basis_power_coefficients(n, p)
    z = np.linspace(0.0, 1.0, 4 * n)
    A = _design_matrix(br, M, z)
    target = z**3 * (10.0 - 15.0 * z + 6.0 * z**2)
    c, *_ = np.linalg.lstsq(A, target, rcond=None)
    if not np.allclose(A @ c, target, rtol=0.0, atol=1e-12):   # pragma: no cover
        raise AssertionError("the quintic is not in the spline space")
    c[:3], c[-3:] = 0.0, 1.0                    # exact values (rounding of lstsq)
    c.setflags(write=False)
    return c


def _design_matrix(br: np.ndarray, M: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """Basis values N_{i,p}(zeta), shape (N, n), from :func:`basis_power_coefficients`."""
    S = br.size - 1
    s = np.clip(np.searchsorted(br, zeta, side="right") - 1, 0, S - 1)
    u = zeta - br[s]
    powers = u[:, None] ** np.arange(M.shape[1])                # (N, p + 1)
    return np.einsum("nd,ndi->ni", powers, M[s])


@dataclass(frozen=True)
class JointBox:
    """The task a B-spline's box is computed for (:meth:`BSpline.for_task`).

    Parameters
    ----------
    q0, q1 : tuple of float, shape (m,)
        Start and goal joint angles, rad.
    lower, upper : tuple of float, shape (m,)
        Absolute range of each joint's control points, rad; -inf / +inf where the
        joint has no limit on that side.
    """

    q0: tuple[float, ...]
    q1: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self) -> None:
        arrs = [np.asarray(getattr(self, k), dtype=float).ravel()
                for k in ("q0", "q1", "lower", "upper")]
        if len({a.size for a in arrs}) != 1:
            raise ConfigError("joint box", [a.size for a in arrs],
                              "q0, q1, lower and upper need one value per joint")
        if not (np.all(np.isfinite(arrs[0])) and np.all(np.isfinite(arrs[1]))):
            raise ConfigError("joint box poses", [arrs[0].tolist(), arrs[1].tolist()],
                              "must be finite")
        if np.any(np.isnan(arrs[2])) or np.any(np.isnan(arrs[3])) \
                or np.any(arrs[2] >= arrs[3]):
            raise ConfigError("joint box range", [arrs[2].tolist(), arrs[3].tolist()],
                              "needs lower < upper for every joint")
        for k, a in zip(("q0", "q1", "lower", "upper"), arrs, strict=True):
            object.__setattr__(self, k, tuple(float(v) for v in a))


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
    task : JointBox, optional
        The poses and joint ranges the box is computed for (:meth:`for_task`);
        None: the box is ``[-DEFAULT_SPAN, DEFAULT_SPAN]``.
    """

    control_points: int = 8
    smooth_ends: bool = False
    task: JointBox | None = None

    #: Free-form family: :func:`flexarm.planning.starts.free_form_starts` gives it its
    #: default warm starts (it has ``fit``, ``refine`` and ``coarser``).
    free_form: ClassVar[bool] = True

    def __post_init__(self) -> None:
        super().__post_init__()
        K = self.control_points
        lo = 1 if self.smooth_ends is True else 2
        if isinstance(K, bool) or not isinstance(K, (int, np.integer)) or not lo <= K <= 200:
            raise ConfigError("--control-points", K, f"must be an integer in [{lo}, 200]")
        if not isinstance(self.smooth_ends, (bool, np.bool_)):
            raise ConfigError("--smooth-ends", self.smooth_ends, "must be true or false")
        if self.task is not None:
            if not isinstance(self.task, JointBox):
                raise ConfigError("bspline task", type(self.task).__name__,
                                  "must be a JointBox")
            if len(self.task.q0) != self.n_joints:
                raise ConfigError("bspline task", len(self.task.q0),
                                  f"needs {self.n_joints} joints")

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
        return [f"d{j + 1}_{k + 1}" for j in range(self.n_joints)
                for k in range(int(self.control_points))]

    def knots(self) -> np.ndarray:
        """Full clamped knot vector, shape (n + p + 1,)."""
        br, _ = basis_power_coefficients(self.n_control, DEGREE)
        return np.concatenate([np.zeros(DEGREE), br, np.ones(DEGREE)])

    def _free(self) -> slice:
        e = self.n_fixed
        return slice(e, e + int(self.control_points))

    # -- the design vector -----------------------------------------------------------
    def for_task(self, q0: np.ndarray, q1: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray) -> BSpline:
        """The same family with its box computed for a task (module docstring).

        Parameters
        ----------
        q0, q1 : array, shape (m,)
            Start and goal joint angles, rad.
        lower, upper : array, shape (m,)
            Absolute range of each joint's control points, rad (+-inf: none).
        """
        return replace(self, task=JointBox(tuple(np.ravel(q0)), tuple(np.ravel(q1)),
                                           tuple(np.ravel(lower)), tuple(np.ravel(upper))))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box of the offsets (module docstring), each shape (n_params,), joint-major."""
        m, K = self.n_joints, int(self.control_points)
        lo = np.full((m, K), -DEFAULT_SPAN)
        hi = np.full((m, K), DEFAULT_SPAN)
        if self.task is not None:
            q0 = np.asarray(self.task.q0)
            d = np.asarray(self.task.q1) - q0
            base = q0[:, None] + d[:, None] * quintic_control_points(self.n_control)[self._free()]
            plo, phi = np.asarray(self.task.lower), np.asarray(self.task.upper)
            lo = np.where(np.isfinite(plo)[:, None], plo[:, None] - base, lo)
            hi = np.where(np.isfinite(phi)[:, None], phi[:, None] - base, hi)
        return lo.reshape(-1), hi.reshape(-1)

    def validate(self, X: np.ndarray) -> np.ndarray:
        """Finite design vectors of length K m, shape (B, K m)."""
        return as_batch(X, self.n_params)

    def offsets(self, X: np.ndarray) -> np.ndarray:
        """All n offsets d (zero at the fixed end points), shape (B, m, n)."""
        X = self.validate(X)
        B, m, K, e = X.shape[0], self.n_joints, int(self.control_points), self.n_fixed
        z = np.zeros((B, m, e))
        return np.concatenate([z, X.reshape(B, m, K), z], axis=-1)

    def control_points_of(self, X: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Control points in joint angles, P = q0 + (q1 - q0) c + d, shape (B, m, n)."""
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        c = quintic_control_points(self.n_control)
        return (q0[None, :, None] + d[None, :, None] * c[None, None, :]) + self.offsets(X)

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

        The fixed end control points stay at q0 / q1; the free offsets minimize
        sum_k |q(zeta_k) - q_k|^2 per joint, then are clipped to the box.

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
        smooth = zeta**3 * (10.0 - 15.0 * zeta + 6.0 * zeta**2)
        rhs = q - q0[None, :] - smooth[:, None] * d[None, :]       # (N, m)
        c, *_ = np.linalg.lstsq(A[:, self._free()], rhs, rcond=None)  # (K, m)
        lo, hi = self.bounds()
        return np.clip(c.T.reshape(-1), lo, hi)

    def design_matrix(self, zeta: np.ndarray) -> np.ndarray:
        """Basis values N_{i,p}(zeta), shape (N, n)."""
        br, M = basis_power_coefficients(self.n_control, DEGREE)
        return _design_matrix(br, M, np.asarray(zeta, dtype=float))

    def refine(self, X: np.ndarray,
               control_points: int | None = None) -> tuple[BSpline, np.ndarray]:
        """The same motions on finer pieces (exact knot insertion).

        Default 2 S pieces: K' = 2K - 1 (2K + 1 with smooth ends). With
        ``control_points`` K', any K' whose piece count S' is a multiple of S
        (the refined space then contains this one). Computed by interpolating the
        offset spline at 8 n' points. The quintic part is the same in both spaces,
        so the map does not depend on the poses; the refined profile keeps the task.

        Parameters
        ----------
        X : array, shape (B, K m) or (K m,)
        control_points : int, optional
            K' of the refined profile.

        Returns
        -------
        profile : BSpline
            With K' free control points.
        X' : array, shape (B, K' m)

        Raises
        ------
        ConfigError
            K' whose space does not contain this one.
        """
        X = self.validate(X)
        S = self.n_control - DEGREE
        K2 = 2 * S + DEGREE - 2 * self.n_fixed if control_points is None else control_points
        fine = replace(self, control_points=K2)
        S2 = fine.n_control - DEGREE
        if S2 % S:
            raise ConfigError("--control-points", K2,
                              f"is not a refinement of K = {self.control_points}: its "
                              f"{S2} pieces are not a multiple of {S}")
        zeta = np.linspace(0.0, 1.0, 8 * fine.n_control)
        vals = np.einsum("ni,bmi->bmn", self.design_matrix(zeta), self.offsets(X))
        free = fine.design_matrix(zeta)[:, fine._free()]
        sol = np.linalg.lstsq(free, vals.reshape(-1, zeta.size).T, rcond=None)[0]  # (K2, B m)
        return fine, sol.T.reshape(X.shape[0], -1)

    def coarser(self) -> int | None:
        """The largest K' < K whose space this one contains (for continuation), or None.

        The piece count S' is the largest proper divisor of S (S' = 1 is a single
        quintic, K' = 2, or K' = 0 with smooth ends: then None).
        """
        S = self.n_control - DEGREE
        for S2 in range(S // 2, 0, -1):
            if S % S2 == 0:
                K2 = S2 + DEGREE - 2 * self.n_fixed
                lo = 1 if self.smooth_ends else 2
                return K2 if K2 >= lo else None
        return None
