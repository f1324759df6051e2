"""Exception hierarchy of flexarm.

Every error a user can cause derives from :class:`FlexarmError`; the CLI turns
these into a one-line message and exit code 2, while anything else is a bug.
"""

from __future__ import annotations


class FlexarmError(Exception):
    """Base class of all flexarm errors."""


class ConfigError(FlexarmError, ValueError):
    """An input value (config key, CLI option, design vector) is invalid.

    The message names the key, the offending value and what is allowed.
    """

    def __init__(self, key: str, value: object, allowed: str) -> None:
        self.key = key
        self.value = value
        self.allowed = allowed
        super().__init__(f"{key} = {value!r}: {allowed}")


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
