"""The sensitivity figure of ``flexarm robustness`` (matplotlib, Agg, imported lazily)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["sensitivity_figure"]

#: (column, axis label, scale, limit key of SensitivityResult.limits, limit label)
PANELS = (("residual_amplitude", "residual amplitude, mm", 1e3, "settle_band", "settle band"),
          ("settling_time", "settling time after T, s", 1.0, "settle_time", "hold window"),
          ("peak_torque", "peak |tau| / tau_max", 1.0, "torque", "tau_max"),
          ("worst_margin", "worst margin", 1.0, "margin", "limit"))


def sensitivity_figure(path: Path, results, labels=None) -> Path:
    """Four panels against the factor: residual amplitude, settling time, peak torque and
    worst margin, one line per (result, key), with the limits drawn as dashed lines.

    Parameters
    ----------
    path : Path
    results : sequence of SensitivityResult
        One per motion (the comparison study draws several in one figure).
    labels : sequence of str, optional
        One per result (default: none, the keys only).
    """
    from flexarm.study.plots import _plt

    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    labels = [""] * len(results) if labels is None else list(labels)
    for res, label in zip(results, labels, strict=True):
        for rg in res.ranges:
            c = res.curves(rg.key)
            name = f"{label} {rg.key}".strip()
            for ax, (col, _, scale, _, _) in zip(axes.flat, PANELS, strict=True):
                y = np.asarray(c[col], float) * scale
                ax.plot(c["factor"], y, marker="o", ms=3, label=name)
    lim = results[0].limits
    for ax, (_, ylabel, scale, key, text) in zip(axes.flat, PANELS, strict=True):
        value = lim.get(key)
        if value is not None and np.isfinite(value) and (key != "settle_time" or value > 0):
            ax.axhline(value * scale, color="k", ls="--", lw=1, label=text)
        ax.set_ylabel(ylabel)
        ax.axvline(1.0, color="0.7", lw=0.8)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("factor on the nominal value")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
