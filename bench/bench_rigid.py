"""Benchmark: rigid evaluation end to end, fused kernel vs numpy reference (issue 12, target 1).

Candidates per second on one core (``NUMBA_NUM_THREADS=1``), on paper-table3, for DLCC
(T = 2 s) and minimum time (tip mass 0), trapezoid and spline, batches of 64 random
designs, **through** ``DLCCProblem.evaluate`` / ``MinTimeProblem.evaluate`` (repair,
profile pieces, every margin: exact kinematic, singularity, order, end point, torque on
the adapted grid with the rest samples). Each figure is the best of several repeats and
is printed with its ratio against the baseline measured in the same run:

* baseline: the same ``evaluate`` with ``rigid_strategy="reference"`` (the numpy path
  the kernel replaced, identical F and G to 1e-9, ``tests/planning/test_fused_strategy.py``);
* fused: the default ``evaluate`` (``rigid_strategy="closed-form"``, the kernel of
  :mod:`flexarm.planning._rigid_kernel` on the default adapted grid, per_piece = 128);
* kernel alone: ``dlcc_batch`` / ``mintime_batch`` on the same pieces (what the rest of
  ``evaluate`` adds is the difference).

Target: >= 10,000 candidates/s end to end. Run: .venv/bin/python bench/bench_rigid.py
(about 40 s).

A second table is the one-row call (B = 1), what Harmony Search makes (one harmony per
``evaluate``, 20,000 calls in a ``reproduce --budget full`` rigid row): calls/s of the
default ``evaluate``, of the same with the kinematic margins in numpy (the path before
the compiled margins of :mod:`flexarm.planning._margin_kernel`, switched back on with
``MAX_DEGREE = -1``; identical F and G, bitwise) and of the reference path, with the
ratios; all measured in the same run.
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flexarm.config import load_preset  # noqa: E402
from flexarm.planning import _margin_kernel as mk  # noqa: E402
from flexarm.planning import _rigid_kernel as rk  # noqa: E402
from flexarm.planning import make  # noqa: E402

B = 64
TARGET = 10_000.0


def best_of(fn, repeats: int, window: float = 0.0) -> float:
    """Smallest wall time of at least ``repeats`` calls (and ``window`` seconds), s.

    The machine is shared: the best of many short calls is the figure least
    disturbed by other processes.
    """
    best = np.inf
    t_end = time.perf_counter() + window
    k = 0
    while k < repeats or time.perf_counter() < t_end:
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
        k += 1
    return best


def bench_case(sc, obj: str, prof: str, rows: list) -> None:
    """Reference, fused and kernel-alone figures of one (objective, profile)."""
    fast = make(sc, obj, prof)
    ref = make(sc, obj, prof, problem_options={"rigid_strategy": "reference"})
    X = fast.repair(fast.xl + np.random.default_rng(0).random((B, fast.n_var))
                    * (fast.xu - fast.xl))
    F, G = fast.evaluate(X)
    Fr, Gr = ref.evaluate(X)
    diff = max(np.max(np.abs(F - Fr)), np.max(np.abs(G - Gr)))
    base = B / best_of(lambda: ref.evaluate(X), 3)
    rate = B / best_of(lambda: fast.evaluate(X), 15, 0.5)
    pp = fast.pieces(X)
    if obj == "dlcc":
        def kern():
            return rk.dlcc_batch(sc.arm, pp.breaks, pp.coef, fast.per_piece, fast.duration,
                                 0.0, 0.0, fast.mass_max)
    else:
        def kern():
            return rk.mintime_batch(sc.arm, pp.breaks, pp.coef, fast.per_piece, fast.payload,
                                    0.0)
    kr = B / best_of(kern, 15, 0.5)
    flag = "ok" if rate >= TARGET else "BELOW TARGET"
    print(f"{obj:8s} {prof:9s} reference {base:7.0f}/s   fused evaluate {rate:7.0f}/s "
          f"(x{rate / base:6.1f})   kernel alone {kr:7.0f}/s   max|dF|,|dG| {diff:.1e}  "
          f"[{flag}]")
    rows.append((obj, prof, rate, base))


def bench_one_row(sc, obj: str, prof: str, n: int = 200) -> None:
    """Calls/s of one-row ``evaluate`` calls: default, numpy margins, reference."""
    kw = {"payload": 1.5} if obj == "min-time" else {}
    fast = make(sc, obj, prof, **kw)
    ref = make(sc, obj, prof, problem_options={"rigid_strategy": "reference"}, **kw)
    X = fast.repair(fast.xl + np.random.default_rng(1).random((n, fast.n_var))
                    * (fast.xu - fast.xl))

    def calls(pb):
        def run():
            for i in range(n):
                pb.evaluate(X[i:i + 1])
        return run

    def numpy_margins():
        saved = mk.MAX_DEGREE
        mk.MAX_DEGREE = -1
        try:
            calls(fast)()
        finally:
            mk.MAX_DEGREE = saved

    new = n / best_of(calls(fast), 5, 1.0)
    old = n / best_of(numpy_margins, 5, 1.0)
    base = n / best_of(calls(ref), 2)
    print(f"{obj:8s} {prof:9s} B=1: reference {base:6.0f} calls/s   numpy margins "
          f"{old:6.0f} calls/s   default {new:6.0f} calls/s ({1e6 / new:4.0f} us/call; "
          f"x{new / base:5.1f} vs reference, x{new / old:4.2f} vs numpy margins)")


def main() -> None:
    t_start = time.perf_counter()
    sc = load_preset("paper-table3")
    t0 = time.perf_counter()
    for obj in ("dlcc", "min-time"):
        pb = make(sc, obj, "trapezoid")
        pb.evaluate(np.array([[0.25, 0.75, 0.25, 0.75]]))
    print(f"first fused calls (numba compile or cache load): {time.perf_counter() - t0:.2f} s")
    print(f"paper-table3, batch of {B}, one core, adapted grid per_piece=128; candidates/s "
          f"(best of repeats); ratio = fused / reference\n")
    rows: list = []
    for prof in ("trapezoid", "spline"):
        for obj in ("dlcc", "min-time"):
            bench_case(sc, obj, prof, rows)
    print("\none-row calls (Harmony Search), best of repeats of 200 calls:")
    for prof in ("trapezoid", "spline"):
        for obj in ("dlcc", "min-time"):
            bench_one_row(sc, obj, prof)
    worst = min(r[2] for r in rows)
    print(f"\nslowest fused evaluate: {worst:.0f}/s (target {TARGET:.0f}/s, "
          f"{'met' if worst >= TARGET else 'NOT met'}); "
          f"total bench time {time.perf_counter() - t_start:.1f} s; load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
