"""Benchmark: flexible bspline planning with exact gradients (issue 20, part 3).

In one run, on paper-table3 DLCC at T = 2 s, ``bspline`` K = 8 (large model by
default), one core:

1. ``pipeline``: the multi-fidelity pipeline (``plan(..., fidelity="multi")``, DE
   screening, the flexible default starts), the default before issue 20 part 3;
2. ``gradient``: the default ``plan(...)`` (:mod:`flexarm.planning.flexible_search`:
   SLSQP on the flexible epigraph NLP, Jacobians from forward sensitivities), for
   each seed of ``--seeds`` (the route makes no random start, so the seeds give the
   same value; they measure the wall time's spread);
3. ``fd``: the same search with the Jacobians from forward differences of the plain
   simulation (``flexarm.planning.flexible_nlp.JACOBIAN = "fd"``);

and the cost of one Jacobian at the gradient optimum by sensitivities, by forward and
by central differences, with their largest difference. Every value is the plan's
own verified value (the flexible root search on the full grid, every margin). The
host's speed is shown by one timed simulation at the start and at the end.

Target (issue 20): the default plan within 0.2 % of the best verified value, in
<= 60 s on one core.

Run: .venv/bin/python bench/bench_flexible_gradient.py [--model large] [--seeds 0]
     [--skip pipeline,fd]
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from flexarm.config import load_preset, parse_override  # noqa: E402
from flexarm.planning import flexible_nlp, plan  # noqa: E402
from flexarm.planning.api import make  # noqa: E402
from flexarm.planning.flexible_gradients import (  # noqa: E402
    affine_path,
    flexible_margins,
    margin_values,
)

K = 8


def _sim_ms(sc) -> float:
    pb = make(sc, "dlcc", "bspline", control_points=K)
    x = np.zeros(pb.n_var)
    pb.simulate(x, 2.0, 5.0)
    t0 = time.perf_counter()
    pb.simulate(x, 2.0, 5.0)
    return 1e3 * (time.perf_counter() - t0)


def _run(label, sc, **kw):
    t0 = time.perf_counter()
    c0 = time.process_time()
    res = plan(sc, "dlcc", "bspline", control_points=K, **kw)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    print(f"{label:<22} {res.value:10.5f} kg  feasible={res.feasible}  wall {wall:7.1f} s  "
          f"cpu {cpu:7.1f} s  simulations {res.n_model_evals}  "
          f"[{res.settings.get('search', res.settings['fidelity'])}]", flush=True)
    return res, wall


def _jacobian_costs(sc, x, mass):
    pb = make(sc, "dlcc", "bspline", control_points=K)
    path = affine_path(pb)
    T = 2.0
    flexible_margins(pb, path, x, T, mass)
    t0 = time.perf_counter()
    fm = flexible_margins(pb, path, x, T, mass)
    t_sens = time.perf_counter() - t0
    J = np.column_stack([fm.dx, fm.dm])
    y = np.append(x, mass)
    n = y.size

    def f(yy):
        return margin_values(pb, yy[:-1], T, yy[-1])

    t0 = time.perf_counter()
    c0 = f(y)
    Jf = np.empty_like(J)
    for i in range(n):
        h = 1e-6 * max(1.0, abs(y[i]))
        e = np.zeros(n)
        e[i] = h
        Jf[:, i] = (f(y + e) - c0) / h
    t_fwd = time.perf_counter() - t0
    t0 = time.perf_counter()
    Jc = np.empty_like(J)
    for i in range(n):
        h = 1e-5 * max(1.0, abs(y[i]))
        e = np.zeros(n)
        e[i] = h
        Jc[:, i] = (f(y + e) - f(y - e)) / (2 * h)
    t_cen = time.perf_counter() - t0
    scale = np.abs(Jc).max()
    print(f"one Jacobian ({J.shape[0]} rows x {n}): sensitivities {t_sens:.2f} s, forward "
          f"differences {t_fwd:.2f} s, central {t_cen:.2f} s")
    print(f"  max |J_sens - J_central| / max|J| = {np.abs(J - Jc).max() / scale:.2e}; "
          f"forward vs central {np.abs(Jf - Jc).max() / scale:.2e}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", default="large", choices=["small", "large"])
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--skip", default="", help="comma-separated: pipeline, fd, jacobian")
    a = ap.parse_args()
    skip = {s.strip() for s in a.skip.split(",") if s.strip()}
    sc = load_preset("paper-table3", [parse_override(f'model.kind="{a.model}"')])
    print(f"paper-table3 {a.model}, DLCC T = 2 s, bspline K = {K}; one simulation "
          f"{_sim_ms(sc):.1f} ms (host speed)", flush=True)
    rows = {}
    if "pipeline" not in skip:
        rows["pipeline"] = _run("pipeline (DE, multi)", sc, fidelity="multi")
    for s in (int(v) for v in a.seeds.split(",")):
        rows[f"gradient {s}"] = _run(f"gradient seed {s}", sc, seed=s)
    if "fd" not in skip:
        flexible_nlp.JACOBIAN = "fd"
        try:
            rows["fd"] = _run("fd Jacobians", sc)
        finally:
            flexible_nlp.JACOBIAN = "sensitivity"
    g = [r for k, r in rows.items() if k.startswith("gradient")]
    best = max(r.value for r, _ in rows.values())
    print(f"best value of this run {best:.5f} kg")
    for k, (r, w) in rows.items():
        print(f"  {k:<14} gap {100 * (r.value / best - 1):+.4f} %  wall {w:.1f} s")
    if "pipeline" in rows:
        wp = rows["pipeline"][1]
        print(f"wall ratio pipeline / gradient: {wp / np.mean([w for _, w in g]):.2f}")
    if "jacobian" not in skip:
        r0 = g[0][0]
        _jacobian_costs(sc, np.asarray(r0.x, float), float(r0.payload))
    print(f"one simulation at the end {_sim_ms(sc):.1f} ms")


if __name__ == "__main__":
    main()
