"""Multi-fidelity planning on the flexible models (issue 12, target 2).

A flexible DLCC or minimum-time candidate costs a bracketed root search of
~20-30 simulations of the full model (4 elements per link, 1 ms step, 2001
samples plus the adapted grid). The pipeline spends most of its evaluations
where a simulation is cheap, starts where good flexible designs are found, and
reports only what the full model verified:

1. **rigid global stage**: DE on the rigid closed form (~20,000 candidates/s);
   its distinct best designs (:class:`Archive`) lie along the ridge of rigid
   optima, near which the flexible optima of the trapezoid are (a short global
   search on a flexible model rarely gets there: measured in
   ``docs/performance.md``), and a cover of the designs within 12 % of the rigid
   optimum (:meth:`Archive.cover`, farthest-point sampling) reaches the regions
   where other families' flexible optima are (the spline's: 4-6 % below the rigid
   optimum on the rigid model, far from its best designs);
2. **screen**: the chosen optimizer runs on a *coarse* copy of the problem
   (:class:`Fidelity`: the target's own model kind, 2 elements per link, a 4 ms
   step, a 501-sample grid and 32 samples per piece, 3-5x cheaper per
   simulation) whose value per candidate comes from a short false-position root
   search (:func:`fast_mass`, :func:`fast_time`; the torque margin is nearly
   affine in the tip mass, so 3-6 motion simulations reach 1e-2 kg, each new
   mass with two 3-sample rest simulations for the holding torques);
3. **local searches**: bounded Nelder-Mead (:func:`polish`) on the coarse model
   from the best ridge design and the best other ridge, cover, survey and screened
   designs. The **survey** (:func:`survey`, DLCC, for profile families with
   ``flexible_survey``: the spline) adds local searches on a cheaper model from
   the best of a Sobol sample of the whole box; it finds flexible optima on
   narrow ridges far from the rigid ones;
4. **epigraph**: the local results are re-estimated on the *full* model; from the
   best, the epigraph search (:func:`.epigraph.epigraph_search`: COBYLA on the
   margins at fixed samples, with the value as a variable) on the coarse model
   follows the ridge on which the flexible optima lie (many torque crests at the
   limit at once), where a simplex on the value stops part-way;
5. **polish**: the epigraph search on the *full* model from the epigraph result and
   from the best local result (:attr:`MultiFidelity.polish_method`; Nelder-Mead on
   the estimated value before 2026-12-17 afternoon);
6. **verify**: the optimum is re-evaluated by the problem's own simulation-based
   search (:class:`~.base.Search`) on the full model and every margin is checked
   (:meth:`~.base.PlanningProblem.candidate`): the reported value and
   feasibility are the full model's, never a screening estimate.

A shortcut value is always the feasible end of an evaluated bracket (a
``phi >= 0`` simulation), so screening and polish never count an infeasible
candidate as feasible at the tolerance they were run at; the verification is
the final word.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace

import numpy as np

from flexarm.arm import Scenario
from flexarm.errors import ConfigError

from .base import PlanningProblem
from .dlcc import fast_mass, survey_mass
from .min_time import fast_time
from .problems import objective_spec
from .search1d import GUESS_WIDTH

__all__ = ["GUESS_WIDTH", "Archive", "Fidelity", "MultiFidelity", "ScreenProblem", "SurveyProblem",
           "coarse_scenario", "distinct", "estimate", "fast_mass", "fast_time", "polish",
           "survey", "survey_mass"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Fidelity:
    """The coarse model of the screening stage.

    Attributes
    ----------
    kind : {"small", "large"} or None
        Model of the screening (None, the default: the target's own kind; the
        small-deformation model screening a large-deformation target is 0.4 %
        off at the DLCC optimum, the target's own kind with 2 elements 0.03 %).
    elements : int
        Finite elements per link.
    time_step : float
        Integration step, s.
    grid : int
        Samples of the uniform grid (and the constraint grid's minimum).
    per_piece : int
        Samples per piece of the adapted constraint grid (the full model uses
        :data:`~.constraints.PER_PIECE`); the integrator steps to every sample,
        so this sets most of a coarse simulation's cost.
    mass_tol, time_tol : float
        Tolerances of the screening root searches (kg for DLCC, s for min time).
    """

    kind: str | None = None
    elements: int = 2
    time_step: float = 4e-3
    grid: int = 501
    per_piece: int = 32
    mass_tol: float = 1e-2
    time_tol: float = 1e-3

    def __post_init__(self) -> None:
        if self.kind not in (None, "small", "large"):
            raise ConfigError("fidelity.kind", self.kind, "must be small, large or None")
        if isinstance(self.elements, bool) or not isinstance(self.elements, int) \
                or self.elements < 1:
            raise ConfigError("fidelity.elements", self.elements, "must be an integer >= 1")
        if not (isinstance(self.time_step, (int, float)) and 0 < self.time_step <= 0.05):
            raise ConfigError("fidelity.time_step", self.time_step, "must be in (0, 0.05] s")
        if isinstance(self.grid, bool) or not isinstance(self.grid, int) or self.grid < 11:
            raise ConfigError("fidelity.grid", self.grid, "must be an integer >= 11")
        if isinstance(self.per_piece, bool) or not isinstance(self.per_piece, int) \
                or self.per_piece < 1:
            raise ConfigError("fidelity.per_piece", self.per_piece, "must be an integer >= 1")
        for name in ("mass_tol", "time_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0):
                raise ConfigError(f"fidelity.{name}", v, "must be > 0")

    def tol(self, objective) -> float:
        """Screening tolerance for ``objective`` (a registry name or a problem class): the
        mass tolerance if it finds the tip mass, else the time tolerance."""
        return self.mass_tol if "payload" in objective_spec(objective).finds else self.time_tol


def coarse_scenario(scenario: Scenario, fid: Fidelity) -> Scenario:
    """The scenario with the coarse model of ``fid`` (links' elements, step, grid)."""
    links = tuple(replace(link, elements=min(link.elements, fid.elements))
                  for link in scenario.arm.links)
    model = replace(scenario.model, kind=fid.kind or scenario.model.kind,
                    time_step=max(scenario.model.time_step, fid.time_step),
                    grid=min(scenario.model.grid, fid.grid))
    return replace(scenario, arm=replace(scenario.arm, links=links), model=model)


def estimate(pb: PlanningProblem, x: np.ndarray, tol: float, guess: float | None = None
             ) -> tuple[float, np.ndarray, int]:
    """(F, G, n_sim) of one candidate from the objective's short root search.

    The objective's own estimator (:meth:`~.base.PlanningProblem.estimate`: the
    false-position searches :func:`~.dlcc.fast_mass`, :func:`~.min_time.fast_time`);
    F is minimized (-m* for DLCC, T* for min time); a design that violates a static
    margin or has no feasible value gets the objective's worst F and a positive G.
    ``guess``: a nearby design's F, where the root search starts.
    """
    return pb.estimate(x, tol, guess)


def distinct(items: list, k: int, min_dist: float, key=None) -> list:
    """The first k of ``items`` (in their order) pairwise >= ``min_dist`` apart.

    Distance: max norm of the design vectors ``key(item)`` (the items themselves
    by default).
    """
    key = (lambda v: v) if key is None else key
    out: list = []
    for it in items:
        if len(out) >= k:
            break
        if all(np.max(np.abs(key(it) - key(o))) >= min_dist for o in out):
            out.append(it)
    return out


class Archive:
    """A problem seen through a record of its feasible evaluations.

    Delegates ``evaluate`` to ``problem`` and keeps (x, F) of every feasible
    design evaluated in this process, for :meth:`top` (distinct good designs,
    e.g. the rigid optima along a ridge as starts of flexible local searches).
    Same bounds, repair, constraint names and sign of F as ``problem``.
    Picklable (for ``workers > 1``; the evaluations in worker processes are
    then not recorded).
    """

    def __init__(self, problem) -> None:
        self.problem = problem
        self.n_var = problem.n_var
        self.n_con = problem.n_con
        self.xl = problem.xl
        self.xu = problem.xu
        self.con_names = problem.con_names
        #: (x, F) of every feasible design evaluated in this process
        self.seen: list[tuple[np.ndarray, float]] = []

    def repair(self, X: np.ndarray) -> np.ndarray:
        return self.problem.repair(X)

    def _evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.problem.evaluate(X)

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        X = self.problem.repair(np.atleast_2d(X))
        F, G = self._evaluate(X)
        for b in range(X.shape[0]):
            if np.all(G[b] <= 0) and math.isfinite(F[b]):
                self.seen.append((X[b].copy(), float(F[b])))
        return F, G

    def top(self, k: int, min_dist: float = 0.05) -> list[np.ndarray]:
        """Up to k best feasible designs seen, pairwise >= ``min_dist`` apart (max norm)."""
        return [x for x, _ in self.ranked(k, min_dist)]

    def ranked(self, k: int, min_dist: float = 0.05) -> list[tuple[np.ndarray, float]]:
        """(x, F) of :meth:`top`."""
        return distinct(sorted(self.seen, key=lambda r: r[1]), k, min_dist,
                        key=lambda r: r[0])

    def cover(self, k: int, band: float, chosen: list[np.ndarray] | None = None,
              min_dist: float = 0.05) -> list[np.ndarray]:
        """Up to k near-optimal designs seen that spread over the near-optimal set.

        The designs whose F is within ``band`` of the best (F <= F_best + band |F_best|)
        are chosen greedily, each the farthest (max norm) from ``chosen`` and the ones
        chosen before it (farthest-point sampling), and at least ``min_dist`` from
        all of them. The best rigid designs cluster in one place; a flexible optimum
        can lie elsewhere on the near-optimal set (spline family: designs 4-6 % below
        the rigid optimum, ``docs/performance.md``).

        Parameters
        ----------
        k : int
        band : float
            Relative width of the near-optimal set.
        chosen : list of arrays, shape (n_var,), optional
            Designs already taken (e.g. :meth:`top`); not returned again.
        min_dist : float

        Returns
        -------
        list of arrays, shape (n_var,)
        """
        if k < 1 or not self.seen:
            return []
        X = np.array([x for x, _ in self.seen])
        F = np.array([f for _, f in self.seen])
        near = F <= F.min() + band * abs(F.min())
        X, F = X[near], F[near]
        taken = [np.asarray(c, float) for c in (chosen or [])]
        out: list[np.ndarray] = []
        if not taken:                   # no designs yet: the best one first
            out.append(X[int(np.argmin(F))].copy())
            taken = out[:]
        d = np.min([np.max(np.abs(X - c), axis=1) for c in taken], axis=0)
        while len(out) < k:
            i = int(np.argmax(d))
            if not d[i] >= min_dist:
                break
            out.append(X[i].copy())
            d = np.minimum(d, np.max(np.abs(X - X[i]), axis=1))
        return out


class ScreenProblem(Archive):
    """The optimizer's view of a (coarse) planning problem through :func:`estimate`.

    Same bounds, repair, constraint names and sign of F as ``problem``; the
    feasible designs evaluated in this process are recorded (:class:`Archive`).
    Picklable (for ``workers > 1``).
    """

    def __init__(self, problem: PlanningProblem, tol: float) -> None:
        super().__init__(problem)
        self.tol = float(tol)

    def _evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F = np.empty(X.shape[0])
        G = np.empty((X.shape[0], self.n_con))
        for b in range(X.shape[0]):
            F[b], G[b], _ = estimate(self.problem, X[b], self.tol)
        return F, G


class SurveyProblem(Archive):
    """A problem (a cheap model) through its survey value at ``m_ref``
    (:meth:`~.dlcc.DLCCProblem.survey_value`, :func:`~.dlcc.survey_mass`).

    Same bounds, repair, constraint names and sign of F as ``problem``; the
    feasible designs evaluated are recorded (:class:`Archive`).
    """

    def __init__(self, problem: PlanningProblem, m_ref: float) -> None:
        super().__init__(problem)
        self.m_ref = float(m_ref)

    def value(self, x: np.ndarray, guess: float | None = None) -> tuple[float, np.ndarray]:
        """(F, G) of one design (``guess`` unused: two fixed masses)."""
        return self.problem.survey_value(x, self.m_ref)

    def _evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F = np.empty(X.shape[0])
        G = np.empty((X.shape[0], self.n_con))
        for b in range(X.shape[0]):
            F[b], G[b] = self.value(X[b])
        return F, G


def survey(sp: SurveyProblem, n: int, starts: int, evals: int, spacing: float,
           step: float, rng: np.random.Generator, callback=None
           ) -> tuple[list[np.ndarray], int]:
    """Local searches from the best of a space-filling sample of a cheap model.

    A scrambled Sobol sample of ``n`` designs of the whole box is evaluated on
    ``sp`` (:func:`survey_mass`); a bounded Nelder-Mead (:func:`polish`) of
    ``evals`` evaluations starts from each of its ``starts`` best designs that are
    pairwise at least ``spacing`` apart. A flexible optimum on a narrow ridge (the
    spline family's DLCC: za2 ~ 0.1, a band ~0.05 wide, whose rigid values are
    4-6 % below the rigid optimum, ``docs/performance.md``) is missed by a global
    search of a few hundred evaluations but reached by a local search from a
    nearby sample point.

    Parameters
    ----------
    sp : SurveyProblem
    n, starts, evals : int
    spacing : float
        Least distance (max norm) between two starts.
    step : float
        Initial simplex edge.
    rng : numpy.random.Generator
        Scrambling of the sample.
    callback : callable, optional
        ``callback(k)`` with the designs evaluated so far.

    Returns
    -------
    designs : list of arrays, shape (n_var,)
        The local searches' results, best first.
    n_eval : int
        Designs evaluated.
    """
    from scipy.stats import qmc

    if n < 1 or starts < 1:
        return [], 0
    # the first n points of a scrambled Sobol sequence (drawn as a power of 2: no warning
    # about balance for a scaled n)
    u = qmc.Sobol(sp.n_var, rng=rng).random_base2(max(0, math.ceil(math.log2(n))))[:n]
    X = sp.xl + u * (sp.xu - sp.xl)
    done = 0
    for b in range(n):
        sp.evaluate(X[b][None])
        done += 1
        if callback is not None:
            callback(done)
    out = []
    for x0 in sp.top(starts, spacing):
        x, F, k = polish(sp, x0, 0.0, evals, step, value=sp.value,
                         callback=None if callback is None else
                         (lambda j, d=done: callback(d + j)))
        done += k
        if math.isfinite(F):
            out.append((x, F))
    out.sort(key=lambda r: r[1])
    return [x for x, _ in out], done


def polish(pb: PlanningProblem, x0: np.ndarray, tol: float, max_evals: int,
           step: float = 0.02, callback=None, value=None) -> tuple[np.ndarray, float, int]:
    """Bounded Nelder-Mead on ``pb`` (full model) from ``x0`` with :func:`estimate`.

    Infeasible designs get F + 1e3 (a barrier the simplex walks away from).

    Parameters
    ----------
    pb : PlanningProblem
    x0 : array, shape (n_var,)
    tol : float
        Root-search tolerance of each value.
    max_evals : int
        Largest number of candidates evaluated.
    step : float
        Initial simplex edge (design-vector units).
    callback : callable, optional
        ``callback(k)`` after each evaluation (progress).
    value : callable, optional
        ``value(x, guess) -> (F, G)`` of one design; default :func:`estimate` on
        ``pb`` at ``tol`` (``guess``: the best F so far, or None).

    Returns
    -------
    x : array, shape (n_var,)
        Best feasible design found (``x0`` repaired if none better).
    F : float
        Its estimated F.
    n_eval : int
    """
    from scipy.optimize import minimize as sp_minimize

    if value is None:
        def value(x, guess):
            return estimate(pb, x, tol, guess)[:2]
    x0 = pb.repair(np.asarray(x0, float))[0]
    if max_evals < 1:
        F, G = value(x0, None)
        return x0, (F if np.all(G <= 0) else math.inf), 0
    best = {"x": x0, "F": math.inf}
    count = [0]

    def f(z):
        if count[0] >= max_evals:
            return best["F"] + 1e3
        count[0] += 1
        xr = pb.repair(z)[0]
        F, G = value(xr, best["F"] if math.isfinite(best["F"]) else None)
        if callback is not None:
            callback(count[0])
        if np.all(G <= 0) and F < best["F"]:
            best.update(x=xr, F=F)
        return F if np.all(G <= 0) else F + 1e3

    n = x0.size
    simplex = np.vstack([x0] + [x0 + step * np.eye(n)[i] * (1 if x0[i] + step <= pb.xu[i]
                                                             else -1) for i in range(n)])
    sp_minimize(f, x0, method="Nelder-Mead",
                options={"initial_simplex": simplex, "maxfev": int(max_evals),
                         "xatol": 1e-4, "fatol": tol})
    return best["x"], best["F"], count[0]


def _flexible_survey(profile: str | type) -> bool:
    """The ``flexible_survey`` flag of a profile family (a name or the class)."""
    from flexarm.profiles import PROFILES

    cls = PROFILES.get(profile) if isinstance(profile, str) else profile
    return bool(getattr(cls, "flexible_survey", False))


#: Survey sample size of a profile family with ``flexible_survey`` (:class:`MultiFidelity`).
SURVEY = 256

#: Local results the epigraph search starts from for a profile family with
#: ``flexible_survey`` (one for the others): the survey's designs on the right ridge may
#: rank below others before they are climbed.
EPIGRAPH_SURVEY_STARTS = 3

#: Polish methods on the full model (:attr:`MultiFidelity.polish_method`).
POLISH_METHODS = ("epigraph", "nelder-mead")


@dataclass(frozen=True)
class MultiFidelity:
    """Settings of the multi-fidelity pipeline of :func:`flexarm.planning.plan`.

    Attributes
    ----------
    fidelity : Fidelity
        The screening model.
    screen_budget : int
        Default optimizer budget on the screening model (the ``budget`` of
        :func:`~flexarm.planning.plan` overrides it); the later stages scale
        with ``budget / screen_budget`` up to their settings (:meth:`scaled`).
    rigid_budget : int
        DE budget of the rigid global stage (closed form, ~1 s).
    ridge : int
        Distinct best rigid designs (pairwise >= 0.05 apart) estimated on the
        screening model as starts of the local searches: the flexible optima lie
        near the rigid ones, which a short global search on a flexible model
        rarely reaches.
    cover : int
        Further near-optimal rigid designs, spread over the set within
        ``cover_band`` of the rigid optimum by farthest-point sampling
        (:meth:`Archive.cover`), estimated on the screening model with the ridge:
        a flexible optimum can lie far from the best rigid designs on that set.
    cover_band : float
        Relative width of the near-optimal rigid set of ``cover``.
    starts : int
        Local searches on the screening model: from the best ridge design and the
        best others of the ridge and the screening (pairwise >= 0.05 apart).
    spacing : float
        Least distance (max norm, design-vector units) between two starts.
    local_evals : int
        Nelder-Mead evaluations of each local search on the screening model.
    local_step : float
        Initial simplex edge of the local searches.
    epigraph_evals : int
        Iterates of the epigraph search (:func:`.epigraph.epigraph_search`, COBYLA
        on the sampled margins of the screening model, one simulation each) from the
        local result that is best on the full model (0: none). The flexible optima
        equalize many torque peaks (a ridge with a kink along its crest), which the
        epigraph form follows and a simplex on the value does not.
    epigraph_step : float
        Initial trust-region radius of the epigraph search.
    epigraph_starts : int or None
        Local results (the best on the full model first) the epigraph search runs from;
        the best result on the full model is polished. None (default):
        :data:`EPIGRAPH_SURVEY_STARTS` for a profile family whose ``flexible_survey``
        is true (the spline: on the large model, seed 4's right start ranked third before
        its climb), 1 for the others.
    polish_method : {"epigraph", "nelder-mead"}
        The polish on the full model: the epigraph search (default) or the
        bounded Nelder-Mead on the estimated value (:func:`polish`, the pipeline
        before 2026-12-17).
    polish_evals : int
        Evaluations of the polish on the full model, from the best design so far
        re-estimated on the full model.
    polish_step : float or None
        Initial trust-region radius (epigraph) or simplex edge (Nelder-Mead) of the
        polish; None: 0.005 for the epigraph, 0.01 for Nelder-Mead.
    polish_mass_tol, polish_time_tol : float
        Root-search tolerances of the local searches and the polish (kg, s).
    survey : int or None
        DLCC only: designs of a Sobol sample of the whole box evaluated on the
        ``survey_fidelity`` model by :func:`survey_mass` (0: no survey); local
        searches from its best find flexible optima on narrow ridges that neither
        the rigid stage nor the screening reaches (:func:`survey`). Their results
        are estimated on the screening model and compete for the starts. None
        (default): :data:`SURVEY` designs for a profile family whose
        ``flexible_survey`` is true (the spline), none for the others (the
        trapezoid's flexible optima lie by the rigid ones: the survey, ~8 s, did not
        change its results).
    survey_starts, survey_evals : int
        Local searches of the survey and Nelder-Mead evaluations of each.
    survey_spacing : float
        Least distance (max norm) between two survey starts.
    survey_step : float
        Initial simplex edge of the survey's local searches.
    survey_mass : float
        Second tip mass of :func:`survey_mass`, as a fraction of the rigid optimum's m*.
    survey_fidelity : Fidelity
        The survey's model (1 element per link, 8 ms step, 201 samples, 8 per piece:
        ~4x cheaper per simulation than the screening model).
    """

    fidelity: Fidelity = Fidelity()
    screen_budget: int = 60
    rigid_budget: int = 2000
    ridge: int = 6
    cover: int = 24
    cover_band: float = 0.12
    starts: int = 3
    spacing: float = 0.05
    local_evals: int = 40
    local_step: float = 0.03
    epigraph_evals: int = 120
    epigraph_step: float = 0.02
    epigraph_starts: int | None = None
    polish_method: str = "epigraph"
    polish_evals: int = 40
    polish_step: float | None = None
    polish_mass_tol: float = 1e-3
    polish_time_tol: float = 1e-4
    survey: int | None = None
    survey_starts: int = 12
    survey_evals: int = 40
    survey_spacing: float = 0.15
    survey_step: float = 0.05
    survey_mass: float = 0.92
    survey_fidelity: Fidelity = Fidelity(elements=1, time_step=8e-3, grid=201, per_piece=8)

    def __post_init__(self) -> None:
        for name in ("fidelity", "survey_fidelity"):
            if not isinstance(getattr(self, name), Fidelity):
                raise ConfigError(f"multifidelity.{name}", getattr(self, name),
                                  "must be a Fidelity")
        for name, lo in (("screen_budget", 1), ("rigid_budget", 1), ("ridge", 0), ("cover", 0),
                         ("starts", 1), ("local_evals", 0), ("polish_evals", 0),
                         ("epigraph_evals", 0), ("epigraph_starts", 1),
                         ("survey", 0), ("survey_starts", 0), ("survey_evals", 0)):
            v = getattr(self, name)
            if name in ("survey", "epigraph_starts") and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ConfigError(f"multifidelity.{name}", v, f"must be an integer >= {lo}")
        if self.polish_method not in POLISH_METHODS:
            raise ConfigError("multifidelity.polish_method", self.polish_method,
                              "must be one of " + ", ".join(POLISH_METHODS))
        for name in ("cover_band", "spacing", "local_step", "polish_step", "polish_mass_tol",
                     "polish_time_tol", "survey_spacing", "survey_step", "survey_mass",
                     "epigraph_step"):
            v = getattr(self, name)
            if name == "polish_step" and v is None:
                continue
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"multifidelity.{name}", v, "must be a number > 0")

    def scaled(self, budget: int) -> tuple[int, int, int]:
        """(starts, local_evals, polish_evals) for a screening budget.

        The settings at ``budget >= screen_budget``; a smaller budget (a quick
        look) shrinks them in proportion, to at least 1 start and 2 evaluations.
        """
        f = self._fraction(budget)
        starts = max(1, min(self.starts, round(self.starts * f)))
        local = max(2, round(self.local_evals * f)) if self.local_evals else 0
        pol = max(2, round(self.polish_evals * f)) if self.polish_evals else 0
        return int(starts), int(local), int(pol)

    def scaled_epigraph(self, budget: int) -> int:
        """Epigraph iterates on the screening model for a screening budget (in proportion
        below ``screen_budget``, at least 2 when on)."""
        if not self.epigraph_evals:
            return 0
        return int(max(2, round(self.epigraph_evals * self._fraction(budget))))

    @property
    def polish_radius(self) -> float:
        """The polish's initial radius or edge (:attr:`polish_step`, or its method's default)."""
        if self.polish_step is not None:
            return float(self.polish_step)
        return 0.005 if self.polish_method == "epigraph" else 0.01

    def scaled_cover(self, budget: int) -> int:
        """Cover designs for a screening budget (in proportion below ``screen_budget``)."""
        return int(round(self.cover * self._fraction(budget)))

    def scaled_survey(self, budget: int, objective: str, profile: str | type
                      ) -> tuple[int, int, int]:
        """(sample, starts, evals) of the survey for a screening budget, objective and
        profile family (a name of :data:`~flexarm.profiles.PROFILES` or the class).

        In proportion below ``screen_budget``; (0, 0, 0) for an objective whose spec
        has no survey (:attr:`~.base.ObjectiveSpec.survey`: DLCC's
        :meth:`~.dlcc.DLCCProblem.survey_value`).
        """
        size = self.survey
        if size is None:
            size = SURVEY if _flexible_survey(profile) else 0
        if not objective_spec(objective).survey or not size or not self.survey_starts:
            return 0, 0, 0
        f = self._fraction(budget)
        n = max(1, round(size * f))
        k = max(1, min(self.survey_starts, round(self.survey_starts * f)))
        e = max(2, round(self.survey_evals * f)) if self.survey_evals else 0
        return int(n), int(k), int(e)

    def epigraph_starts_for(self, profile: str | type) -> int:
        """Local results the epigraph search starts from for a profile family."""
        if self.epigraph_starts is not None:
            return int(self.epigraph_starts)
        return EPIGRAPH_SURVEY_STARTS if _flexible_survey(profile) else 1

    def _fraction(self, budget: int) -> float:
        return min(1.0, int(budget) / self.screen_budget)

    def planned(self, budget: int, objective="dlcc", profile: str | type = "trapezoid"
                ) -> int:
        """Design vectors the pipeline evaluates beyond the rigid stage, at most."""
        starts, local, pol = self.scaled(budget)
        n, k, e = self.scaled_survey(budget, objective, profile)
        epi = self.scaled_epigraph(budget)
        return (int(budget) + self.ridge + self.scaled_cover(budget) + n + k * e + k
                + starts * local + starts
                + min(starts, self.epigraph_starts_for(profile)) * (epi + 2 if epi else 0)
                + self._polish_planned(pol))

    def _polish_planned(self, pol: int) -> int:
        """Full-model evaluations of the polish at most: Nelder-Mead's, or the epigraph's
        from up to two starts (the epigraph result and the best local one), each with
        its two designs estimated."""
        if not pol:
            return 0
        return pol if self.polish_method == "nelder-mead" else 2 * (pol + 2)

    def polish_tol(self, objective) -> float:
        """Tolerance of the local searches' and the polish's root searches (kg if the
        objective finds the tip mass, else s)."""
        return (self.polish_mass_tol if "payload" in objective_spec(objective).finds
                else self.polish_time_tol)

    def to_dict(self) -> dict:
        """Plain JSON values."""
        from dataclasses import asdict
        return asdict(self)
