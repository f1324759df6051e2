"""Benchmark: one 2-s prescribed-motion run of paper-table3, large model, 4 elements per
link, default step (1 ms), static start; and the same model in Exudyn (2-node Beam2D,
same element count and step, static start included), measured in the same run.

Run: .venv/bin/python bench/bench_flexible.py
"""

from __future__ import annotations

import importlib.util
import os
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from flexarm.models import get_model  # noqa: E402

HERE = Path(__file__).resolve().parent
spec = importlib.util.spec_from_file_location(
    "_exudyn_ref", HERE.parent / "tests" / "dynamics" / "test_exudyn.py")
ref = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ref)


def main(repeats: int = 20) -> None:
    sc = ref.scenario(1.6e10)
    traj = ref.motion(sc)
    model = get_model(replace(sc.model, kind="large"))
    t0 = time.perf_counter()
    model.prescribed(sc.arm, traj)                      # compile / load the numba cache
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = model.prescribed(sc.arm, traj)
        times.append(time.perf_counter() - t0)
    best, med = min(times), sorted(times)[len(times) // 2]
    print(f"flexarm large, 4+4 elements, dt = 1 ms, {r.info['steps']} steps, "
          f"{r.info['newton_iterations']} Newton iterations")
    print(f"  first call (compile/cache load): {first * 1e3:.0f} ms")
    print(f"  per run: best {best * 1e3:.1f} ms, median {med * 1e3:.1f} ms")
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
    print(f"  ratio exudyn / flexarm (best/best): {exb / best:.1f}x, (median flexarm) "
          f"{exb / med:.1f}x")


if __name__ == "__main__":
    main()
