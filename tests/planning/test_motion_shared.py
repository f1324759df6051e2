"""simulate() and the planning problems share the motion code (issue 22 part 2).

Poses (with the static compensation), the trajectory on the simulation grid, the hold
after T and its spacing, the holding torques and the margins come from the same
functions (flexarm.planning.motion, flexarm.planning.constraints): a design simulated
by ``simulate`` and evaluated by the planning problem gives the same samples and the
same margins, bit for bit. (The holding torques' independent references, the stiff
limit and a motion from rest, are in test_rest_holding.py.)
"""

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.planning import make
from flexarm.planning.motion import hold_spacing
from flexarm.simulation import simulate

X = np.array([0.3, 0.7, 0.3, 0.7])


@pytest.fixture(scope="module")
def case():
    sc = load_preset("paper-table3", [("model.kind", "small"), ("task.settle_time", 0.3),
                                      ("task.compensate", "static"), ("model.grid", 401)])
    pb = make(sc, "min-effort", "trapezoid", min_samples=sc.model.grid)
    return sc, pb, simulate(sc, "trapezoid", X)


def test_same_poses_samples_and_hold(case):
    sc, pb, sim = case
    qa, qb = pb.poses()
    np.testing.assert_array_equal(sim.q_start, qa)
    np.testing.assert_array_equal(sim.q_goal, qb)
    assert np.max(np.abs(qa - pb.q0)) > 1e-6            # the compensation did something
    traj = pb.trajectory(X, pb.duration)
    np.testing.assert_array_equal(sim.response.t, traj.t)
    np.testing.assert_array_equal(sim.response.q, traj.q)
    T = pb.duration
    hold = sim.response.t[sim.response.t > T * (1 + 1e-12)]
    assert hold[-1] == pytest.approx(T + 0.3, abs=1e-9)
    step = hold_spacing(T, 1.0 / (sc.model.grid - 1), sc.model.time_step)
    np.testing.assert_allclose(np.diff(hold), step, rtol=1e-9)
    assert sim.hold.to_dict() == pb.hold(sim.response, T).to_dict()


def test_same_margins_and_holding_torques(case):
    sc, pb, sim = case
    bm = pb.response_margins(X, sim.response, pb.duration)
    want = {m.name: m for m in bm.record(0)}
    for m in sim.margins:
        assert m.value == want[m.name].value, m.name
    # the problem's holding torque at the start is the first torque of the simulation,
    # which starts from the static state at the compensated start pose
    h = pb.holding_torques(pb.payload)
    np.testing.assert_allclose(sim.response.tau[0], h[0], rtol=1e-6)
