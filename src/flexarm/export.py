"""Export a run's motion at a controller's rate (issue 24, item 5): ``flexarm export``.

A run directory (``flexarm plan``, ``simulate`` or ``bound`` ``--out``) holds the motion
in one of three forms; each is turned into exact piecewise polynomials q(zeta) on
normalized time zeta = t / T (:class:`~flexarm.profiles.PiecewisePoly`), which are then
evaluated at the controller's samples t_k = k / rate (and at T, the last point):

* a **profile** motion (``plan``; ``simulate`` with a profile): the family's own pieces
  (:meth:`flexarm.profiles.Profile.pieces`) between the run's poses, so positions,
  velocities and accelerations are the profile's exact values at every sample;
* a **bound** motion: the transcription's nodes (``nodes.csv``): the acceleration is
  linear on each interval, the angles cubic, exactly (:mod:`flexarm.bound.transcription`);
* a **sampled** motion (an open-loop ``simulate``): the quintic Hermite interpolant of the
  samples (q, q_dot, q_ddot) of ``timeseries.csv``, the interpolant the flexible
  integrator uses between samples (:func:`flexarm.dynamics._kernels.hermite5`).

The feed-forward torques (``effort``) are the motor torques of the run's model: on the
rigid model the inverse dynamics at every sample (with the run's payload and the joint
friction of ``[joints]``); on a flexible model the not-a-knot cubic spline of the torque
columns of ``timeseries.csv`` (the interpolant ``simulate --torques`` uses; the run's
samples are the dense simulation grid).

The json and yaml files follow ROS ``trajectory_msgs/msg/JointTrajectory`` (ROS 2 field
names: ``header``, ``joint_names``, ``points`` with ``positions``, ``velocities``,
``accelerations``, ``effort`` and ``time_from_start: {sec, nanosec}``). Joint names come
from ``joints.name`` (default ``joint1..jointm``). The csv has one row per point:
``time_from_start``, then ``position_<name>``, ``velocity_<name>``,
``acceleration_<name>``, ``effort_<name>`` for every joint.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from flexarm.arm import Scenario
from flexarm.errors import ConfigError

__all__ = ["FORMATS", "MAX_POINTS", "ExportedTrajectory", "RunMotion", "export_run",
           "load_run", "to_message", "write_trajectory"]

FORMATS = ("csv", "json", "yaml")

#: Largest number of exported points (rate x T + 2).
MAX_POINTS = 1_000_000


@dataclass(frozen=True)
class RunMotion:
    """The motion of a run directory as exact pieces.

    Attributes
    ----------
    scenario : Scenario
        The run's scenario with the motion's payload.
    pieces : PiecewisePoly
        q(zeta) of the motion, breaks (1, m, P + 1).
    duration : float
        T, s.
    source : {"profile", "bound", "sampled"}
    timeseries : tuple of (array (N,), array (N, m)) or None
        The run's sample times and torques over [0, T] (flexible models' effort).
    """

    scenario: Scenario
    pieces: Any
    duration: float
    source: str
    timeseries: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True)
class ExportedTrajectory:
    """A motion sampled at a controller's rate (plain data).

    Attributes
    ----------
    joint_names : list of str, length m
    t : array, shape (N,)
        time_from_start, s: k / rate for k = 0, 1, ... up to T, and T last.
    positions, velocities, accelerations, effort : arrays, shape (N, m)
        rad, rad/s, rad/s^2 and N m.
    rate : float
        Hz.
    source : str
        How the motion was resampled (:class:`RunMotion`).
    """

    joint_names: list[str]
    t: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    effort: np.ndarray
    rate: float
    source: str

    def to_dict(self) -> dict:
        """The ROS ``trajectory_msgs/JointTrajectory`` message as a dict (:func:`to_message`)."""
        return to_message(self)


def _read_json(path: Path, run: str) -> dict:
    try:
        data = json.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError("RUN_DIR", run, f"has an unreadable result.json: "
                          f"{getattr(exc, 'strerror', None) or exc}") from None
    if not isinstance(data, dict):
        raise ConfigError("RUN_DIR", run, "has a result.json that is not a JSON object")
    return data


def _scenario(run_dir: Path, data: dict, run: str) -> Scenario:
    from flexarm import config as cfg

    if isinstance(data.get("scenario"), dict):
        return cfg.scenario_from_dict(data["scenario"])
    toml = run_dir / "config.toml"
    if not toml.is_file():
        raise ConfigError("RUN_DIR", run, "has no config.toml and its result.json no "
                          "scenario: not a flexarm run directory")
    return cfg.load_config(toml)


def load_run(run_dir: str | Path) -> RunMotion:
    """Read a run directory's motion (module docstring).

    Raises
    ------
    ConfigError
        Not a directory, no ``result.json``, or a result without a motion to export
        (e.g. an infeasible plan).
    """
    from flexarm.planning.problems import joint_endpoints
    from flexarm.profiles import get_profile

    run = str(run_dir)
    path = Path(run_dir)
    if not path.is_dir():
        raise ConfigError("RUN_DIR", run, "is not a directory (give the --out directory of "
                          "flexarm plan, simulate or bound)")
    if not (path / "result.json").is_file():
        raise ConfigError("RUN_DIR", run, "has no result.json: not a flexarm run directory "
                          "(give the --out directory of flexarm plan, simulate or bound)")
    data = _read_json(path / "result.json", run)
    sc = _scenario(path, data, run)
    command = data.get("command", "plan" if "objective" in data else None)
    m = sc.arm.n_links
    if command == "bound":
        return _bound_motion(path, data, sc, run)
    if command == "plan":
        T, mass = data.get("duration"), data.get("payload")
        if not _finite(T) or T <= 0 or not _finite(mass):
            raise ConfigError("RUN_DIR", run, "holds a plan without a motion (no finite "
                              "duration and payload: nothing feasible was found)")
        params, profile = data.get("x"), data.get("profile")
        comp = (data.get("info") or {}).get("compensated_poses")
        poses = ((np.array(comp["q_start"], float), np.array(comp["q_goal"], float))
                 if comp else joint_endpoints(sc))
        sc = _with(sc, T, mass)
    elif command == "simulate" and data.get("mode") == "prescribed":
        params, profile = data.get("params"), data.get("profile")
        poses = (np.array(data["q_start"], float), np.array(data["q_goal"], float))
        T = float(sc.task.duration)
    elif command == "simulate":
        return _sampled_motion(path, sc, run)
    else:
        raise ConfigError("RUN_DIR", run, "has a result.json of no known command (plan, "
                          "simulate, bound)")
    prof = get_profile(str(profile), m, **dict(data.get("profile_options") or {}))
    x = np.asarray(params if params is not None else [], dtype=float)
    pp = prof.pieces(x[None] if x.size else np.zeros((1, 0)), *poses)
    return RunMotion(scenario=sc, pieces=pp, duration=float(T), source="profile",
                     timeseries=_run_torques(path, sc, float(T), run))


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _with(sc: Scenario, T: float, mass: float) -> Scenario:
    """The scenario with the motion's duration and payload."""
    return replace(sc, arm=sc.arm.with_payload(float(mass)),
                   task=replace(sc.task, duration=float(T)))


def _run_torques(path: Path, sc: Scenario, T: float, run: str):
    """(t, tau) of timeseries.csv over [0, T] for a flexible model's effort (else None)."""
    if sc.model.kind == "rigid":
        return None
    from flexarm import io

    file = path / "timeseries.csv"
    if not file.is_file():
        raise ConfigError("RUN_DIR", run, "has no timeseries.csv (the flexible model's "
                          "torques are read from it)")
    header, data = io.read_timeseries(file)
    m = sc.arm.n_links
    need = ["t"] + [f"tau{j + 1}" for j in range(m)]
    if any(c not in header for c in need):
        raise ConfigError("RUN_DIR", run, "has a timeseries.csv without the columns "
                          + ",".join(need))
    t = data[:, header.index("t")]
    tau = data[:, [header.index(c) for c in need[1:]]]
    keep = np.concatenate([[True], np.diff(t) > 0]) & (t <= T * (1 + 1e-12))
    return t[keep], tau[keep]


def _bound_motion(path: Path, data: dict, sc: Scenario, run: str) -> RunMotion:
    """The bound's exact motion from ``nodes.csv``: linear acceleration per interval."""
    from flexarm import io
    from flexarm.profiles import PiecewisePoly

    T, mass = data.get("duration"), data.get("payload")
    if not _finite(T) or T <= 0 or not _finite(mass):
        raise ConfigError("RUN_DIR", run, "holds a bound without a motion (no finite "
                          "duration and payload)")
    header, nodes = io.read_timeseries(path / "nodes.csv")
    m = sc.arm.n_links
    col = {h: i for i, h in enumerate(header)}
    try:
        t = nodes[:, col["t"]]
        q = nodes[:, [col[f"q{j + 1}"] for j in range(m)]]
        dq = nodes[:, [col[f"dq{j + 1}"] for j in range(m)]]
        a0 = nodes[:-1, [col[f"a0_{j + 1}"] for j in range(m)]]
        a1 = nodes[:-1, [col[f"a1_{j + 1}"] for j in range(m)]]
    except KeyError as exc:
        raise ConfigError("RUN_DIR", run, f"has a nodes.csv without the column {exc}") \
            from None
    T = float(T)
    h = np.diff(t)                                              # (N,) s
    # q(s) = q_k + dq_k s + a0 s^2 / 2 + (a1 - a0) s^3 / (6 h), s = T u on zeta
    coef = np.stack([q[:-1], dq[:-1] * T, a0 * T**2 / 2,
                     (a1 - a0) * T**3 / (6 * h[:, None])], axis=-1)  # (N, m, 4)
    breaks = t / T
    breaks[0], breaks[-1] = 0.0, 1.0
    pp = PiecewisePoly(np.broadcast_to(breaks, (1, m, t.size)).copy(),
                       np.transpose(coef, (1, 0, 2))[None].copy())
    return RunMotion(scenario=_with(sc, T, mass), pieces=pp, duration=T, source="bound")


def _sampled_motion(path: Path, sc: Scenario, run: str) -> RunMotion:
    """An open-loop run: the quintic Hermite interpolant of its samples."""
    from flexarm import io
    from flexarm.profiles.piecewise import hermite_pieces

    file = path / "timeseries.csv"
    if not file.is_file():
        raise ConfigError("RUN_DIR", run, "has no timeseries.csv to export")
    header, data = io.read_timeseries(file)
    m = sc.arm.n_links
    cols = {}
    for name in ("q", "dq", "ddq", "tau"):
        names = [f"{name}{j + 1}" for j in range(m)]
        if any(c not in header for c in names):
            raise ConfigError("RUN_DIR", run, "has a timeseries.csv without the columns "
                              + ",".join(names))
        cols[name] = data[:, [header.index(c) for c in names]]
    t = data[:, header.index("t")]
    keep = np.concatenate([[True], np.diff(t) > 0])
    t = t[keep]
    pp = hermite_pieces(t, *(cols[k][keep] for k in ("q", "dq", "ddq")))
    return RunMotion(scenario=sc, pieces=pp, duration=float(t[-1]), source="sampled",
                     timeseries=(t, cols["tau"][keep]))


def sample_times(duration: float, rate: float) -> np.ndarray:
    """k / rate for k = 0 .. floor(T rate), and T if it is not one of them, shape (N,), s."""
    n = int(math.floor(duration * rate * (1 + 1e-12)))
    t = np.arange(n + 1) / rate
    t = t[t <= duration]
    if duration - t[-1] > 1e-9 / rate:
        t = np.append(t, duration)
    else:
        t[-1] = duration
    return t


def check_rate(rate: Any, duration: float | None = None) -> float:
    """``--rate`` as a float > 0 (and at most :data:`MAX_POINTS` points over T)."""
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not math.isfinite(rate) \
            or rate <= 0:
        raise ConfigError("--rate", rate, "must be a positive number of samples per "
                          "second (Hz), e.g. 1000")
    if duration is not None and duration * rate + 2 > MAX_POINTS:
        raise ConfigError("--rate", rate, f"gives {duration * rate:.3g} points over "
                          f"T = {duration:g} s; at most {MAX_POINTS} are written")
    return float(rate)


def export_run(run_dir: str | Path, rate: float) -> ExportedTrajectory:
    """The motion of a run directory at ``rate`` Hz (module docstring).

    Parameters
    ----------
    run_dir : str or Path
        ``--out`` directory of ``flexarm plan``, ``simulate`` or ``bound``.
    rate : float
        Controller rate, Hz, > 0.

    Returns
    -------
    ExportedTrajectory
    """
    check_rate(rate)
    motion = load_run(run_dir)
    T = motion.duration
    rate = check_rate(rate, T)
    t = sample_times(T, rate)
    q, dq, ddq = motion.pieces.evaluate(t[None] / T)
    q, dq, ddq = q[0], dq[0] / T, ddq[0] / T**2
    arm = motion.scenario.arm
    if motion.timeseries is None:
        from flexarm.dynamics import rigid
        from flexarm.dynamics.friction import with_friction

        effort = with_friction(arm.joints, dq, rigid.inverse_dynamics(arm, q, dq, ddq))
    else:
        from scipy.interpolate import CubicSpline

        ts, tau = motion.timeseries
        effort = CubicSpline(ts, tau, axis=0)(np.clip(t, ts[0], ts[-1]))
    q, dq, ddq, effort = (np.asarray(a, float) + 0.0 for a in (q, dq, ddq, effort))  # no -0.0
    return ExportedTrajectory(joint_names=arm.joints.names(arm.n_links), t=t, positions=q,
                              velocities=dq, accelerations=ddq, effort=effort,
                              rate=rate, source=motion.source)


def _duration(t: float) -> dict:
    """builtin_interfaces/Duration of t seconds: ``{sec, nanosec}``."""
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def to_message(traj: ExportedTrajectory) -> dict:
    """``trajectory_msgs/msg/JointTrajectory`` as plain data (ROS 2 field names)."""
    def row(a, k):
        return [float(v) for v in a[k]]

    points = [{"positions": row(traj.positions, k), "velocities": row(traj.velocities, k),
               "accelerations": row(traj.accelerations, k), "effort": row(traj.effort, k),
               "time_from_start": _duration(float(traj.t[k]))} for k in range(traj.t.size)]
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": list(traj.joint_names), "points": points}


def csv_table(traj: ExportedTrajectory) -> tuple[list[str], np.ndarray]:
    """Columns and rows of the csv format (module docstring)."""
    cols = ["time_from_start"]
    for kind in ("position", "velocity", "acceleration", "effort"):
        cols += [f"{kind}_{n}" for n in traj.joint_names]
    data = np.column_stack([traj.t, traj.positions, traj.velocities, traj.accelerations,
                            traj.effort])
    return cols, data


def render(traj: ExportedTrajectory, fmt: str) -> str:
    """The file's text in format ``fmt`` (one of :data:`FORMATS`)."""
    if fmt == "csv":
        cols, data = csv_table(traj)
        lines = [",".join(cols)] + [",".join(repr(float(v)) for v in r) for r in data]
        return "\n".join(lines) + "\n"
    if fmt == "json":
        return json.dumps(to_message(traj), indent=1) + "\n"
    if fmt == "yaml":
        try:
            import yaml
        except ImportError:
            raise ConfigError("--format", "yaml", "needs PyYAML: pip install "
                              "'flexarm[export]' (or use --format json)") from None
        return yaml.safe_dump(to_message(traj), sort_keys=False, default_flow_style=None)
    raise ConfigError("--format", fmt, "must be one of " + ", ".join(FORMATS))


def write_trajectory(traj: ExportedTrajectory, path: str | Path, fmt: str) -> None:
    """Write :func:`render` atomically to ``path``."""
    from flexarm import io

    io.atomic_write_text(path, render(traj, fmt))
