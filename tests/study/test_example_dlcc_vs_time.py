"""examples/dlcc_vs_time.py on a reduced grid: it runs, plots, and its numbers are the
sweep's and a direct plan's."""

import csv
import os
import subprocess
import sys
from pathlib import Path

from flexarm import config as cfg
from flexarm.planning.api import plan

ROOT = Path(__file__).resolve().parents[2]


def test_dlcc_vs_time_reduced_grid(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "dlcc_vs_time.py"), "40", "--points", "2",
         "--models", "rigid,small", "--flex-budget", "15", "--workers", "1",
         "--out", str(tmp_path)], capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("T = ")]
    assert len(lines) == 4 and all("(feasible)" in ln for ln in lines)
    assert (tmp_path / "dlcc_vs_time.png").stat().st_size > 0
    for model in ("rigid", "small"):
        rows = list(csv.DictReader((tmp_path / model / "sweep.csv").open()))
        assert [float(r["duration"]) for r in rows] == [1.0, 3.0]
        values = [float(r["value"]) for r in rows]
        assert values[1] > values[0] > 0  # more time, more payload
    # the rigid point at T = 3 s is the plan of the same problem, exactly
    rigid = list(csv.DictReader((tmp_path / "rigid" / "sweep.csv").open()))
    sc = cfg.load_preset("paper-table3", [("model.kind", "rigid"), ("task.duration", 3.0)])
    direct = plan(sc, "dlcc", "trapezoid", optimizer="de", seed=0, budget=40)
    assert float(rigid[1]["value"]) == direct.value
