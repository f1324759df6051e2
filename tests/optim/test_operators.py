"""Harmony Search operators against values computed by hand."""

import numpy as np
import pytest

from flexarm.optim.constraints import ConstraintHandling
from flexarm.optim.harmony import (
    HSDraws,
    draw_hs,
    ghs_improvise,
    ghs_improvise_from_draws,
    ihs_bw,
    ihs_par,
    improvise,
    improvise_from_draws,
    initialize_memory,
    update_memory,
)

MEMORY = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
XL = np.zeros(2)
XU = np.full(2, 10.0)
# two improvisations of two variables
DRAWS = HSDraws(
    u_mem=np.array([[0.5, 0.9], [0.1, 0.2]]),
    idx=np.array([[2, 0], [1, 1]]),
    u_par=np.array([[0.1, 0.0], [0.9, 0.2]]),
    u_adj=np.array([[0.5, -1.0], [0.3, -0.4]]),
    u_rand=np.array([[0.3, 0.45], [0.0, 0.0]]),
)


def test_hs_improvisation_by_hand():
    # bw = 0.1 of the range 10 -> absolute bandwidth 1.0
    # row 0: x0 from memory[2,0] = 5, pitch adjusted by +1.0*0.5 -> 5.5;
    #        x1 random (0.9 >= hmcr): 0 + 0.45*10 = 4.5
    # row 1: x0 from memory[1,0] = 3, no adjustment (0.9 >= par);
    #        x1 from memory[1,1] = 4, adjusted by 1.0*(-0.4) -> 3.6
    new = improvise_from_draws(MEMORY, XL, XU, 0.75, 0.25, 0.1, DRAWS)
    np.testing.assert_allclose(new, [[5.5, 4.5], [3.0, 3.6]], rtol=0, atol=1e-15)


def test_hs_extreme_rates():
    # hmcr = 0: every value random; hmcr = 1, par = 0: pure memory copy
    new = improvise_from_draws(MEMORY, XL, XU, 0.0, 0.25, 0.1, DRAWS)
    np.testing.assert_allclose(new, [[3.0, 4.5], [0.0, 0.0]])
    new = improvise_from_draws(MEMORY, XL, XU, 1.0, 0.0, 0.1, DRAWS)
    np.testing.assert_allclose(new, [[5.0, 2.0], [3.0, 4.0]])


def test_hs_pitch_adjustment_is_clipped():
    memory = np.array([[10.0, 0.0]])
    draws = HSDraws(
        u_mem=np.zeros((1, 2)),
        idx=np.zeros((1, 2), dtype=int),
        u_par=np.zeros((1, 2)),
        u_adj=np.array([[1.0, -1.0]]),
        u_rand=np.zeros((1, 2)),
    )
    new = improvise_from_draws(memory, XL, XU, 0.75, 0.25, 0.5, draws)
    np.testing.assert_array_equal(new, [[10.0, 0.0]])


def test_hs_bandwidth_per_variable_range():
    xu = np.array([10.0, 100.0])
    draws = DRAWS._replace(u_par=np.zeros((2, 2)), u_mem=np.zeros((2, 2)))
    new = improvise_from_draws(MEMORY, XL, xu, 0.75, 0.25, 0.01, draws)
    # absolute bandwidths 0.1 and 1.0
    np.testing.assert_allclose(new, [[5.0 + 0.05, 2.0 - 1.0], [3.0 + 0.03, 4.0 - 0.4]])


def test_ghs_improvisation_by_hand():
    best = np.array([7.0, 8.0])
    draws = DRAWS._replace(u_adj=np.array([[1, 0], [0, 1]]))
    # row 0: x0 memory then pitch -> best[1] = 8; x1 random 4.5
    # row 1: x0 memory[1,0] = 3; x1 memory then pitch -> best[1] = 8
    new = ghs_improvise_from_draws(MEMORY, best, XL, XU, 0.75, 0.25, draws)
    np.testing.assert_array_equal(new, [[8.0, 4.5], [3.0, 8.0]])


def test_draw_order_and_generator_wrappers():
    rng = np.random.default_rng(42)
    d = draw_hs(rng, 3, 2, 4)
    ref = np.random.default_rng(42)
    np.testing.assert_array_equal(d.u_mem, ref.random((3, 2)))
    np.testing.assert_array_equal(d.idx, ref.integers(0, 4, size=(3, 2)))
    np.testing.assert_array_equal(d.u_par, ref.random((3, 2)))
    np.testing.assert_array_equal(d.u_adj, ref.uniform(-1.0, 1.0, size=(3, 2)))
    np.testing.assert_array_equal(d.u_rand, ref.random((3, 2)))
    a = improvise(np.random.default_rng(7), MEMORY, XL, XU, 0.75, 0.25, 0.1, k=3)
    b = improvise_from_draws(
        MEMORY, XL, XU, 0.75, 0.25, 0.1, draw_hs(np.random.default_rng(7), 3, 2, 3)
    )
    np.testing.assert_array_equal(a, b)
    best = MEMORY[0]
    a = ghs_improvise(np.random.default_rng(7), MEMORY, best, XL, XU, 0.75, 0.25, k=3)
    d = draw_hs(np.random.default_rng(7), 3, 2, 3, ghs=True)
    assert d.u_adj.dtype.kind == "i" and d.u_adj.min() >= 0 and d.u_adj.max() <= 1
    np.testing.assert_array_equal(a, ghs_improvise_from_draws(MEMORY, best, XL, XU, 0.75, 0.25, d))


def test_initialize_memory_in_bounds():
    m = initialize_memory(np.random.default_rng(0), np.array([-1.0, 5.0]), np.array([1.0, 6.0]), 50)
    assert m.shape == (50, 2)
    assert np.all(m >= [-1.0, 5.0]) and np.all(m <= [1.0, 6.0])


def test_ihs_schedules():
    assert ihs_par(0.0, 0.3, 0.9) == pytest.approx(0.3)
    assert ihs_par(0.5, 0.3, 0.9) == pytest.approx(0.6)
    assert ihs_par(1.0, 0.3, 0.9) == pytest.approx(0.9)
    assert ihs_bw(0.0, 1e-4, 1e-2) == pytest.approx(1e-2)
    assert ihs_bw(0.5, 1e-4, 1e-2) == pytest.approx(1e-3)  # geometric mean
    assert ihs_bw(1.0, 1e-4, 1e-2) == pytest.approx(1e-4)


def test_update_memory_replaces_worst_if_better():
    memory = np.array([[0.0], [1.0], [2.0]])
    f = np.array([3.0, 1.0, 2.0])
    cv = np.zeros(3)
    m2, f2, cv2 = update_memory(
        memory, f, cv, np.array([[9.0], [8.0]]), np.array([2.5, 5.0]), np.zeros(2)
    )
    # 2.5 replaces the worst (f = 3, row 0); 5.0 is worse than the new worst 2.5: rejected
    np.testing.assert_array_equal(m2[:, 0], [9.0, 1.0, 2.0])
    np.testing.assert_array_equal(f2, [2.5, 1.0, 2.0])
    np.testing.assert_array_equal(f, [3.0, 1.0, 2.0])  # inputs untouched
    # equal to the worst is not better: no replacement
    _, f3, _ = update_memory(memory, f, cv, np.array([[9.0]]), np.array([3.0]), np.zeros(1))
    np.testing.assert_array_equal(f3, f)


def test_update_memory_deb_and_penalty():
    memory = np.array([[0.0], [1.0], [2.0]])
    f = np.array([1.0, 2.0, 3.0])
    cv = np.array([0.0, 0.0, 0.5])
    # Deb: an infeasible newcomer with smaller violation beats the infeasible worst,
    # whatever its objective
    _, f2, cv2 = update_memory(
        memory, f, cv, np.array([[7.0]]), np.array([-100.0]), np.array([0.2])
    )
    np.testing.assert_array_equal(cv2, [0.0, 0.0, 0.2])
    np.testing.assert_array_equal(f2, [1.0, 2.0, -100.0])
    _, _, cv3 = update_memory(memory, f, cv, np.array([[7.0]]), np.array([-100.0]), np.array([0.7]))
    np.testing.assert_array_equal(cv3, cv)
    # penalty r = 10: fitness (1, 2, 8); newcomer 0 + 10*0.5 = 5 < 8 replaces row 2
    m4, f4, _ = update_memory(
        memory,
        f,
        cv,
        np.array([[7.0]]),
        np.array([0.0]),
        np.array([0.5]),
        ConstraintHandling.PENALTY,
        10.0,
    )
    np.testing.assert_array_equal(m4[:, 0], [0.0, 1.0, 7.0])
    # under Deb the same newcomer (cv 0.5 == worst's 0.5) is not better
    _, f5, _ = update_memory(memory, f, cv, np.array([[7.0]]), np.array([0.0]), np.array([0.5]))
    np.testing.assert_array_equal(f5, f)
