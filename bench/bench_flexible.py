"""Benchmark: one 2-s prescribed-motion run of paper-table3, large model, 4 elements per
link, default step (1 ms), static start; and the same model in Exudyn (2-node Beam2D,
same element count and step, static start included), measured in the same run.

The default ("fast") integrator and the reference one (``integrator="reference"``,
the algorithm before issue 20 part 3) are timed interleaved, so that their ratio is
taken under the same load (the machine is shared).

Run: .venv/bin/python bench/bench_flexible.py
"""

from __future__ import annotations

import importlib.util
import os
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flexarm.dynamics.flexible import LargeModel  # noqa: E402
from flexarm.models import get_model  # noqa: E402

HERE = Path(__file__).resolve().parent
spec = importlib.util.spec_from_file_location(
    "_exudyn_ref", HERE.parent / "tests" / "dynamics" / "test_exudyn.py")
ref = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ref)


def main(repeats: int = 20) -> None:
    sc = ref.scenario(1.6e10)
    traj = ref.motion(sc)
    options = replace(sc.model, kind="large")
    models = {"fast": get_model(options), "reference": LargeModel(options=options,
                                                                   integrator="reference")}
    times: dict[str, list[float]] = {k: [] for k in models}
    runs = {}
    for name, model in models.items():
        t0 = time.perf_counter()
        runs[name] = model.prescribed(sc.arm, traj)     # compile / load the numba cache
        print(f"{name}: first call (compile/cache load) {(time.perf_counter() - t0) * 1e3:.0f} ms")
    for _ in range(repeats):
        for name, model in models.items():
            t0 = time.perf_counter()
            model.prescribed(sc.arm, traj)
            times[name].append(time.perf_counter() - t0)
    best = {k: min(v) for k, v in times.items()}
    med = {k: sorted(v)[len(v) // 2] for k, v in times.items()}
    for name, r in runs.items():
        print(f"flexarm large ({name}), 4+4 elements, dt = 1 ms, {r.info['steps']} steps, "
              f"{r.info['newton_iterations']} Newton iterations, "
              f"{r.info['factorizations']} factorizations")
        print(f"  per run: best {best[name] * 1e3:.1f} ms, median {med[name] * 1e3:.1f} ms")
    f, r = runs["fast"], runs["reference"]
    print(f"  fast vs reference: {best['reference'] / best['fast']:.2f}x (best/best), "
          f"torque difference {np.abs(f.tau - r.tau).max() / np.abs(r.tau).max():.1e} of peak, "
          f"tip {np.abs(f.tip - r.tip).max():.1e} m")
    try:
        import exudyn  # noqa: F401
    except ImportError:
        print("exudyn not installed: no ratio")
        return
    ex = []
    for _ in range(3):
        *_, wall = ref.exudyn_prescribed(sc.arm, traj, elements=4, dt=1e-3)
        ex.append(wall)
    exb = min(ex)
    print("exudyn Beam2D, 4+4 elements, dt = 1 ms (static start included): "
          f"best {exb * 1e3:.0f} ms")
    for name in models:
        print(f"  ratio exudyn / flexarm {name} (best/best): {exb / best[name]:.1f}x, "
              f"(median flexarm) {exb / med[name]:.1f}x")


if __name__ == "__main__":
    main()
