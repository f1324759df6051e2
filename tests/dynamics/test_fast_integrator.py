"""The fast prescribed-motion integrator against the reference algorithm (issue 20, part 3).

Two layers, each against an independent evaluation:

* the kernels of the fast loop: the closed-form element against the generic
  density/B-matrix element (itself checked against SymPy in test_beam.py), the
  matrix-free inertia forces ``M qdd + h`` and ``M y`` against the assembled M and h
  (checked against SymPy's Lagrangian in test_flexible.py), all to rounding;
* the loop (``integrator = "fast"``, the iteration matrix kept over steps) against
  the reference loop (``integrator = "reference"``, S assembled and factored every
  step) and against a tight solution (the reference at newton_tol = 1e-13): the
  fast path must be as close to the tight solution as the reference at the default
  tolerance is.

Measured (2026-12-18, torque difference / peak torque, five runs below), fast vs
tight: 1.9e-10 (large, G = 1.6e10), 4.1e-12 (small, G = 1.6e6), 4.1e-11 (large,
G = 1.6e6, Rayleigh damping, complete kinematics, rotary inertia), 2.1e-11 (3 kg
payload, damping ratio 0.02), 2.0e-10 (adapted grid); reference vs tight: 3.4e-10,
9.5e-11, 3.0e-10, 1.8e-10, 2.1e-10. Tip positions within 2e-13 m. The tolerance
asserted below, 2e-9 of the peak, is ~10x the largest measured difference and
~1e-6 of the time-discretization error (tau vs Exudyn 0.29 % of the peak).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexarm.arm import ModelOptions
from flexarm.config import load_preset
from flexarm.dynamics import _kernels, integrate
from flexarm.dynamics.beam import element_forces, element_forces_reduced
from flexarm.dynamics.flexible import LargeModel, SmallModel, build_chain
from flexarm.errors import ConfigError
from flexarm.models import Trajectory
from flexarm.planning.constraints import profile_trajectory
from flexarm.planning.problems import joint_endpoints
from flexarm.profiles import Trapezoid, get_profile

DESIGN = np.array([0.25, 0.75, 0.25, 0.75])
#: Largest torque difference (of the peak) between the fast loop and the tight solution:
#: ~10x the largest measured (module docstring).
TAU_TOL = 2e-9


def table3(G=1.6e10, tip=None):
    sc = load_preset("paper-table3", overrides=[("links.shear_modulus", G)])
    return sc if tip is None else replace(sc, arm=sc.arm.with_payload(tip))


def motion(sc, n=401):
    q0, q1 = joint_endpoints(sc)
    return Trajectory.from_profile(Trapezoid(2), DESIGN, q0, q1, sc.task.duration, n)


# ----------------------------------------------------------------------------- kernels
@pytest.mark.parametrize("large", [0, 1])
@pytest.mark.parametrize("EA", [0.0, 7.5e7])
def test_closed_form_element_equals_generic(large, EA, rng):
    f, K = np.empty(4), np.empty((4, 4))
    fr, Kr = np.empty(4), np.empty((4, 4))
    for scale in (1e-3, 0.2, 1.0):
        for _ in range(5):
            u = rng.normal(scale=scale, size=4)
            U = element_forces(u, 0.3, EA, 1.56e4, 3.3e5, large, 0, f, K)
            Ur = element_forces_reduced(*u, 0.3, EA, 1.56e4, 3.3e5, large, fr, Kr, 1)
            assert Ur == pytest.approx(U, rel=1e-13, abs=1e-300)
            np.testing.assert_allclose(fr, f, rtol=0, atol=1e-13 * np.abs(f).max())
            np.testing.assert_allclose(Kr, K, rtol=0, atol=1e-13 * np.abs(K).max())
            np.testing.assert_array_equal(Kr, Kr.T)
            Ur0 = element_forces_reduced(*u, 0.3, EA, 1.56e4, 3.3e5, large, fr, Kr, 0)
            assert Ur0 == Ur


def _chains():
    arm = table3().arm.with_payload(2.0)
    for kin in ("complete", "paper"):
        for rot in (True, False):
            for large in (True, False):
                for shear in ("reduced", "full"):
                    opts = ModelOptions(kind="large" if large else "small", kinematics=kin,
                                        rotary_inertia=rot)
                    yield build_chain(replace(arm, payload=replace(arm.payload, inertia=0.3)),
                                      opts, large, shear_integration=shear)


def test_matrix_free_forces_equal_assembled(rng):
    """chain_forces: M qdd + h, M y, tip, potential and kinetic energy vs chain_inertia."""
    for ch in _chains():
        n = ch.n
        q = rng.normal(size=n) * 0.05
        q[: ch.m] = rng.normal(size=ch.m)
        v, a, y = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
        M, h, out = ch.inertia(q, v)
        F, FY, out2 = np.zeros(n), np.zeros(n), np.zeros(4)
        work = (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64))
        _kernels.chain_forces(q, v, a, y, ch.lk, ch.ne, ch.off, ch.rhoA, ch.rhoI, ch.sc,
                              ch.flags, F, FY, *work, out2, 1)
        ref = M @ a + h
        np.testing.assert_allclose(F, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
        np.testing.assert_allclose(FY, M @ y, rtol=0, atol=1e-13 * np.abs(M @ y).max())
        np.testing.assert_allclose(out2[:3], out[:3], rtol=1e-13)
        assert out2[3] == pytest.approx(0.5 * v @ M @ v, rel=1e-13)
        F2, out3 = np.zeros(n), np.zeros(4)
        _kernels.chain_forces(q, v, a, y[:0], ch.lk, ch.ne, ch.off, ch.rhoA, ch.rhoI, ch.sc,
                              ch.flags, F2, FY, *work, out3, 0)     # no M y, no energies
        np.testing.assert_array_equal(F2, F)
        np.testing.assert_array_equal(out3, [out2[0], out2[1], 0.0, 0.0])


def test_fast_elastic_assembly_equals_reference(rng):
    for ch in _chains():
        n = ch.n
        q = rng.normal(size=n) * 0.05
        f, K, U = ch.elastic(q)
        f2, K2 = np.zeros(n), np.zeros((n, n))
        U2 = _kernels.chain_elastic_fast(q, ch.lk, ch.ne, ch.off, ch.EA, ch.EI, ch.kGA, ch.flags,
                                         f2, K2, 1, np.zeros(4), np.zeros((4, 4)))
        assert U2 == pytest.approx(U, rel=1e-13)
        np.testing.assert_allclose(f2, f, rtol=0, atol=1e-13 * np.abs(f).max())
        np.testing.assert_allclose(K2, K, rtol=0, atol=1e-13 * np.abs(K).max())


def test_lu_inverse(rng):
    for n in (1, 3, 16):
        A = rng.normal(size=(n, n)) + 0.5 * np.eye(n)
        F, piv, AiT = A.copy(), np.empty(n, dtype=np.int64), np.empty((n, n))
        assert _kernels.lu_factor(F, piv) == 0
        _kernels.lu_inverse_t(F, piv, AiT)
        np.testing.assert_allclose(AiT.T @ A, np.eye(n), rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- the loop
CASES = {
    "large": (table3(), "large", {}),
    "small-soft": (table3(1.6e6), "small", {}),
    "large-soft-damped": (table3(1.6e6), "large",
                          dict(damping_mass=1.0, damping_stiffness=1e-3, kinematics="complete",
                               rotary_inertia=True)),
    "payload-ratio": (table3(tip=3.0), "large", dict(damping_ratio=0.02)),
    "adapted-grid": (table3(), "large", {}),
}


def _traj(name, sc):
    if name == "adapted-grid":     # the planning's output grid: uneven steps
        q0, q1 = joint_endpoints(sc)
        return profile_trajectory(get_profile("trapezoid", 2), DESIGN, q0, q1,
                                  sc.task.duration, sc.model.grid)
    return motion(sc)


def _diff(a, b):
    """(torque difference / peak, tip distance m, q_f difference / peak, energies / peak)."""
    en = max(np.abs(a.energy[k] - b.energy[k]).max() for k in b.energy)
    return (np.abs(a.tau - b.tau).max() / np.abs(b.tau).max(), np.abs(a.tip - b.tip).max(),
            np.abs(a.qf - b.qf).max() / np.abs(b.qf).max(),
            en / max(np.abs(b.energy[k]).max() for k in b.energy))


@pytest.mark.parametrize("name", list(CASES))
def test_fast_loop_matches_reference_and_tight_solution(name):
    sc, kind, opts = CASES[name]
    cls = LargeModel if kind == "large" else SmallModel
    o = replace(sc.model, kind=kind, **opts)
    traj = _traj(name, sc)
    fast = cls(options=o).prescribed(sc.arm, traj)
    ref = cls(options=o, integrator="reference").prescribed(sc.arm, traj)
    tight = cls(options=replace(o, newton_tol=1e-13),
                integrator="reference").prescribed(sc.arm, traj)
    d_fast, d_ref = _diff(fast, tight), _diff(ref, tight)
    assert d_fast[0] <= TAU_TOL and d_fast[2] <= TAU_TOL and d_fast[3] <= TAU_TOL
    assert d_fast[1] <= 1e-10                                      # m
    # as close to the tight solution as the reference, within a factor of a few
    assert d_fast[0] <= 5 * d_ref[0] + 1e-12
    assert _diff(fast, ref)[0] <= TAU_TOL
    assert fast.info["steps"] == ref.info["steps"]
    assert fast.info["factorizations"] < ref.info["factorizations"]
    assert fast.info["integrator"].endswith("fast")


def test_fast_loop_keeps_the_matrix():
    """On the bench's run S is factored at most every MAX_AGE steps, plus a few refreshes."""
    sc = table3()
    r = LargeModel(options=replace(sc.model, kind="large")).prescribed(sc.arm, motion(sc))
    steps = r.info["steps"]
    assert steps // integrate.MAX_AGE <= r.info["factorizations"] <= 1.2 * steps / integrate.MAX_AGE
    assert 2 * steps <= r.info["newton_iterations"] <= 2.5 * steps   # 4740 measured


def test_rest_is_exact_on_the_fast_loop():
    """Held at the static equilibrium, the fast loop stays there to rounding."""
    sc = table3()
    q0, _ = joint_endpoints(sc)
    t = np.linspace(0, 0.5, 101)
    hold = Trajectory(t=t, q=np.tile(q0, (101, 1)), dq=np.zeros((101, 2)),
                      ddq=np.zeros((101, 2)))
    model = LargeModel(options=replace(sc.model, kind="large"))
    r = model.prescribed(sc.arm, hold)
    qf, _ = model.static_state(sc.arm, q0)
    assert np.abs(r.qf - qf).max() < 1e-12
    np.testing.assert_allclose(r.tau, np.tile(r.tau[0], (101, 1)), atol=1e-9)


def test_integrator_name_is_checked():
    with pytest.raises(ConfigError, match="integrator"):
        LargeModel(integrator="quick")
