"""Registry of the planning objectives (one module each) and :func:`make_problem`.

* ``dlcc``: :class:`~.dlcc.DLCCProblem` (eq. 3.2), :mod:`.dlcc`
* ``min-time``: :class:`~.min_time.MinTimeProblem` (eq. 3.6), :mod:`.min_time`
* ``min-effort``: :class:`~.min_effort.MinEffortProblem`, :mod:`.min_effort`
* ``min-residual``: :class:`~.min_residual.MinResidualProblem`, :mod:`.min_residual`
* ``min-settled-time``: :class:`~.min_settled_time.MinSettledTimeProblem`,
  :mod:`.min_settled_time`

Each class declares an :class:`~.base.ObjectiveSpec` (``cls.spec``: what it
fixes, default budgets, extra options) read by the CLI, the plan API and
``compare``, and its evaluation strategies (rigid closed form, simulation
search; :class:`~.base.EvaluationStrategy`). A new objective is one module and
one line in :data:`OBJECTIVES`.
"""

from __future__ import annotations

from typing import Any

from flexarm.arm import Scenario
from flexarm.errors import ConfigError
from flexarm.profiles import Profile

from .base import (
    Candidate,
    ClosedForm,
    EvaluationStrategy,
    ObjectiveOption,
    ObjectiveSpec,
    PlanningProblem,
    Search,
    TipInertia,
    joint_endpoints,
)
from .dlcc import DLCCProblem
from .min_effort import MinEffortProblem
from .min_residual import MinResidualProblem
from .min_settled_time import MinSettledTimeProblem
from .min_time import MinTimeProblem

__all__ = [
    "OBJECTIVES",
    "Candidate",
    "ClosedForm",
    "DLCCProblem",
    "EvaluationStrategy",
    "MinEffortProblem",
    "MinResidualProblem",
    "MinSettledTimeProblem",
    "MinTimeProblem",
    "ObjectiveOption",
    "ObjectiveSpec",
    "PlanningProblem",
    "Search",
    "TipInertia",
    "joint_endpoints",
    "make_problem",
]

OBJECTIVES: dict[str, type[PlanningProblem]] = {
    cls.spec.name: cls for cls in (DLCCProblem, MinTimeProblem, MinEffortProblem,
                                   MinResidualProblem, MinSettledTimeProblem)
}
"""Problem classes by objective name; ``OBJECTIVES[name].spec`` is the declaration."""

def make_problem(scenario: Scenario, objective: str, profile: Profile,
                 **options: Any) -> PlanningProblem:
    """Problem by objective name (one of :data:`OBJECTIVES`)."""
    try:
        cls = OBJECTIVES[objective]
    except KeyError:
        raise ConfigError("--objective", objective,
                          "must be one of " + ", ".join(OBJECTIVES)) from None
    return cls(scenario, profile, **options)
