"""The ``flexarm sweep`` and ``flexarm pareto`` commands (thin: parse, call, print).

Registered on the main group by :mod:`flexarm.cli`.  User mistakes raise
:class:`~flexarm.errors.ConfigError` before anything runs (exit 2).
"""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from flexarm.cli_choices import RegistryChoice, executor_options, robust_options, scenario_options
from flexarm.errors import ConfigError

__all__ = ["pareto", "register", "sweep"]


def _source(preset: str | None, config_file: str | None) -> str:
    if (preset is None) == (config_file is None):
        raise ConfigError("--preset/--config", None, "give exactly one of --preset NAME or "
                          "--config FILE")
    if preset is not None:
        from flexarm import config as cfg

        if preset not in cfg.PRESETS:
            raise ConfigError("--preset", preset, "unknown preset; available: "
                              + ", ".join(cfg.PRESETS))
        return f"preset:{preset}"
    if not Path(config_file).is_file():
        raise ConfigError("--config", config_file, "is not a readable file")
    return f"config:{Path(config_file).resolve()}"


@click.command()
@scenario_options
@click.option("--vary", "varies", multiple=True, metavar="KEY=V1,V2,...|KEY=LO:HI:N",
              help="Varied key (any --set key, or duration, payload); repeatable: the "
                   "points are the Cartesian product.")
@click.option("--plan", "plan_flag", is_flag=True, help="Plan an optimal motion at each point.")
@click.option("--simulate", "simulate_flag", is_flag=True,
              help="Simulate the motion of --params at each point.")
@click.option("--objective", type=RegistryChoice("objective"), default=None,
              help="Objective of --plan.")
@click.option("--model", type=click.Choice(["rigid", "small", "large"]), default=None,
              help="Dynamics model (default: the config's model.kind).")
@click.option("--profile", type=RegistryChoice("profile"),
              default="trapezoid", show_default=True)
@click.option("--params", default=None, help="Design vector of --simulate, e.g. "
                                             "0.25,0.75,0.25,0.75.")
@click.option("--optimizer", default="de", show_default=True, help="Optimizer of --plan.")
@click.option("--budget", type=int, default=None, help="Budget of each --plan point.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of every point.")
@executor_options
@click.option("--resume", "resume_dir", type=click.Path(file_okay=False), default=None,
              help="Continue the sweep in DIR, skipping its finished points.")
@click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
              show_default=True)
@click.option("--no-plots", is_flag=True, help="Skip the figures.")
@click.option("--quiet", "-q", is_flag=True, help="No progress, no summary.")
@click.option("--out", default=None, type=click.Path(file_okay=False),
              help="Output directory (default: the --resume directory).")
@robust_options
def sweep(preset, config_file, sets, varies, plan_flag, simulate_flag, objective, model,
          profile, params, optimizer, budget, seed, workers, resume_dir, fmt,
          no_plots, quiet, out, robust) -> None:
    """Run a plan or a simulation at every point of a grid of config values."""
    from flexarm import config as cfg
    from flexarm import io
    from flexarm.study.sweep import SweepSpec, parse_vary, run_sweep

    if out is None:
        if resume_dir is None:
            raise ConfigError("--out", None, "is required (or give --resume DIR)")
        out = resume_dir
    elif resume_dir is not None and Path(out).resolve() != Path(resume_dir).resolve():
        raise ConfigError("--out", out, f"differs from --resume {resume_dir}; give one of them")
    # the sweep's folder is not staged (its points are): NAME_MAX is its only limit
    io.check_output_dir(out, "--resume" if resume_dir is not None else "--out", staged=False)
    if plan_flag and simulate_flag:
        raise ConfigError("--plan/--simulate", "--plan --simulate", "give one of them, not "
                          "both")
    if not (plan_flag or simulate_flag):
        raise ConfigError("--plan/--simulate", None, "give one of --plan or --simulate")
    mode = "plan" if plan_flag else "simulate"
    if not varies:
        raise ConfigError("--vary", None, "give at least one --vary KEY=V1,V2,... or "
                          "KEY=LO:HI:N")
    source = _source(preset, config_file)
    base = [cfg.parse_override(s) for s in sets]
    if model is not None:
        base.append(("model.kind", model))
    x: tuple = ()
    if params:
        try:
            x = tuple(float(v) for v in params.split(","))
        except ValueError:
            raise ConfigError("--params", params, "must be comma-separated numbers") from None
    if mode == "simulate":
        for name, val in (("--optimizer", optimizer if optimizer != "de" else None),
                          ("--budget", budget)):
            if val is not None:
                raise ConfigError(name, val, "only with --plan")
    else:
        from flexarm.optim import get_optimizer

        get_optimizer(optimizer)
    spec = SweepSpec(source=source, sets=tuple(base), varies=tuple(parse_vary(v) for v in
                                                                    varies),
                     mode=mode, objective=objective, profile=profile, params=x,
                     optimizer=optimizer, budget=budget, seed=seed, robust=robust[0],
                     robust_samples=int(robust[1] or 0))
    if spec.robust:     # unknown or non-numeric keys: refused before any point runs
        from flexarm.perturb import check_keys

        check_keys(cfg.load_preset(preset, base) if preset is not None
                   else cfg.load_config(config_file, base), spec.model_set().keys)
    bar = None
    if not quiet:
        from flexarm.report.progress import progress_bar

        bar = progress_bar(spec.n_points, "sweep", "point", enabled=True)

    def progress(done, total, row) -> None:
        if bar is not None:
            bar.update(1)
        if row.get("status") != "ok" and not quiet:
            click.echo(f"point {row['index']} failed: {row['error']}", err=True)

    try:
        rows = run_sweep(spec, out, workers=workers,
                         resume=resume_dir is not None, plots=not no_plots, fmt=fmt,
                         progress=progress)
    finally:
        if bar is not None:
            bar.close()
    if not quiet:
        failed = sum(r["status"] != "ok" for r in rows)
        feas = sum(bool(r["feasible"]) for r in rows if r["status"] == "ok")
        click.echo(f"sweep of {len(rows)} points: {len(rows) - failed} ok "
                   f"({feas} feasible), {failed} failed -> {out}")


@click.command()
@scenario_options
@click.option("--model", "models", default=None, metavar="KIND[,KIND...]",
              help="Models, e.g. rigid or rigid,small,large (default: the config's).")
@click.option("--profile", type=RegistryChoice("plan-profile"), default="trapezoid",
              show_default=True)
@click.option("--payloads", required=True, metavar="LO:HI:N",
              help="Tip masses, kg: N values from LO to HI, or a list V1,V2,...")
@click.option("--tighten", is_flag=True,
              help="Also run DLCC at each minimum time (raises each payload to the "
                   "largest the arm carries in that time).")
@click.option("--optimizer", default="de", show_default=True)
@click.option("--budget", type=int, default=None, help="Budget of each plan.")
@click.option("--seed", type=int, default=0, show_default=True)
@executor_options
@click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
              show_default=True)
@click.option("--no-plots", is_flag=True)
@click.option("--quiet", "-q", is_flag=True)
@click.option("--out", required=True, type=click.Path(file_okay=False))
def pareto(preset, config_file, sets, models, profile, payloads, tighten, optimizer, budget,
           seed, workers, fmt, no_plots, quiet, out) -> None:
    """Payload-time Pareto front: minimum time for each payload, per model."""
    from flexarm import config as cfg
    from flexarm import io
    from flexarm.optim import get_optimizer
    from flexarm.study.pareto import run_pareto
    from flexarm.study.sweep import parse_vary

    io.check_output_dir(out)  # before any computation
    source = _source(preset, config_file)
    base = [cfg.parse_override(s) for s in sets]
    sc = (cfg.load_preset(source[7:], base) if source.startswith("preset:")
          else cfg.load_config(source[7:], base))
    kinds = [sc.model.kind] if models is None else [m.strip() for m in models.split(",")]
    for k in kinds:
        if k not in ("rigid", "small", "large"):
            raise ConfigError("--model", models, "must be a comma list of rigid, small, large")
    if len(set(kinds)) != len(kinds):
        raise ConfigError("--model", models, "lists a model twice")
    try:
        masses = parse_vary(f"payload={payloads}").values
    except ConfigError as exc:
        raise ConfigError("--payloads", payloads, exc.allowed.replace("KEY=", "")) from None
    if not all(isinstance(m, int | float) and not isinstance(m, bool) and m >= 0
               for m in masses):
        raise ConfigError("--payloads", payloads, "must be non-negative numbers (kg)")
    if budget is not None and budget < 1:
        raise ConfigError("--budget", budget, "must be a positive integer")
    get_optimizer(optimizer)
    res = run_pareto(sc, kinds, profile, np.asarray(masses, float), tighten=tighten,
                     optimizer=optimizer, budget=budget, seed=seed, workers=workers,
                     out=Path(out), plots=not no_plots, fmt=fmt)
    if not quiet:
        for model in kinds:
            front = [r for r in res if r["model"] == model and r["on_front"]]
            click.echo(f"{model}: {len(front)} non-dominated of "
                       f"{sum(r['model'] == model for r in res)} points")
        click.echo(f"-> {out}")


def register(group: click.Group) -> None:
    """Add ``sweep`` and ``pareto`` to the main command group."""
    group.add_command(sweep)
    group.add_command(pareto)
