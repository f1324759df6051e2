"""The flexible DLCC and min-time searches on a feasible set of two windows (issue 10 item 2).

The margin phi is replaced by a synthetic one with two feasible windows (a stub
of the simulation); the reference answer is read off a dense brute-force grid.
A bracketed root search started from the rigid guess (the previous algorithm)
lands in the lower window; the window search must find the right one.
"""
import math

import numpy as np
import pytest
from planning_helpers import small_scenario

from flexarm.planning import make
from flexarm.planning.search1d import feasible_windows
from flexarm.planning.timescale import TimeBands

X = np.array([0.3, 0.7, 0.25, 0.75])


def mass_margin(m):
    """Feasible on [0, 1.2] and [2.6, 3.4] kg."""
    return max(min(1.2 - m, 1.0), min(m - 2.6, 3.4 - m))


def brute(phi, lo, hi, n=400_001):
    xs = np.linspace(lo, hi, n)
    f = np.array([phi(v) for v in xs])
    feas = xs[f >= 0]
    return feas.min(), feas.max()


def test_dlcc_search_takes_the_top_of_the_upper_window():
    pb = make(small_scenario(), "dlcc", "trapezoid",
              problem_options={"mass_scan": 12, "mass_tol": 1e-6})
    pb.phi = lambda x, T, m: mass_margin(m)           # stub of the simulation
    pb.rigid_mass_bounds = lambda x: {"m_hi": np.array([2.0])}   # the guess lies in the gap
    m_star, info = pb.flexible_mass(X)
    _, top = brute(mass_margin, 0.0, 6.0)
    assert m_star == pytest.approx(top, abs=1e-5)
    assert mass_margin(m_star) >= 0
    assert len(info["windows"]) == 2 and info["windows"][0][0] == 0.0
    # the old bracketed Brent from the guess (phi(2) < 0: root below it) gives 1.2
    assert mass_margin(2.0) < 0 and abs(m_star - 1.2) > 1


def test_dlcc_search_window_above_the_scan_found_by_expansion():
    pb = make(small_scenario(), "dlcc", "trapezoid", problem_options={"mass_tol": 1e-6})
    pb.phi = lambda x, T, m: min(8.0 - m, 1.0) if m < 1 or m > 5 else -1.0
    pb.rigid_mass_bounds = lambda x: {"m_hi": np.array([4.0])}   # scan top 6 is feasible
    m_star, info = pb.flexible_mass(X)
    assert m_star == pytest.approx(8.0, abs=1e-5)
    assert [round(a, 3) for a, _ in info["windows"]][0] == 0.0


def time_margin(T):
    """Feasible on [1.0, 1.1] and [1.3, inf) s."""
    return max(min(T - 1.0, 1.1 - T), T - 1.3)


def test_min_time_search_takes_the_bottom_of_the_first_window():
    pb = make(small_scenario(), "min-time", "trapezoid", payload=1.0,
              problem_options={"time_tol": 1e-7})
    pb.phi = lambda x, T, m: time_margin(T)
    pb._static_goal_error = 0.0
    one = np.ones(1)
    z = np.zeros((1, 2), int)
    pb.bands = lambda x: TimeBands(T_v=0.9 * one, T_A=0.5 * one, T_lower=1.25 * one,
                                   T_upper=np.inf * one, where_lower=z, where_upper=z)
    T_star, info = pb.flexible_time(X)
    first, _ = brute(time_margin, 0.9, 3.0)
    assert T_star == pytest.approx(first, abs=1e-5)
    assert time_margin(T_star) >= 0
    assert len(info["windows"]) == 2
    # the old search: phi(1.25) < 0, expand to 1.5625, Brent in [1.25, 1.5625] -> 1.3
    assert abs(T_star - 1.3) > 0.2


@pytest.mark.parametrize("refine", ["first", "last"])
def test_refine_one_end_only(refine):
    calls = []

    def f(v):
        calls.append(v)
        return mass_margin(v)

    w = feasible_windows(f, 0.0, 4.0, n=16, xtol=1e-9, refine=refine)
    assert len(w.windows) == 2
    if refine == "last":
        assert w.highest == pytest.approx(3.4, abs=1e-8)       # the exact upper end
        assert w.windows[0][1] == pytest.approx(1.0)        # the scan point, unrefined
    else:
        assert w.lowest == 0.0
        # the first window's start is exact (lo); nothing refined
        assert len(calls) == 17
    full = feasible_windows(mass_margin, 0.0, 4.0, n=16, xtol=1e-9)
    assert full.n_eval > w.n_eval
    assert not math.isnan(w.highest)


def test_min_time_on_a_real_hold_with_two_feasible_windows():
    """A real case: with a 0.5 s hold the end-point margin over the hold swings with the
    phase of arrival, so with eps = 9 mm the feasible T form two windows on the small
    model (table3-physical, 2 elements per link, m_tip = 1.5 kg). Reference: a
    brute-force scan of phi(T) every 0.02 s."""
    from flexarm import config as cfg

    sc = cfg.load_preset("table3-physical", [("model.kind", "small"), ("links.elements", 2),
                                             ("task.tolerance", 0.009)])
    pb = make(sc, "min-time", "trapezoid", payload=1.5, problem_options={"time_tol": 1e-4})
    x = np.array([0.5215, 0.5935, 0.4454, 0.4519])
    Tk = float(max(pb.bands(x).T_v[0], pb.bands(x).T_A[0]))
    Ts = np.arange(Tk, 1.7, 0.02)
    feas = np.array([pb.phi(x, T, 1.5) >= 0 for T in Ts])
    n_windows = int(feas[0]) + int(np.sum(np.diff(feas.astype(int)) == 1))
    assert n_windows == 2                          # the construction: two windows
    first = Ts[np.argmax(feas)]
    T_star, info = pb.flexible_time(x)
    assert first - 0.02 < T_star <= first + 1e-9
    assert pb.phi(x, T_star, 1.5) >= 0
    assert pb.phi(x, T_star - 2e-3, 1.5) < 0      # the lower end of the first window


def test_dlcc_on_a_real_case_with_two_feasible_windows():
    """A real case found by DE on the printed G = 1.6e6 with static compensation (small
    model): the design is feasible for light payloads, infeasible between and feasible
    again from ~4.8 kg (the payload detunes the first mode). Reference: a brute-force
    scan of phi(m) every 0.25 kg."""
    from flexarm import config as cfg

    sc = cfg.load_preset("paper-table3", [("model.kind", "small"),
                                          ("links.shear_modulus", 1.6e6),
                                          ("task.compensate", "static")])
    pb = make(sc, "dlcc", "trapezoid", problem_options={"mass_tol": 1e-3})
    x = np.array([0.7594058009210118, 0.768100911256058, 0.5867950200479334,
                  0.9440887027391036])
    ms = np.arange(0.0, 7.01, 0.25)
    feas = np.array([pb.phi(x, 2.0, m) >= 0 for m in ms])
    n_windows = int(feas[0]) + int(np.sum(np.diff(feas.astype(int)) == 1))
    assert n_windows == 2 and feas[0]        # the construction: two windows, one at 0
    last = ms[len(ms) - 1 - np.argmax(feas[::-1])]
    m_star, info = pb.flexible_mass(x)
    assert last <= m_star < last + 0.25
    assert pb.phi(x, 2.0, m_star) >= 0 and pb.phi(x, 2.0, m_star + 2e-3) < 0
    assert len(info["windows"]) == 2
