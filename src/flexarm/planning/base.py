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
from flexarm.results import Outcome

from .constraints import (
    CONSTRAINTS,
    PER_PIECE,
    BatchMargins,
    Margin,
    constraint_grid,
    endpoint_margin,
    exact_kinematic_margins,
    margins_from_dict,
    motion_margins,
    order_margin,
    response_torque_endpoint,
    rest_holding_torques,
    simulation_grid,
    torque_margin,
    with_rest_samples,
)
from .motion import hold_of, hold_spacing, motion_trajectory, rest_poses
from .poses import control_ranges, joint_endpoints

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
    trajectory: Trajectory | None
    response: Response | None
    info: dict = field(default_factory=dict)

    # -- the result family (flexarm.results) ---------------------------------------------
    @property
    def status(self) -> Outcome:
        """FEASIBLE or INFEASIBLE."""
        return Outcome.FEASIBLE if self.feasible else Outcome.INFEASIBLE

    @property
    def message(self) -> str:
        """The simulation's error, if any ("" otherwise)."""
        return str(self.info.get("simulation_error", ""))

    def summary(self) -> str:
        """One line: value, feasibility, T and tip mass, the violated margins."""
        bad = [m.name for m in self.margins if not m.satisfied]
        return (f"candidate: value {self.value:.6g} ({self.status.value}), "
                f"T = {self.duration:.6g} s, m_tip = {self.payload:.6g} kg"
                + (f"; violated: {', '.join(bad)}" if bad else "")
                + (f"; {self.message}" if self.message else ""))

    def to_dict(self) -> dict:
        """JSON-able dict: value, x, feasible, status, message, duration, payload,
        margins and info (not the time series)."""
        from flexarm.io import to_jsonable

        return to_jsonable({"value": float(self.value), "x": np.asarray(self.x, float),
                            "feasible": bool(self.feasible), "status": self.status.value,
                            "message": self.message, "duration": float(self.duration),
                            "payload": float(self.payload),
                            "margins": {m.name: m.to_dict() for m in self.margins},
                            "info": dict(self.info)})

    @classmethod
    def from_dict(cls, data: dict) -> Candidate:
        """The inverse of :meth:`to_dict` (``trajectory`` and ``response`` None)."""
        def num(v):
            return math.nan if v is None else float(v)

        return cls(x=np.array([num(v) for v in data["x"]], dtype=float),
                   value=num(data["value"]), feasible=bool(data["feasible"]),
                   duration=num(data["duration"]), payload=num(data["payload"]),
                   margins=margins_from_dict(data.get("margins", {})), trajectory=None,
                   response=None, info=dict(data.get("info") or {}))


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
        (:mod:`flexarm.planning.starts`): an objective with ``bound`` set; None: the
        objective itself.
    multifidelity : bool
        The multi-fidelity pipeline (:mod:`.multifidelity`) applies on a flexible
        model (``fidelity="auto"`` chooses it). The class then implements the
        pipeline's hooks: :meth:`PlanningProblem.estimate` (the short root search of
        the screening), :meth:`PlanningProblem.epigraph_point`,
        :attr:`PlanningProblem.value_cap` and, optionally,
        :meth:`PlanningProblem.epigraph_margins` (the epigraph search of
        :mod:`.epigraph`).
    survey : bool
        The pipeline's survey applies (:meth:`PlanningProblem.survey_value`).
    smooth : {"mass", "time"} or None
        The smooth epigraph NLP with exact gradients on the rigid closed form
        (:mod:`.smooth`): its scalar is the tip mass at fixed T ("mass") or 1/T^2 at
        a fixed tip mass ("time"); None: no such NLP (SLSQP takes finite
        differences).
    bound : bool
        The rigid optimal-control bound (:mod:`flexarm.bound`) transcribes this
        objective under the same name.
    """

    name: str
    label: str
    unit: str
    sense: Literal["max", "min"]
    fixes: tuple[str, ...]
    budgets: tuple[tuple[str, int], ...]
    options: tuple[ObjectiveOption, ...] = ()
    rigid_surrogate: str | None = None
    multifidelity: bool = False
    survey: bool = False
    smooth: Literal["mass", "time"] | None = None
    bound: bool = False

    def __post_init__(self) -> None:
        if self.sense not in ("max", "min"):
            raise ValueError(f"ObjectiveSpec.sense {self.sense!r} must be 'max' or 'min'")
        bad = set(self.fixes) - {"duration", "payload"}
        if bad:
            raise ValueError(f"ObjectiveSpec.fixes {sorted(bad)} not in duration, payload")
        if {k for k, _ in self.budgets} != {"rigid", "flexible"}:
            raise ValueError("ObjectiveSpec.budgets needs 'rigid' and 'flexible'")
        if self.smooth not in (None, "mass", "time"):
            raise ValueError(f"ObjectiveSpec.smooth {self.smooth!r} must be 'mass', 'time' "
                             "or None")
        if self.survey and not self.multifidelity:
            raise ValueError("ObjectiveSpec.survey needs multifidelity")

    @property
    def surrogate(self) -> str:
        """The rigid objective whose optima start a free-form family (``rigid_surrogate``)."""
        return self.name if self.rigid_surrogate is None else self.rigid_surrogate

    @property
    def finds(self) -> tuple[str, ...]:
        """The inputs of ("payload", "duration") the objective finds rather than fixes
        (DLCC finds the tip mass, minimum time T; minimum effort neither)."""
        return tuple(k for k in ("payload", "duration") if k not in self.fixes)

    @property
    def sign(self) -> float:
        """F = sign x value: -1 for a maximized value, +1 for a minimized one."""
        return -1.0 if self.sense == "max" else 1.0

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
        self._model = None
        #: The model's links deform (:class:`~flexarm.dynamics.protocol.Model`): rest poses
        #: and holding torques from its static state, a simulated hold, an integration grid.
        #: Elastic joints (``joints.stiffness``) count: their springs sag and ring on.
        self.deforms = bool(self.model.deforms or scenario.arm.joints.elastic)
        #: Use the rigid closed forms (bands, affine payload; the model's capability
        #: ``closed_form``); False forces the simulation-based searches (also on "rigid").
        self.closed_form = bool(self.model.closed_form)
        from .motor import extra_constraints, needs_search

        if needs_search(scenario.arm):
            # motor limits, friction or elastic joints: the torque is not h / T^2 + Q
            # against a constant limit, so the closed forms do not apply; the searches do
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
        return simulation_grid(pp, 0, self.zeta if self.deforms else None, self.per_piece)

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
            if self.deforms:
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
        return float(self.scenario.task.settle_time) if self.deforms else 0.0

    def poses(self, mass: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Start and goal joint angles for tip mass ``mass`` (rad, shapes (m,)).

        ``task.compensate = "static"`` on a flexible model: the poses whose
        statically deflected tip is on the start and goal points
        (:func:`~.compensate.compensated_pose`), cached per mass; otherwise the
        inverse kinematics of the points (:attr:`q0`, :attr:`q1`).
        """
        if self.scenario.task.compensate != "static" or not self.deforms:
            return self.q0, self.q1
        mass = self.payload if mass is None else float(mass)
        cache = self.__dict__.setdefault("_poses", {})
        if mass not in cache:
            qa, qb, _ = rest_poses(self.model, self.arm_with(mass), self.scenario.task,
                                   self.q0, self.q1)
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
        S = self.settle_time
        traj, _ = motion_trajectory(self.profile, x, q0, q1, T,
                                    self.zeta if self.deforms else None, self.per_piece, S,
                                    self.hold_spacing(T) if S > 0 else None)
        return traj

    def hold_spacing(self, T: float) -> float:
        """Sample spacing of the simulated hold after T (:meth:`trajectory`), s.

        The uniform grid's spacing, but not below the model's time step: the
        integrator steps to every output sample, and a hold sampled finer than the
        step would cost steps without adding accuracy (bench/bench_settle.py).
        """
        return hold_spacing(T, float(self.zeta[1] - self.zeta[0]),
                            self.scenario.model.time_step)

    def _uncompensated_trajectory(self, x: np.ndarray, T: float) -> Trajectory:
        """The trajectory between the uncompensated poses (for a failed compensation)."""
        return motion_trajectory(self.profile, x, self.q0, self.q1, T, self.zeta,
                                 self.per_piece)[0]

    def simulate(self, x: np.ndarray, T: float, mass: float) -> Response:
        """Model response of one candidate over [0, T + S] (raises SimulationError)."""
        self.n_sim += 1
        return self.model.prescribed(self.arm_with(mass), self.trajectory(x, T, mass))

    def hold(self, resp: Response | None, T: float):
        """:class:`~.settle.HoldMetrics` of a response over [T, T + S] (None if S = 0).

        The rigid model gives :func:`~.settle.rigid_hold` (nothing simulated).
        """
        return hold_of(resp, T, self.scenario.task, self.deforms)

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

        Available for an objective that declares a form (:attr:`ObjectiveSpec.smooth`:
        dlcc, min-time) with a profile affine in its design vector (bspline): on the
        rigid closed forms (:mod:`.smooth`) and, for dlcc, on the flexible models
        (:mod:`.flexible_nlp`, forward sensitivities); SLSQP uses it when present.
        """
        from .flexible_nlp import flexible_epigraph_nlp
        from .motor import needs_search
        from .smooth import epigraph_nlp

        if self.scenario.arm.limits.jerk is not None or needs_search(self.scenario.arm):
            return None              # its rows do not cover the jerk and motor limits
        return epigraph_nlp(self) if self.closed_form else flexible_epigraph_nlp(self)

    def value_of(self, F: np.ndarray) -> np.ndarray:
        """Objective in natural sign from the minimized F (``spec.sign * F``)."""
        return self.spec.sign * np.asarray(F, dtype=float)

    # -- hooks of the multi-fidelity pipeline (ObjectiveSpec.multifidelity) ------------
    def estimate(self, x: np.ndarray, tol: float, guess: float | None = None
                 ) -> tuple[float, np.ndarray, int]:
        """(F, G, n_sim) of one candidate from a short root search (the screening's value).

        F is minimized; a design that violates a static margin or has no feasible
        value gets the objective's worst F and a positive G. ``tol``: the search's
        tolerance (kg or s, :attr:`ObjectiveSpec.finds`); ``guess``: a nearby
        design's F, where the search starts. Implemented by the objectives with
        :attr:`ObjectiveSpec.multifidelity`.
        """
        raise ConfigError("objective", self.spec.name, "has no fast estimate: the "
                          "multi-fidelity pipeline does not apply to it")

    def epigraph_point(self, v: float) -> tuple[float, float]:
        """(T, mass) at which the epigraph form's scalar ``v`` (the value) is simulated
        (:func:`.epigraph.epigraph_search`)."""
        raise ValueError(f"the epigraph search supports the objectives with the "
                         f"multi-fidelity hooks, not {self.spec.name!r}")

    @property
    def value_cap(self) -> float:
        """Largest value the epigraph search tries (kg or s)."""
        raise ValueError(f"{self.spec.name!r} has no epigraph form")

    def epigraph_margins(self, x: np.ndarray, T: float) -> np.ndarray:
        """Margins of the epigraph form that need no simulation beyond ``static_g``
        (>= 0: met), shape (k,); none by default."""
        return np.zeros(0)

    def survey_value(self, x: np.ndarray, m_ref: float) -> tuple[float, np.ndarray]:
        """(F, G) of one design for the pipeline's survey (:attr:`ObjectiveSpec.survey`)."""
        raise ValueError(f"{self.spec.name!r} has no survey")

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
        if self.scenario.task.compensate == "static" and self.deforms and bm is not None:
            qa, qb = self.poses(mass)
            info["compensated_poses"] = {"q_start": qa.tolist(), "q_goal": qb.tolist(),
                                         "correction_start": (qa - self.q0).tolist(),
                                         "correction_goal": (qb - self.q1).tolist()}
        feasible = feasible and bool(info.get("feasible", True)) and math.isfinite(value)
        return Candidate(x=x, value=float(value), feasible=feasible,
                         duration=float(T), payload=float(mass), margins=margins,
                         trajectory=traj, response=resp, info=info)

    _feas_tol: ClassVar[float] = 1e-9
