"""Convergence of the rigid bound in N for paper-table3 (docs/bound.md table).

Prints one row per (elbow, objective, N): value, IPOPT status, iterations, solve time, the
dense re-check's max violation. Run: PYTHONPATH=src python studies/bound_convergence.py [N ...]
"""

import sys
from dataclasses import replace

from flexarm import config as cfg
from flexarm.bound import bound

Ns = [int(v) for v in sys.argv[1:]] or [50, 100, 200, 400, 800]
base = cfg.load_preset("paper-table3")
print("elbow objective N value status iterations solve_s max_violation", flush=True)
for elbow in (1, -1):
    sc = replace(base, task=replace(base.task, elbow=elbow))
    for objective, kw in (("dlcc", {"duration": 2.0}), ("min-time", {"payload": 1.5})):
        for N in Ns:
            r = bound(sc, objective, intervals=N, **kw)
            print(f"{elbow:+d} {objective} {N} {r.value:.7g} {r.status} {r.iterations} "
                  f"{r.solve_s:.2f} {r.max_violation:.2g}", flush=True)
