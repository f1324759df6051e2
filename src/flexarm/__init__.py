"""flexarm: optimal point-to-point motion planning for flexible-link manipulators.

The method follows Esfandiar & Korayem, J. Theor. Appl. Mech. 54(1), 2016,
179-193 (equation numbers in docstrings refer to that paper).
"""

from typing import Any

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


def __getattr__(name: str) -> Any:
    """Lazy top-level names (importing a subpackage such as flexarm.optim stays light).

    ``plan`` and ``bound`` import :mod:`flexarm.bound`, which registers the rigid
    bound's start of the free-form profiles with the planning layer (the composition
    of the two layers: :data:`flexarm.planning.starts.START_PROVIDERS`).
    """
    if name in ("simulate", "SimulationResult"):
        from flexarm import simulation

        return getattr(simulation, name)
    if name in ("plan", "bound", "BoundResult", "PlanResult"):
        import flexarm.bound
        import flexarm.planning.api

        if name in ("bound", "BoundResult"):
            return getattr(flexarm.bound, name)
        return getattr(flexarm.planning.api, name)
    if name == "load_preset":
        from flexarm.config import load_preset

        return load_preset
    raise AttributeError(f"module 'flexarm' has no attribute {name!r}")
