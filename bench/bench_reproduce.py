"""Benchmark: ``flexarm reproduce --budget full --workers 2``, issue 12 target 3 and
issue 22 part 8.

Runs the full reproduction in a subprocess (numba and BLAS threads 1, an output
directory of its own that is removed afterwards) and prints:

* its wall time and the ratio to the target (issue 22: 90 s full, 40 s quick on 2 cores);
* with ``--serial`` (the default), the same reproduction with ``--workers 1`` first, in
  the same invocation: the speed-up of two workers over it and whether the two runs' tables
  and ``reproduce.json`` are bitwise equal (wall times and the workers field aside);
* one full-model simulation timed before and after it, the host's speed in the same
  run (50 ms on the quiet host of 2026-12-17 05:40);
* each of the 12 paper rows against the best verified value (:data:`BEST`), with the
  0.5 % target.

With ``--baseline`` it also plans the two DLCC spline rows with the pipeline before the
epigraph search (``MultiFidelity(polish_method="nelder-mead", epigraph_evals=0)``: the
survey and the Nelder-Mead polish of 2026-12-17 noon) in the same run, one after the
other, and prints the ratio of each row's value and time to it.

Run: .venv/bin/python bench/bench_reproduce.py [--optimizer de|hs] [--baseline]
     [--budget full|quick] [--no-serial]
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
#: issue 22 part 8 targets on 2 cores, s
TARGET_S = {"full": 90.0, "quick": 40.0}
TARGET_GAP = 0.5


def gap(table: str, value: float, best: float) -> float:
    """Shortfall against the best value, % (positive = worse)."""
    return 100.0 * ((best - value) / best if table == "table4" else (value - best) / best)


def _without_wall(d):
    if isinstance(d, dict):
        return {k: _without_wall(v) for k, v in d.items()
                if k not in ("wall_s", "solve_s", "workers")}
    if isinstance(d, list):
        return [_without_wall(v) for v in d]
    return d


def _run(budget: str, optimizer: str, workers: int) -> tuple[int, float, dict | None, dict]:
    """One reproduce in a subprocess: (exit code, wall s, reproduce.json, table CSV texts
    without their wall-time column)."""
    out = Path(tempfile.mkdtemp(prefix="bench_reproduce_")) / "run"
    cmd = [sys.executable, "-m", "flexarm", "reproduce", "--budget", budget, "--workers",
           str(workers), "--optimizer", optimizer, "--out", str(out), "-q"]
    t0 = time.perf_counter()
    try:
        code = subprocess.call(cmd)
        wall = time.perf_counter() - t0
        data = json.loads((out / "reproduce.json").read_text()) if code == 0 else None
        tables = {}
        if code == 0:
            import csv

            for table in ("table4", "table5"):
                with open(out / f"{table}.csv", newline="") as fh:
                    tables[table] = [{k: v for k, v in r.items() if k != "wall_s"}
                                     for r in csv.DictReader(fh)]
    finally:
        shutil.rmtree(out.parent, ignore_errors=True)
    return code, wall, data, tables


def main(optimizer: str, budget: str, baseline: bool, serial: bool) -> int:
    sc = load_preset("paper-table3")
    large = replace(sc, model=replace(sc.model, kind="large"))
    print(f"host speed before: one full-model simulation {sim_ms(large):.1f} ms CPU", flush=True)
    if serial:
        code1, wall1, data1, tables1 = _run(budget, optimizer, 1)
        if code1 != 0:
            print(f"serial reproduce failed with exit {code1}")
            return code1
        print(f"reproduce --budget {budget} --optimizer {optimizer} --workers 1 (baseline): "
              f"{wall1:.1f} s", flush=True)
    code, wall, data, tables = _run(budget, optimizer, 2)
    print(f"host speed after: one full-model simulation {sim_ms(large):.1f} ms CPU")
    if code != 0:
        print(f"reproduce failed with exit {code}")
        return code
    target = TARGET_S[budget]
    print(f"reproduce --budget {budget} --optimizer {optimizer} --workers 2: "
          f"{data['wall_s']:.1f} s inside, {wall:.1f} s for the command; "
          f"ratio to the {target:.0f}-s target {wall / target:.2f}")
    if serial:
        same = tables == tables1 and _without_wall(data) == _without_wall(data1)
        print(f"workers 2 / workers 1 wall: {wall / wall1:.3f} (speed-up {wall1 / wall:.2f}x); "
              f"tables and reproduce.json bitwise equal to the serial run: "
              f"{'yes' if same else 'NO'}")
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
    ap.add_argument("--no-serial", dest="serial", action="store_false",
                    help="skip the --workers 1 run (the speed-up and bitwise check)")
    a = ap.parse_args()
    sys.exit(main(a.optimizer, a.budget, a.baseline, a.serial))
