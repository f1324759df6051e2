"""Time scaling of a rigid-arm motion: T_v, T_A and the torque bands (eqs. 3.3-3.6).

With zeta = t / T a profile fixes the path q(zeta) and the transfer time T only
scales it: q_dot = q' / T and q_ddot = q'' / T^2. For rigid links the joint
torque then splits exactly into a part that scales with 1 / T^2 and gravity
(eq. 3.4),

.. math:: \\tau_i(\\zeta) = \\frac{1}{T^2} h_i(\\zeta) + Q_i(q(\\zeta)), \\qquad
          h = M(q) q'' + C(q, q') ,

because the velocity-product terms are quadratic in q_dot. Normalizing by
tau_max (h_bar, Q_bar) the torque limit becomes ``-b <= u h_bar <= a`` with
``u = 1 / T^2``, ``a = 1 - Q_bar``, ``b = 1 + Q_bar`` (eq. 3.5).

The per-sample bands are derived from eq. (3.5) directly (ERRATA item 2; the
printed Table 1 has a swapped cell):

* ``h_bar > 0``: empty if ``a <= 0``, else ``T >= sqrt(h_bar / a)``; and
  ``T <= sqrt(h_bar / -b)`` when ``b < 0``.
* ``h_bar < 0``: empty if ``b <= 0``, else ``T >= sqrt(-h_bar / b)``; and
  ``T <= sqrt(h_bar / a)`` when ``a < 0``.
* ``h_bar = 0``: every T if ``|Q_bar| <= 1``, none otherwise.

(The boundary cases ``a = 0`` with ``h_bar > 0`` and ``b = 0`` with
``h_bar < 0`` need ``T = inf`` and count as empty.)

Each band is an interval in u (the constraint is linear in u), hence an
interval in T, and so is the intersection of all of them: for rigid links the
feasible set of T is always one interval ``[T_lower, T_upper]`` (possibly empty,
possibly unbounded). :class:`IntervalSet` nevertheless represents a finite
union of intervals so that callers can intersect it with sets that are not
intervals (flexible models, for which the torque does **not** scale with
1 / T^2: their response depends on T through the vibration, see
:mod:`flexarm.planning.problems`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexarm.arm import Arm
from flexarm.dynamics import rigid

__all__ = [
    "IntervalSet",
    "TimeBands",
    "acceleration_time",
    "kinematic_times",
    "rigid_time_terms",
    "time_bands",
    "torque_bands",
    "velocity_time",
]


@dataclass(frozen=True)
class IntervalSet:
    """A finite union of disjoint closed intervals of (0, inf], sorted.

    Attributes
    ----------
    intervals : tuple of (float, float)
        ``(lo, hi)`` pairs, ``lo <= hi``, ``hi`` may be ``inf``; sorted, disjoint.
    """

    intervals: tuple[tuple[float, float], ...] = ()

    @classmethod
    def from_pairs(cls, pairs) -> IntervalSet:
        """Normalize arbitrary pairs: drop empty ones, sort and merge overlaps."""
        good = sorted((float(lo), float(hi)) for lo, hi in pairs if lo <= hi)
        merged: list[list[float]] = []
        for lo, hi in good:
            if merged and lo <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        return cls(tuple((lo, hi) for lo, hi in merged))

    @property
    def empty(self) -> bool:
        """True if the set has no point."""
        return not self.intervals

    @property
    def lower(self) -> float:
        """Smallest element (inf if empty)."""
        return self.intervals[0][0] if self.intervals else math.inf

    @property
    def upper(self) -> float:
        """Largest element (-inf if empty; inf if unbounded)."""
        return self.intervals[-1][1] if self.intervals else -math.inf

    @property
    def is_interval(self) -> bool:
        """True if the set is empty or one interval."""
        return len(self.intervals) <= 1

    def contains(self, T: float) -> bool:
        """Membership of one T."""
        return any(lo <= T <= hi for lo, hi in self.intervals)

    def intersect(self, other: IntervalSet) -> IntervalSet:
        """Intersection with another set."""
        out = []
        for a0, a1 in self.intervals:
            for b0, b1 in other.intervals:
                lo, hi = max(a0, b0), min(a1, b1)
                if lo <= hi:
                    out.append((lo, hi))
        return IntervalSet.from_pairs(out)

    def union(self, other: IntervalSet) -> IntervalSet:
        """Union with another set."""
        return IntervalSet.from_pairs(self.intervals + other.intervals)

    def to_list(self) -> list[list[float | None]]:
        """JSON-able ``[[lo, hi], ...]`` with inf as None."""
        return [[lo, hi if math.isfinite(hi) else None] for lo, hi in self.intervals]


def velocity_time(dq_zeta: np.ndarray, k_v: np.ndarray) -> np.ndarray:
    """T_v of eq. (3.3): the smallest T meeting every velocity limit.

    Parameters
    ----------
    dq_zeta : array, shape (B, N, m)
        q' = dq/dzeta on the grid.
    k_v : array, shape (m,)

    Returns
    -------
    array, shape (B,)
    """
    return np.max(np.abs(dq_zeta) / np.asarray(k_v, float), axis=(1, 2))


def acceleration_time(ddq_zeta: np.ndarray, k_a: np.ndarray) -> np.ndarray:
    """T_A of eq. (3.3): the smallest T meeting every acceleration limit.

    Parameters
    ----------
    ddq_zeta : array, shape (B, N, m)
        q'' = d2q/dzeta2 on the grid.
    k_a : array, shape (m,)

    Returns
    -------
    array, shape (B,)
    """
    return np.sqrt(np.max(np.abs(ddq_zeta) / np.asarray(k_a, float), axis=(1, 2)))


def kinematic_times(pp, k_v, k_a) -> tuple[np.ndarray, np.ndarray]:
    """T_v and T_A of eq. (3.3) exactly, from a profile's pieces.

    ``T_v = max_j peak|q'_j| / k_v,j`` and ``T_A = sqrt(max_j peak|q''_j| / k_a,j)``,
    the peaks found exactly on every polynomial piece
    (:meth:`flexarm.profiles.PiecewisePoly.peak_abs`).

    Parameters
    ----------
    pp : PiecewisePoly
        breaks (B, m, P + 1).
    k_v, k_a : arrays, shape (m,)

    Returns
    -------
    T_v, T_A : arrays, shape (B,)
    """
    d1 = pp.derivative()
    v, _ = d1.peak_abs()
    a, _ = d1.derivative().peak_abs()
    return (np.max(v / np.asarray(k_v, float), axis=1),
            np.sqrt(np.max(a / np.asarray(k_a, float), axis=1)))


def rigid_time_terms(arm: Arm, q: np.ndarray, dq_zeta: np.ndarray, ddq_zeta: np.ndarray,
                     payload_mass=None, payload_inertia=None) -> tuple[np.ndarray, np.ndarray]:
    """h(zeta) and Q(zeta) of eq. (3.4), unnormalized.

    Parameters
    ----------
    arm : Arm
    q, dq_zeta, ddq_zeta : arrays, shape (B, N, m)
        Profile and its zeta-derivatives.
    payload_mass, payload_inertia : float or array broadcastable to (B, N), optional

    Returns
    -------
    h, Q : arrays, shape (B, N, m)
        N m; the torque at transfer time T is ``h / T**2 + Q``.
    """
    kw = {"payload_mass": payload_mass, "payload_inertia": payload_inertia}
    h = rigid.inverse_dynamics(arm, q, dq_zeta, ddq_zeta, gravity=0.0, **kw)
    Q = rigid.gravity(arm, q, **kw)
    return h, Q


def torque_bands(hbar: np.ndarray, Qbar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-sample torque time bands [T_L, T_R] of eq. (3.5) (ERRATA item 2).

    Parameters
    ----------
    hbar, Qbar : arrays, same shape (...)
        h / tau_max and Q / tau_max.

    Returns
    -------
    T_L, T_R : arrays, shape (...)
        The band is ``T_L <= T <= T_R``; ``T_R = inf`` if unbounded; an empty
        band has ``T_L = inf, T_R = 0``.
    """
    hbar = np.asarray(hbar, dtype=float)
    Qbar = np.asarray(Qbar, dtype=float)
    a = 1.0 - Qbar
    b = 1.0 + Qbar
    TL = np.zeros(np.broadcast(hbar, Qbar).shape)
    TR = np.full(TL.shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = hbar > 0
        neg = hbar < 0
        zero = ~(pos | neg)
        # h > 0: u <= a / h and u >= -b / h
        TL = np.where(pos, np.sqrt(hbar / np.where(a > 0, a, np.nan)), TL)
        TR = np.where(pos & (b < 0), np.sqrt(hbar / -np.where(b < 0, b, np.nan)), TR)
        empty = pos & ~(a > 0)
        # h < 0: u <= -b / h (= b / |h|) and u >= a / h (= -a / |h|)
        TL = np.where(neg, np.sqrt(-hbar / np.where(b > 0, b, np.nan)), TL)
        TR = np.where(neg & (a < 0), np.sqrt(hbar / np.where(a < 0, a, np.nan)), TR)
        empty |= neg & ~(b > 0)
        empty |= zero & (np.abs(Qbar) > 1.0)
    TL = np.where(empty, np.inf, TL)
    TR = np.where(empty, 0.0, TR)
    return TL, TR


@dataclass(frozen=True)
class TimeBands:
    """Time-scaling bounds of a batch of B candidate paths (eq. 3.6).

    Attributes
    ----------
    T_v, T_A : arrays, shape (B,)
        Velocity and acceleration lower bounds (eq. 3.3).
    T_lower, T_upper : arrays, shape (B,)
        Intersection of the torque bands over all samples and joints
        (``T_lower = inf, T_upper = 0`` when empty; ``T_upper = inf`` unbounded).
    where_lower, where_upper : arrays of int, shape (B, 2)
        (sample, joint) of the binding torque band ends (-1 if none).
    T_J : array, shape (B,), optional
        Jerk lower bound (``limits.jerk``, :func:`flexarm.planning.motor.jerk_time`);
        None without a jerk limit.
    """

    T_v: np.ndarray
    T_A: np.ndarray
    T_lower: np.ndarray
    T_upper: np.ndarray
    where_lower: np.ndarray
    where_upper: np.ndarray
    T_J: np.ndarray | None = None

    @property
    def T_kin(self) -> np.ndarray:
        """max(T_v, T_A[, T_J]), shape (B,): the kinematic lower bound of T."""
        Tk = np.maximum(self.T_v, self.T_A)
        return Tk if self.T_J is None else np.maximum(Tk, self.T_J)

    @property
    def T_min(self) -> np.ndarray:
        """max(T_v, T_A[, T_J], T_lower), shape (B,): the minimum time if feasible."""
        return np.maximum(self.T_kin, self.T_lower)

    @property
    def feasible(self) -> np.ndarray:
        """Whether any T is feasible, shape (B,)."""
        return np.isfinite(self.T_min) & (self.T_min <= self.T_upper)

    def binding(self) -> list[str]:
        """Name of the bound that sets T_min per candidate: "velocity", "acceleration", "torque"."""
        names = ["velocity", "acceleration", "torque"]
        times = [self.T_v, self.T_A, self.T_lower]
        if self.T_J is not None:
            names.append("jerk")
            times.append(self.T_J)
        k = np.argmax(np.stack(times, -1), axis=-1)
        return np.array(names)[k].tolist()

    def sets(self) -> list[IntervalSet]:
        """The feasible set of T per candidate."""
        out = []
        for lo, hi in zip(self.T_min, self.T_upper, strict=True):
            out.append(IntervalSet.from_pairs([(lo, hi)] if np.isfinite(lo) else []))
        return out


def time_bands(dq_zeta: np.ndarray, ddq_zeta: np.ndarray, h: np.ndarray, Q: np.ndarray,
               k_v, k_a, tau_max) -> TimeBands:
    """All time bounds of eq. (3.6) for a batch of paths.

    Parameters
    ----------
    dq_zeta, ddq_zeta : arrays, shape (B, N, m)
    h, Q : arrays, shape (B, N, m)
        From :func:`rigid_time_terms`.
    k_v, k_a, tau_max : arrays, shape (m,)

    Returns
    -------
    TimeBands
    """
    tau_max = np.asarray(tau_max, dtype=float)
    TL, TR = torque_bands(h / tau_max, Q / tau_max)
    B = TL.shape[0]
    flatL = TL.reshape(B, -1)
    flatR = TR.reshape(B, -1)
    kl = np.argmax(flatL, axis=1)
    kr = np.argmin(flatR, axis=1)
    m = TL.shape[2]
    T_lower = flatL[np.arange(B), kl]
    T_upper = flatR[np.arange(B), kr]
    wl = np.stack(np.divmod(kl, m), -1)
    wr = np.stack(np.divmod(kr, m), -1)
    wr = np.where(np.isfinite(T_upper)[:, None], wr, -1)
    wl = np.where((T_lower > 0)[:, None], wl, -1)
    return TimeBands(T_v=velocity_time(dq_zeta, k_v), T_A=acceleration_time(ddq_zeta, k_a),
                     T_lower=T_lower, T_upper=T_upper, where_lower=wl, where_upper=wr)
