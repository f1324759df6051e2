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
    "InfeasibleTaskError",
    "SimulationError",
    "SimulationResult",
    "__version__",
    "simulate",
]


def __getattr__(name: str) -> Any:
    """Lazy top-level names (importing a subpackage such as flexarm.optim stays light)."""
    if name in ("simulate", "SimulationResult"):
        from flexarm import simulation

        return getattr(simulation, name)
    raise AttributeError(f"module 'flexarm' has no attribute {name!r}")
