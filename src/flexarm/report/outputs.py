"""Write the files of a plan: result.json, timeseries.csv, config.toml and figures."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from flexarm import config as cfg
from flexarm import io

__all__ = ["scenario_at", "timeseries_table", "write_plan", "write_simulation"]


def timeseries_table(resp) -> tuple[list[str], np.ndarray]:
    """Columns and data of ``timeseries.csv`` for a model Response.

    Columns: ``t, q1..qm, dq1..dqm, ddq1..ddqm, tau1..taum, tip_x, tip_z,
    defl1..deflm, rigid_tip_x, rigid_tip_z`` (SI units, rad).
    """
    m = resp.q.shape[1]
    cols = ["t"]
    for name in ("q", "dq", "ddq", "tau"):
        cols += [f"{name}{j + 1}" for j in range(m)]
    cols += ["tip_x", "tip_z"] + [f"defl{j + 1}" for j in range(m)]
    cols += ["rigid_tip_x", "rigid_tip_z"]
    data = np.column_stack([resp.t, resp.q, resp.dq, resp.ddq, resp.tau, resp.tip,
                            resp.deflection, resp.rigid_tip])
    return cols, data


def write_simulation(stage: Path, scenario, resp, result: dict, fmt: str = "png",
                     plots: bool = True) -> None:
    """Files of ``flexarm simulate`` into an (already staged) directory."""
    cols, data = timeseries_table(resp)
    io.write_csv(stage / "timeseries.csv", cols, data)
    io.write_json(stage / "result.json", result)
    io.atomic_write_text(stage / "config.toml", cfg.dump_toml(scenario))
    if plots:
        from flexarm.report import plots as p

        p.simulation_figures(scenario, resp, stage, fmt=fmt)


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
        cols, data = timeseries_table(result.response)
        io.write_csv(stage / "timeseries.csv", cols, data)
    if plots:
        from flexarm.report import plots as p

        if result.response is not None:
            sc = scenario_at(result)
            p.simulation_figures(sc, result.response, stage, fmt=fmt)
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
