"""Relative model errors: a scenario with some numeric config keys scaled by factors.

A key is any numeric ``--set`` key (``links.youngs_modulus``, ``links.2.density``,
``payload.mass``, ``model.damping_ratio``, ``limits.torque``, ``gravity``...), and
its value in the scenario is multiplied by a factor > 0: ``links.KEY`` scales
every link's own value, ``links.N.KEY`` link N's, a list (``limits.torque``)
every entry. ``links.stiffness`` ties the two moduli (E and G scaled together,
as a material's stiffness error moves both). Integer settings (element counts,
the grid) and strings are not model errors and are refused.

:class:`FactorRange` parses ``KEY=LO:HI`` (``--robust``) and ``KEY=LO:HI:N``
(``flexarm robustness --vary``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexarm.arm import Scenario
from flexarm.errors import ConfigError

__all__ = ["STIFFNESS", "FactorRange", "check_keys", "scaled"]

STIFFNESS = "links.stiffness"
"""The tied key: scales ``youngs_modulus`` and ``shear_modulus`` of every link together."""

_TIED = {STIFFNESS: ("links.youngs_modulus", "links.shear_modulus")}


@dataclass(frozen=True)
class FactorRange:
    """A relative range ``[lo, hi]`` of one key's factor, with ``n`` points (``--vary``).

    Attributes
    ----------
    key : str
    lo, hi : float
        Factors, 0 < lo <= hi.
    n : int or None
        Points of a sweep (>= 2 unless lo == hi); None for a ``--robust`` range.
    option : str
        The option it was given with (for messages).
    """

    key: str
    lo: float
    hi: float
    n: int | None = None
    option: str = "--robust"

    def __post_init__(self) -> None:
        text = f"{self.key}={self.lo}:{self.hi}" + ("" if self.n is None else f":{self.n}")
        for v in (self.lo, self.hi):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(self.option, text, "factors must be numbers > 0 (relative "
                                  "to the nominal value, e.g. 0.8:1.2)")
        if self.lo > self.hi:
            raise ConfigError(self.option, text, "needs LO <= HI")
        if self.n is not None and (isinstance(self.n, bool) or not 1 <= self.n <= 1000):
            raise ConfigError(self.option, text, "needs N in [1, 1000] points")

    @classmethod
    def parse(cls, text: str, option: str = "--robust", with_count: bool = False) -> FactorRange:
        """``KEY=LO:HI`` (or ``KEY=LO:HI:N`` with ``with_count``), key checked later."""
        form = "KEY=LO:HI:N, e.g. links.stiffness=0.8:1.2:9" if with_count else \
            "KEY=LO:HI, e.g. links.stiffness=0.8:1.2"
        if "=" not in text:
            raise ConfigError(option, text, f"must look like {form}")
        key, raw = (s.strip() for s in text.split("=", 1))
        parts = raw.split(":")
        if not key or len(parts) != (3 if with_count else 2):
            raise ConfigError(option, text, f"must look like {form}")
        try:
            lo, hi = float(parts[0]), float(parts[1])
            n = int(parts[2]) if with_count else None
        except ValueError:
            raise ConfigError(option, text, f"must look like {form}") from None
        return cls(key, lo, hi, n, option)

    def factors(self) -> np.ndarray:
        """The sweep's factors, shape (n,) (``linspace(lo, hi, n)``)."""
        return np.linspace(self.lo, self.hi, 1 if self.n is None else self.n)

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "lo": self.lo, "hi": self.hi, "n": self.n}


def _targets(data: dict, key: str, option: str) -> list[tuple[dict, str]]:
    """The (table, field) pairs a key names in a scenario document."""
    parts = key.split(".")
    links = data["links"]
    if parts[0] == "links" and len(parts) == 2:
        tables = links
        field = parts[1]
    elif parts[0] == "links" and len(parts) == 3 and parts[1].isdigit():
        idx = int(parts[1])
        if not 1 <= idx <= len(links):
            raise ConfigError(option, key, f"link number must be in 1..{len(links)}")
        tables = [links[idx - 1]]
        field = parts[2]
    elif len(parts) == 2 and parts[0] in ("payload", "limits", "task", "model"):
        tables = [data[parts[0]]]
        field = parts[1]
    elif len(parts) == 1 and parts[0] == "gravity":
        return [(data, "gravity")]
    else:
        raise ConfigError(option, key, "unknown key; use a numeric config key such as "
                          "links.youngs_modulus, links.2.density, payload.mass, "
                          f"model.damping_ratio, or {STIFFNESS}")
    known = set().union(*(t.keys() for t in tables))
    if field not in known:
        raise ConfigError(option, key, "unknown key or a key without a value in this "
                          "scenario; numeric keys here: "
                          + ", ".join(sorted(k for k in known if _numeric(tables[0].get(k)))))
    for t in tables:
        if not _numeric(t.get(field)):
            raise ConfigError(option, key, f"is not a numeric model parameter (value "
                              f"{t.get(field)!r}); integer settings and strings cannot be "
                              "scaled")
    return [(t, field) for t in tables]


def _numeric(v: Any) -> bool:
    if isinstance(v, list):
        return bool(v) and all(_numeric(e) for e in v)
    return isinstance(v, float)      # the validated scenario holds its reals as floats


def check_keys(scenario: Scenario, keys, option: str = "--robust") -> None:
    """Refuse unknown or non-numeric keys (ConfigError naming ``option``)."""
    from flexarm.config import scenario_to_dict

    data = scenario_to_dict(scenario)
    for key in keys:
        for k in _TIED.get(key, (key,)):
            _targets(data, k, option)


def scaled(scenario: Scenario, factors: dict[str, float], option: str = "--robust") -> Scenario:
    """The scenario with each key's value multiplied by its factor.

    Parameters
    ----------
    scenario : Scenario
    factors : dict
        ``{key: factor}``, factors > 0.
    option : str
        The option named in errors.

    Returns
    -------
    Scenario
        Validated again (a factor that makes a value invalid, e.g. a damping ratio
        >= 1, raises its ConfigError).
    """
    from flexarm.config import scenario_from_dict, scenario_to_dict

    data = scenario_to_dict(scenario)
    for key, f in factors.items():
        f = float(f)
        if not (math.isfinite(f) and f > 0):
            raise ConfigError(option, f"{key}={f}", "factors must be numbers > 0")
        for k in _TIED.get(key, (key,)):
            for table, field in _targets(data, k, option):
                v = table[field]
                table[field] = [e * f for e in v] if isinstance(v, list) else v * f
    try:
        return scenario_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(option, factors, f"gives an invalid scenario: {exc}") from None
