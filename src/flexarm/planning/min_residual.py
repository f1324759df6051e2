"""Minimum residual vibration over the hold, at fixed T and tip mass.

Minimum residual (issue 10, item 2)
    With the hold after arrival S = ``task.settle_time`` > 0 (joints at rest at
    the goal for t in [T, T + S], :mod:`flexarm.planning.settle`),

    .. math:: F = \\max_{t \\in [T, T + S]} |X_{tip}(t) - X_{goal}|,

    the residual amplitude of the deformed tip (m), at the fixed transfer time
    T (``task.duration``) and tip mass. The constraints are those of eq. (3.2)
    without the end-point accuracy, which the objective itself measures
    (the result's ``endpoint`` margin still says whether F <= epsilon).

    *Flexible models*: one simulation of [0, T + S] per design vector.
    *Rigid model*: the tip is at the goal from T on, F = 0 for every design
    (closed form; only the margins differ).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from flexarm.arm import Scenario
from flexarm.errors import ConfigError, FlexarmError
from flexarm.profiles import Profile

from .base import ClosedForm, ObjectiveSpec, PlanningProblem, Search

__all__ = ["MinResidualProblem", "require_hold"]


def require_hold(scenario: Scenario, objective: str) -> None:
    """ConfigError unless ``task.settle_time`` > 0 (the hold an objective measures)."""
    if not scenario.task.settle_time > 0:
        raise ConfigError("task.settle_time", scenario.task.settle_time,
                          f"must be > 0 for the {objective} objective (the hold after T "
                          "over which it is measured); e.g. --set task.settle_time=0.5")


class MinResidualProblem(PlanningProblem):
    """Minimum residual amplitude of the tip over the hold [T, T + S]."""

    spec = ObjectiveSpec(
        name="min-residual", label="minimum residual amplitude", unit="m", sense="min",
        fixes=("duration", "payload"), budgets=(("rigid", 200), ("flexible", 300)),
        rigid_surrogate="min-effort")
    objective = spec.name
    unit = spec.unit
    con_names = ("position", "velocity", "acceleration", "torque", "singularity", "order")

    def __init__(self, scenario: Scenario, profile: Profile, **kw: Any) -> None:
        require_hold(scenario, self.spec.name)
        super().__init__(scenario, profile, **kw)


class MinResidualClosedForm(ClosedForm):
    """Rigid model: F = 0 (the tip rests at the goal), margins closed-form."""

    def rows(self, X):
        pb = self.problem
        G = pb.rigid_margins(X, pb.duration, pb.payload).G(pb.con_names)
        return np.zeros(X.shape[0]), G

    def solve(self, x):
        pb = self.problem
        return 0.0, pb.duration, pb.payload, {"hold_simulated": False}


class MinResidualSearch(Search):
    """One simulation of [0, T + S] per design vector (any model)."""

    def one(self, x):
        pb = self.problem
        T = pb.duration
        try:
            resp = pb.simulate(x, T, pb.payload)
        except FlexarmError:
            return math.inf, np.full(pb.n_con, math.inf)
        bm = pb.response_margins(x, resp, T)
        hm = pb.hold(resp, T)
        return float(hm.residual_amplitude), bm.G(pb.con_names)[0]

    def solve(self, x):
        F, _ = self.one(x)
        pb = self.problem
        return float(F), pb.duration, pb.payload, {"feasible": bool(math.isfinite(F))}


MinResidualProblem.strategies = {"closed-form": MinResidualClosedForm,
                                 "search": MinResidualSearch}
