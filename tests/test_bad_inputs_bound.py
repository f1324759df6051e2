"""Bad inputs of ``flexarm bound`` (issue 22, part 10): each test failed before its fix."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("casadi")

from flexarm import config as cfg  # noqa: E402
from flexarm.bound import bound  # noqa: E402
from flexarm.cli import main  # noqa: E402
from flexarm.errors import ConfigError  # noqa: E402

STRONG = [("model.kind", "rigid"), ("limits.torque", [20000.0, 20000.0])]
BOUND = ["bound", "--preset", "paper-table3", "--no-plots"]


@pytest.fixture(scope="module")
def strong():
    return cfg.load_preset("paper-table3", STRONG)


# ----------------------------------------------------------------------------- 1. mass cap
def test_dlcc_at_the_mass_cap_is_unbounded_not_a_feasible_optimum(strong):
    # before: "1000 kg (feasible)", the internal cap MASS_MAX reported as the optimum
    r = bound(strong, "dlcc", intervals=20)
    assert r.unbounded and r.outcome == "unbounded"
    assert r.value == pytest.approx(1000.0, rel=1e-6)
    assert "UNBOUNDED" in r.summary() and "--mass-max" in r.summary()
    d = r.to_dict()
    assert d["status"] == "unbounded" and d["info"]["mass_max"] == 1000.0


def test_dlcc_mass_max_raises_the_cap_to_a_bounded_optimum(strong):
    r = bound(strong, "dlcc", intervals=20, mass_max=1e5)
    assert r.converged and not r.unbounded
    assert 1000.0 < r.value < 1e5
    # a constraint of the arm binds: the torque margin on the re-check is ~0
    torque = [m.value for m in r.margins if m.name == "torque"]
    assert abs(min(torque)) < 2e-2
    # a smaller cap below the optimum is unbounded at that cap
    small = bound(strong, "dlcc", intervals=20, mass_max=50.0)
    assert small.unbounded and small.value == pytest.approx(50.0, rel=1e-6)


def test_dlcc_limited_by_the_arm_is_optimal(table3):
    r = bound(table3, "dlcc", intervals=20)
    assert r.feasible and not r.unbounded and r.to_dict()["status"] == "optimal"


def test_mass_max_is_refused_for_other_objectives_and_bad_values(strong):
    with pytest.raises(ConfigError, match="--mass-max.*dlcc"):
        bound(strong, "min-time", payload=1.5, intervals=20, mass_max=10.0)
    for bad in (0.0, -1.0, float("nan"), float("inf"), 1e300):
        with pytest.raises(ConfigError, match="--mass-max"):
            bound(strong, "dlcc", intervals=20, mass_max=bad)


def test_cli_bound_reports_unbounded_and_takes_mass_max(tmp_path, capsys):
    out = tmp_path / "b"
    sets = ["--set", "limits.torque=[20000,20000]", "--model", "rigid", "--intervals", "20"]
    assert main(BOUND + ["--objective", "dlcc", *sets, "--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert "unbounded" in cap.err and "--mass-max" in cap.err
    assert "UNBOUNDED" in cap.out
    res = json.loads((out / "result.json").read_text())
    assert res["status"] == "unbounded"
    out2 = tmp_path / "b2"
    assert main(BOUND + ["--objective", "dlcc", *sets, "--mass-max", "1e5", "-q",
                         "--out", str(out2)]) == 0
    res2 = json.loads((out2 / "result.json").read_text())
    assert res2["status"] != "unbounded" and res2["payload"] > 1000.0


@pytest.mark.parametrize("args,needle", [
    (["--objective", "min-time", "--mass-max", "5"], "--mass-max = 5.0: only applies"),
    (["--objective", "dlcc", "--mass-max", "0"], "--mass-max = 0.0: must be a positive"),
    (["--objective", "dlcc", "--mass-max", "nan"], "--mass-max"),
])
def test_cli_bad_mass_max_exit_2_nothing_written(tmp_path, capsys, args, needle):
    out = tmp_path / "b"
    assert main(BOUND + args + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not out.exists()


# ----------------------------------------------------------------------------- 3. tracebacks
def test_min_time_with_goal_equal_to_start_is_a_config_error(tmp_path, capsys):
    # before: a CasADi assertion traceback (set_initial with a nan guess, T_kin = 0)
    sc = cfg.load_preset("paper-table3", [("task.goal", [1.6, 0.0])])
    with pytest.raises(ConfigError, match="task.goal.*equals task.start"):
        bound(sc, "min-time", intervals=20)
    out = tmp_path / "b"
    assert main(BOUND + ["--objective", "min-time", "--set", "task.goal=[1.6,0.0]",
                         "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "task.goal" in err and "Traceback" not in err and not out.exists()
    # dlcc of a zero-length motion stays meaningful (the static holding limit)
    assert bound(sc, "dlcc", intervals=20).feasible


# ----------------------------------------------------------------------------- 2. Ctrl-C
_RUN_MARKED = """
import sys, casadi
orig = casadi.Opti.solve
def solve(self):
    sys.stderr.write("SOLVE-STARTED\\n"); sys.stderr.flush()
    return orig(self)
casadi.Opti.solve = solve
from flexarm.cli import run
sys.argv = ["flexarm"] + sys.argv[1:]
run()
"""


def test_interrupt_bound_during_solver_setup_stops_at_once_exit_130_nothing_written(tmp_path):
    # before: CasADi noticed the SIGINT only at IPOPT's first iteration (46 s at 20,000
    # intervals, after the solver's construction), then reported "no feasible motion
    # (NonIpopt_Exception_Thrown)", wrote the result and exited 0
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    src = str(Path(__file__).resolve().parents[1] / "src")
    out = tmp_path / "b"
    p = subprocess.Popen([sys.executable, "-c", _RUN_MARKED, *BOUND, "--objective", "dlcc",
                          "--intervals", "8000", "-q", "--out", str(out)],
                         env={**os.environ, "PYTHONPATH": src}, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        for line in p.stderr:
            if "SOLVE-STARTED" in line:
                break
        time.sleep(1.0)  # inside the construction of the solver (tens of seconds)
        assert p.poll() is None
        sent = time.perf_counter()
        p.send_signal(signal.SIGINT)
        rest = p.stderr.read()
        rc = p.wait(timeout=60)
        stopped = time.perf_counter() - sent
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert rc == 130, rest
    assert stopped < 5.0  # measured 1.4-2 s on a loaded 2-core host (most of it the exit)
    assert "interrupted" in rest and "no feasible" not in rest and "Traceback" not in rest
    assert not out.exists() and not list(tmp_path.iterdir())


# ----------------------------------------------------------------------------- 6. messages
@pytest.mark.parametrize("value", ["0", "-3"])
def test_cli_max_iter_error_names_the_option(tmp_path, capsys, value):
    # before: "max_iter = 0: ...", the keyword, not the option the user typed
    out = tmp_path / "b"
    assert main(BOUND + ["--objective", "dlcc", "--max-iter", value, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"--max-iter = {value}: must be a positive integer" in err and not out.exists()
