"""External check with toppra (issue 11 part 5).

When every joint follows the same normalized profile, the joint path is the straight line
q(s) = q0 + s (q1 - q0), and a profile design is just one time parameterization of it.
toppra computes the time-optimal parameterization of that path under the same velocity,
acceleration and torque limits (torque from flexarm's own rigid inverse dynamics), so

    min time of any such design (MinTimeProblem)  >=  toppra's time  >=  the bound,

the bound being free to leave the path.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

toppra = pytest.importorskip("toppra")
pytest.importorskip("casadi")

from flexarm import config as cfg  # noqa: E402
from flexarm.bound import bound  # noqa: E402
from flexarm.dynamics import rigid  # noqa: E402
from flexarm.planning.api import make  # noqa: E402
from flexarm.planning.problems import joint_endpoints  # noqa: E402

PAYLOAD = 1.5
# toppra constrains the path only at its grid points (collocation); on 2001 points its
# time differs from the continuous optimum by far less than this relative slack
SLACK = 2e-3


def _scenario(elbow: int):
    sc = cfg.load_preset("paper-table3")
    return replace(sc, task=replace(sc.task, elbow=elbow))


def toppra_time(sc, payload: float, n_grid: int = 2001) -> float:
    """Time-optimal parameterization of the straight joint path q0 -> q1 by TOPP-RA."""
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    q0, q1 = joint_endpoints(sc)
    path = toppra.SplineInterpolator([0.0, 1.0], np.stack([q0, q1]))
    ss = np.linspace(0.0, 1.0, 11)
    # the interpolant of two way points is the straight line itself
    assert np.allclose(path(ss), q0 + ss[:, None] * (q1 - q0), atol=1e-12)
    assert np.allclose(path(ss, 2), 0.0, atol=1e-12)
    lim = sc.arm.limits
    kv, ka, tm = (np.asarray(v, float) for v in (lim.velocity, lim.acceleration, lim.torque))
    arm = sc.arm.with_payload(payload)

    def inv_dyn(q, qd, qdd):
        return rigid.inverse_dynamics(arm, q, qd, qdd)

    cons = [constraint.JointVelocityConstraint(np.column_stack([-kv, kv])),
            constraint.JointAccelerationConstraint(np.column_stack([-ka, ka])),
            constraint.JointTorqueConstraint(inv_dyn, np.column_stack([-tm, tm]),
                                             np.zeros(kv.size))]
    inst = algo.TOPPRA(cons, path, gridpoints=np.linspace(0.0, 1.0, n_grid),
                       parametrizer="ParametrizeConstAccel")
    traj = inst.compute_trajectory(0.0, 0.0)
    assert traj is not None, "toppra found no parameterization"
    return float(traj.duration)


def straight_designs_min_time(sc, payload: float) -> tuple[float, np.ndarray]:
    """flexarm's rigid min time of trapezoid designs with (za, zb) equal on every joint.

    Brute force over a 19 x 19 grid of (za <= zb) in [0.05, 0.95]^2; returns the best time
    and the times of all feasible designs.
    """
    problem = make(sc, "min-time", "trapezoid", payload=payload)
    g = np.linspace(0.05, 0.95, 19)
    za, zb = np.meshgrid(g, g, indexing="ij")
    keep = za <= zb
    pairs = np.column_stack([za[keep], zb[keep]])
    X = np.tile(pairs, (1, sc.arm.n_links))            # (za, zb, za, zb)
    F, G = problem.evaluate(X)
    ok = np.all(G <= 0, axis=1) & np.isfinite(F)
    assert ok.sum() > 10
    return float(F[ok].min()), F[ok]


@pytest.mark.parametrize("elbow", [1, -1])
def test_profile_on_straight_path_is_no_faster_than_toppra(elbow):
    sc = _scenario(elbow)
    t_opt = toppra_time(sc, PAYLOAD)
    best, times = straight_designs_min_time(sc, PAYLOAD)
    assert np.all(times >= t_opt * (1 - SLACK))
    # a good design comes close to the time-optimal parameterization of its path
    assert best <= 1.5 * t_opt


@pytest.mark.parametrize("elbow", [1, -1])
def test_bound_is_no_slower_than_toppra(elbow):
    sc = _scenario(elbow)
    t_opt = toppra_time(sc, PAYLOAD)
    r = bound(sc, "min-time", payload=PAYLOAD, intervals=100)
    assert r.feasible
    assert r.value <= t_opt * (1 + SLACK)


def test_toppra_grid_converged():
    """toppra's time on 2001 grid points is within SLACK / 4 of that on 4001."""
    sc = _scenario(1)
    a, b = toppra_time(sc, PAYLOAD, 2001), toppra_time(sc, PAYLOAD, 4001)
    assert abs(a - b) <= SLACK / 4 * b
