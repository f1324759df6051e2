"""The ``flexarm`` command line: thin wrappers around the library.

User errors (bad values, unknown presets, unreadable files) print one line and
exit with code 2; no partial output directory is left behind.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click
import numpy as np

from flexarm import config as cfg
from flexarm.arm import Scenario
from flexarm.cli_choices import RegistryChoice as _RegistryChoice
from flexarm.cli_choices import (
    executor_options,
    output_options,
    robust_options,
    scenario_options,
    shaper_options,
)
from flexarm.cli_choices import registry_names as _registry_names
from flexarm.cli_common import (
    _check_out,
    _common_overrides,
    _echo,
    _load_scenario,
    _mass_max_option,
    _parse_floats,
    _positive_number,
)
from flexarm.errors import ConfigError, FlexarmError

EXIT_USAGE = 2


# ----------------------------------------------------------------------------- helpers
def _cap_workers(workers: int | str, useful: int | None = None) -> int | str:
    """Workers capped at the CPU count (and the batch size when known), with a note on
    stderr (also under --quiet: the run uses fewer processes than asked)."""
    import os

    if isinstance(workers, str):  # a Dask cluster: its size is the cluster's business
        return workers
    if isinstance(workers, bool) or workers < 1:
        raise ConfigError("--workers", workers, "must be a positive integer")
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        cpus = os.cpu_count() or 1
    cap = min(cpus, useful) if useful else cpus
    if workers > cap:
        why = f"{cpus} CPUs" if cap == cpus else f"a batch of {cap} designs"
        click.echo(f"flexarm: note: --workers {workers} capped at {cap} ({why})", err=True)
        return cap
    return workers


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


@cli.command()
@scenario_options
@click.option("--model", type=_RegistryChoice("model"), default=None,
              help="Dynamics model (default: the config's model.kind).")
@click.option("--profile", type=_RegistryChoice("profile"),
              default="trapezoid", show_default=True, help="Joint profile family.")
@click.option("--spline-parameterization", "spline_param",
              type=click.Choice(["blend", "via"]), default=None,
              help="Meaning of (za, zb) for the spline profile (default blend).")
@click.option("--control-points", "control_points", type=int, default=None,
              help="bspline: free control points K per joint (default 8).")
@click.option("--smooth-ends", is_flag=True, default=None,
              help="bspline: also zero end accelerations.")
@click.option("--params", default=None,
              help="Design vector, e.g. za1,zb1,za2,zb2 for the trapezoid (eq. 4.1); for the "
                   "bspline the K offsets of joint 1 (rad, from the quintic), then joint 2's.")
@click.option("--duration", type=float, default=None, help="Transfer time T, s.")
@click.option("--payload", type=float, default=None, help="Tip mass m_tip, kg.")
@click.option("--elements", type=int, default=None, help="Finite elements per link.")
@click.option("--torques", "torques_file", type=click.Path(dir_okay=False), default=None,
              help="Open loop: CSV with columns t,tau1..taum replayed from the start pose.")
@click.option("--samples", type=int, default=None,
              help="Output samples over [0, T] (default: the config's model.grid).")
@click.option("--motion", "motion_file", type=click.Path(dir_okay=False), default=None,
              help="A sampled joint motion: CSV with t,q1..qm (quintic spline) or also "
                   "dq1..dqm,ddq1..ddqm (quintic Hermite), e.g. a bound's motion.csv; "
                   "T is its last time.")
@shaper_options
@output_options
def simulate(preset, config_file, sets, model, profile, spline_param, control_points,
             smooth_ends, params, duration, payload, elements, torques_file, samples,
             motion_file, fmt, no_plots, quiet, out, shaper) -> None:
    """Simulate one motion: prescribed joint profile, or open loop under torques."""
    from flexarm import io
    from flexarm.report.html import after_run
    from flexarm.report.outputs import write_simulation
    from flexarm.simulation import MAX_SAMPLES, read_torques
    from flexarm.simulation import simulate as run_simulation

    _check_out(out)
    if torques_file is not None and params is not None:
        raise ConfigError("--params", params, "cannot be combined with --torques: an open-loop "
                          "run replays the torques and uses no profile")
    if torques_file is not None and samples is not None:
        raise ConfigError("--samples", samples, "cannot be combined with --torques: the "
                          "output samples are the times of the torque file")
    popts = {**_profile_options(profile, spline_param, control_points, smooth_ends), **shaper}
    if torques_file is not None and popts:
        raise ConfigError("--torques", torques_file, "cannot be combined with profile options ("
                          + ", ".join(popts) + "): an open-loop run uses no profile")
    if samples is not None and not 2 <= samples <= MAX_SAMPLES:
        raise ConfigError("--samples", samples, f"must be an integer in [2, {MAX_SAMPLES}]")
    if motion_file is not None and (torques_file is not None or params is not None
                                    or duration is not None or popts):
        raise ConfigError("--motion", motion_file, "cannot be combined with --torques, "
                          "--params, --duration or profile options: the file is the motion")
    sc = _load_scenario(preset, config_file, sets,
                        _common_overrides(model, duration, payload, elements))
    if motion_file is not None:
        import dataclasses

        from flexarm.profiles.table import read_motion

        motion = read_motion(motion_file, sc.arm.n_links)
        sc = dataclasses.replace(sc, task=dataclasses.replace(sc.task,
                                                              duration=motion.duration))
        res = run_simulation(sc, "table", samples=samples, t=motion.t, q=motion.q,
                             dq=motion.dq, ddq=motion.ddq, source=motion.source)
    elif torques_file is not None:
        table = read_torques(torques_file, sc.arm.n_links)
        res = run_simulation(sc, torques=table)
    else:
        x = _parse_floats(params, "--params")
        try:
            res = run_simulation(sc, profile, x if x.size else None, samples=samples, **popts)
        except ConfigError as exc:
            if exc.key == "params":
                raise ConfigError("--params", params, exc.allowed) from None
            raise
    with io.output_dir(out) as stage:
        write_simulation(stage, sc, res.response, res.to_dict(), fmt=fmt, plots=not no_plots)
        after_run(stage)
    _echo(quiet, f"{res.summary()} -> {out}")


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
    click.option("--objective", type=_RegistryChoice("objective"),
                 required=True, help="Maximum tip mass, minimum time or minimum peak torque."),
    click.option("--model", type=_RegistryChoice("model"), default=None,
                 help="Dynamics model (default: the config's model.kind)."),
    click.option("--profile", type=_RegistryChoice("plan-profile"), default="trapezoid",
                 show_default=True, help="Joint profile family."),
    click.option("--spline-parameterization", "spline_param",
                 type=click.Choice(["blend", "via"]), default=None,
                 help="Meaning of (za, zb) for the spline profile (default blend)."),
    click.option("--control-points", "control_points", type=int, default=None,
                 help="bspline: free control points K per joint (default 8)."),
    click.option("--smooth-ends", is_flag=True, default=None,
                 help="bspline: also zero end accelerations."),
    click.option("--duration", type=float, default=None,
                 help="Transfer time T, s, of the objectives that fix it (dlcc, min-effort, "
                      "min-residual)."),
    click.option("--payload", type=float, default=None,
                 help="Fixed tip mass, kg, of the objectives that fix it (min-time, "
                      "min-effort, min-residual, min-settled-time)."),
    click.option("--elements", type=int, default=None, help="Finite elements per link."),
    click.option("--budget", type=int, default=None,
                 help="Design vectors to evaluate (default depends on objective and model)."),
]


def plan_options(func):
    func = executor_options(func)
    for opt in reversed(_plan_options):
        func = opt(func)
    return func


def _plan_scenario(preset, config_file, sets, objective, model, payload, duration, elements,
                   budget) -> Scenario:
    """Check the planning options and load the scenario (payload fixed for min-time)."""
    _check_plan_args(objective, payload, duration, budget)
    return _load_scenario(preset, config_file, sets,
                          _common_overrides(model, None, payload, elements))


def _check_plan_args(objective, payload, duration, budget) -> None:
    from flexarm.planning.problems import OBJECTIVES

    fixes = OBJECTIVES[objective].spec.fixes
    if "payload" not in fixes and payload is not None:
        raise ConfigError("--payload", payload, f"is not used by --objective {objective}, "
                          "which finds the largest tip mass; use --set payload.inertia=... "
                          "for I_tip")
    if "duration" not in fixes and duration is not None:
        raise ConfigError("--duration", duration, f"is not used by --objective {objective}, "
                          "which finds the shortest T")
    if duration is not None:
        _positive_number("--duration", duration, "s")
    if budget is not None and budget < 1:
        raise ConfigError("--budget", budget, "must be a positive integer")


def _parse_opt(text: str) -> tuple[str, Any]:
    """One ``--opt KEY=VALUE``; errors name ``--opt``."""
    try:
        return cfg.parse_override(text)
    except ConfigError:
        raise ConfigError("--opt", text, "must look like KEY=VALUE, e.g. bw=0.01") from None


def _make_optimizer(name: str, settings: dict[str, Any]):
    """The optimizer with the ``--opt`` settings; a bad setting names ``--opt``."""
    from flexarm.optim import get_optimizer

    try:
        return get_optimizer(name, **settings)
    except ConfigError as exc:
        if not settings:
            raise
        key = exc.key.split(".")[-1]
        if key in settings:
            raise ConfigError(f"--opt {key}", settings[key], exc.allowed) from None
        given = ",".join(f"{k}={v!r}" for k, v in settings.items())
        raise ConfigError("--opt", given, f"{exc.key}: {exc.allowed}") from None
    except TypeError as exc:  # an unknown keyword of the settings dataclass
        raise ConfigError("--opt", ",".join(settings), f"not a setting of {name}: {exc}") \
            from None


def _useful_workers(opt, profile: str, scenario: Scenario) -> int | None:
    """Largest number of designs the optimizer evaluates at once, when it is known."""
    settings = getattr(opt, "settings", None)
    if hasattr(settings, "batch_size"):
        return int(settings.batch_size)
    if hasattr(settings, "popsize"):
        from flexarm.profiles import get_profile

        return int(settings.popsize) * max(1, get_profile(profile, scenario.arm.n_links).n_params)
    return None


def _profile_options(profile: str, spline_param: str | None, control_points: int | None = None,
                     smooth_ends: bool | None = None) -> dict[str, Any]:
    """Options of the profile family, each refused with a family it does not belong to."""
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
@click.option("--optimizer", type=_RegistryChoice("optimizer"), default="de", show_default=True,
              help="Optimizer (registry of flexarm.optim).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Random seed.")
@click.option("--mass-max", "mass_max", type=float, default=None, metavar="KG",
              help="dlcc: largest tip mass searched, kg (default: the planner's cap).")
@click.option("--opt", "opt_sets", multiple=True, metavar="KEY=VALUE",
              help="Optimizer setting, e.g. bw=0.01 or batch_size=10 (repeatable).")
@click.option("--resume", "resume_dir", type=click.Path(file_okay=False), default=None,
              help="Continue the interrupted run whose output directory is DIR.")
@click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
              show_default=True)
@click.option("--no-plots", is_flag=True, help="Skip the figures.")
@click.option("--fidelity", type=click.Choice(["auto", "multi", "full"]), default="auto",
              show_default=True,
              help="Flexible dlcc/min-time: multi = screen on a coarse model, polish and "
                   "verify on the full one (auto); full = optimize on the full model.")
@click.option("--starts", default="auto", show_default=True, metavar="auto|none|KIND,...",
              help="bspline: warm starts evaluated first: quintic, bound (the fit of the rigid "
                   "bound's motion), continuation (the optimum at the largest nested K' < K, "
                   "refined), rigid (flexible models: the rigid optimum at this K), "
                   "trapezoid. auto: quintic,bound,continuation on the rigid model, "
                   "quintic,bound,rigid on a flexible one.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar, no summary.")
@click.option("--out", default=None, type=click.Path(file_okay=False),
              help="Output directory (default: the --resume directory).")
@shaper_options
@robust_options
def plan(preset, config_file, sets, objective, model, profile, spline_param, control_points,
         smooth_ends, duration, payload,
         elements, budget, workers, optimizer, seed, mass_max, opt_sets, resume_dir,
         fmt, no_plots, fidelity, starts, quiet, out, shaper, robust) -> None:
    """Plan an optimal motion (DLCC, minimum time, minimum effort, minimum residual
    vibration or minimum settled time)."""
    from flexarm import io
    from flexarm.planning.api import plan as run_plan
    from flexarm.planning.api import planned_evaluations
    from flexarm.planning.problems import OBJECTIVES
    from flexarm.planning.settings import ProblemSettings, RunSettings, SearchSettings
    from flexarm.report.html import after_run
    from flexarm.report.outputs import write_plan

    if out is None:
        if resume_dir is None:
            raise ConfigError("--out", None, "is required (or give --resume DIR)")
        out = resume_dir
    from flexarm.optim import CheckpointError
    from flexarm.optim.checkpoint import CHECKPOINT_NAME

    if resume_dir is not None:
        io.check_output_dir(resume_dir, "--resume")  # e.g. a name longer than NAME_MAX
    if resume_dir is not None and not (Path(resume_dir) / ".checkpoint" / CHECKPOINT_NAME
                                       ).is_file():
        raise ConfigError("--resume", resume_dir, "holds no checkpoint (.checkpoint/"
                          f"{CHECKPOINT_NAME}) of an earlier plan")
    _check_out(out)
    extra = _mass_max_option(objective, mass_max)
    sc = _plan_scenario(preset, config_file, sets, objective, model, payload, duration, elements,
                        budget)
    opt_settings = dict(_parse_opt(o) for o in opt_sets)
    opt = _make_optimizer(optimizer, opt_settings)  # validates settings before running
    popts = {**_profile_options(profile, spline_param, control_points, smooth_ends), **shaper}
    from flexarm.planning.robust import ModelSet

    robust_set = ModelSet.from_options(*robust, seed)
    workers = _cap_workers(workers, _useful_workers(opt, profile, sc))
    if fidelity == "multi" and (sc.model.kind == "rigid"
                                or not OBJECTIVES[objective].spec.multifidelity):
        names = [n for n, c in OBJECTIVES.items() if c.spec.multifidelity]
        raise ConfigError("--fidelity", fidelity,
                          f"multi applies to {' and '.join(names)} on a flexible model")
    total = planned_evaluations(sc, objective, budget, fidelity, profile)
    ckpt = Path(resume_dir if resume_dir is not None else out) / ".checkpoint"
    bar = _Progress(total, f"{optimizer} {objective} {sc.model.kind}", quiet)
    created = not Path(out).exists()
    guard = _InterruptGuard()
    try:
        with guard:
            try:
                result = run_plan(
                    sc, objective, profile,
                    problem=ProblemSettings(duration=duration, payload=payload, options=extra,
                                            robust=robust_set),
                    search=SearchSettings(optimizer=optimizer, seed=seed, budget=budget,
                                          optimizer_settings=opt_settings, fidelity=fidelity,
                                          starts=starts),
                    run=RunSettings(workers=workers, checkpoint_dir=ckpt,
                                    resume=resume_dir is not None, callback=bar,
                                    after_optimize=guard.defer),
                    profile_options=popts)
            finally:
                bar.close()
            with io.output_dir(out) as stage:
                write_plan(stage, result, fmt=fmt, plots=not no_plots)
                after_run(stage)
    except CheckpointError as exc:
        raise FlexarmError(f"--resume {resume_dir}: {exc.reason}") from None
    except BaseException:
        if created:  # nothing complete was written: leave no directory behind
            import shutil

            shutil.rmtree(out, ignore_errors=True)
        raise
    interrupted = guard.pending or result.info.get("optimizer_status") == "INTERRUPTED"
    if not quiet:
        click.echo(result.summary())
        if "robust" in result.info:
            from flexarm.planning.robust import summary_line

            click.echo(summary_line(result.info["robust"]))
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
@shaper_options
def compare(preset, config_file, sets, objective, model, profile, spline_param, control_points,
            smooth_ends, duration,
            payload, elements, budget, workers, optimizers, seeds, fmt, quiet,
            out, shaper) -> None:
    """Run several optimizers over several seeds on one planning problem."""
    from flexarm.report.compare import run_compare

    if seeds < 1:
        raise ConfigError("--seeds", seeds, "must be a positive integer")
    names = [n.strip() for n in optimizers.split(",") if n.strip()]
    if not names:
        raise ConfigError("--optimizers", optimizers, "needs at least one optimizer name")
    known = _registry_names("optimizer")
    for name in names:
        if name not in known:
            raise ConfigError("--optimizers", name, "unknown optimizer; available: "
                              + ", ".join(known))
    _check_out(out)
    sc = _plan_scenario(preset, config_file, sets, objective, model, payload, duration, elements,
                        budget)
    workers = _cap_workers(workers)
    table = run_compare(sc, objective, profile, names, list(range(seeds)), budget=budget,
                        payload=payload, duration=duration,
                        workers=workers, out=Path(out), fmt=fmt, quiet=quiet,
                        profile_options={**_profile_options(profile, spline_param,
                                                            control_points, smooth_ends),
                                         **shaper})
    if not quiet:
        click.echo(table)
        click.echo(f"-> {out}")


@cli.command()
@click.option("--budget", "level", type=click.Choice(["quick", "full"]), default="quick",
              show_default=True, help="quick: reduced budgets (minutes); full: the budgets "
                                      "that reach the optima.")
@executor_options
@click.option("--optimizer", type=_RegistryChoice("optimizer"), default="de", show_default=True,
              help="Optimizer of every case ('hs': the paper's Harmony Search, HMS 10, "
                   "HMCR 0.75, PAR 0.25).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Override a key of the paper-table3 preset (repeatable).")
@click.option("--format", "fmt", type=click.Choice(["png", "svg"]), default="png",
              show_default=True)
@click.option("--quiet", "-q", is_flag=True, help="No progress, no per-case lines.")
@click.option("--out", required=True, type=click.Path(file_okay=False))
def reproduce(level, workers, optimizer, seed, sets, fmt, quiet, out) -> None:
    """Reproduce the paper's Tables 4 and 5 and the Table-2 validation case."""
    from flexarm.report.reproduce import reproduce as run

    _check_out(out)
    workers = _cap_workers(workers)
    overrides = [cfg.parse_override(s) for s in sets]
    cfg.load_preset("paper-table3", overrides)  # validate before the long run
    res = run(Path(out), level=level, workers=workers, optimizer=optimizer, seed=seed,
              overrides=overrides, fmt=fmt, echo=None if quiet else click.echo,
              progress=not quiet)
    if not quiet:
        click.echo(f"total wall time {res['wall_s']:.1f} s -> {out}")


class _InterruptGuard:
    """Ctrl-C policy of ``plan``: interrupt the optimizer, then finish the output.

    While the optimizer runs, SIGINT raises KeyboardInterrupt as usual (the
    optimizer stops and returns its best point).  After :meth:`defer` (called
    when the optimizer has returned) the first SIGINT only sets
    :attr:`pending` and the best point is re-simulated and written completely
    (the command then exits 130); a second SIGINT abandons the output.
    Outside the main thread it does nothing.
    """

    def __init__(self) -> None:
        self.pending = False
        self._deferring = False
        self._old: Any = None

    def _handler(self, signum, frame) -> None:
        if not self._deferring or self.pending:
            raise KeyboardInterrupt
        self.pending = True
        click.echo("flexarm: interrupt received; writing the best point so far "
                   "(Ctrl-C again to abandon)", err=True)

    def defer(self) -> None:
        self._deferring = True

    def __enter__(self) -> _InterruptGuard:
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        import signal

        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
            self._old = None


from flexarm.cli_bound import bound as _bound; cli.add_command(_bound)  # noqa: E402,E702,I001
from flexarm.cli_export import export as _export; cli.add_command(_export)  # noqa: E402,E702,I001
from flexarm.cli_study import register as _register_study  # noqa: E402, I001
_register_study(cli)
from flexarm.cli_robustness import robustness as _rb; cli.add_command(_rb)  # noqa: E402,E702,I001
# last: --no-report on every command of cli_report.REPORT_COMMANDS registered above
from flexarm.cli_report import register as _register_report; _register_report(cli)  # noqa: E402,E702,I001
# ----------------------------------------------------------------------------- entry point
def main(argv: list[str] | None = None) -> int:
    """Console entry point; returns the exit code.

    0 on success, 2 for a user error (one line on stderr), 130 after Ctrl-C.
    """
    try:
        rc = cli.main(args=argv, prog_name="flexarm", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.exceptions.Abort as exc:
        if exc.__cause__ is None or isinstance(exc.__cause__, KeyboardInterrupt):
            click.echo("flexarm: interrupted", err=True)
            return 130
        click.echo(f"flexarm: error: unexpected end of input ({exc.__cause__!r})", err=True)
        return EXIT_USAGE
    except click.ClickException as exc:
        click.echo(f"flexarm: error: {exc.format_message()}", err=True)
        return EXIT_USAGE
    except FlexarmError as exc:
        click.echo(f"flexarm: error: {exc}", err=True)
        return EXIT_USAGE
    except KeyboardInterrupt:
        click.echo("flexarm: interrupted", err=True)
        return 130
    return rc if isinstance(rc, int) else 0


def run() -> None:
    """Process entry point (console script and ``python -m flexarm``): exit with the code
    of :func:`main`.

    Once the command has returned, its output is complete (or absent); a Ctrl-C that
    lands during interpreter shutdown would otherwise kill the process by the signal
    (exit -2 instead of the command's code), so SIGINT is ignored from then on.
    """
    import signal

    code = main()
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except KeyboardInterrupt:  # landed between the return and the line above: output is done
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    bound = sys.modules.get("flexarm.bound.transcription")
    if bound is not None and bound.abandoned_solves():
        # an interrupted IPOPT solve still runs in its thread: finalizing under it aborts
        # the process, and joining it waits for the solver's construction
        import os

        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()

__all__ = ["cli", "main", "run"]
