"""flexarm pareto: the non-domination filter against the brute-force definition, and the
command on the rigid model."""

import csv
import dataclasses
import math

import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.cli import main
from flexarm.executors import ProcessExecutor
from flexarm.study.pareto import non_dominated, run_pareto


def _brute(t, m):
    """The definition, pair by pair."""
    n = len(t)
    out = []
    for i in range(n):
        if not (math.isfinite(t[i]) and math.isfinite(m[i])):
            out.append(False)
            continue
        dominated = False
        for j in range(n):
            if j == i or not (math.isfinite(t[j]) and math.isfinite(m[j])):
                continue
            if t[j] <= t[i] and m[j] >= m[i] and (t[j] < t[i] or m[j] > m[i]):
                dominated = True
                break
        out.append(not dominated)
    return np.array(out, dtype=bool)


def test_non_dominated_matches_brute_force(rng):
    for trial in range(400):
        n = int(rng.integers(0, 25))
        # coarse values make ties in time, in payload and in both frequent
        t = rng.integers(0, 6, n).astype(float)
        m = rng.integers(0, 6, n).astype(float)
        if trial % 3 == 0 and n:
            t[rng.integers(0, n, 2)] = np.nan
            m[rng.integers(0, n, 1)] = np.inf
        if trial % 5 == 0:
            t, m = rng.random(n), rng.random(n)
        np.testing.assert_array_equal(non_dominated(t, m), _brute(t, m), err_msg=f"{t} {m}")


def test_non_dominated_small_cases():
    assert non_dominated([1.0, 2.0], [1.0, 2.0]).tolist() == [True, True]  # a trade-off
    assert non_dominated([1.0, 2.0], [2.0, 1.0]).tolist() == [True, False]
    assert non_dominated([1.0, 1.0], [1.0, 1.0]).tolist() == [True, True]  # equal: both kept
    assert non_dominated([1.0, 1.0], [1.0, 2.0]).tolist() == [False, True]
    with pytest.raises(ValueError):
        non_dominated([1.0], [1.0, 2.0])


def test_pareto_rigid_front_and_files(tmp_path):
    out = tmp_path / "p"
    code = main(["pareto", "--preset", "paper-table3", "--model", "rigid",
                 "--payloads", "0:2:4", "--budget", "200", "--tighten", "--out", str(out), "-q"])
    assert code == 0
    rows = list(csv.DictReader((out / "pareto.csv").open()))
    assert [float(r["payload_requested"]) for r in rows] == pytest.approx([0, 2 / 3, 4 / 3, 2])
    t = np.array([float(r["min_time"]) for r in rows])
    m = np.array([float(r["payload"]) for r in rows])
    assert np.all(np.isfinite(t)) and all(r["feasible"] == "true" for r in rows)
    # a heavier payload never moves faster (up to the optimizer's tolerance) ...
    assert np.all(np.diff(t) > -1e-3)
    # ... the tightened payload is at least the requested one, and the flags are the definition
    assert np.all(m >= [float(r["payload_requested"]) for r in rows])
    assert [r["on_front"] == "true" for r in rows] == _brute(t, m).tolist()
    assert (out / "pareto.png").stat().st_size > 0 and (out / "pareto.json").is_file()


def test_pareto_identical_with_processes():
    sc = cfg.load_preset("paper-table3")
    kw = {"budget": 120, "seed": 1, "tighten": True}
    a = run_pareto(sc, ["rigid"], "trapezoid", np.array([0.0, 1.5]), **kw)
    with ProcessExecutor(2) as ex:
        b = run_pareto(sc, ["rigid"], "trapezoid", np.array([0.0, 1.5]), workers=ex, **kw)

    def strip(rows):
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]

    assert repr(strip(a)) == repr(strip(b))  # repr: nan == nan, bitwise floats


@pytest.mark.parametrize("args, match", [
    (["--model", "rigid,huge"], "--model"), (["--model", "rigid,rigid"], "twice"),
    (["--payloads", "0:2"], "--payloads = '0:2'"), (["--payloads", "-1,2"], "non-negative"),
    (["--budget", "0"], "--budget"), (["--workers", "0"], "--workers"),
])
def test_pareto_errors(tmp_path, capsys, args, match):
    argv = ["pareto", "--preset", "paper-table3", "--out", str(tmp_path / "p"), "-q"]
    if "--payloads" not in args:
        argv += ["--payloads", "0:1:2"]
    assert main(argv + args) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and match in err
    assert not (tmp_path / "p").exists()


def test_pareto_uses_the_settled_time_with_a_hold(tmp_path):
    """With task.settle_time > 0 the front's time is T + settling time (min-settled-time).
    The rigid arm settles at once, so its settled front equals its arrival front; on the
    small model the settled time is the plan's T plus its settling time, and not shorter
    than the arrival time."""
    from flexarm.planning.api import plan

    base = cfg.load_preset("paper-table3")
    held = cfg.load_preset("paper-table3", [("task.settle_time", 0.3)])
    kw = {"optimizer": "de", "budget": 40, "seed": 0}
    a = run_pareto(base, ["rigid"], "trapezoid", np.array([1.5]), **kw)
    b = run_pareto(held, ["rigid"], "trapezoid", np.array([1.5]), **kw)
    assert a[0]["time_kind"] == "arrival" and b[0]["time_kind"] == "settled"
    assert b[0]["min_time"] == pytest.approx(a[0]["min_time"], rel=1e-12)
    small = run_pareto(held, ["small"], "trapezoid", np.array([1.5]), optimizer="de",
                       budget=4, seed=0)[0]
    assert small["feasible"]
    res = plan(dataclasses.replace(held, model=dataclasses.replace(held.model,
                                                                   kind="small")),
               "min-settled-time", "trapezoid", optimizer="de", budget=4, seed=0,
               payload=1.5)
    assert small["min_time"] == pytest.approx(res.value, rel=1e-9)
    assert small["arrival_time"] == pytest.approx(res.duration, rel=1e-9)
    assert small["min_time"] >= small["arrival_time"]
