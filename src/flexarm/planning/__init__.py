"""Planning layer: constraint margins, time scaling, DLCC / min-time / min-effort problems.

Entry point: :func:`plan` (returns a :class:`PlanResult`); :func:`evaluate_candidate`
re-checks one design vector with every margin.
"""

from .api import DEFAULT_BUDGETS, default_budget, evaluate_candidate, make, plan
from .constraints import CONSTRAINTS, BatchMargins, Margin, constraint_grid
from .problems import (
    OBJECTIVES,
    Candidate,
    DLCCProblem,
    MinEffortProblem,
    MinTimeProblem,
    ObjectiveSpec,
    PlanningProblem,
    TipInertia,
    joint_endpoints,
)
from .result import PlanResult
from .timescale import IntervalSet, TimeBands, time_bands, torque_bands

__all__ = [
    "CONSTRAINTS",
    "OBJECTIVES",
    "ObjectiveSpec",
    "DEFAULT_BUDGETS",
    "BatchMargins",
    "Candidate",
    "DLCCProblem",
    "IntervalSet",
    "Margin",
    "MinEffortProblem",
    "MinTimeProblem",
    "PlanResult",
    "PlanningProblem",
    "TimeBands",
    "TipInertia",
    "constraint_grid",
    "default_budget",
    "evaluate_candidate",
    "joint_endpoints",
    "make",
    "plan",
    "time_bands",
    "torque_bands",
]
