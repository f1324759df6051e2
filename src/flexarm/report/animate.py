"""``flexarm animate``: the report's animation of the deforming arm as a video for slides.

Frames are drawn with matplotlib (Agg) from the run directory's ``shapes.npz``
(:mod:`flexarm.report.shapes`) in real time at ``fps`` frames per second, and written as
GIF (Pillow, a dependency of matplotlib) or MP4 (imageio with imageio-ffmpeg: the
``video`` extra). The
file is written atomically: a failure leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

import numpy as np

from flexarm.errors import ConfigError, FlexarmError
from flexarm.report.html_pages import MAGNIFICATIONS

__all__ = ["FORMATS", "MAGNIFICATIONS", "MAX_VIDEO_FRAMES", "animate", "check_video_args"]

#: Video formats by file suffix.
FORMATS = (".gif", ".mp4")
#: Largest number of frames of a video (fps x duration).
MAX_VIDEO_FRAMES = 5000
_MAX_MAGNIFY = 1e6


class MissingExtra(FlexarmError):
    """A video writer of the ``video`` extra is not installed."""


def check_video_args(out: str, magnify: float, fps: int) -> Path:
    """Check ``--out``, ``--magnify`` and ``--fps`` before any work; the output path."""
    from flexarm import io

    path = Path(out)
    if path.suffix.lower() not in FORMATS:
        raise ConfigError("--out", out, "must end in .mp4 or .gif")
    if not (np.isfinite(magnify) and 0 <= magnify <= _MAX_MAGNIFY):
        raise ConfigError("--magnify", magnify, f"must be a number in [0, {_MAX_MAGNIFY:g}] "
                          "(0: rigid links, 1: the true deflection)")
    if isinstance(fps, bool) or not 1 <= fps <= 120:
        raise ConfigError("--fps", fps, "must be an integer in [1, 120]")
    if path.is_dir():
        raise ConfigError("--out", out, "is a directory; give a file name ending in .mp4 "
                          "or .gif")
    io.check_output_dir(path.parent if str(path.parent) else Path("."), "--out", staged=False)
    return path


def _motion(run_dir: Path):
    """Shapes, goal, tolerance and the frame torques of a run directory."""
    from flexarm.report import html_pages as pages
    from flexarm.report.html import run_kind

    if run_kind(run_dir) != "motion":
        raise ConfigError("DIR", str(run_dir), "is a study directory; animate one of its runs "
                          "(a directory of simulate, plan or bound)")
    ts = pages._timeseries(run_dir)
    sc = pages._scenario(run_dir)
    return pages.arm_data(run_dir, ts, sc, float(sc.task.duration)), ts, sc


def _writer_check(suffix: str) -> None:
    try:
        if suffix == ".gif":
            import PIL.Image  # noqa: F401
        else:
            import imageio.v2  # noqa: F401
            import imageio_ffmpeg  # noqa: F401
    except ImportError:
        need = "Pillow" if suffix == ".gif" else "imageio and imageio-ffmpeg"
        raise MissingExtra(f"{suffix[1:]} output needs {need}: pip install 'flexarm[video]'") \
            from None


def animate(run_dir: str | Path, out: str | Path, magnify: float = 1.0, fps: int = 25,
            size: tuple[int, int] = (800, 600)) -> dict:
    """Render the run's motion into ``out`` (.gif or .mp4) in real time.

    Parameters
    ----------
    run_dir : path
        A run directory of ``simulate``, ``plan`` or ``bound``.
    out : path
        Video file, ``.gif`` or ``.mp4``.
    magnify : float
        Deflection magnification K (:func:`flexarm.report.shapes.node_positions`).
    fps : int
        Frames per second; the video lasts as long as the motion (at most
        :data:`MAX_VIDEO_FRAMES` frames).
    size : (int, int)
        Width and height in pixels (even, for MP4).

    Returns
    -------
    dict
        ``{"frames": n, "fps": fps, "duration_s": ..., "path": str}``.
    """
    from flexarm.report.shapes import Shapes, node_positions

    out = check_video_args(str(out), float(magnify), int(fps))
    run_dir = Path(run_dir)
    arm, ts, sc = _motion(run_dir)
    _writer_check(out.suffix.lower())
    t_all = np.asarray(ts["t"])
    n = int(min(MAX_VIDEO_FRAMES, np.floor((t_all[-1] - t_all[0]) * fps) + 1))
    times = t_all[0] + np.arange(n) / fps
    ft = np.asarray(arm["t"])
    pick = np.clip(np.searchsorted(ft, times, side="right") - 1, 0, len(ft) - 1)
    s = Shapes(t=ft[pick], q=np.asarray(arm["q"])[pick],
               qf=np.asarray(arm["qf"]).reshape(len(ft), -1)[pick],
               lengths=np.asarray(arm["lengths"]), elements=np.asarray(arm["elements"]),
               complete=bool(arm["complete"]))
    pts = node_positions(s, float(magnify))
    rigid = node_positions(s, 0.0)
    frames = _render(pts, rigid, s, arm, pick, float(magnify), size)
    _write(out, frames, fps)
    return {"frames": len(frames), "fps": int(fps), "duration_s": len(frames) / fps,
            "path": str(out)}


def _render(pts, rigid, s, arm, pick, magnify, size) -> list[np.ndarray]:
    from flexarm.report.plots import _plt

    plt = _plt()
    w, h = size
    fig = plt.figure(figsize=(w / 100, h / 100), dpi=100)
    ax = fig.add_axes([0.08, 0.08, 0.9, 0.84])
    path = np.asarray(arm["path"])
    goal, eps = np.asarray(arm["goal"]), float(arm["tolerance"])
    allp = np.concatenate([rigid.reshape(-1, 2), path, [goal + eps, goal - eps, [0, 0]]])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    c, span = 0.5 * (lo + hi), 0.575 * float(np.max(hi - lo)) + 1e-9
    ax.set_xlim(c[0] - span * w / h, c[0] + span * w / h)
    ax.set_ylim(c[1] - span, c[1] + span)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.grid(alpha=0.3)
    ax.plot(path[:, 0], path[:, 1], color="0.7", lw=1, label="tip path")
    ax.add_patch(plt.Circle(goal, eps, fill=False, ls="--", color="tab:green",
                            label=f"ε = {eps:g} m"))
    ax.plot(*arm["start"], "o", color="0.4", ms=4)
    ghost, = ax.plot([], [], "--", color="#9ab", lw=1, label="rigid")
    line, = ax.plot([], [], "-o", color="#23395d", lw=3, ms=3,
                    label=f"deformed ×{magnify:g}")
    text = ax.text(0.02, 0.98, "", transform=ax.transAxes, va="top", family="monospace",
                   fontsize=8)
    ax.legend(loc="lower right", fontsize=8)
    tau, err, tmax = np.asarray(arm["tau"]), np.asarray(arm["tip_error"]), arm["tau_max"]
    frames = []
    try:
        for k in range(len(s.t)):
            line.set_data(pts[k, :, 0], pts[k, :, 1])
            ghost.set_data(rigid[k, :, 0], rigid[k, :, 1])
            i = pick[k]
            torques = "  ".join(f"τ{j + 1} {tau[i, j]:7.2f} N·m" for j in range(tau.shape[1]))
            text.set_text(f"t = {s.t[k]:.3f} s   {torques}   (τmax {_lim(tmax)})\n"
                          f"tip error {1e3 * err[i]:.2f} mm (ε {1e3 * eps:.1f} mm)")
            fig.canvas.draw()
            frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    finally:
        plt.close(fig)
    return frames


def _lim(tmax) -> str:
    v = np.atleast_1d(np.asarray(tmax, float))
    return f"{v[0]:g}" if np.all(v == v[0]) else ", ".join(f"{x:g}" for x in v)


def _write(out: Path, frames: list[np.ndarray], fps: int) -> None:
    """Write the video to a temp file beside ``out`` and rename it over ``out``."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=out.suffix, dir=out.parent)
    os.close(fd)
    try:
        if out.suffix.lower() == ".gif":
            from PIL import Image

            imgs = [Image.fromarray(f).quantize(colors=64) for f in frames]
            imgs[0].save(tmp, format="GIF", save_all=True, append_images=imgs[1:],
                         duration=max(20, round(1000 / fps)), loop=0, optimize=True)
        else:
            import imageio.v2 as iio

            with iio.get_writer(tmp, format="FFMPEG", fps=fps, codec="libx264",
                                pixelformat="yuv420p", macro_block_size=8) as wr:
                for f in frames:
                    wr.append_data(f)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
