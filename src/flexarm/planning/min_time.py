"""Minimum-time objective at a fixed tip mass.

Minimum time (eq. 3.6)
    ``F = T*``, the smallest feasible transfer time at a fixed tip mass.

    *Rigid model*: T* = max(T_v, T_A, T_lower) from the bands of
    :mod:`flexarm.planning.timescale`, feasible iff T* <= T_upper.

    *Flexible models*: flexible dynamics do **not** scale with 1/T^2 (the
    vibration excited by the motion depends on T relative to the natural
    periods, and the deformed-tip accuracy at T is a property of the whole
    history), so T* is found by a search on T with one simulation per trial
    of ``phi(T) = min(torque margin, end-point margin)``. The kinematic bound
    T_k = max(T_v, T_A) is exact for every model and is tried first. Else,
    from the rigid T*, T grows by x 1.25 until feasible (T_hi); the feasible
    set in T need not be an interval (the vibration at arrival depends on T
    relative to the natural periods; with a hold the end-point margin swings
    with the phase of arrival), so [T_k, T_hi] is scanned at ``time_scan``
    geometric intervals and the lower end of the first feasible window is
    refined by Brent (:func:`~.search1d.feasible_windows`). Resolution: a
    window narrower than the scan step (``info["scan_step"]``) can be missed.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace
from typing import Any

import numpy as np

from flexarm.arm import Scenario
from flexarm.errors import ConfigError
from flexarm.models import Trajectory
from flexarm.profiles import Profile

from .base import ClosedForm, ObjectiveOption, ObjectiveSpec, PlanningProblem, Search
from .constraints import with_rest_samples
from .search1d import GUESS_WIDTH, false_position
from .timescale import TimeBands, kinematic_times, rigid_time_terms, time_bands

__all__ = ["MinTimeProblem", "fast_time"]

log = logging.getLogger(__name__)


class MinTimeProblem(PlanningProblem):
    """Minimum transfer time at a fixed tip mass (eq. 3.6).

    Extra parameters
    ----------------
    time_tol : float
        Absolute tolerance of the flexible search on T, s.
    time_max : float
        Largest T tried by the flexible search, s.
    time_scan : int
        Scan intervals of the flexible search over the feasible windows in T.
    """

    spec = ObjectiveSpec(
        name="min-time", label="minimum transfer time", unit="s", sense="min",
        fixes=("payload",), budgets=(("rigid", 4000), ("flexible", 600)),
        options=(ObjectiveOption("time_tol", 1e-5, "tolerance of the flexible search on T, s"),
                 ObjectiveOption("time_max", 60.0, "largest T tried by the flexible search, s"),
                 ObjectiveOption("time_scan", 6, "scan intervals of the flexible search in T")),
        multifidelity=True, smooth="time", bound=True)
    objective = spec.name
    unit = spec.unit
    con_names = ("position", "singularity", "order", "endpoint", "torque")

    def __init__(self, scenario: Scenario, profile: Profile, *, time_tol: float = 1e-5,
                 time_max: float = 60.0, time_scan: int = 6, **kw: Any) -> None:
        if isinstance(time_scan, bool) or not isinstance(time_scan, (int, np.integer)) \
                or not 1 <= time_scan <= 1000:
            raise ConfigError("time_scan", time_scan, "must be an integer in [1, 1000]")
        self.time_scan = int(time_scan)
        self.time_tol = float(time_tol)
        self.time_max = float(time_max)
        self._static_goal_error: float | None = None
        super().__init__(scenario, profile, **kw)
        if np.allclose(self.q0, self.q1, rtol=0.0, atol=1e-12):
            raise ConfigError("task.goal", list(scenario.task.goal),
                              "equals task.start: a motion of zero length has no minimum "
                              "transfer time (T* = 0); give a goal away from the start")

    def bands(self, X: np.ndarray) -> TimeBands:
        """Rigid time bands of a batch (eqs. 3.3-3.5) at the problem's tip mass."""
        pp = self.pieces(X)
        _, q, dq, ddq = with_rest_samples(*self.path(X, pp), *self.poses())
        mass = self.payload
        h, Q = rigid_time_terms(self.scenario.arm, q, dq, ddq, payload_mass=mass,
                                payload_inertia=float(self.tip_inertia(mass)))
        lim = self.scenario.arm.limits
        tb = time_bands(dq, ddq, h, Q, lim.velocity, lim.acceleration, lim.torque)
        # the kinematic bounds exactly, from the pieces' peaks (eq. 3.3)
        T_v, T_A = kinematic_times(pp, lim.velocity, lim.acceleration)
        T_J = None
        if lim.jerk is not None:
            from .motor import jerk_time

            T_J = jerk_time(pp, lim.jerk)
        return replace(tb, T_v=T_v, T_A=T_A, T_J=T_J)

    # -- hooks of the multi-fidelity pipeline ------------------------------------------
    def estimate(self, x, tol, guess=None):
        """(F = T*, G, n_sim) from :func:`fast_time` (the static margins at T_k first)."""
        tb = self.bands(x[None])
        Tk = float(max(tb.T_v[0], tb.T_A[0]))
        g = self.static_g(x, Tk)
        if np.any(g > 0):
            return Tk, g, 0
        T, n = fast_time(self, x, tol, guess)
        if not math.isfinite(T):
            g[self.con_names.index("torque")] = 1.0
            return self.time_max, g, n
        return T, g, n

    def epigraph_point(self, v):
        """The epigraph scalar is T at the fixed tip mass: (v, payload)."""
        return float(v), self.payload

    @property
    def value_cap(self):
        return self.time_max

    def epigraph_margins(self, x, T):
        """The kinematic time bounds ``1 - T_v / T`` and ``1 - T_A / T`` (eqs. 3.3-3.4:
        the velocity and acceleration limits, which min time has no margin entry for)."""
        tb = self.bands(np.asarray(x, float)[None])
        out = [1.0 - float(tb.T_v[0]) / T, 1.0 - float(tb.T_A[0]) / T]
        if tb.T_J is not None:       # limits.jerk: the jerk's time bound
            out.append(1.0 - float(tb.T_J[0]) / T)
        return np.array(out)

    def static_goal_error(self) -> float:
        """Tip error of the arm held at rest at the goal pose with the payload, m.

        The flexible models start from static equilibrium, so a short hold gives the
        static sag at the goal (0 for the rigid model). Computed once per problem.
        """
        if self._static_goal_error is None:
            qg = self.poses(self.payload)[1]
            q = np.broadcast_to(qg, (3, qg.size)).copy()
            z = np.zeros_like(q)
            dt = self.scenario.model.time_step
            traj = Trajectory(t=np.arange(3) * dt, q=q, dq=z, ddq=z)
            resp = self.model.prescribed(self.arm_with(self.payload), traj)
            self.n_sim += 1
            self._static_goal_error = float(np.linalg.norm(
                np.asarray(resp.tip[0]) - np.asarray(self.scenario.task.goal)))
        return self._static_goal_error

    def flexible_time(self, x: np.ndarray) -> tuple[float, dict]:
        """T* of one candidate on a flexible model by a bracketed search on T."""
        n0 = self.n_sim
        sag = self.static_goal_error()
        if sag > self.scenario.task.tolerance:
            # the arm cannot even hold the goal within epsilon at rest: as T grows the
            # motion becomes quasi-static and ends at this sag, so no T is accepted
            # (without this check every such design costs a search up to time_max)
            return math.nan, {"n_sim": self.n_sim - n0, "static_goal_error": sag}
        from .search1d import feasible_windows

        tb = self.bands(x)
        Tk = float(tb.T_kin[0])
        Tr = float(tb.T_min[0]) if bool(tb.feasible[0]) else Tk
        T0 = max(Tk, Tr)
        mass = self.payload
        known: dict[float, float] = {}

        def phi(T: float) -> float:
            T = float(T)
            if T not in known:
                known[T] = self.phi(x, T, mass)
            return known[T]

        if phi(Tk) >= 0:
            return Tk, {"n_sim": self.n_sim - n0, "binding": "kinematic"}
        hi = T0
        while phi(hi) < 0:
            hi = hi * 1.25
            if hi > self.time_max:
                return math.nan, {"n_sim": self.n_sim - n0,
                                  "phi_at_time_max": known[max(known)]}
        w = feasible_windows(phi, Tk, hi, n=self.time_scan, xtol=self.time_tol,
                             geometric=True, refine="first")
        T_star = float(w.lowest)
        return T_star, {"n_sim": self.n_sim - n0, "bracket": [Tk, hi], "binding": "dynamic",
                        "windows": w.to_list(), "scan_step": w.step}


def fast_time(pb, x: np.ndarray, tol: float, guess: float | None = None
              ) -> tuple[float, int]:
    """Short estimate of the flexible T* of one min-time candidate.

    The exact kinematic bound T_k first (one simulation); if phi(T_k) < 0,
    bracket above it from the rigid T* (or from ``guess``, a nearby design's T*:
    ``guess (1 -+ GUESS_WIDTH)``) and refine by false position.

    Returns
    -------
    T : float
        The feasible end of the final bracket; nan if none below ``time_max``.
    n_sim : int
    """
    n0 = pb.n_sim
    if pb.static_goal_error() > pb.scenario.task.tolerance:
        return math.nan, pb.n_sim - n0
    mass = pb.payload
    tb = pb.bands(x)
    Tk = float(max(tb.T_v[0], tb.T_A[0]))

    def phi(T):
        return pb.phi(x, T, mass)

    fk = phi(Tk)
    if fk >= 0:
        return Tk, pb.n_sim - n0
    a, fa = Tk, fk                      # infeasible end
    if guess is not None and math.isfinite(guess) and guess * (1 - GUESS_WIDTH) > Tk:
        lo = guess * (1 - GUESS_WIDTH)
        f_lo = phi(lo)
        if f_lo >= 0:
            b, fb = lo, f_lo
        else:
            a, fa = lo, f_lo
            b = guess * (1 + GUESS_WIDTH)
            fb = phi(b)
    else:
        Tr = float(tb.T_min[0]) if bool(tb.feasible[0]) else Tk
        b = max(Tr, Tk * (1 + 1e-3)) * 1.02
        fb = phi(b)
    while fb < 0:
        a, fa = b, fb
        b *= 1.25
        if b > pb.time_max:
            return math.nan, pb.n_sim - n0
        fb = phi(b)
    # bracket with the feasible end first
    b2, fb2, a2, fa2 = false_position(phi, b, fb, a, fa, tol)
    return b2, pb.n_sim - n0


class MinTimeReference(ClosedForm):
    """Rigid closed form of :class:`MinTimeProblem`, numpy reference path.

    Kept callable (``rigid_strategy="reference"``) as the independent check of
    the fused path :class:`MinTimeClosedForm`.
    """

    name = "reference"

    def rows(self, X):
        pb = self.problem
        tb = pb.bands(X)
        Tmin = tb.T_min
        Tk = tb.T_kin
        finite = np.isfinite(Tmin)
        T_eval = np.where(finite, Tmin, Tk)
        bm = pb.rigid_margins(X, T_eval, pb.payload)
        G = bm.G(pb.con_names)
        with np.errstate(invalid="ignore", divide="ignore"):
            g_t = np.where(finite, (Tmin - tb.T_upper) / Tmin, 1.0 - bm.value["torque"])
        # clamp the feasible side at -1: an unbounded torque band gives g_t = -inf, which
        # breaks finite-difference gradients (SLSQP) although Deb's rules do not mind
        G[:, pb.con_names.index("torque")] = np.where(
            finite & (g_t <= 0), np.maximum(np.minimum(g_t, 0), -1.0), np.maximum(g_t, 1e-12))
        return T_eval, G

    def solve(self, x):
        pb = self.problem
        tb = pb.bands(x)
        ok = bool(tb.feasible[0])
        T = float(tb.T_min[0]) if ok else math.nan
        info = {"T_v": float(tb.T_v[0]), "T_A": float(tb.T_A[0]),
                **({} if tb.T_J is None else {"T_J": float(tb.T_J[0])}),
                "T_lower": float(tb.T_lower[0]), "T_upper": float(tb.T_upper[0]),
                "binding": tb.binding()[0], "feasible": ok,
                "feasible_set": tb.sets()[0].to_list()}
        return T, T, pb.payload, info


class MinTimeClosedForm(MinTimeReference):
    """Rigid closed form of :class:`MinTimeProblem` through the fused kernel.

    The torque bands (eqs. 3.4-3.6) and the torque margin at the evaluation
    time come from one compiled call over the batch
    (:func:`flexarm.planning._rigid_kernel.mintime_batch`, on the problem's
    adapted grid with the rest samples), with the exact kinematic bound
    max(T_v, T_A) of the pieces (eq. 3.3) as ``T_kin``; the other margins are
    batched numpy over the pieces. F and G equal :class:`MinTimeReference`'s to
    1e-9 (``tests/planning/test_fused_strategy.py``).
    """

    name = "closed-form"

    def evaluate(self, X):
        from . import _rigid_kernel as rk
        from ._margin_kernel import static_values

        pb = self.problem
        X = np.atleast_2d(X)
        pp = pb.pieces(X)
        lim = pb.scenario.arm.limits
        # the kinematic times and the T-independent margins (position, singularity) in
        # one compiled pass; min time has no velocity or acceleration margin
        kin = (static_values(pp, 1.0, lim, pb.scenario.task)
               if not {"velocity", "acceleration"} & set(pb.con_names) else None)
        if kin is not None:
            T_v, T_A = kin["T_v"], kin["T_A"]
        else:
            T_v, T_A = kinematic_times(pp, lim.velocity, lim.acceleration)
        Tk = np.maximum(T_v, T_A)
        if lim.jerk is not None:        # the jerk's time bound T_J (eq. 3.3's analogue)
            from .motor import jerk_time

            Tk = np.maximum(Tk, jerk_time(pp, lim.jerk))
        out = rk.mintime_batch(pb.scenario.arm, pp.breaks, pp.coef, pb.per_piece, pb.payload,
                               float(pb.tip_inertia(pb.payload)), T_kin=Tk)
        T_min, T_eval = out["T_min"], out["T_eval"]
        G = pb.rigid_static_G(X, pp, T_eval, {"torque": out["torque"]}, kin)
        finite = np.isfinite(T_min)
        with np.errstate(invalid="ignore", divide="ignore"):
            g_t = np.where(finite, (T_min - out["T_upper"]) / T_min, 1.0 - out["torque"][0])
        G[:, pb.con_names.index("torque")] = np.where(
            finite & (g_t <= 0), np.maximum(np.minimum(g_t, 0), -1.0), np.maximum(g_t, 1e-12))
        return T_eval, G


class MinTimeSearch(Search):
    """Simulation-based search of :class:`MinTimeProblem` (any model)."""

    def one(self, x):
        pb = self.problem
        X = x[None]
        tb = pb.bands(X)
        Tk = float(tb.T_kin[0])
        g = pb.static_g(x, Tk)
        if np.any(g > 0):
            return Tk, g
        T_star, info = pb.flexible_time(x)
        if not math.isfinite(T_star):
            g[pb.con_names.index("torque")] = 1.0
            return pb.time_max, g
        return T_star, g

    def solve(self, x):
        pb = self.problem
        T, info = pb.flexible_time(x)
        info["feasible"] = bool(math.isfinite(T))
        return T, T, pb.payload, info


MinTimeProblem.strategies = {"closed-form": MinTimeClosedForm, "reference": MinTimeReference,
                             "search": MinTimeSearch}
