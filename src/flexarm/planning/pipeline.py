"""The multi-fidelity pipeline of :func:`flexarm.planning.plan` as an object with declared
stages (issue 22 part 3).

:class:`MultiFidelityPipeline` runs the stages of :data:`STAGES` in order on a
flexible problem whose objective has the pipeline's hooks
(:attr:`~.base.ObjectiveSpec.multifidelity`); each stage is one method of the same
name, reads what the earlier ones left on the object and records its wall time.
The settings are :class:`~.multifidelity.MultiFidelity`; the machinery of the
stages (archives, root-search estimates, Nelder-Mead, the survey) is in
:mod:`.multifidelity`, the epigraph search in :mod:`.epigraph`. The last stage,
the verification on the full model, is :func:`~.api.plan`'s own
(:meth:`~.base.PlanningProblem.candidate`): the reported value is the full model's.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from . import multifidelity as mf
from .base import PlanningProblem
from .epigraph import epigraph_search

__all__ = ["STAGES", "MultiFidelityPipeline", "Stage"]


@dataclass(frozen=True)
class Stage:
    """One declared stage: its name (the method and the ``stage_wall_s`` key) and what
    it does."""

    name: str
    doc: str


STAGES: tuple[Stage, ...] = (
    Stage("rigid", "DE on the rigid closed form (MultiFidelity.rigid_budget): the best "
                   "distinct rigid designs (the ridge) and a cover of the near-optimal set"),
    Stage("screen", "the chosen optimizer on the coarse model (MultiFidelity.fidelity) with "
                    "the plan's budget, each value a short root search (estimate)"),
    Stage("survey", "objectives with a survey (DLCC) and a free-form-ish family (spline): "
                    "local searches from the best of a Sobol sample on a cheaper model"),
    Stage("local", "bounded Nelder-Mead on the coarse model from the ridge, cover, survey, "
                   "screening and warm-start designs; results re-ranked on the full model"),
    Stage("epigraph", "the epigraph search (COBYLA on the sampled margins) on the coarse "
                      "model from the best local results, estimated on the full model"),
    Stage("polish", "the epigraph search (or Nelder-Mead) on the full model from the best "
                    "designs so far"),
)
"""The stages, in order (the verification on the full model follows in ``plan``)."""


class MultiFidelityPipeline:
    """Warm start, screen on the coarse model, polish on the full one.

    Parameters
    ----------
    problem : PlanningProblem
        The full (target) problem, on a flexible model.
    build : callable
        ``build(scenario, options=None, min_samples=2001) -> PlanningProblem``: the
        same objective, profile and fixed inputs on another scenario (the rigid and the
        coarse models), with extra problem options (``per_piece``).
    settings : MultiFidelity
    optimizer : Optimizer
        The screening's optimizer.
    budget : int
        The screening's budget (the later stages scale with it).
    seed : int
    minimize_kw : dict
        Passed to :func:`flexarm.optim.minimize` for the screening: ``workers``,
        ``checkpoint_dir``, ``resume``, ``callback``, ``fingerprint``.
    after_optimize : callable, optional
        Called once the optimization stages are over (plan's Ctrl-C deferral).
    x0 : array, shape (k, n_var), optional
        Warm starts: they seed the screening's first population (else the rigid
        optimum does) and the best of them is a start of the local searches.

    After :meth:`run`: ``res`` (the screening's OptimizeResult), ``x`` (the design to
    verify) and ``extra`` (facts for the result's ``info``, with ``stage_wall_s``).
    """

    stages: ClassVar[tuple[Stage, ...]] = STAGES

    def __init__(self, problem: PlanningProblem, build: Callable[..., PlanningProblem],
                 settings: mf.MultiFidelity, optimizer, budget: int, seed: int,
                 minimize_kw: dict[str, Any], after_optimize: Callable[[], Any] | None = None,
                 x0: np.ndarray | None = None) -> None:
        self.problem = problem
        self.build = build
        self.multi = settings
        self.optimizer = optimizer
        self.budget = int(budget)
        self.seed = int(seed)
        self.minimize_kw = dict(minimize_kw)
        self.after_optimize = after_optimize
        self.x0 = x0
        self.callback = self.minimize_kw.get("callback")
        self.extra: dict[str, Any] = {}
        self.wall: dict[str, float] = {s.name: 0.0 for s in STAGES}
        self.n_done = 0          # evaluations so far (progress)
        self.n_extra = 0         # evaluations beyond the screening's

    # -- helpers ------------------------------------------------------------------------
    def tick(self, k: int) -> None:
        """Progress: ``k`` evaluations into the current step."""
        if self.callback is not None:
            self.callback(self.n_done + k, math.nan)

    def count(self, k: int) -> None:
        """``k`` more evaluations beyond the screening."""
        self.n_done += k
        self.n_extra += k

    def at_fidelity(self, f: mf.Fidelity) -> PlanningProblem:
        """The problem on the cheaper model of Fidelity ``f`` (elements, step, grid)."""
        return self.build(mf.coarse_scenario(self.problem.scenario, f),
                          {"per_piece": f.per_piece}, f.grid)

    def record(self) -> mf.ScreenProblem:
        """A fresh record of designs estimated on the coarse model."""
        return mf.ScreenProblem(self.coarse, self.multi.fidelity.tol(self.problem))

    # -- the run ------------------------------------------------------------------------
    def run(self) -> tuple[Any, np.ndarray, dict]:
        """Run the stages; returns (screening OptimizeResult, design to verify, extra)."""
        self.rigid()
        self.screen()
        x = np.asarray(self.res.x, float)
        if self.res.status.name == "INTERRUPTED" or not np.all(np.isfinite(x)):
            if self.after_optimize is not None:
                self.after_optimize()
            return self.res, x, self.extra
        self.x, self.Fx = x, math.inf
        self.xp, self.Fp, self.n_pol = x, math.nan, 0
        self.n_starts, self.n_local, self.n_polish = self.multi.scaled(self.budget)
        self.ltol = self.multi.polish_tol(self.problem)
        try:   # Ctrl-C in the later stages: verify the best design known so far
            for name in ("survey", "local", "epigraph", "polish"):
                t = time.perf_counter()
                getattr(self, name)()
                self.wall[name] = time.perf_counter() - t
        except KeyboardInterrupt:
            self.xp, self.Fp = self.x, math.nan
            self.extra["polish_interrupted"] = True
        if self.after_optimize is not None:
            self.after_optimize()
        self.extra.update({
            "polish_x": np.asarray(self.xp).tolist(),
            "polish_value": (float(self.problem.value_of(self.Fp)) if math.isfinite(self.Fp)
                             else None),
            "polish_nfev": int(self.n_pol), "local_nfev": int(self.n_extra),
            "stage_wall_s": dict(self.wall)})
        x_out = np.asarray(self.xp, float) if math.isfinite(self.Fp) else self.x
        return self.res, x_out, self.extra

    # -- the stages ---------------------------------------------------------------------
    def rigid(self) -> None:
        """DE on the rigid closed form: the ridge of rigid optima and the cover."""
        from flexarm.optim import minimize

        t = time.perf_counter()
        sc = self.problem.scenario
        rigid_sc = replace(sc, model=replace(sc.model, kind="rigid"))
        self.rigid_pb = self.build(rigid_sc)
        rec = mf.Archive(self.rigid_pb)
        self.rres = minimize(rec, "de", budget=self.multi.rigid_budget, seed=self.seed)
        self.x_rigid = np.clip(np.asarray(self.rres.x, float), self.problem.xl,
                               self.problem.xu)
        multi = self.multi
        self.ridge = rec.top(multi.ridge) if multi.ridge else []
        self.cover = rec.cover(multi.scaled_cover(self.budget), multi.cover_band, self.ridge,
                               multi.spacing)
        self.wall["rigid"] = time.perf_counter() - t

    def screen(self) -> None:
        """The chosen optimizer on the coarse model through the short root searches."""
        from flexarm.optim import minimize

        t = time.perf_counter()
        self.coarse = self.at_fidelity(self.multi.fidelity)
        self.screen_pb = self.record()
        kw = dict(self.minimize_kw)
        kw["fingerprint"] = {**kw.get("fingerprint", {}), "multifidelity": self.multi.to_dict()}
        x0 = self.x0
        self.res = res = minimize(
            self.screen_pb, self.optimizer, budget=self.budget, seed=self.seed,
            x0=(x0 if x0 is not None
                else self.x_rigid if np.all(np.isfinite(self.x_rigid)) else None), **kw)
        self.extra.update({"rigid_x": self.x_rigid.tolist(),
                           "screen_x": np.asarray(res.x, float).tolist(),
                           "screen_value": float(self.problem.value_of(res.fun)),
                           "screen_n_sim": int(self.coarse.n_sim)})
        self.n_done = int(res.nfev)
        self.wall["screen"] = time.perf_counter() - t

    def survey(self) -> None:
        """Local searches from a space-filling sample of a cheaper model (DLCC, spline)."""
        multi, problem = self.multi, self.problem
        self.found: list = []
        n_sv, k_sv, e_sv = multi.scaled_survey(self.budget, problem, type(problem.profile))
        if n_sv and math.isfinite(self.rres.fun) and self.rres.feasible:
            cheap = self.at_fidelity(multi.survey_fidelity)
            sp = mf.SurveyProblem(cheap, multi.survey_mass
                                  * float(self.rigid_pb.value_of(self.rres.fun)))
            self.found, k = mf.survey(sp, n_sv, k_sv, e_sv, multi.survey_spacing,
                                      multi.survey_step, np.random.default_rng(self.seed),
                                      callback=self.tick)
            self.count(k)
            self.extra["survey"] = [[float(v) for v in y] for y in self.found]
            self.extra["survey_n_sim"] = int(cheap.n_sim)

    def local(self) -> None:
        """Nelder-Mead on the coarse model from distinct starts; re-ranked on the full."""
        multi, problem = self.multi, self.problem
        ridge_rec, cover_rec, survey_rec = self.record(), self.record(), self.record()
        for rec, designs in ((ridge_rec, self.ridge), (cover_rec, self.cover),
                             (survey_rec, self.found)):
            if designs:
                rec.evaluate(np.array(designs))
                self.count(len(designs))
                self.tick(0)
        pool = mf.Archive(self.coarse)
        pool.seen = (list(ridge_rec.seen) + list(cover_rec.seen) + list(survey_rec.seen)
                     + list(self.screen_pb.seen))
        res, x = self.res, self.x
        if math.isfinite(res.fun) and res.feasible:
            pool.seen.append((self.screen_pb.repair(x[None])[0], float(res.fun)))
        first = ridge_rec.top(1)
        if self.x0 is not None:           # the best warm start is always a start too
            warm = self.record()
            warm.evaluate(np.atleast_2d(self.x0))
            self.count(len(np.atleast_2d(self.x0)))
            pool.seen += warm.seen
            first = mf.distinct(warm.top(1) + first, 2, multi.spacing)
        starts = mf.distinct(first + pool.top(self.n_starts + len(first), multi.spacing),
                             self.n_starts, multi.spacing) or [x]
        self.extra["starts"] = [[float(v) for v in y] for y in starts]
        self.local_x, self.local_F = [], []
        for y in starts:
            xl_, Fl, n = mf.polish(self.coarse, y, self.ltol, self.n_local, multi.local_step,
                                   callback=self.tick)
            self.count(n)
            self.local_x.append(xl_)
            self.local_F.append(Fl)
        self.extra["local"] = [[float(v) for v in y] for y in self.local_x]
        scores = []
        for y in self.local_x:
            F, G, _ = mf.estimate(problem, y, self.ltol)
            scores.append(F if np.all(G <= 0) else math.inf)
        self.count(len(self.local_x))
        self.tick(0)
        self.extra["rerank"] = [[float(v) for v in y] + [float(problem.value_of(f))]
                                for y, f in zip(self.local_x, scores, strict=True)]
        self.scores = scores
        if np.isfinite(min(scores)):
            i_best = int(np.argmin(scores))
            self.x, self.Fx = self.local_x[i_best], scores[i_best]

    def climb(self, pb: PlanningProblem, y, Fy: float, evals: int, step: float, cb):
        """The epigraph search on ``pb`` from (y, Fy); its designs estimated on the full
        model: (x or None, F, evaluations)."""
        sign = self.problem.spec.sign                     # F = sign * value
        designs, k = epigraph_search(pb, y, sign * Fy, evals, step, callback=cb)
        xb, Fb = None, math.inf
        for yd, v in designs:
            F, G, _ = mf.estimate(self.problem, yd, self.ltol, guess=sign * v)
            if np.all(G <= 0) and F < Fb:
                xb, Fb = yd, F
        return xb, Fb, k + len(designs)

    def epigraph(self) -> None:
        """The epigraph search on the coarse model from the best local results."""
        multi, problem = self.multi, self.problem
        n_epi = multi.scaled_epigraph(self.budget)
        self.polish_from = [(self.x, self.Fx)] if math.isfinite(self.Fx) else []
        if not (n_epi and math.isfinite(self.Fx)):
            return
        scores, local_F = self.scores, self.local_F
        ranked = [i for i in np.argsort(scores) if math.isfinite(scores[i])
                  and math.isfinite(local_F[i])][
                      :multi.epigraph_starts_for(type(problem.profile))]
        results = []
        for i in ranked:
            xe, Fe, k = self.climb(self.coarse, self.local_x[i], local_F[i], n_epi,
                                   multi.epigraph_step, self.tick)
            self.count(k)
            self.tick(0)
            if xe is not None:
                results.append((xe, Fe))
        self.extra["epigraph"] = [[float(v) for v in y] + [float(problem.value_of(f))]
                                  for y, f in results]
        if results:
            xe, Fe = min(results, key=lambda r: r[1])
            # the full model's optimum is near the screening model's, even where the full
            # value there is below the local result's (a kink shifted)
            self.polish_from = [(xe, Fe)] + self.polish_from
            if Fe < self.Fx:
                self.x, self.Fx = xe, Fe

    def polish(self) -> None:
        """The epigraph search (or Nelder-Mead) on the full model."""
        multi, problem = self.multi, self.problem
        if multi.polish_method == "epigraph":
            self.xp, self.Fp, self.n_pol = self.x, self.Fx, 0
            if self.n_polish:
                for y, Fy in mf.distinct(self.polish_from, 2, 1e-3, key=lambda r: r[0]):
                    xq, Fq, k = self.climb(problem, y, Fy, self.n_polish, multi.polish_radius,
                                           lambda j, d=self.n_pol: self.tick(d + j))
                    self.n_pol += k
                    self.tick(self.n_pol)
                    if xq is not None and Fq < self.Fp:
                        self.xp, self.Fp = xq, Fq
        else:
            self.xp, self.Fp, self.n_pol = mf.polish(problem, self.x, self.ltol, self.n_polish,
                                                     multi.polish_radius, callback=self.tick)
