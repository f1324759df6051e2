"""An independent long search for the best verified flexible values (issue 12, target 2).

Usage::

    python studies/multistart_full.py KIND OBJECTIVE [PROFILE] [--starts 12] [--evals 60]

Many-start Nelder-Mead on the *full* model (no coarse model, no screening): the
starts are the ``--starts`` distinct best designs (pairwise >= 0.03 apart) that
four rigid DE runs (4000 evaluations each, seeds 10-13, not the planner's seeds)
evaluated; each start gets ``--evals`` evaluations at a 0.03 simplex edge, then
half as many at 0.005. Each value is the short root search of
:func:`flexarm.planning.multifidelity.estimate` (1e-3 kg / 1e-4 s); the best design
is re-checked by the problem's own Brent search with every margin
(:func:`flexarm.planning.evaluate_candidate`) and printed as ``BEST``.

paper-table3, min time at m_tip = 1.5 kg. About 5 minutes per case on one core.
"""

from __future__ import annotations

import argparse
import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from flexarm.config import load_preset  # noqa: E402
from flexarm.optim import minimize  # noqa: E402
from flexarm.planning import evaluate_candidate, make  # noqa: E402
from flexarm.planning.multifidelity import Archive, polish  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("kind", choices=["small", "large"])
    ap.add_argument("objective", choices=["dlcc", "min-time"])
    ap.add_argument("profile", nargs="?", default="trapezoid")
    ap.add_argument("--starts", type=int, default=12)
    ap.add_argument("--evals", type=int, default=60)
    a = ap.parse_args()
    sc0 = load_preset("paper-table3")
    kw = {} if a.objective == "dlcc" else {"payload": 1.5}
    sc = replace(sc0, model=replace(sc0.model, kind=a.kind))
    full = make(sc, a.objective, a.profile, **kw)
    tol = 1e-3 if a.objective == "dlcc" else 1e-4
    rigid = Archive(make(sc0, a.objective, a.profile, **kw))
    for seed in range(10, 14):
        minimize(rigid, "de", budget=4000, seed=seed)
    best = (np.inf, None)
    for i, s in enumerate(rigid.top(a.starts, 0.03)):
        x, F, _ = polish(full, s, tol, a.evals, 0.03)
        x, F, _ = polish(full, x, tol, a.evals // 2, 0.005)
        if F < best[0]:
            best = (F, x)
        print(i, np.round(s, 4), "->", np.round(x, 4), float(full.value_of(F)), flush=True)
    cand = evaluate_candidate(sc, a.objective, a.profile, best[1], **kw)
    worst = min(cand.margins, key=lambda m: m.value)
    print("BEST", a.objective, a.profile, a.kind, repr(cand.value), "feasible", cand.feasible,
          "x", best[1].tolist(), f"binding {worst.name} {worst.value:.2e}")


if __name__ == "__main__":
    main()
