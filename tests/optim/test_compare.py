"""The compare() helper: statistics, target with negative values, table and rows."""

import math

import numpy as np
import pytest

from flexarm.errors import ConfigError
from flexarm.optim import minimize
from flexarm.optim.compare import compare, target_value
from flexarm.optim.testfunctions import G06, Sphere


def test_target_value_signs():
    # maximizing a payload m stored as f = -m: 99 % of m* = 50 is f = -49.5
    assert target_value(-50.0) == pytest.approx(-49.5)
    # minimizing a positive time T* = 2: within 1 % -> 2.02
    assert target_value(2.0) == pytest.approx(2.02)
    assert target_value(0.0, atol=1e-6) == pytest.approx(1e-6)


def test_compare_g06_statistics_match_individual_runs():
    seeds = [0, 1, 2]
    res = compare(G06, ["de", "random"], seeds, 3000, reference=G06.f_opt)
    assert [r.optimizer for r in res.rows] == ["de", "random"]
    assert res.f_best == G06.f_opt
    assert res.target == pytest.approx(G06.f_opt + 0.01 * abs(G06.f_opt))
    finals = [minimize(G06(), "de", 3000, seed=s) for s in seeds]
    de = res.rows[0]
    vals = [r.fun for r in finals]
    assert de.median == pytest.approx(np.median(vals))
    assert de.best == min(vals) and de.worst == max(vals)
    n_hit = [int(np.argmax(r.history_best <= res.target)) + 1 for r in finals]
    assert de.reached == 3
    assert de.median_nfev_to_target == np.median(n_hit)
    # random search does not get within 1 % of g06 in 3000 samples
    rnd = res.rows[1]
    assert rnd.reached == 0 and math.isinf(rnd.median_nfev_to_target)
    rows = res.to_rows()
    assert rows[0]["optimizer"] == "de" and set(rows[0]) >= {"median", "best", "worst"}
    text = res.summary()
    assert "de" in text and "random" in text and "target" in text


def test_compare_default_reference_is_best_of_runs():
    res = compare(lambda: Sphere(2), ["hs", "random"], [0, 1], 300)
    best = min(rc.fun for rc in res.runs)
    assert res.f_best == best
    # the run that found the best value reaches the target by definition
    assert max(r.reached for r in res.rows) >= 1


def test_compare_bad_arguments():
    with pytest.raises(ConfigError):
        compare(G06, [], [0], 100)
    with pytest.raises(ConfigError):
        compare(G06, ["hs"], [], 100)
    with pytest.raises(ConfigError):
        compare(G06, ["nope"], [0], 100)
