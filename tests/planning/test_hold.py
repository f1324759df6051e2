"""The hold after arrival in planning and simulate() (issue 10 item 1).

References are independent of the code under test: the margins and metrics are
recomputed by hand from a raw model response whose hold is sampled 10x finer
than the planner's.
"""
import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.models import Trajectory, get_model
from flexarm.planning import make
from flexarm.planning.constraints import profile_trajectory
from flexarm.planning.problems import joint_endpoints
from flexarm.planning.settle import hold_trajectory
from flexarm.simulation import simulate

X = np.array([0.6430, 0.9078, 0.6766, 0.6768])   # Table-4 DLCC trapezoid optimum, large


def physical(kind, **over):
    sets = [("model.kind", kind), ("task.settle_time", 0.3), ("links.elements", 2)]
    sets += list(over.items())
    return cfg.load_preset("table3-physical", sets)


def fine_reference(sc, x, T, mass, factor=10):
    """Raw response of the motion plus a hold sampled ``factor`` x finer, by hand."""
    from flexarm.profiles import get_profile

    prof = get_profile("trapezoid", 2)
    q0, q1 = joint_endpoints(sc)
    traj = profile_trajectory(prof, x, q0, q1, T, 2001)
    h = T / 2000 / factor
    full, phase = hold_trajectory(traj, sc.task.settle_time, spacing=h)
    arm = sc.arm.with_payload(mass)
    return get_model(sc.model).prescribed(arm, full), phase


@pytest.mark.parametrize("kind", ["small", "large"])
def test_hold_margins_against_a_10x_finer_hold(kind):
    sc = physical(kind)
    mass, T = 3.0, sc.task.duration
    pb = make(sc, "min-effort", "trapezoid", payload=mass)
    resp = pb.simulate(X, T, mass)
    assert resp.t[-1] == pytest.approx(T + sc.task.settle_time)
    bm = pb.response_margins(X, resp, T, mass)
    ref, _ = fine_reference(sc, X, T, mass)
    goal = np.asarray(sc.task.goal)
    err = np.linalg.norm(ref.tip - goal, axis=1)
    hold = ref.t >= T - 1e-12
    # end point: worst over [T, T + S] of eps - |X_tip - X_goal|, normalized by eps
    ep_ref = 1 - err[hold].max() / sc.task.tolerance
    assert bm.value["endpoint"][0] == pytest.approx(ep_ref, abs=2e-3)
    assert bm.time["endpoint"][0] > T           # the worst point is in the hold here
    # paper's check at t = T only would be far looser: the hold matters
    assert ep_ref < 1 - err[np.argmin(np.abs(ref.t - T))] / sc.task.tolerance - 0.05
    # torque: the motors hold the swinging arm; the hold's peak is part of the margin
    tmax = np.asarray(sc.arm.limits.torque)
    tq_ref = 1 - np.max(np.abs(ref.tau) / tmax)
    assert bm.value["torque"][0] == pytest.approx(tq_ref, abs=2e-3)
    hold_only = 1 - np.max(np.abs(ref.tau[hold]) / tmax)
    assert bm.value["torque"][0] <= hold_only + 2e-3
    # hold metrics: residual amplitude and the settling time by brute force
    hm = pb.hold(resp, T)
    assert hm.residual_amplitude == pytest.approx(err[hold].max(), rel=2e-3)
    band = sc.task.settle_band
    out = np.flatnonzero(err[hold] > band)
    if out.size == 0:
        assert hm.settling_time == 0.0
    elif out[-1] == hold.sum() - 1:
        assert hm.settling_time is None and not hm.settled
    else:
        assert hm.settling_time == pytest.approx(ref.t[hold][out[-1]] - T, abs=2e-3)


def test_no_hold_is_the_paper_check_at_T():
    sc = physical("small", **{"task.settle_time": 0.0})
    pb = make(sc, "min-effort", "trapezoid", payload=3.0)
    resp = pb.simulate(X, 2.0, 3.0)
    assert resp.t[-1] == pytest.approx(2.0)
    bm = pb.response_margins(X, resp, 2.0, 3.0)
    e = np.linalg.norm(resp.tip[-1] - np.asarray(sc.task.goal))
    assert bm.value["endpoint"][0] == pytest.approx(1 - e / sc.task.tolerance, abs=1e-12)
    assert pb.hold(resp, 2.0) is None


def test_rigid_settles_trivially_nothing_simulated():
    sc = physical("rigid")
    pb = make(sc, "dlcc", "trapezoid")
    assert pb.settle_time == 0.0
    c = pb.candidate(X)
    assert c.trajectory.t[-1] == pytest.approx(2.0)       # no hold simulated
    assert c.info["hold"] == {"residual_amplitude": 0.0, "settling_time": 0.0,
                              "settled": True, "settle_band": 0.02, "settle_window": 0.3,
                              "hold_simulated": False}


def test_simulate_covers_the_hold_with_metrics():
    sc = physical("small", **{"payload.mass": 3.0})
    res = simulate(sc, "trapezoid", X, samples=401)
    T, S = sc.task.duration, sc.task.settle_time
    assert res.response.t[-1] == pytest.approx(T + S)
    assert set(res.phase[res.response.t > T + 1e-9]) == {"hold"}
    assert set(res.phase[res.response.t <= T]) == {"move"}
    err = np.linalg.norm(res.response.tip - np.asarray(sc.task.goal), axis=1)
    hold = res.response.t >= T - 1e-12
    assert res.hold.residual_amplitude == pytest.approx(err[hold].max())
    ep = {m.name: m for m in res.margins}["endpoint"]
    assert ep.value == pytest.approx(1 - err[hold].max() / sc.task.tolerance)
    d = res.to_dict()
    assert d["residual_amplitude"] == res.hold.residual_amplitude
    assert d["settled"] == res.hold.settled
    assert "residual amplitude" in res.summary()
    # tip error at T is the sample at T, not at the end of the hold
    k = np.argmin(np.abs(res.response.t - T))
    assert res.tip_error_final == pytest.approx(err[k])


def test_hold_trajectory_rests_at_the_goal():
    t = np.linspace(0, 1, 11)
    q = np.column_stack([t, 2 * t])
    traj = Trajectory(t=t, q=q, dq=np.ones_like(q), ddq=np.zeros_like(q))
    full, phase = hold_trajectory(traj, 0.35, spacing=0.1)
    assert full.t[-1] == pytest.approx(1.35)
    assert np.all(full.q[11:] == q[-1]) and np.all(full.dq[11:] == 0)
    assert list(phase).count("hold") == 4


def test_plan_result_json_and_files(tmp_path):
    from flexarm.planning.api import plan
    from flexarm.report.outputs import write_plan

    sc = physical("small")
    res = plan(sc, "min-residual", "trapezoid", optimizer="random", budget=2, seed=1,
               payload=1.0)
    d = res.to_dict()
    for k in ("residual_amplitude", "settling_time", "settled"):
        assert k in d
    assert d["residual_amplitude"] == pytest.approx(res.value)
    write_plan(tmp_path, res, plots=True)
    head = (tmp_path / "timeseries.csv").read_text().splitlines()
    cols = head[0].split(",")
    assert cols[-2:] == ["tip_error", "phase"]
    assert head[-1].endswith(",hold") and head[1].endswith(",move")
    t_end = float(head[-1].split(",")[0])
    assert t_end == pytest.approx(res.duration + sc.task.settle_time)
    assert (tmp_path / "tip_error.png").is_file()
    assert "residual amplitude" in (tmp_path / "summary.txt").read_text()
    # the CSV still reads as a numeric table (e.g. for --torques replay)
    from flexarm import io
    header, data = io.read_timeseries(tmp_path / "timeseries.csv")
    assert "phase" not in header and data.shape[1] == len(header)
    err = data[:, header.index("tip_error")]
    xy = data[:, [header.index("tip_x"), header.index("tip_z")]]
    assert np.allclose(err, np.linalg.norm(xy - np.asarray(sc.task.goal), axis=1), atol=1e-9)

