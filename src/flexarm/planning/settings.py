"""The settings objects of :func:`flexarm.planning.plan` (issue 22 part 3).

``plan(scenario, objective, profile, problem=..., search=..., run=...)``:

* :class:`ProblemSettings` -- what the problem fixes and its objective's options
  (T, tip mass, tip inertia, ``effort``, ``mass_max``, ``per_piece``, ...) and the
  constraint grid;
* :class:`SearchSettings` -- how the optimum is searched: optimizer, seed, budget,
  warm starts, fidelity and the multi-fidelity pipeline's settings;
* :class:`RunSettings` -- where and how it runs: executor, checkpoint, progress
  callback, the hook after the optimizer.

All frozen; each validates what it alone knows (the names of its choices, the
types of its fields); the numbers are checked where they are used (the optimizer
layer's budget and seed, the problem's inputs), with the same messages as before.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from flexarm.errors import ConfigError

__all__ = ["FIDELITIES", "ProblemSettings", "RunSettings", "SearchSettings", "split_legacy"]

#: The choices of :attr:`SearchSettings.fidelity`.
FIDELITIES = ("auto", "multi", "full")


@dataclass(frozen=True)
class ProblemSettings:
    """What the planning problem fixes, and its objective's extra options.

    Attributes
    ----------
    duration : float, optional
        T, s, for the objectives that fix it (default ``scenario.task.duration``).
    payload : float, optional
        Tip mass, kg, for the objectives that fix it (default the arm's).
    tip_inertia : TipInertia, optional
        Tip inertia as a function of the tip mass (eq. 2.3).
    options : mapping
        The objective's extra options (:attr:`~.base.ObjectiveSpec.options`, e.g.
        ``effort``, ``mass_max``, ``time_tol``) and ``per_piece``.
    min_samples : int
        Minimum size of the constraint grid (:func:`~.constraints.constraint_grid`).
    robust : flexarm.planning.robust.ModelSet, optional
        Model errors the plan must hold for (:mod:`.robust`).
    """

    duration: float | None = None
    payload: float | None = None
    tip_inertia: Any = None
    options: Mapping[str, Any] = field(default_factory=dict)
    min_samples: int = 2001
    robust: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.options, Mapping):
            raise ConfigError("problem.options", type(self.options).__name__,
                              "must be a mapping of option names to values")
        object.__setattr__(self, "options", dict(self.options))

    def make_kwargs(self) -> dict[str, Any]:
        """The keywords of :func:`~.api.make` (``effort`` and ``mass_max`` apart)."""
        opts = dict(self.options)
        kw: dict[str, Any] = {"duration": self.duration, "payload": self.payload,
                              "tip_inertia": self.tip_inertia,
                              "min_samples": self.min_samples, "robust": self.robust,
                              "effort": opts.pop("effort", "peak"),
                              "mass_max": opts.pop("mass_max", None)}
        kw["problem_options"] = opts
        return kw


@dataclass(frozen=True)
class SearchSettings:
    """How the optimum is searched.

    Attributes
    ----------
    optimizer : str
        Registry name of :func:`flexarm.optim.get_optimizer`.
    seed : int
        Seed of the optimizer's Generator.
    budget : int, optional
        Design vectors to evaluate (default the objective's, or the pipeline's
        screening budget).
    optimizer_settings : mapping
        Overrides of the optimizer's settings.
    x0 : array, shape (k, n_params) or (n_params,), optional
        Warm start: design vectors the optimizer evaluates first.
    starts : "auto", "none" or sequence of str
        Warm starts of a free-form family (:mod:`.starts`).
    fidelity : {"auto", "multi", "full"}
        The multi-fidelity pipeline (:mod:`.pipeline`) or the optimizer on the full
        model; "auto": the pipeline where the objective has its hooks on a flexible
        model.
    multifidelity : MultiFidelity, optional
        Settings of the pipeline.
    """

    optimizer: str = "de"
    seed: int = 0
    budget: int | None = None
    optimizer_settings: Mapping[str, Any] = field(default_factory=dict)
    x0: np.ndarray | None = None
    starts: str | Sequence[str] = "auto"
    fidelity: str = "auto"
    multifidelity: Any = None

    def __post_init__(self) -> None:
        if self.fidelity not in FIDELITIES:
            raise ConfigError("fidelity", self.fidelity, "must be one of " + ", ".join(FIDELITIES))
        if not isinstance(self.optimizer_settings, Mapping):
            raise ConfigError("optimizer_settings", type(self.optimizer_settings).__name__,
                              "must be a mapping of setting names to values")
        object.__setattr__(self, "optimizer_settings", dict(self.optimizer_settings))


@dataclass(frozen=True)
class RunSettings:
    """Where and how a plan runs.

    Attributes
    ----------
    workers : int, str or Executor
        Processes evaluating each batch, or an executor spec
        (:func:`flexarm.executors.get_executor`).
    checkpoint_dir : path, optional
        Checkpoint directory (:func:`flexarm.optim.minimize`).
    resume : bool
        Continue from the checkpoint.
    callback : callable, optional
        ``callback(nfev, best)`` (progress).
    after_optimize : callable, optional
        Called with no argument once the optimizer has returned, before the optimum
        is re-simulated (the CLI defers Ctrl-C from then on).
    """

    workers: Any = 1
    checkpoint_dir: str | Path | None = None
    resume: bool = False
    callback: Callable[[int, float], Any] | None = None
    after_optimize: Callable[[], Any] | None = None


#: The positional parameters of the older ``plan(scenario, objective, profile, ...)``.
LEGACY_POSITIONAL = ("optimizer", "seed", "budget", "payload", "workers", "checkpoint_dir",
                     "resume", "callback")

_PROBLEM_KEYS = ("duration", "payload", "tip_inertia", "min_samples", "robust")
_SEARCH_KEYS = tuple(f.name for f in fields(SearchSettings))
_RUN_KEYS = tuple(f.name for f in fields(RunSettings))
#: Older keywords that are objective options (:attr:`ProblemSettings.options`).
_OPTION_KEYS = ("effort", "mass_max")


def split_legacy(args: tuple, kwargs: dict[str, Any], problem: ProblemSettings | None,
                 search: SearchSettings | None, run: RunSettings | None
                 ) -> tuple[ProblemSettings, SearchSettings, RunSettings, dict[str, Any]]:
    """The settings objects of a call with the older keywords, and the profile options.

    The older call ``plan(scenario, objective, profile, optimizer, seed, budget, payload,
    workers, checkpoint_dir, resume, callback, *, duration=..., effort=..., ...)`` is
    accepted: its positional arguments (:data:`LEGACY_POSITIONAL`) and keywords go into
    the settings objects (``problem_options``, ``effort`` and ``mass_max`` into
    :attr:`ProblemSettings.options`); the keywords that are none of these are the
    profile's options, as before. A keyword given both ways is an error.
    """
    if len(args) > len(LEGACY_POSITIONAL):
        raise ConfigError("plan", f"{len(args) + 3} positional arguments",
                          f"takes at most {len(LEGACY_POSITIONAL) + 3}")
    kw = dict(kwargs)
    for name, value in zip(LEGACY_POSITIONAL, args, strict=False):
        if name in kw:
            raise ConfigError(name, value, "given twice (positionally and by keyword)")
        kw[name] = value
    groups: dict[str, dict[str, Any]] = {"problem": {}, "search": {}, "run": {}}
    options: dict[str, Any] = {}
    for name in list(kw):
        if name in _PROBLEM_KEYS:
            groups["problem"][name] = kw.pop(name)
        elif name in _OPTION_KEYS:
            value = kw.pop(name)
            if value is not None:
                options[name] = value
        elif name == "problem_options":
            options.update(kw.pop(name) or {})
        elif name in _SEARCH_KEYS:
            groups["search"][name] = kw.pop(name)
        elif name in _RUN_KEYS:
            groups["run"][name] = kw.pop(name)
    if options:
        groups["problem"]["options"] = options
    made = []
    for key, given, cls in (("problem", problem, ProblemSettings),
                            ("search", search, SearchSettings), ("run", run, RunSettings)):
        values = groups[key]
        if given is not None and values:
            raise ConfigError(sorted(values)[0], values[sorted(values)[0]],
                              f"is set in {key}= already; give it there only")
        if given is not None and not isinstance(given, cls):
            raise ConfigError(key, type(given).__name__, f"must be a {cls.__name__}")
        made.append(given if given is not None else cls(**values))
    return made[0], made[1], made[2], kw
