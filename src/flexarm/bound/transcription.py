"""Direct transcription of the rigid rest-to-rest optimal control problem for IPOPT.

The motion is cut into N uniform intervals of length h = T/N. The joint acceleration is
the control, linear on each interval from ``a0_k`` to ``a1_k`` (discontinuous at the nodes
unless a jerk bound is given), so the joint rates are piecewise quadratic and the angles
piecewise cubic, *exactly*:

.. math::

    \\dot q_{k+1} = \\dot q_k + \\tfrac{h}{2} (a0_k + a1_k), \\qquad
    q_{k+1} = q_k + h \\dot q_k + h^2 (\\tfrac{a0_k}{3} + \\tfrac{a1_k}{6}) .

There is no integration error; the only discretization is where the path constraints are
imposed. The acceleration bound (linear in t) holds everywhere once it holds at both ends
of every interval; the velocity bound holds everywhere once it holds for the three
Bernstein coefficients of the quadratic rate on every interval (convex hull property);
the torque of eq. (3.1), ``tau = M(q) a + C(q, qdot) + Q(q)``, is imposed at
``torque_points`` (default 5) equally spaced points of every interval, ends included
(one-sided limits at the nodes); joint ranges and the singularity margin are bounds on the
nodal angles. A linear rather than constant control lets the torque follow a
torque-limited arc to O(h^2) (piecewise-constant accelerations converged only as O(h) on
the elbow -1 branch of paper-table3, see docs/bound.md). Between the torque points the
torque can exceed its limit by O(h^2), and the angles can leave their box between nodes:
the solution is therefore re-checked on a 10x finer grid by the planning layer's margin
code (:mod:`flexarm.bound.api`).

Objectives (eq. 3.2, eq. 3.6, ERRATA item 9):

* ``dlcc``: maximize the tip mass m at fixed T (m a decision variable; tau is affine in m);
* ``min-time``: minimize T at fixed m (T a decision variable, h = T/N);
* ``min-effort``: minimize s subject to |tau_i| <= s tau_max,i at fixed T and m.

Constraints shared by all: ``q_0 = q_start``, ``q_N = q_goal``, ``qdot_0 = qdot_N = 0``,
|qdot| <= k_v, |a| <= k_a, |tau| <= tau_max, joint ranges, theta_2..theta_m inside the
open interval (k pi, (k+1) pi) of the start pose shrunk by the singularity margin, and the
static holding torque |Q(q)| <= tau_max at both rest poses. The optional jerk bound J makes
the acceleration continuous (``a0_{k+1} = a1_k``), zero at both ends (the arm starts and
ends at rest with zero acceleration) and bounds its slope, ``|a1_k - a0_k| <= J h``.
"""

from __future__ import annotations

import atexit
import logging
import math
import threading
import time
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from flexarm import kinematics
from flexarm.arm import Arm, Limits, Task
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError, InfeasibleTaskError

from .dynamics import inverse_dynamics_function

__all__ = ["OBJECTIVES", "Solution", "TranscriptionSettings", "abandoned_solves",
           "joint_boxes", "static_mass_limit", "solve_transcription"]

log = logging.getLogger(__name__)

Objective = Literal["dlcc", "min-time", "min-effort"]

FREE: dict[str, str] = {"dlcc": "mass", "min-time": "time", "min-effort": "effort"}
"""The NLP's variable beyond the motion per objective: the tip mass (maximized, what DLCC
finds), T (minimized, what min time finds) or the epigraph bound s of the normalized
torque (min effort, which finds neither); the one place the transcription reads an
objective's name."""

OBJECTIVES: tuple[str, ...] = tuple(FREE)

MASS_MAX = 1e3
"""Default upper bound of the DLCC mass variable, kg (``mass_max``; the same default as the
planner's ``mass_max``). An optimum at this cap is reported "unbounded", not optimal."""

_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

_WAIT_S = 0.05
"""Slice of the main thread's wait for the solver thread, s (its Ctrl-C latency)."""

_ABANDONED: list[threading.Thread] = []


def abandoned_solves() -> list[threading.Thread]:
    """Solver threads an interrupt left running (each stops at IPOPT's next iteration).

    The interpreter must not finalize under them: a thread that calls back into Python
    then is killed by a forced unwind through CasADi's C++ frames and the process aborts
    ("terminate called without an active exception"). At exit they are joined
    (:func:`_join_abandoned`); the command line leaves with ``os._exit`` instead
    (:func:`flexarm.cli.run`), its output being complete.
    """
    return [t for t in _ABANDONED if t.is_alive()]


@atexit.register
def _join_abandoned() -> None:
    for thread in abandoned_solves():
        thread.join()


@dataclass(frozen=True)
class TranscriptionSettings:
    """Discretization and solver settings of the bound.

    Parameters
    ----------
    intervals : int
        Number N of uniform intervals, in [4, 20000].
    jerk : float, tuple of float (one per joint) or None
        Jerk bound J, rad/s^3 (None: no bound).
    max_iter : int
        IPOPT iteration limit.
    tol : float
        IPOPT convergence tolerance.
    verbose : bool
        Show IPOPT's output.
    torque_points : int
        Points per interval (ends included) where the torque bound is imposed, >= 2.
    """

    intervals: int = 200
    jerk: float | None = None
    max_iter: int = 3000
    tol: float = 1e-9
    verbose: bool = False
    torque_points: int = 5

    def __post_init__(self) -> None:
        n = self.intervals
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 4 <= n <= 20000:
            raise ConfigError("--intervals", n, "must be an integer in [4, 20000]")
        object.__setattr__(self, "intervals", int(n))
        if self.jerk is not None:
            j = self.jerk
            if isinstance(j, (tuple, list)):      # per joint (limits.jerk)
                if not j or any(isinstance(v, bool) or not isinstance(v, (int, float))
                                or not math.isfinite(v) or v <= 0 for v in j):
                    raise ConfigError("limits.jerk", list(j), "must be positive numbers "
                                      "(rad/s^3)")
                object.__setattr__(self, "jerk", tuple(float(v) for v in j))
            elif isinstance(j, bool) or not isinstance(j, (int, float)) \
                    or not math.isfinite(j) or j <= 0:
                raise ConfigError("--jerk", j, "must be a positive number (rad/s^3)")
            else:
                object.__setattr__(self, "jerk", float(j))
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int) \
                or self.max_iter < 1:
            raise ConfigError("--max-iter", self.max_iter, "must be a positive integer")
        tp = self.torque_points
        if isinstance(tp, bool) or not isinstance(tp, int) or not 2 <= tp <= 50:
            raise ConfigError("torque_points", tp, "must be an integer in [2, 50]")
        if not (isinstance(self.tol, (int, float)) and 0 < self.tol < 1e-2):
            raise ConfigError("tol", self.tol, "must be in (0, 1e-2)")


@dataclass(frozen=True)
class Solution:
    """The transcription's optimum (node values and the solver's report).

    Attributes
    ----------
    T : float
        Transfer time, s.
    mass : float
        Tip mass, kg.
    effort : float
        Peak |tau_i| / tau_max,i at the constraint points (the min-effort epigraph s).
    q, dq : arrays, shape (N + 1, m)
        Node angles and rates.
    a0, a1 : arrays, shape (N, m)
        Acceleration at the start and at the end of each interval (linear in between).
    success : bool
        IPOPT reported convergence.
    status : str
        IPOPT's return status.
    iterations : int
    solve_s : float
        Wall time of the solve, s.
    mass_cap : float
        Upper bound of the DLCC mass variable, min(static holding limit, ``mass_max``), kg
        (inf for the other objectives).
    mass_static : float
        Static holding limit of the rest poses, kg.
    """

    T: float
    mass: float
    effort: float
    q: np.ndarray
    dq: np.ndarray
    a0: np.ndarray
    a1: np.ndarray
    success: bool
    status: str
    iterations: int
    solve_s: float
    mass_cap: float = math.inf
    mass_static: float = math.inf


def joint_boxes(q0: np.ndarray, q1: np.ndarray, limits: Limits,
                task: Task) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds on the joint angles: joint ranges and the singularity margin.

    theta_2..theta_m must stay in the open interval (k pi, (k+1) pi) that holds the start
    pose (the elbow branch), shrunk by ``task.singularity_margin`` on both sides.

    Returns
    -------
    lo, hi : arrays, shape (m,)

    Raises
    ------
    InfeasibleTaskError
        If the goal pose lies on the other side of a singularity, or outside the box.
    """
    m = q0.size
    lo = np.full(m, -np.inf)
    hi = np.full(m, np.inf)
    if limits.position is not None:
        pos = np.asarray(limits.position, float)
        lo, hi = pos[:, 0].copy(), pos[:, 1].copy()
    s = float(task.singularity_margin)
    band_lo, band_hi = kinematics.singularity_band(q0, s)
    lo[1:] = np.maximum(lo[1:], band_lo)
    hi[1:] = np.minimum(hi[1:], band_hi)
    for name, qq in (("start", q0), ("goal", q1)):
        bad = np.flatnonzero((qq < lo - 1e-12) | (qq > hi + 1e-12))
        if bad.size:
            j = int(bad[0])
            raise InfeasibleTaskError(
                f"the {name} pose has theta{j + 1} = {qq[j]:.6g} rad outside "
                f"[{lo[j]:.6g}, {hi[j]:.6g}] rad (joint range, or the singularity margin "
                f"{s:g} rad on the start pose's elbow branch)")
    return lo, hi


def static_mass_limit(arm: Arm, poses: np.ndarray, inertia: float) -> float:
    """Largest tip mass whose static holding torque |Q(q)| <= tau_max at every pose.

    Q(q) is affine in the mass, so the limit is closed form.

    Parameters
    ----------
    poses : array, shape (P, m)

    Returns
    -------
    float
        kg; negative if the unloaded arm cannot hold one of the poses.
    """
    z = np.zeros_like(poses)
    g0 = rigid.inverse_dynamics(arm, poses, z, z, payload_mass=0.0, payload_inertia=inertia)
    g1 = rigid.inverse_dynamics(arm, poses, z, z, payload_mass=1.0,
                                payload_inertia=inertia) - g0
    tmax = np.asarray(arm.limits.torque, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ub = np.where(g1 > 0, (tmax - g0) / g1, np.where(g1 < 0, (-tmax - g0) / g1, np.inf))
    lim = float(np.min(ub))
    if np.any(np.abs(g0) > tmax):
        return -1.0
    return lim


def _affine_mass(arm: Arm, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, inertia: float,
                 cap: float) -> float:
    """Largest tip mass a sampled motion (N, m) carries within limits.torque, in [0, cap]."""
    t0 = rigid.inverse_dynamics(arm, q, dq, ddq, payload_mass=0.0, payload_inertia=inertia)
    t1 = rigid.inverse_dynamics(arm, q, dq, ddq, payload_mass=1.0, payload_inertia=inertia) - t0
    tmax = np.asarray(arm.limits.torque, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ub = np.where(t1 > 0, (tmax - t0) / t1, np.where(t1 < 0, (-tmax - t0) / t1, np.inf))
    return float(np.clip(np.min(ub), 0.0, cap))


def _rest_to_rest_time(d: np.ndarray, kv: np.ndarray, ka: np.ndarray) -> float:
    """Kinematic lower bound on T: the bang-bang rest-to-rest time of the slowest joint."""
    d = np.abs(d)
    t = np.where(d <= kv**2 / ka, 2 * np.sqrt(d / ka), d / kv + kv / ka)
    return float(np.max(t))


def solve_transcription(arm: Arm, task: Task, q0: np.ndarray, q1: np.ndarray,
                        objective: Objective, *, duration: float | None, payload: float | None,
                        settings: TranscriptionSettings, mass_max: float = MASS_MAX) -> Solution:
    """Build the NLP of the module docstring and solve it with IPOPT.

    Parameters
    ----------
    arm : Arm
        Its payload inertia is the tip's rotary inertia; its payload mass is ignored
        (``payload`` is used).
    task : Task
    q0, q1 : arrays, shape (m,)
        Rest poses (from :func:`flexarm.planning.problems.joint_endpoints`).
    objective : {"dlcc", "min-time", "min-effort"}
    duration : float or None
        T, s, for "dlcc" and "min-effort".
    payload : float or None
        Tip mass, kg, for "min-time" and "min-effort".
    settings : TranscriptionSettings
    mass_max : float
        Upper bound of the DLCC mass, kg (default :data:`MASS_MAX`).

    Returns
    -------
    Solution

    Raises
    ------
    InfeasibleTaskError
        When the task is infeasible before any motion (holding torque, poses, or T below
        the kinematic rest-to-rest time).
    """
    if objective not in OBJECTIVES:
        raise ConfigError("--objective", objective, "must be one of " + ", ".join(OBJECTIVES))
    free = FREE[objective]               # the NLP's variable beyond the motion
    free_mass, free_time, free_effort = free == "mass", free == "time", free == "effort"
    N, m = settings.intervals, arm.n_links
    lim = arm.limits
    kv = np.asarray(lim.velocity, float)
    ka = np.asarray(lim.acceleration, float)
    tmax = np.asarray(lim.torque, float)
    inertia = float(arm.payload.inertia)
    lo, hi = joint_boxes(q0, q1, lim, task)
    m_static = static_mass_limit(arm, np.stack([q0, q1]), inertia)
    if m_static < 0:
        raise InfeasibleTaskError("the unloaded arm cannot hold the start or goal pose: "
                                  "its static gravity torque exceeds limits.torque")
    if not free_mass and payload > m_static:
        raise InfeasibleTaskError(
            f"payload {payload:g} kg: the static holding torque at a rest pose exceeds "
            f"limits.torque = {list(lim.torque)} N m (the arm holds at most {m_static:.6g} kg)")
    T_kin = _rest_to_rest_time(q1 - q0, kv, ka)
    if not free_time and duration < T_kin * (1 - 1e-9):
        raise InfeasibleTaskError(
            f"duration {duration:g} s is below the kinematic rest-to-rest time {T_kin:.6g} s "
            f"of the velocity and acceleration limits")

    f_id = inverse_dynamics_function(arm)
    opti = ca.Opti()
    Q = opti.variable(m, N + 1)
    V = opti.variable(m, N + 1)
    A0h = opti.variable(m, N)                   # a / k_a at the start of each interval
    A1h = opti.variable(m, N)                   # ... and at its end, in [-1, 1]
    kam = ca.repmat(ca.DM(ka), 1, N)
    A0 = kam * A0h
    A1 = kam * A1h
    if free_time:
        T = opti.variable()
        opti.subject_to(opti.bounded(1e-3 * T_kin, T, 1e3 * max(T_kin, 1.0)))
    else:
        T = float(duration)
    h = T / N
    if free_mass:
        mass = opti.variable()
        m_cap = min(m_static, float(mass_max))
        opti.subject_to(opti.bounded(0.0, mass, m_cap))
    else:
        mass = float(payload)
    # exact integration of the piecewise-linear acceleration
    opti.subject_to(Q[:, 1:] == Q[:, :-1] + h * V[:, :-1] + h**2 * (A0 / 3 + A1 / 6))
    opti.subject_to(V[:, 1:] == V[:, :-1] + 0.5 * h * (A0 + A1))
    opti.subject_to(Q[:, 0] == q0)
    opti.subject_to(Q[:, N] == q1)
    opti.subject_to(V[:, 0] == 0)
    opti.subject_to(V[:, N] == 0)
    # |qdot| <= k_v everywhere: the rate is quadratic on each interval, with Bernstein
    # coefficients (v_k, v_k + h a0_k / 2, v_{k+1}); bounding them bounds it (convex hull)
    kvm = ca.repmat(ca.DM(kv), 1, N + 1)
    opti.subject_to(opti.bounded(-kvm, V, kvm))
    opti.subject_to(opti.bounded(-kvm[:, :N], V[:, :-1] + 0.5 * h * A0, kvm[:, :N]))
    opti.subject_to(opti.bounded(-1, A0h, 1))
    opti.subject_to(opti.bounded(-1, A1h, 1))
    for j in range(m):
        if math.isfinite(lo[j]):
            opti.subject_to(Q[j, :] >= lo[j])
        if math.isfinite(hi[j]):
            opti.subject_to(Q[j, :] <= hi[j])
    # torques at P equally spaced points of every interval, both ends included (one-sided
    # limits at the nodes): the state at the fraction sigma of interval k
    fmap = f_id.map(N)
    scale = ca.repmat(ca.DM(1.0 / tmax), 1, N)
    dA = A1 - A0
    taus = []
    for sg in np.linspace(0.0, 1.0, settings.torque_points):
        Qs = Q[:, :-1] + sg * h * V[:, :-1] + h**2 * (A0 * sg**2 / 2 + dA * sg**3 / 6)
        Vs = V[:, :-1] + h * (A0 * sg + dA * sg**2 / 2)
        taus.append(scale * fmap(Qs, Vs, A0 + sg * dA, mass, inertia))
    if free_effort:
        s = opti.variable()
        for tau in taus:
            opti.subject_to(ca.vec(tau) - s <= 0)
            opti.subject_to(ca.vec(tau) + s >= 0)
        opti.subject_to(opti.bounded(0.0, s, 10.0))
    else:
        for tau in taus:
            opti.subject_to(opti.bounded(-1, tau, 1))
    # static holding torque at both rest poses (a fixed payload was checked above)
    if free_mass and arm.gravity > 0:
        z = np.zeros(m)
        for qq in (q0, q1):
            g = f_id(qq, z, z, mass, inertia) / tmax
            opti.subject_to(opti.bounded(-1, g, 1))
    if settings.jerk is not None:
        # continuous acceleration, zero at both ends, slope |a1 - a0| / h <= J
        jb = ca.repmat(ca.DM(np.asarray(settings.jerk, float) / ka), 1, N) * h  # J h / k_a
        opti.subject_to(A0h[:, 1:] == A1h[:, :-1])
        opti.subject_to(A0h[:, 0] == 0)
        opti.subject_to(A1h[:, N - 1] == 0)
        opti.subject_to(ca.vec(A1h - A0h - jb) <= 0)
        opti.subject_to(ca.vec(A1h - A0h + jb) >= 0)
    # objective
    if free_mass:
        opti.minimize(-mass / max(m_cap, 1e-3))
    elif free_time:
        opti.minimize(T / T_kin)
    else:
        opti.minimize(s)
    # initial guess: the straight joint path with a quintic time law
    T0 = float(T_kin * 1.3) if free_time else float(duration)
    tt = np.linspace(0.0, 1.0, N + 1)
    p = 10 * tt**3 - 15 * tt**4 + 6 * tt**5
    dp = (30 * tt**2 - 60 * tt**3 + 30 * tt**4) / T0
    dqg = np.outer(dp, q1 - q0)
    qg = q0 + np.outer(p, q1 - q0)
    opti.set_initial(Q, qg.T)
    opti.set_initial(V, dqg.T)
    ddqg = (30 * (2 * tt - 6 * tt**2 + 4 * tt**3) / T0**2)[:, None] * (q1 - q0)
    opti.set_initial(A0h, (ddqg[:-1] / ka).T)
    opti.set_initial(A1h, (ddqg[1:] / ka).T)
    if free_time:
        opti.set_initial(T, T0)
    if free_mass:
        opti.set_initial(mass, _affine_mass(arm, qg, dqg,
                                            ddqg, inertia, m_cap))
    if free_effort:
        opti.set_initial(s, 1.0)
    # no expand: the mapped SX dynamics keep the MX graph small (4x faster to set up)
    opts = {"expand": False, "print_time": False}
    ipopt = {"max_iter": settings.max_iter, "tol": settings.tol, "sb": "yes",
             "bound_relax_factor": 0.0,
             "print_level": 5 if settings.verbose else 0}
    opti.solver("ipopt", opts, ipopt)
    started = time.perf_counter()
    val = _solve(opti)
    solve_s = time.perf_counter() - started
    stats = opti.stats()
    log.debug("IPOPT timings %s", {k: v for k, v in stats.items() if k.startswith("t_wall")})
    status = str(stats.get("return_status", "unknown"))
    Tv = float(val(T)) if free_time else float(T)
    mv = float(val(mass)) if free_mass else float(mass)
    effort = float(max(np.max(np.abs(np.asarray(val(t)))) for t in taus))
    a0 = (np.asarray(val(A0h)).reshape(m, N) * ka[:, None]).T
    a1 = (np.asarray(val(A1h)).reshape(m, N) * ka[:, None]).T
    return Solution(T=Tv, mass=mv, effort=effort,
                    q=np.asarray(val(Q)).reshape(m, N + 1).T,
                    dq=np.asarray(val(V)).reshape(m, N + 1).T, a0=a0, a1=a1,
                    success=status in _SUCCESS, status=status,
                    iterations=int(stats.get("iter_count", -1)), solve_s=solve_s,
                    mass_cap=m_cap if free_mass else math.inf, mass_static=m_static)


def _solve(opti: ca.Opti):
    """``opti.solve()``'s value function (the last iterate's if IPOPT fails), interruptible.

    In the main thread the solve runs in a helper thread (CasADi releases the GIL) while
    this thread waits in slices of :data:`_WAIT_S`: a Ctrl-C raises KeyboardInterrupt here
    at once (at 20,000 intervals CasADi's own check came only after the solver's
    construction, tens of seconds, and became a failed solve). The interrupt also asks the
    helper to stop at IPOPT's next iteration callback; its result is discarded.
    """
    def run():
        try:
            return opti.solve().value
        except RuntimeError:
            return opti.debug.value

    if threading.current_thread() is not threading.main_thread():
        return run()
    stop = threading.Event()

    def check(_iteration: int) -> None:
        if stop.is_set():
            raise KeyboardInterrupt  # ends the abandoned solve at this iteration

    opti.callback(check)
    box: list = []

    def target() -> None:
        try:
            box.append(run())
        except BaseException as exc:  # pragma: no cover - re-raised below
            box.append(exc)

    worker = threading.Thread(target=target, name="flexarm-ipopt", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(_WAIT_S)
    except BaseException:
        stop.set()
        _ABANDONED.append(worker)
        raise
    if isinstance(box[0], BaseException):  # pragma: no cover - run() catches the solver's
        raise box[0]
    return box[0]
