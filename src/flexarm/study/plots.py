"""Figures of sweeps and Pareto fronts (matplotlib, Agg backend, imported lazily)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["pareto_figure", "sweep_figures"]

_COLORS = {"rigid": "tab:blue", "small": "tab:orange", "large": "tab:green"}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _numeric(values: Sequence) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def _value(row: dict) -> float:
    v = row.get("value")
    return float(v) if v is not None and v != "" and row.get("status") == "ok" else math.nan


def sweep_figures(out: Path, spec, rows: Sequence[dict], fmt: str = "png") -> list[Path]:
    """Value against the first varied key, one line per value of the other keys; with
    exactly two varied keys of two or more values each, also a heat map.

    Parameters
    ----------
    out : Path
        Sweep directory; figures are written as ``sweep_value.<fmt>`` and
        ``sweep_heatmap.<fmt>``.
    spec : SweepSpec
    rows : sequence of dict, length spec.n_points
        Rows in sweep order (last key fastest).

    Returns
    -------
    list of Path
    """
    plt = _plt()
    varies = spec.varies
    unit = next((r.get("unit") for r in rows if r.get("unit")), "")
    ylabel = f"{spec.objective or 'value'} [{unit}]" if unit else (spec.objective or "value")
    first = varies[0]
    xs = list(first.values)
    xnum = _numeric(xs)
    xpos = np.asarray(xs, float) if xnum else np.arange(len(xs), dtype=float)
    rest = varies[1:]
    n_rest = int(np.prod([len(v.values) for v in rest])) if rest else 1
    vals = np.array([_value(r) for r in rows]).reshape(len(xs), n_rest)
    feas = np.array([str(r.get("feasible")).lower() == "true" or r.get("feasible") is True
                     for r in rows]).reshape(len(xs), n_rest)
    import itertools

    combos = list(itertools.product(*(v.values for v in rest))) if rest else [()]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for j, combo in enumerate(combos[:12]):
        label = ", ".join(f"{v.label}={c}" for v, c in zip(rest, combo, strict=True))
        color = _COLORS.get(str(combo[0])) if combo else None
        line, = ax.plot(xpos, vals[:, j], "-", label=label or None, color=color)
        ax.plot(xpos[feas[:, j]], vals[feas[:, j], j], "o", color=line.get_color())
        ax.plot(xpos[~feas[:, j]], vals[~feas[:, j], j], "o", mfc="none",
                color=line.get_color())
    if not xnum:
        ax.set_xticks(xpos, [str(v) for v in xs])
    ax.set_xlabel(first.label)
    ax.set_ylabel(ylabel)
    ax.set_title(f"sweep: {spec.mode}" + (f" {spec.objective}" if spec.objective else "")
                 + " (hollow: infeasible)")
    if rest:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths = [out / f"sweep_value.{fmt}"]
    fig.tight_layout()
    fig.savefig(paths[0], dpi=120)
    plt.close(fig)
    if len(varies) == 2 and all(len(v.values) >= 2 for v in varies):
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
        im = ax.imshow(vals.T, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(xs)), [f"{v:.4g}" if xnum else str(v) for v in xs])
        ys = list(varies[1].values)
        ax.set_yticks(range(len(ys)), [f"{v:.4g}" if _numeric([v]) else str(v) for v in ys])
        ax.set_xlabel(first.label)
        ax.set_ylabel(varies[1].label)
        fig.colorbar(im, ax=ax, label=ylabel)
        ax.set_title("blank: failed point")
        paths.append(out / f"sweep_heatmap.{fmt}")
        fig.tight_layout()
        fig.savefig(paths[1], dpi=120)
        plt.close(fig)
    return paths


def pareto_figure(path: Path, rows: Sequence[dict]) -> Path:
    """Payload against minimum time, one curve (the front) per model; dominated points
    as crosses.

    Parameters
    ----------
    path : Path
    rows : sequence of dict
        Rows of pareto.csv (``model``, ``payload``, ``min_time``, ``on_front``).
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for model in dict.fromkeys(r["model"] for r in rows):
        mine = [r for r in rows if r["model"] == model and math.isfinite(r["min_time"])]
        front = sorted((r for r in mine if r["on_front"]), key=lambda r: r["min_time"])
        color = _COLORS.get(model)
        ax.plot([r["min_time"] for r in front], [r["payload"] for r in front], "o-",
                color=color, label=f"{model} front")
        dom = [r for r in mine if not r["on_front"]]
        if dom:
            ax.plot([r["min_time"] for r in dom], [r["payload"] for r in dom], "x",
                    color=color, label=f"{model} dominated")
    settled = any(r.get("time_kind") == "settled" for r in rows)
    ax.set_xlabel("minimum settled time T* + settling time [s]" if settled
                  else "minimum transfer time T* [s]")
    ax.set_ylabel("payload m_tip [kg]")
    ax.set_title("payload-time Pareto front")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
