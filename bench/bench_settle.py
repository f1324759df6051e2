"""Benchmark: extra cost per evaluation of a 0.5 s settling hold (issue 12 target 4).

One evaluation = one simulation of a candidate and all its margins
(``PlanningProblem.phi``, what the DLCC and min-time searches call), on
``table3-physical`` (physical options, 1 % damping), m_tip = 3 kg, the Table-4
trapezoid design, small and large models, T = 2 s (DLCC) and T = 0.84 s (about
the minimum time, where a 0.5 s hold is 60 % more simulated time). The baseline is the same
evaluation without the hold (``task.settle_time = 0``), measured in the same
process, interleaved, best of ``repeats``.

Run: .venv/bin/python bench/bench_settle.py
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flexarm import config as cfg  # noqa: E402
from flexarm.planning import make  # noqa: E402

X = np.array([0.6430, 0.9078, 0.6766, 0.6768])


def problem(kind: str, settle: float):
    sc = cfg.load_preset("table3-physical", [("model.kind", kind),
                                             ("task.settle_time", settle)])
    return make(sc, "dlcc", "trapezoid")


def main(repeats: int = 5) -> None:
    for kind, T in (("small", 2.0), ("large", 2.0), ("small", 0.84), ("large", 0.84)):
        plain, hold = problem(kind, 0.0), problem(kind, 0.5)
        for pb in (plain, hold):           # compile / cache load, holding torques cached
            pb.phi(X, T, 3.0)
        tp, th = [], []
        for _ in range(repeats):
            for pb, acc in ((plain, tp), (hold, th)):
                t0 = time.perf_counter()
                pb.phi(X, T, 3.0)
                acc.append(time.perf_counter() - t0)
        bp, bh = min(tp), min(th)
        n_p = plain.trajectory(X, T, 3.0).t.size
        n_h = hold.trajectory(X, T, 3.0).t.size
        print(f"{kind}, T = {T:g} s: plain {bp * 1e3:.0f} ms ({n_p} samples), with 0.5 s "
              f"hold {bh * 1e3:.0f} ms ({n_h} samples); ratio hold / plain {bh / bp:.2f}x "
              f"(simulated time ratio {(T + 0.5) / T:.2f}x)")


if __name__ == "__main__":
    main()
