"""Evidence behind the paper-table3 default G (ERRATA item 3): with the printed
G = 1.6e6 the small-deformation arm sags more than epsilon at the goal at rest."""

import dataclasses

import numpy as np
import pytest

from flexarm import kinematics
from flexarm.config import load_preset
from flexarm.models import Trajectory, get_model


def static_tip_error(G: float, kind: str, point: str) -> float:
    sc = load_preset("paper-table3", [("links.shear_modulus", G)])
    q = kinematics.inverse(sc.arm.lengths, getattr(sc.task, point), sc.task.elbow)
    t = np.linspace(0.0, 0.01, 11)
    qs = np.broadcast_to(q, (11, 2)).copy()
    zero = np.zeros_like(qs)
    # the preset's (paper) model options, with the model kind asked for
    model = get_model(dataclasses.replace(sc.model, kind=kind))
    resp = model.prescribed(sc.arm, Trajectory(t, qs, zero, zero))
    # the arm held still from its static equilibrium stays there
    assert np.abs(resp.tip - resp.tip[0]).max() < 1e-8
    return float(np.linalg.norm(resp.tip[-1] - np.asarray(getattr(sc.task, point))))


def test_default_is_the_value_the_evidence_supports():
    assert [lk.shear_modulus for lk in load_preset("paper-table3").arm.links] == [1.6e10] * 2


@pytest.mark.parametrize("kind", ["small", "large"])
def test_realistic_G_meets_the_tolerance_at_rest(kind):
    assert static_tip_error(1.6e10, kind, "goal") < 0.005
    assert static_tip_error(1.6e10, kind, "start") < 0.005


def test_printed_G_misses_the_goal_at_rest_on_the_small_model():
    assert static_tip_error(1.6e6, "small", "goal") > 0.02
