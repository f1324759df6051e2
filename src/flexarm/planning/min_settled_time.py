"""Minimum settled time: the moment the payload is at the goal for good, at fixed tip mass.

Minimum settled time (issue 10, item 2)
    .. math:: F = \\min_T \\; \\bigl(T + t_s(T)\\bigr),

    where t_s(T) is the settling time of the motion of duration T: the time
    after T from which the deformed tip stays within the settling band
    (``task.settle_tolerance``, default epsilon) until the end of the
    observation window T + S, S = ``task.settle_time`` > 0
    (:func:`flexarm.planning.settle.hold_metrics`). S is only the window: a
    motion is feasible if it settles within it (the ``settled`` margin
    1 - |X_tip(T + S) - X_goal| / band >= 0, the tip inside the band at the
    end of the window) and meets the torque and the other constraints over
    [0, T + S]; the end-point margin over the hold is reported, not imposed
    (the tip may swing outside the band early in the hold).

How T is chosen
    T is not a design variable of the optimizer: for each design vector the
    problem searches T itself (one simulation of [0, T + S] per trial T):

    1. scan ``time_points`` geometric points over [T_k, span x max(T_k, T_r)]
       (T_k = max(T_v, T_A), the exact kinematic bound; T_r the rigid
       minimum time at the tip mass; span = ``time_span``);
    2. polish the best scan point by a bounded Brent minimization
       (``time_refine`` iterations) between its two scan neighbours, an
       infeasible trial counting as T + 2 S.

    T + t_s(T) is neither convex nor continuous in T (t_s jumps by a half
    period when a swing peak crosses the band), so the scan decides the
    basin and the polish only improves within it: the resolution is the
    scan step (``info["scan_step"]``).

    *Rigid model*: t_s = 0 (the tip is at the goal from T on), so F is the
    rigid minimum time of eq. (3.6), closed-form (:mod:`.min_time`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from flexarm.arm import Scenario
from flexarm.errors import ConfigError, FlexarmError
from flexarm.profiles import Profile

from .base import ClosedForm, ObjectiveOption, ObjectiveSpec, PlanningProblem, Search
from .constraints import BatchMargins
from .min_residual import require_hold
from .min_time import MinTimeProblem

__all__ = ["MinSettledTimeProblem", "settled_margin"]

STATIC = ("position", "singularity", "order")


def settled_margin(t: np.ndarray, tip: np.ndarray, goal, band: float) -> dict:
    """The ``settled`` margin 1 - |X_tip(T + S) - X_goal| / band (last sample).

    Parameters
    ----------
    t : array, shape (N,)
    tip : array, shape (N, 2)
    goal : array, shape (2,)
    band : float
        Settling band, m.

    Returns
    -------
    dict
        ``{"settled": (value, time, joint, quantity, limit)}``, arrays shape (1,).
    """
    e = float(np.linalg.norm(np.asarray(tip, float)[-1] - np.asarray(goal, float)))
    return {"settled": (np.array([1.0 - e / band]), np.array([float(np.asarray(t)[-1])]),
                        np.full(1, -1), np.array([e]), np.full(1, float(band)))}


class MinSettledTimeProblem(PlanningProblem):
    """Minimum T + settling time at a fixed tip mass (observation window S).

    Extra parameters
    ----------------
    time_points : int
        Scan points of the search on T per design vector (>= 2).
    time_span : float
        The scan covers [T_k, time_span x max(T_k, T_r)] (> 1).
    time_refine : int
        Iterations of the bounded Brent polish (0: none).
    """

    spec = ObjectiveSpec(
        name="min-settled-time", label="minimum settled time (T + settling time)", unit="s",
        sense="min", fixes=("payload",), budgets=(("rigid", 4000), ("flexible", 120)),
        options=(ObjectiveOption("time_points", 6, "scan points of the search on T"),
                 ObjectiveOption("time_span", 2.0, "scan up to time_span x the rigid T*"),
                 ObjectiveOption("time_refine", 6, "Brent polish iterations on T")),
        rigid_surrogate="min-time")
    objective = spec.name
    unit = spec.unit
    con_names = ("position", "singularity", "order", "torque", "settled")

    def __init__(self, scenario: Scenario, profile: Profile, *, time_points: int = 6,
                 time_span: float = 2.0, time_refine: int = 6, **kw: Any) -> None:
        require_hold(scenario, self.spec.name)
        lim = scenario.arm.limits
        if lim.jerk is not None or lim.torque_speed is not None or lim.power is not None \
                or scenario.arm.joints.has_friction:
            raise ConfigError("objective", self.spec.name, "does not support limits.jerk, "
                              "limits.torque_speed, limits.power or joint friction yet; use "
                              "min-time or dlcc with a hold")
        for name, v, lo in (("time_points", time_points, 2), ("time_refine", time_refine, 0)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= 1000:
                raise ConfigError(name, v, f"must be an integer in [{lo}, 1000]")
        if isinstance(time_span, bool) or not isinstance(time_span, (int, float)) \
                or not (math.isfinite(time_span) and time_span > 1):
            raise ConfigError("time_span", time_span, "must be a number > 1")
        self.time_points = int(time_points)
        self.time_span = float(time_span)
        self.time_refine = int(time_refine)
        super().__init__(scenario, profile, **kw)
        self._mt = MinTimeProblem(scenario, profile, payload=self.payload,
                                  tip_inertia=self.tip_inertia, per_piece=self.per_piece)

    def __getstate__(self) -> dict:
        state = super().__getstate__()
        state["_mt"] = self._mt        # its own __getstate__ drops its model
        return state

    def response_margins(self, x, resp, T, mass=None) -> BatchMargins:
        """Every margin, plus ``settled`` (the tip in the band at T + S)."""
        bm = super().response_margins(x, resp, T, mass)
        task = self.scenario.task
        if not self.deforms:
            part = {"settled": (np.ones(1), np.array([T + task.settle_time]), np.full(1, -1),
                                np.zeros(1), np.full(1, task.settle_band))}
        else:
            part = settled_margin(resp.t, resp.tip, task.goal, task.settle_band)
        fields = {f: {**getattr(bm, f)} for f in ("value", "time", "joint", "quantity",
                                                   "limit")}
        for f, v in zip(fields, part["settled"], strict=True):
            fields[f]["settled"] = np.asarray(v)
        return BatchMargins(**fields)

    def trial(self, x: np.ndarray, T: float) -> dict:
        """One trial T: ``J`` = T + t_s (inf if infeasible), torque and settled margins."""
        task = self.scenario.task
        try:
            resp = self.simulate(x, T, self.payload)
        except FlexarmError:
            return {"T": T, "J": math.inf, "torque": -1.0, "settled": -1.0}
        bm = super().response_margins(x, resp, T, self.payload)
        tm = float(bm.value["torque"][0])
        sm = float(settled_margin(resp.t, resp.tip, task.goal, task.settle_band)
                   ["settled"][0][0])
        hm = self.hold(resp, T)
        ok = tm >= 0 and sm >= 0 and hm.settled
        return {"T": T, "J": T + hm.settling_time if ok else math.inf, "torque": tm,
                "settled": sm, "settling_time": hm.settling_time}

    def settled_time(self, x: np.ndarray) -> tuple[dict, dict]:
        """Best trial of one design vector (see the module notes) and the search info."""
        n0 = self.n_sim
        tb = self._mt.bands(x)
        Tk = float(max(tb.T_v[0], tb.T_A[0]))
        Tr = float(tb.T_min[0]) if bool(tb.feasible[0]) else Tk
        Ts = np.geomspace(Tk, self.time_span * max(Tk, Tr), self.time_points)
        trials = [self.trial(x, float(T)) for T in Ts]
        S = self.scenario.task.settle_time
        k = int(np.argmin([tr["J"] for tr in trials]))
        best = trials[k]
        if math.isfinite(best["J"]) and self.time_refine > 0:
            a = float(Ts[max(k - 1, 0)])
            b = float(Ts[min(k + 1, Ts.size - 1)])
            seen = {}

            def J(T: float) -> float:
                tr = self.trial(x, float(T))
                seen[float(T)] = tr
                return tr["J"] if math.isfinite(tr["J"]) else T + 2 * S

            if b > a:
                minimize_scalar(J, bounds=(a, b), method="bounded",
                                options={"maxiter": self.time_refine, "xatol": 1e-4})
            for tr in seen.values():
                if tr["J"] < best["J"]:
                    best = tr
        if not math.isfinite(best["J"]):
            # the least violated trial (for the optimizer's constraint handling)
            best = max(trials, key=lambda tr: min(tr["torque"], tr["settled"]))
        info = {"n_sim": self.n_sim - n0, "T_k": Tk, "scan": [float(v) for v in Ts],
                "scan_step": float(np.max(np.diff(Ts))),
                "settling_time": best.get("settling_time")}
        return best, info


class MinSettledTimeClosedForm(ClosedForm):
    """Rigid model: t_s = 0, so the rigid minimum time (closed form of eq. 3.6)."""

    def rows(self, X):
        pb = self.problem
        mt = pb._mt
        F, Gm = mt.strategies["closed-form"](mt).rows(X)
        G = np.column_stack([Gm[:, mt.con_names.index(k)] for k in pb.con_names[:-1]]
                            + [np.full(X.shape[0], -1.0)])
        return F, G

    def solve(self, x):
        mt = self.problem._mt
        T, T2, mass, info = mt.strategies["closed-form"](mt).solve(x)
        return T, T2, mass, {**info, "settling_time": 0.0}


class MinSettledTimeSearch(Search):
    """Per design vector a scan and polish over T (one simulation per trial)."""

    def one(self, x):
        pb = self.problem
        X = x[None]
        Tk = float(np.max([pb._mt.bands(X).T_v[0], pb._mt.bands(X).T_A[0]]))
        parts = pb._static_margins(X, pb.pieces(X), np.array([Tk]))
        g = np.zeros(pb.n_con)
        for i, k in enumerate(STATIC):
            v = parts[k][0][0]
            g[i] = -1.0 if np.isposinf(v) else -v
        if np.any(g > 0):
            return Tk + 2 * pb.scenario.task.settle_time, g
        best, _ = pb.settled_time(x)
        g[pb.con_names.index("torque")] = -best["torque"]
        g[pb.con_names.index("settled")] = -best["settled"]
        J = best["J"] if math.isfinite(best["J"]) else best["T"] + 2 * pb.scenario.task.settle_time
        return J, g

    def solve(self, x):
        pb = self.problem
        best, info = pb.settled_time(x)
        info["feasible"] = bool(math.isfinite(best["J"]))
        return best["J"], best["T"], pb.payload, info


MinSettledTimeProblem.strategies = {"closed-form": MinSettledTimeClosedForm,
                                    "search": MinSettledTimeSearch}
