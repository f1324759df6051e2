"""Registry of optimizers by name.

Optimizer modules register their classes with :func:`register` when they are
imported; :mod:`flexarm.optim` imports every built-in optimizer module, so the
registry is complete as soon as the package is imported.  A new optimizer is
one module with its settings dataclass and ``@register``, plus one import line
in ``flexarm/optim/__init__.py``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from flexarm.errors import ConfigError

if TYPE_CHECKING:
    from .base import Optimizer

__all__ = ["OPTIMIZERS", "get_optimizer", "register"]

OPTIMIZERS: dict[str, type[Optimizer]] = {}
"""Registered optimizer classes by name."""


def register(cls: type[Optimizer]) -> type[Optimizer]:
    """Class decorator adding an optimizer to :data:`OPTIMIZERS` under ``cls.name``."""
    OPTIMIZERS[cls.name] = cls
    return cls


def get_optimizer(name: str, **settings: Any) -> Optimizer:
    """Optimizer instance by registry name.

    Parameters
    ----------
    name : str
        One of the names in :data:`OPTIMIZERS` (``"hs", "ihs", "ghs", "de",
        "slsqp", "random"`` built in).
    **settings
        Overrides of the optimizer's default settings.

    Raises
    ------
    ConfigError
        Unknown name, unknown setting, or a setting out of range.
    """
    try:
        cls = OPTIMIZERS[name]
    except (KeyError, TypeError):
        raise ConfigError("optimizer", name, f"one of {', '.join(sorted(OPTIMIZERS))}") from None
    return cls(**settings)
