"""`flexarm reproduce --budget quick` end to end (the reduced-budget version of the full
paper study, which is marked slow), in the default suite at still smaller budgets."""

import csv
import json

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.report.reproduce import BUDGETS, PAPER_TABLE4, PAPER_TABLE5


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def quick_args(out):
    """The README's main job (tests/test_readme.py checks that they agree)."""
    return ["reproduce", "--budget", "quick", "--workers", "2", "--out", str(out), "--quiet"]


# The default suite runs the main job at reduced budgets on a cheaper model (2 elements,
# 4 ms step, 501 samples): every row type (18 rows over the three models, the bound, the
# Table-2 validation, the figures) and every check below. The main job itself (budget
# quick, the README's command) runs the same checks with -m slow.
REDUCED = {"rigid": 40, "flexible": 10, "effort": 30, "warm": 4}
REDUCED_SETS = ["--set", "links.elements=2", "--set", "model.time_step=0.004",
                "--set", "model.grid=501"]


@pytest.fixture(scope="module", params=["reduced", pytest.param("quick", marks=pytest.mark.slow)])
def quick(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "quick"
    if request.param == "quick":
        assert main(quick_args(out)) == 0
    else:
        with pytest.MonkeyPatch.context() as mp:
            mp.setitem(BUDGETS, "quick", REDUCED)
            assert main(quick_args(out) + REDUCED_SETS) == 0
    return out


def test_tables_hold_every_case_with_the_printed_paper_values(quick):
    t4 = [r for r in _rows(quick / "table4.csv") if r["profile"] != "bspline"]
    t5 = [r for r in _rows(quick / "table5.csv") if r["profile"] != "bspline"]
    assert len(t4) == 6 and len(t5) == 6
    for rows, paper in ((t4, PAPER_TABLE4), (t5, PAPER_TABLE5)):
        for r in rows:
            assert float(r["paper"]) == paper[(r["profile"], r["model"])]
            assert r["feasible"] == "True"
            assert np.isfinite(float(r["flexarm"]))
            assert r["difference"] != ""
    # the printed paper values, verbatim (provenance: Tables 4 and 5 of the paper)
    assert [float(r["paper"]) for r in t4] == [8.4, 6.9, 5.6, 8.4, 3.3, 2.4]
    assert [float(r["paper"]) for r in t5] == [0.8794, 0.9152, 1.5603, 1.6583, 1.7562, 2.2011]


def test_bspline_rows_and_the_bound_yardstick(quick):
    """Issue 11 part 3: K = 8 bspline rows on all three models, and every row's gap to the
    rigid optimal-control bound; no rigid row beats the bound (DLCC gap <= 0, min-time
    gap >= 0), and the rigid bspline row is closer to it than the paper's families."""
    rep = json.loads((quick / "reproduce.json").read_text())
    assert rep["bound"]["dlcc"]["feasible"] and rep["bound"]["min-time"]["feasible"]
    assert rep["bound"]["dlcc"]["value"] == pytest.approx(8.419, abs=2e-3)
    assert rep["bound"]["min-time"]["value"] == pytest.approx(0.6405, abs=2e-3)
    for table, sign in (("table4", -1), ("table5", +1)):
        rows = _rows(quick / f"{table}.csv")
        bs = [r for r in rows if r["profile"] == "bspline"]
        assert [r["model"] for r in bs] == ["rigid", "small", "large"]
        assert all(r["paper"] == "" or r["paper"] == "nan" for r in bs)
        for r in rows:
            gap = float(r["gap_to_bound_percent"])
            if r["model"] == "rigid":
                assert sign * gap >= -1e-6, r
        rigid = {r["profile"]: sign * float(r["gap_to_bound_percent"]) for r in rows
                 if r["model"] == "rigid"}
        assert rigid["bspline"] < min(rigid["trapezoid"], rigid["spline"])
    assert "gap to the rigid bound" in (quick / "report.md").read_text()


def test_physical_hold_column(quick):
    for table in ("table4", "table5"):
        for r in _rows(quick / f"{table}.csv"):
            assert r["hold_model"] == ("large" if r["model"] == "rigid" else r["model"])
            assert float(r["residual_amplitude"]) > 0
            assert r["within_eps"] in ("True", "False")
            assert (float(r["residual_amplitude"]) <= 0.02) == (r["within_eps"] == "True")
    assert "0.5 s hold: residual" in (quick / "report.md").read_text()


def test_physical_hold_against_a_hand_built_hold():
    """physical_hold() against the raw model response of the motion and its hold,
    sampled uniformly at 0.25 ms and built here by hand."""
    import dataclasses

    from flexarm import config as cfg
    from flexarm.models import Trajectory, get_model
    from flexarm.planning.api import plan
    from flexarm.planning.problems import joint_endpoints
    from flexarm.profiles import get_profile
    from flexarm.report.reproduce import physical_hold

    sc = cfg.load_preset("paper-table3", [("links.elements", 2)])
    res = plan(sc, "dlcc", "trapezoid", optimizer="random", budget=20, seed=0)
    got = physical_hold(res)
    T, S, h = res.duration, 0.5, 2.5e-4
    t = np.arange(0, round((T + S) / h) + 1) * h
    z = np.minimum(t / T, 1.0)
    q0, q1 = joint_endpoints(sc)
    q, dq, ddq = get_profile("trapezoid", 2).evaluate(res.x[None], z, q0, q1)
    move = (t <= T)[:, None]
    traj = Trajectory(t=t, q=q[0], dq=np.where(move, dq[0] / T, 0.0),
                      ddq=np.where(move, ddq[0] / T**2, 0.0))
    opts = dataclasses.replace(sc.model, kind="large", kinematics="complete",
                               rotary_inertia=True, axial_strain="none")
    resp = get_model(opts).prescribed(sc.arm.with_payload(res.payload), traj)
    err = np.linalg.norm(resp.tip - np.asarray(sc.task.goal), axis=1)
    assert got["hold_model"] == "large"
    assert got["residual_amplitude"] == pytest.approx(err[t >= T].max(), rel=2e-3)
    assert got["within_eps"] == bool(err[t >= T].max() <= 0.02)


def test_rigid_rows_respect_the_static_holding_limit(quick):
    # independent bound: the trapezoid starts at rest with zero acceleration, so joint 1
    # must hold the start pose statically: m <= (230 - 97.855) / 15.696 = 8.419 kg
    t4 = _rows(quick / "table4.csv")
    for r in t4:
        if r["model"] == "rigid":
            assert float(r["flexarm"]) <= 8.4191


def test_report_and_figures_written(quick):
    report = (quick / "report.md").read_text()
    assert "Table 4" in report and "Table 5" in report and "Table 2 validation" in report
    for name in ("table4_trapezoid_joints.png", "table4_trapezoid_torques.png",
                 "table4_trapezoid_tip_path.png", "table4_spline_deflection.png",
                 "table5_spline_convergence.png", "table2_torques.png",
                 "table2_tip_open_loop.png", "config.toml"):
        assert (quick / name).stat().st_size > 0, name
    info = json.loads((quick / "reproduce.json").read_text())
    assert info["level"] == "quick" and info["wall_s"] > 0


def test_html_report_links_every_row_to_its_case(quick):
    import re

    text = (quick / "report.html").read_text("utf-8")
    info = json.loads((quick / "reproduce.json").read_text())
    links = re.findall(r'href="(cases/[^"]+/report\.html)"', text)
    assert len(links) == len(info["table4"]) + len(info["table5"])
    for link in links:
        case = quick / link
        assert case.is_file() and (case.parent / "shapes.npz").is_file()
        res = json.loads((case.parent / "result.json").read_text())
        table, profile, model = case.parent.name.split("-")
        row = next(r for r in info[table] if (r["profile"], r["model"]) == (profile, model))
        assert res["value"] == pytest.approx(row["flexarm"], rel=1e-12)


def test_reproduce_bad_level_exits_2(tmp_path, capsys):
    assert main(["reproduce", "--budget", "huge", "--out", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()


# Best verified optima of the rigid rows (docs/paper_reproduction.md: DE from two seeds, a
# grid over the design variables, 9 Nelder-Mead polishes, re-check on 8001 samples).
VERIFIED_RIGID = {("table4", "trapezoid"): 6.8258, ("table4", "spline"): 7.1632,
                  ("table5", "trapezoid"): 0.81535, ("table5", "spline"): 0.68672}


@pytest.mark.slow
def test_full_reproduction_reaches_the_verified_rigid_optima(tmp_path):
    """The full-budget study (~20 min on 2 cores); its reduced version is `quick` above."""
    out = tmp_path / "full"
    assert main(["reproduce", "--budget", "full", "--optimizer", "de", "--quiet",
                 "--out", str(out)]) == 0
    for table in ("table4", "table5"):
        rows = _rows(out / f"{table}.csv")
        assert all(r["feasible"] == "True" for r in rows)
        for r in rows:
            if r["model"] != "rigid":
                continue
            ref = VERIFIED_RIGID[(table, r["profile"])]
            assert float(r["flexarm"]) == pytest.approx(ref, rel=1e-3)
        by = {(r["profile"], r["model"]): float(r["flexarm"]) for r in rows}
        for profile in ("trapezoid", "spline"):
            rigid, small, large = (by[(profile, m)] for m in ("rigid", "small", "large"))
            if table == "table4":       # flexibility costs payload
                assert rigid >= small and rigid >= large
            else:                       # and time
                assert rigid <= small and rigid <= large


# ------------------------------------------------------------- cases over the executor
TINY = {"rigid": 40, "flexible": 10, "effort": 30}
TINY_SETS = [("links.elements", 2), ("model.time_step", 0.004), ("model.grid", 501)]


_TINY_RUN = """
import json, sys
from flexarm.report import reproduce as rep
rep.BUDGETS["tiny"] = json.loads(sys.argv[3])
lines = []
rep.reproduce(sys.argv[1], level="tiny", workers=int(sys.argv[2]),
              overrides=[tuple(o) for o in json.loads(sys.argv[4])], echo=lines.append)
print(json.dumps(lines))
"""


def _tiny(out, workers, monkeypatch):
    """A tiny reproduce in a fresh interpreter (like the executor's worker processes: the
    exact-gradient SLSQP rows are bitwise reproducible from a fresh process, but a last-bit
    difference was once seen when the serial run shared the process of the whole suite)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", _TINY_RUN, str(out), str(workers),
                           json.dumps(TINY), json.dumps(TINY_SETS)],
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _without_wall(d):
    if isinstance(d, dict):
        return {k: _without_wall(v) for k, v in d.items()
                if k not in ("wall_s", "solve_s", "workers")}
    if isinstance(d, list):
        return [_without_wall(v) for v in d]
    return d


def test_case_jobs_in_worker_processes_give_the_serial_rows():
    """The reduced version of the next test (default suite): the rigid cases, the
    exact-gradient SLSQP bspline rows among them, and one flexible row warm-started from
    the rigid bspline optimum, each one job of ``run_job``; run one after another in one
    fresh process and over two worker processes, the plans and rows are bitwise
    identical."""
    from flexarm.config import load_preset
    from flexarm.executors import get_executor
    from flexarm.report import reproduce as rep

    base = load_preset("paper-table3", TINY_SETS)
    rigid = [c for c in rep.cases() if c.model == "rigid"]
    jobs = [rep._case_job(c, base, TINY, "de", 0, {}) for c in rigid]
    # "serial": one fresh process runs the jobs one after another (as a serial reproduce
    # started from the command line; see _tiny for why not this process)
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    one = ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("spawn"))
    serial = list(one.map(rep.run_job, jobs))
    results = {c.key: res for c, (res, _) in zip(rigid, serial, strict=True)}
    warm = [c for c in rep.cases() if c.profile == "bspline" and c.model == "small"
            and c.table == "table4"]
    wjobs = [rep._case_job(c, base, TINY, "de", 0, results) for c in warm]
    assert "x0" in wjobs[0][-1]
    serial += list(one.map(rep.run_job, wjobs))
    one.shutdown()
    ex = get_executor(2)
    try:
        par = ex.map(rep.run_job, jobs + wjobs)
    finally:
        ex.close()
    for (ra, rowa), (rb, rowb) in zip(serial, par, strict=True):
        np.testing.assert_array_equal(ra.x, rb.x)
        assert ra.value == rb.value and ra.nfev == rb.nfev
        # (json spells nan the same on both sides; nan != nan for ==)
        assert json.dumps({k: v for k, v in rowa.items() if k != "wall_s"}, default=str) == \
            json.dumps({k: v for k, v in rowb.items() if k != "wall_s"}, default=str)


@pytest.mark.slow
def test_reproduce_over_two_workers_gives_the_serial_tables(tmp_path, monkeypatch):
    """Each case is one task of the executor (two rounds: the rigid bspline rows first);
    the tables, their order and every value are those of the serial run, only the wall
    times and the order of the echo lines differ."""
    lines1 = _tiny(tmp_path / "w1", 1, monkeypatch)
    lines2 = _tiny(tmp_path / "w2", 2, monkeypatch)
    for table in ("table4", "table5"):
        a, b = _rows(tmp_path / "w1" / f"{table}.csv"), _rows(tmp_path / "w2" / f"{table}.csv")
        assert [(r["profile"], r["model"]) for r in a] == [
            (p, m) for p in ("trapezoid", "spline", "bspline") for m in ("rigid", "small", "large")]
        assert [{k: v for k, v in r.items() if k != "wall_s"} for r in a] == \
            [{k: v for k, v in r.items() if k != "wall_s"} for r in b]
    ja = json.loads((tmp_path / "w1" / "reproduce.json").read_text())
    jb = json.loads((tmp_path / "w2" / "reproduce.json").read_text())
    assert _without_wall(ja) == _without_wall(jb)
    assert (ja["workers"], jb["workers"]) == (1, 2)
    assert len(lines1) == len(lines2) == 19
    # the rigid bspline rows come first (the flexible ones start from them)
    assert all("bspline   rigid" in s for s in lines1[:2] + lines2[:2])


def test_interrupted_parallel_reproduce_leaves_nothing(tmp_path):
    """Ctrl-C while the cases run: KeyboardInterrupt propagates, no output directory."""
    from flexarm.executors import Executor
    from flexarm.report.reproduce import reproduce

    class Interrupted(Executor):
        workers = 2

        def _map(self, fn, items, on_result):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path / "out", level="quick", workers=Interrupted())
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("where", ["screening", "polish"])
def test_a_case_cut_short_by_ctrl_c_is_no_row(where, monkeypatch, tmp_path):
    """Ctrl-C inside a serial case: the plan returns its best design so far (it must, for
    ``flexarm plan``), but ``run_job`` turns that into KeyboardInterrupt, so ``reproduce``
    stops (exit 130 from the command line) instead of writing a truncated row, and the
    output directory is not created."""
    from flexarm.cli import main
    from flexarm.planning import multifidelity as mf
    from flexarm.report import reproduce as rep

    if where == "polish":
        def polish(*a, **k):
            raise KeyboardInterrupt
        monkeypatch.setattr(mf, "polish", polish)
    else:
        calls = [0]
        real = mf.ScreenProblem._evaluate

        def evaluate(self, X):
            calls[0] += 1
            if calls[0] > 3:
                raise KeyboardInterrupt
            return real(self, X)
        monkeypatch.setattr(mf.ScreenProblem, "_evaluate", evaluate)
    from flexarm.config import load_preset

    base = load_preset("paper-table3", TINY_SETS)
    case = next(c for c in rep.cases() if c.profile == "trapezoid" and c.model == "small")
    job = rep._case_job(case, base, TINY, "de", 0, {})
    # the plan itself returns normally and says it was interrupted
    seen = {}
    real_complete = rep._complete

    def complete(res):
        seen["info"] = dict(res.info)
        real_complete(res)
    monkeypatch.setattr(rep, "_complete", complete)
    with pytest.raises(KeyboardInterrupt):
        rep.run_job(job)
    assert (seen["info"].get("optimizer_status") == "INTERRUPTED"
            or seen["info"].get("polish_interrupted"))
    if where == "screening":
        return
    # from the command line: exit 130, nothing written
    monkeypatch.setitem(rep.BUDGETS, "quick", TINY)
    out = tmp_path / "out"
    assert main(["reproduce", "--budget", "quick", "--out", str(out), "--quiet",
                 "--set", "links.elements=2", "--set", "model.time_step=0.004"]) == 130
    assert not out.exists()
