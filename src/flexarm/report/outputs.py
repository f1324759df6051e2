"""Write the files of a plan: result.json, timeseries.csv, shapes.npz, config.toml and
figures (report.html is written by the commands, :func:`flexarm.report.html.after_run`)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from flexarm import config as cfg
from flexarm import io
from flexarm.report.shapes import SHAPES_NAME, write_shapes

__all__ = ["phases", "scenario_at", "timeseries_table", "tip_error", "write_plan",
           "write_simulation", "write_timeseries"]


def timeseries_table(resp, goal=None) -> tuple[list[str], np.ndarray]:
    """Columns and data of ``timeseries.csv`` for a model Response.

    Columns: ``t, q1..qm, dq1..dqm, ddq1..ddqm, tau1..taum, tip_x, tip_z,
    defl1..deflm, rigid_tip_x, rigid_tip_z`` (SI units, rad), with elastic joints
    ``qlink1..m`` (link-side angles) and ``spring1..m`` (q - qlink, the spring's
    deflection), and ``tip_error`` (|X_tip - X_goal|, m) when ``goal`` (shape (2,)) is
    given.
    """
    m = resp.q.shape[1]
    cols = ["t"]
    for name in ("q", "dq", "ddq", "tau"):
        cols += [f"{name}{j + 1}" for j in range(m)]
    cols += ["tip_x", "tip_z"] + [f"defl{j + 1}" for j in range(m)]
    cols += ["rigid_tip_x", "rigid_tip_z"]
    parts = [resp.t, resp.q, resp.dq, resp.ddq, resp.tau, resp.tip, resp.deflection,
             resp.rigid_tip]
    qlink = getattr(resp, "qlink", None)
    if qlink is not None:                   # Spong's joints: link side and spring
        cols += [f"qlink{j + 1}" for j in range(m)] + [f"spring{j + 1}" for j in range(m)]
        parts += [qlink, np.asarray(resp.q) - np.asarray(qlink)]
    if goal is not None:
        cols.append("tip_error")
        parts.append(tip_error(resp, goal))
    return cols, np.column_stack(parts)


def tip_error(resp, goal) -> np.ndarray:
    """|X_tip(t) - X_goal|, shape (N,), m."""
    return np.linalg.norm(np.asarray(resp.tip, float) - np.asarray(goal, float), axis=-1)


def phases(t: np.ndarray, duration: float) -> np.ndarray:
    """"move" for t <= T, "hold" after (the hold of ``task.settle_time``), shape (N,)."""
    t = np.asarray(t, float)
    return np.where(t > duration * (1 + 1e-12) + 1e-12, "hold", "move")


def write_timeseries(path: Path, resp, goal, duration: float, hold: bool) -> None:
    """``timeseries.csv``: :func:`timeseries_table`; with a hold (``task.settle_time``
    > 0) also ``tip_error`` and, last, a text column ``phase`` (``move`` / ``hold``).

    Without a hold the file stays purely numeric (as before the hold existed); with
    one, :func:`flexarm.io.read_timeseries` skips the ``phase`` column (pandas reads
    it as text).
    """
    if not hold:
        io.write_csv(path, *timeseries_table(resp))
        return
    cols, data = timeseries_table(resp, goal)
    ph = phases(resp.t, duration)
    lines = [",".join(cols + ["phase"])]
    lines += [",".join(f"{v:.10g}" for v in row) + "," + p
              for row, p in zip(data, ph, strict=True)]
    io.atomic_write_text(path, "\n".join(lines) + "\n")


def _hold_figure(scenario, resp, duration, hold, stage: Path, fmt: str) -> None:
    """The tip error figure when the task has a hold (or the response goes past T)."""
    from flexarm.report import plots as p

    if hold is not None or float(resp.t[-1]) > duration * (1 + 1e-9):
        p.tip_error_figure(scenario, resp, duration, hold, stage / f"tip_error.{fmt}")


def write_simulation(stage: Path, scenario, resp, result: dict, fmt: str = "png",
                     plots: bool = True) -> None:
    """Files of ``flexarm simulate`` into an (already staged) directory.

    ``timeseries.csv`` covers [0, T + S] with the ``tip_error`` and ``phase``
    columns; with a hold, ``tip_error.<fmt>`` shows the tip error against time.
    """
    T = float(scenario.task.duration) if result.get("mode") == "prescribed" \
        else float(resp.t[-1])
    write_timeseries(stage / "timeseries.csv", resp, scenario.task.goal, T,
                     result.get("hold") is not None)
    write_shapes(stage / SHAPES_NAME, scenario, resp)
    io.write_json(stage / "result.json", result)
    io.atomic_write_text(stage / "config.toml", cfg.dump_toml(scenario))
    if plots:
        from flexarm.report import plots as p

        p.simulation_figures(scenario, resp, stage, fmt=fmt)
        _hold_figure(scenario, resp, T, result.get("hold"), stage, fmt)


def write_plan(stage: Path, result, fmt: str = "png", plots: bool = True) -> None:
    """Files of ``flexarm plan`` into an (already staged) directory.

    Parameters
    ----------
    stage : Path
    result : flexarm.planning.result.PlanResult
    """
    io.write_json(stage / "result.json", result.to_dict())
    io.atomic_write_text(stage / "config.toml", cfg.dump_toml(result.scenario))
    io.atomic_write_text(stage / "summary.txt", result.summary() + "\n")
    if result.response is not None:
        write_timeseries(stage / "timeseries.csv", result.response,
                         result.scenario.task.goal, float(result.duration),
                         result.hold is not None)
        write_shapes(stage / SHAPES_NAME, result.scenario, result.response)
    if plots:
        from flexarm.report import plots as p

        if result.response is not None:
            sc = scenario_at(result)
            p.simulation_figures(sc, result.response, stage, fmt=fmt)
            _hold_figure(sc, result.response, float(result.duration), result.hold, stage,
                         fmt)
        unit = result.unit or "-"
        p.convergence_figure([(result.history_nfev, result.history_best)], [result.optimizer],
                             stage / f"convergence.{fmt}",
                             ylabel=f"best feasible {result.objective} [{unit}]",
                             title=f"{result.optimizer}: {result.objective}, "
                                   f"{result.scenario.model.kind} model")


def scenario_at(result):
    """The plan's scenario with its optimal payload and duration (for figures)."""
    sc = result.scenario
    task = dataclasses.replace(sc.task, duration=float(result.duration))
    return dataclasses.replace(sc, arm=sc.arm.with_payload(float(result.payload)), task=task)
