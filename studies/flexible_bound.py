"""The flexible bound on paper-table3 (issue 21): one solve, both re-simulations.

Usage: PYTHONPATH=src python studies/flexible_bound.py MODEL N ELEMENTS TIME_STEP [HESSIAN]
e.g.   PYTHONPATH=src python studies/flexible_bound.py small 8 2 0.05 exact
"""

import sys
import time

from flexarm import config
from flexarm.bound.flexible import FlexibleSettings
from flexarm.bound.flexible_api import flexible_bound


def main(argv):
    model, N, el, dt = argv[0], int(argv[1]), int(argv[2]), float(argv[3])
    hess = argv[4] if len(argv) > 4 else "exact"
    sc = config.load_preset("paper-table3", [("model.kind", model), ("links.elements", el),
                                             ("model.time_step", dt)])
    t0 = time.perf_counter()
    r = flexible_bound(sc, "dlcc", settings=FlexibleSettings(intervals=N, hessian=hess))
    print(r.summary())
    print(f"wall {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
