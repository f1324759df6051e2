"""Common machinery of the planning problems: the problem base class, the
objective declaration (:class:`ObjectiveSpec`) and the evaluation strategies.

Each problem maps a batch ``X`` of design vectors (shape (B, n_var), the
profile family's design vector) to ``F`` (B,), minimized, and ``G`` (B, n_con),
feasible iff ``G <= 0``; ``G`` holds the negated margins of
:mod:`flexarm.planning.constraints` (listed in ``con_names``).

An objective is one module (:mod:`.dlcc`, :mod:`.min_time`, :mod:`.min_effort`)
with a problem class that declares its :class:`ObjectiveSpec` and its two
evaluation strategies, "closed-form" (rigid closed forms, batched) and
"search" (simulation-based, any model), plus one line in
:data:`flexarm.planning.problems.OBJECTIVES`. The strategy is an object chosen
by :attr:`PlanningProblem.closed_form` (True on the rigid model), not
``if rigid`` branches.

All problems are picklable (the model is created lazily in each process).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numpy as np

from flexarm import kinematics
from flexarm.arm import Arm, Scenario, _nonneg, _positive
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError, FlexarmError, SimulationError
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
    response_torque_endpoint,
    rest_holding_torques,
    simulation_grid,
    torque_margin,
    with_rest_samples,
)

__all__ = [
    "Candidate",
    "ClosedForm",
    "EvaluationStrategy",
    "ObjectiveOption",
    "ObjectiveSpec",
    "PlanningProblem",
    "Search",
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


def control_ranges(scenario: Scenario, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Absolute range of each joint's motion for a profile's box, rad.

    ``limits.position`` where given, intersected for the inner joints (2..m) with
    the singularity band of the start, ``(k pi + s, (k + 1) pi - s)`` with
    ``k = floor(q0_j / pi)`` and s = ``task.singularity_margin`` (s > 0 only: with
    s = 0 a motion may pass a singular configuration). -inf / +inf where a joint
    has no limit on that side.

    Parameters
    ----------
    scenario : Scenario
    q0 : array, shape (m,)
        Start joint angles.

    Returns
    -------
    lower, upper : arrays, shape (m,)
    """
    q0 = np.asarray(q0, dtype=float)
    m = q0.size
    lo, hi = np.full(m, -np.inf), np.full(m, np.inf)
    if scenario.arm.limits.position is not None:
        lo, hi = (np.array(a, dtype=float) for a in np.array(scenario.arm.limits.position).T)
    s = float(scenario.task.singularity_margin)
    if m >= 2 and s > 0:
        band_lo, band_hi = kinematics.singularity_band(q0, s)
        lo[1:] = np.maximum(lo[1:], band_lo)
        hi[1:] = np.minimum(hi[1:], band_hi)
    bad = lo >= hi
    if np.any(bad):         # a position range outside the band: the band alone (infeasible
        lo[bad] = -np.inf   # either way; the margins say so)
        hi[bad] = np.inf
    return lo, hi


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


@dataclass(frozen=True)
class ObjectiveOption:
    """One extra option of an objective (read by the CLI, the plan API and compare).

    Attributes
    ----------
    name : str
        Keyword of the problem class (and ``--name-with-dashes`` on the CLI).
    default : float or str
    help : str
    choices : tuple of str, optional
        Allowed values of a string option.
    """

    name: str
    default: float | str
    help: str
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class ObjectiveSpec:
    """Declaration of an objective: what it fixes, its budgets and its extra options.

    Attributes
    ----------
    name : str
        Registry name ("dlcc", ...).
    label : str
        Human-readable name of the value.
    unit : str
        Unit of the value.
    sense : {"max", "min"}
        Whether the natural value is maximized or minimized.
    fixes : tuple of {"duration", "payload"}
        Inputs the objective holds fixed (the user may set them); the others it
        finds or ignores.
    budgets : tuple of (str, int)
        Default optimizer budgets per model class, ``(("rigid", n), ("flexible", n))``.
    options : tuple of ObjectiveOption
        Extra keyword options of the problem class.
    rigid_surrogate : str, optional
        The objective of the rigid arm whose optima (the rigid bound's motion, a
        trapezoid's) start a free-form family on this one
        (:mod:`flexarm.planning.starts`): one of "dlcc", "min-time", "min-effort";
        None: the objective itself.
    """

    name: str
    label: str
    unit: str
    sense: Literal["max", "min"]
    fixes: tuple[str, ...]
    budgets: tuple[tuple[str, int], ...]
    options: tuple[ObjectiveOption, ...] = ()
    rigid_surrogate: str | None = None

    def __post_init__(self) -> None:
        if self.sense not in ("max", "min"):
            raise ValueError(f"ObjectiveSpec.sense {self.sense!r} must be 'max' or 'min'")
        bad = set(self.fixes) - {"duration", "payload"}
        if bad:
            raise ValueError(f"ObjectiveSpec.fixes {sorted(bad)} not in duration, payload")
        if {k for k, _ in self.budgets} != {"rigid", "flexible"}:
            raise ValueError("ObjectiveSpec.budgets needs 'rigid' and 'flexible'")
        if self.rigid_surrogate not in (None, "dlcc", "min-time", "min-effort"):
            raise ValueError(f"ObjectiveSpec.rigid_surrogate {self.rigid_surrogate!r} not in "
                             "dlcc, min-time, min-effort")

    @property
    def surrogate(self) -> str:
        """The rigid objective whose optima start a free-form family (``rigid_surrogate``)."""
        return self.name if self.rigid_surrogate is None else self.rigid_surrogate

    def budget(self, kind: str) -> int:
        """Default budget for a model kind ("rigid", "small", "large")."""
        return dict(self.budgets)["rigid" if kind == "rigid" else "flexible"]

    @property
    def option_names(self) -> tuple[str, ...]:
        """Names of the extra options."""
        return tuple(o.name for o in self.options)


class EvaluationStrategy:
    """How a problem evaluates design vectors: one object per evaluation path.

    ``evaluate(X)`` gives (F (B,), G (B, n_con)) of repaired design vectors;
    ``solve(x)`` gives (value, T, mass, info) of one candidate.
    """

    name: ClassVar[str] = ""

    def __init__(self, problem: PlanningProblem) -> None:
        self.problem = problem

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def solve(self, x: np.ndarray) -> tuple[float, float, float, dict]:  # pragma: no cover
        raise NotImplementedError


class ClosedForm(EvaluationStrategy):
    """Rigid closed forms, vectorized over the batch in chunks of :attr:`chunk` rows."""

    name = "closed-form"
    #: chunks of a few rows keep the (rows, N, m) temporaries in cache: a whole
    #: population at once is slower than a few rows at a time
    chunk: ClassVar[int] = 4

    def rows(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        """(F, G) of a few rows."""
        raise NotImplementedError

    def evaluate(self, X):
        parts = [self.rows(X[i:i + self.chunk]) for i in range(0, X.shape[0], self.chunk)]
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))


class Search(EvaluationStrategy):
    """Simulation-based searches, one candidate at a time (any model)."""

    name = "search"

    def one(self, x: np.ndarray) -> tuple[float, np.ndarray]:  # pragma: no cover
        """(F, G) of one design vector."""
        raise NotImplementedError

    def evaluate(self, X):
        pb = self.problem
        F = np.empty(X.shape[0])
        G = np.empty((X.shape[0], pb.n_con))
        for b in range(X.shape[0]):
            F[b], G[b] = self.one(X[b])
        return F, G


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
    rigid_strategy : {"closed-form", "reference"}
        Evaluation strategy on the rigid model: the fused compiled kernel
        (default) or the numpy reference path (same F and G to 1e-9).

    Notes
    -----
    Kinematic margins are exact (from the profile's pieces); torques are
    sampled on the adapted grid (rigid model) or on the union of the uniform
    grid and the adapted grid (flexible models), plus the two rest poses
    (:mod:`flexarm.planning.constraints`).
    """

    spec: ClassVar[ObjectiveSpec]
    objective: ClassVar[str] = ""
    unit: ClassVar[str] = ""

    def __init__(self, scenario: Scenario, profile: Profile, *, duration: float | None = None,
                 payload: float | None = None, tip_inertia: TipInertia | None = None,
                 min_samples: int = 2001, per_piece: int = PER_PIECE,
                 rigid_strategy: str = "closed-form") -> None:
        if profile.n_joints != scenario.arm.n_links:
            raise ConfigError("profile", profile.n_joints,
                              f"needs {scenario.arm.n_links} joints")
        self.scenario = scenario
        # the config's own checks: finite, positive (>= 0), magnitude <= MAX_MAGNITUDE
        self.duration = _positive("duration", scenario.task.duration if duration is None
                                  else duration)
        self.payload = _nonneg("payload", scenario.arm.payload.mass if payload is None
                               else payload)
        self.tip_inertia = (TipInertia(constant=scenario.arm.payload.inertia)
                            if tip_inertia is None else tip_inertia)
        self.q0, self.q1 = joint_endpoints(scenario)
        # a family whose box depends on the task (bspline) is bound to it here
        profile = profile.for_task(self.q0, self.q1, *control_ranges(scenario, self.q0))
        self.profile = profile
        self.zeta = constraint_grid(scenario.model.grid, min_samples)
        if isinstance(per_piece, bool) or not isinstance(per_piece, (int, np.integer)) \
                or per_piece < 1:
            raise ConfigError("per_piece", per_piece, "must be an integer >= 1")
        self.per_piece = int(per_piece)
        self.kind = scenario.model.kind
        #: Use the rigid closed forms (bands, affine payload); False forces the
        #: simulation-based searches of the flexible models (also on "rigid").
        self.closed_form = self.kind == "rigid"
        from .motor import extra_constraints, needs_search

        if needs_search(scenario.arm):
            # motor limits or friction: the torque is not h / T^2 + Q against a constant
            # limit, so the closed forms do not apply; the searches do, on any model
            self.closed_form = False
        extra = extra_constraints(scenario.arm, fixed_time="velocity" in self.con_names)
        if extra:
            #: the margins of limits.jerk / torque_speed / power join the constraints
            self.con_names = tuple(type(self).con_names) + extra
        closed = tuple(k for k in self.strategies if k != "search")
        if rigid_strategy not in closed:
            raise ConfigError("rigid_strategy", rigid_strategy,
                              "must be one of " + ", ".join(closed))
        #: Closed-form strategy of the rigid model: "closed-form" (the fused kernel
        #: where the objective has one) or "reference" (the numpy path it is checked
        #: against).
        self.rigid_strategy = rigid_strategy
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

    def repair(self, X: np.ndarray) -> np.ndarray:
        """The profile's repair (e.g. clip to the bounds and sort (za, zb) pairs)."""
        return self.profile.repair(np.atleast_2d(X))

    def pieces(self, X: np.ndarray):
        """The profile of a batch as a PiecewisePoly, breaks (B, m, P + 1).

        Between :meth:`poses` at the problem's payload (the compensated poses with
        ``task.compensate = "static"``; the DLCC search re-poses per mass in
        :meth:`trajectory` and the candidate's margins).
        """
        return self.profile.pieces(np.atleast_2d(X), *self.poses())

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
            poses = np.stack(self.poses(mass))
            cache[mass] = rest_holding_torques(self.model, self.arm_with(mass), poses,
                                               self.scenario.model.time_step)
            if self.kind != "rigid":
                self.n_sim += len(poses)
        return cache[mass]

    def arm_with(self, mass: float) -> Arm:
        """The arm carrying tip mass ``mass`` (inertia from :attr:`tip_inertia`)."""
        return self.scenario.arm.with_payload(float(mass), float(self.tip_inertia(mass)))

    # -- rest poses, compensation and the hold ----------------------------------------
    @property
    def settle_time(self) -> float:
        """S, s: the hold after arrival that is simulated (0 on the rigid model).

        The rigid model settles trivially (its tip is at the goal from T on;
        :func:`~.settle.rigid_hold`), so nothing is simulated for it; its hold
        torque is the static holding torque at the goal, already a rest sample.
        """
        return 0.0 if self.settles_trivially else float(self.scenario.task.settle_time)

    @property
    def settles_trivially(self) -> bool:
        """True on rigid links with rigid joints (the tip is at the goal from T on);
        elastic joints vibrate after arrival, as flexible links do."""
        return self.kind == "rigid" and not self.scenario.arm.joints.elastic

    def poses(self, mass: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Start and goal joint angles for tip mass ``mass`` (rad, shapes (m,)).

        ``task.compensate = "static"`` on a flexible model: the poses whose
        statically deflected tip is on the start and goal points
        (:func:`~.compensate.compensated_pose`), cached per mass; otherwise the
        inverse kinematics of the points (:attr:`q0`, :attr:`q1`).
        """
        if self.scenario.task.compensate != "static" or self.kind == "rigid":
            return self.q0, self.q1
        from .compensate import compensated_pose

        mass = self.payload if mass is None else float(mass)
        cache = self.__dict__.setdefault("_poses", {})
        if mass not in cache:
            arm = self.arm_with(mass)
            task = self.scenario.task
            qa, _ = compensated_pose(self.model, arm, task.start, self.q0)
            qb, _ = compensated_pose(self.model, arm, task.goal, self.q1)
            cache[mass] = (qa, qb)
        return cache[mass]

    def trajectory(self, x: np.ndarray, T: float, mass: float | None = None) -> Trajectory:
        """One candidate's trajectory on :meth:`sim_zeta` times T, plus the hold.

        Over [0, T + S] with S = :attr:`settle_time` (joints at rest at the goal
        for t > T, :func:`~.settle.hold_trajectory`, spaced like the uniform
        grid but at least ``model.time_step``); the poses are those of
        :meth:`poses` at ``mass``.
        """
        q0, q1 = self.poses(mass)
        pp = self.profile.pieces(np.atleast_2d(x), q0, q1)
        z = simulation_grid(pp, 0, None if self.kind == "rigid" else self.zeta,
                            self.per_piece)
        q, dq, ddq = pp.evaluate(z[None])
        traj = Trajectory(t=z * T, q=q[0], dq=dq[0] / T, ddq=ddq[0] / T**2)
        S = self.settle_time
        if S > 0:
            from .settle import hold_trajectory

            traj, _ = hold_trajectory(traj, S, spacing=self.hold_spacing(T))
        return traj

    def hold_spacing(self, T: float) -> float:
        """Sample spacing of the simulated hold after T (:meth:`trajectory`), s.

        The uniform grid's spacing, but not below the model's time step: the
        integrator steps to every output sample, and a hold sampled finer than the
        step would cost steps without adding accuracy (bench/bench_settle.py).
        """
        return max(float(T) * float(self.zeta[1] - self.zeta[0]),
                   self.scenario.model.time_step)

    def _uncompensated_trajectory(self, x: np.ndarray, T: float) -> Trajectory:
        """The trajectory between the uncompensated poses (for a failed compensation)."""
        pp = self.profile.pieces(np.atleast_2d(x), self.q0, self.q1)
        z = simulation_grid(pp, 0, self.zeta, self.per_piece)
        q, dq, ddq = pp.evaluate(z[None])
        return Trajectory(t=z * T, q=q[0], dq=dq[0] / T, ddq=ddq[0] / T**2)

    def simulate(self, x: np.ndarray, T: float, mass: float) -> Response:
        """Model response of one candidate over [0, T + S] (raises SimulationError)."""
        self.n_sim += 1
        return self.model.prescribed(self.arm_with(mass), self.trajectory(x, T, mass))

    def hold(self, resp: Response | None, T: float):
        """:class:`~.settle.HoldMetrics` of a response over [T, T + S] (None if S = 0).

        The rigid model gives :func:`~.settle.rigid_hold` (nothing simulated).
        """
        from .settle import hold_metrics, rigid_hold

        task = self.scenario.task
        if task.settle_time <= 0:
            return None
        if self.settles_trivially:
            return rigid_hold(task.settle_band, task.settle_time)
        if resp is None:
            return None
        return hold_metrics(resp.t, resp.tip, task.goal, T, task.settle_band,
                            task.settle_time)

    # -- margins -------------------------------------------------------------------
    def _static_margins(self, X, pp, T) -> dict:
        """Exact kinematic and ordering margins at time scale T (B,) for a batch."""
        parts = exact_kinematic_margins(pp, T, self.scenario.arm.limits, self.scenario.task)
        parts.update(order_margin(X, self.profile))
        return parts

    def static_g(self, x: np.ndarray, T: float) -> np.ndarray:
        """Constraint values g = -margin (n_con,) of the margins that need no simulation
        (exact kinematic, singularity, order) of one design at time scale T; 0 for the
        others, -1 where a margin cannot bind.

        The kinematic values come from the compiled pass
        (:func:`._margin_kernel.static_values`, bitwise those of
        :func:`~.constraints.exact_kinematic_margins`), pieces beyond it from numpy.
        """
        from ._margin_kernel import static_values

        X = np.asarray(x, dtype=float)[None]
        pp = self.pieces(X)
        Ta = np.array([float(T)])
        kin = static_values(pp, Ta, self.scenario.arm.limits, self.scenario.task)
        if kin is None:
            values = {k: v[0][0] for k, v in self._static_margins(X, pp, Ta).items()}
        else:
            values = {k: kin[k][0] for k in ("position", "velocity", "acceleration",
                                             "singularity")}
            values["order"] = order_margin(X, self.profile)["order"][0][0]
        if "jerk" in self.con_names:
            from .motor import jerk_margin

            values["jerk"] = jerk_margin(pp, Ta, self.scenario.arm.limits)["jerk"][0][0]
        g = np.zeros(self.n_con)
        for i, k in enumerate(self.con_names):
            if k in values:
                v = values[k]
                g[i] = -1.0 if np.isposinf(v) else -v
        return g

    def rigid_static_margins(self, X: np.ndarray, pp, T, sampled: dict) -> BatchMargins:
        """Every margin of a batch on the rigid model, the sampled ones given.

        The exact kinematic, singularity and order margins at time scale T and
        the end-point margin, batched over the pieces (B, m, P), joined with
        ``sampled`` (the torque margin from the fused kernel).

        Parameters
        ----------
        X : array, shape (B, n_var)
        pp : PiecewisePoly
            ``self.pieces(X)``.
        T : float or array, shape (B,)
        sampled : dict
            ``{"torque": (value, time, joint, quantity, limit)}``, arrays (B,).
        """
        B = X.shape[0]
        T = np.broadcast_to(np.asarray(T, float), (B,))
        parts = self._static_margins(X, pp, T)
        tip = kinematics.forward(self.scenario.arm.lengths, pp.value(np.ones((B, 1)))[:, 0])
        parts.update(endpoint_margin(tip, self.scenario.task.goal, self.scenario.task.tolerance,
                                     T))
        parts.update(sampled)
        return BatchMargins.merge(parts)

    def rigid_static_G(self, X: np.ndarray, pp, T, sampled: dict,
                       kin: dict | None = None) -> np.ndarray:
        """``rigid_static_margins(X, pp, T, sampled).G(self.con_names)``, faster.

        Only the margin values enter G, so the times, joints and quantities are not
        computed: the exact kinematic values come from one compiled pass
        (:func:`._margin_kernel.static_values`, bitwise the numpy values), the order and
        end-point margins from the same numpy functions. Profiles whose pieces are
        beyond the compiled pass (degree > 4) take :meth:`rigid_static_margins`.

        Parameters
        ----------
        X, pp, T, sampled
            As :meth:`rigid_static_margins`.
        kin : dict, optional
            ``static_values(pp, T, ...)`` if already computed (T-independent values
            only are read then when the problem has no velocity or acceleration margin).

        Returns
        -------
        array, shape (B, n_con)
        """
        from ._margin_kernel import static_values

        X = np.atleast_2d(X)
        B = X.shape[0]
        T = np.broadcast_to(np.asarray(T, float), (B,))
        if kin is None:
            kin = static_values(pp, T, self.scenario.arm.limits, self.scenario.task)
            if kin is None:
                return self.rigid_static_margins(X, pp, T, sampled).G(self.con_names)
        task = self.scenario.task
        tip = kinematics.forward(self.scenario.arm.lengths, kin["q_end"])
        values = {"order": order_margin(X, self.profile)["order"][0],
                  "endpoint": endpoint_margin(tip, task.goal, task.tolerance, T)["endpoint"][0],
                  "torque": sampled["torque"][0]}
        if "jerk" in self.con_names:
            from .motor import jerk_margin

            values["jerk"] = jerk_margin(pp, T, self.scenario.arm.limits)["jerk"][0]
        g = -np.stack([np.asarray(values[k] if k in values else kin[k])
                       for k in self.con_names], axis=-1)
        return np.where(np.isposinf(-g), -1.0, g)

    def rigid_G(self, X: np.ndarray, T, mass) -> np.ndarray:
        """``rigid_margins(X, T, mass).G(self.con_names)`` through :meth:`rigid_static_G`
        (the kinematic margin values of the compiled pass); the torque margin as there."""
        X = np.atleast_2d(X)
        B = X.shape[0]
        T = np.broadcast_to(np.asarray(T, float), (B,))
        mass = np.broadcast_to(np.asarray(mass, float), (B,))
        pp = self.pieces(X)
        return self.rigid_static_G(X, pp, T, self._rigid_torque_margin(X, pp, T, mass))

    def _rigid_torque_margin(self, X, pp, T, mass) -> dict:
        """``torque_margin`` of a batch on the rigid model (path samples plus the two rest
        poses) at time scales T and masses (B,)."""
        zeta, q, dq, ddq = with_rest_samples(*self.path(X, pp), self.q0, self.q1)
        Tb = T[:, None, None]
        tau = rigid.inverse_dynamics(self.scenario.arm, q, dq / Tb, ddq / Tb**2,
                                     payload_mass=mass[:, None],
                                     payload_inertia=self.tip_inertia(mass)[:, None])
        return torque_margin(zeta * T[:, None], tau, self.scenario.arm.limits)

    def rigid_margins(self, X: np.ndarray, T, mass) -> BatchMargins:
        """All margins of a batch on the rigid model at times T and masses (B,)."""
        X = np.atleast_2d(X)
        B = X.shape[0]
        T = np.broadcast_to(np.asarray(T, float), (B,))
        mass = np.broadcast_to(np.asarray(mass, float), (B,))
        pp = self.pieces(X)
        parts = self._static_margins(X, pp, T)
        parts.update(self._rigid_torque_margin(X, pp, T, mass))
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
                              holding=self.holding_torques(mass), poses=self.poses(mass))

    def phi(self, x: np.ndarray, T: float, mass: float) -> float:
        """min(torque margin, end-point margin) of one candidate (one simulation).

        A failed simulation counts as violated (-1).
        """
        try:
            resp = self.simulate(x, T, mass)
        except FlexarmError as exc:     # SimulationError, or a compensation out of reach
            log.info("simulation failed (x=%s, T=%g, m=%g): %s", x, T, mass, exc)
            return -1.0
        return self.phi_of(resp, T, mass)

    def phi_of(self, resp: Response, T: float, mass: float) -> float:
        """min(torque margin, end-point margin) of a response (no kinematic margins).

        The same two margins as :meth:`response_margins` (torque on the response's
        samples and the two rest poses, end point over the hold); the exact
        kinematic margins, which do not depend on the tip mass and are checked
        apart (:meth:`static_g`), are not computed.
        """
        parts = response_torque_endpoint(self.scenario, resp, T, self.holding_torques(mass))
        # with motor limits their margins too (torque_speed, power: same samples)
        return float(min(v[0][0] for v in parts.values()))

    # -- evaluation ------------------------------------------------------------------
    #: Evaluation strategies of the objective, by name: "closed-form" (rigid closed
    #: forms, batched) and "search" (simulation-based searches, any model).
    strategies: ClassVar[dict[str, type[EvaluationStrategy]]] = {}

    @property
    def strategy(self) -> EvaluationStrategy:
        """The evaluation strategy in use: :attr:`rigid_strategy` if :attr:`closed_form`,
        else "search"."""
        return self.strategies[self.rigid_strategy if self.closed_form else "search"](self)

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Objective F (B,) to minimize and constraints G (B, n_con)."""
        return self.strategy.evaluate(self.repair(X))

    def solve(self, x: np.ndarray) -> tuple[float, float, float, dict]:
        """(value, T, mass, info) of one candidate: the objective's natural value."""
        return self.strategy.solve(np.asarray(x, dtype=float))

    def smooth_nlp(self):
        """The smooth epigraph NLP with exact gradients (:mod:`.smooth`), or None.

        Available on the rigid closed forms of dlcc and min-time for a profile
        affine in its design vector (bspline); SLSQP uses it when present.
        """
        from .motor import needs_search
        from .smooth import epigraph_nlp

        if self.scenario.arm.limits.jerk is not None or needs_search(self.scenario.arm):
            return None              # its rows do not cover the jerk and motor limits
        return epigraph_nlp(self)

    def value_of(self, F: np.ndarray) -> np.ndarray:
        """Objective in natural sign from the minimized F."""
        return np.asarray(F, dtype=float)

    def candidate(self, x: np.ndarray) -> Candidate:
        """Evaluate one design vector fully: value, every margin and the response."""
        x = self.repair(np.asarray(x, float))[0]
        value, T, mass, info = self.solve(x)
        if not (math.isfinite(T) and T > 0):
            T = self.duration
        resp = None
        bm = None
        try:
            traj = self.trajectory(x, T, mass)
        except FlexarmError as exc:        # compensation: the point is out of reach
            traj = self._uncompensated_trajectory(x, T)
            info["simulation_error"] = str(exc)
        else:
            try:
                resp = self.model.prescribed(self.arm_with(mass), traj)
                self.n_sim += 1
                bm = self.response_margins(x, resp, T, mass)
            except SimulationError as exc:
                resp = None
                info["simulation_error"] = str(exc)
        if bm is None:
            margins: tuple[Margin, ...] = ()
            feasible = False
        else:
            margins = bm.record(0)
            feasible = bool(all(mg.value >= -self._feas_tol for mg in margins
                                if mg.name in self.con_names))
        hm = self.hold(resp, T)
        if hm is not None:
            info["hold"] = hm.to_dict()
        if tuple(self.con_names) != tuple(m.name for m in margins):
            info["constraints"] = list(self.con_names)   # the margins imposed
        if self.scenario.task.compensate == "static" and self.kind != "rigid" \
                and bm is not None:
            qa, qb = self.poses(mass)
            info["compensated_poses"] = {"q_start": qa.tolist(), "q_goal": qb.tolist(),
                                         "correction_start": (qa - self.q0).tolist(),
                                         "correction_goal": (qb - self.q1).tolist()}
        feasible = feasible and bool(info.get("feasible", True)) and math.isfinite(value)
        return Candidate(x=x, value=float(value), feasible=feasible,
                         duration=float(T), payload=float(mass), margins=margins,
                         trajectory=traj, response=resp, info=info)

    _feas_tol: ClassVar[float] = 1e-9
