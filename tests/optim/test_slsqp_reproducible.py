"""SLSQP is bitwise reproducible: same seed, same bits, in any process, on any number of CPUs.

The cause of the former run-to-run differences: scipy's SLSQP updates its BFGS
factors with BLAS ``dtpmv`` (L D L' s). OpenBLAS threads ``dtpmv`` at any size and
its threaded path rounds differently from the serial one, so SLSQP's iterates
depended on OpenBLAS's thread count, i.e. on the CPUs in the affinity mask
(``taskset``, containers) and on ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS``.
:func:`flexarm.optim.adapters.single_threaded_blas` runs SLSQP's BLAS on one
thread. Measured before that on a 2-CPU host: the exact-gradient path (rigid
bspline DLCC, K = 4, the quintic and one random start) gave 8.419027525052954 kg
with the default two BLAS threads and 8.419027525052842 kg under ``taskset -c 0``
(one), x differing from its 11th digit; the forward-difference path went to
another local result (Rosenbrock 6-D, 400 evaluations: f = 2.2357 on one thread,
1.8379 on two).
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator

import numpy as np
import pytest
import threadpoolctl

from flexarm.config import load_preset
from flexarm.optim import adapters, get_optimizer, minimize
from flexarm.optim.testfunctions import PressureVessel, Rosenbrock
from flexarm.planning.api import plan

K = 4
"""bspline control points per joint (design vector of 8)."""

BUDGET = 40
"""Evaluations (the two exact-gradient starts end before it, at ~22)."""


def _run(objective: str = "dlcc") -> list:
    """The exact-gradient SLSQP plan (rigid bspline): [x bytes (hex), value (hex), nfev].

    Two starts: the quintic warm start and one random start (the bound's and the
    continuation's starts, the other defaults, would triple the time).
    """
    sc = load_preset("paper-table3", [("model.kind", "rigid")])
    r = plan(sc, objective, "bspline", optimizer="slsqp", seed=0, budget=BUDGET,
             control_points=K, optimizer_settings={"exact_starts": 2}, starts=("quintic",))
    return [r.x.tobytes().hex(), float(r.value).hex(), int(r.nfev)]


# the same _run in a fresh interpreter
_CHILD = """
import json, runpy, sys
print(json.dumps(runpy.run_path(sys.argv[1])["_run"](sys.argv[2])))
"""


def _child_env(**extra: str) -> dict[str, str]:
    src = os.path.dirname(os.path.dirname(os.path.abspath(adapters.__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH", "")) if p)
    env.update(extra)
    return env


def _blas_threads() -> list[int]:
    return [lib["num_threads"] for lib in threadpoolctl.threadpool_info()
            if lib["user_api"] == "blas"]


@contextlib.contextmanager
def _caller_blas_threads(n: int) -> Iterator[bool]:
    """Every BLAS loaded now on n threads (as a caller might have set them), then restored.

    Yields False if none is found. A library loaded inside the block (casadi's, by the
    rigid bound behind the default starts) is left as it is.
    """
    found = bool(_blas_threads())
    with threadpoolctl.threadpool_limits(limits=n, user_api="blas"):
        yield found


def test_single_threaded_blas_sets_one_thread_and_restores():
    before = _blas_threads()
    if not before:
        pytest.skip("no BLAS found by threadpoolctl in this process")
    with adapters.single_threaded_blas():
        assert _blas_threads() == [1] * len(before)
    assert _blas_threads() == before


@pytest.mark.parametrize(("problem", "budget"), [(Rosenbrock(6), 400), (PressureVessel(), 400)],
                         ids=["rosenbrock6", "pressure-vessel"])
def test_slsqp_does_not_depend_on_the_blas_thread_count(problem, budget):
    """Forward-difference SLSQP: the same bits with the caller's BLAS on 1 or on all threads."""
    runs = []
    for n in (1, max(2, os.cpu_count() or 1)):          # OpenBLAS caps n at its CPU count
        with _caller_blas_threads(n) as found:
            if not found:
                pytest.skip("no BLAS found by threadpoolctl in this process")
            r = minimize(problem, get_optimizer("slsqp"), budget, seed=0)
        runs.append((r.x.tobytes(), float(r.fun).hex(), r.nfev))
    assert runs[0] == runs[1]


def test_exact_slsqp_bitwise_equal_across_processes():
    """Exact-gradient SLSQP (rigid bspline DLCC) here with the caller's BLAS on one thread,
    and in two fresh interpreters (PYTHONHASHSEED 1 and 2) with the environment's default
    thread settings: the same x, value and evaluation count.
    """
    with _caller_blas_threads(1):
        ref = _run()                               # also fills numba's cache for the children
    configs = [{"PYTHONHASHSEED": "1"}, {"PYTHONHASHSEED": "2"}]
    procs = [subprocess.Popen([sys.executable, "-c", _CHILD, os.path.abspath(__file__), "dlcc"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=_child_env(**c)) for c in configs]
    got = []
    for c, p in zip(configs, procs, strict=True):
        out, err = p.communicate(timeout=600)
        assert p.returncode == 0, (c, err[-2000:])
        got.append(json.loads(out.strip().splitlines()[-1]))
    for c, g in zip(configs, got, strict=True):
        assert g == ref, c
    x = np.frombuffer(bytes.fromhex(ref[0]))
    assert x.shape == (2 * K,) and np.all(np.isfinite(x))
