"""``flexarm compare``: several optimizers over several seeds on one planning problem."""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np

from flexarm import config as cfg
from flexarm import io
from flexarm.report import plots
from flexarm.report.html import after_run
from flexarm.report.progress import progress_bar

__all__ = ["compare_table", "run_compare"]


def compare_table(rows: list[dict], objective: str, unit: str) -> str:
    """Markdown table of the compare rows (values in the objective's own unit)."""
    head = (f"| optimizer | runs | feasible | reached 99 % | median [{unit}] | best [{unit}] "
            f"| worst [{unit}] | median evals to 99 % | median time to 99 % [s] "
            f"| median wall [s] |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        lines.append(
            f"| {r['optimizer']} | {r['runs']} | {r['feasible_runs']} | {r['reached']} "
            f"| {r['median']:.6g} | {r['best']:.6g} | {r['worst']:.6g} "
            f"| {_fmt(r['median_nfev_to_target'])} | {_fmt(r['median_time_to_target'], 3)} "
            f"| {r['median_wall_s']:.3g} |")
    return "\n".join(lines)


def _fmt(v: float, digits: int = 6) -> str:
    return "not reached" if not math.isfinite(v) else f"{v:.{digits}g}"


def run_compare(scenario, objective: str, profile: str, optimizers: list[str],
                seeds: list[int], *, budget: int | None, payload: float | None,
                duration: float | None, workers: int, out: Path, fmt: str = "png",
                quiet: bool = False, profile_options: dict | None = None) -> str:
    """Run the comparison, write ``compare.csv``, ``compare.md``, ``compare.json`` and
    ``convergence.<fmt>`` into ``out`` (atomically), and return the markdown table.
    """
    from flexarm.optim.compare import compare
    from flexarm.planning.api import default_budget, make
    from flexarm.planning.problems import objective_spec

    kw = {"duration": duration, **(profile_options or {})}
    if "payload" in objective_spec(objective).fixes:     # else the objective finds it
        kw["payload"] = payload
    probe = make(scenario, objective, profile, **kw)
    budget = budget or default_budget(objective, scenario.model.kind)
    histories: dict[str, list] = {name: [] for name in optimizers}
    bar = progress_bar(len(optimizers) * len(seeds), "compare", "run", enabled=not quiet)

    def on_run(name, seed, res) -> None:
        histories[name].append((np.asarray(res.history_nfev),
                                probe.value_of(np.asarray(res.history_best, dtype=float))))
        if bar is not None:
            bar.update(1)

    try:
        result = compare(lambda: make(scenario, objective, profile, **kw), optimizers, seeds,
                         budget, workers=workers, callback=on_run)
    finally:
        if bar is not None:
            bar.close()
    rows = []
    for r in result.to_rows():
        # the optimizer minimizes F; value_of maps F to the objective's own sign and unit
        # (for dlcc F = -m_tip, so the smallest F is the largest mass: "best" stays best)
        conv = {k: float(probe.value_of(np.asarray(r[k], dtype=float)))
                for k in ("median", "best", "worst")}
        rows.append({**r, **conv})
    unit = probe.unit or "1"
    table = compare_table(rows, objective, unit)
    best_known = float(probe.value_of(np.asarray(result.f_best)))
    info = {"objective": objective, "unit": unit, "model": scenario.model.kind,
            "profile": profile, "budget": int(budget), "seeds": list(seeds),
            "best_known": best_known, "rows": rows,
            "runs": [dataclasses.asdict(rr) for rr in result.runs]}
    for run in info["runs"]:
        run["value"] = float(probe.value_of(np.asarray(run["fun"], dtype=float)))
    with io.output_dir(out) as stage:
        cols = ["optimizer", "runs", "feasible_runs", "reached", "median", "best", "worst",
                "median_nfev_to_target", "median_time_to_target", "median_wall_s"]
        io.write_rows(stage / "compare.csv", rows, cols)
        io.atomic_write_text(stage / "compare.md", table + "\n")
        io.write_json(stage / "compare.json", info)
        io.atomic_write_text(stage / "config.toml", cfg.dump_toml(scenario))

        curves, labels = [], []
        for name, hs in histories.items():
            if not hs:
                continue
            grid = np.arange(1, budget + 1)
            vals = []
            for nf, hb in hs:
                v = np.full(grid.shape, np.nan)
                if len(nf):
                    idx = np.searchsorted(nf, grid, side="right") - 1
                    ok = idx >= 0
                    v[ok] = hb[idx[ok]]
                vals.append(v)
            with warnings.catch_warnings():     # all-nan columns before the first feasible
                warnings.simplefilter("ignore", RuntimeWarning)
                med = np.nanmedian(np.array(vals), axis=0)
            curves.append((grid, med))
            labels.append(f"{name} (median of {len(hs)})")
        plots.convergence_figure(curves, labels, stage / f"convergence.{fmt}",
                                 ylabel=f"best feasible {objective} [{unit}]",
                                 title=f"{objective}, {scenario.model.kind} model, {profile}")
        after_run(stage)
    return table
