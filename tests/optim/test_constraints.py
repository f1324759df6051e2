"""Deb's feasibility rules and the penalty method."""

import numpy as np

from flexarm.optim.constraints import (
    ConstraintHandling,
    best_index,
    better,
    penalty_fitness,
    rank,
    sanitize,
    total_violation,
)


def test_total_violation():
    G = np.array([[-1.0, 0.0], [0.5, -2.0], [0.5, 1.5], [np.nan, -1.0]])
    np.testing.assert_array_equal(total_violation(G), [0.0, 0.5, 2.0, np.inf])
    np.testing.assert_array_equal(total_violation(np.zeros((3, 0))), np.zeros(3))


def test_sanitize_failed_evaluations_are_worst():
    f, cv = sanitize(np.array([1.0, np.nan, -np.inf, np.inf]), np.zeros((4, 1)), 1)
    np.testing.assert_array_equal(f, [1.0, np.inf, np.inf, np.inf])
    np.testing.assert_array_equal(cv, [0.0, np.inf, np.inf, np.inf])
    f, cv = sanitize([2.0, 3.0], np.zeros(0), 0)
    np.testing.assert_array_equal(cv, [0.0, 0.0])


def test_deb_rank_by_hand():
    f = np.array([5.0, 1.0, -10.0, 3.0, np.inf, 2.0])
    cv = np.array([0.0, 0.0, 2.0, 0.0, np.inf, 0.5])
    # feasible by f: 1 (1.0), 3 (3.0), 0 (5.0); infeasible by cv: 5 (0.5), 2 (2.0), 4 (inf)
    np.testing.assert_array_equal(rank(f, cv), [1, 3, 0, 5, 2, 4])
    assert best_index(f, cv) == 1
    # penalty r = 1: fitness (5, 1, -8, 3, inf, 2.5)
    np.testing.assert_array_equal(rank(f, cv, ConstraintHandling.PENALTY, 1.0), [2, 1, 5, 3, 0, 4])
    np.testing.assert_array_equal(penalty_fitness(f, cv, 1.0), [5, 1, -8, 3, np.inf, 2.5])


def test_deb_better_rules():
    # feasible beats infeasible even with a worse objective
    assert better(10.0, 0.0, -10.0, 0.1)[0]
    assert not better(-10.0, 0.1, 10.0, 0.0)[0]
    # two feasible: objective
    assert better(1.0, 0.0, 2.0, 0.0)[0] and not better(2.0, 0.0, 2.0, 0.0)[0]
    # two infeasible: violation, objective ignored
    assert better(100.0, 0.1, -100.0, 0.2)[0]
    # vectorized
    np.testing.assert_array_equal(
        better(np.array([1.0, 5.0]), np.zeros(2), np.array([2.0, 4.0]), np.zeros(2)), [True, False]
    )
