"""The flexible bound end to end on a coarse problem (N = 8, 50 ms steps, 2 elements).

The NLP's discrete dynamics are the simulator's: re-simulating the optimal joint motion at
the NLP's steps reproduces its torques, tip and flexible coordinates to the solver
tolerances. At 50 ms steps the standard simulation (finer samples) finds the torque limit
violated between the steps: the result says so (``feasible`` False), it does not hide it.
"""

import math

import pytest

pytest.importorskip("casadi")

from flexarm import config as cfg  # noqa: E402
from flexarm.bound.flexible import FlexibleSettings  # noqa: E402
from flexarm.bound.flexible_api import flexible_bound  # noqa: E402
from flexarm.errors import ConfigError  # noqa: E402


@pytest.fixture(scope="module")
def coarse():
    sc = cfg.load_preset("paper-table3", [("model.kind", "small"), ("links.elements", 2),
                                          ("model.time_step", 0.05)])
    return flexible_bound(sc, "dlcc", settings=FlexibleSettings(intervals=8))


def test_same_step_resimulation_equals_the_nlp(coarse):
    assert coarse.converged
    same = coarse.verification["same_steps"]
    assert same["torque"] <= 1e-8 and same["tip"] <= 1e-8 and same["qf"] <= 1e-7
    # the rigid bound of the same task carries at most the static holding limit
    assert 0 < coarse.value <= 8.4191


def test_coarse_steps_are_reported_infeasible_not_hidden(coarse):
    v = coarse.violations()
    assert set(v) == {"torque"} and v["torque"] > 1e-3
    assert not coarse.feasible and coarse.outcome == "infeasible"
    d = coarse.to_dict()
    assert d["feasible"] is False and d["verification"]["standard"]["violations"] == v
    # the largest mass the motion carries in the standard simulation is below the NLP's
    assert math.isfinite(coarse.resimulated_value) and coarse.resimulated_value < coarse.value
    assert "NOT feasible" in coarse.summary()


@pytest.mark.parametrize(("sets", "objective", "match"), [
    ([("task.compensate", "static")], "dlcc", "task.compensate"),
    ([], "min-effort", "flexible bound"),
    ([("model.kind", "rigid")], "dlcc", "small or large"),
])
def test_bad_inputs(sets, objective, match):
    sc = cfg.load_preset("paper-table3", [("model.kind", "small")] + sets)
    with pytest.raises(ConfigError, match=match):
        flexible_bound(sc, objective)


def test_bad_settings():
    with pytest.raises(ConfigError, match="--intervals"):
        FlexibleSettings(intervals=2)
    with pytest.raises(ConfigError, match="--hessian"):
        FlexibleSettings(hessian="bfgs")
