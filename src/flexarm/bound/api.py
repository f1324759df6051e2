"""bound(): the rigid optimal-control bound of a scenario, re-checked by the planning code."""

from __future__ import annotations

import math
import time

import numpy as np

from flexarm.arm import MAX_MAGNITUDE, Scenario
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError
from flexarm.models import Trajectory, get_model
from flexarm.planning.constraints import response_batch_margins
from flexarm.planning.problems import OBJECTIVES as PLAN_OBJECTIVES
from flexarm.planning.problems import joint_endpoints

from .result import VIOLATION_TOL, BoundResult
from .transcription import (
    MASS_MAX,
    OBJECTIVES,
    Solution,
    TranscriptionSettings,
    solve_transcription,
)

__all__ = ["UNBOUNDED_RTOL", "UNITS", "bound", "dense_trajectory"]

UNITS = {name: PLAN_OBJECTIVES[name].spec.unit for name in OBJECTIVES}
"""Unit of the value per objective (the objective's :class:`~flexarm.planning.ObjectiveSpec`)."""

UNBOUNDED_RTOL = 1e-6
"""A DLCC optimum within this relative distance of ``mass_max`` counts as at the cap
(IPOPT with ``bound_relax_factor = 0`` ends ~1e-10 below an active bound)."""


def dense_trajectory(sol: Solution, refine: int = 10) -> Trajectory:
    """The transcription's own piecewise polynomials on a grid ``refine`` times finer.

    On interval k, with u in [0, h): q_ddot = a0 + (a1 - a0) u / h (linear), q_dot
    quadratic and q cubic. The sample at a node carries the acceleration of the interval
    that starts there; the last sample carries a1 of the last interval.

    Parameters
    ----------
    sol : Solution
        N intervals, node arrays (N + 1, m), controls a0, a1 (N, m).
    refine : int
        Sub-samples per interval (>= 1).

    Returns
    -------
    Trajectory
        ``refine * N + 1`` samples over [0, T].
    """
    N, m = sol.a0.shape
    h = sol.T / N
    u = (np.arange(refine) * (h / refine))[None, :, None]  # (1, r, 1)
    a0 = sol.a0[:, None, :]
    jk = (sol.a1 - sol.a0)[:, None, :] / h                  # slope of the acceleration
    q0 = sol.q[:-1, None, :]
    v0 = sol.dq[:-1, None, :]
    q = q0 + v0 * u + a0 * u**2 / 2 + jk * u**3 / 6
    dq = v0 + a0 * u + jk * u**2 / 2
    ddq = a0 + jk * u
    t = (np.arange(N)[:, None] * h + u[0, :, 0][None, :]).reshape(-1)
    return Trajectory(t=np.append(t, sol.T),
                      q=np.vstack([q.reshape(-1, m), sol.q[-1]]),
                      dq=np.vstack([dq.reshape(-1, m), sol.dq[-1]]),
                      ddq=np.vstack([ddq.reshape(-1, m), sol.a1[-1]]))


def check_task_args(scenario, objective: str, duration, payload, mass_max
                    ) -> tuple[float, float, float, np.ndarray, np.ndarray]:
    """The checks of a bound's T, tip mass and mass cap, shared by the rigid and the
    flexible bound: what the objective finds (its ObjectiveSpec, as in plan) may not be
    given; T > 0, mass >= 0, 0 < cap <= MAX_MAGNITUDE; a min-time goal away from the start.

    Returns
    -------
    cap, T, mass : float
        The mass cap (default :data:`MASS_MAX`), T and the tip mass (the scenario's
        where not given).
    q0, q1 : arrays, shape (m,)
        The rest poses (:func:`joint_endpoints`).
    """
    spec = PLAN_OBJECTIVES[objective].spec
    if "payload" in spec.finds and payload is not None:
        raise ConfigError("--payload", payload, f"is not used by --objective {objective}, "
                          "which finds the largest tip mass")
    if "duration" in spec.finds and duration is not None:
        raise ConfigError("--duration", duration, f"is not used by --objective {objective}, "
                          "which finds the shortest T")
    cap = MASS_MAX if mass_max is None else mass_max
    if isinstance(cap, bool) or not isinstance(cap, (int, float, np.floating, np.integer)) \
            or not (math.isfinite(cap) and 0 < cap <= MAX_MAGNITUDE):
        raise ConfigError("--mass-max", mass_max, "must be a positive number of kg, at most "
                          f"{MAX_MAGNITUDE:g}")
    T = float(scenario.task.duration if duration is None else duration)
    if not (math.isfinite(T) and T > 0):
        raise ConfigError("--duration", duration, "must be a positive number of seconds")
    mass = float(scenario.arm.payload.mass if payload is None else payload)
    if not (math.isfinite(mass) and mass >= 0):
        raise ConfigError("--payload", payload, "must be a number >= 0 (kg)")
    q0, q1 = joint_endpoints(scenario)
    if "duration" in spec.finds and np.allclose(q0, q1, rtol=0.0, atol=1e-12):
        raise ConfigError("task.goal", list(scenario.task.goal),
                          "equals task.start: a motion of zero length has no minimum "
                          "transfer time (T* = 0); give a goal away from the start")
    return float(cap), T, mass, q0, q1


def bound(scenario: Scenario, objective: str, *, duration: float | None = None,
          payload: float | None = None, intervals: int = 200, jerk: float | None = None,
          refine: int = 10, max_iter: int = 3000, tol: float = 1e-9,
          verbose: bool = False, mass_max: float | None = None) -> BoundResult:
    """Best rigid rest-to-rest motion under the planning constraints (direct transcription).

    Parameters
    ----------
    scenario : Scenario
        Arm, task; the model must be "rigid".
    objective : {"dlcc", "min-time", "min-effort"}
        Largest tip mass at fixed T (eq. 3.2), shortest T at fixed tip mass (eq. 3.6), or
        lowest peak |tau_i|/tau_max,i at fixed T and mass.
    duration : float, optional
        T for dlcc / min-effort (default ``scenario.task.duration``).
    payload : float, optional
        Tip mass for min-time / min-effort (default the arm's).
    intervals : int
        N of :mod:`flexarm.bound.transcription`.
    jerk : float, optional
        Jerk bound, rad/s^3 (default the config's ``limits.jerk``, per joint, if set).
    refine : int
        The re-check grid is ``refine`` times finer than the intervals.
    max_iter, tol, verbose
        IPOPT settings.
    mass_max : float, optional
        dlcc: the largest tip mass searched, kg (default
        :data:`flexarm.bound.transcription.MASS_MAX`, 1000 kg, as ``plan``). An optimum at
        this cap (below the static holding limit) is no optimum: the result has
        ``unbounded`` True and ``value`` is the cap, a lower bound of the largest mass.

    Returns
    -------
    BoundResult
        ``feasible`` is False (value nan) when IPOPT does not converge; the re-check's
        violations are reported in either case.

    Raises
    ------
    ConfigError
        Bad options.
    InfeasibleTaskError
        Infeasible before any motion (holding torque, poses, T below the kinematic
        rest-to-rest time).
    """
    t0 = time.perf_counter()
    if objective not in OBJECTIVES:
        raise ConfigError("--objective", objective, "must be one of " + ", ".join(OBJECTIVES))
    if scenario.model.kind != "rigid":
        raise ConfigError("--model", scenario.model.kind,
                          "the bound is computed for the rigid model only: use --model rigid")
    spec = PLAN_OBJECTIVES[objective].spec
    if isinstance(refine, bool) or not isinstance(refine, int) or not 1 <= refine <= 1000:
        raise ConfigError("refine", refine, "must be an integer in [1, 1000]")
    if mass_max is not None and "payload" not in spec.finds:
        raise ConfigError("--mass-max", mass_max, "only applies to --objective "
                          + "|".join(n for n in OBJECTIVES
                                     if "payload" in PLAN_OBJECTIVES[n].spec.finds))
    cap, T, mass, q0, q1 = check_task_args(scenario, objective, duration, payload, mass_max)
    from flexarm.planning.motor import needs_search

    if needs_search(scenario.arm):
        raise ConfigError("limits.torque_speed/power, joints.viscous/coulomb", "set",
                          "the bound does not model motor limits or joint friction yet; "
                          "plan with them instead (flexarm plan)")
    if jerk is None and scenario.arm.limits.jerk is not None:
        jerk = tuple(scenario.arm.limits.jerk)       # the same limit as plan's, per joint
    settings = TranscriptionSettings(intervals=intervals, jerk=jerk, max_iter=max_iter,
                                     tol=tol, verbose=verbose)
    sol = solve_transcription(scenario.arm, scenario.task, q0, q1, objective,
                              duration=None if "duration" in spec.finds else T,
                              payload=None if "payload" in spec.finds else mass,
                              settings=settings, mass_max=cap)
    # the value: what the objective finds, else the epigraph variable s (min effort)
    value = {"payload": sol.mass, "duration": sol.T}[spec.finds[0]] if spec.finds \
        else sol.effort
    arm = scenario.arm.with_payload(sol.mass)
    traj = dense_trajectory(sol, refine)
    resp = get_model("rigid").prescribed(arm, traj)
    bm = response_batch_margins(scenario, resp, None, sol.T)
    margins = bm.record(0)
    worst = min((mg.value for mg in margins if math.isfinite(mg.value)), default=math.inf)
    if not spec.finds:
        # the torque "limit" of min-effort is the optimum s itself; re-check it against the
        # true limit (margin 1 - s) and report its excess over s separately
        peak = float(np.max(np.abs(resp.tau) / np.asarray(scenario.arm.limits.torque)))
        info = {"recheck_effort": peak, "effort_excess": peak / sol.effort - 1.0}
    else:
        info = {}
    # the static holding torque at both rest poses (not a margin of the motion itself)
    z = np.zeros((2, q0.size))
    hold = rigid.inverse_dynamics(arm, np.stack([q0, q1]), z, z)
    hold_margin = float(1.0 - np.max(np.abs(hold) / np.asarray(arm.limits.torque)))
    info["holding_margin"] = hold_margin
    worst = min(worst, hold_margin)
    max_violation = max(0.0, -worst)
    feasible = sol.success and max_violation <= VIOLATION_TOL
    # the mass sits at mass_max, not at a constraint of the arm: no optimum was found
    unbounded = bool("payload" in spec.finds and sol.success and sol.mass_static > cap
                     and sol.mass >= cap * (1.0 - UNBOUNDED_RTOL))
    info.update({"refine": refine, "tol": tol, "max_iter": max_iter})
    if "payload" in spec.finds:
        info["mass_max"] = cap
    return BoundResult(
        objective=objective, value=float(value) if sol.success else math.nan,
        unit=UNITS[objective], feasible=bool(feasible), duration=sol.T, payload=sol.mass,
        q_start=q0, q_goal=q1, intervals=settings.intervals, jerk=settings.jerk,
        solver_status=sol.status, iterations=sol.iterations, solve_s=sol.solve_s, margins=margins,
        max_violation=float(max_violation), recheck_samples=int(traj.t.size),
        nodes_t=np.linspace(0.0, sol.T, settings.intervals + 1), nodes_q=sol.q,
        nodes_dq=sol.dq, controls_a0=sol.a0, controls_a1=sol.a1, response=resp, scenario=scenario,
        wall_s=time.perf_counter() - t0, info=info, unbounded=unbounded)
