"""flexible_bound(): the optimal-control bound of the flexible arm, verified by the simulator.

Steps (issue 21): a warm start from the rigid bound of the same problem (its joint motion,
with the flexible states simulated along it); the transcription of
:mod:`flexarm.bound.flexible` solved by IPOPT (with ``model.damping_ratio`` the damping
coefficient depends on the tip mass: the solve is repeated, warm, until the coefficient of
the optimum's mass agrees with the one solved with, to 1e-3); then two re-simulations of
the optimal joint motion:

* **same steps**: :meth:`FlexibleModel.prescribed` with a sample at every step of the NLP
  (one integrator step per sample): the NLP's discrete dynamics are the simulator's, so
  this measures what is left, the Newton and IPOPT tolerances;
* **standard**: :func:`flexarm.simulation.simulate` with the ``table`` profile of the
  motion (:mod:`flexarm.profiles.table`), the standard grid and step, every margin of
  ``plan`` (exact kinematic margins on the pieces, torques incl. the holding torques, the
  end point over the hold). Its value: for DLCC the largest tip mass this joint motion
  carries in the standard simulation (a root search on the mass, the motion fixed), for
  min time T with the motion's margins.
"""

from __future__ import annotations

import time

import numpy as np

from flexarm.arm import Scenario
from flexarm.errors import ConfigError, SimulationError
from flexarm.models import get_model

from .api import check_task_args
from .flexible import (
    FLEX_OBJECTIVES,
    FlexibleSettings,
    FlexibleSolution,
    WarmStart,
    solve_flexible,
    step_grid,
)
from .flexible_result import FlexibleBoundResult
from .flexible_verify import simulate_steps, verify_solution
from .transcription import TranscriptionSettings, _rest_to_rest_time, solve_transcription

__all__ = ["BETA_RTOL", "flexible_bound"]

BETA_RTOL = 1e-3
"""Relative change of the damping coefficient beta(mass) below which the solve with
``model.damping_ratio`` is not repeated."""

_MAX_BETA_ROUNDS = 4


def _flexible_warm(model, scenario, grid, T, mass, q, dq, a, q1) -> WarmStart:
    """Joint nodes plus the flexible states simulated along them (zeros if it fails)."""

    arm = scenario.arm.with_payload(mass)
    qf_goal = model.static_state(arm, q1)[0]
    try:
        sim = simulate_steps(model, arm, grid, T, q, dq, a, q1)
    except SimulationError:
        return WarmStart(T=T, mass=mass, q=q, dq=dq, a=a, qf_goal=qf_goal)
    return WarmStart(T=T, mass=mass, q=q, dq=dq, a=a, qf=sim["qf"], vf=sim["vf"],
                     af=sim["af"], aa=sim["aa"], qf_goal=qf_goal)


def _rigid_warm(scenario, objective, q0, q1, N, duration, payload, jerk, mass_max):
    """Joint nodes (N + 1, m) of the rigid bound with a continuous acceleration."""
    arm, lim = scenario.arm, scenario.arm.limits
    ka = np.asarray(lim.acceleration, float)
    kv = np.asarray(lim.velocity, float)
    T_kin = _rest_to_rest_time(q1 - q0, kv, ka)
    T_lo = float(duration) if objective == "dlcc" else T_kin
    # a jerk bound that only makes the acceleration continuous and zero at the ends
    J = jerk if jerk is not None else 2.02 * float(ka.max()) * N / T_lo
    sol = solve_transcription(arm, scenario.task, q0, q1, objective,
                              duration=duration if objective == "dlcc" else None,
                              payload=payload if objective == "min-time" else None,
                              settings=TranscriptionSettings(intervals=N, jerk=J, tol=1e-7),
                              mass_max=mass_max)
    a = np.vstack([sol.a0[:1], sol.a1])
    a[0] = 0.0
    a[-1] = 0.0
    return sol, a


def flexible_bound(scenario: Scenario, objective: str, *, duration: float | None = None,
                   payload: float | None = None, settings: FlexibleSettings | None = None,
                   mass_max: float | None = None, verify: bool = True) -> FlexibleBoundResult:
    """Best flexible rest-to-rest motion under the planning constraints (see the module).

    Parameters
    ----------
    scenario : Scenario
        ``model.kind`` "small" or "large".
    objective : {"dlcc", "min-time"}
    duration : float, optional
        T for dlcc (default ``task.duration``).
    payload : float, optional
        Tip mass for min-time (default the arm's).
    settings : FlexibleSettings, optional
    mass_max : float, optional
        dlcc: upper bound of the mass, kg (default 1000).
    verify : bool
        Re-simulate the optimum (both re-simulations of the module docstring).

    Returns
    -------
    FlexibleBoundResult
    """
    t_start = time.perf_counter()
    settings = FlexibleSettings() if settings is None else settings
    if objective not in FLEX_OBJECTIVES:
        raise ConfigError("--objective", objective, "the flexible bound (--model "
                          f"{scenario.model.kind}) has " + ", ".join(FLEX_OBJECTIVES))
    if scenario.model.kind not in ("small", "large"):
        raise ConfigError("--model", scenario.model.kind, "flexible_bound needs small or large")
    if scenario.task.compensate != "none":
        raise ConfigError("task.compensate", scenario.task.compensate,
                          "is not supported by the flexible bound (its poses would depend "
                          "on the tip mass); use task.compensate = \"none\"")
    cap, T, mass, q0, q1 = check_task_args(scenario, objective, duration, payload, mass_max)
    model = get_model(scenario.model)
    N = settings.intervals
    rig, a = _rigid_warm(scenario, objective, q0, q1, N, T, mass, settings.jerk, cap)
    T_w = rig.T
    m_w = rig.mass if objective == "dlcc" else mass
    grid = step_grid(T_w if objective == "min-time" else T, scenario.task,
                     scenario.model.time_step, settings)
    warm = _flexible_warm(model, scenario, grid, T_w, m_w, rig.q, rig.dq, a, q1)
    rounds = []
    beta = model.stiffness_damping(scenario.arm.with_payload(m_w), q0)
    sol: FlexibleSolution | None = None
    for _ in range(_MAX_BETA_ROUNDS):
        ch = model.chain(scenario.arm.with_payload(warm.mass))
        K0 = model._damping(ch, beta)
        sol = solve_flexible(scenario, model, ch, objective, q0, q1,
                             duration=T if objective == "dlcc" else None,
                             payload=mass if objective == "min-time" else None,
                             settings=settings, warm=warm, beta=beta, K0=K0,
                             mass_max=cap)
        rounds.append({"beta": beta, "value": sol.mass if objective == "dlcc" else sol.T,
                       "status": sol.status, "iterations": sol.iterations,
                       "solve_s": sol.solve_s})
        if scenario.model.damping_ratio <= 0 or not sol.success:
            break
        beta_new = model.stiffness_damping(scenario.arm.with_payload(sol.mass), q0)
        if abs(beta_new - beta) <= BETA_RTOL * abs(beta):
            break
        beta = beta_new
        warm = sol.warm()
    assert sol is not None
    check = verify_solution(scenario, model, objective, sol, q0, q1, beta) if verify \
        and sol.success else None
    return FlexibleBoundResult.build(
        scenario=scenario, objective=objective, solution=sol, settings=settings, q0=q0, q1=q1,
        beta=beta, rounds=rounds, rigid={"value": rig.mass if objective == "dlcc" else rig.T,
                                         "status": rig.status, "solve_s": rig.solve_s},
        verification=check, mass_max=float(cap), wall_s=time.perf_counter() - t_start)
