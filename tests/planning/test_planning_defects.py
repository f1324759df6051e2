"""Planning-side defects of issue 9, item 4: each test failed before its fix."""
import numpy as np
import pytest
from planning_helpers import preset

from flexarm.errors import ConfigError
from flexarm.planning import make, plan


def test_dlcc_reaching_the_mass_cap_is_reported_unbounded_and_the_cap_can_be_raised():
    # before: "1000 kg (feasible)" with nothing active
    sc = preset(**{"limits.torque": "[1e9, 1e9]"})
    r = plan(sc, "dlcc", "trapezoid", budget=60, seed=1)
    assert r.status == "unbounded" and r.value == 1000.0
    assert not r.active or all(n == "order" for n in r.active)
    assert "UNBOUNDED" in r.summary() and "mass_max" in r.summary().splitlines()[0]
    assert r.to_dict()["status"] == "unbounded"
    # raising the cap gives a bounded optimum whose torque margin is zero: the static
    # holding torque bounds m below (1e9 - Q0) / Q1 (independent closed form)
    from flexarm.dynamics import rigid
    pb = make(sc, "dlcc", "trapezoid")
    Q0 = rigid.gravity(sc.arm, np.stack([pb.q0, pb.q1]), payload_mass=0.0)
    Q1 = rigid.gravity(sc.arm, np.stack([pb.q0, pb.q1]), payload_mass=1.0) - Q0
    static = np.min((1e9 - Q0) / Q1)
    r2 = plan(sc, "dlcc", "trapezoid", budget=60, seed=1, mass_max=1e12)
    assert r2.status == "optimal" and r2.feasible
    assert 1000.0 < r2.value <= static * (1 + 1e-12)
    assert abs(r2.margin("torque").value) < 1e-9
    with pytest.raises(ConfigError, match="mass_max"):
        make(sc, "dlcc", "trapezoid", mass_max=-1.0)
    with pytest.raises(ConfigError, match="--mass-max"):
        make(sc, "min-time", "trapezoid", mass_max=10.0)


def test_min_time_with_start_equal_to_goal_is_a_config_error():
    # before: "0 s" reported while T = 2 s was written everywhere
    sc = preset(**{"task.goal": "[1.6, 0.0]"})
    with pytest.raises(ConfigError, match="task.goal.*equals task.start"):
        plan(sc, "min-time", "trapezoid", budget=20)
    # DLCC of a zero-length motion stays meaningful: the static holding limit
    c = make(sc, "dlcc", "trapezoid").candidate(np.array([0.25, 0.75, 0.25, 0.75]))
    assert c.feasible and c.value == pytest.approx((230 - 97.85475) / 15.696, rel=1e-6)


def test_infeasible_summary_says_why_in_one_line():
    sc = preset()
    # 20 kg cannot even be held at the start (static torque > 230 N m)
    r = plan(sc, "min-time", "trapezoid", budget=30, payload=20.0)
    assert not r.feasible and r.status == "infeasible"
    head = r.summary().splitlines()[0]
    assert "INFEASIBLE: torque limit violated by" in head and "N m" in head
    assert r.reason in head and r.to_dict()["reason"] == r.reason


def test_infeasible_summary_names_the_static_sag():
    from flexarm.arm import ModelOptions
    from flexarm.config import load_preset
    from flexarm.models import get_model
    try:
        get_model(ModelOptions(kind="small"))
    except Exception as exc:  # pragma: no cover
        pytest.skip(f"small model unavailable: {exc}")
    sc = load_preset("paper-table3", [("links.shear_modulus", 1.6e6), ("links.elements", 2)])
    sc = type(sc)(arm=sc.arm, task=sc.task, model=ModelOptions(kind="small", grid=201))
    r = plan(sc, "min-time", "trapezoid", optimizer="random", budget=2, payload=1.5)
    assert not r.feasible
    assert "static sag at the goal" in r.summary().splitlines()[0]


def test_static_holding_torque_bounds_spline_dlcc_and_min_time():
    """Issue 9 item 1: the arm rests before and after the motion. Moving down from the
    stretched start, the spline's q''(0) < 0 lowers |tau(0+)| below the holding torque;
    without the rest poses 15 of these 400 designs claimed m* up to 8.63 kg, above the
    static limit (230 - Q0) / Q1 = 8.419 kg (closed form below)."""
    from planning_helpers import random_designs

    from flexarm.dynamics import rigid

    sc = preset(**{"task.goal": "[1.2, -1.2]"})
    pb = make(sc, "dlcc", "spline")
    Q0 = rigid.gravity(sc.arm, np.stack([pb.q0, pb.q1]), payload_mass=0.0)
    Q1 = rigid.gravity(sc.arm, np.stack([pb.q0, pb.q1]), payload_mass=1.0) - Q0
    static = float(np.min((230 - Q0) / Q1))
    assert static == pytest.approx(8.41904, rel=1e-5)
    X = random_designs(np.random.default_rng(0), 400, lo=0.001, hi=0.999)
    m_hi = pb.rigid_mass_bounds(X)["m_hi"]
    assert m_hi.max() <= static + 1e-9
    assert m_hi.max() == pytest.approx(static, rel=1e-12)     # the rest pose binds
    # min time: a payload the start pose cannot hold has no feasible T for any design
    mt = make(sc, "min-time", "spline", payload=0.5 * (static + 8.6))
    assert not mt.bands(X).feasible.any()
