"""The optimal-control bound: closed forms, feasibility on the dense re-check, the profile
families' verified optima, convergence in N, and the bad-input paths."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("casadi")

from flexarm import config as cfg  # noqa: E402
from flexarm.arm import Arm, Limits, Link, Payload, Scenario, Task  # noqa: E402
from flexarm.bound import VIOLATION_TOL, bound  # noqa: E402
from flexarm.cli import main  # noqa: E402
from flexarm.errors import ConfigError, InfeasibleTaskError  # noqa: E402
from flexarm.planning.api import evaluate_candidate  # noqa: E402

# Verified rigid optima of paper-table3 (docs/paper_reproduction.md, sections 1-2) and their
# designs (za1, zb1, za2, zb2); each is re-evaluated below by the planning code itself.
KNOWN = {
    ("dlcc", "trapezoid"): (6.8258, (0.7212, 0.9370, 0.9204, 0.9204)),
    ("dlcc", "spline"): (7.1632, (0.5176, 0.9486, 0.9219, 0.9833)),
    ("min-time", "trapezoid"): (0.81535, (0.4695, 0.5878, 0.4359, 0.4359)),
    ("min-time", "spline"): (0.68672, (0.4458, 0.5837, 0.4463, 0.4804)),
}


@pytest.fixture(scope="module")
def table3() -> Scenario:
    return cfg.load_preset("paper-table3")


def _one_link(gravity: float = 0.0, kv: float = 100.0, ka: float = 1e3,
              tau: float = 50.0, duration: float = 1.0) -> Scenario:
    """A one-link arm (uniform rod, 1 m, 7.5 kg) turning 90 degrees in a horizontal plane."""
    link = Link(length=1.0, area=2.5e-3, density=3000.0, second_moment=5.2e-7,
                youngs_modulus=3e10, shear_modulus=1.6e10)
    arm = Arm(links=(link,), limits=Limits(velocity=(kv,), acceleration=(ka,), torque=(tau,)),
              payload=Payload(0.0, 0.0), gravity=gravity, name="one-link")
    return Scenario(arm=arm, task=Task(start=(1.0, 0.0), goal=(0.0, 1.0), duration=duration))


# ----------------------------------------------------------------------------- closed forms
def test_min_time_torque_limited_one_link_is_bang_bang():
    """No gravity, only the torque binds: T* = 2 sqrt(D J / tau_max), J = (m_l/3 + m) l^2."""
    sc = _one_link()
    mass = 2.0
    J = (7.5 / 3.0 + mass) * 1.0
    T_exact = 2.0 * math.sqrt(0.5 * math.pi * J / 50.0)
    r = bound(sc, "min-time", payload=mass, intervals=50)
    assert r.feasible
    assert r.value >= T_exact * (1 - 1e-9)          # a feasible motion cannot beat it
    assert r.value == pytest.approx(T_exact, rel=1e-3)


def test_min_time_kinematic_two_link_is_bang_coast_bang(table3):
    """No gravity, huge torque limit: T* is the slowest joint's bang-coast-bang time."""
    arm = replace(table3.arm, gravity=0.0,
                  limits=replace(table3.arm.limits, torque=(1e6, 1e6)))
    sc = replace(table3, arm=arm)
    r = bound(sc, "min-time", payload=0.0, intervals=100)
    d = np.abs(r.q_goal - r.q_start)
    kv, ka = 3.0, 10.0
    T_exact = float(np.max(np.where(d <= kv**2 / ka, 2 * np.sqrt(d / ka), d / kv + kv / ka)))
    assert r.feasible
    assert r.value >= T_exact * (1 - 1e-9)
    assert r.value == pytest.approx(T_exact, rel=2e-3)


def test_dlcc_one_link_closed_form():
    """No gravity, bang-bang at a = 4 D / T^2: m* = (tau T^2 / (4 D) - m_l l^2 / 3) / l^2."""
    sc = _one_link(duration=1.5)
    m_exact = 50.0 * 1.5**2 / (4 * 0.5 * math.pi) - 7.5 / 3.0
    r = bound(sc, "dlcc", intervals=50)
    assert r.feasible
    assert r.value <= m_exact * (1 + 1e-9)
    assert r.value == pytest.approx(m_exact, rel=1e-3)


# ----------------------------------------------------------------------------- paper-table3
@pytest.mark.parametrize("objective,kw", [("dlcc", {}), ("min-time", {"payload": 1.5}),
                                          ("min-effort", {"payload": 1.5})])
@pytest.mark.parametrize("elbow", [1, -1])
def test_feasible_on_ten_times_finer_recheck(table3, objective, kw, elbow):
    sc = replace(table3, task=replace(table3.task, elbow=elbow))
    r = bound(sc, objective, intervals=50, **kw)
    assert r.converged and r.feasible
    assert r.recheck_samples == 501
    assert r.max_violation <= VIOLATION_TOL
    assert all(mg.value >= -VIOLATION_TOL for mg in r.margins)
    # the re-check margins are those of the planning layer's own function
    assert {mg.name for mg in r.margins} >= {"velocity", "acceleration", "torque", "position",
                                             "singularity", "endpoint"}


def test_dlcc_bound_is_above_every_profile_optimum(table3):
    r = bound(table3, "dlcc", intervals=100)
    assert r.feasible
    for (objective, profile), (value, x) in KNOWN.items():
        if objective != "dlcc":
            continue
        # the 4-digit design sits on an active constraint: its value, not its feasibility
        cand = evaluate_candidate(table3, "dlcc", profile, np.array(x))
        assert cand.value == pytest.approx(value, abs=2e-2)
        assert r.value >= max(value, cand.value)
    # and no motion beats the static holding limit at the start (8.4190 kg, section 2.2)
    assert r.value == pytest.approx(8.4190, abs=1e-4)


def test_min_time_bound_is_below_every_profile_optimum(table3):
    r = bound(table3, "min-time", payload=1.5, intervals=100)
    assert r.feasible
    for (objective, profile), (value, x) in KNOWN.items():
        if objective != "min-time":
            continue
        cand = evaluate_candidate(table3, "min-time", profile, np.array(x), payload=1.5)
        assert cand.value == pytest.approx(value, abs=2e-3)
        assert r.value <= min(value, cand.value)


@pytest.mark.parametrize("objective,kw", [("dlcc", {}), ("min-time", {"payload": 1.5})])
def test_bound_beats_planned_profiles_on_elbow_minus_1(table3, objective, kw):
    """No verified optima on this branch: a short DE plan of each family is a feasible
    profile motion, so the bound must be at least as good."""
    from flexarm.planning.api import plan

    sc = replace(table3, task=replace(table3.task, elbow=-1))
    r = bound(sc, objective, intervals=100, **kw)
    assert r.feasible
    for profile in ("trapezoid", "spline"):
        p = plan(sc, objective, profile, optimizer="de", budget=400, seed=0, **kw)
        assert p.feasible
        assert (r.value >= p.value) if objective == "dlcc" else (r.value <= p.value)


def test_min_effort_recheck_matches_epigraph(table3):
    r = bound(table3, "min-effort", payload=1.5, intervals=100)
    assert r.feasible
    # the peak on the 10x finer grid exceeds the value at the constraint points by O(h^2)
    assert 0 <= r.info["effort_excess"] < 1e-3
    torque = next(mg for mg in r.margins if mg.name == "torque")
    assert torque.value == pytest.approx(1 - r.info["recheck_effort"], abs=1e-12)


def test_jerk_bound_holds_and_costs_time(table3):
    free = bound(table3, "min-time", payload=1.5, intervals=100)
    r = bound(table3, "min-time", payload=1.5, intervals=100, jerk=100.0)
    assert r.feasible
    h = r.duration / r.intervals
    # the re-check samples: continuous acceleration, slopes within J, zero at both ends
    ddq, t = r.response.ddq, r.response.t
    assert np.max(np.abs(np.diff(ddq, axis=0)) / np.diff(t)[:, None]) <= 100.0 * (1 + 1e-6)
    assert np.allclose(ddq[[0, -1]], 0.0, atol=1e-8)
    assert np.max(np.abs(np.diff(ddq, axis=0))) <= 100.0 * h / 10 * (1 + 1e-6)
    assert r.value > free.value


# ----------------------------------------------------------------------------- convergence
def _values(sc, objective, kw, Ns):
    return np.array([bound(sc, objective, intervals=N, **kw).value for N in Ns])


@pytest.mark.parametrize("elbow", [1, -1])
def test_converges_in_N(table3, elbow):
    sc = replace(table3, task=replace(table3.task, elbow=elbow))
    for objective, kw, digits in (("min-time", {"payload": 1.5}, 1e-4), ("dlcc", {}, 1e-3)):
        v = _values(sc, objective, kw, (50, 100, 200))
        d = np.abs(np.diff(v))
        # shrinking differences (on elbow +1 the DLCC sits on the static holding limit
        # for every N: differences at round-off level)
        assert d[1] < 0.5 * d[0] or np.max(d) < 1e-7 * v[-1]
        assert d[1] < digits * v[-1]


@pytest.mark.slow
@pytest.mark.parametrize("elbow", [1, -1])
def test_converges_in_N_to_800(table3, elbow):
    sc = replace(table3, task=replace(table3.task, elbow=elbow))
    for objective, kw in (("min-time", {"payload": 1.5}), ("dlcc", {})):
        v = _values(sc, objective, kw, (100, 200, 400, 800))
        d = np.abs(np.diff(v))
        assert np.all(d[1:] < d[:-1]) or np.max(d) < 1e-7 * v[-1]
        assert d[-1] < 5e-5 * v[-1]             # 4 significant digits


# ----------------------------------------------------------------------------- bad input
def test_payload_above_holding_limit_is_infeasible(table3):
    with pytest.raises(InfeasibleTaskError, match="holds at most 8.419"):
        bound(table3, "min-time", payload=20.0, intervals=20)


def test_torque_limit_below_static_holding(table3):
    arm = replace(table3.arm, limits=replace(table3.arm.limits, torque=(20.0, 230.0)))
    with pytest.raises(InfeasibleTaskError, match="unloaded arm cannot hold"):
        bound(replace(table3, arm=arm), "dlcc", intervals=20)


def test_duration_below_kinematic_time(table3):
    with pytest.raises(InfeasibleTaskError, match="kinematic rest-to-rest time"):
        bound(table3, "dlcc", duration=0.1, intervals=20)


@pytest.mark.parametrize("kw,key", [({"intervals": 2}, "--intervals"),
                                    ({"jerk": -1.0}, "--jerk"),
                                    ({"payload": 1.0}, "--payload"),
                                    ({"duration": -1.0}, "--duration")])
def test_bad_options(table3, kw, key):
    with pytest.raises(ConfigError, match=key):
        bound(table3, "dlcc", **kw)


def test_solver_failure_is_an_honest_infeasible_result(table3):
    r = bound(table3, "min-time", payload=1.5, intervals=50, max_iter=2)
    assert not r.converged and not r.feasible
    assert math.isnan(r.value)
    d = r.to_dict()
    assert d["feasible"] is False and d["value"] is None
    assert d["solver_status"] == "Maximum_Iterations_Exceeded"


def test_cli_writes_outputs(tmp_path):
    out = tmp_path / "b"
    rc = main(["bound", "--preset", "paper-table3", "--objective", "min-time", "--payload",
               "1.5", "--intervals", "40", "--no-plots", "-q", "--out", str(out)])
    assert rc == 0
    res = json.loads((out / "result.json").read_text())
    assert res["feasible"] and res["intervals"] == 40 and res["solver_status"] == \
        "Solve_Succeeded"
    assert res["value"] == pytest.approx(0.6406, abs=2e-3)
    assert res["recheck"]["samples"] == 401
    for name in ("summary.txt", "timeseries.csv", "nodes.csv", "config.toml"):
        assert (out / name).is_file()
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header.startswith("t,q1,q2,dq1,dq2")


@pytest.mark.parametrize("args,needle", [
    (["--payload", "20"], "holds at most"),
    (["--intervals", "1"], "--intervals"),
    (["--model", "small"], "small"),
    (["--set", "limits.torque=[10,10]"], "cannot hold"),
    (["--duration", "1"], "--duration"),
])
def test_cli_bad_input_exit_2_nothing_written(tmp_path, capsys, args, needle):
    out = tmp_path / "b"
    rc = main(["bound", "--preset", "paper-table3", "--objective", "min-time", *args,
               "--no-plots", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert needle in err and "Traceback" not in err
    assert not out.exists()
    assert not any(p.name.startswith(".b.partial") for p in tmp_path.iterdir())


def test_cli_out_checked_before_solving(tmp_path, capsys, monkeypatch):
    import flexarm.bound as fb

    monkeypatch.setattr(fb, "bound", lambda *a, **k: pytest.fail("solved before --out check"))
    blocker = tmp_path / "file"
    blocker.write_text("x")
    rc = main(["bound", "--preset", "paper-table3", "--objective", "min-time", "--payload",
               "1.5", "--no-plots", "--out", str(blocker / "sub")])
    assert rc == 2 and "--out" in capsys.readouterr().err


def test_cli_solver_failure_writes_honest_result(tmp_path, capsys):
    out = tmp_path / "b"
    rc = main(["bound", "--preset", "paper-table3", "--objective", "min-time", "--payload",
               "1.5", "--intervals", "30", "--max-iter", "2", "--no-plots", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 0
    assert "no feasible motion" in err
    assert json.loads((out / "result.json").read_text())["feasible"] is False


def test_three_link_arm_with_joint_ranges():
    """m = 3, joint ranges and per-joint torque limits: feasible, and better than a short
    DE plan of the trapezoid family under the same constraints."""
    from flexarm.planning.api import plan

    links = tuple(Link(length=L, area=2e-3, density=2700.0, second_moment=1e-7,
                       youngs_modulus=7e10, shear_modulus=2.6e10) for L in (0.7, 0.5, 0.3))
    lim = Limits(velocity=(3.0,) * 3, acceleration=(10.0,) * 3, torque=(150.0, 100.0, 50.0),
                 position=((-3.0, 3.0), (-2.5, 2.5), (-2.5, 2.5)))
    arm = Arm(links=links, limits=lim, payload=Payload(0.0, 0.01), name="three-link")
    sc = Scenario(arm=arm, task=Task(start=(1.2, 0.2), goal=(0.4, 0.9), duration=1.5))
    for objective, kw in (("dlcc", {}), ("min-time", {"payload": 1.0})):
        r = bound(sc, objective, intervals=60, **kw)
        assert r.feasible and r.max_violation <= VIOLATION_TOL
        p = plan(sc, objective, "trapezoid", optimizer="de", budget=300, seed=0, **kw)
        assert p.feasible
        assert (r.value >= p.value) if objective == "dlcc" else (r.value <= p.value)


def test_cli_lists_bound(capsys):
    assert main(["--help"]) == 0
    assert "bound" in capsys.readouterr().out
