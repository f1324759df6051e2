"""Problem protocol, budget, result, registry and the :func:`minimize` driver.

The optimizers know nothing of robots: they see a :class:`Problem` that maps a
batch of design vectors ``X`` of shape ``(pop, n_var)`` to objectives ``F``
(``(pop,)``, minimized) and constraint values ``G`` (``(pop, n_con)``, feasible
iff all ``<= 0``).  :func:`minimize` joins a problem, an optimizer and a
:class:`Budget`; it owns evaluation counting, the best-so-far record (Deb's
rules), repair, the process pool, checkpoints and Ctrl-C handling, so each
optimizer only implements its mathematics.

Checkpoints come in two flavours (``Optimizer.checkpoint_mode``):

``"state"``
    Iterative optimizers (HS, IHS, GHS, random search) hand their full state
    (plain arrays) to the run context after every step; the checkpoint holds
    that state, the Generator's ``bit_generator.state`` and the run record.
``"replay"``
    Wrapped scipy solvers cannot be frozen mid-run.  Their checkpoint holds
    the Generator state at the start of the run and the log of every
    evaluated ``(X, F, G)``.  On resume the solver is rerun from the same
    Generator state and the logged evaluations are served from the log
    (checked row by row), so the problem is not evaluated again and the run
    continues to exactly the result of an uninterrupted one.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import logging
import math
import os
import tempfile
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from flexarm.errors import ConfigError

from .constraints import best_index, better_one, sanitize
from .parallel import make_mapper

__all__ = [
    "Problem",
    "Budget",
    "Status",
    "OptimizeResult",
    "Optimizer",
    "IterativeOptimizer",
    "RunContext",
    "OPTIMIZERS",
    "register",
    "get_optimizer",
    "minimize",
    "load_checkpoint",
    "write_json_atomic",
    "check_range",
    "CHECKPOINT_NAME",
    "RESULT_NAME",
]

log = logging.getLogger(__name__)

CHECKPOINT_NAME = "checkpoint.npz"
RESULT_NAME = "result.json"
_CHECKPOINT_VERSION = 1

Callback = Callable[[int, float], Any]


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


class Status(enum.IntEnum):
    """Why a run ended."""

    MAX_NFEV = 0
    """The evaluation budget was used up."""
    TARGET_REACHED = 1
    """The best feasible value reached ``Budget.target``."""
    CONVERGED = 2
    """The optimizer's own stopping rule fired (e.g. DE tolerance, all SLSQP starts done)."""
    MAX_TIME = 3
    """The wall-time budget was used up."""
    CALLBACK = 4
    """The callback asked to stop."""
    INTERRUPTED = 5
    """KeyboardInterrupt (Ctrl-C); the best point found so far is returned."""


_MESSAGES = {
    Status.MAX_NFEV: "evaluation budget exhausted",
    Status.TARGET_REACHED: "target value reached",
    Status.CONVERGED: "optimizer converged",
    Status.MAX_TIME: "wall-time budget exhausted",
    Status.CALLBACK: "stopped by callback",
    Status.INTERRUPTED: "interrupted (KeyboardInterrupt); best point so far returned",
}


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


@dataclasses.dataclass(frozen=True)
class Budget:
    """When to stop a run.

    Attributes
    ----------
    max_nfev : int
        Maximum number of evaluations (rows passed to ``Problem.evaluate``).
    max_wall_s : float or None
        Optional wall-time limit in seconds (makes a run non-reproducible).
    target : float or None
        Stop as soon as a feasible point with ``f <= target`` is found.
    """

    max_nfev: int
    max_wall_s: float | None = None
    target: float | None = None

    def __post_init__(self) -> None:
        check_range("budget.max_nfev", self.max_nfev, 1, integer=True)
        object.__setattr__(self, "max_nfev", int(self.max_nfev))
        if self.max_wall_s is not None:
            check_range("budget.max_wall_s", self.max_wall_s, 0, lo_open=True)
        if self.target is not None:
            check_range("budget.target", self.target)


def _jsonable(value: Any) -> Any:
    """Convert numpy values, enums and non-finite floats to plain JSON values."""
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclasses.dataclass(frozen=True)
class OptimizeResult:
    """Outcome of :func:`minimize` (plain data).

    Attributes
    ----------
    x : ndarray, shape (n_var,)
        Best point by Deb's rules (repaired if the problem repairs).
    fun : float
        Objective at ``x``.
    feasible : bool
        Whether ``x`` satisfies all constraints.
    cv : float
        Total constraint violation of ``x``.
    nfev, nit : int
        Evaluations and optimizer iterations used.
    status : Status
        Why the run ended.
    message : str
        Human-readable status.
    history_nfev : ndarray, shape (k,)
        Evaluation counts ``1..nfev``.
    history_best : ndarray, shape (k,)
        Best feasible objective after each evaluation (``inf`` before the first feasible one).
    history_time : ndarray, shape (k,)
        Wall time in seconds since the start of the run at each evaluation.
    wall_s : float
        Total wall time of the run (including time before a resume).
    optimizer : str
        Registry name of the optimizer.
    settings : dict
        Optimizer settings as plain values.
    seed : int or None
        Seed the Generator was made from (None if a Generator was passed).
    """

    x: np.ndarray
    fun: float
    feasible: bool
    cv: float
    nfev: int
    nit: int
    status: Status
    message: str
    history_nfev: np.ndarray
    history_best: np.ndarray
    history_time: np.ndarray
    wall_s: float
    optimizer: str
    settings: dict
    seed: int | None = None

    @property
    def success(self) -> bool:
        """True unless the run was interrupted or stopped early by the callback."""
        return self.status not in (Status.INTERRUPTED, Status.CALLBACK)

    def summary(self) -> str:
        """Multi-line human-readable summary."""
        xs = np.array2string(np.asarray(self.x), precision=6, separator=", ", max_line_width=90)
        lines = [
            f"optimizer : {self.optimizer}",
            f"status    : {self.status.name} ({self.message})",
            f"fun       : {self.fun:.10g}",
            f"feasible  : {self.feasible} (cv = {self.cv:.3g})",
            f"x         : {xs}",
            f"nfev / nit: {self.nfev} / {self.nit}",
            f"wall time : {self.wall_s:.3f} s",
            "settings  : " + ", ".join(f"{k}={v}" for k, v in _jsonable(self.settings).items()),
        ]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-able dict (non-finite floats become None, arrays become lists)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d["status"] = self.status.name
        return _jsonable(d)


# ---------------------------------------------------------------------------
# Run context
# ---------------------------------------------------------------------------


class _StopRun(Exception):
    """Raised inside evaluate() to unwind a wrapped solver when the run must stop."""


def _atomic_write_bytes(path: Path, writer: Callable[[Any], None]) -> None:
    """Write a file atomically: temp file in the same directory, fsync, os.replace."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            writer(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json_atomic(path: str | os.PathLike, data: Any) -> None:
    """Write ``data`` as JSON atomically."""
    text = json.dumps(_jsonable(data), indent=2).encode()
    _atomic_write_bytes(Path(path), lambda fh: fh.write(text))


@dataclasses.dataclass
class _Snapshot:
    state: dict[str, np.ndarray]
    nfev: int
    nit: int
    rng_state: dict
    best_x: np.ndarray | None
    best_f: float
    best_cv: float


class RunContext:
    """Evaluation bookkeeping shared by :func:`minimize` and the optimizers.

    Optimizers call :meth:`evaluate`, read :attr:`rng`, :attr:`remaining` and
    :attr:`progress`, and (iterative ones) :meth:`boundary` after each step.
    """

    def __init__(
        self,
        problem: Problem,
        rng: np.random.Generator,
        budget: Budget,
        mapper: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
        callback: Callback | None = None,
    ) -> None:
        self.problem = problem
        self.rng = rng
        self.budget = budget
        self.n_var = int(problem.n_var)
        self.n_con = int(problem.n_con)
        self.xl = np.asarray(problem.xl, dtype=float).reshape(self.n_var)
        self.xu = np.asarray(problem.xu, dtype=float).reshape(self.n_var)
        self._mapper = mapper
        self._repair = getattr(problem, "repair", None)
        self.callback = callback
        self.nfev = 0
        self.nit = 0
        self.best_x: np.ndarray | None = None
        self.best_f = math.inf
        self.best_cv = math.inf
        self._best_feasible = math.inf
        self._hist_best: list[np.ndarray] = []
        self._hist_time: list[np.ndarray] = []
        self.status: Status | None = None
        #: warm-start points (k, n_var) of :func:`minimize`, or None
        self.x0: np.ndarray | None = None
        self._t0 = time.perf_counter()
        self.elapsed_before = 0.0
        # replay log (checkpoint_mode == "replay")
        self.keep_log = False
        self._log_X: list[np.ndarray] = []
        self._log_F: list[np.ndarray] = []
        self._log_G: list[np.ndarray] = []
        self._replay: tuple[np.ndarray, ...] | None = None
        self._replay_pos = 0
        # checkpoint hooks, set by minimize
        self.snapshot: _Snapshot | None = None
        self._checkpoint_hook: Callable[[], None] | None = None
        self.checkpoint_every = 0
        self._last_ckpt_nfev = 0

    # -- read-only helpers -------------------------------------------------
    def with_x0(self, X: np.ndarray) -> np.ndarray:
        """``X`` (k, n_var) with its first rows replaced by the warm start :attr:`x0`."""
        if self.x0 is None:
            return X
        X = np.array(X, dtype=float, copy=True)
        k = min(X.shape[0], self.x0.shape[0])
        X[:k] = self.x0[:k]
        return X

    @property
    def remaining(self) -> int:
        """Evaluations left in the budget."""
        return self.budget.max_nfev - self.nfev

    @property
    def progress(self) -> float:
        """Fraction of the evaluation budget used, in [0, 1]."""
        return min(1.0, self.nfev / self.budget.max_nfev)

    @property
    def elapsed(self) -> float:
        """Wall time of the run so far, seconds."""
        return self.elapsed_before + time.perf_counter() - self._t0

    def should_stop(self) -> bool:
        """True (and :attr:`status` set) when the budget or target says stop."""
        if self.status is not None:
            return True
        b = self.budget
        if self.nfev >= b.max_nfev:
            self.status = Status.MAX_NFEV
        elif b.target is not None and self._best_feasible <= b.target:
            self.status = Status.TARGET_REACHED
        elif b.max_wall_s is not None and self.elapsed >= b.max_wall_s:
            self.status = Status.MAX_TIME
        return self.status is not None

    # -- evaluation --------------------------------------------------------
    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Repair, evaluate and record a batch; see :meth:`evaluate_g`."""
        return self.evaluate_g(X)[:3]

    def evaluate_g(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Repair, evaluate and record a batch.

        Parameters
        ----------
        X : ndarray, shape (b, n_var)
            Candidates.  If ``b`` exceeds :attr:`remaining`, only the first
            ``remaining`` rows are evaluated and recorded, then the run stops.

        Returns
        -------
        X : ndarray, shape (b, n_var)
            Repaired candidates (what should be stored by the optimizer).
        f : ndarray, shape (b,)
            Objectives, ``inf`` for failed evaluations.
        cv : ndarray, shape (b,)
            Total constraint violations.
        G : ndarray, shape (b, n_con)
            Raw constraint values.

        Raises
        ------
        _StopRun
            If the run must stop (budget, target, time, callback) before or
            because of this batch; the evaluated part is recorded first.
        """
        if self.should_stop():
            raise _StopRun
        X = np.array(X, dtype=float, ndmin=2)
        if X.shape[1] != self.n_var:
            raise ValueError(f"X must have shape (b, {self.n_var}), got {X.shape}")
        truncated = X.shape[0] > self.remaining
        if truncated:
            X = X[: self.remaining]
        if self._repair is not None:
            X = np.asarray(self._repair(X.copy()), dtype=float)
            if X.shape[1] != self.n_var:
                raise ValueError("problem.repair changed the shape of X")
        F, G, T = self._eval_rows(X)
        f, cv = sanitize(F, G, self.n_con)
        self._record(X, f, cv, F, G, T)
        stop_requested = False
        if self.callback is not None:
            stop_requested = bool(self.callback(self.nfev, self._best_feasible))
        if self.keep_log:
            self._maybe_checkpoint()
        if stop_requested:
            self.status = Status.CALLBACK
            raise _StopRun
        if truncated:
            self.should_stop()
            raise _StopRun
        return X, f, cv, G

    def _eval_rows(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Evaluate rows, serving them from the replay log while it lasts.

        Returns F, G and, for replayed rows, their logged time stamps (else None).
        """
        b = X.shape[0]
        if not self.replaying:
            F, G = self._call_mapper(X)
            return F, G, None
        LX, LF, LG, LT = self._replay
        p = self._replay_pos
        k = min(b, LX.shape[0] - p)
        if not np.array_equal(LX[p : p + k], X[:k]):
            raise ConfigError(
                "resume",
                "checkpoint",
                "the run does not replay the checkpoint's evaluations "
                "(different problem, optimizer, settings or seed)",
            )
        F, G, T = LF[p : p + k], LG[p : p + k], LT[p : p + k]
        self._replay_pos += k
        if not self.replaying:  # log used up: the clock continues from the logged time
            self.elapsed_before = float(LT[-1])
            self._t0 = time.perf_counter()
        if k < b:
            F2, G2 = self._call_mapper(X[k:])
            F, G = np.concatenate([F, F2]), np.concatenate([G, G2])
            T = np.concatenate([T, np.full(b - k, self.elapsed)])
        return F, G, T

    @property
    def replaying(self) -> bool:
        """True while evaluations are served from a checkpoint's log."""
        return self._replay is not None and self._replay_pos < self._replay[0].shape[0]

    def _call_mapper(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F, G = self._mapper(X)
        F = np.asarray(F, dtype=float).reshape(X.shape[0])
        G = np.asarray(G, dtype=float).reshape(X.shape[0], self.n_con)
        return F, G

    def _record(self, X, f, cv, F, G, T=None) -> None:
        b = X.shape[0]
        if b == 0:
            return
        i = best_index(f, cv)
        if self.best_x is None or better_one(f[i], cv[i], self.best_f, self.best_cv):
            self.best_x, self.best_f, self.best_cv = X[i].copy(), float(f[i]), float(cv[i])
        feas_f = np.where(cv <= 0, f, np.inf)
        hist = np.minimum.accumulate(np.concatenate([[self._best_feasible], feas_f]))[1:]
        self._best_feasible = float(hist[-1])
        self._hist_best.append(hist)
        self._hist_time.append(np.full(b, self.elapsed) if T is None else np.asarray(T, float))
        self.nfev += b
        if self.keep_log:
            self._log_X.append(X.copy())
            self._log_F.append(np.asarray(F, dtype=float).copy())
            self._log_G.append(np.asarray(G, dtype=float).copy())

    # -- checkpoints -------------------------------------------------------
    def boundary(self, state: Mapping[str, Any]) -> None:
        """Mark a consistent point between steps of an iterative optimizer.

        ``state`` must not be mutated afterwards (optimizers return new arrays).
        """
        self.snapshot = _Snapshot(
            state={k: np.asarray(v) for k, v in state.items()},
            nfev=self.nfev,
            nit=self.nit,
            rng_state=self.rng.bit_generator.state,
            best_x=self.best_x,
            best_f=self.best_f,
            best_cv=self.best_cv,
        )
        self._maybe_checkpoint()

    def _maybe_checkpoint(self) -> None:
        if self._checkpoint_hook is None or self.checkpoint_every <= 0 or self.replaying:
            return
        if self.nfev - self._last_ckpt_nfev >= self.checkpoint_every:
            self._checkpoint_hook()
            self._last_ckpt_nfev = self.nfev

    def history(self, upto: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Best-feasible history and time stamps, shape (nfev,) each (or first ``upto``)."""
        hb = np.concatenate(self._hist_best) if self._hist_best else np.zeros(0)
        ht = np.concatenate(self._hist_time) if self._hist_time else np.zeros(0)
        if upto is not None:
            hb, ht = hb[:upto], ht[:upto]
        return hb, ht

    def log_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Evaluation log ``(X, F, G)`` in order, shapes (nfev, n_var), (nfev,), (nfev, n_con)."""
        if not self._log_X:
            return np.zeros((0, self.n_var)), np.zeros(0), np.zeros((0, self.n_con))
        return (
            np.concatenate(self._log_X),
            np.concatenate(self._log_F),
            np.concatenate(self._log_G),
        )


# ---------------------------------------------------------------------------
# Optimizer base classes and registry
# ---------------------------------------------------------------------------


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
        return _jsonable(dataclasses.asdict(self.settings))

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


OPTIMIZERS: dict[str, type[Optimizer]] = {}


def register(cls: type[Optimizer]) -> type[Optimizer]:
    """Class decorator adding an optimizer to :data:`OPTIMIZERS` under ``cls.name``."""
    OPTIMIZERS[cls.name] = cls
    return cls


def _ensure_registry() -> None:
    from . import adapters, harmony  # noqa: F401  (registration side effect)


def get_optimizer(name: str, **settings: Any) -> Optimizer:
    """Optimizer instance by registry name.

    Parameters
    ----------
    name : str
        One of ``"hs", "ihs", "ghs", "de", "slsqp", "random"``.
    **settings
        Overrides of the optimizer's default settings.

    Raises
    ------
    ConfigError
        Unknown name, unknown setting, or a setting out of range.
    """
    _ensure_registry()
    try:
        cls = OPTIMIZERS[name]
    except (KeyError, TypeError):
        raise ConfigError("optimizer", name, f"one of {', '.join(sorted(OPTIMIZERS))}") from None
    return cls(**settings)


# ---------------------------------------------------------------------------
# minimize
# ---------------------------------------------------------------------------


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


def _check_x0(x0, problem: Problem) -> np.ndarray | None:
    """Warm-start points as an array (k, n_var) clipped to the bounds (or None)."""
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
    return np.clip(X, xl, xu)


def _bounds_fingerprint(ctx: RunContext) -> list:
    return [ctx.n_var, ctx.n_con, ctx.xl.tolist(), ctx.xu.tolist()]


def _write_checkpoint(path: Path, opt: Optimizer, ctx: RunContext, meta_extra: dict) -> None:
    meta: dict[str, Any] = {
        "version": _CHECKPOINT_VERSION,
        "optimizer": opt.name,
        "settings": opt.settings_dict(),
        "mode": opt.checkpoint_mode,
        "problem": _bounds_fingerprint(ctx),
        "budget": dataclasses.asdict(ctx.budget),
        **meta_extra,
    }
    arrays: dict[str, np.ndarray] = {}
    if opt.checkpoint_mode == "state":
        snap = ctx.snapshot
        if snap is None:
            return
        meta.update(
            nfev=snap.nfev,
            nit=snap.nit,
            rng_state=snap.rng_state,
            best_f=snap.best_f,
            best_cv=snap.best_cv,
        )
        hb, ht = ctx.history(snap.nfev)
        if snap.best_x is not None:
            arrays["best_x"] = snap.best_x
        for k, v in snap.state.items():
            arrays[f"state__{k}"] = v
    else:
        hb, ht = ctx.history()
        LX, LF, LG = ctx.log_arrays()
        meta.update(nfev=ctx.nfev, rng_state=meta_extra["rng_state0"])
        arrays.update(log_X=LX, log_F=LF, log_G=LG)
    meta["elapsed"] = float(ht[-1]) if ht.size else 0.0
    arrays["hist_best"] = hb
    arrays["hist_time"] = ht
    arrays["meta"] = np.array(json.dumps(_jsonable(meta)))
    _atomic_write_bytes(path, lambda fh: np.savez(fh, **arrays))


def load_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """Read a checkpoint file: ``(meta, arrays)``."""
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("meta")))
    return meta, arrays


def _restore(path: Path, opt: Optimizer, ctx: RunContext) -> dict[str, np.ndarray] | None:
    meta, arrays = load_checkpoint(path)
    if meta.get("version") != _CHECKPOINT_VERSION:
        raise ConfigError("resume", str(path), f"a checkpoint of version {_CHECKPOINT_VERSION}")
    if meta["optimizer"] != opt.name or meta["settings"] != opt.settings_dict():
        raise ConfigError(
            "resume",
            f"{meta['optimizer']} {meta['settings']}",
            f"the same optimizer and settings as this run ({opt.name} {opt.settings_dict()})",
        )
    if meta["problem"] != _jsonable(_bounds_fingerprint(ctx)):
        raise ConfigError("resume", str(path), "a checkpoint of a problem with the same bounds")
    if meta["budget"] != dataclasses.asdict(ctx.budget):
        log.warning("resuming with a different budget than the checkpoint's: %s", meta["budget"])
    ctx.rng.bit_generator.state = meta["rng_state"]
    if meta["mode"] == "replay":
        ctx._replay = (arrays["log_X"], arrays["log_F"], arrays["log_G"], arrays["hist_time"])
        return None
    ctx.elapsed_before = float(meta["elapsed"])
    ctx.nfev = int(meta["nfev"])
    ctx.nit = int(meta["nit"])
    ctx.best_f = float(meta["best_f"]) if meta["best_f"] is not None else math.inf
    ctx.best_cv = float(meta["best_cv"]) if meta["best_cv"] is not None else math.inf
    ctx.best_x = arrays.get("best_x")
    hb = arrays["hist_best"]
    ctx._hist_best = [hb]
    ctx._hist_time = [arrays["hist_time"]]
    ctx._best_feasible = float(hb[-1]) if hb.size else math.inf
    ctx._last_ckpt_nfev = ctx.nfev
    state = {k[len("state__") :]: v for k, v in arrays.items() if k.startswith("state__")}
    return state


def minimize(
    problem: Problem,
    optimizer: Optimizer | str,
    budget: Budget | int,
    rng: np.random.Generator | None = None,
    *,
    seed: int | None = None,
    workers: int = 1,
    checkpoint_dir: str | os.PathLike | None = None,
    checkpoint_every: int = 500,
    resume: bool = False,
    callback: Callback | None = None,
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
    workers : int
        Number of processes evaluating each batch (1: in this process).  The
        result does not depend on ``workers``.
    checkpoint_dir : path, optional
        Directory for ``checkpoint.npz`` (written every ``checkpoint_every``
        evaluations and on Ctrl-C) and ``result.json`` (written at the end).
    checkpoint_every : int
        Evaluations between checkpoints.
    resume : bool
        Continue from ``checkpoint_dir/checkpoint.npz`` if it exists.
    callback : callable, optional
        ``callback(nfev, best_feasible)`` after every evaluated batch; a
        truthy return value stops the run (status ``CALLBACK``).
    x0 : array, shape (k, n_var) or (n_var,), optional
        Warm start: points the optimizer evaluates first (clipped to the
        bounds). HS/IHS/GHS put them in the initial memory (k <= hms rows
        replace the first random rows), DE in its initial population (the
        first k members, k <= population), SLSQP starts from them before its
        random starts, random search evaluates them first. HS, SLSQP and
        random search draw the same random numbers with and without ``x0``;
        DE draws its initial population from ``rng`` itself (scipy.stats.qmc)
        when a warm start is given.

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
    with make_mapper(problem, int(workers)) as mapper:
        ctx = RunContext(problem, rng, budget, mapper, callback)
        ctx.x0 = x0
        meta_extra: dict[str, Any] = {"seed": seed}
        state = None
        if resume and ckpt_path is not None and ckpt_path.exists():
            state = _restore(ckpt_path, optimizer, ctx)
        if optimizer.checkpoint_mode == "replay":
            ctx.keep_log = ckpt_path is not None
            meta_extra["rng_state0"] = ctx.rng.bit_generator.state
        if ckpt_path is not None:
            ctx.checkpoint_every = int(checkpoint_every)
            ctx._checkpoint_hook = lambda: _write_checkpoint(ckpt_path, optimizer, ctx, meta_extra)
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
            if ctx._checkpoint_hook is not None:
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
        message=_MESSAGES[ctx.status],
        history_nfev=np.arange(1, hb.size + 1),
        history_best=hb,
        history_time=ht,
        wall_s=float(ctx.elapsed),
        optimizer=optimizer.name,
        settings=optimizer.settings_dict(),
        seed=seed,
    )
    if checkpoint_dir is not None:
        write_json_atomic(Path(checkpoint_dir) / RESULT_NAME, result.to_dict())
    return result
