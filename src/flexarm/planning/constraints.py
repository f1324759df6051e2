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
without an ordering constraint) is ``+inf``.

How the margins are computed (issue 9, item 1)
----------------------------------------------
*Kinematic margins are exact* when the motion comes from a profile family
(:func:`exact_kinematic_margins`): every family gives its motion as piecewise
polynomials (:meth:`flexarm.profiles.Profile.pieces`), and the extrema of q,
q' and q'' on each piece are at the piece ends or at real roots of the next
derivative inside the piece. No blend, however narrow, can hide between
samples. (Only for a motion known by samples, e.g. an open-loop replay, are
they taken on the samples: :func:`kinematic_margins`.)

*Torque and the other sampled margins* use a grid adapted to the profile
(:func:`flexarm.profiles.adapted_grid` with :data:`PER_PIECE` samples between
consecutive break points of any joint), so every blend gets its own dense
samples whatever its width. ``tests/planning/test_grid_refinement.py`` checks
that refining it 32x changes no margin by more than 0.1 % of the limit (or of
the quantity, where it exceeds the limit) for random designs over the whole
box and for tiny blends (za = 3e-4, 1 - zb = 3e-4, za = zb), both presets,
trapezoid and spline, DLCC and min-time margins.

*The arm rests before and after the motion*: the static holding torque
(gravity and payload, zero rate and acceleration) at the start and goal poses
is part of the torque constraint, as two extra samples at t = 0 and t = T
(:func:`with_rest_samples`). For the rigid model this is the gravity vector;
a profile whose acceleration does not vanish at the ends (the spline) makes
it differ from the first and last motion samples.

*Flexible models* integrate on a time grid (:mod:`flexarm.dynamics.integrate`
steps to every output sample, sub-stepping by ``model.time_step`` and
interpolating the joint motion between samples). They are simulated on the
sorted union of the uniform constraint grid (:func:`constraint_grid`, the
model's grid refined to >= :data:`MIN_SAMPLES`) and the adapted samples
(:func:`simulation_grid`): the integrator then sees each blend through its own
samples, and the torque, sampled on that union, is checked on the adapted
points as for the rigid model. The kinematic margins do not depend on the
integration and are taken exactly from the trajectory's pieces. The rigid
model needs no integration and uses the adapted grid alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexarm import kinematics
from flexarm.arm import Limits, Task

__all__ = [
    "CONSTRAINTS",
    "PER_PIECE",
    "exact_kinematic_margins",
    "hold_endpoint_margin",
    "motion_margins",
    "response_torque_endpoint",
    "rest_holding_torques",
    "profile_trajectory",
    "simulation_grid",
    "with_rest_samples",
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
"""Minimum number of samples of the uniform constraint grid over [0, T]."""

PER_PIECE = 128
"""Samples between consecutive break points of the adapted grid
(:func:`flexarm.profiles.adapted_grid`). Chosen by
``tests/planning/test_grid_refinement.py``: a 32x finer adapted grid changes no
margin by more than 0.1 % for every design in the box (see the module docstring)."""

_UNITS = {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s^2", "torque": "N m",
          "endpoint": "m", "singularity": "rad", "order": "1", "settled": "m",
          "jerk": "rad/s^3", "torque_speed": "N m", "power": "W"}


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

    @classmethod
    def from_dict(cls, name: str, data: dict) -> Margin:
        """The inverse of :meth:`to_dict` (a None value is +inf if it was satisfied, nan
        otherwise; other None numbers nan)."""
        def num(v, missing=math.nan):
            return missing if v is None else float(v)

        value = num(data.get("value"), math.inf if data.get("satisfied") else math.nan)
        joint = data.get("joint")
        return cls(name=name, value=value, time=num(data.get("time")),
                   joint=None if joint is None else int(joint),
                   quantity=num(data.get("quantity")), limit=num(data.get("limit")),
                   unit=str(data.get("unit", "1")))


def margins_from_dict(data: dict[str, dict]) -> tuple[Margin, ...]:
    """Margins from their ``{name: Margin.to_dict()}`` form, in its order."""
    return tuple(Margin.from_dict(name, d) for name, d in data.items())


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
        """The margins of row b as :class:`Margin` records, in :data:`CONSTRAINTS` order.

        Extra margins of an objective (e.g. ``settled`` of min-settled-time) follow.
        """
        out = []
        for k in CONSTRAINTS + tuple(n for n in self.value if n not in CONSTRAINTS):
            j = int(self.joint[k][b])
            out.append(Margin(name=k, value=float(self.value[k][b]),
                              time=float(self.time[k][b]), joint=None if j < 0 else j + 1,
                              quantity=float(self.quantity[k][b]),
                              limit=float(self.limit[k][b]), unit=_UNITS.get(k, "1")))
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


def order_margin(x: np.ndarray, profile) -> dict:
    """Ordering margin of design vectors, as the profile family defines it.

    Parameters
    ----------
    x : array, shape (B, n_params)
    profile : Profile
        Its :meth:`~flexarm.profiles.Profile.order_margin` (+inf if the family
        has no ordering constraint).

    Returns
    -------
    dict
        ``{"order": (value, time, joint, quantity, limit)}``.
    """
    return profile.order_margin(np.atleast_2d(np.asarray(x, dtype=float)))


def exact_kinematic_margins(pp, T, limits: Limits, task: Task) -> dict:
    """Joint-range, velocity, acceleration and singularity margins, exact (eq. 3.2).

    The extrema of q, q' = dq/dzeta and q'' on each piece of ``pp`` are found
    from the piece ends and the real roots of the next derivative inside the
    piece (:meth:`flexarm.profiles.PiecewisePoly.extrema`); time derivatives are
    q' / T and q'' / T^2 (eq. 3.3).

    Parameters
    ----------
    pp : PiecewisePoly
        The profile of B candidates, breaks (B, m, P + 1).
    T : float or array, shape (B,)
        Transfer times, s.
    limits : Limits
    task : Task

    Returns
    -------
    dict
        ``{name: (value, time, joint, quantity, limit)}``, arrays shape (B,), for
        "position", "velocity", "acceleration" and "singularity", and "jerk" when
        ``limits.jerk`` is set (:func:`flexarm.planning.motor.jerk_margin`).
    """
    B, m = pp.breaks.shape[:2]
    T = np.broadcast_to(np.asarray(T, dtype=float), (B,))
    r = np.arange(B)
    d1 = pp.derivative()
    d2 = d1.derivative()
    kv = np.asarray(limits.velocity, dtype=float)
    ka = np.asarray(limits.acceleration, dtype=float)
    peak_v, zv = d1.peak_abs()
    peak_a, za = d2.peak_abs()
    rv = peak_v / T[:, None] / kv
    ra = peak_a / T[:, None] ** 2 / ka
    jv, ja = np.argmax(rv, 1), np.argmax(ra, 1)
    out = {
        "velocity": (1.0 - rv[r, jv], zv[r, jv] * T, jv, peak_v[r, jv] / T, kv[jv]),
        "acceleration": (1.0 - ra[r, ja], za[r, ja] * T, ja, peak_a[r, ja] / T**2, ka[ja]),
    }
    nan = np.full(B, np.nan)
    none = np.full(B, -1)
    lo, hi, zlo, zhi = pp.extrema()                         # (B, m, P)
    if limits.position is None:
        out["position"] = (np.full(B, np.inf), nan, none, nan, nan)
    else:
        plo, phi_ = np.array(limits.position, dtype=float).T
        half = 0.5 * (phi_ - plo)
        dlo = (lo - plo[None, :, None]) / half[None, :, None]     # distance of the minimum
        dhi = (phi_[None, :, None] - hi) / half[None, :, None]
        use_hi = dhi < dlo
        dist = np.where(use_hi, dhi, dlo).reshape(B, -1)
        k = np.argmin(dist, axis=1)
        j, _ = np.divmod(k, lo.shape[2])
        zz = np.where(use_hi, zhi, zlo).reshape(B, -1)[r, k]
        qq = np.where(use_hi, hi, lo).reshape(B, -1)[r, k]
        near = np.where(use_hi.reshape(B, -1)[r, k], phi_[j], plo[j])
        out["position"] = (dist[r, k], zz * T, j, qq, near)
    if m < 2:
        out["singularity"] = (np.full(B, np.inf), nan, none, nan, nan)
    else:
        s = float(task.singularity_margin)
        scale = s if s > 0 else 0.5 * np.pi
        ilo, ihi = lo[:, 1:], hi[:, 1:]                      # inner joints (B, m-1, P)
        # distance of an angle from {k pi} (kinematics.singularity_distance, one joint)
        dlo_, dhi_ = (np.minimum(np.mod(a, np.pi), np.pi - np.mod(a, np.pi)) for a in (ilo, ihi))
        dist_end = np.minimum(dlo_, dhi_)
        z_end = np.where(dlo_ <= dhi_, zlo[:, 1:], zhi[:, 1:])
        kpi = np.ceil(ilo / np.pi) * np.pi
        cross = kpi <= ihi                                   # q_j passes a multiple of pi
        d = np.where(cross, 0.0, dist_end)
        zc = np.where(cross, _first_crossing(pp, kpi), z_end)
        flat = d.reshape(B, -1)
        k = np.argmin(flat, axis=1)
        j, _ = np.divmod(k, ilo.shape[2])
        dd = flat[r, k]
        out["singularity"] = ((dd - s) / scale, zc.reshape(B, -1)[r, k] * T, j + 1, dd,
                              np.full(B, s))
    if limits.jerk is not None:
        from .motor import jerk_margin

        out.update(jerk_margin(pp, T, limits))
    return out


def _first_crossing(pp, level: np.ndarray) -> np.ndarray:
    """Normalized time of the first crossing of ``level`` (B, m-1, P) by q_j, j >= 1."""
    from flexarm.profiles import real_roots_in

    c = pp.coef[:, 1:].copy()
    c[..., 0] -= level
    w = pp.widths[:, 1:]
    roots = real_roots_in(c, w)
    at0 = np.abs(c[..., 0]) <= 1e-15
    first = np.where(at0, 0.0, np.nanmin(np.where(np.isfinite(roots), roots, np.inf), -1))
    first = np.where(np.isfinite(first), first, w)          # the crossing is at the end
    return pp.breaks[:, 1:, :-1] + first


def with_rest_samples(zeta: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                      q0: np.ndarray, q1: np.ndarray):
    """Append the rest poses before and after the motion as two samples.

    The arm holds the start pose before t = 0 and the goal pose after t = T
    with zero rate and acceleration; their static holding torque belongs to the
    torque constraint.

    Parameters
    ----------
    zeta : array, shape (B, N)
    q, dq, ddq : arrays, shape (B, N, m)
    q0, q1 : arrays, shape (m,)

    Returns
    -------
    zeta, q, dq, ddq
        Shapes (B, N + 2) and (B, N + 2, m); the last two samples are the start
        (zeta = 0) and goal (zeta = 1) at rest.
    """
    B = q.shape[0]
    rest = np.broadcast_to(np.stack([q0, q1])[None], (B, 2, q.shape[2]))
    z = np.zeros((B, 2, q.shape[2]))
    zeta = np.concatenate([np.broadcast_to(zeta, (B, zeta.shape[-1])),
                           np.broadcast_to([0.0, 1.0], (B, 2))], axis=1)
    return (zeta, np.concatenate([q, rest], 1), np.concatenate([dq, z], 1),
            np.concatenate([ddq, z], 1))


def simulation_grid(pp, b: int = 0, uniform: np.ndarray | None = None,
                    per_piece: int = PER_PIECE) -> np.ndarray:
    """Strictly increasing normalized times to simulate candidate b on.

    The adapted grid of candidate b (duplicates removed), joined with the
    uniform grid ``uniform`` if given (the flexible models' integration grid,
    see the module docstring).

    Returns
    -------
    array, shape (N,)
    """
    from flexarm.profiles import PiecewisePoly, adapted_grid

    one = PiecewisePoly(pp.breaks[b:b + 1], pp.coef[b:b + 1])
    z = adapted_grid(one, per_piece)[0]
    if uniform is not None:
        z = np.concatenate([z, np.asarray(uniform, dtype=float)])
    z = np.unique(z)
    # merge points closer than 1e-12 (rounding of equal break points)
    keep = np.concatenate([[True], np.diff(z) > 1e-12])
    keep[-1] = True
    z = z[keep]
    if z.size > 1 and z[-2] >= 1.0 - 1e-12:
        z = np.delete(z, -2)
    return z


def profile_trajectory(profile, x: np.ndarray, q0: np.ndarray, q1: np.ndarray,
                       duration: float, samples: int | None = None,
                       per_piece: int = PER_PIECE):
    """Trajectory of one design vector on the uniform grid plus the adapted samples.

    Parameters
    ----------
    profile : Profile
    x : array, shape (n_params,)
    q0, q1 : arrays, shape (m,)
    duration : float
        T, s.
    samples : int, optional
        Size of the uniform grid over [0, T] whose samples are all kept (None:
        the adapted grid alone).

    Returns
    -------
    Trajectory
        On :func:`simulation_grid` times, so that every blend is sampled.
    """
    from flexarm.models import Trajectory

    pp = profile.pieces(np.atleast_2d(x), q0, q1)
    uniform = None if samples is None else np.linspace(0.0, 1.0, int(samples))
    z = simulation_grid(pp, 0, uniform, per_piece)
    q, dq, ddq = pp.evaluate(z[None])
    T = float(duration)
    return Trajectory(t=z * T, q=q[0], dq=dq[0] / T, ddq=ddq[0] / T**2)


def hold_endpoint_margin(t: np.ndarray, tip: np.ndarray, goal: np.ndarray, tolerance: float,
                         duration: float) -> dict:
    """End-point margin over the hold: worst over [T, T + S] of 1 - |X_tip - X_goal| / eps.

    With no sample after T (no hold) this is :func:`endpoint_margin` at the last
    sample at or after T, i.e. the paper's check at t = T.

    Parameters
    ----------
    t : array, shape (N,)
        Sample times over [0, T + S], s.
    tip : array, shape (N, 2)
        Deformed tip, m.
    goal : array, shape (2,)
    tolerance : float
        epsilon, m.
    duration : float
        T, s.

    Returns
    -------
    dict
        ``{"endpoint": (value, time, joint, quantity, limit)}``, arrays shape (1,):
        the time is that of the largest tip error over the hold.
    """
    t = np.asarray(t, float)
    tip = np.asarray(tip, float)
    sel = np.flatnonzero(t >= float(duration) - 1e-9 * max(1.0, float(duration)))
    if sel.size == 0:
        sel = np.array([t.size - 1])
    err = np.linalg.norm(tip[sel] - np.asarray(goal, float), axis=-1)
    k = int(np.argmax(err))
    e = float(err[k])
    return {"endpoint": (np.array([1.0 - e / tolerance]), np.array([float(t[sel[k]])]),
                         np.full(1, -1), np.array([e]), np.full(1, float(tolerance)))}


def rest_holding_torques(model, arm, poses: np.ndarray, time_step: float) -> np.ndarray:
    """Joint torques that hold the arm at rest at each pose, shape (P, m), N m.

    A model whose links do not deform (``model.deforms`` false): the gravity torques
    (:func:`flexarm.dynamics.rigid.gravity`). Flexible models: the joint torque of
    the arm held still in its static equilibrium, from a three-sample rest
    simulation of ``model.prescribed`` (its initial state is the static
    deflection, so the torque includes the gravity of the deflected links).

    Parameters
    ----------
    model : Model
    arm : Arm
        With the payload.
    poses : array, shape (P, m)
        Joint angles, rad.
    time_step : float
        Spacing of the rest samples, s.
    """
    from flexarm.dynamics import rigid
    from flexarm.dynamics.protocol import Trajectory

    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    if not model.deforms and not arm.joints.elastic:   # elastic joints: their springs sag
        return rigid.gravity(arm, poses)
    rows = []
    for q in poses:
        qq = np.broadcast_to(q, (3, q.size)).copy()
        z = np.zeros_like(qq)
        resp = model.prescribed(arm, Trajectory(t=np.arange(3) * float(time_step), q=qq,
                                                dq=z, ddq=z))
        rows.append(np.asarray(resp.tau[0], float))
    return np.stack(rows)


def motion_margins(scenario, profile, x: np.ndarray, resp, duration: float | None = None,
                   holding: np.ndarray | None = None,
                   poses: tuple[np.ndarray, np.ndarray] | None = None) -> BatchMargins:
    """Every margin of one simulated profile motion, with exact kinematic margins.

    Parameters
    ----------
    scenario : Scenario
    profile : Profile
    x : array, shape (n_params,)
        The design vector that produced the motion.
    resp : Response
        The model's response to :func:`profile_trajectory` (torques and tip).
    duration : float, optional
        T (default the last sample time).
    holding : array, shape (2, m), optional
        Static holding torques at the start and goal poses (default: the rigid
        gravity torques of ``scenario.arm`` with its payload; a flexible model's
        are :func:`rest_holding_torques`).
    poses : (array (m,), array (m,)), optional
        Start and goal joint angles of the motion (default the inverse
        kinematics of the task's points; compensated poses otherwise).

    Returns
    -------
    BatchMargins
        B = 1; kinematic margins exact from the pieces, torque on the response's
        samples (the hold included, if the response covers [0, T + S]) plus the
        two rest poses, end point from the deformed tip: the worst over every
        sample at or after T (:func:`hold_endpoint_margin`; only t = T without
        a hold).
    """
    from flexarm.dynamics import rigid

    from .poses import joint_endpoints

    arm, task = scenario.arm, scenario.task
    q0, q1 = joint_endpoints(scenario) if poses is None else poses
    xx = np.atleast_2d(np.asarray(x, dtype=float))
    pp = profile.pieces(xx, q0, q1)
    T = float(resp.t[-1]) if duration is None else float(duration)
    if holding is None:
        holding = rigid.gravity(arm, np.stack([q0, q1]))
    parts = (exact_kinematic_margins(pp, T, arm.limits, task),
             order_margin(xx, profile),
             response_torque_endpoint(scenario, resp, T, holding))
    return BatchMargins.merge(*parts)


def response_torque_endpoint(scenario, resp, duration: float, holding: np.ndarray) -> dict:
    """The torque and end-point margins of one simulated motion (B = 1).

    Torque on the response's samples plus the two rest poses (holding torques at
    t = 0 and t = T), end point over every sample at or after T
    (:func:`hold_endpoint_margin`). The part of :func:`motion_margins` that depends
    on the tip mass (the DLCC root searches' phi, ``PlanningProblem.phi_of``).

    Parameters
    ----------
    scenario : Scenario
    resp : Response
    duration : float
        T, s.
    holding : array, shape (2, m)
        Holding torques at the start and goal poses, N m.

    Returns
    -------
    dict
        ``{"torque": ..., "endpoint": ...}`` as :func:`torque_margin` and
        :func:`hold_endpoint_margin`; with motor limits also ``torque_speed`` and
        ``power`` (:func:`flexarm.planning.motor.motor_margins`, same samples).
    """
    arm, task = scenario.arm, scenario.task
    T = float(duration)
    tau = np.concatenate([np.asarray(resp.tau, float), np.asarray(holding, float)])[None]
    t = np.concatenate([np.asarray(resp.t, float), [0.0, T]])[None]
    out = {**torque_margin(t, tau, arm.limits),
           **hold_endpoint_margin(resp.t, resp.tip, np.asarray(task.goal), task.tolerance, T)}
    if arm.limits.torque_speed is not None or arm.limits.power is not None:
        from .motor import motor_margins

        dq = np.concatenate([np.asarray(resp.dq, float), np.zeros((2, tau.shape[2]))])[None]
        out.update(motor_margins(t, dq, tau, arm.limits))
    return out


def response_batch_margins(scenario, resp, x: np.ndarray | None = None,
                           duration: float | None = None) -> BatchMargins:
    """Every margin of a motion known only by its samples, as a batch of one.

    For a profile motion use :func:`motion_margins` (exact kinematic margins).

    Parameters
    ----------
    scenario : Scenario
    resp : Response
        A model response with arrays of shape (N, m).
    x : array, optional
        Ignored (kept for compatibility); the ordering margin is +inf here.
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
    nan = np.full(1, np.nan)
    parts = (kinematic_margins(t, q, dq, ddq, arm.limits, task),
             {"order": (np.full(1, np.inf), nan, np.full(1, -1), nan, nan)},
             torque_margin(t, tau, arm.limits),
             endpoint_margin(np.asarray(resp.tip, float)[None, -1], np.asarray(task.goal),
                             task.tolerance, T))
    if arm.limits.torque_speed is not None or arm.limits.power is not None:
        from .motor import motor_margins

        parts = parts + (motor_margins(t, dq, tau, arm.limits),)
    return BatchMargins.merge(*parts)


def response_margins(scenario, resp, x: np.ndarray | None = None) -> tuple[Margin, ...]:
    """Every margin of one simulated motion as :class:`Margin` records (``simulate``)."""
    return response_batch_margins(scenario, resp, x).record(0)
