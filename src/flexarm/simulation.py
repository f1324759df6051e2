"""Simulate one motion: the library behind ``flexarm simulate``.

Two modes share one entry point, :func:`simulate`:

* **prescribed** -- the joints follow a profile family's trajectory q(zeta)
  (eq. 4.1 for the smooth trapezoid) over [0, T]; the model returns the joint
  torques (joint rows of eq. 5.2), the flexible response and the deformed tip.
* **open loop** -- the joints are driven by a table of torques
  (:class:`TorqueTable`, e.g. read by :func:`read_torques` from a CSV with
  columns ``t, tau1..taum``), starting at rest in the start pose.

Both give a frozen :class:`SimulationResult` with :meth:`~SimulationResult.summary`
and :meth:`~SimulationResult.to_dict` (the ``result.json`` of the CLI).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flexarm import shaping
from flexarm.arm import MAX_MAGNITUDE, Scenario
from flexarm.errors import ConfigError, SimulationError

__all__ = ["MAX_SAMPLES", "SimulationResult", "TorqueTable", "read_torques", "simulate"]

#: Largest number of output samples of a prescribed simulation.
MAX_SAMPLES = 1_000_000


@dataclass(frozen=True)
class TorqueTable:
    """Joint torques tabulated in time, for an open-loop simulation.

    Parameters
    ----------
    t : array, shape (N,)
        Times, s: t[0] = 0, strictly increasing, N >= 2.
    tau : array, shape (N, m)
        Joint torques, N m, finite.
    source : str
        What the user gave (e.g. ``"--torques run/timeseries.csv"``); every error
        message names it, and row numbers count data rows from 1.
    path : str, optional
        The file the table was read from.
    """

    t: np.ndarray
    tau: np.ndarray
    source: str = "torques"
    path: str | None = None

    def __post_init__(self) -> None:
        t = np.array(self.t, dtype=float)
        tau = np.array(self.tau, dtype=float)
        if tau.ndim == 1:
            tau = tau[:, None]
        if t.ndim != 1 or tau.ndim != 2 or tau.shape[0] != t.shape[0]:
            raise ConfigError(self.source, f"t {t.shape}, tau {tau.shape}",
                              "needs t of shape (N,) and tau of shape (N, m)")
        if t.size < 2:
            raise ConfigError(self.source, f"{t.size} data row(s)",
                              "needs at least 2 rows (t = 0 and a later time)")
        table = np.column_stack([t, tau])
        bad = ~np.isfinite(table)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            name = "t" if col == 0 else f"tau{col}"
            raise ConfigError(self.source, f"row {row + 1}",
                              f"{name} = {table[row, col]!r} is not a finite number")
        big = np.abs(tau) > MAX_MAGNITUDE      # 1e300 overflowed the rigid integrator
        if big.any():
            row, col = np.argwhere(big)[0]
            raise ConfigError(self.source, f"row {row + 1}",
                              f"tau{col + 1} = {float(tau[row, col]):g} N m: torques must "
                              f"be at most {MAX_MAGNITUDE:g} N m in magnitude")
        if t[0] != 0.0:
            raise ConfigError(self.source, "row 1", f"t = {t[0]!r}: the first time must be 0")
        step = np.diff(t)
        if np.any(step <= 0):
            row = int(np.argmax(step <= 0)) + 2
            raise ConfigError(self.source, f"row {row}",
                              f"t = {t[row - 1]!r} must be larger than the previous "
                              f"t = {t[row - 2]!r} (times must increase strictly)")
        t.setflags(write=False)
        tau.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "tau", tau)

    @property
    def n_joints(self) -> int:
        """Number of torque columns m."""
        return self.tau.shape[1]

    def row_at(self, time_s: float) -> int:
        """Data row (from 1) of the last sample at or before ``time_s``."""
        k = int(np.searchsorted(self.t, time_s, side="right")) - 1
        return min(max(k, 0), self.t.size - 1) + 1

    def where(self, time_s: float) -> str:
        """``"after row k"`` (the last row at or before ``time_s``), for messages."""
        return f"after row {self.row_at(time_s)}"


def read_torques(path: str | Path, n_joints: int, source: str | None = None) -> TorqueTable:
    """Read a torque table from a CSV with columns ``t, tau1..taum``.

    Parameters
    ----------
    path : str or Path
        The CSV (a ``timeseries.csv`` written by flexarm qualifies).
    n_joints : int
        m, the arm's joint count; columns ``tau1..taum`` must be present.
    source : str, optional
        Name used in messages (default ``"--torques PATH"``).

    Raises
    ------
    ConfigError
        Unreadable file, missing columns, fewer than 2 rows, a non-finite value
        or a non-increasing time (naming the file and the row).
    """
    from flexarm import io

    source = source or f"--torques {path}"
    need = ["t"] + [f"tau{j + 1}" for j in range(n_joints)]
    header, data = io.read_input_csv(path, source, need)
    extra = sorted(c for c in header if c.startswith("tau") and c[3:].isdigit()
                   and int(c[3:]) > n_joints)
    if extra:
        raise ConfigError(source, ",".join(header), f"has column {extra[0]} but the arm has "
                          f"{n_joints} joints (tau1..tau{n_joints})")
    cols = [header.index(c) for c in need]
    return TorqueTable(t=data[:, cols[0]], tau=data[:, cols[1:]], source=source, path=str(path))


@dataclass(frozen=True)
class SimulationResult:
    """One simulated motion and its constraint margins.

    Attributes
    ----------
    scenario : Scenario
    response : flexarm.dynamics.protocol.Response
        Time series, shapes (N, m) / (N, 2).
    mode : {"prescribed", "open-loop"}
    profile : str or None
        Profile family (prescribed mode).
    params : array, shape (n_params,), or None
        Design vector (prescribed mode).
    param_names : list of str or None
    torques_source : str or None
        Where the torques came from (open-loop mode): the file, else the table's source.
    q_start, q_goal : array, shape (m,)
        Joint angles of the start and goal poses, rad.
    margins : tuple of flexarm.planning.constraints.Margin
        Every constraint margin of the motion, as in ``flexarm plan``.
    wall_s : float
        Wall time of the model call, s.
    profile_options : dict
        Options of the profile family (prescribed mode), e.g. ``control_points``.
    duration : float or None
        T, s (the motion; the response may go on over the hold to T + S).
    hold : flexarm.planning.settle.HoldMetrics or None
        Residual amplitude and settling time over [T, T + S] (``task.settle_time``
        > 0, prescribed mode); the rigid model settles trivially (not simulated).
    phase : array of str, shape (N,), or None
        "move" for t <= T, "hold" after.
    compensation : dict or None
        ``task.compensate = "static"``: the compensated poses and their corrections.
    """

    scenario: Scenario
    response: Any
    mode: str
    profile: str | None
    params: np.ndarray | None
    param_names: list[str] | None
    torques_source: str | None
    q_start: np.ndarray
    q_goal: np.ndarray
    margins: tuple = field(default_factory=tuple)
    wall_s: float = 0.0
    profile_options: dict = field(default_factory=dict)
    duration: float | None = None
    hold: Any = None
    phase: np.ndarray | None = None
    compensation: dict | None = None

    # -- the result family (flexarm.results) ---------------------------------------------
    @property
    def value(self) -> float:
        """max_j peak |tau_j| / tau_max,j: the motion's peak normalized torque (1)."""
        tmax = np.asarray(self.scenario.arm.limits.torque, float)
        return float(np.max(self.peak_torque / tmax))

    @property
    def x(self) -> np.ndarray | None:
        """The design vector (prescribed mode; None in open loop)."""
        return self.params

    @property
    def status(self):
        """:class:`~flexarm.results.Outcome`: FEASIBLE if every margin is met, else
        INFEASIBLE."""
        from flexarm.results import Outcome

        return Outcome.FEASIBLE if self.feasible else Outcome.INFEASIBLE

    @property
    def message(self) -> str:
        """The violated margins ("" if none)."""
        bad = [m.name for m in self.margins if not m.satisfied]
        return "violated: " + ", ".join(bad) if bad else ""

    @classmethod
    def from_dict(cls, data: dict) -> SimulationResult:
        """The inverse of :meth:`to_dict` (``result.json``); the time series are not in it:
        ``response`` and ``phase`` are None, and the peaks and tip errors, computed from
        the response, are not available on the restored result."""
        from flexarm.config import scenario_from_dict
        from flexarm.planning.constraints import margins_from_dict
        from flexarm.planning.settle import HoldMetrics

        hold = data.get("hold")
        if hold is not None:
            hold = HoldMetrics(residual_amplitude=hold["residual_amplitude"],
                               settling_time=hold["settling_time"], settled=hold["settled"],
                               band=hold["settle_band"], window=hold["settle_window"],
                               simulated=hold["hold_simulated"])
        params = data.get("params")
        scenario = scenario_from_dict(data["scenario"])
        return cls(scenario=scenario, response=None,
                   mode=data["mode"], profile=data.get("profile"),
                   params=None if params is None else np.asarray(params, float),
                   param_names=data.get("param_names"), torques_source=data.get("torques_file"),
                   q_start=np.asarray(data["q_start"], float),
                   q_goal=np.asarray(data["q_goal"], float),
                   margins=margins_from_dict(data.get("margins", {})),
                   wall_s=float(data.get("wall_s", 0.0)),
                   profile_options=dict(data.get("profile_options") or {}),
                   duration=(float(scenario.task.duration) if data["mode"] == "prescribed"
                             else None), hold=hold, phase=None,
                   compensation=data.get("compensation"))

    @property
    def peak_torque(self) -> np.ndarray:
        """max_t |tau_j|, shape (m,), N m."""
        return np.abs(self.response.tau).max(axis=0)

    @property
    def peak_velocity(self) -> np.ndarray:
        """max_t |q_dot_j|, shape (m,), rad/s."""
        return np.abs(self.response.dq).max(axis=0)

    @property
    def peak_acceleration(self) -> np.ndarray:
        """max_t |q_ddot_j|, shape (m,), rad/s^2."""
        return np.abs(self.response.ddq).max(axis=0)

    @property
    def peak_deflection(self) -> np.ndarray:
        """max_t |w_j(l_j)|, shape (m,), m."""
        return np.abs(self.response.deflection).max(axis=0)

    @property
    def tip_error(self) -> np.ndarray:
        """|X_tip(t) - X_goal| at every sample, shape (N,), m."""
        return np.linalg.norm(np.asarray(self.response.tip, float)
                              - np.asarray(self.scenario.task.goal, float), axis=-1)

    @property
    def tip_error_final(self) -> float:
        """Distance of the deformed tip from the goal at t = T, m."""
        k = -1
        if self.duration is not None:
            k = int(np.searchsorted(self.response.t, self.duration * (1 - 1e-12)))
            k = min(k, len(self.response.t) - 1)
        return float(self.tip_error[k])

    @property
    def feasible(self) -> bool:
        """Every margin satisfied."""
        return all(m.satisfied for m in self.margins)

    def summary(self) -> str:
        """One line: mode, model, peak torques and final tip error."""
        sc = self.scenario
        peaks = ", ".join(f"{v:.4g}" for v in self.peak_torque)
        text = (f"{self.mode} {sc.model.kind} simulation of {sc.arm.name}: "
                f"peak |tau| = {peaks} N m, final tip error "
                f"{self.tip_error_final * 1e3:.3g} mm")
        violated = [m.name for m in self.margins if not m.satisfied]
        if violated:
            text += "; violated: " + ", ".join(violated)
        if self.hold is not None:
            from flexarm.planning.result import hold_line

            text += "\n" + hold_line(self.hold.to_dict())
        return text

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able content of ``result.json``."""
        from flexarm.config import scenario_to_dict
        from flexarm.planning.result import hold_keys

        prescribed = self.mode == "prescribed"
        return {
            "command": "simulate",
            "mode": self.mode,
            "model": self.scenario.model.kind,
            "profile": self.profile,
            "profile_options": dict(self.profile_options) if prescribed else None,
            "params": self.params.tolist() if prescribed and self.params is not None else None,
            "param_names": self.param_names,
            "torques_file": self.torques_source,
            "q_start": self.q_start.tolist(),
            "q_goal": self.q_goal.tolist(),
            "peak_torque": self.peak_torque.tolist(),
            "peak_velocity": self.peak_velocity.tolist(),
            "peak_acceleration": self.peak_acceleration.tolist(),
            "tip_error_final": self.tip_error_final,
            "peak_deflection": self.peak_deflection.tolist(),
            "margins": {m.name: m.to_dict() for m in self.margins},
            "wall_s": self.wall_s,
            "scenario": scenario_to_dict(self.scenario),
            "info": dict(self.response.info),
            **hold_keys(None if self.hold is None else self.hold.to_dict()),
            "hold": None if self.hold is None else self.hold.to_dict(),
            "compensation": self.compensation,
        }


def _check_samples(samples: int | None, default: int) -> int:
    if samples is None:
        return default
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) \
            or not 2 <= int(samples) <= MAX_SAMPLES:
        raise ConfigError("samples", samples, f"must be an integer in [2, {MAX_SAMPLES}]")
    return int(samples)


def _finite_response(resp, what: str, at_row=None) -> None:
    """Refuse a response with non-finite or overflowing values (no inf in JSON)."""
    for name in ("q", "dq", "ddq", "tau", "tip", "deflection"):
        arr = np.asarray(getattr(resp, name))
        bad = ~np.isfinite(arr)
        if bad.any():
            k = int(np.argwhere(bad)[0][0])
            t = float(resp.t[k])
            where = f" {at_row(t)} of the torques" if at_row is not None else ""
            raise SimulationError(f"{what}: the simulation overflowed ({name} is not finite)"
                                  f"{where}; check the magnitudes of the inputs", t)


def simulate(scenario: Scenario, profile: str = "trapezoid", params: Any = None, *,
             torques: TorqueTable | None = None, samples: int | None = None,
             **profile_options: Any) -> SimulationResult:
    """Simulate one motion of ``scenario`` with the model ``scenario.model.kind``.

    Parameters
    ----------
    scenario : Scenario
    profile : str
        Profile family of the prescribed motion (registry :data:`flexarm.profiles.PROFILES`).
    params : array_like, shape (n_params,), optional
        Its design vector, e.g. (za1, zb1, za2, zb2) for the trapezoid (eq. 4.1).
        Required when the family has parameters; not allowed with ``torques``.
    torques : TorqueTable, optional
        Open loop: replay these torques from rest at the start pose instead.
    samples : int, optional
        Output samples over [0, T] of a prescribed motion, in [2, MAX_SAMPLES]
        (default ``scenario.model.grid``); an open-loop run uses the table's times.
    **profile_options
        Options of the profile family (e.g. ``parameterization="via"``).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ConfigError
        A bad design vector, sample count or torque table.
    SimulationError
        The simulation diverged or overflowed (open loop: naming the table's row).
    """
    from flexarm.models import get_model
    from flexarm.planning.constraints import (
        PER_PIECE,
        motion_margins,
        response_margins,
        rest_holding_torques,
    )
    from flexarm.planning.motion import hold_of, hold_spacing, motion_trajectory, rest_poses
    from flexarm.planning.poses import joint_endpoints
    from flexarm.profiles import get_profile

    m = scenario.arm.n_links
    q0, q1 = joint_endpoints(scenario)
    mdl = get_model(scenario.model)
    x = None if params is None else np.atleast_1d(np.asarray(params, dtype=float))
    if torques is not None:
        if x is not None and x.size:
            raise ConfigError("params", x.tolist(), "cannot be combined with torques: an "
                              "open-loop run replays the torques and uses no profile")
        if not isinstance(torques, TorqueTable):
            raise ConfigError("torques", type(torques).__name__, "must be a TorqueTable")
        if torques.n_joints != m:
            raise ConfigError(torques.source, f"{torques.n_joints} torque columns",
                              f"must have {m}, one per joint")
        started = time.perf_counter()
        with np.errstate(all="ignore"):
            try:
                resp = mdl.open_loop(scenario.arm, torques.t, torques.tau, q0, np.zeros(m))
            except SimulationError as exc:
                reason = str(exc).rsplit(" (at t = ", 1)[0]
                raise SimulationError(
                    f"{torques.source}: the {scenario.model.kind} simulation diverged "
                    f"{torques.where(exc.time)} of the torques ({reason})", exc.time) from None
            _finite_response(resp, torques.source, torques.where)
            wall = time.perf_counter() - started
            margins = response_margins(scenario, resp, None)
        return SimulationResult(scenario=scenario, response=resp, mode="open-loop",
                                profile=None, params=None, param_names=None,
                                torques_source=torques.path or torques.source, q_start=q0,
                                q_goal=q1, margins=tuple(margins), wall_s=wall)
    prof = get_profile(profile, m, **profile_options)
    if x is None or x.size == 0:
        if prof.n_params:
            raise ConfigError("params", None, f"needs {prof.n_params} values: "
                              + ",".join(prof.param_names))
        x = np.zeros(0)
    x = prof.validate(x)[0]
    n = _check_samples(samples, scenario.model.grid)
    task = scenario.task
    T = float(task.duration)
    prof = shaping.bind(prof, scenario, T)
    # the motion as the planning problems pose, sample and hold it (planning.motion)
    q0, q1, compensation = rest_poses(mdl, scenario.arm, task, q0, q1)
    started = time.perf_counter()
    with np.errstate(all="ignore"):
        # the uniform output grid plus dense samples in every blend (adapted grid), then
        # the hold on a model whose links deform
        # elastic joints vibrate after arrival as flexible links do: their hold is simulated
        deforms = bool(mdl.deforms or scenario.arm.joints.elastic)
        S = float(task.settle_time) if deforms else 0.0
        traj, phase = motion_trajectory(prof, x, q0, q1, T, np.linspace(0.0, 1.0, n),
                                        PER_PIECE, S,
                                        hold_spacing(T, 1.0 / (n - 1),
                                                     scenario.model.time_step))
        resp = mdl.prescribed(scenario.arm, traj)
        _finite_response(resp, f"{scenario.model.kind} simulation")
        wall = time.perf_counter() - started
        # kinematic margins exact from the profile's pieces; torque incl. the rest poses
        # and the hold; the end point the worst over [T, T + S]
        # the rest poses' holding torques from the same model as the motion
        holding = rest_holding_torques(mdl, scenario.arm, np.stack([q0, q1]),
                                       scenario.model.time_step)
        margins = motion_margins(scenario, prof, x, resp, T, holding=holding,
                                 poses=(q0, q1)).record(0)
    hold = hold_of(resp, T, task, deforms)
    return SimulationResult(scenario=scenario, response=resp, mode="prescribed",
                            profile=profile, params=x, param_names=list(prof.param_names),
                            torques_source=None, q_start=q0, q_goal=q1,
                            margins=tuple(margins), wall_s=wall, duration=T, hold=hold,
                            phase=phase, compensation=compensation,
                            profile_options=dict(profile_options))
