"""A design study: the dynamic load-carrying capacity (DLCC, eq. 3.2) against the transfer
time T from 1 to 3 s, for the rigid, small- and large-deformation models, plotted.

Each model is one ``flexarm sweep`` (library call :func:`flexarm.study.sweep.run_sweep`)
over T; the points run on any executor (``--workers 2``, ``--workers dask``,
``--scheduler tcp://HOST:PORT``) and give the same numbers on each.

Run:  python examples/dlcc_vs_time.py [budget] [--points 5] [--models rigid,small,large]
                                      [--flex-budget B] [--workers N] [--out DIR]

``budget`` is the optimizer budget of each rigid point; a flexible point costs ~0.5-1 s
per design vector, so its budget is ``--flex-budget`` (default budget // 10, at least 6).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from flexarm.study.sweep import SweepSpec, parse_vary, run_sweep

MODELS = ("rigid", "small", "large")


def study(out: Path, points: int, models: list[str], budget: int, flex_budget: int,
          workers: str | int, scheduler: str | None, seed: int = 0) -> dict[str, list[dict]]:
    """One DLCC sweep over T per model; returns the rows of each model's sweep.csv."""
    rows = {}
    for model in models:
        spec = SweepSpec(source="preset:paper-table3", sets=(("model.kind", model),),
                         varies=(parse_vary(f"duration=1:3:{points}"),), mode="plan",
                         objective="dlcc", optimizer="de", seed=seed,
                         budget=budget if model == "rigid" else flex_budget)
        rows[model] = run_sweep(spec, out / model, workers=workers, scheduler=scheduler,
                                plots=False)
    return rows


def figure(path: Path, rows: dict[str, list[dict]]) -> Path:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    colors = {"rigid": "tab:blue", "small": "tab:orange", "large": "tab:green"}
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for model, rs in rows.items():
        ax.plot([r["duration"] for r in rs], [r["value"] for r in rs], "o-",
                color=colors[model], label=f"{model} model")
    ax.set_xlabel("transfer time T [s]")
    ax.set_ylabel("DLCC: largest tip mass m* [kg]")
    ax.set_title("paper-table3 arm, trapezoidal profile (DE)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="DLCC against T for three models")
    ap.add_argument("budget", nargs="?", type=int, default=600)
    ap.add_argument("--points", type=int, default=5, help="T values from 1 to 3 s")
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--flex-budget", type=int, default=None)
    ap.add_argument("--workers", default="2")
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    if any(m not in MODELS for m in models):
        ap.error(f"--models must be a comma list of {', '.join(MODELS)}")
    flex_budget = args.flex_budget or max(6, args.budget // 10)
    from flexarm.executors import parse_workers

    workers = 1 if args.scheduler else parse_workers(args.workers)
    out = args.out or Path(tempfile.mkdtemp(prefix="dlcc_vs_time-"))
    rows = study(out, args.points, models, args.budget, flex_budget, workers, args.scheduler)
    for model, rs in rows.items():
        for r in rs:
            state = "feasible" if r["feasible"] else "infeasible"
            print(f"T = {r['duration']:.2f} s  {model:5s}  DLCC {r['value']:.4f} kg ({state})")
    print(f"figure -> {figure(out / 'dlcc_vs_time.png', rows)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
