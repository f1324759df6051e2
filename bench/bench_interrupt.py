"""Benchmark: cost of the interruptible integrator (issue 9.3).

One 2-s prescribed-motion run of paper-table3, small and large models, default
step (1 ms, 2000 steps), through ``integrate.run_loop`` (helper thread, abort
flag polled per step: what every simulation does) against the same compiled
loop called directly in the main thread (baseline), measured interleaved in
the same run.

Run: .venv/bin/python bench/bench_interrupt.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flexarm.config import load_preset  # noqa: E402
from flexarm.dynamics import integrate  # noqa: E402
from flexarm.models import Trajectory, get_model  # noqa: E402
from flexarm.planning.problems import joint_endpoints  # noqa: E402
from flexarm.profiles import get_profile  # noqa: E402


def _direct(loop, *args):
    loop(*args, np.zeros(1, dtype=np.int64))


def main(repeats: int) -> None:
    sc = load_preset("paper-table3")
    q0, q1 = joint_endpoints(sc)
    traj = Trajectory.from_profile(get_profile("trapezoid", 2), np.array([0.25, 0.75] * 2),
                                   q0, q1, sc.task.duration, 2001)
    threaded = integrate.run_loop
    for kind in ("small", "large"):
        model = get_model(replace(sc.model, kind=kind))
        model.prescribed(sc.arm, traj)  # compile / load the numba cache
        times = {"run_loop": [], "direct": []}
        for _ in range(repeats):
            for name, fn in (("run_loop", threaded), ("direct", _direct)):
                integrate.run_loop = fn
                t0 = time.perf_counter()
                model.prescribed(sc.arm, traj)
                times[name].append(time.perf_counter() - t0)
        integrate.run_loop = threaded
        a, b = min(times["run_loop"]), min(times["direct"])
        ma, mb = np.median(times["run_loop"]), np.median(times["direct"])
        print(f"{kind}: run_loop best {a * 1e3:.2f} ms (median {ma * 1e3:.2f}), direct best "
              f"{b * 1e3:.2f} ms (median {mb * 1e3:.2f}); ratio run_loop / direct: best "
              f"{a / b:.3f}x, median {ma / mb:.3f}x")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    main(ap.parse_args().repeats)
