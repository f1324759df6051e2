"""Services a lower layer uses without importing the layer that provides them.

The free-form profiles' ``bound`` start (:mod:`flexarm.planning.starts`) is the rigid
optimal-control bound's motion; the bound (:mod:`flexarm.bound`) sits *above* the
planning layer (it re-checks its motion with the planning margins), so the planning
layer may not import it. Its provider is registered here by the composition root,
:mod:`flexarm` (``flexarm/__init__.py``, run before any ``flexarm.*`` module), which
imports the bound (CasADi) only when the start is made. This module imports nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["START_PROVIDERS"]

START_PROVIDERS: dict[str, Callable[[Any], Any]] = {}
"""Start kind -> ``provider(problem) -> x`` (a design vector of the problem's profile)."""
