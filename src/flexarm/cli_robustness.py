"""The ``flexarm robustness`` command: sensitivity curves of a plan's motion.

Registered on the main group by :mod:`flexarm.cli` (one line). Bad input raises
:class:`~flexarm.errors.ConfigError` before anything runs (exit 2).
"""

from __future__ import annotations

from pathlib import Path

import click

from flexarm.cli_choices import executor_options, output_options

__all__ = ["robustness"]


@click.command()
@click.argument("run_dir", type=click.Path(file_okay=False))
@click.option("--vary", "varies", multiple=True, required=True, metavar="KEY=LO:HI:N",
              help="Relative error of a numeric config key (links.stiffness ties E and G; "
                   "payload.mass...): N factors from LO to HI; repeatable, one key at a time.")
@executor_options
@output_options
def robustness(run_dir, varies, workers, fmt, no_plots, quiet, out) -> None:
    """Re-simulate the motion of RUN_DIR (a plan or simulate output) over model errors."""
    from flexarm import io
    from flexarm.perturb import FactorRange
    from flexarm.report.html import after_run
    from flexarm.study.robustness import COLUMNS, load_motion, sensitivity

    io.check_output_dir(out)
    ranges = [FactorRange.parse(v, "--vary", with_count=True) for v in varies]
    motion = load_motion(run_dir)
    res = sensitivity(motion, ranges, workers)
    with io.output_dir(out) as stage:
        io.write_rows(stage / "robustness.csv", res.rows, COLUMNS, cell=_cell)
        io.write_json(stage / "robustness.json", res.to_dict())
        if not no_plots:
            from flexarm.study.robustness_plots import sensitivity_figure

            sensitivity_figure(Path(stage) / f"robustness.{fmt}", [res])
        after_run(stage)
    if not quiet:
        click.echo(f"{res.summary()}\n-> {out}")


def _cell(value) -> str:
    """One CSV cell: floats to 10 digits, text quoted when it holds a comma or a quote."""
    if isinstance(value, float):
        return f"{value:.10g}"
    text = str(value)
    if any(c in text for c in ',"\n'):
        text = '"' + text.replace('"', '""') + '"'
    return text
