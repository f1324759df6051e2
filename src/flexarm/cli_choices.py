"""Choices of the command line read lazily from the library's registries.

Shared by :mod:`flexarm.cli` and the commands registered on it (:mod:`flexarm.cli_study`),
so that ``flexarm presets`` and ``--help`` do not import the whole library.
"""

from __future__ import annotations

import click

__all__ = ["RegistryChoice", "registry_names"]


def registry_names(kind: str) -> list[str]:
    """The names the CLI offers, read from the library's registries.

    ``kind`` is "model" (:data:`flexarm.models.MODELS`), "profile"
    (:data:`flexarm.profiles.PROFILES`), "plan-profile" (the profiles with a
    design vector to optimize), "objective" (:data:`flexarm.planning.problems.OBJECTIVES`)
    or "optimizer" (:data:`flexarm.optim.OPTIMIZERS`). The one place to repoint when
    a registry moves.
    """
    if kind == "model":
        from flexarm.models import model_names

        return model_names()
    if kind in ("profile", "plan-profile"):
        from flexarm.profiles import PROFILES, get_profile

        if kind == "profile":
            return list(PROFILES)
        return [name for name in PROFILES if get_profile(name, 2).n_params > 0]
    if kind == "objective":
        from flexarm.planning.problems import OBJECTIVES

        return list(OBJECTIVES)
    if kind == "optimizer":
        from flexarm.optim import OPTIMIZERS

        return sorted(OPTIMIZERS)
    raise ValueError(f"unknown registry {kind!r}")  # pragma: no cover - programming error


class RegistryChoice(click.Choice):
    """A ``click.Choice`` whose choices are read from a registry when first needed,
    so that ``flexarm presets`` and ``--help`` do not import the whole library."""

    def __init__(self, kind: str) -> None:  # no super().__init__: choices is a property
        self.kind = kind
        self.case_sensitive = True

    @property
    def choices(self) -> tuple[str, ...]:  # type: ignore[override]
        return tuple(registry_names(self.kind))
