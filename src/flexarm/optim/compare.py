"""Compare optimizers on one problem over several seeds (pure data, no plotting).

For every optimizer and seed one :func:`~flexarm.optim.base.minimize` run is
made.  Per optimizer the table reports the median, best and worst final
value (an infeasible final point counts as ``+inf``), the number of feasible
runs, and the median number of evaluations and wall time needed to reach the
*target*

.. math:: f_{target} = f^* + (1 - q)\\,|f^*|, \\qquad q = 0.99,

i.e. within 1 % of ``|f*|`` of the best known value ``f*`` (for a maximized
quantity stored as ``f = -m`` this is exactly "99 % of the best ``m``").  If
``f* == 0`` the absolute tolerance ``atol`` is used instead.  ``f*`` is the
``reference`` if given, else the best final feasible value over all runs.  A
run that never reaches the target counts as ``inf`` in the medians, so a
finite median means more than half of the runs got there.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from flexarm.errors import ConfigError
from flexarm.executors import Executor, executor_context

from .base import Problem, minimize
from .context import Budget
from .registry import get_optimizer
from .result import OptimizeResult

__all__ = ["RunRecord", "CompareRow", "CompareResult", "compare", "target_value"]


def target_value(f_best: float, quality: float = 0.99, atol: float = 1e-8) -> float:
    """Objective value counting as "reached": ``f_best + max((1 - quality) |f_best|, atol)``."""
    return f_best + max((1.0 - quality) * abs(f_best), atol)


@dataclasses.dataclass(frozen=True)
class RunRecord:
    """One run: optimizer, seed, final value and when the target was reached."""

    optimizer: str
    seed: int
    fun: float
    feasible: bool
    nfev: int
    wall_s: float
    nfev_to_target: float
    time_to_target: float


@dataclasses.dataclass(frozen=True)
class CompareRow:
    """Statistics of one optimizer over all seeds."""

    optimizer: str
    runs: int
    feasible_runs: int
    reached: int
    median: float
    best: float
    worst: float
    median_nfev_to_target: float
    median_time_to_target: float
    median_wall_s: float


@dataclasses.dataclass(frozen=True)
class CompareResult:
    """Outcome of :func:`compare`.

    Attributes
    ----------
    rows : tuple of CompareRow
        One row per optimizer, in the order asked for.
    runs : tuple of RunRecord
        Every run.
    f_best : float
        Best known value used for the target (reference or best of all runs).
    target : float
        Objective value counting as reached.
    quality : float
        Fraction defining the target (0.99).
    """

    rows: tuple[CompareRow, ...]
    runs: tuple[RunRecord, ...]
    f_best: float
    target: float
    quality: float

    def to_rows(self) -> list[dict[str, Any]]:
        """One dict per optimizer (CSV-ready, plain Python values)."""
        return [dataclasses.asdict(r) for r in self.rows]

    def summary(self) -> str:
        """Fixed-width table of the rows."""
        head = (
            f"best known f* = {self.f_best:.8g}, target = {self.target:.8g} "
            f"({self.quality:.0%} of |f*|)"
        )
        cols = [
            "optimizer",
            "runs",
            "feas",
            "hit",
            "median",
            "best",
            "worst",
            "nfev->tgt",
            "time->tgt [s]",
        ]
        lines = [head, " ".join(f"{c:>13s}" for c in cols)]
        for r in self.rows:
            vals = [
                r.optimizer,
                str(r.runs),
                str(r.feasible_runs),
                str(r.reached),
                f"{r.median:.6g}",
                f"{r.best:.6g}",
                f"{r.worst:.6g}",
                f"{r.median_nfev_to_target:.6g}",
                f"{r.median_time_to_target:.3g}",
            ]
            lines.append(" ".join(f"{v:>13s}" for v in vals))
        return "\n".join(lines)


def _first_reach(res: OptimizeResult, target: float) -> tuple[float, float]:
    hit = np.nonzero(res.history_best <= target)[0]
    if hit.size == 0:
        return math.inf, math.inf
    i = int(hit[0])
    return float(res.history_nfev[i]), float(res.history_time[i])


def compare(
    problem_factory: Callable[[], Problem],
    optimizers: Sequence[str],
    seeds: Sequence[int],
    budget: Budget | int,
    *,
    settings: Mapping[str, Mapping[str, Any]] | None = None,
    reference: float | None = None,
    quality: float = 0.99,
    atol: float = 1e-8,
    workers: int | str | Executor = 1,
    callback: Callable[[str, int, OptimizeResult], Any] | None = None,
) -> CompareResult:
    """Run every optimizer with every seed and tabulate.

    Parameters
    ----------
    problem_factory : callable
        ``problem_factory() -> Problem``; called once per run.
    optimizers : sequence of str
        Registry names.
    seeds : sequence of int
        Seeds; each optimizer runs once per seed.
    budget : Budget or int
        Budget of every run.
    settings : mapping, optional
        ``{name: {setting: value}}`` overrides per optimizer.
    reference : float, optional
        Best known objective; default: best feasible final value of all runs.
    quality : float
        Target fraction in (0, 1], see the module docstring.
    atol : float
        Absolute target tolerance used when ``|f*|`` is tiny.
    workers : int, str or Executor
        Executor of every run's evaluation batches
        (:func:`flexarm.executors.get_executor`); made once for all runs.
    callback : callable, optional
        ``callback(name, seed, result)`` after each run (progress display).

    Returns
    -------
    CompareResult
    """
    if not optimizers:
        raise ConfigError("optimizers", optimizers, "a non-empty list of optimizer names")
    if not seeds:
        raise ConfigError("seeds", seeds, "a non-empty list of integer seeds")
    if not (0.0 < quality <= 1.0):
        raise ConfigError("quality", quality, "a number in (0, 1]")
    settings = dict(settings or {})
    results: list[tuple[str, int, OptimizeResult]] = []
    with executor_context(workers) as ex:
        for name in optimizers:
            opt = get_optimizer(name, **dict(settings.get(name, {})))
            for seed in seeds:
                res = minimize(problem_factory(), opt, budget, seed=int(seed), workers=ex)
                results.append((name, int(seed), res))
                if callback is not None:
                    callback(name, int(seed), res)
    finals = [r.fun for _, _, r in results if r.feasible]
    if reference is not None:
        f_best = float(reference)
    elif finals:
        f_best = float(min(finals))
    else:
        f_best = math.nan
    target = target_value(f_best, quality, atol) if math.isfinite(f_best) else -math.inf
    records = []
    for name, seed, r in results:
        n_t, t_t = _first_reach(r, target)
        records.append(
            RunRecord(
                name,
                seed,
                r.fun if r.feasible else math.inf,
                r.feasible,
                r.nfev,
                r.wall_s,
                n_t,
                t_t,
            )
        )
    rows = []
    for name in optimizers:
        recs = [rc for rc in records if rc.optimizer == name]
        vals = np.array([rc.fun for rc in recs])
        rows.append(
            CompareRow(
                optimizer=name,
                runs=len(recs),
                feasible_runs=sum(rc.feasible for rc in recs),
                reached=sum(math.isfinite(rc.nfev_to_target) for rc in recs),
                median=float(np.median(vals)),
                best=float(np.min(vals)),
                worst=float(np.max(vals)),
                median_nfev_to_target=float(np.median([rc.nfev_to_target for rc in recs])),
                median_time_to_target=float(np.median([rc.time_to_target for rc in recs])),
                median_wall_s=float(np.median([rc.wall_s for rc in recs])),
            )
        )
    return CompareResult(tuple(rows), tuple(records), f_best, target, quality)
