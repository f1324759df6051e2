"""Arm, task and model descriptions: frozen dataclasses validated on construction.

Units are SI throughout (m, kg, s, rad, N, Pa). The plane of motion is X-Z with
gravity acting along -Z (paper Section 5.1, eq. 5.3); joint angles are measured
counter-clockwise, link i's absolute angle being the cumulative sum of the joint
angles (ERRATA item 7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from flexarm.errors import ConfigError

__all__ = [
    "Arm",
    "Joints",
    "Limits",
    "Link",
    "ModelOptions",
    "Payload",
    "Scenario",
    "Task",
]


def _positive(key: str, value: float) -> float:
    value = _real(key, value)
    if not value > 0.0:
        raise ConfigError(key, value, "must be a positive number")
    return value


def _nonneg(key: str, value: float) -> float:
    value = _real(key, value)
    if value < 0.0:
        raise ConfigError(key, value, "must be zero or positive")
    return value


#: Largest magnitude accepted for any number of a config (SI units). Every physical
#: input of the presets is below 1e12 (Young's modulus 2e11 Pa); the bound keeps the
#: products of the dynamics (rho A l^3 g, ...) far from floating-point overflow.
MAX_MAGNITUDE = 1e15


def _real(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ConfigError(key, value, "must be a number")
    try:
        value = float(value)
    except OverflowError:  # an int too large for a float
        raise ConfigError(key, value, f"must be a finite number of magnitude at most "
                          f"{MAX_MAGNITUDE:g}") from None
    if not math.isfinite(value):
        raise ConfigError(key, value, "must be a finite number")
    if abs(value) > MAX_MAGNITUDE:
        raise ConfigError(key, value, f"must have a magnitude of at most {MAX_MAGNITUDE:g}")
    return value


def _vector(key: str, value: Any, n: int | None = None, positive: bool = False) -> tuple:
    if isinstance(value, str):
        raise ConfigError(key, value, "must be a list of numbers, not a string (write the "
                          "numbers without quotes, e.g. [230, 230])")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        raise ConfigError(key, value, "must be a list of numbers")
    try:
        items = tuple(value)
    except TypeError:
        raise ConfigError(key, value, "must be a list of numbers") from None
    if n is not None and len(items) != n:
        raise ConfigError(key, list(items), f"must have {n} entries (one per joint/coordinate)")
    check = _positive if positive else _real
    return tuple(check(f"{key}[{i}]", v) for i, v in enumerate(items))


@dataclass(frozen=True)
class Link:
    """One link, modelled as a uniform beam (paper Table 3).

    Parameters
    ----------
    length : float
        Link length l_i, m.
    area : float
        Cross-section area A_i, m^2.
    density : float
        Mass density rho_i, kg/m^3.
    second_moment : float
        Second moment of area I_i of the cross-section, m^4.
    youngs_modulus : float
        Young's modulus E_i, Pa.
    shear_modulus : float
        Shear modulus G_i, Pa (see ERRATA item 3 on the paper's value).
    shear_factor : float
        Timoshenko shear correction factor k (5/6 for a rectangle, ERRATA item 4).
    elements : int
        Number of finite elements along the link (flexible models only).
    """

    length: float
    area: float
    density: float
    second_moment: float
    youngs_modulus: float
    shear_modulus: float
    shear_factor: float = 5.0 / 6.0
    elements: int = 4

    def __post_init__(self) -> None:
        for name in ("length", "area", "density", "second_moment", "youngs_modulus",
                     "shear_modulus"):
            object.__setattr__(self, name, _positive(f"links.{name}", getattr(self, name)))
        k = _positive("links.shear_factor", self.shear_factor)
        if k > 1.0:
            raise ConfigError("links.shear_factor", k, "must be in (0, 1]")
        object.__setattr__(self, "shear_factor", k)
        if isinstance(self.elements, bool) or not isinstance(self.elements, (int, np.integer)):
            raise ConfigError("links.elements", self.elements, "must be an integer >= 1")
        if not 1 <= int(self.elements) <= 200:
            raise ConfigError("links.elements", self.elements, "must be an integer in [1, 200]")
        object.__setattr__(self, "elements", int(self.elements))

    @property
    def mass(self) -> float:
        """Link mass rho*A*l, kg."""
        return self.density * self.area * self.length

    @property
    def line_density(self) -> float:
        """Mass per unit length rho*A, kg/m."""
        return self.density * self.area


@dataclass(frozen=True)
class Payload:
    """Tip payload: point mass m_tip and rotary inertia I_tip (eq. 2.3)."""

    mass: float = 0.0
    inertia: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _nonneg("payload.mass", self.mass))
        object.__setattr__(self, "inertia", _nonneg("payload.inertia", self.inertia))


@dataclass(frozen=True)
class Limits:
    """Per-joint limits (eq. 3.2).

    Parameters
    ----------
    velocity : tuple of float, shape (m,)
        k_v, rad/s.
    acceleration : tuple of float, shape (m,)
        k_a, rad/s^2.
    torque : tuple of float, shape (m,)
        tau_max, N m.
    position : tuple of (float, float), shape (m, 2), optional
        Joint ranges [lo, hi], rad; None means unlimited.
    jerk : tuple of float, shape (m,), optional
        k_j, rad/s^3: |d3q/dt3| <= k_j, exact between samples on a profile's pieces.
    torque_speed : tuple of tables, one per joint, optional
        Motor torque envelope tau_env(|q_dot|): each joint's table is a tuple of
        (speed rad/s, torque N m) points, speeds strictly increasing from 0, linear in
        between and the last torque beyond the last speed. The config also takes
        ``[stall_torque, no_load_speed]`` per joint (the line from (0, stall) to
        (no_load, 0)), or one such pair for every joint.
    power : tuple of float, shape (m,), optional
        P_max, W: |tau_i q_dot_i| <= P_max,i.
    """

    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    torque: tuple[float, ...]
    position: tuple[tuple[float, float], ...] | None = None
    jerk: tuple[float, ...] | None = None
    torque_speed: tuple[tuple[tuple[float, float], ...], ...] | None = None
    power: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        self._check_basic()
        m = len(self.velocity)
        for name in ("jerk", "power"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _vector(f"limits.{name}", getattr(self, name),
                                                       m, positive=True))
        if self.torque_speed is not None:
            object.__setattr__(self, "torque_speed", _torque_speed(self.torque_speed, m))

    def _check_basic(self) -> None:
        object.__setattr__(self, "velocity", _vector("limits.velocity", self.velocity,
                                                     positive=True))
        m = len(self.velocity)
        if m == 0:
            raise ConfigError("limits.velocity", [], "must have one entry per joint")
        object.__setattr__(self, "acceleration", _vector("limits.acceleration",
                                                         self.acceleration, m, positive=True))
        object.__setattr__(self, "torque", _vector("limits.torque", self.torque, m,
                                                   positive=True))
        if isinstance(self.position, str):
            raise ConfigError("limits.position", self.position, "must be a list of [lo, hi] "
                              "pairs, not a string")
        if self.position is not None:
            try:
                rows = list(self.position)
            except TypeError:
                raise ConfigError("limits.position", self.position,
                                  "must be a list of [lo, hi] pairs, one per joint") from None
            if len(rows) != m:
                raise ConfigError("limits.position", rows,
                                  f"must have {m} [lo, hi] pairs (one per joint)")
            pairs = []
            for i, row in enumerate(rows):
                lo, hi = _vector(f"limits.position[{i}]", row, 2)
                if not lo < hi:
                    raise ConfigError(f"limits.position[{i}]", [lo, hi], "needs lo < hi")
                pairs.append((lo, hi))
            object.__setattr__(self, "position", tuple(pairs))

    @property
    def n(self) -> int:
        """Number of joints the limits are given for."""
        return len(self.velocity)


def _as_list(key: str, value: Any, what: str) -> list:
    """``value`` as a list (ConfigError naming ``key`` for a string or a scalar)."""
    if isinstance(value, str):
        raise ConfigError(key, value, f"must be {what}, not a string")
    try:
        return list(value)
    except TypeError:
        raise ConfigError(key, value, f"must be {what}") from None


def _torque_speed(value: Any, m: int) -> tuple:
    """``limits.torque_speed`` as one (speed, torque) table per joint (see :class:`Limits`)."""
    key = "limits.torque_speed"
    items = _as_list(key, value, "[stall_torque, no_load_speed] or a list of one entry per "
                     "joint")
    if len(items) == 2 and all(isinstance(v, (int, float, np.integer, np.floating))
                               and not isinstance(v, bool) for v in items):
        items = [items] * m                      # one line for every joint
    if len(items) != m:
        raise ConfigError(key, items, f"must have {m} entries (one per joint), each "
                          "[stall_torque, no_load_speed] or [[speed, torque], ...]")
    tables = []
    for j, item in enumerate(items):
        k = f"{key}[{j}]"
        rows = _as_list(k, item, "[stall_torque, no_load_speed] or [[speed, torque], ...]")
        if len(rows) == 2 and not any(isinstance(r, (list, tuple)) for r in rows):
            stall, no_load = _vector(k, rows, 2, positive=True)
            tables.append(((0.0, stall), (no_load, 0.0)))
            continue
        if len(rows) < 2:
            raise ConfigError(k, rows, "a (speed, torque) table needs at least 2 points")
        pts = [_vector(f"{k}[{i}]", r, 2) for i, r in enumerate(rows)]
        if pts[0][0] != 0.0:
            raise ConfigError(k, [list(p) for p in pts], "the first speed must be 0 (the "
                              "stall torque)")
        for i in range(1, len(pts)):
            if not pts[i][0] > pts[i - 1][0]:
                raise ConfigError(k, [list(p) for p in pts], f"speeds must increase strictly:"
                                  f" {pts[i][0]:g} rad/s after {pts[i - 1][0]:g} rad/s")
        if any(t < 0 for _, t in pts) or pts[0][1] <= 0:
            raise ConfigError(k, [list(p) for p in pts], "torques must be >= 0 and the stall "
                              "torque > 0")
        tables.append(tuple(pts))
    return tuple(tables)


#: Default width w of the smoothed Coulomb friction tau_c tanh(q_dot / w), rad/s.
COULOMB_WIDTH = 1e-2


@dataclass(frozen=True)
class Joints:
    """Per-joint drive properties (the ``[joints]`` table); every entry optional.

    Parameters
    ----------
    name : tuple of str, shape (m,), optional
        Joint names for exported trajectories (default ``joint1..jointm``).
    viscous : tuple of float, shape (m,), optional
        Viscous friction b_i, N m s/rad.
    coulomb : tuple of float, shape (m,), optional
        Coulomb friction tau_c,i, N m. The motor torque is
        ``tau + b q_dot + tau_c tanh(q_dot / w)`` (:func:`flexarm.dynamics.friction`):
        the smoothing keeps every torque margin continuous in the design.
    coulomb_width : float
        w, rad/s (default :data:`COULOMB_WIDTH` = 0.01 rad/s: the smoothed friction is
        within 1 % of tau_c for |q_dot| >= 2.65 w).
    stiffness : tuple of float, shape (m,), optional
        Joint (gearbox) stiffness k_i > 0, N m/rad: Spong's elastic joint
        (:mod:`flexarm.dynamics.elastic`); None: rigid joints.
    damping : tuple of float, shape (m,), optional
        Joint damping d_i >= 0, N m s/rad (with ``stiffness``; default 0).
    motor_inertia : tuple of float, shape (m,), optional
        Rotor inertia J_m,i >= 0 reflected to the link side (n^2 J_rotor), kg m^2
        (with ``stiffness``; default 0).
    gear_ratio : tuple of float, shape (m,), optional
        n_i > 0. Every motor quantity is given and reported reflected to the link side,
        so the ratio is recorded only (default 1).

    Lengths are checked against the arm in :class:`Arm`.
    """

    name: tuple[str, ...] | None = None
    viscous: tuple[float, ...] | None = None
    coulomb: tuple[float, ...] | None = None
    coulomb_width: float = COULOMB_WIDTH
    stiffness: tuple[float, ...] | None = None
    damping: tuple[float, ...] | None = None
    motor_inertia: tuple[float, ...] | None = None
    gear_ratio: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.name is not None:
            if isinstance(self.name, str):
                raise ConfigError("joints.name", self.name, "must be a list of strings, one "
                                  "per joint")
            names = tuple(self.name)
            for i, v in enumerate(names):
                if not isinstance(v, str) or not v.strip():
                    raise ConfigError(f"joints.name[{i}]", v, "must be a non-empty string")
            if len(set(names)) != len(names):
                raise ConfigError("joints.name", list(names), "must be distinct")
            object.__setattr__(self, "name", names)
        for key in ("viscous", "coulomb", "damping", "motor_inertia"):
            v = getattr(self, key)
            if v is not None:
                vec = _vector(f"joints.{key}", v)
                for i, c in enumerate(vec):
                    _nonneg(f"joints.{key}[{i}]", c)
                object.__setattr__(self, key, vec)
        for key in ("stiffness", "gear_ratio"):
            v = getattr(self, key)
            if v is not None:
                object.__setattr__(self, key, _vector(f"joints.{key}", v, positive=True))
        if self.stiffness is None:
            for key in ("damping", "motor_inertia"):
                if getattr(self, key) is not None:
                    raise ConfigError(f"joints.{key}", list(getattr(self, key)),
                                      "needs joints.stiffness (an elastic joint)")
        object.__setattr__(self, "coulomb_width",
                           _positive("joints.coulomb_width", self.coulomb_width))

    def check(self, m: int) -> None:
        """Raise ConfigError unless every per-joint entry has m values."""
        for key in ("name", "viscous", "coulomb", "stiffness", "damping", "motor_inertia",
                    "gear_ratio"):
            v = getattr(self, key)
            if v is not None and len(v) != m:
                raise ConfigError(f"joints.{key}", list(v),
                                  f"must have {m} entries, one per joint")

    @property
    def elastic(self) -> bool:
        """True if the joints are elastic (``stiffness`` set)."""
        return self.stiffness is not None

    def elastic_arrays(self, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """k, d, J_m as arrays of shape (m,) (0 where not given)."""
        return tuple(np.zeros(m) if v is None else np.asarray(v, float)
                     for v in (self.stiffness, self.damping, self.motor_inertia))

    @property
    def has_friction(self) -> bool:
        """True if any viscous or Coulomb coefficient is non-zero."""
        return any(v is not None and any(c > 0 for c in v)
                   for v in (self.viscous, self.coulomb))

    def names(self, m: int) -> list[str]:
        """Joint names, ``joint1..jointm`` by default."""
        return list(self.name) if self.name is not None else [f"joint{j + 1}"
                                                               for j in range(m)]

    @property
    def is_default(self) -> bool:
        """True if nothing is set (the table is then left out of config.toml)."""
        return self == Joints()


@dataclass(frozen=True)
class Task:
    """Point-to-point task in the X-Z plane.

    Parameters
    ----------
    start, goal : tuple of float, shape (2,)
        End-effector points (x, z), m.
    elbow : int
        +1 selects theta_2 > 0, -1 selects theta_2 < 0 (two-link closed form);
        for m > 2 links the sign of the last joint of the seed configuration.
    duration : float
        Transfer time T, s.
    tolerance : float
        End-point accuracy epsilon, m (ERRATA item 5: deformed tip, Cartesian).
    singularity_margin : float
        Minimum distance of theta_2..theta_m from 0 and +-pi, rad.
    settle_time : float
        S >= 0, s: the joints rest at the goal for t in [T, T + S] while the flexible
        model integrates on; the end-point and every other margin cover the hold
        (0 = the paper's check at t = T only).
    settle_tolerance : float or None
        Tip error band that defines the settling time, m (default epsilon).
    compensate : {"none", "static"}
        "static": the start and goal joint angles put the statically deflected tip
        (gravity and payload, chosen model) exactly on the start and goal points.
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    elbow: int = 1
    duration: float = 1.0
    tolerance: float = 0.02
    singularity_margin: float = 0.05
    settle_time: float = 0.0
    settle_tolerance: float | None = None
    compensate: Literal["none", "static"] = "none"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vector("task.start", self.start, 2))
        object.__setattr__(self, "goal", _vector("task.goal", self.goal, 2))
        if self.elbow not in (1, -1) or isinstance(self.elbow, bool):
            raise ConfigError("task.elbow", self.elbow, "must be +1 (theta2 > 0) or -1")
        object.__setattr__(self, "elbow", int(self.elbow))
        object.__setattr__(self, "duration", _positive("task.duration", self.duration))
        object.__setattr__(self, "tolerance", _positive("task.tolerance", self.tolerance))
        margin = _nonneg("task.singularity_margin", self.singularity_margin)
        if margin >= math.pi / 2:
            raise ConfigError("task.singularity_margin", margin, "must be in [0, pi/2)")
        object.__setattr__(self, "singularity_margin", margin)
        settle = _nonneg("task.settle_time", self.settle_time)
        if settle > 3600.0:
            raise ConfigError("task.settle_time", settle, "must be in [0, 3600] s")
        object.__setattr__(self, "settle_time", settle)
        if self.settle_tolerance is not None:
            object.__setattr__(self, "settle_tolerance",
                               _positive("task.settle_tolerance", self.settle_tolerance))
        if self.compensate not in ("none", "static"):
            raise ConfigError("task.compensate", self.compensate, "must be 'none' or 'static'")

    @property
    def settle_band(self) -> float:
        """Tip error band of the settling time, m (``settle_tolerance`` or epsilon)."""
        return float(self.tolerance if self.settle_tolerance is None else self.settle_tolerance)


ModelKind = Literal["rigid", "small", "large"]


@dataclass(frozen=True)
class ModelOptions:
    """Dynamics model choice and its options (the ``[model]`` table).

    Parameters
    ----------
    kind : {"rigid", "small", "large"}
        Rigid links, small-deformation (linear) Timoshenko elements, or
        large-deformation Timoshenko elements with the Green strains of eq. (2.2).
    kinematics : {"complete", "paper"}
        "paper": link i+1's frame turns with the joint angles only (eq. 2.4);
        "complete" (default): it also turns with link i's tip section rotation.
    rotary_inertia : bool
        Include the rho*I*psi_dot^2 term absent from eq. (2.3) (default true).
    shear : {"standard", "paper"}
        Shear energy 1/2 kGA gamma^2 (standard) or the literal 1/2 kGA Lambda^2
        of eq. (2.5) with Lambda = gamma/2 (ERRATA item 4).
    initial : {"static", "undeformed"}
        Start from static equilibrium under gravity, or undeformed.
    damping_mass, damping_stiffness : float
        Rayleigh damping coefficients alpha (1/s) and beta (s) of the flexible
        coordinates; 0 (no damping) by default.
    damping_ratio : float
        zeta_d in [0, 1): stiffness-proportional damping with beta set so that the
        first locked-joint mode at the start pose, payload on, has damping ratio
        zeta_d (:mod:`flexarm.dynamics.modal`); 0 = off. Excludes damping_stiffness.
    time_step : float
        Integrator step, s.
    newton_tol : float
        Relative tolerance of the implicit integrator's Newton iterations.
    grid : int
        Number of time samples of the constraint grid and of the output time series;
        2001 keeps every margin within 0.1 % of a 4x finer grid on the presets.
    axial_strain : {"none", "green"}
        Large model only (default "none"): "green" keeps the axial Green strain E0 = w_x^2/2 of
        eq. (2.2) (with the paper's zero axial displacement it stiffens the link
        at large deflections); "none" drops it (axially free link, as a
        geometrically exact beam whose axial displacement relaxes E0).

    The defaults are the physical options, those that agree with an independent
    geometrically exact simulator (Exudyn, tests/dynamics/test_exudyn.py); the
    ``paper-*`` presets set the paper's options (``"paper"``, false, ``"green"``)
    explicitly.
    """

    kind: ModelKind = "rigid"
    kinematics: Literal["paper", "complete"] = "complete"
    rotary_inertia: bool = True
    shear: Literal["standard", "paper"] = "standard"
    initial: Literal["static", "undeformed"] = "static"
    damping_mass: float = 0.0
    damping_stiffness: float = 0.0
    damping_ratio: float = 0.0
    time_step: float = 1e-3
    newton_tol: float = 1e-10
    grid: int = 2001
    axial_strain: Literal["green", "none"] = "none"

    def __post_init__(self) -> None:
        choices = {
            "axial_strain": ("green", "none"),
            "kind": ("rigid", "small", "large"),
            "kinematics": ("paper", "complete"),
            "shear": ("standard", "paper"),
            "initial": ("static", "undeformed"),
        }
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ConfigError(f"model.{name}", getattr(self, name),
                                  "must be one of " + ", ".join(map(repr, allowed)))
        if not isinstance(self.rotary_inertia, bool):
            raise ConfigError("model.rotary_inertia", self.rotary_inertia,
                              "must be true or false")
        for name in ("damping_mass", "damping_stiffness", "damping_ratio"):
            object.__setattr__(self, name, _nonneg(f"model.{name}", getattr(self, name)))
        if self.damping_ratio >= 1.0:
            raise ConfigError("model.damping_ratio", self.damping_ratio,
                              "must be in [0, 1) (a fraction of critical damping)")
        if self.damping_ratio > 0 and self.damping_stiffness > 0:
            raise ConfigError("model.damping_ratio", self.damping_ratio,
                              "sets the stiffness-proportional damping itself; do not also set "
                              "model.damping_stiffness")
        dt = _positive("model.time_step", self.time_step)
        if dt > 0.1:
            raise ConfigError("model.time_step", dt, "must be in (0, 0.1] s")
        object.__setattr__(self, "time_step", dt)
        tol = _positive("model.newton_tol", self.newton_tol)
        if tol >= 1e-2:
            raise ConfigError("model.newton_tol", tol, "must be in (0, 1e-2)")
        object.__setattr__(self, "newton_tol", tol)
        if isinstance(self.grid, bool) or not isinstance(self.grid, (int, np.integer)) \
                or not 11 <= int(self.grid) <= 100001:
            raise ConfigError("model.grid", self.grid, "must be an integer in [11, 100001]")
        object.__setattr__(self, "grid", int(self.grid))


@dataclass(frozen=True)
class Arm:
    """A planar serial arm of m links with a tip payload.

    Parameters
    ----------
    links : tuple of Link, length m
        Base to tip.
    payload : Payload
        Tip mass and inertia.
    limits : Limits
        Joint limits, one entry per link.
    gravity : float
        Gravitational acceleration along -Z, m/s^2 (0 for a horizontal plane).
    name : str
        Free text.
    joints : Joints
        Joint names and friction (the ``[joints]`` table).
    """

    links: tuple[Link, ...]
    limits: Limits
    payload: Payload = field(default_factory=Payload)
    gravity: float = 9.81
    name: str = "arm"
    joints: Joints = field(default_factory=Joints)

    def __post_init__(self) -> None:
        links = tuple(self.links)
        if not links:
            raise ConfigError("links", [], "needs at least one [[links]] table")
        for i, link in enumerate(links):
            if not isinstance(link, Link):
                raise ConfigError(f"links[{i}]", link, "must be a Link")
        object.__setattr__(self, "links", links)
        if self.limits.n != len(links):
            raise ConfigError("limits.velocity", list(self.limits.velocity),
                              f"must have {len(links)} entries, one per link")
        if not isinstance(self.joints, Joints):
            raise ConfigError("joints", self.joints, "must be a Joints table")
        self.joints.check(len(links))
        object.__setattr__(self, "gravity", _nonneg("gravity", self.gravity))
        if not isinstance(self.name, str):
            raise ConfigError("name", self.name, "must be a string")

    @property
    def n_links(self) -> int:
        """Number of links (= joints) m."""
        return len(self.links)

    @property
    def lengths(self) -> np.ndarray:
        """Link lengths, shape (m,)."""
        return np.array([lk.length for lk in self.links])

    @property
    def masses(self) -> np.ndarray:
        """Link masses, shape (m,)."""
        return np.array([lk.mass for lk in self.links])

    def with_payload(self, mass: float, inertia: float | None = None) -> Arm:
        """Copy with another payload (inertia kept unless given)."""
        inertia = self.payload.inertia if inertia is None else inertia
        return replace(self, payload=Payload(mass=mass, inertia=inertia))


@dataclass(frozen=True)
class Scenario:
    """Everything one run needs: the arm, the task and the model options."""

    arm: Arm
    task: Task
    model: ModelOptions = field(default_factory=ModelOptions)

    def __post_init__(self) -> None:
        reach = float(self.arm.lengths.sum())
        for key in ("start", "goal"):
            point = np.asarray(getattr(self.task, key))
            r = float(np.hypot(*point))
            inner = _inner_reach(self.arm.lengths)
            if r > reach * (1 + 1e-12) or r < inner * (1 - 1e-12):
                raise ConfigError(f"task.{key}", list(getattr(self.task, key)),
                                  f"is out of reach: distance from the base {r:.6g} m must lie "
                                  f"in [{inner:.6g}, {reach:.6g}] m")


def _inner_reach(lengths: np.ndarray) -> float:
    """Smallest reachable radius of a planar chain with unlimited joints."""
    longest = float(lengths.max())
    return max(0.0, longest - float(lengths.sum() - longest))
