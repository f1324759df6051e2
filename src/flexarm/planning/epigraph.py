"""Epigraph local search on a simulated model: flexible DLCC and minimum time (issue 12).

A flexible candidate's value is a minimum over many smooth functions. At the
spline's DLCC optimum on the large model, joint 1's torque touches its limit at
some fifteen crests of the links' first-mode oscillation (~30 Hz), all within
1e-3 of it (``docs/performance.md``): m*(x) is the lower envelope of as many
smooth surfaces, a narrow bent ridge with a kink along its crest, on which a
simplex on m*(x) (:func:`.multifidelity.polish`) stalls part-way up.

The epigraph form in the design vector x and one scalar v is smooth in each of
its constraints:

DLCC (eq. 3.2), v = m, T fixed
    maximize m subject to c(x, T, m) >= 0;
minimum time (eq. 3.6), v = T, tip mass fixed
    minimize T subject to c(x, T, payload) >= 0;

with c (:func:`sampled_margins`) the margins of one simulated motion at fixed
times: each joint's torque margin at every sample of the uniform grid (and of the
hold after T), the tip's end-point margin at every sample of the hold (at T
without one), the holding torques of the two rest poses, and the exact kinematic
margins (position, velocity, acceleration, singularity, ordering), which need no
simulation. scipy's COBYLA (linear models of the objective and of every
constraint, no derivatives, one simulation per iterate) walks along the ridge.

The result is a *design*: its value is the caller's (the pipeline estimates it
with :func:`.multifidelity.estimate` and verifies the plan on the full model),
because c samples the torque on the uniform grid only, not on the adapted grid's
extra samples, and the hold's end point on its samples.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from flexarm.errors import FlexarmError

from .constraints import endpoint_margin
from .settle import hold_times

__all__ = ["MAX_BLOCKS", "epigraph_search", "hold_samples", "sample_times", "sampled_margins"]

log = logging.getLogger(__name__)

#: Range of v / v0 in the search (the scalar is scaled by its start value).
V_RANGE = (0.5, 1.5)

#: Relative gain in v (v / v0) of a COBYLA run below which the search is not restarted.
#: COBYLA ends when its trust region has shrunk to ``tol``, which on a kinked ridge
#: happens part-way up (spline DLCC, large model, from seed 4's local result: 108
#: iterates to 6.521 kg; restarted at its result with the initial radius, 86 more reach
#: the top, 6.618 kg); a restart while the budget lasts and the last run gained.
RESTART_GAIN = 1e-4

#: Back-off of the exact kinematic margins (position, velocity, acceleration,
#: singularity) in the search: COBYLA converges from the infeasible side, ~1e-5 outside,
#: and a design outside a kinematic limit stays infeasible at every mass, whatever the
#: caller's root search does (spline DLCC small, seed 4: the search's result at the top
#: of the ridge, 6.643 kg on the screening model, was 1e-5 outside the acceleration
#: limit at t = T and was dropped for its best feasible iterate, 6.597 kg). The ordering
#: margin needs none (the profile's repair keeps it), nor the time bounds of minimum
#: time (its root search starts at them).
STATIC_BACKOFF = 1e-4

#: Most blocks per joint of the sampled torque margins: consecutive samples are taken
#: together by their minimum. COBYLA's own work grows with the number of constraints
#: (scipy 1.16's pure-Python PRIMA: ~10 ms per iterate for 500 constraints, ~50 ms for
#: 4000, as much as a simulation of the full model); a block spans a few ms, a small
#: part of a torque crest (the links' first mode, ~30 Hz), so the minimum over it is
#: smooth but for kinks of the size of the difference between neighbouring samples.
MAX_BLOCKS = 250


def _blocks(k: int) -> np.ndarray:
    """Start indices of the blocks of k samples (:data:`MAX_BLOCKS` at most)."""
    size = max(1, math.ceil(k / MAX_BLOCKS))
    return np.arange(0, k, size)


def hold_samples(pb, T: float) -> int:
    """Samples of the hold after T in :meth:`~.base.PlanningProblem.trajectory` (0: none)."""
    if pb.settle_time <= 0:
        return 0
    return hold_times(T, pb.settle_time, pb.hold_spacing(T)).size


def sample_times(pb, T: float, n_hold: int | None = None) -> np.ndarray:
    """Fixed times of the sampled margins of :func:`sampled_margins`, shape (K,), s.

    The uniform grid ``pb.zeta`` times T, then ``n_hold`` samples evenly over
    (T, T + S] (default :func:`hold_samples` at T, those of the simulated hold; a
    search over T keeps its start's count, so that the margins keep their length).
    """
    T = float(T)
    t = pb.zeta * T
    n = hold_samples(pb, T) if n_hold is None else int(n_hold)
    if n > 0 and pb.settle_time > 0:
        t = np.concatenate([t, hold_times(T, pb.settle_time, pb.settle_time / n)])
    return t


#: The exact kinematic margins backed off by :data:`STATIC_BACKOFF`.
KINEMATIC = ("position", "velocity", "acceleration", "singularity")


def _static_index(pb) -> np.ndarray:
    return np.array([i for i, k in enumerate(pb.con_names) if k not in ("torque", "endpoint")],
                    dtype=int)


def _static_margins(pb, x: np.ndarray, T: float) -> np.ndarray:
    """The margins that need no simulation: ``-g`` of ``static_g`` and the objective's
    own (:meth:`~.base.PlanningProblem.epigraph_margins`; for min time the kinematic
    time bounds ``1 - T_v / T`` and ``1 - T_A / T``, eqs. 3.3-3.4: the velocity and
    acceleration limits, which min time has no margin entry for)."""
    static = -pb.static_g(x, T)[_static_index(pb)]
    return np.concatenate([static, pb.epigraph_margins(x, T)])


def sampled_margins(pb, x: np.ndarray, T: float, mass: float, n_hold: int | None = None
                    ) -> np.ndarray:
    """Margins of one candidate at fixed times (>= 0: met), shape (K,).

    Parameters
    ----------
    pb : PlanningProblem
        A flexible model (DLCC or min time).
    x : array, shape (n_var,)
        Design vector (repaired).
    T : float
        Transfer time, s.
    mass : float
        Tip mass, kg.
    n_hold : int, optional
        Samples of the hold (:func:`sample_times`).

    Returns
    -------
    array, shape (K,)
        In this order: joint torque margins ``1 - |tau_j(t_k)| / tau_max,j``
        (eq. 3.2) at the :func:`sample_times` t_k (the response's values there,
        linearly interpolated between its samples), joint-major, each the minimum
        over a block of consecutive samples (:data:`MAX_BLOCKS`); the holding
        torques' margins at the start and goal poses; the end-point margins
        ``1 - |X_tip(t_k) - X_goal| / eps`` at T and the hold's samples (ERRATA
        item 5; at T alone without a hold); the exact kinematic and ordering margins (``-g`` of
        :meth:`~.base.PlanningProblem.static_g`) and, for min time, the velocity
        and acceleration time bounds ``1 - T_v / T``, ``1 - T_A / T`` (eqs.
        3.3-3.4). A failed simulation gives -1 for every sampled entry.
    """
    T = float(T)
    arm, task = pb.scenario.arm, pb.scenario.task
    lim = np.asarray(arm.limits.torque, float)
    static = _static_margins(pb, x, T)
    times = sample_times(pb, T, n_hold)
    n_hold = times.size - pb.zeta.size
    blocks = _blocks(times.size)
    try:
        resp = pb.simulate(x, T, mass)
        hold = pb.holding_torques(mass)
    except FlexarmError as exc:     # SimulationError, or a compensation out of reach
        log.info("simulation failed (x=%s, T=%g, m=%g): %s", x, T, mass, exc)
        n_sampled = blocks.size * lim.size + 2 * lim.size + n_hold + 1
        return np.concatenate([np.full(n_sampled, -1.0), static])
    t = np.asarray(resp.t, float)
    tau = np.asarray(resp.tau, float)
    torque = [np.minimum.reduceat(1.0 - np.abs(np.interp(times, t, tau[:, j])) / lim[j], blocks)
              for j in range(lim.size)]
    holding = (1.0 - np.abs(np.asarray(hold, float)) / lim).ravel()
    th = times[-(n_hold + 1):]                      # T and the hold's samples
    tip = np.column_stack([np.interp(th, t, resp.tip[:, i]) for i in range(2)])
    endpoint = endpoint_margin(tip, task.goal, task.tolerance, th)["endpoint"][0]
    return np.concatenate([*torque, holding, endpoint, static])


def epigraph_search(pb, x0: np.ndarray, v0: float, max_evals: int, step: float,
                    callback=None) -> tuple[list[tuple[np.ndarray, float]], int]:
    """COBYLA on the epigraph form of a flexible DLCC or min-time problem from (x0, v0).

    Parameters
    ----------
    pb : PlanningProblem
        Of an objective with the pipeline's hooks (:attr:`~.base.ObjectiveSpec.multifidelity`:
        DLCC, min time), on a flexible model (the screening or the full one).
    x0 : array, shape (n_var,)
        Start design.
    v0 : float
        Its value: m* (kg, DLCC) or T* (s, min time), e.g. from
        :func:`.multifidelity.estimate`; the scalar is searched as v / v0 in
        :data:`V_RANGE`.
    max_evals : int
        Largest number of simulated iterates; below n_var + 3 nothing is searched
        (COBYLA's first linear models take n_var + 2).
    step : float
        COBYLA's initial trust-region radius (design-vector units; v / v0 alike).
    callback : callable, optional
        ``callback(k)`` after the k-th iterate (progress).

    The exact kinematic margins are required to be at least :data:`STATIC_BACKOFF`.
    COBYLA is restarted at its result with the initial radius ``step`` while the
    budget allows and its last run improved v by more than :data:`RESTART_GAIN`
    (relative to v0).

    Returns
    -------
    designs : list of (x, v)
        COBYLA's last result (it converges from the infeasible side: its iterates near
        the optimum miss the sampled margins by ~1e-5) and, if another, the best
        iterate (of all runs) whose sampled margins are all met; each with its v. The
        designs are to be estimated by the caller: v is a value on the sampled
        margins, not the design's m* or T*. Empty if nothing was searched.
    n_eval : int
        Iterates simulated.
    """
    from scipy.optimize import minimize as sp_minimize

    if not pb.spec.multifidelity:
        pb.epigraph_point(v0)      # raises: the objective has no epigraph form
    x0 = pb.repair(np.asarray(x0, float)[None])[0]
    n = x0.size
    if max_evals < n + 3 or not (math.isfinite(v0) and v0 > 0):
        return [], 0            # COBYLA's first linear model alone takes n + 2 iterates
    sign = pb.spec.sign                               # minimized: -m or T
    best = {"x": None, "v": math.nan}
    count = [0]
    lo_v, hi_v = V_RANGE
    hi_v = min(hi_v, pb.value_cap / v0)

    def design(z):
        return (pb.repair(np.clip(z[:n], pb.xl, pb.xu)[None])[0],
                float(np.clip(z[n], lo_v, hi_v)) * v0)

    T0 = pb.epigraph_point(v0)[0]
    n_hold = hold_samples(pb, T0)
    names = [pb.con_names[i] for i in _static_index(pb)]
    backoff = np.array([STATIC_BACKOFF if k in KINEMATIC else 0.0 for k in names]
                       + [0.0] * pb.epigraph_margins(x0, T0).size)

    def cons(z):
        count[0] += 1
        x, v = design(z)
        c = sampled_margins(pb, x, *pb.epigraph_point(v), n_hold)
        c[c.size - backoff.size:] -= backoff
        if np.all(c >= 0) and (best["x"] is None or sign * v < sign * best["v"]):
            best.update(x=x, v=v)
        if callback is not None:
            callback(count[0])
        return c

    bounds = [(float(a), float(b)) for a, b in zip(pb.xl, pb.xu, strict=True)] + [(lo_v, hi_v)]
    z = np.append(x0, 1.0)
    last = design(z)
    while max_evals - count[0] >= n + 3:
        res = sp_minimize(lambda zz: sign * zz[n], z, method="COBYLA",
                          constraints=[{"type": "ineq", "fun": cons}], bounds=bounds,
                          options={"maxiter": int(max_evals - count[0]),
                                   "rhobeg": float(step), "tol": 1e-6})
        z_new = np.asarray(res.x, float)
        gain = sign * (z[n] - z_new[n])              # > 0: better v
        z, last = z_new, design(z_new)
        if gain <= RESTART_GAIN:
            break
    out = [last]
    if best["x"] is not None and np.max(np.abs(best["x"] - out[0][0])) > 1e-9:
        out.append((best["x"], best["v"]))
    return out, count[0]
