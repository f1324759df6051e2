"""plan() and evaluate_candidate(): the planning layer's entry points."""

from __future__ import annotations

import logging
import math
import time
from typing import Any

import numpy as np

from flexarm import shaping
from flexarm.arm import Scenario
from flexarm.errors import ConfigError
from flexarm.executors import workers_label
from flexarm.models import get_model
from flexarm.profiles import get_profile

from .flexible_search import ROUTE_SETTINGS, ROUTE_STARTS, gradient_route, order_starts
from .problems import (
    OBJECTIVES,
    Candidate,
    PlanningProblem,
    TipInertia,
    make_problem,
    objective_spec,
)
from .result import PlanResult
from .settings import ProblemSettings, RunSettings, SearchSettings, split_legacy
from .starts import free_form_starts, resolve_starts

__all__ = ["DEFAULT_BUDGETS", "default_budget", "evaluate_candidate", "make", "plan",
           "planned_evaluations", "run_fingerprint"]

log = logging.getLogger(__name__)

DEFAULT_BUDGETS: dict[tuple[str, str], int] = {
    (name, kind): n for name, cls in OBJECTIVES.items() for kind, n in cls.spec.budgets}
"""Default optimizer budgets (design vectors evaluated) per objective and model class,
read from each objective's :class:`~.base.ObjectiveSpec`.

The rigid values were chosen so that DE reaches the grid-verified optimum of the
paper-table3 problems from every seed tried (docs/paper_reproduction.md, docs/optimizers.md).
The flexible ones are bounded by the simulation cost: each DLCC / min-time design vector
costs a bracketed search of ~5-15 simulations (~0.3 s), so 600 is 10 generations of DE's
population of 60, about 3 minutes per plan on one core. Convergence at 600 has not been
measured; at 140-400 evaluations DE and HS ended 1-7 % from the best known flexible optima
of paper-table3.
"""


def default_budget(objective: str, kind: str) -> int:
    """Default budget for an objective ("dlcc", ...) and a model kind ("rigid", ...)."""
    return OBJECTIVES[objective].spec.budget(kind)


def make(scenario: Scenario, objective: str, profile: str = "trapezoid", *,
         duration: float | None = None, payload: float | None = None,
         tip_inertia: TipInertia | None = None, effort: str = "peak",
         min_samples: int = 2001, problem_options: dict | None = None,
         mass_max: float | None = None, robust=None,
         **profile_options: Any) -> PlanningProblem:
    """Build the optimizer Problem of an objective (see :mod:`.problems`).

    Parameters
    ----------
    scenario : Scenario
    objective : str
        A name of :data:`~.problems.OBJECTIVES`.
    profile : str
        Profile family ("trapezoid", "spline", "bspline", ...).
    duration : float, optional
        T for the objectives that fix it (``spec.fixes``: dlcc, min-effort,
        min-residual; default ``scenario.task.duration``).
    payload : float, optional
        Tip mass for the objectives that fix it (min-time, min-effort, min-residual,
        min-settled-time; default the arm's).
    tip_inertia : TipInertia, optional
    effort : {"peak", "integral"}
        Effort measure of "min-effort".
    min_samples : int
        Minimum size of the constraint grid.
    problem_options : dict, optional
        Extra options of the problem class (``mass_max``, ``mass_tol`` for
        dlcc; ``time_tol``, ``time_max`` for min-time; ``per_piece`` for all).
    mass_max : float, optional
        Upper end of the DLCC search for m*, kg (default 1000); a result that
        reaches it has status "unbounded".
    robust : flexarm.planning.robust.ModelSet, optional
        Model errors: the problem on every model of the set (:mod:`.robust`).
    **profile_options
        Passed to :func:`flexarm.profiles.get_profile` (e.g. parameterization="via",
        control_points=12, smooth_ends=True).
    """
    if robust is not None:
        from . import robust as rb

        return rb.build(make, scenario, objective, profile, robust, payload=payload,
                        tip_inertia=tip_inertia, make_options={
                            "duration": duration, "effort": effort, "min_samples": min_samples,
                            "problem_options": problem_options, "mass_max": mass_max},
                        **profile_options)
    if objective not in OBJECTIVES:
        raise ConfigError("--objective", objective, "must be one of " + ", ".join(OBJECTIVES))
    spec = OBJECTIVES[objective].spec
    prof = get_profile(profile, scenario.arm.n_links, **profile_options)
    prof = shaping.bind(prof, scenario, scenario.task.duration if duration is None else duration,
                        objective=objective, fixes_duration="duration" in spec.fixes)
    kw: dict[str, Any] = {"tip_inertia": tip_inertia, "min_samples": min_samples,
                          **(problem_options or {})}
    if mass_max is not None:
        if "mass_max" not in spec.option_names:
            raise ConfigError("--mass-max", mass_max, "applies to the dlcc objective only")
        kw["mass_max"] = mass_max
    for name, value in (("duration", duration), ("payload", payload)):
        if name in spec.fixes:
            kw[name] = value
        elif value is not None:
            log.warning("%s=%g is ignored by the %s objective (it finds or ignores it)",
                        name, value, objective)
    if "effort" in spec.option_names:
        kw["effort"] = effort
    return make_problem(scenario, objective, prof, **kw)


def plan(scenario: Scenario, objective: str, profile: str = "trapezoid", *args: Any,
         problem: ProblemSettings | None = None, search: SearchSettings | None = None,
         run: RunSettings | None = None, profile_options: dict | None = None,
         **kwargs: Any) -> PlanResult:
    """Plan an optimal point-to-point motion.

    Parameters
    ----------
    scenario : Scenario
        Arm, task and model options (``scenario.model.kind`` selects the model).
    objective : str
        A name of :data:`~.problems.OBJECTIVES`: "dlcc" (maximum tip mass at fixed T,
        eq. 3.2), "min-time" (minimum T at a fixed tip mass, eq. 3.6), "min-effort"
        (minimum peak or integral normalized torque at fixed T and mass),
        "min-residual" (minimum residual vibration over the hold at fixed T and
        mass) or "min-settled-time" (minimum T + settling time at a fixed mass), or
        one registered with :func:`~.problems.register_objective`.
    profile : str
        A name of :data:`flexarm.profiles.PROFILES` with design variables
        ("trapezoid", "spline", "bspline", ...).
    problem : ProblemSettings, optional
        What the problem fixes (T, tip mass, tip inertia), the model errors it must hold
        for (``robust``, :mod:`.robust`: every constraint on every model of the set, the
        value the worst model's; ``info["robust"]`` gives each constraint's worst margin
        and its model), the objective's options
        (``effort``, ``mass_max``: the upper end of the DLCC search, a result that
        reaches it has ``status == "unbounded"``; ``per_piece``, ...) and the
        constraint grid's ``min_samples``.
    search : SearchSettings, optional
        Optimizer, seed, budget (default :func:`default_budget`, or the pipeline's
        screening budget), optimizer settings, warm start ``x0`` (in the pipeline:
        the screening's first population and a start of the local searches),
        free-form ``starts`` (:mod:`.starts`: "auto" gives a free-form family
        without ``x0`` its :data:`~.starts.DEFAULT_STARTS`; with starts and SLSQP,
        ``exact_starts`` defaults to their number plus one), ``fidelity`` and the
        pipeline's ``multifidelity`` settings. ``fidelity`` "multi": the
        multi-fidelity pipeline (:class:`~.pipeline.MultiFidelityPipeline`, its
        stages :data:`~.pipeline.STAGES`; the optimum verified on the full model);
        "full": the optimizer on the full model; "auto" (default): "multi" for an
        objective with the pipeline's hooks (:attr:`~.base.ObjectiveSpec.multifidelity`:
        DLCC, minimum time) on a flexible model, else "full".
    run : RunSettings, optional
        Executor (``workers``), checkpoint directory and ``resume``, progress
        ``callback``, and ``after_optimize`` (called once the optimizer has returned,
        before the optimum is re-simulated: the CLI defers Ctrl-C from then on).
    profile_options : dict, optional
        Options of the profile family (e.g. ``control_points``).
    *args, **kwargs
        The older call, still accepted: ``plan(scenario, objective, profile,
        optimizer, seed, budget, payload, workers, checkpoint_dir, resume, callback,
        duration=..., tip_inertia=..., effort=..., optimizer_settings=...,
        problem_options=..., min_samples=..., after_optimize=..., mass_max=...,
        x0=..., fidelity=..., multifidelity=..., starts=..., **profile_options)``
        (:func:`~.settings.split_legacy`); a keyword that is none of these is a
        profile option.

    Notes
    -----
    With a checkpoint directory the checkpoint records :func:`run_fingerprint`;
    ``resume=True`` refuses a checkpoint of a different problem
    (:class:`flexarm.optim.CheckpointError`); a different ``budget`` is allowed.

    Returns
    -------
    PlanResult
        The optimum re-simulated on the dense constraint grid with every margin.
    """
    ps, ss, rs, legacy_profile = split_legacy(args, kwargs, problem, search, run)
    profile_options = {**(profile_options or {}), **legacy_profile}
    mk = ps.make_kwargs()
    duration, payload, tip_inertia = mk["duration"], mk["payload"], mk["tip_inertia"]
    effort, mass_max, min_samples = mk["effort"], mk["mass_max"], mk["min_samples"]
    problem_options = mk["problem_options"] or None
    robust = mk["robust"]
    optimizer, seed, budget, x0 = ss.optimizer, ss.seed, ss.budget, ss.x0
    optimizer_settings, starts = ss.optimizer_settings, ss.starts
    fidelity, multifidelity = ss.fidelity, ss.multifidelity
    workers, checkpoint_dir, resume = rs.workers, rs.checkpoint_dir, rs.resume
    callback, after_optimize = rs.callback, rs.after_optimize
    from flexarm.optim import get_optimizer, minimize

    t0 = time.perf_counter()
    profile_options = shaping.resolve_options(scenario, profile_options)
    problem = make(scenario, objective, profile, duration=duration, payload=payload,
                   tip_inertia=tip_inertia, effort=effort, problem_options=problem_options,
                   min_samples=min_samples, mass_max=mass_max, robust=robust,
                   **profile_options)
    if fidelity not in ("auto", "multi", "full"):
        raise ConfigError("fidelity", fidelity, "must be one of auto, multi, full")
    route = gradient_route(problem, optimizer, fidelity, optimizer_settings)
    if route:           # flexible bspline dlcc: SLSQP on exact gradients
        optimizer, fidelity = "slsqp", "full"
        optimizer_settings = {**ROUTE_SETTINGS, **(optimizer_settings or {})}
        if starts == "auto" and x0 is None:
            starts = ROUTE_STARTS
    multi = _use_multifidelity(fidelity, objective, scenario, multifidelity)
    if robust is not None and (multi is not None or resume):
        raise ConfigError("--robust", list(robust.keys), "is not supported yet with "
                          + ("--resume" if resume else "the multi-fidelity pipeline (give "
                                                       "--fidelity full)"))
    if budget is None:
        budget = (multi.screen_budget if multi is not None
                  else default_budget(objective, scenario.model.kind))
    # the profile validates the warm start and the problem repairs it into its box
    x0v = None if x0 is None else problem.repair(problem.profile.validate(x0))
    kinds = resolve_starts("none" if (starts == "auto" and x0 is not None) else starts,
                           problem.profile, scenario.model.kind)
    start_record: list[dict] = []
    optimizer_settings = dict(optimizer_settings or {})
    if kinds:
        X0, start_record = free_form_starts(problem, kinds, plan, seed=int(seed))
        if X0.shape[0]:
            X0 = problem.repair(X0)
            if route:                       # the best start first: SLSQP makes one
                X0 = order_starts(problem, X0)
            x0v = X0 if x0v is None else np.vstack([x0v, X0])
            if optimizer == "slsqp":
                # the warm starts and one random start (unless set): random starts in
                # the wide free-form box cost more than they find (docs/bspline.md)
                optimizer_settings.setdefault("exact_starts", int(x0v.shape[0]) + 1)
    opt = get_optimizer(optimizer, **optimizer_settings)
    fingerprint = run_fingerprint(scenario, objective, profile, profile_options,
                                  duration=duration, payload=payload, tip_inertia=tip_inertia,
                                  effort=effort,
                                  problem_options={**(problem_options or {}),
                                                   **({} if mass_max is None
                                                      else {"mass_max": mass_max})},
                                  min_samples=min_samples, grid_samples=int(problem.zeta.size),
                                  per_piece=int(problem.per_piece))
    if multi is not None:
        from .pipeline import MultiFidelityPipeline

        def build(sc, options=None, min_samples=2001):
            """The same objective, profile and inputs on another scenario."""
            return make(sc, objective, profile, duration=duration, payload=payload,
                        tip_inertia=tip_inertia,
                        problem_options={**(problem_options or {}), **(options or {})},
                        min_samples=min_samples, mass_max=mass_max, **profile_options)

        pipeline = MultiFidelityPipeline(
            problem, build, multi, opt, int(budget), int(seed),
            {"workers": workers, "checkpoint_dir": checkpoint_dir, "resume": resume,
             "callback": callback, "fingerprint": fingerprint},
            after_optimize=after_optimize, x0=x0v)
        res, x, extra = pipeline.run()
    else:
        res = minimize(problem, opt, budget=int(budget), seed=int(seed), workers=workers,
                       checkpoint_dir=checkpoint_dir, resume=resume, callback=callback,
                       fingerprint=fingerprint, x0=x0v)
        if after_optimize is not None:
            after_optimize()
        x = np.asarray(res.x, float)
        extra = {}
    if start_record:
        extra["starts"] = start_record
    if not np.all(np.isfinite(x)):
        if res.status.name == "INTERRUPTED":  # Ctrl-C before any evaluation: nothing to plan
            raise KeyboardInterrupt
        raise ConfigError("budget", budget, "too small: no design vector was evaluated")
    cand = problem.candidate(x)
    hist = problem.value_of(res.history_best)
    wall = time.perf_counter() - t0
    n_model = (problem.n_sim + (res.nfev if problem.rigid else 0)
               + extra.get("screen_n_sim", 0) + extra.get("survey_n_sim", 0))
    settings = {
        "optimizer": res.optimizer, "optimizer_settings": res.settings, "seed": seed,
        "budget": int(budget),
        "workers": workers_label(workers),
        "problem_options": dict(problem_options or {}), "grid_samples": int(problem.zeta.size),
        "model_options": _model_dict(scenario), "tip_inertia": {
            "constant": problem.tip_inertia.constant, "radius": problem.tip_inertia.radius},
    }
    for opt in problem.spec.options:      # the objective's extra options as used
        settings[opt.name] = getattr(problem, opt.name)
    settings["per_piece"] = int(problem.per_piece)
    settings["fidelity"] = "multi" if multi is not None else "full"
    if route:
        settings["search"] = "gradient"
        extra["search"] = ("gradient: SLSQP on the flexible epigraph NLP, forward "
                           "sensitivities (flexarm.planning.flexible_search)")
    if multi is not None:
        settings["multifidelity"] = multi.to_dict()
    value = cand.value if cand.feasible else math.nan
    if not cand.feasible:
        status = "infeasible"
    elif cand.info.get("unbounded"):
        status = "unbounded"
    else:
        status = "optimal"
    return PlanResult(
        objective=objective, value=float(value), unit=problem.unit, x=cand.x,
        param_names=list(problem.profile.param_names), profile=profile,
        profile_options=dict(profile_options), feasible=cand.feasible,
        margins=cand.margins, duration=cand.duration, payload=cand.payload,
        trajectory=cand.trajectory, response=cand.response, scenario=scenario,
        nfev=int(res.nfev) + int(extra.get("polish_nfev", 0)) + int(extra.get("local_nfev", 0)),
        n_model_evals=int(n_model),
        history_nfev=res.history_nfev,
        history_best=hist, wall_s=float(wall), optimizer=res.optimizer, settings=settings,
        info={**cand.info, "optimizer_value": float(problem.value_of(res.fun)),
              "optimizer_status": res.status.name, **extra,
              **shaping.shaper_record(problem.profile, scenario, cand.trajectory)},
        message=res.message,
        status=status,
    )


def planned_evaluations(scenario: Scenario, objective: str, budget: int | None = None,
                        fidelity: str = "auto", profile: str = "trapezoid") -> int:
    """Design vectors :func:`plan` evaluates (for a progress bar's total)."""
    multi = _use_multifidelity(fidelity, objective, scenario)
    if multi is None:
        return int(budget or default_budget(objective, scenario.model.kind))
    return multi.planned(int(budget or multi.screen_budget), objective, profile)


def _use_multifidelity(fidelity: str, objective: str, scenario: Scenario, settings=None):
    """The :class:`~.multifidelity.MultiFidelity` settings if the pipeline applies, else None."""
    from .multifidelity import MultiFidelity

    if settings is not None and not isinstance(settings, MultiFidelity):
        raise ConfigError("multifidelity", type(settings).__name__, "must be a MultiFidelity")

    if fidelity == "full":
        return None
    if not get_model(scenario.model).deforms:      # nothing cheaper to screen on
        if fidelity == "multi":
            raise ConfigError("fidelity", fidelity, "multi applies to the flexible models only")
        return None
    if not objective_spec(objective).multifidelity:
        if fidelity == "multi":
            names = [n for n, c in OBJECTIVES.items() if c.spec.multifidelity]
            raise ConfigError("fidelity", fidelity, f"multi applies to {' and '.join(names)} "
                              "only")
        return None
    return MultiFidelity() if settings is None else settings


def run_fingerprint(scenario: Scenario, objective: str, profile: str,
                    profile_options: dict | None = None, *, duration: float | None = None,
                    payload: float | None = None, tip_inertia: TipInertia | None = None,
                    effort: str = "peak", problem_options: dict | None = None,
                    min_samples: int = 2001, grid_samples: int | None = None,
                    per_piece: int | None = None) -> dict:
    """Everything that defines a planning problem, as plain JSON values (for checkpoints).

    The optimizer, its settings and the seed are added by
    :func:`flexarm.optim.minimize`; the budget is deliberately not part of it.
    Keys come in the order in which a difference is reported.
    """
    from dataclasses import asdict

    from flexarm.config import scenario_to_dict
    from flexarm.io import to_jsonable

    return to_jsonable({
        "objective": objective,
        "profile": profile,
        "profile_options": dict(profile_options or {}),
        "model": scenario.model.kind,
        "duration": scenario.task.duration if duration is None else duration,
        "payload": scenario.arm.payload.mass if payload is None else payload,
        "tip_inertia": None if tip_inertia is None else asdict(tip_inertia),
        "effort": effort if "effort" in _option_names(objective) else None,
        "problem_options": dict(problem_options or {}),
        "min_samples": min_samples,
        "grid_samples": grid_samples,
        "per_piece": per_piece,
        "scenario": scenario_to_dict(scenario),
    })


def _option_names(objective: str) -> tuple[str, ...]:
    """The extra options of a registered objective (none for an unknown name)."""
    cls = OBJECTIVES.get(objective)
    return () if cls is None else cls.spec.option_names


def _model_dict(scenario: Scenario) -> dict:
    from dataclasses import asdict
    return asdict(scenario.model)


def evaluate_candidate(scenario: Scenario, objective: str, profile: str, x, *,
                       duration: float | None = None, payload: float | None = None,
                       tip_inertia: TipInertia | None = None, effort: str = "peak",
                       **profile_options: Any) -> Candidate:
    """Re-check one design vector with every margin.

    The value is the objective's (:meth:`~.base.PlanningProblem.solve`): for "dlcc"
    the candidate's m* (closed form on the rigid model, root-find on flexible ones)
    with the margins at m*; for "min-time" its T* with the margins at T*; for
    "min-effort" the effort and for "min-residual" the residual amplitude at
    (T, payload); for "min-settled-time" the best T + settling time.

    Returns
    -------
    Candidate
    """
    problem = make(scenario, objective, profile, duration=duration, payload=payload,
                   tip_inertia=tip_inertia, effort=effort, **profile_options)
    x = np.asarray(x, dtype=float)
    problem.profile.validate(x)
    return problem.candidate(x)
