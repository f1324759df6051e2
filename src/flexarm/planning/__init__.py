"""Planning layer: the objectives (DLCC, minimum time, minimum effort, minimum residual
vibration, minimum settled time; :data:`OBJECTIVES`), their motion and margins, and the
searches.

Entry point: :func:`plan` (returns a :class:`PlanResult`; settings objects
:class:`ProblemSettings`, :class:`SearchSettings`, :class:`RunSettings`);
:func:`evaluate_candidate` re-checks one design vector with every margin.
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
from .settings import ProblemSettings, RunSettings, SearchSettings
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
    "ProblemSettings",
    "RunSettings",
    "SearchSettings",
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
