"""``flexarm report DIR``, ``flexarm animate DIR --out FILE`` and the ``--no-report`` option.

Registered on the main group by one line in :mod:`flexarm.cli` (after every other command,
so that :func:`register` can give each command that writes a run directory its
``--no-report`` flag).
"""

from __future__ import annotations

import functools

import click

__all__ = ["REPORT_COMMANDS", "animate", "register", "report"]

#: Commands that write a run directory and, after it, ``report.html``.
REPORT_COMMANDS = ("simulate", "plan", "bound", "compare", "reproduce", "sweep", "pareto",
                   "robustness")


@click.command("report")
@click.argument("run_dir", metavar="DIR", type=click.Path(file_okay=False))
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success.")
def report(run_dir: str, quiet: bool) -> None:
    """(Re)write DIR/report.html from the files of a run directory."""
    from flexarm.report.html import write_report

    path = write_report(run_dir)
    if not quiet:
        click.echo(f"-> {path} ({path.stat().st_size / 1e6:.2f} MB)")


@click.command("animate")
@click.argument("run_dir", metavar="DIR", type=click.Path(file_okay=False))
@click.option("--out", required=True, metavar="FILE.mp4|FILE.gif",
              help="Video file; the suffix picks the format.")
@click.option("--magnify", type=float, default=1.0, show_default=True, metavar="K",
              help="Deflection magnification (0: rigid links, 1: the true shape).")
@click.option("--fps", type=int, default=25, show_default=True, metavar="N",
              help="Frames per second (the video runs in real time).")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing on success.")
def animate(run_dir: str, out: str, magnify: float, fps: int, quiet: bool) -> None:
    """Render the arm's motion of a simulate, plan or bound directory as a video."""
    from flexarm.report.animate import animate as run_animate
    from flexarm.report.animate import check_video_args
    from flexarm.report.html import run_kind

    check_video_args(out, magnify, fps)
    run_kind(run_dir)
    info = run_animate(run_dir, out, magnify=magnify, fps=fps)
    if not quiet:
        click.echo(f"{info['frames']} frames at {fps} fps -> {out}")


def _without_report(callback):
    @functools.wraps(callback)
    def inner(*args, no_report: bool = False, **kwargs):
        from flexarm.report.html import disabled

        with disabled(no_report):
            return callback(*args, **kwargs)

    return inner


def register(group: click.Group) -> None:
    """Add ``report`` and ``animate``, and ``--no-report`` to the :data:`REPORT_COMMANDS`."""
    for name in REPORT_COMMANDS:
        cmd = group.commands.get(name)
        if cmd is None or any(p.name == "no_report" for p in cmd.params):
            continue
        cmd.params.append(click.Option(["--no-report", "no_report"], is_flag=True,
                                       help="Do not write report.html."))
        cmd.callback = _without_report(cmd.callback)
    group.add_command(report)
    group.add_command(animate)
