"""Time bands (eqs. 3.3-3.6) against brute-force checks and bisection on T."""
import numpy as np
import pytest
from planning_helpers import preset, random_designs

from flexarm.dynamics import rigid
from flexarm.planning import IntervalSet, make, torque_bands


def test_torque_bands_every_sign_cell_against_a_dense_u_grid():
    rng = np.random.default_rng(3)
    h = np.concatenate([rng.normal(0, 2, 400), np.zeros(20)])
    Q = np.concatenate([rng.normal(0, 1.2, 400), rng.uniform(-2, 2, 20)])
    TL, TR = torque_bands(h, Q)
    T = np.geomspace(1e-2, 1e3, 20001)
    ok = np.abs(h[:, None] / T[None] ** 2 + Q[:, None]) <= 1.0         # direct eq. (3.5)
    for i in range(len(h)):
        inside = (T >= TL[i]) & (T <= TR[i])
        # allow disagreement only in the two grid cells next to a band end
        bad = np.flatnonzero(inside != ok[i])
        for k in bad:
            near = min(abs(T[k] - TL[i]), abs(T[k] - TR[i]) if np.isfinite(TR[i]) else np.inf)
            assert near <= 2e-3 * T[k], (h[i], Q[i], TL[i], TR[i], T[k])
    # the four non-trivial cells all occur in this sample
    a, b = 1 - Q, 1 + Q
    assert np.any((h > 0) & (b < 0)) and np.any((h < 0) & (a < 0))
    assert np.any((h > 0) & (a < 0)) and np.any((h < 0) & (b < 0))


def test_interval_set_operations():
    s = IntervalSet.from_pairs([(3, 4), (1, 2), (1.5, 2.5), (5, np.inf), (7, 6)])
    assert s.intervals == ((1, 2.5), (3, 4), (5, np.inf))
    assert not s.is_interval and s.contains(3.5) and not s.contains(2.7)
    t = s.intersect(IntervalSet.from_pairs([(2, 3.5), (10, 11)]))
    assert t.intervals == ((2, 2.5), (3, 3.5), (10, 11))
    assert IntervalSet().empty and IntervalSet().lower == np.inf
    assert s.to_list()[-1] == [5, None]


_BRUTE_PEAKS: dict[tuple, tuple] = {}


def _kinematic_peaks(pb, x):
    """Peak |q'| and |q''| per joint: closed form for the trapezoid (eq. 4.1), else a
    1e6-sample brute force of the profile's own evaluate (upper bounds to ~1e-5; kept per
    profile, design and end poses: the payloads of the bisection test share them)."""
    if pb.profile.__class__.__name__ == "Trapezoid":
        za, zb = x[0::2], x[1::2]
        c = 1 / (1 + zb - za)
        D = np.abs(pb.q1 - pb.q0)
        return 2 * c * D, 3 * c * D / np.minimum(za, 1 - zb)
    key = (repr(pb.profile), np.asarray(x).tobytes(), pb.q0.tobytes(), pb.q1.tobytes())
    if key not in _BRUTE_PEAKS:
        _, dq, ddq = pb.profile.evaluate(x, np.linspace(0, 1, 1_000_001), pb.q0, pb.q1)
        _BRUTE_PEAKS[key] = (np.abs(dq[0]).max(0), np.abs(ddq[0]).max(0))
    return _BRUTE_PEAKS[key]


def _feasible_rigid(pb, x, T, peaks=None):
    """Direct check of eq. (3.6) at one T: velocity, acceleration (exact peaks), torque on
    the motion's samples and at the two rest poses (static holding torque)."""
    traj = pb.trajectory(x, T)
    lim = pb.scenario.arm.limits
    arm = pb.arm_with(pb.payload)
    tau = rigid.inverse_dynamics(arm, traj.q, traj.dq, traj.ddq)
    hold = rigid.gravity(arm, np.stack([pb.q0, pb.q1]))
    pv, pa = _kinematic_peaks(pb, x) if peaks is None else peaks
    return bool(np.all(pv / T <= lim.velocity) and
                np.all(pa / T**2 <= lim.acceleration) and
                np.all(np.abs(tau) <= lim.torque) and np.all(np.abs(hold) <= lim.torque))


@pytest.mark.parametrize("profile", ["trapezoid", "spline"])
@pytest.mark.parametrize("mass", [0.0, 1.5, 12.0])
def test_band_minimum_time_matches_bisection(profile, mass):
    sc = preset()
    pb = make(sc, "min-time", profile, payload=mass, min_samples=401)
    rng = np.random.default_rng(11)
    X = random_designs(rng, 12)
    tb = pb.bands(X)
    Tgrid = np.geomspace(0.2, 20.0, 121)
    for b, x in enumerate(X):
        peaks = _kinematic_peaks(pb, x)
        feas = np.array([_feasible_rigid(pb, x, T, peaks) for T in Tgrid])
        if not feas.any():
            assert not tb.feasible[b] or tb.T_min[b] > 20.0 or tb.T_upper[b] < 0.2
            continue
        assert tb.feasible[b]
        k = int(np.argmax(feas))               # first feasible grid time
        lo, hi = (Tgrid[k - 1], Tgrid[k]) if k > 0 else (0.01, Tgrid[0])
        if k > 0:
            for _ in range(60):                 # bisection on the direct predicate
                if hi - lo <= 1e-13 * hi:       # far below the tolerances asserted
                    break
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if _feasible_rigid(pb, x, mid, peaks) else (mid, hi)
            # brute-force peaks of the spline are low by <= 2e-5 (T_A by <= 1e-5)
            tol = 1e-9 if profile == "trapezoid" else 2e-5
            assert tb.T_min[b] == pytest.approx(hi, rel=tol)
        # the band set agrees with the direct predicate on the whole grid
        inside = np.array([tb.sets()[b].contains(T) for T in Tgrid])
        assert np.array_equal(inside, feas)


def test_empty_band_when_static_torque_exceeds_limit():
    sc = preset()
    pb = make(sc, "min-time", "trapezoid", payload=20.0, min_samples=401)   # > 8.42 kg
    tb = pb.bands(np.array([[0.25, 0.75, 0.25, 0.75]]))
    assert not tb.feasible[0] and np.isinf(tb.T_lower[0])
    F, G = pb.evaluate(np.array([[0.25, 0.75, 0.25, 0.75]]))
    assert G[0, pb.con_names.index("torque")] > 0
