"""Generic range checks of user values (no dependency on the rest of flexarm but errors)."""

from __future__ import annotations

import math

import numpy as np

from flexarm.errors import ConfigError

__all__ = ["check_range"]


def check_range(
    name: str,
    value: float,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    integer: bool = False,
) -> None:
    """Raise :class:`ConfigError` naming ``name`` unless ``value`` is in the range."""
    lb = "-inf" if lo is None else repr(lo)
    ub = "inf" if hi is None else repr(hi)
    allowed = f"{'an integer' if integer else 'a number'} in {'(' if lo_open else '['}{lb}, "
    allowed += f"{ub}{')' if hi_open else ']'}"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ConfigError(name, value, allowed)
    if integer and not float(value).is_integer():
        raise ConfigError(name, value, allowed)
    v = float(value)
    ok = not math.isnan(v)
    if lo is not None:
        ok &= v > lo if lo_open else v >= lo
    if hi is not None:
        ok &= v < hi if hi_open else v <= hi
    if not ok:
        raise ConfigError(name, value, allowed)
