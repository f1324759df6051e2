"""The free-form family planned to the rigid bound (issue 20, parts 1 and 2).

The reference is the rigid optimal-control bound (:func:`flexarm.bound.bound`, a CasADi
direct transcription solved by IPOPT, independent of the profile code): no rest-to-rest
motion under the same limits carries more, or arrives sooner, than it does (to its own
discretization), and a free-form family with enough control points comes within a small
gap of it.
"""

import numpy as np
import pytest

from flexarm.bound import bound
from flexarm.config import load_preset, parse_override
from flexarm.errors import ConfigError
from flexarm.planning import make, plan
from flexarm.planning.starts import DEFAULT_STARTS, resolve_starts
from flexarm.profiles import BSpline, Trapezoid


@pytest.fixture(scope="module")
def table3():
    return load_preset("paper-table3")


@pytest.fixture(scope="module")
def dlcc_bound(table3):
    b = bound(table3, "dlcc", intervals=100)
    assert b.feasible
    return b.value


@pytest.fixture(scope="module")
def dlcc_chain(table3):
    """The default command at K = 2, 4, 8 (S = 1, 3, 7: 2 is nested in 4 and in 8)."""
    return {K: plan(table3, "dlcc", "bspline", optimizer="slsqp", seed=0, control_points=K)
            for K in (2, 4, 8)}


def test_rigid_dlcc_K8_within_0p05_percent_of_the_bound(dlcc_chain, dlcc_bound):
    r = dlcc_chain[8]
    assert r.feasible and r.status == "optimal"
    assert [s["kind"] for s in r.info["starts"]] == list(DEFAULT_STARTS["rigid"])
    assert all(s["ok"] for s in r.info["starts"])
    gap = 1.0 - r.value / dlcc_bound
    assert gap <= 5e-4, (r.value, dlcc_bound)
    assert gap >= -1e-6          # never above the bound (beyond its discretization)
    # the inside-the-travel box of the former design vector stopped at 8.0329 kg
    assert r.value > 8.4


def test_rigid_dlcc_monotone_in_nested_K(dlcc_chain):
    v = {K: r.value for K, r in dlcc_chain.items()}
    assert v[4] >= v[2] * (1 - 1e-12) and v[8] >= v[2] * (1 - 1e-12), v
    # K = 2 has no coarser space: its continuation start is recorded as skipped
    rec = {s["kind"]: s for s in dlcc_chain[2].info["starts"]}
    assert not rec["continuation"]["ok"] and "no coarser" in rec["continuation"]["error"]


def test_optimal_motion_folds_the_elbow_beyond_the_former_box(dlcc_chain, table3):
    """The best motion swings joint 2 far off its line: more than the former box allowed
    (a quarter of its 0.25 rad travel, i.e. +-0.13 rad off the segment)."""
    r = dlcc_chain[8]
    q = r.trajectory.q
    pb = make(table3, "dlcc", "bspline", control_points=8)
    zeta = r.trajectory.t / r.trajectory.t[-1]
    line = pb.q0[1] + (pb.q1[1] - pb.q0[1]) * zeta
    assert np.abs(q[:, 1] - line).max() > 0.3


def test_a_joint_with_zero_travel_moves_when_it_pays(table3):
    """Start and goal at the same distance from the shoulder: the elbow's travel is 0.
    The DLCC optimum still folds the elbow (carrying more than with it locked)."""
    r0 = np.hypot(*table3.task.start)
    ang = np.arctan2(table3.task.start[1], table3.task.start[0]) + 0.9
    goal = [float(r0 * np.cos(ang)), float(r0 * np.sin(ang))]
    sc = load_preset("paper-table3", [parse_override(f"task.goal={goal}")])
    pb = make(sc, "dlcc", "bspline", control_points=4)
    assert abs(pb.q1[1] - pb.q0[1]) < 1e-9                  # zero travel of joint 2
    r = plan(sc, "dlcc", "bspline", optimizer="slsqp", seed=0, control_points=4,
             starts="quintic,bound")
    assert r.feasible
    assert np.abs(r.trajectory.q[:, 1] - pb.q0[1]).max() > 0.05
    # with the elbow held within 1 mrad of its angle (limits.position pins its offsets)
    q2 = float(pb.q0[1])
    held = load_preset("paper-table3", [parse_override(f"task.goal={goal}"), parse_override(
        f"limits.position=[[-10.0, 10.0], [{q2 - 1e-3}, {q2 + 1e-3}]]")])
    r_held = plan(held, "dlcc", "bspline", optimizer="slsqp", seed=0, control_points=4,
                  starts="quintic,bound")
    assert r_held.feasible
    assert np.abs(r_held.trajectory.q[:, 1] - q2).max() <= 1e-3 + 1e-12
    assert r.value > r_held.value * 1.01, (r.value, r_held.value)


def test_start_kinds_are_validated():
    prof = BSpline(2, control_points=4)
    assert resolve_starts("auto", prof, "rigid") == DEFAULT_STARTS["rigid"]
    assert resolve_starts("auto", prof, "large") == DEFAULT_STARTS["flexible"]
    assert resolve_starts("auto", Trapezoid(2), "rigid") == ()
    assert resolve_starts("none", prof, "rigid") == ()
    assert resolve_starts("bound,quintic", prof, "rigid") == ("quintic", "bound")
    with pytest.raises(ConfigError, match="comma-separated list of quintic, bound"):
        resolve_starts("bound,magic", prof, "rigid")
    with pytest.raises(ConfigError, match="free-form profile only"):
        resolve_starts("bound", Trapezoid(2), "rigid")
    with pytest.raises(ConfigError, match="start of a flexible model"):
        resolve_starts("rigid", prof, "rigid")


@pytest.mark.slow
def test_rigid_min_time_K16_within_0p2_percent_of_the_bound(table3):
    b = bound(table3, "min-time", intervals=200)
    r = plan(table3, "min-time", "bspline", optimizer="slsqp", seed=0, control_points=16)
    assert r.feasible and b.feasible
    assert r.value <= b.value * 1.002 and r.value >= b.value * (1 - 1e-5), (r.value, b.value)


def test_rigid_min_time_K8_near_the_bound(table3):
    """Reduced version of the K = 16 study: K = 8 within 1 % (measured 0.8 %)."""
    b = bound(table3, "min-time", intervals=100)
    r = plan(table3, "min-time", "bspline", optimizer="slsqp", seed=0, control_points=8)
    assert r.feasible and b.feasible
    assert b.value * (1 - 1e-5) <= r.value <= b.value * 1.01, (r.value, b.value)


@pytest.mark.slow
def test_rigid_dlcc_monotone_4_7_13_and_at_the_bound(table3, dlcc_bound):
    v = {K: plan(table3, "dlcc", "bspline", optimizer="slsqp", seed=0, control_points=K).value
         for K in (4, 7, 13)}
    assert v[7] >= v[4] * (1 - 1e-12) and v[13] >= v[7] * (1 - 1e-12), v
    assert v[13] >= dlcc_bound * (1 - 1e-5)


def test_cli_starts_option(tmp_path, capsys):
    from flexarm.cli import main

    out = tmp_path / "p"
    base = ["plan", "--preset", "paper-table3", "--objective", "dlcc", "--model", "rigid",
            "--profile", "bspline", "--control-points", "3", "--optimizer", "slsqp",
            "--no-plots", "-q"]
    assert main([*base, "--starts", "quintic,bound", "--out", str(out)]) == 0
    import json

    res = json.loads((out / "result.json").read_text())
    assert [s["kind"] for s in res["info"]["starts"]] == ["quintic", "bound"]
    assert res["feasible"] and res["param_names"][:2] == ["d1_1", "d1_2"]
    for bad, msg in ((["--starts", "quintic,nope"], "comma-separated list of quintic"),
                     (["--starts", "rigid"], "start of a flexible model"),
                     (["--profile", "trapezoid", "--starts", "bound"], "free-form profile only")):
        o = tmp_path / "bad"
        args = [a for a in base if a not in ("--control-points", "3")]
        code = main([*args, *bad, "--out", str(o)])
        err = capsys.readouterr().err
        assert code == 2 and msg in err and "Traceback" not in err, err
        assert not o.exists()


def test_bound_start_comes_from_the_registered_provider(monkeypatch):
    """The planning layer does not import the bound: its ``bound`` start is the provider of
    flexarm.providers (registered by flexarm/__init__.py). Without one the start is
    skipped and recorded; with a stub the stub's design vector is the start."""
    from flexarm import providers
    from flexarm.bound.starts import bound_start
    from flexarm.planning.starts import START_PROVIDERS, free_form_starts

    assert START_PROVIDERS is providers.START_PROVIDERS
    assert START_PROVIDERS["bound"].__module__ == "flexarm"
    pb = make(load_preset("paper-table3"), "dlcc", "bspline", control_points=4)
    np.testing.assert_array_equal(START_PROVIDERS["bound"](pb), bound_start(pb))
    monkeypatch.delitem(START_PROVIDERS, "bound")
    X0, rec = free_form_starts(pb, ["bound"], plan)
    assert X0.shape == (0, pb.n_var) and not rec[0]["ok"] and "provider" in rec[0]["error"]
    monkeypatch.setitem(START_PROVIDERS, "bound", lambda p: np.full(p.n_var, 0.01))
    X0, rec = free_form_starts(pb, ["bound"], plan)
    np.testing.assert_array_equal(X0, np.full((1, pb.n_var), 0.01))
    assert rec[0]["ok"]
