"""SLSQP on the rigid bspline problems: exact-gradient epigraph NLP vs forward differences.

Usage::

    python bench/bench_bspline_slsqp.py [--K 8] [--budget 2000]

paper-table3, rigid model, DLCC at T = 2 s and min time at 1.5 kg, ``bspline``
with K control points, seed 0. Baseline: SLSQP with forward differences on
(F, G) (``gradients="fd"``) for ``--budget`` evaluations. Against it: SLSQP on
the smooth NLP with exact gradients (``gradients="auto"``), one start. Both start
from the quintic (``starts="quintic"``: the same first point; the free-form family's
other default starts would land the exact mode on the bound before it moved). Prints
both values and wall times, the wall-time ratio, and the time the exact mode
takes to beat the baseline's final value.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from flexarm.config import load_preset
from flexarm.planning import plan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--K", type=int, default=8)
    ap.add_argument("--budget", type=int, default=2000)
    a = ap.parse_args()
    sc = load_preset("paper-table3")
    for objective, kw in (("dlcc", {"duration": 2.0}), ("min-time", {"payload": 1.5})):
        out = {}
        for mode, settings, budget in (("fd", {"gradients": "fd"}, a.budget),
                                       ("exact", {"exact_starts": 1}, a.budget)):
            t0 = time.perf_counter()
            r = plan(sc, objective, "bspline", optimizer="slsqp", budget=budget, seed=0,
                     control_points=a.K, optimizer_settings=settings, starts="quintic",
                     **kw)
            out[mode] = (r, time.perf_counter() - t0)
        (rf, tf), (re, te) = out["fd"], out["exact"]
        sign = -1.0 if objective == "dlcc" else 1.0     # minimized = sign * natural
        hist = np.asarray(re.history_best, float)        # natural best after each evaluation
        ok = np.isfinite(hist) & (sign * hist <= sign * rf.value)
        better = np.nonzero(ok)[0]
        frac = (better[0] + 1) / re.nfev if len(better) else float("nan")
        print(f"{objective} K={a.K}: fd {rf.value:.6g} {rf.unit} in {tf:.2f} s ({rf.nfev} evals); "
              f"exact {re.value:.6g} {re.unit} in {te:.2f} s ({re.nfev} evals); "
              f"wall ratio fd/exact {tf / te:.2f}x; exact beats fd's final value after "
              f"{frac * 100:.0f} % of its evaluations (~{frac * te:.2f} s)")


if __name__ == "__main__":
    main()
