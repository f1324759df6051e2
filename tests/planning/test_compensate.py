"""Static deflection compensation (issue 10 item 5)."""

import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.models import get_model
from flexarm.planning.compensate import compensated_pose, static_tip
from flexarm.planning.problems import joint_endpoints


@pytest.mark.parametrize("kind", ["small", "large"])
@pytest.mark.parametrize("G", [1.6e10, 1.6e6])
def test_static_tip_on_the_points(kind, G):
    sc = cfg.load_preset("paper-table3", [("model.kind", kind), ("links.shear_modulus", G),
                                          ("payload.mass", 1.5)])
    mdl = get_model(sc.model)
    q0, q1 = joint_endpoints(sc)
    for q, p in ((q0, sc.task.start), (q1, sc.task.goal)):
        before = np.hypot(*(static_tip(mdl, sc.arm, q) - p))
        assert before > 1e-3                      # the uncompensated arm sags
        qc, info = compensated_pose(mdl, sc.arm, p, q)
        after = np.hypot(*(static_tip(mdl, sc.arm, qc) - p))
        assert after < 1e-6
        assert np.sign(qc[1]) == np.sign(q[1])   # same elbow branch


def test_rigid_needs_none():
    sc = cfg.load_preset("paper-table3")
    q0, _ = joint_endpoints(sc)
    qc, info = compensated_pose(get_model("rigid"), sc.arm, sc.task.start, q0)
    assert np.array_equal(qc, q0) and info["iterations"] == 0


def test_task_compensate_validated():
    with pytest.raises(cfg.ConfigError, match="task.compensate"):
        cfg.load_preset("paper-table3", [("task.compensate", "dynamic")])
    with pytest.raises(cfg.ConfigError, match="task.settle_time"):
        cfg.load_preset("paper-table3", [("task.settle_time", -1.0)])
