"""Problem protocol, optimizer base classes and the :func:`minimize` driver.

The optimizers know nothing of robots: they see a :class:`Problem` that maps a
batch of design vectors ``X`` of shape ``(pop, n_var)`` to objectives ``F``
(``(pop,)``, minimized) and constraint values ``G`` (``(pop, n_con)``, feasible
iff all ``<= 0``).  :func:`minimize` joins a problem, an optimizer and a
:class:`~.context.Budget`; the run context (:mod:`.context`) owns evaluation
counting, the best-so-far record (Deb's rules) and repair, :mod:`.checkpoint`
the checkpoints and their fingerprint, :mod:`.registry` the names; each
optimizer only implements its mathematics.
"""

from __future__ import annotations

import dataclasses
import logging
import os
from abc import ABC, abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from flexarm.errors import ConfigError
from flexarm.executors import Executor, is_executor_spec
from flexarm.io import to_jsonable, write_json
from flexarm.validate import check_range

from .checkpoint import CHECKPOINT_NAME, RESULT_NAME, restore_checkpoint, write_checkpoint
from .context import Budget, Callback, RunContext, _StopRun
from .parallel import make_mapper
from .registry import get_optimizer
from .result import MESSAGES, OptimizeResult, Status

__all__ = [
    "IterativeOptimizer",
    "Optimizer",
    "Problem",
    "minimize",
]

log = logging.getLogger(__name__)


@runtime_checkable
class Problem(Protocol):
    """Batch-evaluated, box-bounded, inequality-constrained minimization problem.

    Attributes
    ----------
    n_var : int
        Number of design variables.
    xl, xu : ndarray, shape (n_var,)
        Lower and upper bounds.
    n_con : int
        Number of inequality constraints (may be 0).

    Notes
    -----
    ``evaluate(X)`` maps ``X`` of shape ``(pop, n_var)`` to ``F`` of shape
    ``(pop,)`` and ``G`` of shape ``(pop, n_con)``.  ``F`` may be nan or inf for
    a failed evaluation; such a candidate is treated as infeasible and worst.
    The result of a row must not depend on the other rows of the batch (this
    is what makes parallel runs identical to serial ones).  An optional
    ``repair(X) -> X`` maps candidates into the valid set; if present it is
    applied to every new candidate before evaluation and the repaired vector
    is what is stored and reported.  Problems must be picklable.
    """

    n_var: int
    xl: np.ndarray
    xu: np.ndarray
    n_con: int

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


class Optimizer(ABC):
    """Base class: an optimizer is its frozen settings plus a :meth:`run` method.

    Subclasses set ``name`` (registry key), ``Settings`` (a frozen dataclass
    validating itself in ``__post_init__``) and ``checkpoint_mode``.
    """

    name: ClassVar[str]
    Settings: ClassVar[type]
    checkpoint_mode: ClassVar[str] = "state"

    def __init__(self, settings: Any = None, **overrides: Any) -> None:
        base = self.Settings() if settings is None else settings
        if not isinstance(base, self.Settings):
            raise ConfigError(
                f"{self.name}.settings", type(base).__name__, f"a {self.Settings.__name__}"
            )
        if overrides:
            allowed = [f.name for f in dataclasses.fields(self.Settings)]
            for key in overrides:
                if key not in allowed:
                    raise ConfigError(
                        f"{self.name}.{key}",
                        overrides[key],
                        f"unknown setting; allowed: {', '.join(allowed)}",
                    )
            base = dataclasses.replace(base, **overrides)
        self.settings = base

    def settings_dict(self) -> dict:
        """Settings as plain JSON-able values."""
        return to_jsonable(dataclasses.asdict(self.settings))

    @abstractmethod
    def run(self, ctx: RunContext, state: dict[str, np.ndarray] | None = None) -> Status | None:
        """Optimize until ``ctx`` says stop (or ``_StopRun`` is raised).

        ``state`` is a restored checkpoint state (``checkpoint_mode == "state"``).
        Returns a status if the optimizer itself decided to stop, else None.
        """


class IterativeOptimizer(Optimizer):
    """Optimizer made of :meth:`initialize` and repeated :meth:`step` on a state dict.

    The state is a ``dict`` of numpy arrays (scalars as 0-d arrays); steps
    return a new dict and never mutate the old one, so any state handed to
    :meth:`RunContext.boundary` is a valid checkpoint.
    """

    @abstractmethod
    def initialize(self, ctx: RunContext) -> dict[str, np.ndarray]:
        """Create and evaluate the initial state."""

    @abstractmethod
    def step(self, ctx: RunContext, state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """One iteration; returns the new state."""

    def run(self, ctx: RunContext, state: dict[str, np.ndarray] | None = None) -> Status | None:
        if state is None:
            state = self.initialize(ctx)
            ctx.boundary(state)
        while not ctx.should_stop():
            state = self.step(ctx, state)
            ctx.nit += 1
            ctx.boundary(state)
        return None


def _check_x0(x0, problem: Problem) -> np.ndarray | None:
    """Warm-start points as an array (k, n_var) inside the bounds (or None)."""
    if x0 is None:
        return None
    n = int(problem.n_var)
    try:
        X = np.array(x0, dtype=float, ndmin=2)
    except (TypeError, ValueError):
        raise ConfigError("x0", x0, f"an array of shape (k, {n})") from None
    if X.ndim != 2 or X.shape[1] != n or X.shape[0] < 1 or not np.all(np.isfinite(X)):
        raise ConfigError("x0", np.shape(X), f"finite numbers of shape (k, {n}), k >= 1")
    xl = np.asarray(problem.xl, dtype=float)
    xu = np.asarray(problem.xu, dtype=float)
    if np.any(X < xl) or np.any(X > xu):
        raise ConfigError("x0", X.tolist(), "must lie inside the bounds [xl, xu] (repair it "
                          "first, e.g. with the problem's repair())")
    return X


def _check_problem(problem: Problem) -> None:
    for attr in ("n_var", "xl", "xu", "n_con", "evaluate"):
        if not hasattr(problem, attr):
            raise ConfigError("problem", type(problem).__name__, f"an object with {attr!r}")
    n = int(problem.n_var)
    xl = np.asarray(problem.xl, dtype=float)
    xu = np.asarray(problem.xu, dtype=float)
    if n < 1 or xl.shape != (n,) or xu.shape != (n,):
        raise ConfigError("problem.xl/xu", (xl.shape, xu.shape), f"arrays of shape ({n},)")
    if not (np.all(np.isfinite(xl)) and np.all(np.isfinite(xu)) and np.all(xl < xu)):
        raise ConfigError("problem.xl/xu", (xl, xu), "finite bounds with xl < xu")
    if int(problem.n_con) < 0:
        raise ConfigError("problem.n_con", problem.n_con, "an integer >= 0")



def minimize(
    problem: Problem,
    optimizer: Optimizer | str,
    budget: Budget | int,
    rng: np.random.Generator | None = None,
    *,
    seed: int | None = None,
    workers: int | str | Executor = 1,
    checkpoint_dir: str | os.PathLike | None = None,
    checkpoint_every: int = 500,
    resume: bool = False,
    callback: Callback | None = None,
    fingerprint: Mapping[str, Any] | None = None,
    x0: np.ndarray | None = None,
) -> OptimizeResult:
    """Minimize ``problem`` with ``optimizer`` within ``budget``.

    Parameters
    ----------
    problem : Problem
        Batch-evaluated problem (see :class:`Problem`).
    optimizer : Optimizer or str
        An optimizer instance, or a registry name (default settings).
    budget : Budget or int
        Stopping rule; an int is ``Budget(max_nfev=budget)``.
    rng : numpy.random.Generator, optional
        Source of all random numbers.  Exactly one of ``rng`` and ``seed``
        may be given; with neither, a fresh seed is drawn and recorded.
    seed : int, optional
        Seed for ``numpy.random.default_rng``.
    workers : int, str, Executor or map-like
        Number of processes evaluating each batch (1: in this process), or
        anything :func:`flexarm.executors.get_executor` accepts (``"dask"``,
        ``"tcp://HOST:PORT"``, an executor).  The result does not depend on
        ``workers``.
    checkpoint_dir : path, optional
        Directory for ``checkpoint.npz`` (written every ``checkpoint_every``
        evaluations, on Ctrl-C and at the end of the run) and ``result.json`` (written at the end).
    checkpoint_every : int
        Evaluations between checkpoints.
    resume : bool
        Continue from ``checkpoint_dir/checkpoint.npz`` if it exists.
    callback : callable, optional
        ``callback(nfev, best_feasible)`` after every evaluated batch; a
        truthy return value stops the run (status ``CALLBACK``).
    x0 : array, shape (k, n_var) or (n_var,), optional
        Warm start: points the optimizer evaluates first (inside the bounds,
        else a ConfigError). HS/IHS/GHS put them in the initial memory (k <= hms rows
        replace the first random rows), DE in its initial population (the
        first k members, k <= population), SLSQP starts from them before its
        random starts, random search evaluates them first. HS, SLSQP and
        random search draw the same random numbers with and without ``x0``;
        DE draws its initial population from ``rng`` itself (scipy.stats.qmc)
        when a warm start is given.
    fingerprint : mapping, optional
        JSON-able description of the problem (whatever defines it beyond its
        bounds), stored in the checkpoint.  Resuming a checkpoint whose
        fingerprint, optimizer, settings, seed or bounds differ from this
        run's raises :class:`~.checkpoint.CheckpointError` naming the first
        difference; the budget may differ (see :mod:`.checkpoint`).

    Returns
    -------
    OptimizeResult
    """
    _check_problem(problem)
    if isinstance(optimizer, str):
        optimizer = get_optimizer(optimizer)
    if not isinstance(optimizer, Optimizer):
        raise ConfigError("optimizer", optimizer, "an Optimizer or a registry name")
    if not isinstance(budget, Budget):
        budget = Budget(max_nfev=budget)
    if not is_executor_spec(workers):
        check_range("workers", workers, 1, integer=True)
    check_range("checkpoint_every", checkpoint_every, 1, integer=True)
    if rng is not None and seed is not None:
        raise ConfigError("seed", seed, "not both rng and seed")
    if rng is None:
        if seed is None:
            seed = int(np.random.SeedSequence().entropy)
        check_range("seed", seed, 0, integer=True)
        rng = np.random.default_rng(int(seed))
    elif not isinstance(rng, np.random.Generator):
        raise ConfigError("rng", rng, "a numpy.random.Generator")
    if resume and checkpoint_dir is None:
        raise ConfigError("resume", resume, "requires checkpoint_dir")

    ckpt_path = Path(checkpoint_dir) / CHECKPOINT_NAME if checkpoint_dir is not None else None
    x0 = _check_x0(x0, problem)
    if x0 is not None:  # a warm start is part of what defines the run
        fingerprint = {**dict(fingerprint or {}), "x0": x0.tolist()}
    with make_mapper(problem, workers) as mapper:
        ctx = RunContext(problem, rng, budget, mapper, callback)
        ctx.x0 = x0
        meta_extra: dict[str, Any] = {"seed": seed, "fingerprint": to_jsonable(
            dict(fingerprint or {}))}
        state = None
        if resume and ckpt_path is not None and ckpt_path.exists():
            state = restore_checkpoint(ckpt_path, optimizer, ctx, meta_extra)
        if optimizer.checkpoint_mode == "replay":
            ctx.keep_log = ckpt_path is not None
            meta_extra["rng_state0"] = ctx.rng.bit_generator.state
        if ckpt_path is not None:
            ctx.checkpoint_every = int(checkpoint_every)
            ctx._checkpoint_hook = lambda: write_checkpoint(ckpt_path, optimizer, ctx, meta_extra)
        try:
            own = optimizer.run(ctx, state)
            if own is not None and ctx.status is None:
                ctx.status = own
            ctx.should_stop()
            if ctx.status is None:
                ctx.status = Status.CONVERGED
        except _StopRun:
            ctx.should_stop()
            if ctx.status is None:  # pragma: no cover - defensive
                ctx.status = Status.MAX_NFEV
        except KeyboardInterrupt:
            ctx.status = Status.INTERRUPTED
            log.warning("run interrupted after %d evaluations; returning best so far", ctx.nfev)
        # a final checkpoint, so that any run can be continued with a larger budget
        # (not while replaying: the checkpoint on disk holds more than this run has seen)
        if ctx._checkpoint_hook is not None and not ctx.replaying:
            ctx._checkpoint_hook()

    hb, ht = ctx.history()
    x = ctx.best_x if ctx.best_x is not None else np.full(ctx.n_var, np.nan)
    result = OptimizeResult(
        x=np.array(x, dtype=float),
        fun=float(ctx.best_f),
        feasible=bool(ctx.best_cv <= 0),
        cv=float(ctx.best_cv),
        nfev=int(ctx.nfev),
        nit=int(ctx.nit),
        status=ctx.status,
        message=MESSAGES[ctx.status],
        history_nfev=np.arange(1, hb.size + 1),
        history_best=hb,
        history_time=ht,
        wall_s=float(ctx.elapsed),
        optimizer=optimizer.name,
        settings=optimizer.settings_dict(),
        seed=seed,
    )
    if checkpoint_dir is not None:
        write_json(Path(checkpoint_dir) / RESULT_NAME, result.to_dict())
    return result
