"""Ctrl-C does what the README says (issue 9.3).

* ``plan``: every interrupt exits 130 and leaves either the complete output
  of the best point so far or no directory at all;
* ``simulate``: the compiled integrator loop reacts to SIGINT within about a
  second; a run longer than ``integrate.MAX_STEPS`` steps is refused up front.

The in-process tests inject the interrupt at a precise moment; the subprocess
tests deliver a real SIGINT to ``python -m flexarm``.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import flexarm.cli as cli_mod
from flexarm.cli import main
from flexarm.dynamics import integrate

RIGID = ["plan", "--preset", "paper-table3", "--objective", "dlcc", "--model", "rigid",
         "--no-plots", "-q"]
TEXT_OUTPUTS = {"config.toml", "result.json", "summary.txt", "timeseries.csv", "shapes.npz",
                "report.html"}
SRC = str(Path(__file__).resolve().parents[1] / "src")


def _files(d: Path) -> set[str]:
    return {p.name for p in d.iterdir() if not p.name.startswith(".")}


def _complete(d: Path, expected: set[str]) -> bool:
    """All expected files present, none partial, result.json parses."""
    if _files(d) != expected:
        return False
    json.loads((d / "result.json").read_text())
    return not [p for p in d.rglob("*") if p.name.endswith(".tmp") or "partial" in p.name]


# ----------------------------------------------------------------------------- in process
def test_interrupt_during_optimizer_exits_130_with_complete_output(tmp_path, monkeypatch,
                                                                   capsys):
    calls = []

    def progress(self, nfev, best):
        calls.append(nfev)
        if nfev >= 90:
            raise KeyboardInterrupt
        return False

    monkeypatch.setattr(cli_mod._Progress, "__call__", progress)
    out = tmp_path / "run"
    assert main(RIGID + ["--budget", "4000", "--out", str(out)]) == 130
    assert _complete(out, TEXT_OUTPUTS)
    res = json.loads((out / "result.json").read_text())
    assert res["info"]["optimizer_status"] == "INTERRUPTED" and res["nfev"] < 4000
    assert "continue with --resume" in capsys.readouterr().err
    # and the checkpoint continues the run
    monkeypatch.undo()
    assert main(RIGID + ["--budget", "200", "--resume", str(out)]) == 0


def _signal_after_defer(monkeypatch, n_signals):
    orig = cli_mod._InterruptGuard.defer

    def defer(self):
        orig(self)
        for _ in range(n_signals):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # let the handler run

    monkeypatch.setattr(cli_mod._InterruptGuard, "defer", defer)


def test_interrupt_during_final_resimulation_still_writes_everything(tmp_path, monkeypatch,
                                                                      capsys):
    _signal_after_defer(monkeypatch, 1)
    out = tmp_path / "run"
    assert main(RIGID + ["--budget", "120", "--out", str(out)]) == 130
    assert _complete(out, TEXT_OUTPUTS)
    err = capsys.readouterr().err
    assert "writing the best point so far" in err and "interrupted; best so far written" in err
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_second_interrupt_abandons_and_leaves_no_directory(tmp_path, monkeypatch):
    _signal_after_defer(monkeypatch, 2)
    out = tmp_path / "run"
    assert main(RIGID + ["--budget", "120", "--out", str(out)]) == 130
    assert not out.exists()


def test_interrupt_while_writing_leaves_no_directory(tmp_path, monkeypatch):
    import flexarm.report.outputs as outputs

    def write_plan(stage, *a, **k):
        (Path(stage) / "result.json").write_text("{")
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs, "write_plan", write_plan)
    out = tmp_path / "run"
    assert main(RIGID + ["--budget", "120", "--out", str(out)]) == 130
    assert not out.exists() and list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- subprocesses
def _popen(args, cwd):
    env = {**os.environ, "PYTHONPATH": SRC}
    return subprocess.Popen([sys.executable, "-m", "flexarm", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_sigint_to_rigid_plan_process(tmp_path):
    p = _popen(RIGID + ["--budget", "2000000", "--out", "run"], tmp_path)
    # numba's import (the fused rigid kernel) takes ~2.5 s under load: interrupt
    # once the optimizer is surely running (2e6 evaluations take > 60 s)
    time.sleep(6.0)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert _complete(tmp_path / "run", TEXT_OUTPUTS), err
    res = json.loads((tmp_path / "run" / "result.json").read_text())
    assert res["info"]["optimizer_status"] == "INTERRUPTED"


FLEX_PLAN = ["plan", "--preset", "paper-table3", "--objective", "dlcc", "--model", "small",
             "--budget", "4", "--optimizer", "random", "--opt", "batch_size=2", "-q"]


@pytest.fixture(scope="module")
def flexible_plan_compiled(tmp_path_factory):
    """The same plan run once to its end, so that the timed runs load the compiled loops from
    numba's cache: in a fresh clone the first compile takes seconds, and a SIGINT landing in
    it (inside llvmlite) once ended the process by the signal (exit -2) after printing
    "interrupted" (seen once under two xdist workers; the timed runs test the plan, not
    the compiler)."""
    d = tmp_path_factory.mktemp("warm")
    p = _popen(FLEX_PLAN + ["--out", "run"], d)
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err


@pytest.mark.parametrize("delay", [1.5, 2.5, 3.5])
def test_sigint_to_flexible_plan_at_several_moments(tmp_path, delay, flexible_plan_compiled):
    """A small flexible plan with figures takes ~4-6 s; SIGINT lands in the optimizer, the
    final re-simulation or the writing, depending on the machine: every outcome is 130 with
    the complete output, or no directory (or 0 if the run had already ended)."""
    args = FLEX_PLAN + ["--out", "run"]
    p = _popen(args, tmp_path)
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    out = tmp_path / "run"
    expected = TEXT_OUTPUTS | {"convergence.png", "deflection.png", "joints.png",
                               "tip_path.png", "torques.png"}
    assert p.returncode in (130, 0), err
    if p.returncode == 0 or out.exists():
        assert _complete(out, expected), (sorted(_files(out)), err)
    assert "Traceback" not in err
    assert [q.name for q in tmp_path.iterdir() if q.name != "run"] == []


def test_sigint_reaches_a_long_flexible_simulation_within_seconds(tmp_path):
    # 2e7 steps would take minutes; the loop must stop within ~1 s of the signal.
    args = ["simulate", "--preset", "paper-table3", "--model", "small", "--params",
            "0.25,0.75,0.25,0.75", "--no-plots", "-q"]
    # a signal during the loop's first numba compile waits for the compile (the loop then
    # stops at its first step): in a fresh clone, with the suite's other worker compiling
    # too, that took > 30 s once. A short run of the same simulation compiles the loop and
    # writes numba's cache, from which the long run loads it.
    warm = _popen(args + ["--duration", "1", "--out", "warm"], tmp_path)
    _, err = warm.communicate(timeout=600)
    assert warm.returncode == 0, err
    p = _popen(args + ["--duration", "20000", "--out", "sim"], tmp_path)
    time.sleep(4.0)  # imports and the (cached) numba compile are done by then
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        pytest.fail("SIGINT ignored by the integrator loop for 30 s")
    latency = time.perf_counter() - t0
    assert p.returncode == 130, err
    assert latency < 5.0
    assert not (tmp_path / "sim").exists()
    assert "flexarm: interrupted" in err and "Traceback" not in err


def test_short_loops_run_in_the_calling_thread_long_ones_in_a_helper(table3, monkeypatch):
    """run_loop calls a loop of at most DIRECT_WORK directly (no thread hand-over), a longer
    or unsized one in a helper thread; both give the same simulation, bit for bit."""
    import threading

    from flexarm.arm import ModelOptions
    from flexarm.dynamics.flexible import LargeModel
    from flexarm.models import Trajectory
    from flexarm.planning.problems import joint_endpoints
    from flexarm.profiles import get_profile

    seen = []

    def loop(*args):
        seen.append(threading.current_thread())
        assert args[-1].dtype == np.int64 and args[-1][0] == 0       # the abort flag

    integrate.run_loop(loop, 1.0, work=integrate.DIRECT_WORK)
    integrate.run_loop(loop, 1.0, work=integrate.DIRECT_WORK + 1)
    integrate.run_loop(loop, 1.0)
    main_thread = threading.main_thread()
    assert seen[0] is main_thread and seen[1] is not main_thread and seen[2] is not main_thread

    class Dispatcher:
        """A numba dispatcher's view: ``signatures`` is empty until the first compile."""

        def __init__(self):
            self.signatures = []

        def __call__(self, *args):
            loop(*args)
            self.signatures.append("float64(...)")

    d = Dispatcher()
    seen.clear()
    integrate.run_loop(d, 1.0, work=1)        # compiles: in the helper thread
    integrate.run_loop(d, 1.0, work=1)        # compiled: directly
    assert seen[0] is not main_thread and seen[1] is main_thread
    q0, q1 = joint_endpoints(table3)
    traj = Trajectory.from_profile(get_profile("trapezoid", 2),
                                   np.array([0.25, 0.75, 0.25, 0.75]), q0, q1, 1.0, 201)
    mdl = LargeModel(ModelOptions(kind="large", time_step=2e-3))
    mdl.prescribed(table3.arm, traj)                # the first call compiles (or loads)
    assert integrate.prescribed_loop.signatures     # the dispatcher's view run_loop reads
    direct = mdl.prescribed(table3.arm, traj)
    monkeypatch.setattr(integrate, "DIRECT_WORK", 0)
    helper = mdl.prescribed(table3.arm, traj)
    for a, b in ((direct.tau, helper.tau), (direct.tip, helper.tip), (direct.qf, helper.qf)):
        assert np.asarray(a).tobytes() == np.asarray(b).tobytes()


# ----------------------------------------------------------------------------- step limit
def test_count_steps_matches_the_loop(table3):
    from flexarm.arm import ModelOptions
    from flexarm.dynamics.flexible import SmallModel
    from flexarm.models import Trajectory
    from flexarm.planning.problems import joint_endpoints
    from flexarm.profiles import get_profile

    q0, q1 = joint_endpoints(table3)
    prof = get_profile("trapezoid", 2)
    # uneven samples, some intervals longer than the step
    for n, dt in [(301, 1e-3), (57, 2.5e-3)]:
        traj = Trajectory.from_profile(prof, np.array([0.25, 0.75, 0.25, 0.75]), q0, q1, 1.0, n)
        mdl = SmallModel(ModelOptions(kind="small", time_step=dt))
        resp = mdl.prescribed(table3.arm, traj)
        d = np.diff(traj.t)
        brute = sum(int(np.ceil(di / dt - 1e-9)) for di in d)
        assert integrate.count_steps(traj.t, dt) == resp.info["steps"] == brute


def test_too_many_steps_refused_up_front(tmp_path, capsys, monkeypatch):
    args = ["simulate", "--preset", "paper-table3", "--model", "small", "--params",
            "0.25,0.75,0.25,0.75", "--no-plots", "-q"]
    # in a subprocess with a timeout, so that a missing check fails instead of hanging
    p = _popen(args + ["--duration", "1e6", "--out", "a"], tmp_path)
    try:
        _, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        pytest.fail("a 1e9-step simulation was started instead of refused")
    err = err.strip()
    assert p.returncode == 2 and len(err.splitlines()) == 1, err
    # 2000 intervals of 500 s at 1 ms: 1e9 steps, give or take one per interval
    n = int(err.split("would need ")[1].split(" integration")[0].replace(",", ""))
    assert 10**9 <= n <= 10**9 + 2000
    assert f"{integrate.MAX_STEPS:,}" in err and not (tmp_path / "a").exists()
    # the limit is a module constant: lowering it refuses an ordinary 2 s run (2000 uniform
    # steps plus one per extra adapted-grid interval shorter than the step)
    from flexarm.config import load_preset
    from flexarm.planning.constraints import profile_trajectory
    from flexarm.planning.problems import joint_endpoints
    from flexarm.profiles import get_profile

    sc = load_preset("paper-table3")
    q0, q1 = joint_endpoints(sc)
    traj = profile_trajectory(get_profile("trapezoid", 2), [0.25, 0.75, 0.25, 0.75], q0, q1,
                              sc.task.duration, sc.model.grid)
    steps = integrate.count_steps(traj.t, sc.model.time_step)
    assert 2000 <= steps <= 2000 + traj.t.size - sc.model.grid
    monkeypatch.setattr(integrate, "MAX_STEPS", steps - 1)
    assert main(args + ["--out", str(tmp_path / "b")]) == 2
    assert f"would need {steps:,} integration steps" in capsys.readouterr().err
    monkeypatch.setattr(integrate, "MAX_STEPS", steps)
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
