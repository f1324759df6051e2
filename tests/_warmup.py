"""Compile (or load from numba's cache) the kernels most tests use, in one process per
group: ``python tests/_warmup.py rigid|flexible``. tests/conftest.py runs both groups in
parallel before the xdist workers start, so that in a fresh clone the workers and the
processes the tests spawn load the cache instead of each compiling the same kernels
(~36 s CPU rigid, ~48 s flexible, measured cold; issue 22 part 9)."""

import sys

import numpy as np

from flexarm.config import load_preset


def rigid() -> None:
    from flexarm.planning.api import plan

    sc = load_preset("paper-table3")
    for profile in ("trapezoid", "spline"):
        plan(sc, "dlcc", profile, optimizer="random", budget=2, seed=0)
    plan(sc, "min-time", "trapezoid", optimizer="random", budget=2, seed=0, payload=1.5)


def flexible() -> None:
    from flexarm.simulation import simulate

    x = np.array([0.25, 0.75, 0.25, 0.75])
    for preset in ("paper-table3", "table3-physical"):
        for kind in ("small", "large"):
            sc = load_preset(preset, [("model.kind", kind), ("links.elements", 2)])
            simulate(sc, "trapezoid", x)


if __name__ == "__main__":
    {"rigid": rigid, "flexible": flexible}[sys.argv[1]]()
