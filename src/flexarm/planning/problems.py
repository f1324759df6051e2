"""Registry of the planning objectives (one module each) and :func:`make_problem`.

* ``dlcc``: :class:`~.dlcc.DLCCProblem` (eq. 3.2), :mod:`.dlcc`
* ``min-time``: :class:`~.min_time.MinTimeProblem` (eq. 3.6), :mod:`.min_time`
* ``min-effort``: :class:`~.min_effort.MinEffortProblem`, :mod:`.min_effort`
* ``min-residual``: :class:`~.min_residual.MinResidualProblem`, :mod:`.min_residual`
* ``min-settled-time``: :class:`~.min_settled_time.MinSettledTimeProblem`,
  :mod:`.min_settled_time`

Each class declares an :class:`~.base.ObjectiveSpec` (``cls.spec``: label, sense
and unit, what it fixes, default budgets, extra options, whether the multi-fidelity
pipeline, its survey, the smooth NLP and the rigid bound apply) read by the CLI, the
plan API, ``compare``, ``sweep`` and the reports, and implements its evaluation
strategies (rigid closed form, simulation search; :class:`~.base.EvaluationStrategy`)
and, with ``spec.multifidelity``, the pipeline's hooks (``estimate``,
``epigraph_point``, ``value_cap``). A new objective is one module and one line in
:data:`OBJECTIVES` (or :func:`register_objective` at run time).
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
    "objective_spec",
    "register_objective",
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


def objective_spec(objective: str | type[PlanningProblem] | PlanningProblem) -> ObjectiveSpec:
    """The :class:`~.base.ObjectiveSpec` of a registry name, a problem class or a problem."""
    if isinstance(objective, str):
        try:
            return OBJECTIVES[objective].spec
        except KeyError:
            raise ConfigError("--objective", objective,
                              "must be one of " + ", ".join(OBJECTIVES)) from None
    return objective.spec


def register_objective(cls: type[PlanningProblem]) -> type[PlanningProblem]:
    """Add a problem class to :data:`OBJECTIVES` under ``cls.spec.name`` (e.g. an
    objective of one's own, at run time); usable as a class decorator.

    Raises ValueError if another class holds the name.
    """
    name = cls.spec.name
    if OBJECTIVES.get(name, cls) is not cls:
        raise ValueError(f"objective {name!r} is already registered "
                         f"({OBJECTIVES[name].__name__})")
    OBJECTIVES[name] = cls
    return cls
