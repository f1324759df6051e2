"""Optimizer library of flexarm: knows nothing of robots.

``minimize(problem, optimizer, budget, seed=...)`` runs one of the registered
optimizers (:data:`OPTIMIZERS`: ``hs``, ``ihs``, ``ghs``, ``de``, ``slsqp``,
``random``) on any object following the :class:`Problem` protocol.
"""

from . import adapters, harmony  # noqa: F401  (importing them fills the registry)
from .adapters import DESettings, RandomSettings, SLSQPSettings
from .base import IterativeOptimizer, Optimizer, Problem, minimize
from .checkpoint import CheckpointError, load_checkpoint
from .constraints import ConstraintHandling
from .context import Budget, RunContext
from .harmony import PAPER_HS, GHSSettings, HSSettings, IHSSettings
from .registry import OPTIMIZERS, get_optimizer, register
from .result import OptimizeResult, Status

__all__ = [
    "OPTIMIZERS",
    "Budget",
    "CheckpointError",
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
    "RunContext",
    "SLSQPSettings",
    "Status",
    "default_settings",
    "get_optimizer",
    "load_checkpoint",
    "minimize",
    "register",
]


def default_settings(name: str) -> object:
    """Default settings dataclass of the optimizer ``name`` (for display by the CLI)."""
    return get_optimizer(name).settings
