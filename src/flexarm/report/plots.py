"""Figures of simulations and plans (matplotlib, Agg backend, imported lazily).

One figure per topic, quantities and units on the axes, limits drawn as dashed
lines. Nothing below the report layer imports matplotlib.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = [
    "convergence_figure",
    "deflection_figure",
    "joint_figure",
    "simulation_figures",
    "tip_error_figure",
    "tip_path_figure",
    "torque_figure",
]

_COLORS = {"rigid": "tab:blue", "small": "tab:orange", "large": "tab:green"}


def _color(label: str) -> str | None:
    """Colour of a curve: by the model name that starts its label."""
    return _COLORS.get(label.split()[0]) if label else None


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    _plt().close(fig)
    return path


def joint_figure(scenario, responses: Sequence, labels: Sequence[str], path: Path) -> Path:
    """Joint angles, velocities and accelerations with the limits k_v, k_a."""
    plt = _plt()
    m = responses[0].q.shape[1]
    fig, axes = plt.subplots(3, m, figsize=(4.2 * m, 7.5), sharex=True, squeeze=False)
    lim = scenario.arm.limits
    rows = [("q", "angle θ{j} [rad]", None), ("dq", "velocity θ̇{j} [rad/s]", lim.velocity),
            ("ddq", "acceleration θ̈{j} [rad/s²]", lim.acceleration)]
    for r, (attr, ylabel, limit) in enumerate(rows):
        for j in range(m):
            ax = axes[r, j]
            for resp, lab in zip(responses, labels, strict=True):
                ax.plot(resp.t, getattr(resp, attr)[:, j], label=lab,
                        color=_color(lab))
            if limit is not None:
                for sign in (1, -1):
                    ax.axhline(sign * limit[j], color="k", ls="--", lw=0.8,
                               label="limit" if sign == 1 else None)
            ax.set_ylabel(ylabel.format(j=j + 1))
            ax.grid(alpha=0.3)
            if r == 2:
                ax.set_xlabel("time t [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{scenario.arm.name}: joint motion")
    return _save(fig, path)


def torque_figure(scenario, responses: Sequence, labels: Sequence[str], path: Path) -> Path:
    """Joint torques with the limit tau_max."""
    plt = _plt()
    m = responses[0].tau.shape[1]
    fig, axes = plt.subplots(1, m, figsize=(4.8 * m, 3.6), squeeze=False)
    lim = scenario.arm.limits.torque
    for j in range(m):
        ax = axes[0, j]
        for resp, lab in zip(responses, labels, strict=True):
            ax.plot(resp.t, resp.tau[:, j], label=lab, color=_color(lab))
        for sign in (1, -1):
            ax.axhline(sign * lim[j], color="k", ls="--", lw=0.8,
                       label="±τ_max" if sign == 1 else None)
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(f"torque τ{j + 1} [N·m]")
        ax.grid(alpha=0.3)
        ax.set_title(f"joint {j + 1}")
    axes[0, 0].legend(fontsize=8)
    return _save(fig, path)


def tip_path_figure(scenario, responses: Sequence, labels: Sequence[str], path: Path,
                    show_arm: bool = True) -> Path:
    """End-effector path with start, goal and the epsilon circle; right: zoom on the goal."""
    from matplotlib.lines import Line2D

    from flexarm import kinematics

    plt = _plt()
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(10.5, 4.8),
                                   gridspec_kw={"width_ratios": [1.35, 1]})
    task = scenario.task
    if show_arm:
        for k in (0, -1):
            pts = kinematics.joint_positions(scenario.arm.lengths, responses[0].q[k])
            ax.plot(pts[:, 0], pts[:, 1], "-o", color="0.65", lw=2, ms=4,
                    label="rigid arm at start / end" if k == 0 else None)
    for resp, lab in zip(responses, labels, strict=True):
        for a in (ax, zoom):
            a.plot(resp.tip[:, 0], resp.tip[:, 1], color=_color(lab),
                   label=f"tip path, {lab}" if a is ax else None)
        zoom.plot(*resp.tip[-1], "o", ms=5, color=_color(lab))
    lines = [f"{lab}: {1e3 * float(np.linalg.norm(r.tip[-1] - np.asarray(task.goal))):.2f} mm"
             for r, lab in zip(responses, labels, strict=True)]
    zoom.text(0.03, 0.97, "tip error at T\n" + "\n".join(lines), transform=zoom.transAxes,
              va="top", ha="left", fontsize=8,
              bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.7"})
    for a in (ax, zoom):
        a.plot(*task.start, "ks", label="start" if a is ax else None)
        a.plot(*task.goal, "k*", ms=11, label="goal" if a is ax else None)
        a.add_patch(plt.Circle(task.goal, task.tolerance, fill=False, ls="--", color="k"))
        a.set_aspect("equal", adjustable="datalim" if a is ax else "box")
        a.set_xlabel("x [m]")
        a.set_ylabel("z [m]")
        a.grid(alpha=0.3)
    handles, names = ax.get_legend_handles_labels()
    handles.append(Line2D([], [], ls="--", color="k"))
    names.append(f"ε = {task.tolerance * 100:g} cm around the goal")
    ax.legend(handles, names, fontsize=8, loc="best")
    ax.set_title("end-effector path")
    r = 3 * task.tolerance
    zoom.set_xlim(task.goal[0] - r, task.goal[0] + r)
    zoom.set_ylim(task.goal[1] - r, task.goal[1] + r)
    zoom.set_title("near the goal (dots: tip at t = T)")
    return _save(fig, path)


def tip_error_figure(scenario, resp, duration: float, hold: dict | None, path: Path,
                     label: str | None = None) -> Path:
    """Tip error |X_tip(t) - X_goal| over [0, T + S] with the epsilon band, T and t_s.

    Parameters
    ----------
    scenario : Scenario
    resp : Response
        Over [0, T + S].
    duration : float
        T, s.
    hold : dict or None
        :meth:`flexarm.planning.settle.HoldMetrics.to_dict` (settling time, band).
    path : Path
    """
    plt = _plt()
    task = scenario.task
    lab = label or scenario.model.kind
    err = np.linalg.norm(np.asarray(resp.tip, float) - np.asarray(task.goal, float), axis=-1)
    fig, ax = plt.subplots(figsize=(7.5, 4))
    ax.plot(resp.t, 1e3 * err, color=_color(lab), label=f"tip error, {lab}")
    ax.axhline(1e3 * task.tolerance, color="k", ls="--", lw=0.8,
               label=f"ε = {1e3 * task.tolerance:g} mm")
    if hold is not None and abs(hold["settle_band"] - task.tolerance) > 1e-15:
        ax.axhline(1e3 * hold["settle_band"], color="0.4", ls=":", lw=0.8,
                   label=f"settling band {1e3 * hold['settle_band']:g} mm")
    ax.axvline(duration, color="tab:red", lw=0.9, label=f"T = {duration:.4g} s")
    title = "tip error"
    if hold is not None:
        ts = hold["settling_time"]
        if ts is not None:
            ax.axvline(duration + ts, color="tab:purple", ls="-.", lw=0.9,
                       label=f"settled at T + {ts:.3g} s")
            title += f": residual {1e3 * hold['residual_amplitude']:.3g} mm, settled"
        else:
            title += (f": residual {1e3 * hold['residual_amplitude']:.3g} mm, NOT settled "
                      f"within {hold['settle_window']:g} s")
        if not hold.get("hold_simulated", True):
            title += " (rigid: trivially)"
    after = err[np.asarray(resp.t) >= duration * (1 - 1e-12)]
    top = max(3 * task.tolerance, 1.5 * float(after.max()) if after.size else 0.0)
    ax.set_ylim(0, 1e3 * top)      # the band and the hold, not the far start, set the scale
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("|X_tip − X_goal| [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return _save(fig, path)


def deflection_figure(scenario, responses: Sequence, labels: Sequence[str],
                      path: Path) -> Path:
    """Transverse tip deflection of each link in its own frame."""
    plt = _plt()
    m = responses[0].deflection.shape[1]
    fig, axes = plt.subplots(1, m, figsize=(4.8 * m, 3.4), squeeze=False)
    for j in range(m):
        ax = axes[0, j]
        for resp, lab in zip(responses, labels, strict=True):
            ax.plot(resp.t, 1e3 * resp.deflection[:, j], label=lab, color=_color(lab))
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(f"link {j + 1} tip deflection w{j + 1}(l{j + 1}) [mm]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    return _save(fig, path)


def convergence_figure(histories: Sequence[tuple[np.ndarray, np.ndarray]],
                       labels: Sequence[str], path: Path, ylabel: str,
                       title: str = "convergence") -> Path:
    """Best feasible value against the number of evaluations."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for (nfev, best), lab in zip(histories, labels, strict=True):
        best = np.asarray(best, dtype=float)
        ok = np.isfinite(best)
        ax.step(np.asarray(nfev)[ok], best[ok], where="post", label=lab)
    ax.set_xscale("log")
    ax.set_xlabel("design vectors evaluated (log scale)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.set_title(title)
    ax.legend(fontsize=8)
    return _save(fig, path)


def simulation_figures(scenario, resp, outdir: Path, fmt: str = "png",
                       label: str | None = None) -> list[Path]:
    """The standard figures of one response, written into ``outdir``."""
    outdir = Path(outdir)
    lab = label or scenario.model.kind
    files = [
        joint_figure(scenario, [resp], [lab], outdir / f"joints.{fmt}"),
        torque_figure(scenario, [resp], [lab], outdir / f"torques.{fmt}"),
        tip_path_figure(scenario, [resp], [lab], outdir / f"tip_path.{fmt}"),
    ]
    if np.any(resp.deflection):
        files.append(deflection_figure(scenario, [resp], [lab], outdir / f"deflection.{fmt}"))
    return files
