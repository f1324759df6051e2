"""``flexarm export``: a run's motion at a controller's rate (thin wrapper of
:mod:`flexarm.export`). Registered on the main group by one line in :mod:`flexarm.cli`."""

from __future__ import annotations

import click

__all__ = ["export"]


@click.command("export")
@click.argument("run_dir", metavar="RUN_DIR")
@click.option("--rate", type=float, required=True, metavar="HZ",
              help="Controller rate, samples per second.")
@click.option("--format", "fmt", type=click.Choice(["csv", "json", "yaml"]), default="csv",
              show_default=True,
              help="csv table, or ROS trajectory_msgs/JointTrajectory as json or yaml.")
@click.option("--out", default=None, type=click.Path(dir_okay=False),
              help="File to write (default: standard output).")
def export(run_dir, rate, fmt, out) -> None:
    """Positions, velocities, accelerations and feed-forward torques of RUN_DIR's motion
    (the --out directory of plan, simulate or bound) at RATE Hz."""
    from flexarm.errors import ConfigError
    from flexarm.export import check_rate, export_run, render

    check_rate(rate)
    if out is not None:
        from pathlib import Path

        if Path(out).is_dir():
            raise ConfigError("--out", out, "is a directory; give a file name")
        if not Path(out).parent.is_dir() and str(Path(out).parent):
            raise ConfigError("--out", out, "is in a folder that does not exist")
    traj = export_run(run_dir, rate)
    text = render(traj, fmt)
    if out is None:
        click.echo(text, nl=False)
    else:
        from flexarm import io

        io.atomic_write_text(out, text)
