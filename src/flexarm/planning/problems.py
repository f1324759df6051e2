"""Planning problems over the profile design vector, in the optimizer's Problem form.

Each problem maps a batch ``X`` of design vectors (shape (B, n_var), the
profile's ``(za1, zb1, ..., zam, zbm)``) to ``F`` (B,), minimized, and
``G`` (B, n_con), feasible iff ``G <= 0``; ``G`` holds the negated margins of
:mod:`flexarm.planning.constraints` (listed in ``con_names``).

DLCC (eq. 3.2)
    ``F = -m*`` where m* is the largest tip mass for which the candidate meets
    every constraint at the fixed transfer time T.

    *Rigid model*: the torque is affine in the tip mass,
    ``tau(m) = tau_0 + m tau_1`` (also with a tip inertia affine in m, see
    :class:`TipInertia`), so each sample and joint bounds m on one side and the
    maximum is closed-form over the grid.

    *Flexible models*: the response is not affine in m (the payload changes the
    vibration) and the end-point accuracy can bind, so m* is the root of
    ``phi(m) = min(torque margin, end-point margin)`` found by a bracketed
    Brent search started from the rigid closed form (one simulation per
    function value).
Minimum time (eq. 3.6)
    ``F = T*``, the smallest feasible transfer time at a fixed tip mass.

    *Rigid model*: T* = max(T_v, T_A, T_lower) from the bands of
    :mod:`flexarm.planning.timescale`, feasible iff T* <= T_upper.

    *Flexible models*: flexible dynamics do **not** scale with 1/T^2 (the
    vibration excited by the motion depends on T relative to the natural
    periods, and the deformed-tip accuracy at T is a property of the whole
    history), so T* is found by a bracketed search on T with one simulation
    per trial: start at the rigid T*, expand geometrically until feasible,
    then Brent on ``phi(T) = min(torque margin, end-point margin)``. The
    kinematic bound max(T_v, T_A) is exact for every model and is checked
    first. The feasible set in T need not be an interval for flexible links;
    the search returns the lower end of the first feasible region found above
    the kinematic bound.
Minimum effort (ERRATA item 9, the paper's Table-2 validation objective)
    At fixed T and tip mass, ``F = max_{t,i} |tau_i| / tau_max,i`` ("peak",
    default) or ``F = (1/T) integral sum_i (tau_i / tau_max,i)^2 dt``
    ("integral").

All problems are picklable (the model is created lazily in each process).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Literal

import numpy as np
from scipy.integrate import trapezoid
from scipy.optimize import brentq

from flexarm import kinematics
from flexarm.arm import Arm, Scenario
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError, SimulationError
from flexarm.models import Response, Trajectory, get_model
from flexarm.profiles import Profile, adapted_grid

from .constraints import (
    CONSTRAINTS,
    PER_PIECE,
    BatchMargins,
    Margin,
    constraint_grid,
    endpoint_margin,
    exact_kinematic_margins,
    motion_margins,
    order_margin,
    simulation_grid,
    torque_margin,
    with_rest_samples,
)
from .timescale import TimeBands, kinematic_times, rigid_time_terms, time_bands

__all__ = [
    "Candidate",
    "DLCCProblem",
    "MinEffortProblem",
    "MinTimeProblem",
    "PlanningProblem",
    "TipInertia",
    "joint_endpoints",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TipInertia:
    """Tip rotary inertia as an affine function of the tip mass (eq. 2.3).

    ``I_tip(m) = constant + radius**2 * m`` (a payload of radius of gyration
    ``radius`` plus a fixed gripper inertia ``constant``). Affine, so the rigid
    DLCC stays closed-form.
    """

    constant: float = 0.0
    radius: float = 0.0

    def __post_init__(self) -> None:
        for name in ("constant", "radius"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"tip_inertia.{name}", v, "must be a number >= 0")

    def __call__(self, mass):
        return self.constant + self.radius**2 * np.asarray(mass, dtype=float)


def joint_endpoints(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal joint angles from the task's points and elbow branch."""
    lengths = scenario.arm.lengths
    q0 = kinematics.inverse(lengths, scenario.task.start, scenario.task.elbow)
    q1 = kinematics.inverse(lengths, scenario.task.goal, scenario.task.elbow, seed=None
                            if len(lengths) == 2 else q0)
    return np.asarray(q0, float), np.asarray(q1, float)


@dataclass(frozen=True)
class Candidate:
    """Full evaluation of one design vector (used for the optimum and re-checks).

    Attributes
    ----------
    x : array, shape (n_var,)
    value : float
        Objective in its natural sign and unit (kg, s or 1); nan if infeasible.
    feasible : bool
    duration : float
        T used, s.
    payload : float
        Tip mass used, kg.
    margins : tuple of Margin
        Every margin at (T, payload), :data:`CONSTRAINTS` order.
    trajectory : Trajectory
    response : Response or None
        None if the simulation failed.
    info : dict
        Extra facts: binding constraint, time bands, number of simulations...
    """

    x: np.ndarray
    value: float
    feasible: bool
    duration: float
    payload: float
    margins: tuple[Margin, ...]
    trajectory: Trajectory
    response: Response | None
    info: dict = field(default_factory=dict)


class PlanningProblem:
    """Common machinery: the path on the constraint grid, margins, simulations.

    Parameters
    ----------
    scenario : Scenario
    profile : Profile
    duration : float, optional
        Transfer time T, s (default ``scenario.task.duration``; ignored by
        :class:`MinTimeProblem`).
    payload : float, optional
        Tip mass, kg (default the arm's; ignored by :class:`DLCCProblem`).
    tip_inertia : TipInertia, optional
        Tip inertia as a function of the mass (default: the arm's constant
        inertia).
    min_samples : int
        Minimum size of the uniform grid the flexible models integrate on
        (:func:`constraint_grid`).
    per_piece : int
        Samples between consecutive break points of the adapted grid of the
        sampled margins (:data:`~.constraints.PER_PIECE`).

    Notes
    -----
    Kinematic margins are exact (from the profile's pieces); torques are
    sampled on the adapted grid (rigid model) or on the union of the uniform
    grid and the adapted grid (flexible models), plus the two rest poses
    (:mod:`flexarm.planning.constraints`).
    """

    objective: ClassVar[str] = ""
    unit: ClassVar[str] = ""

    def __init__(self, scenario: Scenario, profile: Profile, *, duration: float | None = None,
                 payload: float | None = None, tip_inertia: TipInertia | None = None,
                 min_samples: int = 2001, per_piece: int = PER_PIECE) -> None:
        if profile.n_joints != scenario.arm.n_links:
            raise ConfigError("profile", profile.n_joints,
                              f"needs {scenario.arm.n_links} joints")
        self.scenario = scenario
        self.profile = profile
        self.duration = float(scenario.task.duration if duration is None else duration)
        if not self.duration > 0:
            raise ConfigError("duration", duration, "must be > 0")
        self.payload = float(scenario.arm.payload.mass if payload is None else payload)
        if not self.payload >= 0:
            raise ConfigError("payload", payload, "must be >= 0")
        self.tip_inertia = (TipInertia(constant=scenario.arm.payload.inertia)
                            if tip_inertia is None else tip_inertia)
        self.q0, self.q1 = joint_endpoints(scenario)
        self.zeta = constraint_grid(scenario.model.grid, min_samples)
        if isinstance(per_piece, bool) or not isinstance(per_piece, (int, np.integer)) \
                or per_piece < 1:
            raise ConfigError("per_piece", per_piece, "must be an integer >= 1")
        self.per_piece = int(per_piece)
        self.kind = scenario.model.kind
        #: Use the rigid closed forms (bands, affine payload); False forces the
        #: simulation-based searches of the flexible models (also on "rigid").
        self.closed_form = self.kind == "rigid"
        xl, xu = profile.bounds()
        if profile.n_params == 0:
            raise ConfigError("profile", type(profile).__name__,
                              "has no design variables to optimize")
        self.xl = np.asarray(xl, dtype=float)
        self.xu = np.asarray(xu, dtype=float)
        self.n_var = int(profile.n_params)
        self.n_con = len(self.con_names)
        self.n_sim = 0
        self._model = None

    # -- pickling: the model is rebuilt lazily -------------------------------------
    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_model"] = None
        return state

    @property
    def model(self):
        """The dynamics model of ``scenario.model`` (created on first use)."""
        if self._model is None:
            self._model = get_model(self.scenario.model)
        return self._model

    @property
    def rigid(self) -> bool:
        """True if the rigid closed forms are used (vectorized over the batch)."""
        return self.closed_form

    con_names: ClassVar[tuple[str, ...]] = CONSTRAINTS
    rigid_chunk: ClassVar[int] = 4

    def repair(self, X: np.ndarray) -> np.ndarray:
        """The profile's repair (e.g. clip to the bounds and sort (za, zb) pairs)."""
        return self.profile.repair(np.atleast_2d(X))

    def pieces(self, X: np.ndarray):
        """The profile of a batch as a PiecewisePoly, breaks (B, m, P + 1)."""
        return self.profile.pieces(np.atleast_2d(X), self.q0, self.q1)

    def path(self, X: np.ndarray, pp=None):
        """Profile on the adapted grid.

        Returns
        -------
        zeta : array, shape (B, N)
        q, dq, ddq : arrays, shape (B, N, m)
            q and its zeta-derivatives.
        """
        pp = self.pieces(X) if pp is None else pp
        zeta = adapted_grid(pp, self.per_piece)
        return (zeta, *pp.evaluate(zeta))

    def sim_zeta(self, x: np.ndarray) -> np.ndarray:
        """Normalized times one candidate is simulated on, shape (N,), increasing.

        The adapted grid for the rigid model, its union with the uniform grid
        :attr:`zeta` for the flexible models (integration grid).
        """
        pp = self.pieces(x)
        return simulation_grid(pp, 0, None if self.kind == "rigid" else self.zeta,
                               self.per_piece)

    def holding_torques(self, mass: float) -> np.ndarray:
        """Static holding torques at the start and goal poses, shape (2, m), N m.

        Rigid model: the gravity vector with the payload. Flexible models: the
        joint torque of the arm held at rest in static equilibrium (a short
        rest simulation per pose, cached per mass).
        """
        mass = float(mass)
        cache = self.__dict__.setdefault("_holding", {})
        if mass not in cache:
            arm = self.arm_with(mass)
            poses = np.stack([self.q0, self.q1])
            if self.kind == "rigid":
                cache[mass] = rigid.gravity(arm, poses)
            else:
                rows = []
                dt = self.scenario.model.time_step
                for q in poses:
                    qq = np.broadcast_to(q, (3, q.size)).copy()
                    z = np.zeros_like(qq)
                    resp = self.model.prescribed(arm, Trajectory(t=np.arange(3) * dt, q=qq,
                                                                 dq=z, ddq=z))
                    self.n_sim += 1
                    rows.append(np.asarray(resp.tau[0], float))
                cache[mass] = np.stack(rows)
        return cache[mass]

    def arm_with(self, mass: float) -> Arm:
        """The arm carrying tip mass ``mass`` (inertia from :attr:`tip_inertia`)."""
        return self.scenario.arm.with_payload(float(mass), float(self.tip_inertia(mass)))

    def trajectory(self, x: np.ndarray, T: float) -> Trajectory:
        """One candidate's trajectory over [0, T] on :meth:`sim_zeta`."""
        z = self.sim_zeta(x)
        q, dq, ddq = self.pieces(x).evaluate(z[None])
        return Trajectory(t=z * T, q=q[0], dq=dq[0] / T, ddq=ddq[0] / T**2)

    def simulate(self, x: np.ndarray, T: float, mass: float) -> Response:
        """Model response of one candidate (raises SimulationError)."""
        self.n_sim += 1
        return self.model.prescribed(self.arm_with(mass), self.trajectory(x, T))

    # -- margins -------------------------------------------------------------------
    def _static_margins(self, X, pp, T) -> dict:
        """Exact kinematic and ordering margins at time scale T (B,) for a batch."""
        parts = exact_kinematic_margins(pp, T, self.scenario.arm.limits, self.scenario.task)
        parts.update(order_margin(X, self.profile))
        return parts

    def rigid_margins(self, X: np.ndarray, T, mass) -> BatchMargins:
        """All margins of a batch on the rigid model at times T and masses (B,)."""
        X = np.atleast_2d(X)
        B = X.shape[0]
        T = np.broadcast_to(np.asarray(T, float), (B,))
        mass = np.broadcast_to(np.asarray(mass, float), (B,))
        pp = self.pieces(X)
        parts = self._static_margins(X, pp, T)
        zeta, q, dq, ddq = with_rest_samples(*self.path(X, pp), self.q0, self.q1)
        Tb = T[:, None, None]
        tau = rigid.inverse_dynamics(self.scenario.arm, q, dq / Tb, ddq / Tb**2,
                                     payload_mass=mass[:, None],
                                     payload_inertia=self.tip_inertia(mass)[:, None])
        t = zeta * T[:, None]
        parts.update(torque_margin(t, tau, self.scenario.arm.limits))
        tip = kinematics.forward(self.scenario.arm.lengths, pp.value(np.ones((B, 1)))[:, 0])
        parts.update(endpoint_margin(tip, self.scenario.task.goal, self.scenario.task.tolerance,
                                     T))
        return BatchMargins.merge(parts)

    def response_margins(self, x: np.ndarray, resp: Response, T: float,
                         mass: float | None = None) -> BatchMargins:
        """All margins of one candidate from a model response (any model).

        Kinematic margins exact, torque on the response's samples and the two
        rest poses (:meth:`holding_torques` at ``mass``).
        """
        mass = self.payload if mass is None else mass
        return motion_margins(self.scenario, self.profile, x, resp, T,
                              holding=self.holding_torques(mass))

    def phi(self, x: np.ndarray, T: float, mass: float) -> float:
        """min(torque margin, end-point margin) of one candidate (one simulation).

        A failed simulation counts as violated (-1).
        """
        try:
            resp = self.simulate(x, T, mass)
        except SimulationError as exc:
            log.info("simulation failed (x=%s, T=%g, m=%g): %s", x, T, mass, exc)
            return -1.0
        bm = self.response_margins(x, resp, T, mass)
        return float(min(bm.value["torque"][0], bm.value["endpoint"][0]))

    # -- evaluation ------------------------------------------------------------------
    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Objective F (B,) to minimize and constraints G (B, n_con)."""
        X = self.repair(X)
        if self.rigid:
            # chunks of a few rows keep the (rows, N, m) temporaries in cache: a whole
            # population at once is slower than one row at a time on a 2001-sample grid
            parts = [self._evaluate_rigid(X[i:i + self.rigid_chunk])
                     for i in range(0, X.shape[0], self.rigid_chunk)]
            return (np.concatenate([p[0] for p in parts]),
                    np.concatenate([p[1] for p in parts]))
        F = np.empty(X.shape[0])
        G = np.empty((X.shape[0], self.n_con))
        for b in range(X.shape[0]):
            F[b], G[b] = self._evaluate_flexible(X[b])
        return F, G

    def _evaluate_rigid(self, X):  # pragma: no cover - abstract
        raise NotImplementedError

    def _evaluate_flexible(self, x):  # pragma: no cover - abstract
        raise NotImplementedError

    def solve(self, x: np.ndarray) -> tuple[float, float, float, dict]:
        """(value, T, mass, info) of one candidate: the objective's natural value."""
        raise NotImplementedError

    def value_of(self, F: np.ndarray) -> np.ndarray:
        """Objective in natural sign from the minimized F."""
        return np.asarray(F, dtype=float)

    def candidate(self, x: np.ndarray) -> Candidate:
        """Evaluate one design vector fully: value, every margin and the response."""
        x = self.repair(np.asarray(x, float))[0]
        value, T, mass, info = self.solve(x)
        if not (math.isfinite(T) and T > 0):
            T = self.duration
        traj = self.trajectory(x, T)
        try:
            resp = self.model.prescribed(self.arm_with(mass), traj)
            self.n_sim += 1
            bm = self.response_margins(x, resp, T, mass)
        except SimulationError as exc:
            resp = None
            info["simulation_error"] = str(exc)
            bm = None
        if bm is None:
            margins: tuple[Margin, ...] = ()
            feasible = False
        else:
            margins = bm.record(0)
            feasible = bool(all(mg.value >= -self._feas_tol for mg in margins))
        feasible = feasible and bool(info.get("feasible", True)) and math.isfinite(value)
        return Candidate(x=x, value=float(value), feasible=feasible,
                         duration=float(T), payload=float(mass), margins=margins,
                         trajectory=traj, response=resp, info=info)

    _feas_tol: ClassVar[float] = 1e-9


class DLCCProblem(PlanningProblem):
    """Maximum dynamic load carrying capacity at fixed T (eq. 3.2).

    Extra parameters
    ----------------
    mass_max : float
        Upper end of the search for m*, kg (default 1000). A candidate whose m*
        reaches it is reported with ``info["unbounded"] = True`` and the result
        status "unbounded" (the value is the cap, a lower bound of m*); raise
        it to search further.
    mass_tol : float
        Absolute tolerance of the flexible root-find, kg.
    """

    objective = "dlcc"
    unit = "kg"

    def __init__(self, scenario: Scenario, profile: Profile, *, mass_max: float = 1e3,
                 mass_tol: float = 1e-4, **kw: Any) -> None:
        for name, v in (("mass_max", mass_max), ("mass_tol", mass_tol)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) \
                    or not (math.isfinite(v) and v > 0):
                raise ConfigError(name, v, "must be a finite number > 0 (kg)")
        self.mass_max = float(mass_max)
        self.mass_tol = float(mass_tol)
        super().__init__(scenario, profile, **kw)

    def value_of(self, F):
        return -np.asarray(F, dtype=float)

    def rigid_mass_bounds(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Closed-form tip-mass interval of the torque limit, rigid model.

        With ``tau = tau_0 + m tau_1`` every sample and joint gives
        ``-tau_max <= tau_0 + m tau_1 <= tau_max``, a bound on m of either sign.

        Returns
        -------
        dict
            ``m_lo``, ``m_hi`` (B,): the interval (m_hi capped at ``mass_max``);
            ``t_hi`` (B,), ``j_hi`` (B,): sample time and joint of the bound m_hi.
        """
        X = np.atleast_2d(X)
        T = self.duration
        zeta, q, dq, ddq = with_rest_samples(*self.path(X), self.q0, self.q1)
        arm = self.scenario.arm
        i0 = float(self.tip_inertia(0.0))
        i1 = float(self.tip_inertia(1.0)) - i0
        tau0 = rigid.inverse_dynamics(arm, q, dq / T, ddq / T**2, payload_mass=0.0,
                                      payload_inertia=i0)
        tau1 = rigid.inverse_dynamics(arm, q, dq / T, ddq / T**2, payload_mass=1.0,
                                      payload_inertia=i0 + i1) - tau0
        tmax = np.asarray(arm.limits.torque, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(tau1 > 0, (tmax - tau0) / tau1,
                          np.where(tau1 < 0, (-tmax - tau0) / tau1, np.inf))
            lo = np.where(tau1 > 0, (-tmax - tau0) / tau1,
                          np.where(tau1 < 0, (tmax - tau0) / tau1, -np.inf))
        bad = (tau1 == 0) & (np.abs(tau0) > tmax)
        up = np.where(bad, -np.inf, up)
        lo = np.where(bad, np.inf, lo)
        B, N, m = up.shape
        flat = up.reshape(B, -1)
        k = np.argmin(flat, axis=1)
        m_hi = np.minimum(flat[np.arange(B), k], self.mass_max)
        m_lo = lo.reshape(B, -1).max(axis=1)
        it, j = np.divmod(k, m)
        return {"m_lo": m_lo, "m_hi": m_hi, "t_hi": zeta[np.arange(B), it] * T, "j_hi": j}

    def _evaluate_rigid(self, X):
        mb = self.rigid_mass_bounds(X)
        m_star = np.maximum(mb["m_hi"], 0.0)
        bm = self.rigid_margins(X, self.duration, m_star)
        G = bm.G(self.con_names)
        return -np.where(mb["m_hi"] >= np.maximum(mb["m_lo"], 0.0), mb["m_hi"], 0.0), G

    def flexible_mass(self, x: np.ndarray) -> tuple[float, dict]:
        """m* of one candidate on a flexible model by a bracketed Brent search.

        Returns
        -------
        m_star : float
            Largest tip mass with phi(m) >= 0 on the bracket found (nan if
            phi(0) < 0).
        info : dict
            ``phi0``, ``bracket``, ``n_sim``.
        """
        n0 = self.n_sim
        T = self.duration
        phi0 = self.phi(x, T, 0.0)
        if phi0 < 0:
            return math.nan, {"phi0": phi0, "n_sim": self.n_sim - n0}
        guess = float(self.rigid_mass_bounds(x)["m_hi"][0])
        guess = min(max(guess, 0.1), self.mass_max)
        lo, flo = 0.0, phi0
        hi, fhi = guess, self.phi(x, T, guess)
        while fhi >= 0 and hi < self.mass_max:
            lo, flo = hi, fhi
            hi = min(self.mass_max, max(1.5 * hi, hi + 0.5))
            fhi = self.phi(x, T, hi)
        if fhi >= 0:
            return self.mass_max, {"phi0": phi0, "n_sim": self.n_sim - n0,
                                   "bracket": [lo, hi]}
        if lo == 0.0 and guess > 0.2:
            # tighten the lower end with a secant-free shrink towards the root
            mid = 0.7 * hi
            fmid = self.phi(x, T, mid)
            if fmid >= 0:
                lo, flo = mid, fmid
            else:
                hi, fhi = mid, fmid
        if flo == 0.0:
            return lo, {"phi0": phi0, "n_sim": self.n_sim - n0, "bracket": [lo, hi]}
        root = brentq(lambda mm: self.phi(x, T, mm), lo, hi, xtol=self.mass_tol,
                      rtol=1e-10, maxiter=60)
        # brentq's root may sit on the infeasible side by < xtol: step back inside.
        m_star = float(root)
        for _ in range(3):
            if self.phi(x, T, m_star) >= 0:
                break
            m_star = max(lo, m_star - self.mass_tol)
        return m_star, {"phi0": phi0, "n_sim": self.n_sim - n0, "bracket": [lo, hi]}

    def _evaluate_flexible(self, x):
        T = self.duration
        X = x[None]
        parts = self._static_margins(X, self.pieces(X), np.array([T]))
        static_names = ("position", "velocity", "acceleration", "singularity", "order")
        g = np.array([-parts[k][0][0] if k in parts else 0.0 for k in self.con_names])
        g = np.where(np.isposinf(-g), -1.0, g)
        if np.any(g[[self.con_names.index(k) for k in static_names]] > 0):
            g[self.con_names.index("torque")] = 0.0
            g[self.con_names.index("endpoint")] = 0.0
            return 0.0, g
        m_star, info = self.flexible_mass(x)
        if not math.isfinite(m_star):
            g[self.con_names.index("torque")] = -info["phi0"]
            g[self.con_names.index("endpoint")] = 0.0
            return 0.0, g
        g[self.con_names.index("torque")] = 0.0
        g[self.con_names.index("endpoint")] = 0.0
        return -m_star, g

    def solve(self, x):
        if self.rigid:
            mb = self.rigid_mass_bounds(x)
            ok = mb["m_hi"][0] >= max(mb["m_lo"][0], 0.0)
            m = float(mb["m_hi"][0]) if ok else math.nan
            info = {"binding_time": float(mb["t_hi"][0]), "binding_joint": int(mb["j_hi"][0]) + 1,
                    "mass_interval": [float(mb["m_lo"][0]), float(mb["m_hi"][0])],
                    "feasible": bool(ok)}
        else:
            m, info = self.flexible_mass(x)
            info["feasible"] = bool(math.isfinite(m))
        info["mass_max"] = self.mass_max
        info["unbounded"] = bool(math.isfinite(m) and m >= self.mass_max)
        if info["unbounded"]:
            info.pop("binding_time", None)
            info.pop("binding_joint", None)
        return m, self.duration, (m if math.isfinite(m) else 0.0), info


class MinTimeProblem(PlanningProblem):
    """Minimum transfer time at a fixed tip mass (eq. 3.6).

    Extra parameters
    ----------------
    time_tol : float
        Absolute tolerance of the flexible search on T, s.
    time_max : float
        Largest T tried by the flexible search, s.
    """

    objective = "min-time"
    unit = "s"
    con_names = ("position", "singularity", "order", "endpoint", "torque")

    def __init__(self, scenario: Scenario, profile: Profile, *, time_tol: float = 1e-5,
                 time_max: float = 60.0, **kw: Any) -> None:
        self.time_tol = float(time_tol)
        self.time_max = float(time_max)
        self._static_goal_error: float | None = None
        super().__init__(scenario, profile, **kw)
        if np.allclose(self.q0, self.q1, rtol=0.0, atol=1e-12):
            raise ConfigError("task.goal", list(scenario.task.goal),
                              "equals task.start: a motion of zero length has no minimum "
                              "transfer time (T* = 0); give a goal away from the start")

    def bands(self, X: np.ndarray) -> TimeBands:
        """Rigid time bands of a batch (eqs. 3.3-3.5) at the problem's tip mass."""
        pp = self.pieces(X)
        _, q, dq, ddq = with_rest_samples(*self.path(X, pp), self.q0, self.q1)
        mass = self.payload
        h, Q = rigid_time_terms(self.scenario.arm, q, dq, ddq, payload_mass=mass,
                                payload_inertia=float(self.tip_inertia(mass)))
        lim = self.scenario.arm.limits
        tb = time_bands(dq, ddq, h, Q, lim.velocity, lim.acceleration, lim.torque)
        # the kinematic bounds exactly, from the pieces' peaks (eq. 3.3)
        T_v, T_A = kinematic_times(pp, lim.velocity, lim.acceleration)
        return replace(tb, T_v=T_v, T_A=T_A)

    def _evaluate_rigid(self, X):
        tb = self.bands(X)
        Tmin = tb.T_min
        Tk = np.maximum(tb.T_v, tb.T_A)
        finite = np.isfinite(Tmin)
        T_eval = np.where(finite, Tmin, Tk)
        bm = self.rigid_margins(X, T_eval, self.payload)
        G = bm.G(self.con_names)
        with np.errstate(invalid="ignore", divide="ignore"):
            g_t = np.where(finite, (Tmin - tb.T_upper) / Tmin, 1.0 - bm.value["torque"])
        # clamp the feasible side at -1: an unbounded torque band gives g_t = -inf, which
        # breaks finite-difference gradients (SLSQP) although Deb's rules do not mind
        G[:, self.con_names.index("torque")] = np.where(
            finite & (g_t <= 0), np.maximum(np.minimum(g_t, 0), -1.0), np.maximum(g_t, 1e-12))
        return T_eval, G

    def static_goal_error(self) -> float:
        """Tip error of the arm held at rest at the goal pose with the payload, m.

        The flexible models start from static equilibrium, so a short hold gives the
        static sag at the goal (0 for the rigid model). Computed once per problem.
        """
        if self._static_goal_error is None:
            q = np.broadcast_to(self.q1, (3, self.q1.size)).copy()
            z = np.zeros_like(q)
            dt = self.scenario.model.time_step
            traj = Trajectory(t=np.arange(3) * dt, q=q, dq=z, ddq=z)
            resp = self.model.prescribed(self.arm_with(self.payload), traj)
            self.n_sim += 1
            self._static_goal_error = float(np.linalg.norm(
                np.asarray(resp.tip[0]) - np.asarray(self.scenario.task.goal)))
        return self._static_goal_error

    def flexible_time(self, x: np.ndarray) -> tuple[float, dict]:
        """T* of one candidate on a flexible model by a bracketed search on T."""
        n0 = self.n_sim
        sag = self.static_goal_error()
        if sag > self.scenario.task.tolerance:
            # the arm cannot even hold the goal within epsilon at rest: as T grows the
            # motion becomes quasi-static and ends at this sag, so no T is accepted
            # (without this check every such design costs a search up to time_max)
            return math.nan, {"n_sim": self.n_sim - n0, "static_goal_error": sag}
        tb = self.bands(x)
        Tk = float(max(tb.T_v[0], tb.T_A[0]))
        Tr = float(tb.T_min[0]) if bool(tb.feasible[0]) else Tk
        T0 = max(Tk, Tr)
        mass = self.payload
        f0 = self.phi(x, T0, mass)
        if f0 >= 0:
            if T0 <= Tk * (1 + 1e-12):
                return Tk, {"n_sim": self.n_sim - n0, "binding": "kinematic"}
            fk = self.phi(x, Tk, mass)
            if fk >= 0:
                return Tk, {"n_sim": self.n_sim - n0, "binding": "kinematic"}
            lo, hi = Tk, T0
        else:
            lo, hi, fhi = T0, T0, f0
            while fhi < 0:
                lo = hi
                hi = hi * 1.25
                if hi > self.time_max:
                    return math.nan, {"n_sim": self.n_sim - n0, "phi_at_time_max": fhi}
                fhi = self.phi(x, hi, mass)
        root = brentq(lambda T: self.phi(x, T, mass), lo, hi, xtol=self.time_tol,
                      rtol=1e-10, maxiter=80)
        T_star = float(root)
        for _ in range(3):
            if self.phi(x, T_star, mass) >= 0:
                break
            T_star = min(hi, T_star + self.time_tol)
        return T_star, {"n_sim": self.n_sim - n0, "bracket": [lo, hi], "binding": "dynamic"}

    def _evaluate_flexible(self, x):
        X = x[None]
        tb = self.bands(X)
        Tk = float(max(tb.T_v[0], tb.T_A[0]))
        parts = self._static_margins(X, self.pieces(X), np.array([Tk]))
        g = np.zeros(self.n_con)
        for i, k in enumerate(self.con_names):
            if k in parts:
                v = parts[k][0][0]
                g[i] = -1.0 if np.isposinf(v) else -v
        if np.any(g > 0):
            return Tk, g
        T_star, info = self.flexible_time(x)
        if not math.isfinite(T_star):
            g[self.con_names.index("torque")] = 1.0
            return self.time_max, g
        return T_star, g

    def solve(self, x):
        if self.rigid:
            tb = self.bands(x)
            ok = bool(tb.feasible[0])
            T = float(tb.T_min[0]) if ok else math.nan
            info = {"T_v": float(tb.T_v[0]), "T_A": float(tb.T_A[0]),
                    "T_lower": float(tb.T_lower[0]), "T_upper": float(tb.T_upper[0]),
                    "binding": tb.binding()[0], "feasible": ok,
                    "feasible_set": tb.sets()[0].to_list()}
        else:
            T, info = self.flexible_time(x)
            info["feasible"] = bool(math.isfinite(T))
        return T, T, self.payload, info


class MinEffortProblem(PlanningProblem):
    """Minimum torque effort at fixed T and tip mass (ERRATA item 9).

    Extra parameters
    ----------------
    effort : {"peak", "integral"}
        ``max_{t,i} |tau_i| / tau_max,i`` or
        ``(1/T) integral sum_i (tau_i / tau_max,i)^2 dt`` (trapezoidal rule).
    """

    objective = "min-effort"
    unit = "1"

    def __init__(self, scenario: Scenario, profile: Profile, *,
                 effort: Literal["peak", "integral"] = "peak", **kw: Any) -> None:
        if effort not in ("peak", "integral"):
            raise ConfigError("effort", effort, "must be 'peak' or 'integral'")
        self.effort = effort
        super().__init__(scenario, profile, **kw)

    def _effort(self, t: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Effort of a batch: tau (B, N, m), t (N,) or (B, N) increasing -> (B,)."""
        r = tau / np.asarray(self.scenario.arm.limits.torque, float)
        if self.effort == "peak":
            return np.max(np.abs(r), axis=(1, 2))
        t = np.broadcast_to(t, r.shape[:2])
        return trapezoid((r**2).sum(-1), t, axis=-1) / (t[:, -1] - t[:, 0])

    def _evaluate_rigid(self, X):
        T = self.duration
        pp = self.pieces(X)
        # the effort on the uniform grid joined with the adapted one (sorted, for the
        # quadrature of "integral"); the margins on the adapted grid
        B = pp.breaks.shape[0]
        zeta = np.sort(np.concatenate([adapted_grid(pp, self.per_piece),
                                       np.broadcast_to(self.zeta, (B, self.zeta.size))],
                                      axis=1), axis=1)
        q, dq, ddq = pp.evaluate(zeta)
        mass = self.payload
        tau = rigid.inverse_dynamics(self.scenario.arm, q, dq / T, ddq / T**2,
                                     payload_mass=mass,
                                     payload_inertia=float(self.tip_inertia(mass)))
        F = self._effort(zeta * T, tau)
        G = self.rigid_margins(X, T, mass).G(self.con_names)
        return F, G

    def _evaluate_flexible(self, x):
        T = self.duration
        try:
            resp = self.simulate(x, T, self.payload)
        except SimulationError:
            return math.inf, np.full(self.n_con, math.inf)
        bm = self.response_margins(x, resp, T)
        F = self._effort(np.asarray(resp.t, float), np.asarray(resp.tau)[None])[0]
        return F, bm.G(self.con_names)[0]

    def solve(self, x):
        T = self.duration
        if self.rigid:
            F, _ = self._evaluate_rigid(np.atleast_2d(x))
            return float(F[0]), T, self.payload, {}
        F, _ = self._evaluate_flexible(x)
        return float(F), T, self.payload, {}


PROBLEMS: dict[str, type[PlanningProblem]] = {
    "dlcc": DLCCProblem, "min-time": MinTimeProblem, "min-effort": MinEffortProblem}


def make_problem(scenario: Scenario, objective: str, profile: Profile,
                 **options: Any) -> PlanningProblem:
    """Problem by objective name ("dlcc", "min-time", "min-effort")."""
    try:
        cls = PROBLEMS[objective]
    except KeyError:
        raise ConfigError("--objective", objective,
                          "must be one of " + ", ".join(PROBLEMS)) from None
    return cls(scenario, profile, **options)
