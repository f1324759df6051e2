"""The result family (issue 22 part 6): one status enum and one protocol for the results of
``plan``, ``bound``, ``simulate``, ``minimize`` and a planning candidate.

Every result is frozen plain data with the shared members of :class:`Result`:
``value`` (the objective in its natural sign and unit, nan if none), ``x`` (the design
vector: the profile's, the bound's nodal joint angles, the optimizer's), ``feasible``,
``status`` (an enum), ``message``, ``margins`` (a tuple of
:class:`flexarm.planning.constraints.Margin`; none in the optimizer layer, which knows
no robots), ``summary()``, ``to_dict()`` and its inverse ``from_dict()``.

``status`` is :class:`Outcome` for the planning results (plan, bound, simulate, a
candidate) and :class:`flexarm.optim.Status` (why the run ended) for the optimizer's.
Both are enums; :class:`Outcome` is a :class:`enum.StrEnum`, so ``result.status == "optimal"``
and the ``"status"`` of ``result.json`` are what they were.

A result restored by ``from_dict`` carries what the dict holds: the time series
(``trajectory``, ``response``) are not part of ``result.json`` and come back as None.
"""

from __future__ import annotations

import enum
from typing import Any, Protocol, runtime_checkable

__all__ = ["Outcome", "Result"]


class Outcome(enum.StrEnum):
    """The status of a planning result."""

    OPTIMAL = "optimal"
    """An optimum that meets every margin (plan, bound)."""
    UNBOUNDED = "unbounded"
    """The value reached the search's cap (DLCC's ``mass_max``): a lower bound."""
    INFEASIBLE = "infeasible"
    """No design met every margin (plan, bound), or the motion violates one (simulate,
    a candidate)."""
    FEASIBLE = "feasible"
    """One evaluated motion that meets every margin (simulate, a candidate)."""
    UNSET = ""
    """Not set (a result built by hand)."""


@runtime_checkable
class Result(Protocol):
    """What every result offers (see the module docstring)."""

    @property
    def value(self) -> float: ...

    @property
    def x(self) -> Any: ...

    @property
    def feasible(self) -> bool: ...

    @property
    def status(self) -> enum.Enum: ...

    @property
    def message(self) -> str: ...

    @property
    def margins(self) -> tuple: ...

    def summary(self) -> str: ...

    def to_dict(self) -> dict: ...

    @classmethod
    def from_dict(cls, data: dict) -> Result: ...
