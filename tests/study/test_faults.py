"""Faults on a real Dask cluster (scheduler and workers as separate processes on 127.0.0.1):
a worker killed in the middle of a sweep, and a scheduler that cannot be reached."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flexarm.study.sweep import SweepSpec, parse_vary, read_sweep_csv, run_sweep

pytest.importorskip("distributed")

SRC = str(Path(__file__).resolve().parents[2] / "src")
X = "0.25,0.75,0.3,0.7"
DURATIONS = [1.5 + 0.1 * i for i in range(14)]
SETS = [("model.kind", "small"), ("model.time_step", 5e-5)]  # ~0.3 s per point


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _wait_port(port: int, timeout: float) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    raise TimeoutError(f"scheduler not listening on {port}")


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and two single-threaded workers (no nanny: the worker is the process)."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs: list[subprocess.Popen] = []
    logs = [open(tmp_path / f"log{i}.txt", "w") for i in range(3)]  # noqa: SIM115
    try:
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", str(port), "--no-dashboard"], env=_env(), stdout=logs[0],
            stderr=subprocess.STDOUT))
        _wait_port(port, 30)
        for i in (1, 2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nworkers", "1",
                 "--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
                 "--name", f"w{i}", "--death-timeout", "60"],
                env=_env(), stdout=logs[i], stderr=subprocess.STDOUT))
        from distributed import Client

        with Client(addr, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
        yield addr, procs
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
        for f in logs:
            f.close()


def test_killed_worker_sweep_completes_with_the_same_results(cluster, tmp_path):
    addr, procs = cluster
    spec = SweepSpec(source="preset:paper-table3", sets=tuple(SETS),
                     varies=(parse_vary("duration=" + ",".join(map(str, DURATIONS))),),
                     mode="simulate", params=tuple(float(v) for v in X.split(",")))
    out = tmp_path / "sw"
    sets = [a for k, v in SETS for a in ("--set", f"{k}={v}")]
    sweep = subprocess.Popen(
        [sys.executable, "-m", "flexarm", "sweep", "--preset", "paper-table3", "--simulate",
         *sets, "--params", X, "--vary", "duration=" + ",".join(map(str, DURATIONS)),
         "--scheduler", addr, "--no-plots", "-q", "--out", str(out)],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        end = time.monotonic() + 120
        done = 0
        while time.monotonic() < end and done < 2:
            done = len(list((out / "points").glob("*/point.json"))) if out.exists() else 0
            time.sleep(0.05)
        assert 2 <= done < len(DURATIONS), "the kill must happen in the middle of the sweep"
        victim = procs[1]
        os.kill(victim.pid, signal.SIGKILL)
        victim.wait(timeout=10)
        stdout, stderr = sweep.communicate(timeout=300)
    finally:
        if sweep.poll() is None:
            sweep.kill()
            sweep.wait(timeout=10)
    assert victim.returncode == -signal.SIGKILL
    sched_log = (tmp_path / "log0.txt").read_text()
    assert "name: w1" in sched_log and "Remove worker" in sched_log  # the scheduler saw it die
    assert sweep.returncode == 0, stderr[-2000:]
    got = read_sweep_csv(out / "sweep.csv")
    assert len(got) == len(DURATIONS) and all(r["status"] == "ok" for r in got)
    # the undisturbed reference: the same sweep, serial, in this process
    ref = run_sweep(spec, tmp_path / "ref", plots=False)
    ref_csv = read_sweep_csv(tmp_path / "ref" / "sweep.csv")

    def strip(rows):
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]

    assert strip(got) == strip(ref_csv)
    assert [float(r["value"]) for r in got] == [r["value"] for r in ref]


def test_unreachable_scheduler_is_a_startup_error(tmp_path):
    port = _free_port()  # nothing listens there
    out = tmp_path / "sw"
    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "flexarm", "sweep", "--preset", "paper-table3", "--simulate",
         "--params", X, "--vary", "duration=1.5,2", "--scheduler", f"tcp://127.0.0.1:{port}",
         "--out", str(out)], env=_env(), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    err = proc.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    assert f"--scheduler = 'tcp://127.0.0.1:{port}'" in err and "no Dask scheduler" in err
    assert time.monotonic() - t0 < 60
    assert not out.exists()


@pytest.mark.parametrize("workers", ["2", "dask:2"])
def test_ctrl_c_keeps_finished_points_and_resume_completes(tmp_path, workers):
    out = tmp_path / "sw"
    sets = [a for k, v in SETS for a in ("--set", f"{k}={v}")]
    args = [sys.executable, "-m", "flexarm", "sweep", "--preset", "paper-table3", "--simulate",
            *sets, "--params", X, "--vary", "duration=" + ",".join(map(str, DURATIONS)),
            "--no-plots", "-q"]
    proc = subprocess.Popen([*args, "--workers", workers, "--out", str(out)], env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        end = time.monotonic() + 120
        done = 0
        while time.monotonic() < end and done < 2:
            done = len(list((out / "points").glob("*/point.json"))) if out.exists() else 0
            time.sleep(0.05)
        assert 2 <= done < len(DURATIONS)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 130, err[-2000:]
    assert "aborted" in err or "interrupted" in err  # click turns Ctrl-C into Abort
    kept = read_sweep_csv(out / "sweep.csv")
    assert 2 <= len(kept) < len(DURATIONS) and all(r["status"] == "ok" for r in kept)
    assert not list((out / "points").glob(".*partial*"))
    # resume runs only the rest, serially, and gives the full sweep
    res = subprocess.run([*args, "--resume", str(out)], env=_env(), capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    rows = read_sweep_csv(out / "sweep.csv")
    assert [float(r["duration"]) for r in rows] == DURATIONS
    assert {r["index"]: r["value"] for r in kept} == \
        {r["index"]: r["value"] for r in rows if r["index"] in {k["index"] for k in kept}}
