"""min-residual and min-settled-time on both flexible models (issue 10 item 2).

Each optimum is re-checked through the independent library path
(:func:`flexarm.simulation.simulate`, its own trajectory grid and hold) and its
metrics recomputed by hand from that response.
"""
import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.errors import ConfigError
from flexarm.planning import make
from flexarm.planning.api import plan
from flexarm.simulation import simulate


def physical(kind, **over):
    sets = [("model.kind", kind), ("task.settle_time", 0.3), ("links.elements", 2)]
    return cfg.load_preset("table3-physical", sets + list(over.items()))


def recheck(sc, x, T, mass):
    s = dataclasses.replace(sc, arm=sc.arm.with_payload(mass),
                            task=dataclasses.replace(sc.task, duration=T))
    res = simulate(s, "trapezoid", x, samples=2001)
    err = np.linalg.norm(res.response.tip - np.asarray(sc.task.goal), axis=1)
    return res, err


@pytest.mark.parametrize("kind", ["small", "large"])
def test_min_residual(kind):
    sc = physical(kind)
    res = plan(sc, "min-residual", "trapezoid", optimizer="random", budget=3, seed=2,
               payload=2.0)
    assert res.objective == "min-residual" and res.unit == "m"
    sim, err = recheck(sc, res.x, 2.0, 2.0)
    hold = sim.response.t >= 2.0 - 1e-12
    assert res.value == pytest.approx(err[hold].max(), rel=5e-3)
    # the best of the evaluated designs: none of the history is better
    assert res.value == pytest.approx(np.nanmin(res.history_best), rel=1e-9)
    assert res.to_dict()["residual_amplitude"] == pytest.approx(res.value)
    assert "endpoint" not in make(sc, "min-residual", "trapezoid", payload=2.0).con_names


@pytest.mark.parametrize("kind", ["small", "large"])
def test_min_settled_time(kind):
    sc = physical(kind)
    res = plan(sc, "min-settled-time", "trapezoid", optimizer="random", budget=2, seed=0,
               payload=1.5, problem_options={"time_points": 3, "time_refine": 2})
    assert res.feasible, res.reason
    T = res.duration
    ts = res.to_dict()["settling_time"]
    assert ts is not None and 0 <= ts < sc.task.settle_time
    assert res.value == pytest.approx(T + ts, abs=1e-9)
    # brute force from the independent re-simulation: inside the band from T + ts on,
    # outside just before (unless ts = 0)
    sim, err = recheck(sc, res.x, T, 1.5)
    t = sim.response.t
    band = sc.task.settle_band
    assert np.all(err[t >= T + ts + 2e-3] <= band * (1 + 1e-3))
    if ts > 2e-3:
        assert np.any(err[(t >= T) & (t <= T + ts - 2e-3)] > band * (1 - 1e-3))
    # the kinematic bound holds
    pb = make(sc, "min-settled-time", "trapezoid", payload=1.5)
    tb = pb._mt.bands(res.x)
    assert T >= max(tb.T_v[0], tb.T_A[0]) * (1 - 1e-12)


def test_min_settled_time_rigid_is_min_time():
    sc = physical("rigid")
    a = plan(sc, "min-settled-time", "trapezoid", optimizer="de", budget=200, seed=0,
             payload=1.5)
    b = plan(sc, "min-time", "trapezoid", optimizer="de", budget=200, seed=0, payload=1.5)
    assert a.value == pytest.approx(b.value, rel=1e-12)
    assert a.hold["settling_time"] == 0.0 and not a.hold["hold_simulated"]


@pytest.mark.parametrize("objective", ["min-residual", "min-settled-time"])
def test_needs_a_hold(objective):
    sc = physical("small", **{"task.settle_time": 0.0})
    with pytest.raises(ConfigError, match="task.settle_time"):
        make(sc, objective, "trapezoid", payload=1.0)


def test_cli_accepts_the_new_objectives(tmp_path):
    base = [sys.executable, "-m", "flexarm", "plan", "--preset", "table3-physical",
            "--model", "rigid", "--budget", "4", "--no-plots", "--quiet"]
    for obj in ("min-residual", "min-settled-time"):
        out = tmp_path / obj
        r = subprocess.run(base + ["--objective", obj, "--payload", "1.5", "--out", str(out)],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        d = json.loads((out / "result.json").read_text())
        assert d["objective"] == obj and d["settled"] is True
    r = subprocess.run(base + ["--objective", "min-residual", "--set", "task.settle_time=0",
                               "--out", str(tmp_path / "x")], capture_output=True, text=True)
    assert r.returncode == 2 and "task.settle_time" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "x").exists()
    r = subprocess.run(base + ["--objective", "min-settled-time", "--duration", "1",
                               "--out", str(tmp_path / "y")], capture_output=True, text=True)
    assert r.returncode == 2 and "--duration" in r.stderr
    r = subprocess.run([sys.executable, "-m", "flexarm", "plan", "--help"],
                       capture_output=True, text=True)
    assert "min-residual" in r.stdout and "min-settled-time" in r.stdout
