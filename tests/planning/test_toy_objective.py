"""A new objective is one module plus one registry line (issue 22, part 1).

The toy objective of :mod:`toy_objective` (minimum peak joint speed at fixed T and
tip mass) is registered at run time and goes through ``plan``, ``compare`` and
``sweep`` (library and command line) with no other change to flexarm. Its values
are checked against independent references: the peak speed sampled on the
result's dense trajectory, and the mean-value bound |q1 - q0| / T of a
rest-to-rest motion.
"""

import json

import numpy as np
import pytest
import toy_objective as toy

from flexarm import config as cfg
from flexarm.cli import main
from flexarm.planning import OBJECTIVES, plan
from flexarm.planning.problems import joint_endpoints, register_objective
from flexarm.study.sweep import SweepSpec, parse_vary, run_sweep

KV = np.array([3.0, 3.0])          # paper-table3's velocity limits, rad/s


@pytest.fixture()
def registered():
    register_objective(toy.MinPeakSpeedProblem)
    yield toy.NAME
    OBJECTIVES.pop(toy.NAME)


def _check_value(res, sc):
    """The value against the samples of the dense trajectory and the mean-value bound."""
    assert res.feasible and res.status == "optimal"
    sampled = float(np.max(np.abs(res.trajectory.dq) / KV))
    assert sampled <= res.value * (1 + 1e-12)                  # the exact peak is the sup
    assert res.value == pytest.approx(sampled, rel=1e-3)
    q0, q1 = joint_endpoints(sc)
    mean_speed = float(np.max(np.abs(q1 - q0) / (sc.task.duration * KV)))
    assert res.value >= mean_speed * (1 - 1e-12)


def test_plan_takes_a_registered_objective(registered):
    sc = cfg.load_preset("paper-table3")
    res = plan(sc, registered, "trapezoid", optimizer="de", seed=0, budget=300)
    _check_value(res, sc)
    # the optimizer improved on the midpoint of the box (a design evaluated directly)
    pb = toy.MinPeakSpeedProblem(sc, res_profile(sc))
    x_mid = 0.5 * (pb.xl + pb.xu)
    F_mid, G_mid = pb.evaluate(x_mid[None])
    assert res.value < F_mid[0] or np.any(G_mid > 0)
    assert "minimum peak joint speed" in res.summary()
    with pytest.raises(ValueError, match="already registered"):
        register_objective(type("Other", (toy.MinPeakSpeedProblem,), {}))


def res_profile(sc):
    from flexarm.profiles import get_profile

    return get_profile("trapezoid", sc.arm.n_links)


def test_cli_plan_and_compare_take_it(registered, tmp_path):
    out = tmp_path / "plan"
    assert main(["plan", "--preset", "paper-table3", "--objective", registered,
                 "--optimizer", "de", "--budget", "60", "--no-plots", "-q",
                 "--out", str(out)]) == 0
    written = json.loads((out / "result.json").read_text())
    assert written["objective"] == registered and written["feasible"]
    cmp_out = tmp_path / "cmp"
    assert main(["compare", "--preset", "paper-table3", "--objective", registered,
                 "--optimizers", "de,random", "--seeds", "2", "--budget", "40", "-q",
                 "--out", str(cmp_out)]) == 0
    rows = json.loads((cmp_out / "compare.json").read_text())
    text = json.dumps(rows)
    assert '"de"' in text and '"random"' in text


def test_sweep_takes_it(registered, tmp_path):
    spec = SweepSpec(source="preset:paper-table3", varies=(parse_vary("duration=1.5,2.5"),),
                     mode="plan", objective=registered, budget=60, seed=1)
    rows = run_sweep(spec, tmp_path / "sw", plots=False)
    assert len(rows) == 2
    for r in rows:
        sc = cfg.load_preset("paper-table3", [("task.duration", r["duration"])])
        direct = plan(sc, registered, "trapezoid", optimizer="de", seed=1, budget=60)
        assert r["value"] == direct.value and r["feasible"] == direct.feasible
        _check_value(direct, sc)
    assert rows[1]["value"] < rows[0]["value"]       # a slower motion needs less speed
