"""Scaling of a 32-point flexible sweep: serial vs 2 local processes vs a Dask LocalCluster
with 2 workers, in one run, plus the per-task overhead of each executor (trivial tasks).

Each point is a prescribed-motion simulation of the small-strain model of paper-table3
(time step 2.5e-5 s, so one point costs ~0.5-1 s); the points vary T and the payload.
Every wall time includes starting the executor's workers (and their loading of the
compiled kernels), as a user of ``flexarm sweep`` pays it.

    PYTHONPATH=src python bench/bench_sweep.py [--points 32] [--time-step 2.5e-5]

Prints the wall times, both speed-up ratios (target >= 1.8 on 2 cores), the executors'
start-up and per-task overhead, and checks that the three sweep.csv files hold the same
values.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def _noop(v):
    return v


def overhead(ex, n: int) -> float:
    """Seconds per trivial task through ``ex`` (after a warm-up map)."""
    ex.map(_noop, range(2 * ex.workers))
    t0 = time.perf_counter()
    ex.map(_noop, range(n))
    return (time.perf_counter() - t0) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=32)
    ap.add_argument("--time-step", type=float, default=2.5e-5)
    ap.add_argument("--trivial", type=int, default=2000, help="trivial tasks for the overhead")
    args = ap.parse_args()

    from flexarm.executors import DaskExecutor, ProcessExecutor, SerialExecutor
    from flexarm.study.sweep import SweepSpec, parse_vary, read_sweep_csv, run_sweep

    n_t = max(1, args.points // 4)
    durations = ",".join(f"{1.5 + 0.05 * i:.2f}" for i in range(n_t))
    spec = SweepSpec(source="preset:paper-table3",
                     sets=(("model.kind", "small"), ("model.time_step", args.time_step)),
                     varies=(parse_vary(f"duration={durations}"),
                             parse_vary("payload=0,0.4,0.8,1.2")),
                     mode="simulate", params=(0.25, 0.75, 0.3, 0.7))
    print(f"cpus {os.cpu_count()}, load average {os.getloadavg()}")
    print(f"{spec.n_points} points: small model, time step {args.time_step:g} s")
    walls: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        runs = {"serial": lambda: SerialExecutor(), "2 processes": lambda: ProcessExecutor(2),
                "dask LocalCluster, 2 workers": lambda: DaskExecutor(n_workers=2)}
        for name, make in runs.items():
            t0 = time.perf_counter()
            with make() as ex:
                rows = run_sweep(spec, Path(tmp) / name, workers=ex, plots=False)
            walls[name] = time.perf_counter() - t0
            per = [r["wall_s"] for r in rows]
            print(f"{name:30s} {walls[name]:7.2f} s   (per point: median "
                  f"{sorted(per)[len(per) // 2]:.3f} s)")
        csvs = [[{k: v for k, v in r.items() if k != "wall_s"}
                 for r in read_sweep_csv(Path(tmp) / name / "sweep.csv")] for name in runs]
        same = csvs[0] == csvs[1] == csvs[2]
    base = walls["serial"]
    print(f"speed-up 2 processes            {base / walls['2 processes']:.2f}x")
    print(f"speed-up dask LocalCluster (2)  {base / walls['dask LocalCluster, 2 workers']:.2f}x")
    print(f"sweep.csv values identical: {same}")
    print(f"per-point cost (serial)         {base / spec.n_points:.3f} s")
    t0 = time.perf_counter()
    with ProcessExecutor(2) as ex:
        ex.map(_noop, range(2))
        s_proc = time.perf_counter() - t0
        o_proc = overhead(ex, args.trivial)
    t0 = time.perf_counter()
    with DaskExecutor(n_workers=2) as ex:
        ex.map(_noop, range(2))
        s_dask = time.perf_counter() - t0
        o_dask = overhead(ex, args.trivial)
    print(f"start-up (first trivial map): 2 processes {s_proc:.2f} s, dask {s_dask:.2f} s")
    print(f"overhead per trivial task: 2 processes {o_proc * 1e3:.3f} ms, "
          f"dask {o_dask * 1e3:.3f} ms ({args.trivial} tasks)")
    if not same:
        raise SystemExit("sweep.csv values differ between executors")


if __name__ == "__main__":
    main()
