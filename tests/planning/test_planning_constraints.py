"""Margins against direct, loop-based references; grid-refinement convergence."""
import numpy as np
import pytest
from planning_helpers import preset, random_designs

from flexarm import kinematics
from flexarm.dynamics import rigid
from flexarm.planning import CONSTRAINTS, constraint_grid, make
from flexarm.planning.constraints import order_margin


def test_constraint_grid_contains_model_grid():
    z = constraint_grid(401)
    assert z.size >= 2001
    assert np.allclose(z[:: (z.size - 1) // 400], np.linspace(0, 1, 401))


def test_margins_match_direct_computation(table3):
    rng = np.random.default_rng(1)
    X = random_designs(rng, 5)
    T, m = 1.7, 2.3
    pb = make(table3, "min-effort", "trapezoid", duration=T, payload=m)
    bm = pb.rigid_margins(X, T, m)
    lim = table3.arm.limits
    for b in range(len(X)):
        traj = pb.trajectory(X[b], T)
        tau = rigid.inverse_dynamics(table3.arm.with_payload(m), traj.q, traj.dq, traj.ddq)
        # exact kinematic peaks of eq. (4.1): |q'| = 2c|D|, |q''| = 3c|D| / min(za, 1 - zb)
        za, zb = X[b, 0::2], X[b, 1::2]
        c = 1 / (1 + zb - za)
        D = np.abs(pb.q1 - pb.q0)
        ref = {
            "velocity": 1 - max(2 * c * D / T / lim.velocity),
            "acceleration": 1 - max(3 * c * D / np.minimum(za, 1 - zb) / T**2
                                    / lim.acceleration),
            "torque": 1 - max(np.abs(tau[:, i]).max() / lim.torque[i] for i in range(2)),
            # (the rest poses' holding torque is below the motion's peak for these designs)
        }
        for k, v in ref.items():
            assert bm.value[k][b] == pytest.approx(v, abs=1e-12)
        # the reported time and joint locate the tightest sample
        recs = {r.name: r for r in bm.record(b)}
        k = int(np.argmin(np.abs(traj.t - recs["torque"].time)))
        j = recs["torque"].joint - 1
        assert abs(tau[k, j]) / lim.torque[j] == pytest.approx(1 - ref["torque"], abs=1e-12)
        th2 = traj.q[:, 1]
        d = np.min(np.minimum.reduce([np.abs(th2), np.abs(th2 - np.pi), np.abs(th2 + np.pi)]))
        s = table3.task.singularity_margin
        assert recs["singularity"].value == pytest.approx((d - s) / s, abs=1e-12)
        err = np.linalg.norm(kinematics.forward(table3.arm.lengths, traj.q[-1])
                             - np.array(table3.task.goal))
        assert recs["endpoint"].value == pytest.approx(1 - err / table3.task.tolerance, abs=1e-9)
        assert np.isposinf(recs["position"].value)      # the preset has no joint range
    assert set(bm.value) == set(CONSTRAINTS)


def test_position_and_order_margins():
    sc = preset(**{"limits.position": "[[-2.0, 0.0], [0.0, 2.0]]"})
    pb = make(sc, "min-effort", "trapezoid")
    x = np.array([[0.2, 0.8, 0.3, 0.6]])
    bm = pb.rigid_margins(x, 2.0, 0.0)
    traj = pb.trajectory(x[0], 2.0)
    lo = np.array([-2.0, 0.0])
    hi = np.array([0.0, 2.0])
    ref = np.min(np.minimum(traj.q - lo, hi - traj.q) / ((hi - lo) / 2))
    assert bm.value["position"][0] == pytest.approx(ref, abs=1e-12)
    om = order_margin(np.array([[0.2, 0.8, 0.5, 0.4]]), pb.profile)["order"]
    assert om[0][0] == pytest.approx(-0.1) and om[2][0] == 1


@pytest.mark.parametrize("name,profile", [("paper-table3", "trapezoid"),
                                          ("paper-table3", "spline"),
                                          ("paper-table2", "trapezoid"),
                                          ("paper-table2", "spline")])
def test_refining_the_grid_changes_no_margin_by_more_than_0p1_percent(name, profile):
    sc = preset(name)
    rng = np.random.default_rng(7)
    # designs over the whole box, and ones near the blend-time bounds
    X = np.vstack([random_designs(rng, 40, lo=0.02, hi=0.98),
                   random_designs(rng, 10, lo=0.02, hi=0.15)])
    for T in (sc.task.duration, 0.5 * sc.task.duration):
        coarse = make(sc, "min-effort", profile, payload=1.5)
        fine = make(sc, "min-effort", profile, payload=1.5, min_samples=8001)
        a = coarse.rigid_margins(X, T, 1.5)
        b = fine.rigid_margins(X, T, 1.5)
        for k in ("velocity", "acceleration", "torque", "singularity"):
            # 0.1 % of the limit, or of the quantity where it exceeds the limit
            scale = np.maximum(1.0, np.abs(1.0 - b.value[k]))
            diff = np.abs(a.value[k] - b.value[k]) / scale
            assert diff.max() <= 1e-3, (k, diff.max())
