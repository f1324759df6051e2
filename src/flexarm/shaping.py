"""Tuning an input-shaped profile to the arm: the first locked-joint mode and its range.

A :class:`~flexarm.profiles.shaped.ShapedProfile` is tuned by default to the
first locked-joint mode of the arm carrying its configured payload
(``payload.mass``, ``payload.inertia``), computed as for ``model.damping_ratio``
(:func:`flexarm.dynamics.modal.locked_modes`, linear stiffness K_0) **at the start
pose** (the inverse kinematics of ``task.start`` on the task's elbow branch).
The flexible model of the scenario is used, or the large model with the same
options when the scenario's model is rigid (the rigid model has no modes). Its
damping ratio is the one the model's Rayleigh damping gives that mode,
``alpha / (2 omega) + beta omega / 2`` (``model.damping_mass``, the effective
stiffness coefficient beta of ``model.damping_stiffness`` or ``model.damping_ratio``).

The first frequency changes with the pose (the arm's inertia about the joints
changes with the elbow angle): :func:`frequency_range` gives its range over a
motion. A shaper tuned at the start pose then meets a different frequency on
the way; a ZV shaper loses its zero vibration beyond a few percent of frequency
error, ZVD and EI tolerate more (``docs/shaping.md``).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from flexarm import kinematics
from flexarm.arm import Scenario
from flexarm.errors import ConfigError
from flexarm.profiles import Profile, ShapedProfile

__all__ = ["bind", "first_mode", "frequency_range", "mode_model", "resolve_options",
           "shaper_info", "shaper_record", "start_pose"]


def mode_model(scenario: Scenario):
    """The flexible model the modes are computed with (large if the scenario is rigid)."""
    from flexarm.models import get_model

    kind = scenario.model.kind
    return get_model(scenario.model if kind != "rigid" else replace(scenario.model, kind="large"))


def start_pose(scenario: Scenario) -> np.ndarray:
    """Joint angles of ``task.start`` (inverse kinematics, the task's elbow), shape (m,)."""
    task = scenario.task
    return np.asarray(kinematics.inverse(scenario.arm.lengths, task.start, task.elbow), float)


def first_mode(scenario: Scenario, pose: np.ndarray | None = None) -> tuple[float, float]:
    """First locked-joint frequency (Hz) and its damping ratio, payload on.

    Parameters
    ----------
    scenario : Scenario
    pose : array, shape (m,), optional
        Joint angles, rad (default :func:`start_pose`).

    Returns
    -------
    frequency : float
        Hz.
    damping : float
        Damping ratio of that mode under the model's Rayleigh damping.
    """
    from flexarm.dynamics.modal import locked_modes

    model = mode_model(scenario)
    q = start_pose(scenario) if pose is None else np.asarray(pose, dtype=float)
    w = float(locked_modes(model, scenario.arm, q).omega[0])
    o = scenario.model
    beta = model.stiffness_damping(scenario.arm, q)
    zeta = o.damping_mass / (2.0 * w) + beta * w / 2.0
    if not zeta < 1.0:
        raise ConfigError("--shaper-damping", zeta, "the first mode is overdamped: no "
                          "shaper applies; give --shaper-damping in [0, 1)")
    return w / (2.0 * math.pi), float(zeta)


def frequency_range(scenario: Scenario, poses: np.ndarray) -> tuple[float, float]:
    """Smallest and largest first locked-joint frequency over poses, Hz.

    Parameters
    ----------
    poses : array, shape (N, m)
        Joint angles, rad.
    """
    from flexarm.dynamics.modal import locked_modes

    model = mode_model(scenario)
    f = [float(locked_modes(model, scenario.arm, q).frequency[0])
         for q in np.atleast_2d(np.asarray(poses, dtype=float))]
    return min(f), max(f)


def resolve_options(scenario: Scenario, profile_options: dict[str, Any]) -> dict[str, Any]:
    """Profile options with the shaper's frequency and damping filled in (once per plan).

    Without ``shaper`` the options are returned unchanged. With it, a missing
    ``shaper_frequency`` / ``shaper_damping`` is the first mode's
    (:func:`first_mode`), so that every stage of a plan, on whatever model, and every
    later re-simulation (``flexarm robustness``) uses the same shaper.
    """
    if profile_options.get("shaper") is None:
        return dict(profile_options)
    out = dict(profile_options)
    if out.get("shaper_frequency") is None or out.get("shaper_damping") is None:
        f, z = first_mode(scenario)
        if out.get("shaper_frequency") is None:
            out["shaper_frequency"] = f
        if out.get("shaper_damping") is None:
            out["shaper_damping"] = z
    return out


def bind(profile: Profile, scenario: Scenario, duration: float, *,
         objective: str | None = None, fixes_duration: bool = True) -> Profile:
    """A shaped profile tuned (:func:`first_mode` where not given) and ending at ``duration``.

    Any other profile is returned unchanged.

    Parameters
    ----------
    duration : float
        T, s.
    objective : str, optional
        Name of the objective (for the message below).
    fixes_duration : bool
        Whether the objective holds T fixed. A shaped motion's shape depends on T (its
        impulse times are in seconds), so an objective that searches T (min-time,
        min-settled-time) is refused (ConfigError) rather than planned on a wrong shape.
    """
    if not isinstance(profile, ShapedProfile):
        return profile
    if not fixes_duration:
        raise ConfigError("--shaper", profile.shaper,
                          f"is not supported with --objective {objective}: the shaped "
                          "motion's shape depends on T, which this objective searches; use "
                          "an objective at fixed T (dlcc, min-effort, min-residual)")
    f, z = profile.frequency, profile.damping
    if f is None or z is None:
        f0, z0 = first_mode(scenario)
        f = f0 if f is None else f
        z = z0 if z is None else z
    return profile.bound(f, z, duration)


def shaper_info(profile: Profile, scenario: Scenario, poses: np.ndarray | None = None) -> dict:
    """The shaper of a bound profile and the first frequency's range over ``poses``.

    Parameters
    ----------
    poses : array, shape (N, m), optional
        Poses of the motion (default: 11 poses on the joint-space segment from the start
        to the goal pose).

    Returns
    -------
    dict
        ``{}`` for an unshaped profile; else :meth:`ShapedProfile.to_dict` plus
        ``tuning_pose`` (rad) and ``frequency_range_hz`` (min, max over the poses).
    """
    if not isinstance(profile, ShapedProfile):
        return {}
    q0 = start_pose(scenario)
    if poses is None:
        task = scenario.task
        q1 = np.asarray(kinematics.inverse(scenario.arm.lengths, task.goal, task.elbow,
                                           seed=None if q0.size == 2 else q0), float)
        poses = q0 + np.linspace(0.0, 1.0, 11)[:, None] * (q1 - q0)
    lo, hi = frequency_range(scenario, poses)
    return {**profile.to_dict(), "tuning_pose": q0.tolist(), "frequency_range_hz": [lo, hi]}


def shaper_record(profile: Profile, scenario: Scenario, trajectory=None) -> dict:
    """``{"shaper": shaper_info(...)}`` over 11 poses of ``trajectory`` (or ``{}``).

    Parameters
    ----------
    trajectory : Trajectory, optional
        The motion; its poses ``q`` (N, m) are sampled at 11 evenly spaced indices.
    """
    if not isinstance(profile, ShapedProfile):
        return {}
    poses = None
    if trajectory is not None:
        q = np.asarray(trajectory.q, dtype=float)
        poses = q[np.unique(np.linspace(0, q.shape[0] - 1, 11).round().astype(int))]
    return {"shaper": shaper_info(profile, scenario, poses)}
