"""flexarm: optimal point-to-point motion planning for flexible-link manipulators.

The method follows Esfandiar & Korayem, J. Theor. Appl. Mech. 54(1), 2016,
179-193 (equation numbers in docstrings refer to that paper).
"""

from flexarm.errors import ConfigError, FlexarmError, InfeasibleTaskError, SimulationError
from flexarm.simulation import SimulationResult, simulate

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
