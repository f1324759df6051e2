"""feasible_windows: a feasible set made of two windows (issue 10 item 2)."""

import numpy as np
import pytest

from flexarm.planning.search1d import feasible_windows


def two_windows(m):
    # feasible on [0, 2] and [3.5, 5.25]
    return min(2.0 - m, max(m - 3.5, 0) * 0 + 1) if m < 2.75 else min(m - 3.5, 5.25 - m)


def test_two_windows_found_and_ends_feasible():
    w = feasible_windows(two_windows, 0.0, 8.0, n=16, xtol=1e-8)
    assert len(w.windows) == 2
    (a0, b0), (a1, b1) = w.windows
    assert a0 == 0.0 and b0 == pytest.approx(2.0, abs=1e-7)
    assert a1 == pytest.approx(3.5, abs=1e-7) and b1 == pytest.approx(5.25, abs=1e-7)
    for v in (b0, a1, b1):
        assert two_windows(v) >= 0
    assert w.highest == b1 and w.lowest == 0.0 and not w.top_feasible


def test_against_brute_force_on_an_oscillating_margin():
    rng = np.random.default_rng(3)
    for _ in range(20):
        w0, ph, off = rng.uniform(1, 4), rng.uniform(0, 6), rng.uniform(-0.5, 0.5)
        def f(x, w0=w0, ph=ph, off=off):
            return np.cos(w0 * x + ph) + off

        got = feasible_windows(f, 0.5, 6.0, n=64, xtol=1e-9, geometric=True)
        xs = np.linspace(0.5, 6.0, 2_000_001)
        feas = f(xs) >= 0
        # brute-force windows
        n_win = int(feas[0]) + int(np.sum(np.diff(feas.astype(int)) == 1))
        assert len(got.windows) == n_win
        if n_win:
            first = xs[np.argmax(feas)]
            last = xs[len(xs) - 1 - np.argmax(feas[::-1])]
            assert got.lowest == pytest.approx(first, abs=1e-5)
            assert got.highest == pytest.approx(last, abs=1e-5)


def test_none_feasible_and_bad_interval():
    w = feasible_windows(lambda x: -1.0, 0.0, 1.0, n=4)
    assert w.windows == () and np.isnan(w.highest)
    with pytest.raises(ValueError):
        feasible_windows(lambda x: 1.0, 1.0, 1.0)
