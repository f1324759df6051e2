"""Holding torques at the rest poses on the flexible models (planning and simulate agree).

A flexible arm held still at a pose sags under gravity; the joint torque that holds
it is the gravity moment of the deflected links, not the rigid gravity vector. The
checks are independent of the three-sample rest simulation that computes it:
the stiff limit is the rigid gravity vector (closed form), and a quintic motion
(zero rate and acceleration at t = 0) starting from the pose needs the same torque
at its first sample, which the motion's own simulation computes.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.dynamics import rigid
from flexarm.models import get_model
from flexarm.planning.constraints import motion_margins, rest_holding_torques
from flexarm.planning.problems import joint_endpoints
from flexarm.profiles import get_profile
from flexarm.simulation import simulate


def _scenario(kind: str, stiffness: float = 1.0):
    sc = load_preset("paper-table3", [("model.kind", kind)])
    links = tuple(replace(lk, youngs_modulus=lk.youngs_modulus * stiffness,
                          shear_modulus=lk.shear_modulus * stiffness) for lk in sc.arm.links)
    arm = replace(sc.arm, links=links).with_payload(5.0, 0.0)
    return replace(sc, arm=arm)


@pytest.mark.parametrize("kind", ["small", "large"])
def test_stiff_limit_is_the_rigid_gravity_vector(kind):
    soft, stiff = _scenario(kind), _scenario(kind, 1e4)
    P = np.stack(joint_endpoints(soft))
    g = rigid.gravity(soft.arm, P)
    h_soft = rest_holding_torques(get_model(soft.model), soft.arm, P, 1e-3)
    h_stiff = rest_holding_torques(get_model(stiff.model), stiff.arm, P, 1e-3)
    np.testing.assert_allclose(h_stiff, g, rtol=2e-6, atol=1e-6)
    # the paper's arm sags enough for the difference to matter (> 0.05 % here)
    assert np.max(np.abs(h_soft - g) / np.abs(g)) > 5e-4


@pytest.mark.parametrize("kind", ["small", "large"])
def test_holding_torque_is_the_first_torque_of_a_motion_from_rest(kind):
    sc = _scenario(kind)
    q0, q1 = joint_endpoints(sc)
    sim = simulate(sc, "quintic")
    h = rest_holding_torques(get_model(sc.model), sc.arm, np.stack([q0, q1]), 1e-3)
    np.testing.assert_allclose(sim.response.tau[0], h[0], rtol=1e-7)


def test_simulate_counts_the_flexible_holding_torque():
    """simulate's torque margin is computed with the flexible holding torques (it used
    the rigid gravity vector, 0.1 % lower on the paper's arm), as the planning problem's
    (the difference only shows where a rest pose binds; the motion's own samples at
    rest carry the flexible torque too)."""
    sc = _scenario("small")
    sc = replace(sc, task=replace(sc.task, goal=(1.5, -0.3), duration=20.0))
    x = np.array([0.3, 0.7, 0.3, 0.7])
    sim = simulate(sc, "trapezoid", x)
    q0, q1 = joint_endpoints(sc)
    h = rest_holding_torques(get_model(sc.model), sc.arm, np.stack([q0, q1]), 1e-3)
    ref = motion_margins(sc, get_profile("trapezoid", 2), x, sim.response,
                         float(sc.task.duration), holding=h, poses=(q0, q1)).record(0)
    got = {m.name: m for m in sim.margins}["torque"]
    want = {m.name: m for m in ref}["torque"]
    assert got.value == pytest.approx(want.value, abs=1e-12)
    assert got.quantity == pytest.approx(want.quantity, rel=1e-12)
