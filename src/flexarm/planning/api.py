"""plan() and evaluate_candidate(): the planning layer's entry points."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from flexarm import shaping
from flexarm.arm import Scenario
from flexarm.errors import ConfigError
from flexarm.executors import Executor, workers_label
from flexarm.profiles import get_profile

from .problems import OBJECTIVES, Candidate, PlanningProblem, TipInertia, make_problem
from .result import PlanResult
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
    objective : {"dlcc", "min-time", "min-effort"}
    profile : str
        Profile family ("trapezoid", "spline").
    duration : float, optional
        T for "dlcc" and "min-effort" (default ``scenario.task.duration``).
    payload : float, optional
        Tip mass for "min-time" and "min-effort" (default the arm's).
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


def plan(scenario: Scenario, objective: str, profile: str = "trapezoid", optimizer: str = "de",
         seed: int = 0, budget: int | None = None, payload: float | None = None,
         workers: int | str | Executor = 1, checkpoint_dir=None, resume: bool = False,
         callback: Callable[[int, float], Any] | None = None, *,
         duration: float | None = None, tip_inertia: TipInertia | None = None,
         effort: str = "peak", optimizer_settings: dict | None = None,
         problem_options: dict | None = None, min_samples: int = 2001,
         after_optimize: Callable[[], Any] | None = None,
         mass_max: float | None = None, x0: np.ndarray | None = None,
         fidelity: str = "auto", multifidelity=None, starts: str | Sequence[str] = "auto",
         robust=None, **profile_options: Any) -> PlanResult:
    """Plan an optimal point-to-point motion.

    Parameters
    ----------
    scenario : Scenario
        Arm, task and model options (``scenario.model.kind`` selects the model).
    objective : {"dlcc", "min-time", "min-effort"}
        Maximum tip mass at fixed T (eq. 3.2), minimum T at fixed tip mass
        (eq. 3.6), or minimum peak normalized torque at fixed T and mass.
    profile : {"trapezoid", "spline", "bspline"}
    optimizer : str
        Registry name of :func:`flexarm.optim.get_optimizer`.
    seed : int
        Seed of the optimizer's Generator.
    budget : int, optional
        Design vectors to evaluate (default :func:`default_budget`).
    payload : float, optional
        Fixed tip mass, kg, for min-time / min-effort.
    workers : int, str or Executor
        Processes evaluating each batch, or an executor spec
        (:func:`flexarm.executors.get_executor`).
    checkpoint_dir, resume, callback
        Passed to :func:`flexarm.optim.minimize`.
    duration : float, optional
        T for dlcc / min-effort (default the task's).
    tip_inertia : TipInertia, optional
    effort : {"peak", "integral"}
    optimizer_settings : dict, optional
        Overrides of the optimizer's settings.
    problem_options : dict, optional
        See :func:`make`.
    min_samples : int
        Minimum size of the constraint grid (:func:`~.constraints.constraint_grid`).
    after_optimize : callable, optional
        Called with no argument when the optimizer has returned, before the
        optimum is re-simulated (the CLI defers Ctrl-C from then on so that
        the best point is written completely).
    mass_max : float, optional
        DLCC only: upper end of the search for m*, kg (default 1000). If the
        optimum reaches it the result has ``status == "unbounded"`` and its
        value is the cap (a lower bound of m*).
    x0 : array, shape (k, n_params) or (n_params,), optional
        Warm start: design vectors the optimizer evaluates first
        (:func:`flexarm.optim.minimize`), e.g. ``BSpline.fit`` of a known optimum.
        In the multi-fidelity pipeline they seed the screening's first population
        and the best of them is always a start of the local searches.
    fidelity : {"auto", "multi", "full"}
        "multi": the multi-fidelity pipeline of :mod:`.multifidelity` (a rigid
        global search, the optimizer on a coarse model with ``budget``
        evaluations, Nelder-Mead local searches from the rigid optima on the
        coarse model, a polish on the full model, the optimum verified on the
        full model); "full": the optimizer on the full model. "auto" (default):
        "multi" for DLCC and minimum time on a flexible model, else "full".
    multifidelity : MultiFidelity, optional
        Settings of the pipeline (:class:`~.multifidelity.MultiFidelity`;
        default its defaults).
    starts : "auto", "none" or sequence of str
        Warm starts of a free-form family (:mod:`.starts`), evaluated first after
        ``x0``: "auto" (default) gives a free-form family (bspline) without ``x0``
        its :data:`~.starts.DEFAULT_STARTS`, with any optimizer (the quintic, the fit
        of the rigid bound's motion, K-continuation by knot insertion; on a flexible
        model the rigid optimum at the same K instead of the continuation), and
        nothing otherwise. With
        starts and SLSQP, ``exact_starts`` defaults to their number plus one.
    robust : flexarm.planning.robust.ModelSet, optional
        Plan on every model of a set of relative model errors (:mod:`.robust`): every
        constraint on every model, the value the worst model's; ``info["robust"]``
        gives each constraint's worst margin and its model.
    **profile_options
        Options of the profile family.

    Notes
    -----
    With ``checkpoint_dir`` the checkpoint records :func:`run_fingerprint`;
    ``resume=True`` refuses a checkpoint of a different problem
    (:class:`flexarm.optim.CheckpointError`); a different ``budget`` is allowed.

    Returns
    -------
    PlanResult
        The optimum re-simulated on the dense constraint grid with every margin.
    """
    from flexarm.optim import get_optimizer, minimize

    t0 = time.perf_counter()
    profile_options = shaping.resolve_options(scenario, profile_options)
    problem = make(scenario, objective, profile, duration=duration, payload=payload,
                   tip_inertia=tip_inertia, effort=effort, problem_options=problem_options,
                   min_samples=min_samples, mass_max=mass_max, robust=robust,
                   **profile_options)
    if fidelity not in ("auto", "multi", "full"):
        raise ConfigError("fidelity", fidelity, "must be one of auto, multi, full")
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
        res, x, extra = _multifidelity(problem, scenario, objective, profile, multi, opt,
                                       int(budget), int(seed), workers, checkpoint_dir, resume,
                                       callback, fingerprint, after_optimize, duration=duration,
                                       payload=payload, tip_inertia=tip_inertia,
                                       problem_options=problem_options, mass_max=mass_max,
                                       profile_options=profile_options, x0=x0v)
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
    if scenario.model.kind == "rigid":
        if fidelity == "multi":
            raise ConfigError("fidelity", fidelity, "multi applies to the flexible models only")
        return None
    if objective not in ("dlcc", "min-time"):
        if fidelity == "multi":
            raise ConfigError("fidelity", fidelity, "multi applies to dlcc and min-time only")
        return None
    return MultiFidelity() if settings is None else settings


def _multifidelity(problem, scenario, objective, profile, multi, opt, budget, seed, workers,
                   checkpoint_dir, resume, callback, fingerprint, after_optimize, *,
                   duration, payload, tip_inertia, problem_options, mass_max,
                   profile_options, x0=None):
    """Warm start, screen on the coarse model, polish on the full one (:mod:`.multifidelity`).

    ``x0`` (k, n_var), optional: warm starts; they seed the screening's first
    population (else the rigid optimum does) and the best of them is a start of the
    local searches. Returns the screening's OptimizeResult, the design to verify and
    facts for ``info``.
    """
    from dataclasses import replace as dc_replace

    from flexarm.optim import minimize

    from . import multifidelity as mf
    from .epigraph import epigraph_search

    t0 = time.perf_counter()
    rigid_sc = dc_replace(scenario, model=dc_replace(scenario.model, kind="rigid"))
    rigid_pb = make(rigid_sc, objective, profile, duration=duration, payload=payload,
                    tip_inertia=tip_inertia, problem_options=problem_options,
                    mass_max=mass_max, **profile_options)
    rigid_rec = mf.Archive(rigid_pb)
    rres = minimize(rigid_rec, "de", budget=multi.rigid_budget, seed=seed)
    x_rigid = np.clip(np.asarray(rres.x, float), problem.xl, problem.xu)
    ridge = rigid_rec.top(multi.ridge) if multi.ridge else []
    cover = rigid_rec.cover(multi.scaled_cover(budget), multi.cover_band, ridge, multi.spacing)
    t1 = time.perf_counter()
    def at_fidelity(f):
        """The problem on the cheaper model of Fidelity ``f`` (elements, step, grid)."""
        return make(mf.coarse_scenario(scenario, f), objective, profile, duration=duration,
                    payload=payload, tip_inertia=tip_inertia,
                    problem_options={**(problem_options or {}), "per_piece": f.per_piece},
                    min_samples=f.grid, mass_max=mass_max, **profile_options)

    fid = multi.fidelity
    coarse = at_fidelity(fid)
    screen = mf.ScreenProblem(coarse, fid.tol(objective))
    fp = {**fingerprint, "multifidelity": multi.to_dict()}
    res = minimize(screen, opt, budget=budget, seed=seed, workers=workers,
                   checkpoint_dir=checkpoint_dir, resume=resume, callback=callback,
                   fingerprint=fp,
                   x0=(x0 if x0 is not None
                       else x_rigid if np.all(np.isfinite(x_rigid)) else None))
    t2 = time.perf_counter()
    extra = {"rigid_x": x_rigid.tolist(), "screen_x": np.asarray(res.x, float).tolist(),
             "screen_value": float(problem.value_of(res.fun)),
             "screen_n_sim": int(coarse.n_sim)}
    x = np.asarray(res.x, float)
    if res.status.name == "INTERRUPTED" or not np.all(np.isfinite(x)):
        if after_optimize is not None:
            after_optimize()
        return res, x, extra
    n_done = int(res.nfev)
    n_starts, n_local, n_polish = multi.scaled(budget)
    ltol = multi.polish_tol(objective)

    def tick(k):
        if callback is not None:
            callback(n_done + k, math.nan)

    xp, Fp, n_pol, n_extra = x, math.nan, 0, 0
    t3 = t2
    t_survey = t_epi = 0.0
    try:   # Ctrl-C in the later stages: verify the best design known so far
        # starts: the best ridge design (rigid optima, estimated on the coarse model)
        # and the best others of the ridge, the cover of the near-optimal rigid set and
        # the screening, pairwise distinct
        ridge_rec = mf.ScreenProblem(coarse, fid.tol(objective))
        cover_rec = mf.ScreenProblem(coarse, fid.tol(objective))
        found = []
        t_sv = time.perf_counter()
        n_sv, k_sv, e_sv = multi.scaled_survey(budget, objective, type(problem.profile))
        if n_sv and math.isfinite(rres.fun) and rres.feasible:
            # the survey: local searches from a space-filling sample of a cheaper model
            cheap = at_fidelity(multi.survey_fidelity)
            sp = mf.SurveyProblem(cheap, multi.survey_mass * float(rigid_pb.value_of(rres.fun)))
            found, k = mf.survey(sp, n_sv, k_sv, e_sv, multi.survey_spacing,
                                 multi.survey_step, np.random.default_rng(seed), callback=tick)
            n_done += k
            n_extra += k
            extra["survey"] = [[float(v) for v in y] for y in found]
            extra["survey_n_sim"] = int(cheap.n_sim)
            t_survey = time.perf_counter() - t_sv
        survey_rec = mf.ScreenProblem(coarse, fid.tol(objective))
        for rec, designs in ((ridge_rec, ridge), (cover_rec, cover), (survey_rec, found)):
            if designs:
                rec.evaluate(np.array(designs))
                n_done += len(designs)
                n_extra += len(designs)
                tick(0)
        pool = mf.Archive(coarse)
        pool.seen = (list(ridge_rec.seen) + list(cover_rec.seen) + list(survey_rec.seen)
                     + list(screen.seen))
        if math.isfinite(res.fun) and res.feasible:
            pool.seen.append((screen.repair(x[None])[0], float(res.fun)))
        first = ridge_rec.top(1)
        if x0 is not None:           # the best warm start is always a start too
            warm = mf.ScreenProblem(coarse, fid.tol(objective))
            warm.evaluate(np.atleast_2d(x0))
            n_done += len(np.atleast_2d(x0))
            n_extra += len(np.atleast_2d(x0))
            pool.seen += warm.seen
            first = mf.distinct(warm.top(1) + first, 2, multi.spacing)
        starts = mf.distinct(first + pool.top(n_starts + len(first), multi.spacing),
                             n_starts, multi.spacing) or [x]
        extra["starts"] = [[float(v) for v in y] for y in starts]
        local, local_F = [], []
        for y in starts:
            xl_, Fl, n = mf.polish(coarse, y, ltol, n_local, multi.local_step, callback=tick)
            n_done += n
            n_extra += n
            local.append(xl_)
            local_F.append(Fl)
        extra["local"] = [[float(v) for v in y] for y in local]
        # re-rank the local results on the full model
        scores = []
        for y in local:
            F, G, _ = mf.estimate(problem, y, ltol)
            scores.append(F if np.all(G <= 0) else math.inf)
        n_done += len(local)
        n_extra += len(local)
        tick(0)
        extra["rerank"] = [[float(v) for v in y] + [float(problem.value_of(f))]
                           for y, f in zip(local, scores, strict=True)]
        Fx = math.inf
        if np.isfinite(min(scores)):
            i_best = int(np.argmin(scores))
            x, Fx = local[i_best], scores[i_best]
        t3 = time.perf_counter()
        # the epigraph search on the screening model from the best, estimated on the full
        n_epi = multi.scaled_epigraph(budget)
        sign = -1.0 if objective == "dlcc" else 1.0      # F = sign * value

        def climb(pb, y, Fy, evals, step, cb):
            """The epigraph search on ``pb`` from (y, Fy); its designs estimated on the
            full model: (x or None, F, evaluations)."""
            designs, k = epigraph_search(pb, y, sign * Fy, evals, step, callback=cb)
            xb, Fb = None, math.inf
            for yd, v in designs:
                F, G, _ = mf.estimate(problem, yd, ltol, guess=sign * v)
                if np.all(G <= 0) and F < Fb:
                    xb, Fb = yd, F
            return xb, Fb, k + len(designs)

        polish_from = [(x, Fx)] if math.isfinite(Fx) else []
        if n_epi and math.isfinite(Fx):
            ranked = [i for i in np.argsort(scores) if math.isfinite(scores[i])
                      and math.isfinite(local_F[i])][
                          :multi.epigraph_starts_for(type(problem.profile))]
            results = []
            for i in ranked:
                xe, Fe, k = climb(coarse, local[i], local_F[i], n_epi, multi.epigraph_step,
                                  tick)
                n_done += k
                n_extra += k
                tick(0)
                if xe is not None:
                    results.append((xe, Fe))
            extra["epigraph"] = [[float(v) for v in y] + [float(problem.value_of(f))]
                                 for y, f in results]
            if results:
                xe, Fe = min(results, key=lambda r: r[1])
                # the full model's optimum is near the screening model's, even where the
                # full value there is below the local result's (a kink shifted)
                polish_from = [(xe, Fe)] + polish_from
                if Fe < Fx:
                    x, Fx = xe, Fe
        t_epi = time.perf_counter() - t3
        # polish on the full model
        if multi.polish_method == "epigraph":
            xp, Fp, n_pol = x, Fx, 0
            if n_polish:
                for y, Fy in mf.distinct(polish_from, 2, 1e-3, key=lambda r: r[0]):
                    xq, Fq, k = climb(problem, y, Fy, n_polish, multi.polish_radius,
                                      lambda j, d=n_pol: tick(d + j))
                    n_pol += k
                    tick(n_pol)
                    if xq is not None and Fq < Fp:
                        xp, Fp = xq, Fq
        else:
            xp, Fp, n_pol = mf.polish(problem, x, ltol, n_polish, multi.polish_radius,
                                      callback=tick)
    except KeyboardInterrupt:
        xp, Fp = x, math.nan
        extra["polish_interrupted"] = True
    if after_optimize is not None:
        after_optimize()
    t4 = time.perf_counter()
    extra.update({"polish_x": np.asarray(xp).tolist(),
                  "polish_value": float(problem.value_of(Fp)) if math.isfinite(Fp) else None,
                  "polish_nfev": int(n_pol), "local_nfev": int(n_extra),
                  "stage_wall_s": {"rigid": t1 - t0, "screen": t2 - t1, "survey": t_survey,
                                   "local": max(0.0, t3 - t2 - t_survey), "epigraph": t_epi,
                                   "polish": max(0.0, t4 - t3 - t_epi)}})
    return res, (np.asarray(xp, float) if math.isfinite(Fp) else x), extra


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
        "effort": effort if objective == "min-effort" else None,
        "problem_options": dict(problem_options or {}),
        "min_samples": min_samples,
        "grid_samples": grid_samples,
        "per_piece": per_piece,
        "scenario": scenario_to_dict(scenario),
    })


def _model_dict(scenario: Scenario) -> dict:
    from dataclasses import asdict
    return asdict(scenario.model)


def evaluate_candidate(scenario: Scenario, objective: str, profile: str, x, *,
                       duration: float | None = None, payload: float | None = None,
                       tip_inertia: TipInertia | None = None, effort: str = "peak",
                       **profile_options: Any) -> Candidate:
    """Re-check one design vector with every margin.

    For "dlcc" the value is the candidate's m* (closed form on the rigid model,
    root-find on flexible ones) and the margins are those at m*; for
    "min-time" the value is its T* and the margins are those at T*; for
    "min-effort" the effort at (T, payload).

    Returns
    -------
    Candidate
    """
    problem = make(scenario, objective, profile, duration=duration, payload=payload,
                   tip_inertia=tip_inertia, effort=effort, **profile_options)
    x = np.asarray(x, dtype=float)
    problem.profile.validate(x)
    return problem.candidate(x)
