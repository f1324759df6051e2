"""Verification of the flexible bound by the simulator (issue 21, part 5).

The optimal joint motion is re-simulated twice (:func:`verify_solution`): at the NLP's own
steps (:func:`simulate_steps`: the discretization error against the simulator, which is
zero by construction up to the solver tolerances) and by the standard
:func:`flexarm.simulation.simulate` with the motion as a ``table`` profile
(:func:`motion_table`), its grid, step and every margin of ``plan``.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from flexarm.errors import SimulationError

from .flexible import FlexibleSolution, node_motion

__all__ = ["alpha_history", "motion_table", "resimulate", "simulate_steps", "verify_solution"]

MASS_RTOL = 1e-5
"""Relative tolerance of the root search for the re-simulated DLCC mass."""


def simulate_steps(model, arm, grid, T: float, q: np.ndarray, dq: np.ndarray, a: np.ndarray,
                   q1: np.ndarray) -> dict:
    """The simulator at the NLP's steps: one sample (and one integrator step) per step.

    The prescribed-motion loop of :meth:`FlexibleModel.prescribed` (its initial state and
    accelerations, its damping), called directly so that the flexible rates and
    accelerations are kept.

    Parameters
    ----------
    model : FlexibleModel
    arm : Arm
        With the payload.
    grid : StepGrid
    T : float
    q, dq, a : arrays, shape (N + 1, m)
        The joint nodes.
    q1 : array (m,)
        Goal pose (the hold).

    Returns
    -------
    dict
        ``t`` (S + 1,), ``qf, vf, af, aa`` (S + 1, n_f) (aa: the generalized-alpha
        variable), ``tau`` (S + 1, m), ``tip`` (S + 1, 2).

    Raises
    ------
    SimulationError
        The integrator failed.
    """
    from flexarm.dynamics import flexible as fx
    from flexarm.dynamics import integrate

    qs, vs, as_ = node_motion(q, dq, a, T, grid.substeps)
    nh = grid.hold_steps
    if nh:
        qs = np.vstack([qs, np.broadcast_to(q1, (nh, q1.size))])
        vs = np.vstack([vs, np.zeros((nh, q1.size))])
        as_ = np.vstack([as_, np.zeros((nh, q1.size))])
    t = grid.times(T)
    o = dataclasses.replace(model.options, time_step=float(np.max(np.diff(t))) * (1 + 1e-12))
    one = type(model)(options=o, integrator=model.integrator)
    ch = one.chain(arm)
    m, nf = ch.m, ch.nf
    qf0, _ = one._initial(arm, ch, qs[0])
    beta = one.stiffness_damping(arm, qs[0])
    K0 = one._damping(ch, beta)
    x0 = np.concatenate([qs[0], qf0])
    v0 = np.concatenate([vs[0], np.zeros(nf)])
    acc0 = fx._initial_accelerations(ch, x0, v0, as_[0], None, K0, o, t[1] - t[0], beta)
    out = fx._outputs(t.size, ch)
    integrate.run_loop(fx.INTEGRATORS[one.integrator], t, np.ascontiguousarray(qs),
                       np.ascontiguousarray(vs), np.ascontiguousarray(as_), qf0,
                       np.zeros(nf), acc0[m:], o.time_step, *ch.args(), o.damping_mass, beta,
                       K0, fx.RHO_INF, o.newton_tol, fx.MAX_NEWTON, *out, work=t.size * ch.n**2)
    Q, V, A, TAU, TIP, _, stats = out
    if int(stats[0]) != 0:
        raise SimulationError(f"{one.name} model: {fx._STATUS.get(int(stats[0]), 'failure')}",
                              float(stats[1]))
    am, af_, _, _ = integrate.alpha_parameters(fx.RHO_INF)
    return {"t": t, "qf": Q[:, m:].copy(), "vf": V[:, m:].copy(), "af": A[:, m:].copy(),
            "aa": alpha_history(A[:, m:], am, af_), "tau": TAU, "tip": TIP}


def alpha_history(af: np.ndarray, am: float, af_: float) -> np.ndarray:
    """The generalized-alpha variable a_n from the accelerations (a_0 = qdd_0), (S, n_f)."""
    aa = np.empty_like(af)
    aa[0] = af[0]
    for k in range(1, af.shape[0]):
        aa[k] = ((1 - af_) * af[k] + af_ * af[k - 1] - am * aa[k - 1]) / (1 - am)
    return aa




def motion_table(sol: FlexibleSolution) -> tuple[list[str], np.ndarray]:
    """The optimal joint motion at the nodes: columns t, q1..qm, dq1..dqm, ddq1..ddqm.

    The ``--motion`` file of ``flexarm simulate`` (quintic Hermite between the rows,
    exact for the transcription's cubics).
    """
    m = sol.q.shape[1]
    t = np.linspace(0.0, sol.T, sol.q.shape[0])
    cols = ["t"] + [f"{n}{j + 1}" for n in ("q", "dq", "ddq") for j in range(m)]
    return cols, np.column_stack([t, sol.q, sol.dq, sol.a])


def resimulate(scenario, sol: FlexibleSolution, mass: float | None = None):
    """The standard simulation of the optimal motion at a tip mass (default the NLP's).

    Returns
    -------
    SimulationResult
        ``simulate(scenario, "table", ...)`` with T = ``sol.T`` and the payload set.
    """
    from flexarm.simulation import simulate

    cols, data = motion_table(sol)
    m = sol.q.shape[1]
    sc = dataclasses.replace(
        scenario, arm=scenario.arm.with_payload(float(sol.mass if mass is None else mass)),
        task=dataclasses.replace(scenario.task, duration=float(sol.T)))
    return simulate(sc, "table", None, t=data[:, 0], q=data[:, 1:1 + m],
                    dq=data[:, 1 + m:1 + 2 * m], ddq=data[:, 1 + 2 * m:], source="bound motion")


MASS_MARGINS = ("torque", "endpoint")
"""The margins that depend on the tip mass (the holding torques are in "torque")."""


def _worst(res, names=None) -> float:
    """Smallest finite margin of a simulation (of ``names`` only, if given)."""
    return min((mg.value for mg in res.margins if math.isfinite(mg.value)
                and (names is None or mg.name in names)), default=math.inf)


def _mass_margin(scenario, sol, mass: float) -> float:
    try:
        return _worst(resimulate(scenario, sol, mass), MASS_MARGINS)
    except SimulationError:
        return -math.inf


def resimulated_mass(scenario, sol: FlexibleSolution, g0: float) -> float:
    """Largest tip mass the fixed joint motion carries in the standard simulation.

    The worst margin g(m) of :func:`resimulate` decreases with the mass near the optimum;
    its root is bracketed from ``sol.mass`` in steps of 0.5 % and found by Brent's method
    to :data:`MASS_RTOL`. ``g0`` is g(sol.mass). nan if no bracket within 20 %.
    """
    from scipy.optimize import brentq

    m0 = float(sol.mass)
    if g0 == 0.0:
        return m0
    step = 0.005 * max(m0, 1e-3)
    sign = 1.0 if g0 > 0 else -1.0
    lo, glo = m0, g0
    for k in range(1, 41):
        hi = max(m0 + sign * k * step, 0.0)
        ghi = _mass_margin(scenario, sol, hi)
        if (ghi > 0) != (glo > 0):
            break
        lo, glo = hi, ghi
        if hi == 0.0:
            return math.nan
    else:
        return math.nan
    a, b = sorted((lo, hi))
    return float(brentq(lambda x: _mass_margin(scenario, sol, x), a, b,
                        xtol=MASS_RTOL * max(m0, 1e-3), rtol=1e-12))


def verify_solution(scenario, model, objective: str, sol: FlexibleSolution, q0, q1,
                    beta: float) -> dict:
    """Both re-simulations of the module docstring.

    Returns
    -------
    dict
        ``same_steps``: max |tau_sim - tau_nlp| / tau_max, max |tip_sim - tip_nlp| /
        epsilon, max |q_f,sim - q_f,nlp| / max |q_f|; ``standard``: the
        :class:`~flexarm.simulation.SimulationResult` (``result``), its worst margin, and
        ``value`` (dlcc: the largest mass of the motion, min-time: T) with
        ``value_gap`` = value / NLP value - 1; ``simulate_s``.
    """
    started = time.perf_counter()
    arm = scenario.arm.with_payload(sol.mass)
    tmax = np.asarray(arm.limits.torque, float)
    out: dict = {"beta": beta}
    try:
        sim = simulate_steps(model, arm, sol.grid, sol.T, sol.q, sol.dq, sol.a, q1)
        scale = max(float(np.max(np.abs(sol.qf))), 1e-12)
        out["same_steps"] = {
            "torque": float(np.max(np.abs(sim["tau"] - sol.tau) / tmax)),
            "tip": float(np.max(np.linalg.norm(sim["tip"] - sol.tip, axis=1))
                         / scenario.task.tolerance),
            "qf": float(np.max(np.abs(sim["qf"] - sol.qf)) / scale),
            "steps": int(sol.grid.steps)}
    except SimulationError as exc:
        out["same_steps"] = {"error": str(exc)}
    try:
        res = resimulate(scenario, sol)
    except SimulationError as exc:
        out["standard"] = {"error": str(exc), "result": None, "worst_margin": -math.inf,
                           "value": math.nan, "value_gap": math.nan}
        out["simulate_s"] = time.perf_counter() - started
        return out
    g0 = _worst(res)
    if objective == "dlcc":
        value = resimulated_mass(scenario, sol, _worst(res, MASS_MARGINS))
        nlp = sol.mass
    else:
        value = sol.T if g0 >= 0 else math.nan
        nlp = sol.T
    out["standard"] = {"result": res, "worst_margin": float(g0), "value": value,
                       "value_gap": value / nlp - 1.0 if nlp > 0 else math.nan,
                       "samples": int(res.response.t.size)}
    out["simulate_s"] = time.perf_counter() - started
    return out
