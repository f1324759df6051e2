"""The hold after arrival: residual vibration and settling (``task.settle_time``).

For t in [T, T + S] the joints rest at the goal (zero rate and acceleration)
while the flexible model integrates on, so the tip of a flexible arm that
arrives swinging keeps swinging. What an engineer asks of such a motion:

``residual_amplitude``
    max over [T, T + S] of |X_tip(t) - X_goal| (deformed tip), m.
``settling_time``
    the time after T from which the tip stays within the band (``task.settle_tolerance``,
    default epsilon) until T + S; 0 if it never leaves it, ``None`` if it is
    outside at T + S (it does not settle within the window). The crossing is
    interpolated linearly between samples.
``settled``
    settling_time is not None.

The rigid model settles trivially: its tip is at the goal from T on
(:func:`rigid_hold`), nothing is simulated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexarm.models import Trajectory

__all__ = ["HoldMetrics", "hold_metrics", "hold_times", "hold_trajectory", "rigid_hold"]


def hold_times(T: float, settle_time: float, spacing: float) -> np.ndarray:
    """Sample times of the hold after T: evenly over (T, T + S], at most ``spacing``
    apart (at least one sample), shape (N_h,), s."""
    S = float(settle_time)
    n_h = max(1, int(math.ceil(S / float(spacing) - 1e-9)))
    return float(T) + np.linspace(0.0, S, n_h + 1)[1:]


def hold_trajectory(traj: Trajectory, settle_time: float, spacing: float | None = None
                    ) -> tuple[Trajectory, np.ndarray]:
    """Append the hold [T, T + S] (joints at rest at the goal) to a motion.

    Parameters
    ----------
    traj : Trajectory
        The motion over [0, T], shape (N, m) arrays.
    settle_time : float
        S >= 0, s.
    spacing : float, optional
        Sample spacing of the hold, s (default: the motion's last spacing).

    Returns
    -------
    trajectory : Trajectory
        Over [0, T + S], N + N_h samples.
    phase : array of str, shape (N + N_h,)
        "move" for t <= T, "hold" after.
    """
    t = np.asarray(traj.t, dtype=float)
    S = float(settle_time)
    N = t.size
    if S <= 0:
        return traj, np.full(N, "move")
    h = float(t[-1] - t[-2]) if spacing is None else float(spacing)
    th = hold_times(t[-1], S, h)
    n_h = th.size
    qh = np.broadcast_to(np.asarray(traj.q)[-1], (n_h, traj.q.shape[1]))
    zh = np.zeros_like(qh)
    out = Trajectory(t=np.concatenate([t, th]), q=np.vstack([traj.q, qh]),
                     dq=np.vstack([traj.dq, zh]), ddq=np.vstack([traj.ddq, zh]))
    return out, np.concatenate([np.full(N, "move"), np.full(n_h, "hold")])


@dataclass(frozen=True)
class HoldMetrics:
    """Residual vibration over the hold.

    Attributes
    ----------
    residual_amplitude : float
        Max tip error over [T, T + S], m.
    settling_time : float or None
        Time after T from which the tip stays within ``band``, s; None if not within S.
    settled : bool
    band : float
        The band used, m.
    window : float
        S, s.
    simulated : bool
        False for the rigid model (trivially settled, nothing simulated).
    """

    residual_amplitude: float
    settling_time: float | None
    settled: bool
    band: float
    window: float
    simulated: bool = True

    def to_dict(self) -> dict:
        """JSON-able dict."""
        return {"residual_amplitude": self.residual_amplitude,
                "settling_time": self.settling_time, "settled": self.settled,
                "settle_band": self.band, "settle_window": self.window,
                "hold_simulated": self.simulated}


def hold_metrics(t: np.ndarray, tip: np.ndarray, goal, T: float, band: float,
                 window: float) -> HoldMetrics:
    """Residual amplitude and settling time from a sampled tip path.

    Parameters
    ----------
    t : array, shape (N,)
        Times over [0, T + S], s.
    tip : array, shape (N, 2)
        Deformed tip, m.
    goal : array, shape (2,)
    T : float
        Arrival time, s.
    band : float
        Settling band, m.
    window : float
        S, s.

    Returns
    -------
    HoldMetrics
    """
    t = np.asarray(t, dtype=float)
    err = np.linalg.norm(np.asarray(tip, dtype=float) - np.asarray(goal, dtype=float), axis=-1)
    sel = t >= T - 1e-12
    th, eh = t[sel], err[sel]
    if th.size == 0:
        raise ValueError("no samples at or after T")
    amp = float(eh.max())
    out = np.flatnonzero(eh > band)
    if out.size == 0:
        settle: float | None = 0.0
    elif out[-1] == eh.size - 1:
        settle = None
    else:
        k = int(out[-1])
        # linear crossing between sample k (outside) and k + 1 (inside)
        e0, e1 = eh[k], eh[k + 1]
        frac = (e0 - band) / (e0 - e1) if e0 != e1 else 1.0
        settle = float(th[k] + frac * (th[k + 1] - th[k]) - T)
    return HoldMetrics(residual_amplitude=amp, settling_time=settle,
                       settled=settle is not None, band=float(band), window=float(window))


def rigid_hold(band: float, window: float) -> HoldMetrics:
    """Hold metrics of the rigid model: the tip is at the goal from T on."""
    return HoldMetrics(residual_amplitude=0.0, settling_time=0.0, settled=True,
                       band=float(band), window=float(window), simulated=False)
