"""The fused rigid strategy (kernel) gives the reference path's F and G (issue 12, target 1).

``rigid_strategy="closed-form"`` (default) evaluates DLCC and minimum time through
:mod:`flexarm.planning._rigid_kernel`; ``rigid_strategy="reference"`` is the numpy
path (``rigid.inverse_dynamics`` over (rows, N, m) arrays, ``time_bands``,
``torque_margin``) it replaces. Both must agree to 1e-9 on random designs, on edge
designs at the corners of the box and on tiny or equal blends, for both presets,
both profile families, a tip inertia affine in the mass and a non-zero payload.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.errors import ConfigError
from flexarm.planning import TipInertia, make

TOL = 1e-9


def _designs(pb, rng: np.random.Generator, n: int = 48) -> np.ndarray:
    """Random designs over the box plus edge designs (bounds, equal and tiny blends)."""
    lo, hi = pb.xl[0], pb.xu[0]
    pairs = [(lo, 0.5), (0.4, 0.4), (0.5, hi), (lo, hi), (lo, lo), (hi, hi), (0.3, 0.3 + 1e-6)]
    edge = [np.array(a + b) for a, b in itertools.product(pairs, repeat=2)]
    rand = pb.xl + rng.random((n, pb.n_var)) * (pb.xu - pb.xl)
    # designs outside the box and unsorted pairs: repair is part of evaluate
    wild = rng.uniform(-0.2, 1.2, (8, pb.n_var))
    return np.vstack([np.stack(edge), rand, wild])


def _same(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    assert np.array_equal(np.isfinite(a), np.isfinite(b))
    ok = np.isfinite(b)
    np.testing.assert_allclose(a[ok], b[ok], rtol=TOL, atol=TOL)
    np.testing.assert_array_equal(a[~ok], b[~ok])


CASES = [("paper-table3", "trapezoid"), ("paper-table3", "spline"),
         ("paper-table2", "trapezoid"), ("paper-table2", "spline")]


@pytest.mark.parametrize("preset,profile", CASES)
@pytest.mark.parametrize("inertia", [None, TipInertia(constant=2e-3, radius=0.05)])
def test_dlcc_fused_equals_reference(preset, profile, inertia):
    sc = load_preset(preset)
    rng = np.random.default_rng(12)
    fast = make(sc, "dlcc", profile, tip_inertia=inertia)
    ref = make(sc, "dlcc", profile, tip_inertia=inertia,
               problem_options={"rigid_strategy": "reference"})
    assert type(fast.strategy).__name__ == "DLCCClosedForm"
    assert type(ref.strategy).__name__ == "DLCCReference"
    X = _designs(fast, rng)
    F, G = fast.evaluate(X)
    Fr, Gr = ref.evaluate(X)
    _same(F, Fr)
    _same(G, Gr)
    assert np.any(F < 0) and np.any(G > 0)       # both feasible and infeasible rows seen


@pytest.mark.parametrize("preset,profile", CASES)
@pytest.mark.parametrize("payload", [0.0, 1.5])
def test_min_time_fused_equals_reference(preset, profile, payload):
    sc = load_preset(preset)
    rng = np.random.default_rng(13)
    inertia = TipInertia(constant=1e-3, radius=0.04)
    fast = make(sc, "min-time", profile, payload=payload, tip_inertia=inertia)
    ref = make(sc, "min-time", profile, payload=payload, tip_inertia=inertia,
               problem_options={"rigid_strategy": "reference"})
    assert type(fast.strategy).__name__ == "MinTimeClosedForm"
    X = _designs(fast, rng)
    F, G = fast.evaluate(X)
    Fr, Gr = ref.evaluate(X)
    _same(F, Fr)
    _same(G, Gr)


def test_dlcc_fused_torque_bound_at_mass_cap():
    """A short mass cap makes m_hi the cap: F and G still match (the margin at the cap)."""
    sc = load_preset("paper-table3")
    fast = make(sc, "dlcc", "trapezoid", mass_max=0.5)
    ref = make(sc, "dlcc", "trapezoid", mass_max=0.5,
               problem_options={"rigid_strategy": "reference"})
    X = _designs(fast, np.random.default_rng(14), 16)
    F, G = fast.evaluate(X)
    Fr, Gr = ref.evaluate(X)
    _same(F, Fr)
    _same(G, Gr)
    assert np.any(F == -0.5)


def test_rigid_strategy_unknown_name():
    sc = load_preset("paper-table3")
    with pytest.raises(ConfigError, match="rigid_strategy.*closed-form, reference"):
        make(sc, "dlcc", "trapezoid", problem_options={"rigid_strategy": "fast"})
