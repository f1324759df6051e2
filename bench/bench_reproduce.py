"""Benchmark: ``flexarm reproduce --budget full --workers 2``, issue 12 target 3.

Runs the full reproduction in a subprocess (numba and BLAS threads 1, an output
directory of its own that is removed afterwards) and prints:

* its wall time and the ratio to the 300-s target;
* one full-model simulation timed before and after it, the host's speed in the same
  run (50 ms on the quiet host of 2026-12-17 05:40);
* each of the 12 paper rows against the best verified value (:data:`BEST`), with the
  0.5 % target.

With ``--baseline`` it also plans the two DLCC spline rows with the pipeline before the
epigraph search (``MultiFidelity(polish_method="nelder-mead", epigraph_evals=0)``: the
survey and the Nelder-Mead polish of 2026-12-17 noon) in the same run, one after the
other, and prints the ratio of each row's value and time to it.

Run: .venv/bin/python bench/bench_reproduce.py [--optimizer de|hs] [--baseline]
     [--budget full|quick]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, str(Path(__file__).parent))
from bench_plan_flexible import sim_ms  # noqa: E402

from flexarm.config import load_preset  # noqa: E402

#: best verified values of the 12 paper rows, paper-table3 (kg; s at m_tip = 1.5 kg),
#: each re-checked on the full model with every margin (docs/performance.md, "Best
#: verified values" and "Full reproduction"; 2026-12-17)
BEST = {
    ("table4", "trapezoid", "rigid"): 6.8258, ("table4", "trapezoid", "small"): 6.71323,
    ("table4", "trapezoid", "large"): 6.72447, ("table4", "spline", "rigid"): 7.1632,
    ("table4", "spline", "small"): 6.63842, ("table4", "spline", "large"): 6.61130,
    ("table5", "trapezoid", "rigid"): 0.81535, ("table5", "trapezoid", "small"): 0.83839,
    ("table5", "trapezoid", "large"): 0.83889, ("table5", "spline", "rigid"): 0.68672,
    ("table5", "spline", "small"): 0.79270, ("table5", "spline", "large"): 0.79018,
}
TARGET_S = 300.0
TARGET_GAP = 0.5


def gap(table: str, value: float, best: float) -> float:
    """Shortfall against the best value, % (positive = worse)."""
    return 100.0 * ((best - value) / best if table == "table4" else (value - best) / best)


def main(optimizer: str, budget: str, baseline: bool) -> int:
    sc = load_preset("paper-table3")
    large = replace(sc, model=replace(sc.model, kind="large"))
    print(f"host speed before: one full-model simulation {sim_ms(large):.1f} ms CPU", flush=True)
    out = Path(tempfile.mkdtemp(prefix="bench_reproduce_")) / "run"
    cmd = [sys.executable, "-m", "flexarm", "reproduce", "--budget", budget, "--workers", "2",
           "--optimizer", optimizer, "--out", str(out), "-q"]
    t0 = time.perf_counter()
    try:
        code = subprocess.call(cmd)
        wall = time.perf_counter() - t0
        data = json.loads((out / "reproduce.json").read_text()) if code == 0 else None
    finally:
        shutil.rmtree(out.parent, ignore_errors=True)
    print(f"host speed after: one full-model simulation {sim_ms(large):.1f} ms CPU")
    if code != 0:
        print(f"reproduce failed with exit {code}")
        return code
    print(f"reproduce --budget {budget} --optimizer {optimizer} --workers 2: "
          f"{data['wall_s']:.1f} s inside, {wall:.1f} s for the command; "
          f"ratio to the {TARGET_S:.0f}-s target {wall / TARGET_S:.2f}")
    within = 0
    rows = {}
    for table in ("table4", "table5"):
        for r in data[table]:
            key = (table, r["profile"], r["model"])
            if key not in BEST:
                continue
            g = gap(table, float(r["flexarm"]), BEST[key])
            rows[key] = float(r["flexarm"])
            ok = g <= TARGET_GAP
            within += ok
            print(f"  {table} {r['profile']:9s} {r['model']:5s}: {float(r['flexarm']):.5f} "
                  f"(best {BEST[key]}, gap {g:+.3f} %) {'ok' if ok else 'MISS'}")
    print(f"-> {within} of {len(BEST)} rows within {TARGET_GAP} % of the best verified value")
    if baseline:
        from flexarm.planning import plan
        from flexarm.planning.multifidelity import MultiFidelity

        flex = data["budgets"]["flexible"]
        for kind in ("small", "large"):
            sk = replace(sc, model=replace(sc.model, kind=kind))
            t1 = time.perf_counter()
            b = plan(sk, "dlcc", "spline", budget=flex, seed=int(data["seed"]),
                     multifidelity=MultiFidelity(polish_method="nelder-mead",
                                                 epigraph_evals=0))
            key = ("table4", "spline", kind)
            print(f"  baseline (Nelder-Mead polish) table4 spline {kind}: {b.value:.5f} kg "
                  f"(gap {gap('table4', b.value, BEST[key]):+.3f} %), "
                  f"{time.perf_counter() - t1:.1f} s; row / baseline "
                  f"{rows.get(key, float('nan')) / b.value:.4f}")
    return 0


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--optimizer", default="de", choices=["de", "hs"])
    ap.add_argument("--budget", default="full", choices=["full", "quick"])
    ap.add_argument("--baseline", action="store_true")
    a = ap.parse_args()
    sys.exit(main(a.optimizer, a.budget, a.baseline))
