"""Helpers shared by the commands of :mod:`flexarm.cli` and those registered on it
(:mod:`flexarm.cli_bound`, ...): the scenario from --preset/--config/--set and the common
options, the option named in an error, output checks, --mass-max. A module of its own so
that the registered commands need not import :mod:`flexarm.cli` (no import circle).
"""

from __future__ import annotations

from typing import Any

import click
import numpy as np

from flexarm import config as cfg
from flexarm.arm import Scenario
from flexarm.errors import ConfigError

__all__ = ["_check_out", "_common_overrides", "_echo", "_load_scenario", "_mass_max_option",
           "_parse_floats", "_positive_number"]


def _load_scenario(preset: str | None, config_file: str | None, sets: tuple[str, ...],
                   extra: list[tuple[str, Any]] | None = None) -> Scenario:
    if (preset is None) == (config_file is None):
        raise ConfigError("--preset/--config", None, "give exactly one of --preset NAME or "
                          "--config FILE")
    overrides = [cfg.parse_override(s) for s in sets] + list(extra or [])
    try:
        if preset is not None:
            return cfg.load_preset(preset, overrides)
        return cfg.load_config(config_file, overrides)
    except ConfigError as exc:
        # name the option the user typed, not the config key it sets
        given = {key for key, _ in extra or []}
        base = exc.key.split("[")[0]
        parts = base.split(".")
        if len(parts) == 3 and parts[0] == "links":  # links.N.KEY -> links.KEY
            base = f"links.{parts[2]}"
        if base in given and base in _OPTION_OF_KEY:
            raise ConfigError(_OPTION_OF_KEY[base], exc.value, exc.allowed) from None
        raise


#: The config key each scenario option of the CLI sets.
_OPTION_OF_KEY = {"model.kind": "--model", "task.duration": "--duration",
                  "payload.mass": "--payload", "links.elements": "--elements"}


def _parse_floats(text: str | None, key: str) -> np.ndarray:
    if text is None or text.strip() == "":
        return np.zeros(0)
    try:
        return np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ConfigError(key, text, "must be comma-separated numbers, e.g. "
                          "0.25,0.75,0.25,0.75") from None


def _common_overrides(model: str | None, duration: float | None, payload: float | None,
                      elements: int | None) -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    if model is not None:
        out.append(("model.kind", model))
    if duration is not None:
        out.append(("task.duration", duration))
    if payload is not None:
        out.append(("payload.mass", payload))
    if elements is not None:
        out.append(("links.elements", elements))
    return out


def _echo(quiet: bool, text: str) -> None:
    if not quiet:
        click.echo(text)


def _check_out(out: str | None) -> None:
    """Refuse an output directory that cannot be created, before any computation."""
    if out is not None:
        from flexarm import io

        io.check_output_dir(out)


def _positive_number(option: str, value: float, unit: str) -> float:
    """A finite, positive option value no larger than the config bound MAX_MAGNITUDE."""
    from flexarm.arm import MAX_MAGNITUDE

    if not (np.isfinite(value) and 0 < value <= MAX_MAGNITUDE):
        raise ConfigError(option, value, f"must be a positive number of {unit}, at most "
                          f"{MAX_MAGNITUDE:g}")
    return float(value)


def _mass_max_option(objective: str, mass_max: float | None) -> dict[str, Any]:
    """``plan(..., mass_max=KG)`` for ``--mass-max`` (dlcc only, finite and > 0)."""
    from flexarm.planning.problems import OBJECTIVES

    if mass_max is None:
        return {}
    takes = [n for n, c in OBJECTIVES.items() if "mass_max" in c.spec.option_names]
    if objective not in takes:
        raise ConfigError("--mass-max", mass_max, "only applies to --objective "
                          + "|".join(takes))
    return {"mass_max": _positive_number("--mass-max", mass_max, "kg")}
