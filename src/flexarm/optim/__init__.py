"""Optimizer library of flexarm: knows nothing of robots.

``minimize(problem, optimizer, budget, seed=...)`` runs one of the registered
optimizers (:data:`OPTIMIZERS`: ``hs``, ``ihs``, ``ghs``, ``de``, ``slsqp``,
``random``) on any object following the :class:`Problem` protocol.
"""

from . import adapters, harmony  # noqa: F401  (fills the registry)
from .adapters import DESettings, RandomSettings, SLSQPSettings
from .base import (
    OPTIMIZERS,
    Budget,
    IterativeOptimizer,
    Optimizer,
    OptimizeResult,
    Problem,
    Status,
    get_optimizer,
    load_checkpoint,
    minimize,
)
from .constraints import ConstraintHandling
from .harmony import PAPER_HS, GHSSettings, HSSettings, IHSSettings

__all__ = [
    "OPTIMIZERS",
    "Budget",
    "ConstraintHandling",
    "DESettings",
    "GHSSettings",
    "HSSettings",
    "IHSSettings",
    "IterativeOptimizer",
    "OptimizeResult",
    "Optimizer",
    "PAPER_HS",
    "Problem",
    "RandomSettings",
    "SLSQPSettings",
    "Status",
    "default_settings",
    "get_optimizer",
    "load_checkpoint",
    "minimize",
]


def default_settings(name: str) -> object:
    """Default settings dataclass of the optimizer ``name`` (for display by the CLI)."""
    return get_optimizer(name).settings
