"""Benchmark: cost of the interruptible integrator (issue 9.3, issue 12 target 2).

Prescribed-motion runs of paper-table3 through the helper thread of
``integrate.run_loop`` (abort flag polled per step, Ctrl-C seen within ~0.1 s)
against the same compiled loop called in the calling thread (what ``run_loop``
does for a loop of at most ``integrate.DIRECT_WORK``), measured interleaved in the
same run:

* a 2-s run of the full models (1 ms step, 2001 samples): the planning verification;
* a 2-s run of the coarse large model (2 elements, 4 ms, 501 samples): the screening;
* a 3-sample rest run (the holding torque of one pose at one tip mass).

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


def _direct(loop, *args, work=None):
    loop(*args, np.zeros(1, dtype=np.int64))


def main(repeats: int) -> None:
    sc = load_preset("paper-table3")
    q0, q1 = joint_endpoints(sc)
    prof = get_profile("trapezoid", 2)
    x = np.array([0.25, 0.75] * 2)
    full = Trajectory.from_profile(prof, x, q0, q1, sc.task.duration, 2001)
    coarse = Trajectory.from_profile(prof, x, q0, q1, sc.task.duration, 501)
    z = np.zeros((3, 2))
    rest = Trajectory(t=np.arange(3) * 1e-3, q=np.tile(q0, (3, 1)), dq=z, ddq=z)
    coarse_arm = replace(sc.arm, links=tuple(replace(k, elements=2) for k in sc.arm.links))
    cases = [("full small, 2001 samples", replace(sc.model, kind="small"), sc.arm, full),
             ("full large, 2001 samples", replace(sc.model, kind="large"), sc.arm, full),
             ("coarse large (2 el., 4 ms)", replace(sc.model, kind="large", time_step=4e-3),
              coarse_arm, coarse),
             ("rest, 3 samples (large)", replace(sc.model, kind="large"), sc.arm, rest)]
    orig = integrate.run_loop

    def helper(loop, *args, work=None):     # always through the helper thread
        orig(loop, *args)

    for label, opts, arm, traj in cases:
        model = get_model(opts)
        model.prescribed(arm, traj)  # compile / load the numba cache
        times = {"helper": [], "direct": []}
        for _ in range(repeats):
            for name, fn in (("helper", helper), ("direct", _direct)):
                integrate.run_loop = fn
                t0 = time.perf_counter()
                model.prescribed(arm, traj)
                times[name].append(time.perf_counter() - t0)
        integrate.run_loop = orig
        a, b = np.mean(times["helper"]), np.mean(times["direct"])
        ma, mb = np.median(times["helper"]), np.median(times["direct"])
        print(f"{label}: helper thread mean {a * 1e3:.2f} ms (median {ma * 1e3:.2f}), direct "
              f"mean {b * 1e3:.2f} ms (median {mb * 1e3:.2f}); helper / direct: mean "
              f"{a / b:.3f}x, median {ma / mb:.3f}x, {1e3 * (a - b):+.2f} ms per simulation")
    print(f"run_loop calls a loop directly up to steps x n^2 = {integrate.DIRECT_WORK:,}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    main(ap.parse_args().repeats)
