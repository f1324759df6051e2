"""``limits.jerk`` (issue 24, item 2): exact between samples for every profile family
(against 1e6-sample brute force), and the objectives that meet it."""

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.errors import ConfigError
from flexarm.planning import make
from flexarm.planning.motor import jerk_margin, jerk_time
from flexarm.planning.problems import joint_endpoints
from flexarm.profiles import get_profile

FAMILIES = [("trapezoid", {}), ("spline", {}), ("spline", {"parameterization": "via"}),
            ("quintic", {}), ("bspline", {"control_points": 6}),
            ("bspline", {"control_points": 5, "smooth_ends": True})]
N_BRUTE = 1_000_000


def brute_jerk(prof, x, q0, q1, T):
    """max_t |d3q/dt3| per joint: difference quotients of q'' (from the pieces' values,
    no derivative of order 3 taken) on 1e6 + 1 uniform samples, in chunks."""
    pp = prof.pieces(x[None], q0, q1)
    z = np.linspace(0.0, 1.0, N_BRUTE + 1)
    h = z[1] - z[0]
    peak = np.zeros(q0.size)
    where = np.zeros(q0.size)
    for lo in range(0, N_BRUTE, 200_000):
        zz = z[lo:lo + 200_001]
        _, _, ddq = pp.evaluate(zz[None])
        jerk = np.abs(np.diff(ddq[0], axis=0)) / h / T**3         # at the midpoints
        k = np.argmax(jerk, axis=0)
        better = jerk[k, range(q0.size)] > peak
        peak = np.where(better, jerk[k, range(q0.size)], peak)
        where = np.where(better, (zz[k] + h / 2) * T, where)
    return peak, where


@pytest.mark.parametrize("name, opts", FAMILIES)
def test_jerk_margin_is_exact_against_brute_force(name, opts):
    sc = load_preset("paper-table3", [("limits.jerk", [40.0, 25.0])])
    q0, q1 = joint_endpoints(sc)
    prof = get_profile(name, 2, **opts)
    rng = np.random.default_rng(7)
    lo, hi = prof.bounds()
    T = 1.7
    for _ in range(2 if prof.n_params else 1):
        x = prof.repair(rng.uniform(lo, hi)[None])[0] if prof.n_params else np.zeros(0)
        pp = prof.pieces(x[None], q0, q1)
        value, t, j, qty, lim = (a[0] for a in jerk_margin(pp, T, sc.arm.limits)["jerk"])
        peak, where = brute_jerk(prof, x, q0, q1, T)
        kj = np.array([40.0, 25.0])
        jb = int(np.argmax(peak / kj))
        # the exact peak is never below a sample (up to the rounding of the differences),
        # and the samples come within their resolution of it: a sample is at most h/2
        # from the peak, where the jerk moves by at most h/2 max|d4q/dzeta4|
        h = 1.0 / N_BRUTE
        rounding = difference_rounding(pp, jb, h, T)
        d4 = pp.derivative().derivative().derivative().derivative()
        snap = d4.peak_abs()[0][0, jb] * h / T**3
        assert qty >= peak[jb] - rounding
        assert qty - peak[jb] <= snap + rounding
        assert j == jb and lim == kj[jb]
        assert value == pytest.approx(1 - qty / kj[jb], abs=1e-15)
        # the reported time is one where the jerk takes its peak (the trapezoid's blends
        # have two such times; at a jump of the spline's jerk, either side)
        hh = 1e-7
        near = brute_jerk_at(prof, x, q0, q1, T, t, jb, hh)
        assert abs(near - qty) <= snap * hh / h + difference_rounding(pp, jb, hh, T)


def difference_rounding(pp, j, h, T):
    """Bound of the rounding error of a difference quotient of q'' over h on joint j, in
    rad/s^3: Horner's error bound 2 D eps sum_k |c_k| u^k of q'' (u up to the piece
    width), for both values, over h."""
    d2 = pp.derivative().derivative()
    w = d2.widths[0, j]                                      # (P,)
    c = np.abs(d2.coef[0, j])                                # (P, D + 1)
    cond = np.max(np.sum(c * w[:, None] ** np.arange(c.shape[1]), axis=1))
    D = max(c.shape[1] - 1, 1)
    return 2 * (2 * D + 1) * np.finfo(float).eps * cond * 2 / h / T**3


def brute_jerk_at(prof, x, q0, q1, T, t, j, h):
    """|d3q_j/dt3| next to time t: the larger one-sided difference quotient of q''."""
    z = np.array([t / T - h, t / T, t / T + h]).clip(0, 1)
    _, _, ddq = prof.pieces(x[None], q0, q1).evaluate(z[None])
    return np.max(np.abs(np.diff(ddq[0, :, j]))) / (h * T) / T**2


def test_jerk_scales_with_one_over_T_cubed_and_T_J():
    sc = load_preset("paper-table3", [("limits.jerk", 30.0)])
    q0, q1 = joint_endpoints(sc)
    prof = get_profile("bspline", 2, control_points=6)
    x = np.linspace(-0.1, 0.1, prof.n_params)
    pp = prof.pieces(x[None], q0, q1)
    TJ = float(jerk_time(pp, sc.arm.limits.jerk)[0])
    assert jerk_margin(pp, TJ, sc.arm.limits)["jerk"][0][0] == pytest.approx(0.0, abs=1e-12)
    q1_, q2_ = (jerk_margin(pp, T, sc.arm.limits)["jerk"][3][0] for T in (1.0, 2.0))
    assert q1_ == pytest.approx(8 * q2_, rel=1e-12)


def test_dlcc_imposes_jerk_and_min_time_meets_it_through_T_J():
    sc = load_preset("paper-table3", [("limits.jerk", 20.0)])
    rng = np.random.default_rng(1)
    X = rng.uniform(0.05, 0.95, (6, 4))
    dl = make(sc, "dlcc", "trapezoid")
    assert dl.con_names[-1] == "jerk" and dl.closed_form
    F, G = dl.evaluate(X)
    ref = dl.strategies["reference"](dl).evaluate(dl.repair(X))
    np.testing.assert_allclose(G, ref[1], rtol=0, atol=1e-9)      # fused == numpy path
    pp = dl.pieces(dl.repair(X))
    expect = jerk_margin(pp, sc.task.duration, sc.arm.limits)["jerk"][0]
    np.testing.assert_allclose(-G[:, -1], expect, rtol=0, atol=1e-12)
    mt = make(sc, "min-time", "trapezoid")
    assert "jerk" not in mt.con_names
    F, G = mt.evaluate(X)
    TJ = jerk_time(mt.pieces(mt.repair(X)), sc.arm.limits.jerk)
    assert np.all(F >= TJ * (1 - 1e-12))
    binding = np.isclose(F, TJ, rtol=1e-12, atol=0)
    assert binding.any()                  # a tight jerk limit sets T* for some designs
    k = int(np.argmax(binding))
    c = mt.candidate(X[k])
    assert c.info["binding"] == "jerk" and c.feasible
    assert [m for m in c.margins if m.name == "jerk"][0].value == pytest.approx(0, abs=1e-9)
    # without the limit the same design is faster
    free = make(load_preset("paper-table3"), "min-time", "trapezoid")
    assert free.evaluate(X[k:k + 1])[0][0] < F[k]


@pytest.mark.parametrize("value, text", [(0, "must be a positive"), (-3, "must be a positive"),
                                         ([1, 2, 3], "must have 2 entries"),
                                         ("fast", "must be a list of numbers")])
def test_bad_jerk(value, text):
    with pytest.raises(ConfigError, match=text):
        load_preset("paper-table3", [("limits.jerk", value)])


def test_bound_takes_limits_jerk_and_lies_below_every_trapezoid():
    """The rigid bound (CasADi, an independent transcription: jerk exact per interval)
    reads ``limits.jerk``; no trapezoid's T* under the same limit is below it."""
    from flexarm.bound import bound

    sc = load_preset("paper-table3", [("limits.jerk", [30.0, 20.0])])
    b = bound(sc, "min-time", intervals=40)
    assert b.feasible and b.jerk == (30.0, 20.0)
    free = bound(load_preset("paper-table3"), "min-time", intervals=40)
    assert b.value > free.value                      # the jerk limit binds
    mt = make(sc, "min-time", "trapezoid")
    X = np.random.default_rng(5).uniform(0.02, 0.98, (200, 4))
    F, G = mt.evaluate(X)
    ok = np.all(G <= 0, axis=1)
    assert ok.any() and F[ok].min() >= b.value * (1 - 1e-3)
