"""Benchmark: a default flexible ``plan`` (multi-fidelity pipeline), issue 12 target 2.

For each case (objective x model, paper-table3, trapezoid) and seed, runs
``flexarm.planning.plan`` with the defaults (``fidelity="auto"``: rigid warm start,
DE on the coarse screening model, local searches, the epigraph search on the screening
model, the epigraph polish and the verification on the full model) on one core and
prints the verified value, its gap to the best verified value
(docs/paper_reproduction.md, updated in docs/performance.md), the wall time and
the process CPU time (what one idle core would need; the machine is shared). Min time
at m_tip = 1.5 kg (the paper's Table 5, as the best verified values).
It times one full-model simulation at the start and after each case (the
host's speed in the same run: on this shared 2-core machine it varied 45-90 ms within
minutes on 2026-12-17, with the other core busy or not).
With ``--baseline`` it also runs, for seed 0 of each case in the same run, the
pipeline before the epigraph search (``MultiFidelity(polish_method="nelder-mead",
epigraph_evals=0)``: Nelder-Mead polish on the full model) and ``fidelity="full"`` (the
optimizer on the full model, default budget 600), and prints the ratios.

Targets: every seed within 0.2 % of the best verified value, in <= 30 s wall.

Run: .venv/bin/python bench/bench_plan_flexible.py [--cases dlcc:large,min-time:small]
     [--seeds 0,1,2,3,4] [--baseline]
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

# one core: numba and the BLAS thread pools (numpy's threaded BLAS otherwise spends
# ~50 % more CPU time on the small linear solves of the integrator, for no wall time)
for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from flexarm.config import load_preset  # noqa: E402
from flexarm.planning import plan  # noqa: E402

#: best verified values, paper-table3 trapezoid (kg; s at m_tip = 1.5 kg, the paper's
#: Table 5), each re-checked by ``evaluate_candidate`` on the full model with every
#: margin (docs/performance.md, "Best verified values"; 2026-12-17, the epigraph search's
#: results of the afternoon)
BEST = {("dlcc", "large"): 6.72447, ("dlcc", "small"): 6.71323,
        ("min-time", "large"): 0.83889, ("min-time", "small"): 0.83839}
#: tip mass of the min-time cases (Table 5 of the paper)
PAYLOAD = {"dlcc": None, "min-time": 1.5}


def gap(obj: str, value: float, best: float) -> float:
    """Relative shortfall against the best value, % (positive = worse)."""
    return 100.0 * ((best - value) / best if obj == "dlcc" else (value - best) / best)


def sim_ms(sc) -> float:
    """CPU ms of one full-model simulation (the host's speed, measured in the same run):
    the DLCC-large optimum at 6 kg, median of 7 after a warm-up."""
    import numpy as np

    from flexarm.planning import make

    pb = make(sc, "dlcc", "trapezoid")
    x = np.array([0.7112, 0.9281, 0.9334, 0.9337])
    pb.simulate(x, pb.duration, 6.0)
    ts = []
    for _ in range(7):
        c0 = time.process_time()
        pb.simulate(x, pb.duration, 6.0)
        ts.append(time.process_time() - c0)
    return 1e3 * float(np.median(ts))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="dlcc:large,dlcc:small,min-time:large,min-time:small")
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--baseline", action="store_true")
    a = ap.parse_args()
    sc0 = load_preset("paper-table3")
    seeds = [int(s) for s in a.seeds.split(",")]
    print(f"load average at start {os.getloadavg()[0]:.1f} (2 cores)")
    large = replace(sc0, model=replace(sc0.model, kind="large"))
    ms0 = sim_ms(large)
    print(f"host speed: one full-model simulation (large, 16 flexible DOF, 2639 samples) "
          f"{ms0:.1f} ms CPU (50 ms on the quiet host of 2026-12-17 05:40)", flush=True)
    for case in a.cases.split(","):
        obj, kind = case.split(":")
        sc = replace(sc0, model=replace(sc0.model, kind=kind))
        best = BEST[(obj, kind)]
        rows = []
        for seed in seeds:
            t0 = time.perf_counter()
            c0 = time.process_time()
            r = plan(sc, obj, "trapezoid", seed=seed, payload=PAYLOAD[obj])
            cpu = time.process_time() - c0
            w = time.perf_counter() - t0
            st = r.info.get("stage_wall_s", {})
            rows.append((r.value, w, cpu))
            print(f"{obj:8s} {kind:5s} seed {seed}: {r.value:.5f} {r.unit} "
                  f"(gap {gap(obj, r.value, best):+.3f} %) feasible={r.feasible} "
                  f"wall {w:5.1f} s (cpu {cpu:5.1f} s) [rigid {st.get('rigid', 0):.1f}, screen "
                  f"{st.get('screen', 0):.1f}, local {st.get('local', 0):.1f}, "
                  f"epigraph {st.get('epigraph', 0):.1f}, polish {st.get('polish', 0):.1f}] "
                  f"screen {r.info.get('screen_value', float('nan')):.4f} "
                  f"x={[round(v, 4) for v in r.x]}  load {os.getloadavg()[0]:.1f}", flush=True)
        worst = max(gap(obj, v, best) for v, _, _ in rows)
        slow = max(w for _, w, _ in rows)
        slow_cpu = max(c for _, _, c in rows)
        print(f"  -> worst gap {worst:+.3f} % (target <= 0.2 %), slowest {slow:.1f} s wall, "
              f"{slow_cpu:.1f} s cpu (target <= 30 s on one core); one full simulation now "
              f"{sim_ms(large):.1f} ms CPU", flush=True)
        if a.baseline:
            from flexarm.planning.multifidelity import MultiFidelity

            t0 = time.perf_counter()
            nm = MultiFidelity(polish_method="nelder-mead", epigraph_evals=0)
            r = plan(sc, obj, "trapezoid", seed=seeds[0], payload=PAYLOAD[obj],
                     multifidelity=nm)
            w = time.perf_counter() - t0
            print(f"  baseline Nelder-Mead pipeline seed {seeds[0]}: {r.value:.5f} (gap "
                  f"{gap(obj, r.value, best):+.3f} %) wall {w:.1f} s; epigraph/Nelder-Mead "
                  f"wall {rows[0][1] / w:.2f}x", flush=True)
            t0 = time.perf_counter()
            r = plan(sc, obj, "trapezoid", seed=seeds[0], fidelity="full", payload=PAYLOAD[obj])
            w = time.perf_counter() - t0
            print(f"  baseline fidelity=full seed {seeds[0]}: {r.value:.5f} (gap "
                  f"{gap(obj, r.value, best):+.3f} %) wall {w:.1f} s; multi/full wall "
                  f"{rows[0][1] / w:.2f}x", flush=True)


if __name__ == "__main__":
    main()
