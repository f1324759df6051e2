"""``plan --resume`` with a budget below the checkpoint's evaluations (issue 22, part 10):
each test failed before its fix."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.optim import Problem, minimize

BASE = ["plan", "--preset", "paper-table3", "--objective", "dlcc", "--model", "rigid",
        "--no-plots", "-q"]


@pytest.mark.parametrize("optimizer", ["de", "hs"])
def test_resume_with_a_smaller_budget_keeps_the_checkpoints_best_point(tmp_path, optimizer):
    # before (de, a replay checkpoint): the rerun stopped at the smaller budget inside the
    # replayed log and overwrote 6.809 kg after 600 evaluations with 6.620 kg after 100
    out = tmp_path / "run"
    assert main(BASE + ["--optimizer", optimizer, "--budget", "400", "--out", str(out)]) == 0
    first = json.loads((out / "result.json").read_text())
    assert main(BASE + ["--optimizer", optimizer, "--budget", "60", "--resume", str(out)]) == 0
    again = json.loads((out / "result.json").read_text())
    assert again["value"] == first["value"] and again["x"] == first["x"]
    assert again["nfev"] == first["nfev"]


class _Sphere(Problem):
    n_var = 3
    n_con = 0
    xl = -np.ones(3)
    xu = np.ones(3)

    def __init__(self) -> None:
        self.calls = 0

    def evaluate(self, X):
        self.calls += len(X)
        return np.sum((np.asarray(X) - 0.3) ** 2, axis=1), np.zeros((len(X), 0))


def test_minimize_replay_resume_below_the_log_serves_the_log_only(tmp_path):
    full = minimize(_Sphere(), "de", 300, seed=3, checkpoint_dir=tmp_path)
    pb = _Sphere()
    res = minimize(pb, "de", 50, seed=3, checkpoint_dir=tmp_path, resume=True)
    assert pb.calls == 0  # no new evaluation: the checkpoint's log served them all
    assert res.fun == full.fun and np.array_equal(res.x, full.x) and res.nfev == full.nfev
