"""Every registered optimizer behind ``flexarm plan`` on the rigid DLCC problem of paper-table3.

Each run's ``result.json`` is re-checked independently of the planning problem: the
returned design vector is turned into a joint motion on a grid ten times finer than the
problem's constraint grid, and the rigid inverse dynamics at the returned tip mass must stay
within tau_max (to 1e-3 relative), while 1 % more mass must violate it (the DLCC value is the
largest feasible mass, so the torque limit is active there).  The kinematic limits are
checked on the same grid.  ``--workers 2`` must give bit-identical design vectors to
``--workers 1`` for batch optimizers (DE via the CLI, batched HS via ``plan()``).

Budgets are small (a few hundred evaluations, about 1-3 s per run): these tests check the
wiring and the honesty of the returned value, not convergence (see docs/optimizers.md).
"""

import json

import numpy as np
import pytest

from flexarm import kinematics
from flexarm.cli import main
from flexarm.config import load_preset
from flexarm.dynamics import rigid
from flexarm.models import Trajectory
from flexarm.optim import OPTIMIZERS
from flexarm.planning import plan
from flexarm.profiles import get_profile

BUDGET = 200
FINE = 20001  # samples over [0, T]; the problem's constraint grid has 2001
# Best known rigid DLCC of paper-table3 with the trapezoid: 6.8258 kg (dense grid + polish,
# docs/optimizers.md). With 200 evaluations every optimizer lands within 10 % of it on seed 0
# (measured 6.58-6.75 kg); a value above it (+0.1 %) would mean the problem overstates m*.
BEST_KNOWN_KG = 6.8258


def _plan(tmp_path, optimizer, *extra):
    out = tmp_path / f"{optimizer}{'-'.join(extra)}"
    args = ["plan", "--preset", "paper-table3", "--objective", "dlcc", "--model", "rigid",
            "--optimizer", optimizer, "--budget", str(BUDGET), "--no-plots", "-q",
            "--out", str(out), *extra]
    code = main(args)
    assert code == 0, args
    return json.loads((out / "result.json").read_text())


def _fine_motion(x, profile="trapezoid"):
    sc = load_preset("paper-table3")
    q0 = kinematics.inverse(sc.arm.lengths, sc.task.start, sc.task.elbow)
    q1 = kinematics.inverse(sc.arm.lengths, sc.task.goal, sc.task.elbow)
    prof = get_profile(profile, sc.arm.n_links)
    return sc, Trajectory.from_profile(prof, np.asarray(x, float), q0, q1, sc.task.duration, FINE)


def _peak_torque_ratio(sc, traj, mass):
    tau = rigid.inverse_dynamics(sc.arm, traj.q, traj.dq, traj.ddq, payload_mass=mass,
                                 payload_inertia=sc.arm.payload.inertia)
    return float(np.max(np.abs(tau) / np.asarray(sc.arm.limits.torque, float)))


def test_registry_is_the_documented_one():
    assert sorted(OPTIMIZERS) == ["de", "ghs", "hs", "ihs", "random", "slsqp"]


@pytest.mark.parametrize("optimizer", sorted(OPTIMIZERS))
def test_plan_rigid_dlcc_every_optimizer(tmp_path, optimizer):
    res = _plan(tmp_path, optimizer)
    assert res["objective"] == "dlcc" and res["unit"] == "kg" and res["model"] == "rigid"
    assert res["optimizer"] == optimizer
    assert res["feasible"] is True
    assert res["nfev"] <= BUDGET
    m = res["value"]
    assert 0.9 * BEST_KNOWN_KG <= m <= BEST_KNOWN_KG * (1 + 1e-3), m
    x = np.asarray(res["x"], float)
    assert x.shape == (4,)
    assert np.all((x > 0) & (x < 1)) and x[0] <= x[1] and x[2] <= x[3]  # za <= zb repaired
    assert res["payload"] == pytest.approx(m)
    # independent re-check on a 10x finer grid
    sc, traj = _fine_motion(x)
    assert _peak_torque_ratio(sc, traj, m) <= 1 + 1e-3
    assert _peak_torque_ratio(sc, traj, 1.01 * m) > 1.0
    lim = sc.arm.limits
    assert np.max(np.abs(traj.dq) / np.asarray(lim.velocity)) <= 1 + 1e-3
    assert np.max(np.abs(traj.ddq) / np.asarray(lim.acceleration)) <= 1 + 1e-3
    # the reported history is the best-so-far mass: non-decreasing, ending at the value
    hist = np.array([np.nan if v is None else v for v in res["history_best"]], float)
    hist = hist[np.isfinite(hist)]
    assert hist.size and np.all(np.diff(hist) >= 0)
    assert hist[-1] == pytest.approx(m, rel=1e-9)


def test_workers_do_not_change_de_result(tmp_path):
    one = _plan(tmp_path, "de", "--workers", "1", "--seed", "7")
    two = _plan(tmp_path, "de", "--workers", "2", "--seed", "7")
    assert one["x"] == two["x"]
    assert one["value"] == two["value"]
    assert one["history_best"] == two["history_best"]


def test_workers_do_not_change_batched_hs(table3):
    kw = dict(optimizer="hs", seed=3, budget=120, optimizer_settings={"batch_size": 10})
    one = plan(table3, "dlcc", "trapezoid", workers=1, **kw)
    two = plan(table3, "dlcc", "trapezoid", workers=2, **kw)
    assert one.feasible and two.feasible
    np.testing.assert_array_equal(one.x, two.x)
    assert one.value == two.value
