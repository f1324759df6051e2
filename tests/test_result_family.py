"""One result family (issue 22 part 6): plan, bound, simulate, minimize and a candidate share
value, x, feasible, a status enum, message, margins, summary() and to_dict(); from_dict()
inverts to_dict() (through JSON, as result.json)."""

import enum
import json

import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.optim import OptimizeResult, get_optimizer, minimize
from flexarm.optim.testfunctions import Rosenbrock
from flexarm.planning import PlanResult, SearchSettings, make, plan
from flexarm.planning.base import Candidate
from flexarm.results import Outcome, Result
from flexarm.simulation import SimulationResult, simulate

SHARED = ("value", "x", "feasible", "status", "message", "margins")


def _json(d):
    return json.loads(json.dumps(d))


def _num(v):
    return "nan" if v is not None and v != v else v


def _shared(r, summary=True):
    assert isinstance(r.status, enum.Enum) and isinstance(r.message, str)
    if summary:
        assert isinstance(r.summary(), str)
    return {"x": None if r.x is None else np.asarray(r.x).tolist(),
            "feasible": r.feasible, "status": r.status, "message": r.message,
            "margins": [(m.name, _num(m.value), _num(m.time), m.joint, _num(m.quantity))
                        for m in r.margins],
            **({"value": _num(r.value)} if summary else {})}


@pytest.fixture(scope="module")
def sc():
    return cfg.load_preset("paper-table3")


def test_plan_result_round_trip(sc):
    res = plan(sc, "dlcc", "trapezoid", search=SearchSettings(budget=60))
    assert isinstance(res, Result) and res.status is Outcome.OPTIMAL and res.status == "optimal"
    d = _json(res.to_dict())
    assert d["status"] == "optimal"
    back = PlanResult.from_dict(d)
    assert back.to_dict() == res.to_dict()
    assert _shared(back) == _shared(res)
    assert back.summary() == res.summary()


def test_candidate_round_trip(sc):
    pb = make(sc, "dlcc", "trapezoid")
    cand = pb.candidate(np.array([0.3, 0.7, 0.25, 0.75]))
    assert isinstance(cand, Result) and cand.status is Outcome.FEASIBLE
    back = Candidate.from_dict(_json(cand.to_dict()))
    assert back.to_dict() == cand.to_dict() and _shared(back) == _shared(cand)


def test_optimize_result_round_trip():
    res = minimize(Rosenbrock(2), get_optimizer("de"), budget=300, seed=1)
    assert isinstance(res, Result) and res.value == res.fun and res.margins == ()
    back = OptimizeResult.from_dict(_json(res.to_dict()))
    assert back.to_dict() == res.to_dict() and _shared(back) == _shared(res)


def test_simulation_result_round_trip(sc):
    sim = simulate(sc, "trapezoid", [0.3, 0.7, 0.25, 0.75])
    assert isinstance(sim, Result)
    tmax = np.asarray(sc.arm.limits.torque, float)
    assert sim.value == pytest.approx(float(np.max(np.abs(sim.response.tau) / tmax)), rel=0)
    back = SimulationResult.from_dict(_json(sim.to_dict()))
    # the restored result has no response: its value and summary need the time series
    assert _shared(back, summary=False) == _shared(sim, summary=False)
    assert back.response is None
    assert back.duration == sim.duration and back.scenario == sim.scenario


def test_bound_result_shares_the_fields(sc):
    from flexarm.bound import bound

    b = bound(sc, "dlcc", intervals=20)
    assert b.status is Outcome.OPTIMAL and b.status == b.to_dict()["status"]
    assert b.x.shape == (21, 2) and b.message.startswith("IPOPT: ")
    assert all(hasattr(b, k) for k in SHARED) and isinstance(b.summary(), str)
