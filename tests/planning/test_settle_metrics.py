"""Hold metrics (issue 10 item 1) against a brute-force dense evaluation."""

import numpy as np
import pytest

from flexarm.models import Trajectory
from flexarm.planning.settle import hold_metrics, hold_trajectory, rigid_hold


def _tip(t, T, amp, zeta, w):
    s = np.clip(t - T, 0, None)
    e = amp * np.exp(-zeta * w * s) * np.cos(w * s) * (t >= T) + 0.004 * (t < T)
    return np.stack([1.2 + e, 1.2 + 0 * e], -1)


@pytest.mark.parametrize("amp,zeta", [(0.04, 0.05), (0.015, 0.0), (0.05, 0.0), (0.03, 0.2)])
def test_against_dense_brute_force(amp, zeta):
    T, S, w, band = 2.0, 1.0, 2 * np.pi * 8.0, 0.02
    goal = (1.2, 1.2)
    t = np.linspace(0, T + S, 3001)
    got = hold_metrics(t, _tip(t, T, amp, zeta, w), goal, T, band, S)
    fine = np.linspace(T, T + S, 300_001)
    err = np.abs(amp * np.exp(-zeta * w * (fine - T)) * np.cos(w * (fine - T)))
    assert got.residual_amplitude == pytest.approx(err.max(), rel=1e-3)
    out = np.flatnonzero(err > band)
    if out.size == 0:
        assert got.settling_time == 0.0 and got.settled
    elif out[-1] == err.size - 1:
        assert got.settling_time is None and not got.settled
    else:
        assert got.settled
        assert got.settling_time == pytest.approx(fine[out[-1]] - T, abs=1e-3)


def test_hold_trajectory_rests_at_goal():
    t = np.linspace(0, 2, 201)
    q = np.stack([np.sin(t), t], -1)
    tr = Trajectory(t=t, q=q, dq=np.cos(t)[:, None] * [1, 0] + [0, 1], ddq=0 * q)
    out, phase = hold_trajectory(tr, 0.5)
    assert out.t[-1] == pytest.approx(2.5)
    assert np.all(np.diff(out.t) > 0)
    hold = phase == "hold"
    assert hold.sum() == 50 and phase[:201].tolist() == ["move"] * 201
    assert np.all(out.q[hold] == q[-1]) and np.all(out.dq[hold] == 0) and np.all(
        out.ddq[hold] == 0)
    same, ph = hold_trajectory(tr, 0.0)
    assert same is tr and set(ph) == {"move"}


def test_rigid_hold_is_trivially_settled():
    h = rigid_hold(0.02, 0.5)
    assert h.settled and h.settling_time == 0.0 and h.residual_amplitude == 0.0
    assert not h.simulated
