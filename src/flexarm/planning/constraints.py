"""Constraint margins of a candidate motion (eqs. 3.2 and 3.6).

Every constraint of the planning problems is reported as a *signed, normalized
margin*: ``>= 0`` means satisfied, ``0`` means active, ``< 0`` means violated,
and ``-margin`` is the constraint value ``g <= 0`` handed to the optimizer.
Each margin carries the time and the joint where it is tightest.

========================  ==============================================  ============
name                      margin                                          tightest at
========================  ==============================================  ============
``position``              min(q - lo, hi - q) / ((hi - lo) / 2)           t, joint
``velocity``              1 - max |q_dot_i| / k_v,i                       t, joint
``acceleration``          1 - max |q_ddot_i| / k_a,i                      t, joint
``torque``                1 - max |tau_i| / tau_max,i                     t, joint
``endpoint``              1 - |X_e(T) - X_goal| / epsilon  (deformed tip,  t = T
                          ERRATA item 5)
``singularity``           (d - s) / s, d = distance of theta_2..theta_m   t, joint
                          from {0, +-pi}, s = ``task.singularity_margin``
                          (d / (pi/2) when s = 0)
``order``                 min_j (zb_j - za_j)  (design-vector ordering)   joint
========================  ==============================================  ============

A margin that cannot bind (no joint range given, a one-link arm, a profile
without (za, zb) pairs) is ``+inf``.

Constraints are checked on a dense uniform grid in normalized time: the model's
``grid`` refined by an integer factor to at least :data:`MIN_SAMPLES` samples
(:func:`constraint_grid`), dense enough that refining it further changes no
margin by more than 0.1 % of the limit (or of the quantity, where it exceeds
the limit); ``tests/planning`` checks it for the presets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexarm import kinematics
from flexarm.arm import Limits, Task

__all__ = [
    "CONSTRAINTS",
    "response_batch_margins",
    "response_margins",
    "MIN_SAMPLES",
    "BatchMargins",
    "Margin",
    "constraint_grid",
    "endpoint_margin",
    "kinematic_margins",
    "order_margin",
    "torque_margin",
]

CONSTRAINTS = ("position", "velocity", "acceleration", "torque", "endpoint", "singularity",
               "order")
"""Names of the margins, in the order of the optimizer's constraint vector."""

MIN_SAMPLES = 2001
"""Minimum number of samples of the constraint grid over [0, T]."""

_UNITS = {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s^2", "torque": "N m",
          "endpoint": "m", "singularity": "rad", "order": "1"}


def constraint_grid(grid: int, min_samples: int = MIN_SAMPLES) -> np.ndarray:
    """Normalized-time grid of the constraint checks.

    Parameters
    ----------
    grid : int
        The model's grid (``ModelOptions.grid``), >= 2.
    min_samples : int
        The grid is refined by the smallest integer factor k with
        ``(grid - 1) k + 1 >= min_samples`` (the model's samples stay a subset).

    Returns
    -------
    array, shape (N,)
        zeta in [0, 1], N = (grid - 1) k + 1.
    """
    grid = int(grid)
    k = max(1, math.ceil((min_samples - 1) / max(grid - 1, 1)))
    return np.linspace(0.0, 1.0, (grid - 1) * k + 1)


@dataclass(frozen=True)
class Margin:
    """One signed, normalized constraint margin of one candidate.

    Attributes
    ----------
    name : str
        One of :data:`CONSTRAINTS`.
    value : float
        Normalized margin: >= 0 satisfied, 0 active, < 0 violated; +inf if it
        cannot bind.
    time : float
        Time where the margin is tightest, s (nan if not time dependent).
    joint : int or None
        1-based joint where it is tightest (None for the end point).
    quantity : float
        The raw tightest quantity (e.g. |tau| in N m, the tip error in m).
    limit : float
        The raw limit it is compared with.
    unit : str
        Unit of ``quantity`` and ``limit``.
    """

    name: str
    value: float
    time: float
    joint: int | None
    quantity: float
    limit: float
    unit: str

    @property
    def satisfied(self) -> bool:
        """True if the margin is >= 0."""
        return bool(self.value >= 0.0)

    def is_active(self, tol: float = 1e-3) -> bool:
        """True if the margin is within ``tol`` of zero (or violated)."""
        return bool(self.value <= tol)

    def to_dict(self) -> dict:
        """JSON-able dict (non-finite values become None)."""
        def clean(v):
            return float(v) if v is not None and math.isfinite(v) else None
        return {"value": clean(self.value), "time": clean(self.time), "joint": self.joint,
                "quantity": clean(self.quantity), "limit": clean(self.limit),
                "unit": self.unit, "satisfied": self.satisfied,
                "active": self.is_active()}


@dataclass(frozen=True)
class BatchMargins:
    """Margins of a batch of B candidates.

    Attributes
    ----------
    value : dict of str to array, shape (B,)
        Normalized margin per constraint name (all of :data:`CONSTRAINTS`).
    time : dict of str to array, shape (B,)
        Time of the tightest point, s (nan where not time dependent).
    joint : dict of str to array of int, shape (B,)
        0-based joint of the tightest point (-1 where none).
    quantity, limit : dict of str to array, shape (B,)
        Raw tightest quantity and its limit.
    """

    value: dict[str, np.ndarray]
    time: dict[str, np.ndarray]
    joint: dict[str, np.ndarray]
    quantity: dict[str, np.ndarray]
    limit: dict[str, np.ndarray]

    @property
    def n(self) -> int:
        """Batch size B."""
        return len(next(iter(self.value.values())))

    def G(self, names: tuple[str, ...] = CONSTRAINTS) -> np.ndarray:
        """Constraint values g = -margin, shape (B, len(names)); inf margins give -1."""
        g = -np.stack([self.value[k] for k in names], axis=-1)
        return np.where(np.isposinf(-g), -1.0, g)

    def min(self, names: tuple[str, ...] = CONSTRAINTS) -> np.ndarray:
        """Smallest margin over ``names``, shape (B,)."""
        return np.min(np.stack([self.value[k] for k in names], axis=-1), axis=-1)

    def record(self, b: int) -> tuple[Margin, ...]:
        """The margins of row b as :class:`Margin` records, in :data:`CONSTRAINTS` order."""
        out = []
        for k in CONSTRAINTS:
            j = int(self.joint[k][b])
            out.append(Margin(name=k, value=float(self.value[k][b]),
                              time=float(self.time[k][b]), joint=None if j < 0 else j + 1,
                              quantity=float(self.quantity[k][b]),
                              limit=float(self.limit[k][b]), unit=_UNITS[k]))
        return tuple(out)

    @staticmethod
    def merge(*parts: dict) -> BatchMargins:
        """Join partial margin dicts ``{name: (value, time, joint, quantity, limit)}``."""
        fields: dict[str, dict] = {f: {} for f in ("value", "time", "joint", "quantity",
                                                    "limit")}
        for part in parts:
            for name, tup in part.items():
                for f, v in zip(fields, tup, strict=True):
                    fields[f][name] = np.asarray(v)
        missing = set(CONSTRAINTS) - set(fields["value"])
        if missing:
            raise ValueError(f"margins missing: {sorted(missing)}")
        return BatchMargins(**fields)


def _tightest(ratio: np.ndarray, t: np.ndarray):
    """Largest ratio over time and joints.

    Parameters
    ----------
    ratio : array, shape (B, N, m)
        |quantity| / limit.
    t : array, shape (N,) or (B, N)

    Returns
    -------
    margin, time, joint, flat index pieces : arrays, shape (B,)
    """
    B, N, m = ratio.shape
    flat = ratio.reshape(B, N * m)
    k = np.argmax(flat, axis=1)
    it, j = np.divmod(k, m)
    worst = flat[np.arange(B), k]
    tt = np.broadcast_to(t, (B, N))[np.arange(B), it]
    return 1.0 - worst, tt, j, it


def _abs_limit_margin(a: np.ndarray, limit: np.ndarray, t: np.ndarray):
    ratio = np.abs(a) / np.asarray(limit, dtype=float)
    margin, tt, j, it = _tightest(ratio, t)
    B = a.shape[0]
    qty = np.abs(a[np.arange(B), it, j])
    return margin, tt, j, qty, np.asarray(limit, dtype=float)[j]


def kinematic_margins(t: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                      limits: Limits, task: Task) -> dict:
    """Joint-range, velocity, acceleration and singularity margins (eq. 3.2).

    Parameters
    ----------
    t : array, shape (N,) or (B, N)
        Times, s.
    q, dq, ddq : arrays, shape (B, N, m)
        Joint angles, rates and accelerations (time derivatives).
    limits : Limits
    task : Task

    Returns
    -------
    dict
        ``{name: (value, time, joint, quantity, limit)}``, each array shape (B,),
        for "position", "velocity", "acceleration" and "singularity".
    """
    B, N, m = q.shape
    t = np.asarray(t, dtype=float)
    out = {
        "velocity": _abs_limit_margin(dq, np.array(limits.velocity), t),
        "acceleration": _abs_limit_margin(ddq, np.array(limits.acceleration), t),
    }
    nan = np.full(B, np.nan)
    inf = np.full(B, np.inf)
    none = np.full(B, -1)
    if limits.position is None:
        out["position"] = (inf, nan, none, nan, nan)
    else:
        lo, hi = np.array(limits.position, dtype=float).T
        half = 0.5 * (hi - lo)
        dist = np.minimum(q - lo, hi - q) / half            # (B, N, m)
        margin, tt, j, it = _tightest(-dist, t)
        margin = margin - 1.0                               # _tightest returns 1 - max(-dist)
        qj = q[np.arange(B), it, j]
        near = np.where(qj > 0.5 * (lo + hi)[j], hi[j], lo[j])
        out["position"] = (margin, tt, j, qj, near)
    if m < 2:
        out["singularity"] = (inf, nan, none, nan, nan)
    else:
        s = float(task.singularity_margin)
        d = kinematics.singularity_distance(q)              # (B, N, m-1)
        scale = s if s > 0 else 0.5 * np.pi
        ratio = -(d - s) / scale                            # margin = -ratio
        margin, tt, j, it = _tightest(ratio, t)
        margin = margin - 1.0
        out["singularity"] = (margin, tt, j + 1, d[np.arange(B), it, j], np.full(B, s))
    return out


def torque_margin(t: np.ndarray, tau: np.ndarray, limits: Limits) -> dict:
    """Torque margin 1 - max |tau_i| / tau_max,i (eq. 3.2).

    Parameters
    ----------
    t : array, shape (N,) or (B, N)
    tau : array, shape (B, N, m)

    Returns
    -------
    dict
        ``{"torque": (value, time, joint, quantity, limit)}``, arrays shape (B,).
    """
    return {"torque": _abs_limit_margin(tau, np.array(limits.torque), np.asarray(t, float))}


def endpoint_margin(tip_final: np.ndarray, goal: np.ndarray, tolerance: float,
                    duration: np.ndarray | float) -> dict:
    """End-point accuracy margin 1 - |X_e(T) - X_goal| / epsilon (ERRATA item 5).

    Parameters
    ----------
    tip_final : array, shape (B, 2)
        Deformed tip at t = T, m.
    goal : array, shape (2,)
    tolerance : float
        epsilon, m.
    duration : float or array, shape (B,)
        T, s (the time reported).

    Returns
    -------
    dict
        ``{"endpoint": (value, time, joint, quantity, limit)}``.
    """
    err = np.linalg.norm(np.asarray(tip_final, float) - np.asarray(goal, float), axis=-1)
    B = err.shape[0]
    return {"endpoint": (1.0 - err / tolerance, np.broadcast_to(duration, (B,)).astype(float),
                         np.full(B, -1), err, np.full(B, float(tolerance)))}


def order_margin(x: np.ndarray, n_params: int) -> dict:
    """Ordering margin min_j (zb_j - za_j) of (za, zb)-pair design vectors.

    Parameters
    ----------
    x : array, shape (B, n_params)
    n_params : int
        0 for a profile without design variables (margin +inf).

    Returns
    -------
    dict
        ``{"order": (value, time, joint, quantity, limit)}``.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    B = x.shape[0]
    nan = np.full(B, np.nan)
    if n_params == 0 or x.shape[1] == 0:
        return {"order": (np.full(B, np.inf), nan, np.full(B, -1), nan, nan)}
    gap = x[:, 1::2] - x[:, 0::2]
    j = np.argmin(gap, axis=1)
    g = gap[np.arange(B), j]
    return {"order": (g, nan, j, g, np.zeros(B))}


def response_batch_margins(scenario, resp, x: np.ndarray | None = None,
                           duration: float | None = None) -> BatchMargins:
    """Every margin of one simulated motion, as a batch of one.

    Parameters
    ----------
    scenario : Scenario
    resp : Response
        A model response with arrays of shape (N, m).
    x : array, shape (n_params,), optional
        The design vector, for the (za, zb) ordering margin.
    duration : float, optional
        T reported with the end-point margin (default the last sample time).

    Returns
    -------
    BatchMargins
        With B = 1.
    """
    arm, task = scenario.arm, scenario.task
    q, dq, ddq, tau = (np.asarray(a, float)[None] for a in (resp.q, resp.dq, resp.ddq,
                                                            resp.tau))
    t = np.asarray(resp.t, float)[None]
    T = float(resp.t[-1]) if duration is None else float(duration)
    xx = np.zeros((1, 0)) if x is None else np.atleast_2d(np.asarray(x, float))
    parts = (kinematic_margins(t, q, dq, ddq, arm.limits, task),
             order_margin(xx, xx.shape[1]),
             torque_margin(t, tau, arm.limits),
             endpoint_margin(np.asarray(resp.tip, float)[None, -1], np.asarray(task.goal),
                             task.tolerance, T))
    return BatchMargins.merge(*parts)


def response_margins(scenario, resp, x: np.ndarray | None = None) -> tuple[Margin, ...]:
    """Every margin of one simulated motion as :class:`Margin` records (``simulate``)."""
    return response_batch_margins(scenario, resp, x).record(0)
