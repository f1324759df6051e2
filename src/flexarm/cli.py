"""The ``flexarm`` command line: thin wrappers around the library.

User errors (bad values, unknown presets, unreadable files) print one line and
exit with code 2; no partial output directory is left behind.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import click
import numpy as np

from flexarm import config as cfg
from flexarm.arm import Scenario
from flexarm.errors import ConfigError, FlexarmError

EXIT_USAGE = 2


# ----------------------------------------------------------------------------- helpers
def _load_scenario(preset: str | None, config_file: str | None, sets: tuple[str, ...],
                   extra: list[tuple[str, Any]] | None = None) -> Scenario:
    if (preset is None) == (config_file is None):
        raise ConfigError("--preset/--config", None, "give exactly one of --preset NAME or "
                          "--config FILE")
    overrides = [cfg.parse_override(s) for s in sets] + list(extra or [])
    if preset is not None:
        return cfg.load_preset(preset, overrides)
    return cfg.load_config(config_file, overrides)


def _parse_floats(text: str | None, key: str) -> np.ndarray:
    if text is None or text.strip() == "":
        return np.zeros(0)
    try:
        return np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ConfigError(key, text, "must be comma-separated numbers, e.g. "
                          "0.25,0.75,0.25,0.75") from None


def _common_overrides(model: str | None, duration: float | None, payload: float | None,
                      elements: int | None) -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    if model is not None:
        out.append(("model.kind", model))
    if duration is not None:
        out.append(("task.duration", duration))
    if payload is not None:
        out.append(("payload.mass", payload))
    if elements is not None:
        out.append(("links.elements", elements))
    return out


def _echo(quiet: bool, text: str) -> None:
    if not quiet:
        click.echo(text)


# ----------------------------------------------------------------------------- commands
@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="flexarm")
def cli() -> None:
    """Optimal point-to-point motion planning for manipulators with flexible links."""


@cli.command()
def presets() -> None:
    """List the bundled presets."""
    for name, desc in cfg.list_presets().items():
        click.echo(f"{name:14s} {desc}")


_scenario_options = [
    click.option("--preset", help="Bundled preset name (see `flexarm presets`)."),
    click.option("--config", "config_file", type=click.Path(dir_okay=False),
                 help="TOML file describing arm, task and model."),
    click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
                 help="Override a config key, e.g. task.elbow=-1 or links.shear_modulus=1.6e10"
                      " (repeatable)."),
]


def scenario_options(func):
    for opt in reversed(_scenario_options):
        func = opt(func)
    return func


@cli.command()
@scenario_options
@click.option("--model", type=click.Choice(["rigid", "small", "large"]), default=None,
              help="Dynamics model (default: the config's model.kind).")
@click.option("--profile", type=click.Choice(["trapezoid", "spline", "quintic", "bspline"]),
              default="trapezoid", show_default=True, help="Joint profile family.")
@click.option("--params", default=None,
              help="Design vector, e.g. za1,zb1,za2,zb2 for the trapezoid (eq. 4.1), or the "
                   "normalized free control points c1_1..c1_K,c2_1..c2_K for bspline.")
@click.option("--control-points", "control_points", type=int, default=None,
              help="bspline: free control points K per joint (default 8).")
@click.option("--smooth-ends", is_flag=True, default=None,
              help="bspline: also zero end accelerations.")
@click.option("--duration", type=float, default=None, help="Transfer time T, s.")
@click.option("--payload", type=float, default=None, help="Tip mass m_tip, kg.")
@click.option("--elements", type=int, default=None, help="Finite elements per link.")
@click.option("--torques", "torques_file", type=click.Path(dir_okay=False), default=None,
              help="Open loop: CSV with columns t,tau1..taum replayed from the start pose.")
@click.option("--samples", type=int, default=None,
              help="Output samples over [0, T] (default: the config's model.grid).")
@click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
              show_default=True, help="Plot file format.")
@click.option("--no-plots", is_flag=True, help="Skip the figures.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success.")
@click.option("--out", required=True, type=click.Path(file_okay=False),
              help="Output directory.")
def simulate(preset, config_file, sets, model, profile, params, control_points, smooth_ends,
             duration, payload, elements, torques_file, samples, fmt, no_plots, quiet,
             out) -> None:
    """Simulate one motion: prescribed joint profile, or open loop under torques."""
    from flexarm import io
    from flexarm.models import get_model
    from flexarm.profiles import get_profile

    sc = _load_scenario(preset, config_file, sets,
                        _common_overrides(model, duration, payload, elements))
    m = sc.arm.n_links
    popts = _profile_options(profile, None, control_points, smooth_ends)
    prof = get_profile(profile, m, **popts)
    x = _parse_floats(params, "--params")
    if torques_file is None:
        if prof.n_params and x.size == 0:
            raise ConfigError("--params", params, f"needs {prof.n_params} values: "
                              + ",".join(prof.param_names))
        x = prof.validate(x)[0]
    n = samples or sc.model.grid
    if not 2 <= n <= 1_000_000:
        raise ConfigError("--samples", n, "must be in [2, 1000000]")
    from flexarm.planning.constraints import motion_margins, profile_trajectory
    from flexarm.planning.problems import joint_endpoints

    q0, q1 = joint_endpoints(sc)
    mdl = get_model(sc.model)
    started = time.perf_counter()
    if torques_file is not None:
        header, data = io.read_timeseries(torques_file)
        need = ["t"] + [f"tau{j + 1}" for j in range(m)]
        missing = [c for c in need if c not in header]
        if missing:
            raise ConfigError(str(torques_file), header, "needs columns " + ",".join(need))
        t = data[:, header.index("t")]
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ConfigError(str(torques_file), "t", "must start at 0 and increase strictly")
        tau = np.column_stack([data[:, header.index(f"tau{j + 1}")] for j in range(m)])
        resp = mdl.open_loop(sc.arm, t, tau, q0, np.zeros(m))
        mode = "open-loop"
    else:
        traj = profile_trajectory(prof, x, q0, q1, sc.task.duration, n)  # + blend samples
        resp = mdl.prescribed(sc.arm, traj)
        mode = "prescribed"
    wall = time.perf_counter() - started
    if torques_file is None:   # exact kinematic margins from the profile's pieces
        margins = {k.name: k.to_dict() for k in motion_margins(sc, prof, x, resp).record(0)}
    else:
        margins = _simple_margins(sc, resp, None)
    result = {
        "command": "simulate",
        "mode": mode,
        "model": sc.model.kind,
        "profile": profile if torques_file is None else None,
        "profile_options": popts if torques_file is None else None,
        "params": x.tolist() if torques_file is None else None,
        "param_names": prof.param_names if torques_file is None else None,
        "torques_file": str(torques_file) if torques_file else None,
        "q_start": q0.tolist(),
        "q_goal": q1.tolist(),
        "peak_torque": np.abs(resp.tau).max(axis=0).tolist(),
        "peak_velocity": np.abs(resp.dq).max(axis=0).tolist(),
        "peak_acceleration": np.abs(resp.ddq).max(axis=0).tolist(),
        "tip_error_final": float(np.linalg.norm(resp.tip[-1] - np.asarray(sc.task.goal))),
        "peak_deflection": np.abs(resp.deflection).max(axis=0).tolist(),
        "margins": margins,
        "wall_s": wall,
        "scenario": cfg.scenario_to_dict(sc),
        "info": resp.info,
    }
    from flexarm.report.outputs import write_simulation

    with io.output_dir(out) as stage:
        write_simulation(stage, sc, resp, result, fmt=fmt, plots=not no_plots)
    _echo(quiet, f"{mode} {sc.model.kind} simulation of {sc.arm.name}: "
          f"peak |tau| = {', '.join(f'{v:.4g}' for v in result['peak_torque'])} N m, "
          f"final tip error {result['tip_error_final'] * 1e3:.3g} mm -> {out}")


class _Progress:
    """A tqdm bar driven by the optimizer callback; silent when not on a terminal."""

    def __init__(self, total: int, desc: str, quiet: bool) -> None:
        from flexarm.report.progress import progress_bar

        self.bar = progress_bar(total, desc, "eval", enabled=not quiet)
        self.seen = 0

    def __call__(self, nfev: int, best: float) -> bool:
        if self.bar is not None:
            self.bar.update(max(0, nfev - self.seen))
            if np.isfinite(best):
                self.bar.set_postfix_str(f"best {best:.6g}", refresh=False)
        self.seen = nfev
        return False

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


_plan_options = [
    click.option("--objective", type=click.Choice(["dlcc", "min-time", "min-effort"]),
                 required=True, help="Maximum tip mass, minimum time or minimum peak torque."),
    click.option("--model", type=click.Choice(["rigid", "small", "large"]), default=None,
                 help="Dynamics model (default: the config's model.kind)."),
    click.option("--profile", type=click.Choice(["trapezoid", "spline", "bspline"]),
                 default="trapezoid", show_default=True, help="Joint profile family."),
    click.option("--spline-parameterization", "spline_param",
                 type=click.Choice(["blend", "via"]), default=None,
                 help="Meaning of (za, zb) for the spline profile (default blend)."),
    click.option("--control-points", "control_points", type=int, default=None,
                 help="bspline: free control points K per joint (default 8)."),
    click.option("--smooth-ends", is_flag=True, default=None,
                 help="bspline: also zero end accelerations."),
    click.option("--duration", type=float, default=None,
                 help="Transfer time T, s (dlcc, min-effort)."),
    click.option("--payload", type=float, default=None,
                 help="Fixed tip mass, kg (min-time, min-effort)."),
    click.option("--elements", type=int, default=None, help="Finite elements per link."),
    click.option("--budget", type=int, default=None,
                 help="Design vectors to evaluate (default depends on objective and model)."),
    click.option("--workers", type=int, default=1, show_default=True,
                 help="Processes evaluating each batch (same result for any number)."),
]


def plan_options(func):
    for opt in reversed(_plan_options):
        func = opt(func)
    return func


def _plan_scenario(preset, config_file, sets, objective, model, payload, duration, elements,
                   budget, workers) -> Scenario:
    """Check the planning options and load the scenario (payload fixed for min-time)."""
    _check_plan_args(objective, payload, duration, budget, workers)
    return _load_scenario(preset, config_file, sets,
                          _common_overrides(model, None, payload, elements))


def _check_plan_args(objective, payload, duration, budget, workers) -> None:
    if objective == "dlcc" and payload is not None:
        raise ConfigError("--payload", payload, "is not used by --objective dlcc, which finds "
                          "the largest tip mass; use --set payload.inertia=... for I_tip")
    if objective == "min-time" and duration is not None:
        raise ConfigError("--duration", duration, "is not used by --objective min-time, which "
                          "finds the shortest T")
    if budget is not None and budget < 1:
        raise ConfigError("--budget", budget, "must be a positive integer")
    if workers < 1:
        raise ConfigError("--workers", workers, "must be a positive integer")


def _profile_options(profile: str, spline_param: str | None, control_points: int | None = None,
                     smooth_ends: bool | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for flag, value, family, key in (
            ("--spline-parameterization", spline_param, "spline", "parameterization"),
            ("--control-points", control_points, "bspline", "control_points"),
            ("--smooth-ends", smooth_ends or None, "bspline", "smooth_ends")):
        if value is None:
            continue
        if profile != family:
            raise ConfigError(flag, value, f"only applies to --profile {family}")
        out[key] = value
    return out


@cli.command()
@scenario_options
@plan_options
@click.option("--optimizer", default="de", show_default=True,
              help="hs, ihs, ghs, de, slsqp or random.")
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed.")
@click.option("--opt", "opt_sets", multiple=True, metavar="KEY=VALUE",
              help="Optimizer setting, e.g. bw=0.01 or batch_size=10 (repeatable).")
@click.option("--resume", "resume_dir", type=click.Path(file_okay=False), default=None,
              help="Continue the interrupted run whose output directory is DIR.")
@click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
              show_default=True)
@click.option("--no-plots", is_flag=True, help="Skip the figures.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar, no summary.")
@click.option("--out", default=None, type=click.Path(file_okay=False),
              help="Output directory (default: the --resume directory).")
def plan(preset, config_file, sets, objective, model, profile, spline_param, control_points,
         smooth_ends, duration, payload, elements, budget, workers, optimizer, seed, opt_sets,
         resume_dir, fmt, no_plots, quiet, out) -> None:
    """Plan an optimal motion (DLCC, minimum time or minimum effort)."""
    from flexarm import io
    from flexarm.optim import get_optimizer
    from flexarm.planning.api import default_budget
    from flexarm.planning.api import plan as run_plan
    from flexarm.report.outputs import write_plan

    if out is None:
        if resume_dir is None:
            raise ConfigError("--out", None, "is required (or give --resume DIR)")
        out = resume_dir
    if resume_dir is not None and not (Path(resume_dir) / ".checkpoint").is_dir():
        raise ConfigError("--resume", resume_dir, "holds no checkpoint (.checkpoint/) of an "
                          "earlier plan")
    sc = _plan_scenario(preset, config_file, sets, objective, model, payload, duration, elements,
                        budget, workers)
    opt_settings = dict(cfg.parse_override(o) for o in opt_sets)
    get_optimizer(optimizer, **opt_settings)  # validates name and settings before running
    popts = _profile_options(profile, spline_param, control_points, smooth_ends)
    from flexarm.profiles import get_profile

    get_profile(profile, sc.arm.n_links, **popts)  # validates the profile options first
    total = budget or default_budget(objective, sc.model.kind)
    ckpt = Path(resume_dir if resume_dir is not None else out) / ".checkpoint"
    bar = _Progress(total, f"{optimizer} {objective} {sc.model.kind}", quiet)
    try:
        result = run_plan(sc, objective, profile, optimizer=optimizer, seed=seed, budget=budget,
                          payload=payload, workers=workers,
                          checkpoint_dir=ckpt, resume=resume_dir is not None, callback=bar,
                          duration=duration, optimizer_settings=opt_settings, **popts)
    finally:
        bar.close()
    with io.output_dir(out) as stage:
        write_plan(stage, result, fmt=fmt, plots=not no_plots)
    interrupted = result.info.get("optimizer_status") == "INTERRUPTED"
    if not quiet:
        click.echo(result.summary())
        click.echo(f"-> {out}")
    if interrupted:
        click.echo(f"flexarm: interrupted; best so far written to {out}; continue with "
                   f"--resume {out}", err=True)
        raise click.exceptions.Exit(130)


@cli.command()
@scenario_options
@plan_options
@click.option("--optimizers", default="hs,ihs,ghs,de,slsqp,random", show_default=True,
              help="Comma-separated optimizer names.")
@click.option("--seeds", type=int, default=10, show_default=True,
              help="Runs per optimizer (seeds 0..N-1).")
@click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
              show_default=True)
@click.option("--quiet", "-q", is_flag=True)
@click.option("--out", required=True, type=click.Path(file_okay=False))
def compare(preset, config_file, sets, objective, model, profile, spline_param, control_points,
            smooth_ends, duration, payload, elements, budget, workers, optimizers, seeds, fmt,
            quiet, out) -> None:
    """Run several optimizers over several seeds on one planning problem."""
    from flexarm.report.compare import run_compare

    if seeds < 1:
        raise ConfigError("--seeds", seeds, "must be a positive integer")
    names = [n.strip() for n in optimizers.split(",") if n.strip()]
    if not names:
        raise ConfigError("--optimizers", optimizers, "needs at least one optimizer name")
    from flexarm.optim import get_optimizer

    for name in names:
        get_optimizer(name)
    sc = _plan_scenario(preset, config_file, sets, objective, model, payload, duration, elements,
                        budget, workers)
    table = run_compare(sc, objective, profile, names, list(range(seeds)), budget=budget,
                        payload=payload, duration=duration,
                        workers=workers, out=Path(out), fmt=fmt, quiet=quiet,
                        profile_options=_profile_options(profile, spline_param,
                                                         control_points, smooth_ends))
    if not quiet:
        click.echo(table)
        click.echo(f"-> {out}")


@cli.command()
@click.option("--budget", "level", type=click.Choice(["quick", "full"]), default="quick",
              show_default=True, help="quick: reduced budgets (minutes); full: the budgets "
                                      "that reach the optima.")
@click.option("--workers", type=int, default=1, show_default=True)
@click.option("--optimizer", default="hs", show_default=True,
              help="Optimizer of every case (the paper uses Harmony Search).")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Override a key of the paper-table3 preset (repeatable).")
@click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
              show_default=True)
@click.option("--quiet", "-q", is_flag=True, help="No progress, no per-case lines.")
@click.option("--out", required=True, type=click.Path(file_okay=False))
def reproduce(level, workers, optimizer, seed, sets, fmt, quiet, out) -> None:
    """Reproduce the paper's Tables 4 and 5 and the Table-2 validation case."""
    from flexarm.optim import get_optimizer
    from flexarm.report.reproduce import reproduce as run

    if workers < 1:
        raise ConfigError("--workers", workers, "must be a positive integer")
    get_optimizer(optimizer)
    overrides = [cfg.parse_override(s) for s in sets]
    cfg.load_preset("paper-table3", overrides)  # validate before the long run
    res = run(Path(out), level=level, workers=workers, optimizer=optimizer, seed=seed,
              overrides=overrides, fmt=fmt, echo=None if quiet else click.echo,
              progress=not quiet)
    if not quiet:
        click.echo(f"total wall time {res['wall_s']:.1f} s -> {out}")


def _simple_margins(sc: Scenario, resp, x: np.ndarray | None) -> dict[str, Any]:
    """Every constraint margin of a simulated motion, as in ``flexarm plan``."""
    from flexarm.planning.constraints import response_margins

    return {m.name: m.to_dict() for m in response_margins(sc, resp, x)}


# ----------------------------------------------------------------------------- entry point
def main(argv: list[str] | None = None) -> int:
    """Console entry point; returns the exit code."""
    try:
        cli.main(args=argv, prog_name="flexarm", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.exceptions.Abort:
        click.echo("flexarm: aborted", err=True)
        return 130
    except click.ClickException as exc:
        click.echo(f"flexarm: error: {exc.format_message()}", err=True)
        return EXIT_USAGE
    except FlexarmError as exc:
        click.echo(f"flexarm: error: {exc}", err=True)
        return EXIT_USAGE
    except KeyboardInterrupt:
        click.echo("flexarm: interrupted", err=True)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

__all__ = ["cli", "main"]
