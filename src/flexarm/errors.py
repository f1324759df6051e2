"""Exception hierarchy of flexarm.

Every error a user can cause derives from :class:`FlexarmError`; the CLI turns
these into a one-line message and exit code 2, while anything else is a bug.
"""

from __future__ import annotations

import re

_NUMPY_SCALAR = re.compile(r"\bnp\.(?:float|int|uint|complex|longdouble|clongdouble|half|single"
                           r"|double|bool|str|bytes)_?\d*\(([^()]*)\)")
_NUMPY_BOOL = re.compile(r"\bnp\.(True|False)_")


def plain_text(text: str) -> str:
    """``text`` with numpy 2's scalar reprs as the plain values a user typed
    (``np.float64(nan)`` -> ``nan``, ``np.int64(3)`` -> ``3``, ``np.True_`` -> ``True``)."""
    return _NUMPY_BOOL.sub(r"\1", _NUMPY_SCALAR.sub(r"\1", text))


def _plain_value(value: object) -> object:
    """A numpy scalar or array as the Python value or list it holds (for messages)."""
    item = getattr(value, "tolist", None)
    if item is not None and type(value).__module__ == "numpy":
        return item()
    return value


class FlexarmError(Exception):
    """Base class of all flexarm errors.

    Its message never shows numpy reprs (``np.float64(nan)``): :func:`plain_text`.
    """

    def __str__(self) -> str:
        return plain_text(super().__str__())


class ConfigError(FlexarmError, ValueError):
    """An input value (config key, CLI option, design vector) is invalid.

    The message names the key, the offending value and what is allowed.
    """

    def __init__(self, key: str, value: object, allowed: str) -> None:
        self.key = key
        self.value = value
        self.allowed = allowed
        super().__init__(f"{key} = {_plain_value(value)!r}: {allowed}")


class InfeasibleTaskError(FlexarmError):
    """The task cannot be done at all (goal out of reach, no feasible time...)."""


class SimulationError(FlexarmError):
    """A simulation diverged or its nonlinear solver did not converge.

    Attributes
    ----------
    time : float
        Simulated time reached before the failure, s.
    """

    def __init__(self, message: str, time: float) -> None:
        self.time = float(time)
        super().__init__(f"{message} (at t = {self.time:.6g} s)")
