"""Run context of one optimizer run: the :class:`Budget` and the :class:`RunContext`.

The run context owns evaluation counting, repair, the best-so-far record
(Deb's rules), the history, the replay log of wrapped solvers and the hook
that writes checkpoints; the optimizers only call :meth:`RunContext.evaluate`
and (iterative ones) :meth:`RunContext.boundary`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from flexarm.errors import ConfigError
from flexarm.validate import check_range

from .constraints import best_index, better_one, sanitize
from .result import Status

if TYPE_CHECKING:
    from .base import Problem

__all__ = ["Budget", "Callback", "RunContext"]

Callback = Callable[[int, float], Any]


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


class _StopRun(Exception):
    """Raised inside evaluate() to unwind a wrapped solver when the run must stop."""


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
        #: Optional initial guess, shape (n_var,) (warm start; an optimizer that
        #: supports it puts it in its first population, the others ignore it).
        self.x0: np.ndarray | None = None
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
