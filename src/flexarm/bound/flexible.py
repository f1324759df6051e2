"""Direct transcription of the flexible arm's optimal control problem (issue 21, part 2).

Prescribed-motion form, the form of ``plan``: the joint accelerations are the controls and
the joint torques are outputs of the joint rows of eq. (5.2).

**Joint motion.** N uniform intervals of length h = T/N; the joint acceleration is
continuous and linear on every interval (nodal values ``a_k``, ``a_0 = a_N = 0``), so the
rates are quadratic and the angles cubic, integrated exactly as in the rigid bound
(:mod:`flexarm.bound.transcription`). A continuous piecewise-linear acceleration is what
the simulator reproduces exactly: between samples it interpolates the joints by the
quintic Hermite of (q, qdot, qddot) (:func:`flexarm.dynamics._kernels.hermite5`), exact
for cubics, so any sampling of this motion is the same motion to the simulator. Zero
accelerations at both ends make the hold after T a true rest.

**Flexible states.** Every interval is cut into ``s`` substeps (default: the simulator's
own split ``s = ceil(h / model.time_step)``); the hold [T, T + S] (``task.settle_time``)
into ``ceil(S / time_step)`` equal steps with the joints at rest at the goal. At every
step n the flexible coordinates, rates, accelerations and the generalized-alpha variable
``(q_f, v_f, qdd_f, a_f)`` are variables, tied by the simulator's generalized-alpha step
(:mod:`flexarm.dynamics.integrate`, rho_inf = :data:`flexarm.dynamics.flexible.RHO_INF`)

.. math::

    (1 - \\alpha_m) a_{n+1} + \\alpha_m a_n = (1 - \\alpha_f) \\ddot q_{n+1}
        + \\alpha_f \\ddot q_n, \\quad
    q_{n+1} = q_n + h \\dot q_n + h^2 ((\\tfrac12 - \\beta) a_n + \\beta a_{n+1}), \\quad
    \\dot q_{n+1} = \\dot q_n + h ((1 - \\gamma) a_n + \\gamma a_{n+1}),

and the residual of the flexible rows of eq. (5.2) at every step,
:func:`flexarm.bound.flexible_dynamics.step_functions` (CasADi expressions executed from
the simulator's own kernels). The start is the simulator's: the static equilibrium of the
start pose (``model.initial = "static"``, a constraint, since the payload may be a
variable) or undeformed, zero rates, and the initial accelerations of
``flexible._initial_accelerations``. Solved exactly, this *is* the simulator's sequence of
steps: re-simulating the joint motion with samples at the NLP's steps gives the NLP's
states to the Newton tolerance (measured, :mod:`flexarm.bound.flexible_api`).

**Constraints** (as ``plan``): |tau| <= tau_max at every step (motion and hold), and the
holding torque at both rest poses (static equilibria at the start and at the goal);
|qddot| <= k_a at the nodes (exact: linear), |qdot| <= k_v on the Bernstein coefficients
of the quadratic rate (exact), the optional jerk bound ``|a_{k+1} - a_k| <= J h``, joint
ranges and the singularity margin at the nodes (re-checked exactly between them by the
verification); the deformed tip within epsilon of the goal at T and at every hold step.
With ``rest``: at T the flexible coordinates equal the static equilibrium of the goal
pose and their rates are zero; no hold is transcribed (the verification simulates it).

**Objectives**: ``dlcc`` maximizes the tip mass at fixed T; ``min-time`` minimizes T at
fixed tip mass (the step sizes h / s scale with T, their number fixed).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from flexarm.arm import Scenario
from flexarm.dynamics import integrate
from flexarm.dynamics.flexible import RHO_INF
from flexarm.errors import ConfigError, InfeasibleTaskError

from .flexible_dynamics import step_functions
from .transcription import _SUCCESS, _rest_to_rest_time, _solve, joint_boxes

__all__ = ["FLEX_OBJECTIVES", "FlexibleSettings", "FlexibleSolution", "StepGrid",
           "WarmStart", "solve_flexible"]

log = logging.getLogger(__name__)

FLEX_OBJECTIVES: tuple[str, ...] = ("dlcc", "min-time")

Hessian = Literal["exact", "limited-memory"]


@dataclass(frozen=True)
class FlexibleSettings:
    """Discretization and solver settings of the flexible bound.

    Parameters
    ----------
    intervals : int
        N uniform intervals of the joint motion, in [4, 2000].
    substeps : int or None
        Generalized-alpha steps per interval (None: ``ceil(h / model.time_step)``, the
        simulator's split), in [1, 1000].
    jerk : float or None
        Jerk bound, rad/s^3.
    rest : bool
        Arrive at rest: q_f(T) the goal's static equilibrium, qdot_f(T) = 0, no hold.
    hessian : {"exact", "limited-memory"}
        IPOPT's Hessian: CasADi's exact Hessian of the Lagrangian, or L-BFGS.
    max_iter : int
    tol : float
    verbose : bool
    """

    intervals: int = 50
    substeps: int | None = None
    jerk: float | None = None
    rest: bool = False
    hessian: Hessian = "exact"
    max_iter: int = 500
    tol: float = 1e-8
    verbose: bool = False

    def __post_init__(self) -> None:
        n = self.intervals
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 4 <= n <= 2000:
            raise ConfigError("--intervals", n, "must be an integer in [4, 2000]")
        object.__setattr__(self, "intervals", int(n))
        s = self.substeps
        if s is not None and (isinstance(s, bool) or not isinstance(s, (int, np.integer))
                              or not 1 <= s <= 1000):
            raise ConfigError("--substeps", s, "must be an integer in [1, 1000]")
        if self.jerk is not None:
            j = self.jerk
            if isinstance(j, bool) or not isinstance(j, (int, float)) or not math.isfinite(j) \
                    or j <= 0:
                raise ConfigError("--jerk", j, "must be a positive number (rad/s^3)")
        if self.hessian not in ("exact", "limited-memory"):
            raise ConfigError("--hessian", self.hessian, "must be 'exact' or 'limited-memory'")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int) \
                or self.max_iter < 1:
            raise ConfigError("--max-iter", self.max_iter, "must be a positive integer")
        if not (isinstance(self.tol, (int, float)) and 0 < self.tol < 1e-2):
            raise ConfigError("tol", self.tol, "must be in (0, 1e-2)")


@dataclass(frozen=True)
class StepGrid:
    """The generalized-alpha steps of the transcription.

    Attributes
    ----------
    intervals, substeps : int
        N and s: N s motion steps of h / s.
    hold_steps : int
        Steps of the hold (0 without one).
    hold_step : float
        Their length S / hold_steps, s.
    """

    intervals: int
    substeps: int
    hold_steps: int
    hold_step: float

    @property
    def motion_steps(self) -> int:
        return self.intervals * self.substeps

    @property
    def steps(self) -> int:
        return self.motion_steps + self.hold_steps

    def times(self, T: float) -> np.ndarray:
        """Step times 0 .. T (+ the hold), shape (steps + 1,), s."""
        t = np.linspace(0.0, T, self.motion_steps + 1)
        th = T + self.hold_step * np.arange(1, self.hold_steps + 1)
        return np.concatenate([t, th])


@dataclass(frozen=True)
class WarmStart:
    """An initial guess: joint nodes and the flexible states at every step.

    Attributes
    ----------
    T, mass : float
    q, dq, a : arrays, shape (N + 1, m)
        Joint angles, rates and accelerations at the nodes.
    qf, vf, af, aa : arrays, shape (steps + 1, n_f), or None
        Flexible coordinates, rates, accelerations and generalized-alpha variable.
    qf_goal : array (n_f,) or None
        Static equilibrium at the goal.
    """

    T: float
    mass: float
    q: np.ndarray
    dq: np.ndarray
    a: np.ndarray
    qf: np.ndarray | None = None
    vf: np.ndarray | None = None
    af: np.ndarray | None = None
    aa: np.ndarray | None = None
    qf_goal: np.ndarray | None = None


@dataclass(frozen=True)
class FlexibleSolution:
    """The transcription's optimum.

    Attributes
    ----------
    T, mass : float
    q, dq, a : arrays, shape (N + 1, m)
    t : array, shape (steps + 1,)
        Step times, s.
    qf, vf, af, aa : arrays, shape (steps + 1, n_f)
    tau : array, shape (steps + 1, m)
        Joint torques at the steps, N m.
    tip : array, shape (steps + 1, 2)
    qf_goal : array (n_f,)
    holding : array, shape (2, m)
        Holding torques at the start and goal poses, N m.
    grid : StepGrid
    success, status, iterations, solve_s
    variables, constraints : int
        Size of the NLP.
    """

    T: float
    mass: float
    q: np.ndarray
    dq: np.ndarray
    a: np.ndarray
    t: np.ndarray
    qf: np.ndarray
    vf: np.ndarray
    af: np.ndarray
    aa: np.ndarray
    tau: np.ndarray
    tip: np.ndarray
    qf_goal: np.ndarray
    holding: np.ndarray
    grid: StepGrid
    success: bool
    status: str
    iterations: int
    solve_s: float
    variables: int
    constraints: int

    def warm(self) -> WarmStart:
        """This solution as a warm start."""
        return WarmStart(T=self.T, mass=self.mass, q=self.q, dq=self.dq, a=self.a, qf=self.qf,
                         vf=self.vf, af=self.af, aa=self.aa, qf_goal=self.qf_goal)


def step_grid(T: float, task, time_step: float, settings: FlexibleSettings) -> StepGrid:
    """The step grid of a transfer time T (hold from ``task.settle_time`` unless rest)."""
    N = settings.intervals
    s = settings.substeps or max(1, int(math.ceil(T / N / time_step - 1e-9)))
    S = 0.0 if settings.rest else float(task.settle_time)
    nh = int(math.ceil(S / time_step - 1e-9)) if S > 0 else 0
    return StepGrid(intervals=N, substeps=s, hold_steps=nh, hold_step=S / nh if nh else 0.0)


def node_motion(q: np.ndarray, dq: np.ndarray, a: np.ndarray, T: float, substeps: int):
    """The joint motion at the motion steps (exact cubic), numeric.

    Parameters
    ----------
    q, dq, a : arrays, shape (N + 1, m)
    T : float
    substeps : int

    Returns
    -------
    qs, vs, as_ : arrays, shape (N s + 1, m)
    """
    N, m = q.shape[0] - 1, q.shape[1]
    h = T / N
    sg = (np.arange(substeps) / substeps)[None, :, None]        # (1, s, 1)
    a0, da = a[:-1, None], (a[1:] - a[:-1])[:, None]
    q0, v0 = q[:-1, None], dq[:-1, None]
    qs = q0 + sg * h * v0 + h**2 * (a0 * sg**2 / 2 + da * sg**3 / 6)
    vs = v0 + h * (a0 * sg + da * sg**2 / 2)
    as_ = a0 + sg * da
    end = lambda x, last: np.vstack([x.reshape(-1, m), last])  # noqa: E731
    return end(qs, q[-1]), end(vs, dq[-1]), end(as_, a[-1])


def _scale(x: np.ndarray | None, nf: int) -> np.ndarray:
    """Variable scale per flexible coordinate from a sampled guess (n_f,)."""
    if x is None or not np.all(np.isfinite(x)):
        return np.ones(nf)
    s = np.max(np.abs(x), axis=0)
    floor = max(float(s.max()) * 1e-3, 1e-12)
    return np.maximum(s, floor)


def solve_flexible(scenario: Scenario, model, chain, objective: str, q0: np.ndarray,
                   q1: np.ndarray, *, duration: float | None, payload: float | None,
                   settings: FlexibleSettings, warm: WarmStart, beta: float,
                   K0: np.ndarray, mass_max: float) -> FlexibleSolution:
    """Build the NLP of the module docstring and solve it with IPOPT.

    Parameters
    ----------
    scenario : Scenario
        Arm (its payload inertia), task, model options (``damping_mass``, ``initial``,
        ``time_step``).
    model : FlexibleModel
    chain : Chain
        The kernel arrays (:meth:`FlexibleModel.chain`).
    objective : {"dlcc", "min-time"}
    q0, q1 : arrays, shape (m,)
    duration : float or None
        T for dlcc.
    payload : float or None
        Tip mass for min-time.
    settings : FlexibleSettings
    warm : WarmStart
        Joint nodes must have N + 1 rows; the flexible states (if given) one row per step
        of :func:`step_grid` at ``warm.T``.
    beta : float
        Stiffness-proportional damping, s (fixed in the NLP).
    K0 : array, shape (n_f, n_f)
    mass_max : float
        Upper bound of the DLCC mass, kg.

    Returns
    -------
    FlexibleSolution
    """
    if objective not in FLEX_OBJECTIVES:
        raise ConfigError("--objective", objective, "the flexible bound has "
                          + ", ".join(FLEX_OBJECTIVES))
    arm, task, opts = scenario.arm, scenario.task, scenario.model
    N, m, nf = settings.intervals, arm.n_links, chain.nf
    lim = arm.limits
    kv = np.asarray(lim.velocity, float)
    ka = np.asarray(lim.acceleration, float)
    tmax = np.asarray(lim.torque, float)
    lo, hi = joint_boxes(q0, q1, lim, task)
    T_kin = _rest_to_rest_time(q1 - q0, kv, ka)
    if objective == "dlcc" and duration < T_kin * (1 - 1e-9):
        raise InfeasibleTaskError(
            f"duration {duration:g} s is below the kinematic rest-to-rest time {T_kin:.6g} s "
            f"of the velocity and acceleration limits")
    T_ref = float(duration) if objective == "dlcc" else float(warm.T)
    grid = step_grid(T_ref, task, opts.time_step, settings)
    s, Ns, Nt = grid.substeps, grid.motion_steps, grid.steps
    am, af_, gam, bet = integrate.alpha_parameters(RHO_INF)
    fun = step_functions(chain, opts.damping_mass, beta, K0)

    opti = ca.Opti()
    Q = opti.variable(m, N + 1)
    V = opti.variable(m, N + 1)
    Ah = opti.variable(m, N - 1)                     # interior nodal a / k_a
    A = ca.horzcat(ca.DM.zeros(m, 1), ca.repmat(ca.DM(ka), 1, N - 1) * Ah,
                   ca.DM.zeros(m, 1))
    if objective == "min-time":
        T = opti.variable()
        opti.subject_to(opti.bounded(0.2 * T_kin, T, 50.0 * max(T_kin, 1.0)))
    else:
        T = float(duration)
    if objective == "dlcc":
        mass = opti.variable()
        opti.subject_to(opti.bounded(0.0, mass, float(mass_max)))
    else:
        mass = float(payload)
    h = T / N
    # joints: exact integration of the continuous piecewise-linear acceleration
    A0, A1 = A[:, :-1], A[:, 1:]
    dA = A1 - A0
    opti.subject_to(Q[:, 1:] == Q[:, :-1] + h * V[:, :-1] + h**2 * (A0 / 3 + A1 / 6))
    opti.subject_to(V[:, 1:] == V[:, :-1] + 0.5 * h * (A0 + A1))
    opti.subject_to(Q[:, 0] == q0)
    opti.subject_to(Q[:, N] == q1)
    opti.subject_to(V[:, 0] == 0)
    opti.subject_to(V[:, N] == 0)
    kvm = ca.repmat(ca.DM(kv), 1, N + 1)
    opti.subject_to(opti.bounded(-kvm, V, kvm))
    opti.subject_to(opti.bounded(-kvm[:, :N], V[:, :-1] + 0.5 * h * A0, kvm[:, :N]))
    opti.subject_to(opti.bounded(-1, Ah, 1))
    for j in range(m):
        if math.isfinite(lo[j]):
            opti.subject_to(Q[j, :] >= lo[j])
        if math.isfinite(hi[j]):
            opti.subject_to(Q[j, :] <= hi[j])
    if settings.jerk is not None:
        jb = ca.repmat(ca.DM(settings.jerk * np.ones(m)), 1, N) * h
        opti.subject_to(ca.vec(dA - jb) <= 0)
        opti.subject_to(ca.vec(dA + jb) >= 0)
    # the joint motion at the motion steps n = 1 .. N s (j-major, then reshaped in time)
    parts_q, parts_v, parts_a = [], [], []
    for j in range(1, s + 1):
        sg = j / s
        parts_q.append(Q[:, :-1] + sg * h * V[:, :-1] + h**2 * (A0 * sg**2 / 2 + dA * sg**3 / 6))
        parts_v.append(V[:, :-1] + h * (A0 * sg + dA * sg**2 / 2))
        parts_a.append(A0 + sg * dA)
    QR = ca.reshape(ca.vertcat(*parts_q), m, Ns)
    VR = ca.reshape(ca.vertcat(*parts_v), m, Ns)
    AR = ca.reshape(ca.vertcat(*parts_a), m, Ns)
    nh = grid.hold_steps
    if nh:
        QR = ca.horzcat(QR, ca.repmat(ca.DM(q1), 1, nh))
        VR = ca.horzcat(VR, ca.DM.zeros(m, nh))
        AR = ca.horzcat(AR, ca.DM.zeros(m, nh))
    # flexible states at every step, scaled by the warm start's magnitudes
    sq, sv, sa, sg_ = (_scale(x, nf) for x in (warm.qf, warm.vf, warm.af, warm.aa))
    sa = np.maximum(sa, sg_)
    raw = [opti.variable(nf, Nt + 1) for _ in range(4)]
    Xq, Xv, Xacc, Xa = (ca.repmat(ca.DM(sc), 1, Nt + 1) * x
                        for sc, x in zip((sq, sv, sa, sa), raw, strict=True))
    Qg_raw = opti.variable(nf)
    Qg = ca.DM(sq) * Qg_raw                           # static equilibrium at the goal
    hrow = ca.repmat(h / s, 1, Ns)
    if nh:
        hrow = ca.horzcat(hrow, ca.DM.ones(1, nh) * grid.hold_step)
    H = ca.repmat(hrow, nf, 1)
    # the generalized-alpha relations, each row in units of its variable's scale
    Sq, Sv, Sa = (ca.repmat(ca.DM(1.0 / x), 1, Nt) for x in (sq, sv, sa))
    opti.subject_to(Sa * ((1 - am) * Xa[:, 1:] + am * Xa[:, :-1]
                          - (1 - af_) * Xacc[:, 1:] - af_ * Xacc[:, :-1]) == 0)
    opti.subject_to(Sq * (Xq[:, 1:] - Xq[:, :-1] - H * Xv[:, :-1]
                          - H**2 * ((0.5 - bet) * Xa[:, :-1] + bet * Xa[:, 1:])) == 0)
    opti.subject_to(Sv * (Xv[:, 1:] - Xv[:, :-1]
                          - H * ((1 - gam) * Xa[:, :-1] + gam * Xa[:, 1:])) == 0)
    # the start: static equilibrium (or undeformed), at rest, the simulator's accelerations
    bp0 = (h / s) ** 2 * bet * (1 - af_) / (1 - am)
    R0, tau0, tip0 = fun.start(Xq[:, 0], Xacc[:, 0], ca.DM(q0), mass, bp0)
    if opts.initial == "static":
        Rs0, _ = fun.static(Xq[:, 0], ca.DM(q0), mass)
        opti.subject_to(Rs0 / ca.DM(_row_scale(chain, sq)) == 0)
    else:
        opti.subject_to(Xq[:, 0] / ca.DM(sq) == 0)
    opti.subject_to(Xv[:, 0] / ca.DM(sv) == 0)
    opti.subject_to((Xa[:, 0] - Xacc[:, 0]) / ca.DM(sa) == 0)
    rs = ca.DM(_row_scale(chain, sq))
    opti.subject_to(R0 / rs == 0)
    # every step: the flexible rows of eq. (5.2)
    R, tau, tip = fun.step.map(Nt)(Xq[:, 1:], Xv[:, 1:], Xacc[:, 1:], QR, VR, AR, mass)
    opti.subject_to(ca.vec(R / ca.repmat(rs, 1, Nt)) == 0)
    Rg, taug = fun.static(Qg, ca.DM(q1), mass)
    opti.subject_to(Rg / rs == 0)
    # torques at every step and both holding torques
    TAU = ca.horzcat(tau0, tau)
    ts = ca.DM(1.0 / tmax)
    opti.subject_to(opti.bounded(-1, ca.repmat(ts, 1, Nt + 1) * TAU, 1))
    opti.subject_to(opti.bounded(-1, ts * taug, 1))
    # the deformed tip within epsilon at T and over the hold
    TIP = ca.horzcat(tip0, tip)
    goal = ca.DM(np.asarray(task.goal, float))
    eps = float(task.tolerance)
    err = TIP[:, Ns:] - ca.repmat(goal, 1, nh + 1)
    opti.subject_to(ca.vec(ca.sum1(err**2)) / eps**2 <= 1)
    if settings.rest:
        opti.subject_to((Xq[:, Ns] - Qg) / ca.DM(sq) == 0)
        opti.subject_to(Xv[:, Ns] / ca.DM(sv) == 0)
    # objective
    if objective == "dlcc":
        opti.minimize(-mass / max(float(warm.mass), 1.0))
    else:
        opti.minimize(T / T_kin)
    # initial guess
    opti.set_initial(Q, warm.q.T)
    opti.set_initial(V, warm.dq.T)
    opti.set_initial(Ah, (warm.a[1:-1] / ka).T)
    if objective == "min-time":
        opti.set_initial(T, float(warm.T))
    if objective == "dlcc":
        opti.set_initial(mass, float(warm.mass))
    for x, val, sc in zip(raw, (warm.qf, warm.vf, warm.af, warm.aa), (sq, sv, sa, sa),
                          strict=True):
        if val is not None and val.shape == (Nt + 1, nf):
            opti.set_initial(x, (val / sc).T)
    if warm.qf_goal is not None:
        opti.set_initial(Qg_raw, warm.qf_goal / sq)
    ipopt = {"max_iter": settings.max_iter, "tol": settings.tol, "sb": "yes",
             "print_level": 5 if settings.verbose else 0,
             "hessian_approximation": settings.hessian,
             # MUMPS' default pivot tolerance (1e-6) gave inaccurate KKT solves here: primal
             # regularization 1e9-1e14 and a stalled solve at N = 20, 10 ms steps; 1e-4
             # converged in 38 iterations (docs/flexible_bound.md)
             "mumps_pivtol": 1e-4, "mumps_pivtolmax": 0.1}
    opti.solver("ipopt", {"expand": True, "print_time": False}, ipopt)
    started = time.perf_counter()
    val = _solve(opti)
    solve_s = time.perf_counter() - started
    stats = opti.stats()
    log.debug("IPOPT timings %s", {k: v for k, v in stats.items() if k.startswith("t_wall")})
    status = str(stats.get("return_status", "unknown"))
    Tv = float(val(T)) if objective == "min-time" else float(T)
    mv = float(val(mass)) if objective == "dlcc" else float(mass)

    def arr(x, rows):
        return np.asarray(val(x), float).reshape(rows, -1).T

    return FlexibleSolution(
        T=Tv, mass=mv, q=arr(Q, m), dq=arr(V, m), a=arr(A, m), t=grid.times(Tv),
        qf=arr(Xq, nf), vf=arr(Xv, nf), af=arr(Xacc, nf), aa=arr(Xa, nf), tau=arr(TAU, m),
        tip=arr(TIP, 2), qf_goal=np.asarray(val(Qg), float).ravel(),
        holding=np.stack([arr(tau0, m)[0], arr(taug, m)[0]]), grid=grid,
        success=status in _SUCCESS, status=status,
        iterations=int(stats.get("iter_count", -1)), solve_s=solve_s,
        variables=int(opti.nx), constraints=int(opti.ng))


def _row_scale(chain, sq: np.ndarray) -> np.ndarray:
    """A force scale per flexible row: the linear stiffness times the coordinate scale."""
    from flexarm.dynamics.flexible import Chain

    lin = Chain(**{**chain.__dict__, "flags": chain.flags * np.array([1, 1, 0, 1])})
    _, K, _ = lin.elastic(np.zeros(chain.n))
    Kff = np.abs(K[chain.m:, chain.m:])
    r = Kff @ sq
    return np.maximum(r, 1e-6 * max(float(r.max()), 1e-12))
