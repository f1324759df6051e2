"""Payload-time Pareto fronts: the minimum transfer time of each payload, per model.

With a hold after arrival (``task.settle_time`` > 0) the time of the front is the
settled time, T + settling time (objective ``min-settled-time``): the moment the
payload is at the goal for good; otherwise the arrival time T.

For each model and each requested payload m the min-time problem (eq. 3.6)
gives T*(m).  With ``tighten`` the DLCC problem (eq. 3.2) is then solved at
T = T*(m): its m*(T*) >= m (up to the optimizers' tolerance) is the largest
payload that can be moved in that time, which moves the point up to the
front.  A point (T, m) is *dominated* when another point of the same model is
at least as fast and carries at least as much, and is strictly better in one
of the two; :func:`non_dominated` keeps the others.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from flexarm import config as cfg
from flexarm import io
from flexarm.arm import Scenario
from flexarm.executors import Executor, executor_context
from flexarm.report.html import after_run, write_cases
from flexarm.report.html_pages import SUB_RUNS, run_key

__all__ = ["COLUMNS", "non_dominated", "run_pareto", "time_objective"]

COLUMNS = ["model", "payload_requested", "min_time", "arrival_time", "time_kind", "feasible",
           "dlcc_at_min_time", "payload", "on_front", "active", "wall_s", "error"]


def time_objective(scenario: Scenario) -> str:
    """The objective of the front's time: the settled time (T + settling time,
    ``min-settled-time``) when the task has a hold (``task.settle_time`` > 0), else the
    arrival time T (``min-time``, eq. 3.6)."""
    return "min-settled-time" if scenario.task.settle_time > 0 else "min-time"


def non_dominated(time_: np.ndarray, payload: np.ndarray) -> np.ndarray:
    """Mask of the non-dominated points (minimum time, maximum payload).

    Point i is dominated if some j has ``time_[j] <= time_[i]`` and
    ``payload[j] >= payload[i]`` with at least one strict inequality.  Points
    with a non-finite coordinate are never on the front (and dominate nothing).

    Parameters
    ----------
    time_ : array, shape (N,)
    payload : array, shape (N,)

    Returns
    -------
    array of bool, shape (N,)

    Notes
    -----
    O(N log N): sort by time; within a group of equal times only the largest
    payload can survive, and it survives iff it exceeds the largest payload of
    every strictly faster group.
    """
    t = np.asarray(time_, dtype=float).reshape(-1)
    m = np.asarray(payload, dtype=float).reshape(-1)
    if t.shape != m.shape:
        raise ValueError("time_ and payload must have the same length")
    ok = np.isfinite(t) & np.isfinite(m)
    out = np.zeros(t.size, dtype=bool)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return out
    order = idx[np.argsort(t[idx], kind="stable")]
    ts, ms = t[order], m[order]
    starts = np.flatnonzero(np.r_[True, ts[1:] != ts[:-1]])
    gmax = np.maximum.reduceat(ms, starts)
    before = np.r_[-np.inf, np.maximum.accumulate(gmax)[:-1]]
    group = np.repeat(np.arange(starts.size), np.diff(np.r_[starts, ts.size]))
    keep = (ms == gmax[group]) & (ms > before[group])
    out[order[keep]] = True
    return out


def _at(sc: Scenario, model: str) -> Scenario:
    return dataclasses.replace(sc, model=dataclasses.replace(sc.model, kind=model))


def _min_time_task(task: tuple) -> tuple[dict[str, Any], Any]:
    """The point's row and its plan (None if the plan failed)."""
    sc, model, payload, profile, optimizer, budget, seed = task
    from flexarm.planning.api import plan
    from flexarm.planning.settings import ProblemSettings, RunSettings, SearchSettings

    t0 = time.perf_counter()
    res = None
    objective = time_objective(sc)
    row: dict[str, Any] = {"model": model, "payload_requested": float(payload),
                           "time_kind": "settled" if sc.task.settle_time > 0 else "arrival"}
    try:
        res = plan(_at(sc, model), objective, profile,
                   problem=ProblemSettings(payload=float(payload)),
                   search=SearchSettings(optimizer=optimizer, seed=seed, budget=budget),
                   run=RunSettings(workers=1))
        row.update(min_time=float(res.value) if res.feasible else math.nan,
                   arrival_time=float(res.duration) if res.feasible else math.nan,
                   feasible=bool(res.feasible), active="+".join(res.active), error="")
    except Exception as exc:  # noqa: BLE001 - a failed point is recorded, the study goes on
        row.update(min_time=math.nan, arrival_time=math.nan, feasible=False, active="",
                   error=f"{type(exc).__name__}: {exc}".replace("\n", " "))
    row["wall_s"] = time.perf_counter() - t0
    return row, res


def _dlcc_task(task: tuple) -> tuple[float, float, str]:
    sc, model, duration, profile, optimizer, budget, seed = task
    from flexarm.planning.api import plan
    from flexarm.planning.settings import ProblemSettings, RunSettings, SearchSettings

    t0 = time.perf_counter()
    try:
        res = plan(_at(sc, model), "dlcc", profile,
                   problem=ProblemSettings(duration=float(duration)),
                   search=SearchSettings(optimizer=optimizer, seed=seed, budget=budget),
                   run=RunSettings(workers=1))
        return (float(res.value) if res.feasible else math.nan, time.perf_counter() - t0, "")
    except Exception as exc:  # noqa: BLE001
        return math.nan, time.perf_counter() - t0, f"{type(exc).__name__}: {exc}"


def run_pareto(scenario: Scenario, models: Sequence[str], profile: str,
               payloads: np.ndarray, *, tighten: bool = False, optimizer: str = "de",
               budget: int | None = None, seed: int = 0,
               workers: int | str | Executor = 1, scheduler: str | None = None,
               out: Path | None = None, plots: bool = True, fmt: str = "png") -> list[dict]:
    """Minimum time for each (model, payload), optionally tightened by DLCC; the fronts.

    Parameters
    ----------
    scenario : Scenario
    models : sequence of str
        Model kinds ("rigid", "small", "large").
    profile : str
    payloads : array, shape (P,)
        Requested tip masses, kg.
    tighten : bool
        Run DLCC at each finite T* and use ``max(m, m*(T*))`` as the point's payload.
    optimizer, budget, seed
        Of every plan (budget None: the objective's default for the model).
    workers, scheduler
        Executor of the plans (:func:`flexarm.executors.get_executor`).
    out : Path, optional
        Directory for ``pareto.csv``, ``pareto.json`` and ``pareto.<fmt>``,
        written atomically.

    Returns
    -------
    list of dict, length len(models) * P
        Rows of pareto.csv (:data:`COLUMNS`), model-major.
    """
    payloads = np.asarray(payloads, dtype=float).reshape(-1)
    tasks = [(scenario, m, float(p), profile, optimizer, budget, seed)
             for m in models for p in payloads]
    started = time.perf_counter()
    with executor_context(workers, scheduler) as ex:
        done = ex.map(_min_time_task, tasks)
        rows = [row for row, _ in done]
        plans = {run_key(row): res for row, res in done}
        for r in rows:
            r["dlcc_at_min_time"] = math.nan
            r["payload"] = r["payload_requested"] if r["feasible"] else math.nan
        if tighten:
            # DLCC at the arrival time T* (with a hold, its margins cover the hold too)
            todo = [i for i, r in enumerate(rows) if math.isfinite(r["min_time"])]
            extra = ex.map(_dlcc_task, [(scenario, rows[i]["model"], rows[i]["arrival_time"],
                                         profile, optimizer, budget, seed) for i in todo])
            for i, (m_star, wall, err) in zip(todo, extra, strict=True):
                r = rows[i]
                r["dlcc_at_min_time"] = m_star
                r["wall_s"] += wall
                if math.isfinite(m_star):
                    r["payload"] = max(r["payload_requested"], m_star)
                if err:
                    r["error"] = (r["error"] + "; " if r["error"] else "") + "dlcc: " + err
    for model in models:
        idx = [i for i, r in enumerate(rows) if r["model"] == model]
        mask = non_dominated(np.array([rows[i]["min_time"] for i in idx]),
                             np.array([rows[i]["payload"] for i in idx]))
        for i, keep in zip(idx, mask, strict=True):
            rows[i]["on_front"] = bool(keep)
    wall = time.perf_counter() - started
    if out is not None:
        from flexarm.study.sweep import _cell

        with io.output_dir(out) as stage:
            io.write_rows(stage / "pareto.csv", rows, COLUMNS, cell=_cell)
            io.write_json(stage / "pareto.json", {
                "models": list(models), "profile": profile, "payloads": payloads,
                "tighten": tighten, "optimizer": optimizer, "budget": budget, "seed": seed,
                "rows": rows, "wall_s": wall, "scenario": cfg.scenario_to_dict(scenario)})
            io.atomic_write_text(stage / "config.toml", cfg.dump_toml(scenario))
            if plots:
                from flexarm.study.plots import pareto_figure

                pareto_figure(stage / f"pareto.{fmt}", rows)
            write_cases(stage, plans, SUB_RUNS["pareto"])
            after_run(stage)
    return rows
