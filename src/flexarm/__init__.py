"""flexarm: optimal point-to-point motion planning for flexible-link manipulators.

The method follows Esfandiar & Korayem, J. Theor. Appl. Mech. 54(1), 2016,
179-193 (equation numbers in docstrings refer to that paper).
"""

from typing import Any

from flexarm import providers as _providers
from flexarm.errors import ConfigError, FlexarmError, InfeasibleTaskError, SimulationError

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "FlexarmError",
    "BoundResult",
    "InfeasibleTaskError",
    "PlanResult",
    "SimulationError",
    "SimulationResult",
    "__version__",
    "bound",
    "load_preset",
    "plan",
    "simulate",
]


def _bound_start(problem: Any) -> Any:
    """The ``bound`` start of a free-form profile (:func:`flexarm.bound.starts.bound_start`;
    CasADi imported when a start is made)."""
    from flexarm.bound.starts import bound_start

    return bound_start(problem)


# the composition root: the planning layer's bound start is the bound's (flexarm.providers)
_providers.START_PROVIDERS.setdefault("bound", _bound_start)


def __getattr__(name: str) -> Any:
    """Lazy top-level names (importing a subpackage such as flexarm.optim stays light)."""
    if name in ("simulate", "SimulationResult"):
        from flexarm import simulation

        return getattr(simulation, name)
    if name in ("bound", "BoundResult"):
        import flexarm.bound

        return getattr(flexarm.bound, name)
    if name in ("plan", "PlanResult"):
        import flexarm.planning.api

        return getattr(flexarm.planning.api, name)
    if name == "load_preset":
        from flexarm.config import load_preset

        return load_preset
    raise AttributeError(f"module 'flexarm' has no attribute {name!r}")
