"""task.compensate = "static" in the planning problems and simulate() (issue 10 item 5)."""
import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.models import get_model
from flexarm.planning import make
from flexarm.planning.compensate import static_tip
from flexarm.simulation import simulate

X = np.array([0.3, 0.7, 0.25, 0.75])


def scenario(kind, G=1.6e10, comp="static"):
    return cfg.load_preset("paper-table3", [("model.kind", kind), ("links.shear_modulus", G),
                                            ("links.elements", 2), ("task.compensate", comp)])


@pytest.mark.parametrize("kind", ["small", "large"])
def test_poses_recomputed_per_mass_put_the_static_tip_on_the_points(kind):
    sc = scenario(kind)
    pb = make(sc, "dlcc", "trapezoid", problem_options={"mass_tol": 1e-2, "mass_scan": 3})
    m_star, info = pb.flexible_mass(X)
    tried = set(pb._poses)
    assert len(tried) >= 4 and 0.0 in tried            # one pose pair per mass tried
    mdl = get_model(sc.model)
    for m in sorted(tried)[:: max(1, len(tried) // 3)]:
        qa, qb = pb.poses(m)
        arm = pb.arm_with(m)
        assert np.hypot(*(static_tip(mdl, arm, qa) - sc.task.start)) < 1e-6
        assert np.hypot(*(static_tip(mdl, arm, qb) - sc.task.goal)) < 1e-6
    # the simulated arm starts from static equilibrium: its tip is on the start point
    c = pb.candidate(X)
    assert np.hypot(*(c.response.tip[0] - sc.task.start)) < 1e-6
    assert np.allclose(c.trajectory.q[0], pb.poses(c.payload)[0])
    assert "compensated_poses" in c.info


def test_rigid_unchanged():
    sc = scenario("rigid")
    pb = make(sc, "dlcc", "trapezoid")
    assert pb.poses(3.0) == (pb.q0, pb.q1)
    ref = make(scenario("rigid", comp="none"), "dlcc", "trapezoid")
    assert pb.evaluate(X[None])[0][0] == ref.evaluate(X[None])[0][0]


def test_printed_G_no_longer_infeasible_at_rest():
    sag = make(scenario("small", 1.6e6, "none"), "min-time", "trapezoid", payload=1.5)
    comp = make(scenario("small", 1.6e6), "min-time", "trapezoid", payload=1.5)
    assert sag.static_goal_error() > sag.scenario.task.tolerance
    assert comp.static_goal_error() < 1e-6


def test_simulate_compensated():
    sc = scenario("small", 1.6e6)
    res = simulate(sc, "trapezoid", X, samples=201)
    assert np.hypot(*(res.response.tip[0] - sc.task.start)) < 1e-6
    assert res.to_dict()["compensation"]["tip_error_goal"] < 1e-6


def test_plan_reports_the_compensation():
    from flexarm.planning.api import plan

    sc = scenario("small")
    res = plan(sc, "min-time", "trapezoid", optimizer="random", budget=1, payload=1.5)
    comp = res.to_dict()["info"]["compensated_poses"]
    assert np.allclose(np.array(comp["q_goal"]) - np.array(comp["correction_goal"]),
                       make(sc, "min-time", "trapezoid", payload=1.5).q1)
    assert "static deflection compensation" in res.summary()
    # the motion ends at the compensated goal pose
    assert np.allclose(res.trajectory.q[-1], comp["q_goal"])


def test_min_time_kinematic_bound_on_the_compensated_motion():
    """When the kinematic bound binds, T* is the exact bound of the motion actually run
    (between the compensated poses): its acceleration margin is 0, not slack or < 0."""
    sc = cfg.load_preset("table3-physical", [("model.kind", "small"), ("links.elements", 2),
                                             ("task.compensate", "static"),
                                             ("task.settle_time", 0.2)])
    pb = make(sc, "min-time", "trapezoid", payload=1.5)
    c = pb.candidate(np.array([0.3999, 0.6956, 0.3492, 0.6259]))
    mg = {m.name: m for m in c.margins}
    assert c.feasible and c.info["binding"] == "kinematic"
    assert mg["acceleration"].value == pytest.approx(0.0, abs=1e-9)
    assert mg["velocity"].value > 0
    assert np.allclose(c.trajectory.q[0], pb.poses()[0])
