"""``flexarm bound``: the rigid optimal-control bound (thin wrapper of :func:`flexarm.bound.bound`).

Registered on the main group by one line in :mod:`flexarm.cli`. CasADi is imported only
when the command runs.
"""

from __future__ import annotations

import dataclasses

import click
import numpy as np

from flexarm.cli_choices import RegistryChoice as _RegistryChoice
from flexarm.cli_choices import output_options, scenario_options
from flexarm.cli_common import _common_overrides, _echo, _load_scenario, _mass_max_option

__all__ = ["bound", "write_bound"]


def write_bound(stage, result, fmt: str = "png", plots: bool = True) -> None:
    """Files of ``flexarm bound`` into an (already staged) directory.

    ``result.json``, ``summary.txt``, ``config.toml``, ``timeseries.csv`` (the dense
    re-check grid, same columns as ``plan``), ``nodes.csv`` (the transcription's nodes:
    t, q1..qm, dq1..dqm, and a0_1..a0_m, a1_1..a1_m, the acceleration at the start and at
    the end of the interval that starts at the node; nan on the last row) and the figures
    ``joints``, ``torques``, ``tip_path``.
    """
    from flexarm import config as cfg
    from flexarm import io
    from flexarm.report.outputs import timeseries_table
    from flexarm.report.shapes import SHAPES_NAME, write_shapes

    io.write_json(stage / "result.json", result.to_dict())
    io.atomic_write_text(stage / "summary.txt", result.summary() + "\n")
    io.atomic_write_text(stage / "config.toml", cfg.dump_toml(result.scenario))
    cols, data = timeseries_table(result.response)
    io.write_csv(stage / "timeseries.csv", cols, data)
    write_shapes(stage / SHAPES_NAME, result.scenario, result.response)
    m = result.nodes_q.shape[1]
    pad = np.full((1, m), np.nan)
    a0 = np.vstack([result.controls_a0, pad])
    a1 = np.vstack([result.controls_a1, pad])
    io.write_csv(stage / "nodes.csv",
                 ["t"] + [f"{n}{j + 1}" for n in ("q", "dq", "a0_", "a1_") for j in range(m)],
                 np.column_stack([result.nodes_t, result.nodes_q, result.nodes_dq, a0, a1]))
    if plots:
        from flexarm.report import plots as p

        sc = result.scenario
        sc = dataclasses.replace(sc, arm=sc.arm.with_payload(float(result.payload)),
                                 task=dataclasses.replace(sc.task,
                                                          duration=float(result.duration)))
        p.simulation_figures(sc, result.response, stage, fmt=fmt, label="bound")


@click.command("bound")
@scenario_options
@click.option("--objective", type=_RegistryChoice("bound-objective"),
              required=True, help="Maximum tip mass, minimum time or minimum peak torque.")
@click.option("--model", type=click.Choice(["rigid"]), default="rigid", show_default=True,
              help="Dynamics model (the bound is rigid only).")
@click.option("--payload", type=float, default=None,
              help="Fixed tip mass, kg (min-time, min-effort).")
@click.option("--duration", type=float, default=None,
              help="Transfer time T, s (dlcc, min-effort).")
@click.option("--intervals", type=int, default=200, show_default=True,
              help="Uniform intervals N of the transcription.")
@click.option("--jerk", type=float, default=None, help="Jerk bound, rad/s^3 (default none).")
@click.option("--max-iter", type=int, default=3000, show_default=True,
              help="IPOPT iteration limit.")
@click.option("--mass-max", "mass_max", type=float, default=None, metavar="KG",
              help="dlcc: largest tip mass searched, kg (default 1000, as plan); an "
                   "optimum at it is reported unbounded.")
@click.option("--verbose", is_flag=True, help="Show IPOPT's output.")
@output_options
def bound(preset, config_file, sets, objective, model, payload, duration, intervals, jerk,
          max_iter, mass_max, verbose, fmt, no_plots, quiet, out) -> None:
    """Best rigid motion of any shape (optimal control, CasADi/IPOPT): the yardstick."""
    from flexarm import io
    from flexarm.bound import bound as run_bound
    from flexarm.report.html import after_run

    io.check_output_dir(out)  # before any computation
    extra = _mass_max_option(objective, mass_max)
    # the fixed quantities go into the scenario too, so that config.toml is the run's
    from flexarm.planning.problems import OBJECTIVES

    fixes = OBJECTIVES[objective].spec.fixes
    fixed_payload = payload if "payload" in fixes else None
    fixed_duration = duration if "duration" in fixes else None
    sc = _load_scenario(preset, config_file, sets,
                        _common_overrides(model, fixed_duration, fixed_payload, None))
    result = run_bound(sc, objective, duration=duration, payload=payload, intervals=intervals,
                       jerk=jerk, max_iter=max_iter, verbose=verbose, **extra)
    with io.output_dir(out) as stage:
        write_bound(stage, result, fmt=fmt, plots=not no_plots)
        after_run(stage)
    if not result.feasible:
        why = (f"IPOPT: {result.solver_status}" if not result.converged else
               f"dense re-check violation {result.max_violation:.3g} > tolerance")
        click.echo(f"flexarm: bound: no feasible motion ({why}); written to {out}", err=True)
    elif result.unbounded:
        click.echo(f"flexarm: bound: unbounded: {result.reason}; written to {out}", err=True)
    _echo(quiet, result.summary())
    _echo(quiet, f"-> {out}")
