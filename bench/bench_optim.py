"""Benchmark: optimizer-side speed on the paper-table3 planning problems.

Three ratios, each against a baseline measured in the same run (no asserts on time):

1. rigid DLCC (trapezoid, default 2001-sample constraint grid): one ``evaluate`` call on a
   population of 50 design vectors vs 50 one-row calls (baseline: the 50 single calls);
2. Harmony Search, paper settings, equal budget: ``batch_size = 1`` (the paper's classic
   HS, baseline) vs ``batch_size = 10`` (evaluations per second);
3. ``workers = 2`` vs ``workers = 1`` on a batch of flexible (small model) DLCC evaluations,
   pool start-up reported separately (skipped if the small model cannot run).

Run: .venv/bin/python bench/bench_optim.py [--quick]
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flexarm.config import load_preset  # noqa: E402
from flexarm.optim import get_optimizer, minimize  # noqa: E402
from flexarm.optim.parallel import make_mapper  # noqa: E402
from flexarm.planning import make  # noqa: E402


def best_of(fn, repeats: int) -> float:
    """Smallest wall time of ``repeats`` calls of ``fn()``, seconds."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_batch_eval(repeats: int) -> None:
    sc = load_preset("paper-table3")
    pb = make(sc, "dlcc", "trapezoid")
    X = pb.xl + np.random.default_rng(0).random((50, pb.n_var)) * (pb.xu - pb.xl)
    pb.evaluate(X[:2])  # warm-up

    def single():
        for x in X:
            pb.evaluate(x[None])

    t_single = best_of(single, repeats)
    t_batch = best_of(lambda: pb.evaluate(X), repeats)
    print(f"[1] rigid DLCC evaluate, population of 50 ({pb.zeta.size}-sample grid)")
    print(f"    50 one-row calls (baseline): {t_single * 1e3:8.1f} ms "
          f"({t_single / 50 * 1e3:.2f} ms/row)")
    print(f"    one batch call of 50:        {t_batch * 1e3:8.1f} ms "
          f"({t_batch / 50 * 1e3:.2f} ms/row)")
    print(f"    speed-up batch / one-at-a-time: {t_single / t_batch:.2f}x")
    small = make(load_preset("paper-table3", [("model.grid", 401)]), "dlcc", "trapezoid",
                 min_samples=401)
    small.evaluate(X[:2])
    ts = best_of(lambda: [small.evaluate(x[None]) for x in X], repeats)
    tb = best_of(lambda: small.evaluate(X), repeats)
    print(f"    (same on a {small.zeta.size}-sample grid: one-row {ts / 50 * 1e3:.2f} ms/row, "
          f"batch {tb / 50 * 1e3:.2f} ms/row, speed-up {ts / tb:.2f}x)")


def bench_hs_batch(budget: int) -> None:
    sc = load_preset("paper-table3")
    pb = make(sc, "dlcc", "trapezoid")
    rates = {}
    for k in (1, 10):
        opt = get_optimizer("hs", batch_size=k)
        t0 = time.perf_counter()
        res = minimize(pb, opt, budget, seed=0)
        wall = time.perf_counter() - t0
        rates[k] = res.nfev / wall
        print(f"[2] HS paper settings, batch_size = {k:2d}: {res.nfev} evaluations in "
              f"{wall:6.2f} s = {rates[k]:7.1f} eval/s, best m* = {-res.fun:.4f} kg")
    print(f"    speed-up batch_size 10 / batch_size 1 (baseline): {rates[10] / rates[1]:.2f}x")


def bench_workers(rows: int) -> None:
    sc = load_preset("paper-table3", [("model.kind", "small")])
    pb = make(sc, "dlcc", "trapezoid")
    rng = np.random.default_rng(1)
    X = pb.repair(0.2 + 0.6 * rng.random((rows, pb.n_var)))
    try:
        pb.evaluate(X[:1])  # compile / load the numba cache in this process
    except Exception as exc:  # noqa: BLE001 - any failure of the flexible model skips
        print(f"[3] flexible model unavailable ({type(exc).__name__}: {exc}): skipped")
        return
    with make_mapper(pb, 1) as serial:
        t0 = time.perf_counter()
        F1, _ = serial(X)
        t1 = time.perf_counter() - t0
    t0 = time.perf_counter()
    with make_mapper(pb, 2) as par:
        par(X[:2])  # start the workers and load their numba caches
        t_start = time.perf_counter() - t0
        t0 = time.perf_counter()
        F2, _ = par(X)
        t2 = time.perf_counter() - t0
    same = np.array_equal(F1, F2)
    print(f"[3] small-model DLCC, batch of {rows} (each a bracketed search of ~10 simulations)")
    print(f"    workers = 1 (baseline): {t1:6.2f} s;  workers = 2: {t2:6.2f} s "
          f"(+ {t_start:.2f} s pool start-up and warm-up)")
    print(f"    speed-up workers 2 / 1: {t1 / t2:.2f}x steady, {t1 / (t2 + t_start):.2f}x "
          f"including start-up; results identical: {same}; cpus: {os.cpu_count()}")


def main(argv: list[str]) -> None:
    quick = "--quick" in argv
    t0 = time.perf_counter()
    bench_batch_eval(repeats=2 if quick else 5)
    bench_hs_batch(budget=300 if quick else 1000)
    bench_workers(rows=4 if quick else 8)
    print(f"total {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
