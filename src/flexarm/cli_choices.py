"""Pieces of the command line shared by :mod:`flexarm.cli` and the commands registered
on it (:mod:`flexarm.cli_bound`, :mod:`flexarm.cli_study`): the choices read lazily from
the library's registries (so that ``flexarm presets`` and ``--help`` do not import the
whole library) and the option groups every command has, each declared once: the
scenario, the output directory and the executor (``--workers`` / ``--scheduler``, parsed
here, at the edge, into one spec).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import click

__all__ = ["RegistryChoice", "executor_options", "output_options", "registry_names",
           "robust_options", "scenario_options", "shaper_options"]


def registry_names(kind: str) -> list[str]:
    """The names the CLI offers, read from the library's registries.

    ``kind`` is "model" (:data:`flexarm.models.MODELS`), "profile"
    (:data:`flexarm.profiles.PROFILES`), "plan-profile" (the profiles with a
    design vector to optimize), "objective" (:data:`flexarm.planning.problems.OBJECTIVES`),
    "bound-objective" (those with ``spec.bound``: the rigid bound's) or "optimizer"
    (:data:`flexarm.optim.OPTIMIZERS`). The one place to repoint when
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
    if kind == "bound-objective":      # the objectives the rigid bound transcribes
        from flexarm.planning.problems import OBJECTIVES

        return [name for name, cls in OBJECTIVES.items() if cls.spec.bound]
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


_scenario_options = [
    click.option("--preset", help="Bundled preset name (see `flexarm presets`)."),
    click.option("--config", "config_file", type=click.Path(dir_okay=False),
                 help="TOML file describing arm, task and model."),
    click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
                 help="Override a config key, e.g. task.elbow=-1 or links.shear_modulus=1.6e10"
                      " (repeatable)."),
]


def output_options(func):
    """The options of a command that writes one output directory: --format, --no-plots,
    --quiet, --out."""
    for opt in reversed([
            click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
                         show_default=True, help="Plot file format."),
            click.option("--no-plots", is_flag=True, help="Skip the figures."),
            click.option("--quiet", "-q", is_flag=True, help="Print nothing on success."),
            click.option("--out", required=True, type=click.Path(file_okay=False),
                         help="Output directory.")]):
        func = opt(func)
    return func


def scenario_options(func):
    """The options that select a scenario: --preset or --config, and --set."""
    for opt in reversed(_scenario_options):
        func = opt(func)
    return func


def shaper_options(func):
    """--shaper, --shaper-frequency, --shaper-damping, passed to the command as one
    ``shaper`` dict of the profile options they set (``{}`` without them)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        opts = {"shaper": kwargs.pop("shaper_kind"),
                "shaper_frequency": kwargs.pop("shaper_frequency"),
                "shaper_damping": kwargs.pop("shaper_damping")}
        return func(*args, shaper={k: v for k, v in opts.items() if v is not None}, **kwargs)

    for opt in reversed([
            click.option("--shaper", "shaper_kind", type=click.Choice(["zv", "zvd", "ei"]),
                         default=None, help="Input shaper convolved with the profile (any "
                         "family; dlcc, min-effort, min-residual): tuned to the first "
                         "locked-joint mode at the start pose, payload.mass on."),
            click.option("--shaper-frequency", type=float, default=None, metavar="HZ",
                         help="Frequency the shaper is tuned to, Hz (default: that mode's)."),
            click.option("--shaper-damping", type=float, default=None,
                         help="Damping ratio the shaper assumes (default: that mode's under "
                              "the model's damping).")]):
        wrapper = opt(wrapper)
    return wrapper


def robust_options(func):
    """--robust KEY=LO:HI (repeatable) and --robust-samples N, passed to the command as
    ``robust = (texts, samples)``."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        robust = (tuple(kwargs.pop("robust_ranges")), kwargs.pop("robust_samples"))
        return func(*args, robust=robust, **kwargs)

    for opt in reversed([
            click.option("--robust", "robust_ranges", multiple=True, metavar="KEY=LO:HI",
                         help="Plan on every model of relative errors of a numeric config "
                              "key, e.g. links.stiffness=0.8:1.2 (E and G together) or "
                              "payload.mass=0.9:1.1 (repeatable): corners and nominal."),
            click.option("--robust-samples", type=int, default=None, metavar="N",
                         help="Also N scrambled Sobol points inside the --robust box "
                              "(seeded by --seed).")]):
        wrapper = opt(wrapper)
    return wrapper


WORKERS_HELP = ("Local processes (1: this process), or 'dask[:N]' for a Dask LocalCluster "
                "of N workers; the results are the same for any choice.")
SCHEDULER_HELP = "Run on an existing Dask cluster: its scheduler's address."


def executor_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Decorator: ``--workers N|dask[:N]`` and ``--scheduler tcp://HOST:PORT``.

    The command receives ``workers`` (int, ``"dask[:N]"`` or ``"tcp://HOST:PORT"``)
    and no ``scheduler``; a bad pair raises :class:`~flexarm.errors.ConfigError`
    (exit 2) before the command's body runs.
    """

    @functools.wraps(func)
    def command(*args: Any, workers: str, scheduler: str | None, **kwargs: Any) -> Any:
        from flexarm.executors import executor_spec

        return func(*args, workers=executor_spec(workers, scheduler), **kwargs)

    command = click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
                           help=SCHEDULER_HELP)(command)
    return click.option("--workers", default="1", show_default=True, metavar="N|dask[:N]",
                        help=WORKERS_HELP)(command)
