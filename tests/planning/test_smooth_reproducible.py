"""The exact-gradient SLSQP path (rigid bspline, :mod:`flexarm.planning.smooth`) is bitwise
reproducible: same seed, same x, value and evaluation count, in one process and in another.

The cause of the former run-to-run differences: numpy's complex multiply picks an FMA
SIMD loop or a scalar loop by an address-based overlap test, so the complex-step
derivatives depended on the heap layout in their last bit (``rigid._mul``).
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.dynamics import rigid
from flexarm.planning import smooth
from flexarm.planning.api import plan

BUDGET = 120


def _run(sc, objective):
    kw = {"payload": 1.5} if objective == "min-time" else {}
    r = plan(sc, objective, "bspline", optimizer="slsqp", seed=0, budget=BUDGET,
             control_points=8, **kw)
    return [r.x.tobytes().hex(), float(r.value).hex(), int(r.nfev)]


# the same _run, in a fresh interpreter
_CHILD = """
import json, runpy, sys
from flexarm.config import load_preset
run = runpy.run_path(sys.argv[1])["_run"]
print(json.dumps(run(load_preset("paper-table3"), sys.argv[2])))
"""


def test_complex_step_partials_do_not_depend_on_the_heap_layout():
    """Same input, different heap states (junk allocations in between): bitwise equal."""
    arm = load_preset("paper-table3").arm
    rng = np.random.default_rng(0)
    n = 227
    q = rng.uniform(-2, 2, (n, 2))
    dq = rng.uniform(-3, 3, (n, 2))
    ddq = rng.uniform(-10, 10, (n, 2))
    seen = set()
    keep: list[np.ndarray] = []
    for k in range(150):
        keep += [np.empty(int(s)) for s in rng.integers(1, 3 * n * 2 * 6, k % 5)]
        if len(keep) > 12:
            del keep[: int(rng.integers(1, 12))]
        tau, parts = smooth._torque_and_partials(arm, q, dq, ddq, 1.0, 0.01)
        seen.add(b"".join(p.tobytes() for p in (tau, *parts)))
    assert len(seen) == 1


def test_complex_multiply_helper_is_the_plain_product():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(3, 50)) + 1j * rng.normal(size=(3, 50))
    b = rng.normal(size=(50,)) + 1j * rng.normal(size=(50,))
    got = rigid._mul(a, b)
    ref = np.array([[complex(x) * complex(y) for x, y in zip(row, b, strict=True)]
                    for row in a])          # CPython's complex product, no FMA
    assert got.tobytes() == ref.tobytes()
    x = rng.normal(size=7)
    assert rigid._mul(x, x).tobytes() == (x * x).tobytes()      # real: untouched


@pytest.mark.parametrize("objective", ["dlcc", "min-time"])
def test_exact_slsqp_is_bitwise_reproducible(objective):
    sc = load_preset("paper-table3")
    first, second = _run(sc, objective), _run(sc, objective)
    assert first == second
    src = os.path.dirname(os.path.dirname(os.path.abspath(rigid.__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-c", _CHILD, os.path.abspath(__file__), objective],
                         capture_output=True,
                         text=True, env=env, check=True, timeout=600)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == first
