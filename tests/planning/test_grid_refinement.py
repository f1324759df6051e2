"""The adapted constraint grid against a 32x finer one (issue 9, item 1).

For random designs over the whole box, tiny blends (za = 3e-4, 1 - zb = 3e-4)
and za = zb, refining the adapted grid 32x must change no margin, m* (DLCC) and
T* (min time) by more than 0.1 % of the limit (or of the quantity, where it
exceeds the limit). The default suite runs a reduced count; the full 2000
designs per case are marked slow.
"""
import numpy as np
import pytest
from planning_helpers import preset

from flexarm.planning import make
from flexarm.planning.constraints import PER_PIECE

NAMES = ("position", "velocity", "acceleration", "torque", "singularity", "endpoint", "order")
CASES = [(p, f) for p in ("paper-table3", "paper-table2") for f in ("trapezoid", "spline")]


def designs(rng, n):
    """n random designs in the box plus the tiny-blend and za = zb corner cases."""
    x = np.sort(rng.uniform(1e-3, 1 - 1e-3, (n, 2, 2)), axis=-1).reshape(n, 4)
    e = 3e-4
    corners = np.array([[e, 1 - e, e, 1 - e], [e, e, e, e], [1 - e, 1 - e, 1 - e, 1 - e],
                        [e, 0.5, 0.5, 1 - e], [0.3, 0.3, 0.7, 0.7], [0.5, 0.5, 0.5, 0.5],
                        [e, e, 1 - e, 1 - e], [0.2, 0.2 + e, 0.4, 0.9]])
    return np.vstack([corners, x])


def _change(a, b):
    """|a - b| relative to the limit (margin 1 - ratio) or to the quantity if it exceeds it."""
    return np.abs(a - b) / np.maximum(1.0, np.abs(1.0 - b))


def largest_changes(name, profile, X, chunk=50):
    """Largest change of every DLCC and min-time quantity between PER_PIECE and 32x."""
    sc = preset(name)
    out = {}
    for objective in ("dlcc", "min-time"):
        kw = {} if objective == "dlcc" else {"payload": 1.5}
        a_pb = make(sc, objective, profile, **kw)
        b_pb = make(sc, objective, profile, problem_options={"per_piece": 32 * PER_PIECE}, **kw)
        for i in range(0, len(X), chunk):
            x = X[i:i + chunk]
            if objective == "dlcc":
                ma, mb = a_pb.rigid_mass_bounds(x)["m_hi"], b_pb.rigid_mass_bounds(x)["m_hi"]
                ok = np.isfinite(mb) & (np.abs(mb) > 1e-9)
                rel = {"m*": np.abs(ma - mb)[ok] / np.maximum(np.abs(mb[ok]), 1.0)}
                T, m = sc.task.duration, np.maximum(mb, 0.0)
            else:
                ta, tb = a_pb.bands(x).T_min, b_pb.bands(x).T_min
                ok = np.isfinite(tb)
                rel = {"T*": np.abs(ta - tb)[ok] / tb[ok]}
                # margins at T* where finite, else at the task's T
                T, m = np.where(ok, tb, sc.task.duration), 1.5
            A, B = a_pb.rigid_margins(x, T, m), b_pb.rigid_margins(x, T, m)
            for k in NAMES:
                fa, fb = A.value[k], B.value[k]
                fin = np.isfinite(fb)
                assert np.array_equal(fin, np.isfinite(fa)), k
                rel[k] = _change(fa[fin], fb[fin])
            for k, v in rel.items():
                key = f"{objective}:{k}"
                out[key] = max(out.get(key, 0.0), float(v.max()) if v.size else 0.0)
    return out


@pytest.mark.parametrize("name,profile", CASES)
def test_adapted_grid_converged_reduced(name, profile):
    X = designs(np.random.default_rng(2026), 30)
    worst = largest_changes(name, profile, X)
    assert max(worst.values()) <= 1e-3, worst


@pytest.mark.slow
@pytest.mark.parametrize("name,profile", CASES)
def test_adapted_grid_converged_2000_designs(name, profile):
    X = designs(np.random.default_rng(9), 2000)
    worst = largest_changes(name, profile, X)
    print(name, profile, {k: f"{v:.2e}" for k, v in worst.items()})
    assert max(worst.values()) <= 1e-3, worst


@pytest.mark.parametrize("profile", ["trapezoid", "spline"])
def test_uniform_grid_misses_tiny_blends_the_adapted_grid_does_not(profile):
    """The issue's reproducer: a 3e-4 blend passes a 2001-sample uniform check."""
    sc = preset("paper-table3")
    pb = make(sc, "min-effort", profile, payload=8.3)
    x = np.array([[3e-4, 3e-4, 0.5, 0.5]])
    bm = pb.rigid_margins(x, 2.0, 8.3)
    assert bm.value["acceleration"][0] < -10      # |q''| peaks far above k_a
    assert bm.value["torque"][0] < 0
