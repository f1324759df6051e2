"""Reference optimizers behind the same interface: scipy DE, SLSQP multistart, random search.

scipy is wrapped, not reimplemented.  Every evaluation goes through
:meth:`RunContext.evaluate`, so the budget, repair, best-so-far record and
parallel map are the same as for Harmony Search; when the budget is used up
the wrapped solver is unwound with an internal exception.  The scipy solvers
checkpoint by replay (see :mod:`flexarm.optim.checkpoint`).

Differential evolution
    ``scipy.optimize.differential_evolution`` with ``vectorized=True`` and
    ``updating='deferred'``: a whole generation is one batch call.  The
    Generator is passed as ``rng``.  With Deb's rules the constraints are
    given to scipy as a single ``NonlinearConstraint`` on the *total*
    violation ``cv(x) <= 0``: scipy's (Lampinen's) rule "feasible beats
    infeasible, else lower-or-equal violation in every constraint" then is
    exactly Deb's rule on the total violation.  The constraint function
    evaluates the batch once and caches the objectives, so no point is
    evaluated twice.  ``polish`` is off (it would spend evaluations outside
    the generation structure).
SLSQP multistart
    Starts drawn uniformly from the Generator; each start runs
    ``scipy.optimize.minimize(method='SLSQP')`` with forward-difference
    gradients computed as one batch of ``n_var`` points (so they parallelize),
    until the budget is used up or ``n_starts`` starts are done.  BLAS runs
    single-threaded in this process while SLSQP works (:func:`single_threaded_blas`):
    scipy's SLSQP updates its BFGS factors with BLAS ``dtpmv``, which OpenBLAS
    threads at small sizes and whose threaded path rounds differently, so the
    iterates (and the plan) otherwise depend on the number of CPUs.
Random search
    Uniform samples in batches.
"""

from __future__ import annotations

import contextlib
import dataclasses
import warnings
from collections.abc import Iterator

import numpy as np
import scipy.optimize as so
from threadpoolctl import threadpool_limits

from flexarm.errors import ConfigError
from flexarm.validate import check_range

from .base import IterativeOptimizer, Optimizer
from .constraints import ConstraintHandling, check_handling, penalty_fitness
from .context import RunContext
from .registry import register
from .result import Status

__all__ = [
    "RandomSettings",
    "RandomSearch",
    "DESettings",
    "DifferentialEvolution",
    "SLSQPSettings",
    "SLSQPMultistart",
    "single_threaded_blas",
]


# ---------------------------------------------------------------------------
# random search
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class RandomSettings:
    """Random search settings.

    Attributes
    ----------
    batch_size : int
        Uniform samples evaluated per call, >= 1.
    """

    batch_size: int = 100

    def __post_init__(self) -> None:
        check_range("random.batch_size", self.batch_size, 1, integer=True)


@register
class RandomSearch(IterativeOptimizer):
    """Uniform random sampling of the box; the best point by Deb's rules is kept."""

    name = "random"
    Settings = RandomSettings

    def initialize(self, ctx: RunContext) -> dict[str, np.ndarray]:
        return {}

    def step(self, ctx: RunContext, state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        k = min(self.settings.batch_size, ctx.remaining)
        X = ctx.xl + ctx.rng.random((k, ctx.n_var)) * (ctx.xu - ctx.xl)
        ctx.evaluate(ctx.with_x0(X) if ctx.nit == 0 else X)
        return {}


# ---------------------------------------------------------------------------
# differential evolution
# ---------------------------------------------------------------------------

_DE_STRATEGIES = (
    "best1bin",
    "best1exp",
    "rand1bin",
    "rand1exp",
    "rand2bin",
    "rand2exp",
    "randtobest1bin",
    "randtobest1exp",
    "currenttobest1bin",
    "currenttobest1exp",
    "best2exp",
    "best2bin",
)
_DE_INITS = ("latinhypercube", "sobol", "halton", "random")


@dataclasses.dataclass(frozen=True)
class DESettings:
    """Settings of scipy's differential evolution (scipy's defaults, tol = 0).

    Attributes
    ----------
    popsize : int
        Population size multiplier (population = popsize * n_var), >= 1.
    mutation : tuple of float
        Dithering range (lo, hi), 0 <= lo <= hi < 2.
    recombination : float
        Crossover probability, in [0, 1].
    strategy : str
        scipy strategy name.
    init : str
        Initial population: latinhypercube, sobol, halton or random.
    tol : float
        scipy's relative convergence tolerance (0: run until the budget), >= 0.
    constraint_handling : ConstraintHandling
        "deb" (scipy constraint on the total violation) or "penalty".
    penalty : float
        Penalty factor for "penalty", > 0.
    """

    popsize: int = 15
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.7
    strategy: str = "best1bin"
    init: str = "latinhypercube"
    tol: float = 0.0
    constraint_handling: ConstraintHandling = ConstraintHandling.DEB
    penalty: float = 1e6

    def __post_init__(self) -> None:
        check_range("de.popsize", self.popsize, 1, integer=True)
        m = tuple(self.mutation)
        if len(m) != 2:
            allowed = "a pair (lo, hi) with 0 <= lo <= hi < 2"
            raise ConfigError("de.mutation", self.mutation, allowed)
        check_range("de.mutation", m[0], 0, 2, hi_open=True)
        check_range("de.mutation", m[1], m[0], 2, hi_open=True)
        object.__setattr__(self, "mutation", (float(m[0]), float(m[1])))
        check_range("de.recombination", self.recombination, 0, 1)
        if self.strategy not in _DE_STRATEGIES:
            raise ConfigError("de.strategy", self.strategy, f"one of {', '.join(_DE_STRATEGIES)}")
        if self.init not in _DE_INITS:
            raise ConfigError("de.init", self.init, f"one of {', '.join(_DE_INITS)}")
        check_range("de.tol", self.tol, 0)
        check_handling("de", self)


class _BatchCache:
    """Evaluates batches through the context, remembering each row's (f, cv, G) by its bytes."""

    def __init__(self, ctx: RunContext) -> None:
        self.ctx = ctx
        self.store: dict[bytes, tuple[float, float, np.ndarray]] = {}

    def ensure(self, X: np.ndarray) -> None:
        keys = [x.tobytes() for x in X]
        todo = [i for i, k in enumerate(keys) if k not in self.store]
        # de-duplicate rows within the batch, keep first-seen order
        first: dict[bytes, int] = {}
        for i in todo:
            first.setdefault(keys[i], i)
        if not first:
            return
        rows = np.array([X[i] for i in first.values()])
        _, f, cv, G = self.ctx.evaluate_g(rows)
        for j, k in enumerate(first):
            self.store[k] = (float(f[j]), float(cv[j]), G[j])

    def get(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.ensure(X)
        vals = [self.store[x.tobytes()] for x in X]
        f = np.array([v[0] for v in vals])
        cv = np.array([v[1] for v in vals])
        G = np.array([v[2] for v in vals]).reshape(len(vals), self.ctx.n_con)
        return f, cv, G

    def clear(self) -> None:
        self.store.clear()


def _initial_population(ctx: RunContext, kind: str, pop: int) -> np.ndarray:
    """An initial DE population of ``pop`` rows in the box, drawn from ``ctx.rng``.

    Used with a warm start (scipy then takes the array as ``init``): Latin
    hypercube, Sobol, Halton (scipy.stats.qmc) or uniform random, as ``kind``.
    """
    from scipy.stats import qmc

    n = ctx.n_var
    if kind == "latinhypercube":
        u = qmc.LatinHypercube(d=n, rng=ctx.rng).random(pop)
    elif kind == "sobol":
        u = qmc.Sobol(d=n, rng=ctx.rng).random(pop)
    elif kind == "halton":
        u = qmc.Halton(d=n, rng=ctx.rng).random(pop)
    else:
        u = ctx.rng.random((pop, n))
    return ctx.xl + u * (ctx.xu - ctx.xl)


@register
class DifferentialEvolution(Optimizer):
    """scipy's differential evolution (vectorized, deferred updating)."""

    name = "de"
    Settings = DESettings
    checkpoint_mode = "replay"

    def run(self, ctx: RunContext, state: dict | None = None) -> Status | None:
        s = self.settings
        cache = _BatchCache(ctx)
        deb = s.constraint_handling is ConstraintHandling.DEB

        def objective(xT: np.ndarray) -> np.ndarray:
            X = np.atleast_2d(xT.T)
            if not constraints:
                cache.clear()
            f, cv, _ = cache.get(X)
            if deb:
                # infeasible rows only reach here in the initial population
                # when scipy has no constraints (n_con == 0): then cv is inf
                # exactly for failed evaluations, whose f is inf too.
                out = f
            else:
                out = penalty_fitness(f, cv, s.penalty)
            return out

        def violation(xT: np.ndarray) -> np.ndarray:
            X = np.atleast_2d(xT.T)
            if X.shape[0] > 1 or not cache.store:
                cache.clear()  # a new generation: forget the previous one
            _, cv, _ = cache.get(X)
            return cv.reshape(1, -1)

        constraints: tuple = ()
        if deb and ctx.n_con > 0:
            constraints = (so.NonlinearConstraint(violation, -np.inf, 0.0),)
        pop = s.popsize * ctx.n_var
        maxiter = ctx.remaining // pop + 2
        init: str | np.ndarray = s.init
        if ctx.x0 is not None:
            init = ctx.with_x0(_initial_population(ctx, s.init, pop))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            warnings.simplefilter("ignore", UserWarning)
            so.differential_evolution(
                objective,
                bounds=so.Bounds(ctx.xl, ctx.xu),
                strategy=s.strategy,
                maxiter=maxiter,
                popsize=s.popsize,
                tol=s.tol,
                atol=0.0,
                mutation=s.mutation,
                recombination=s.recombination,
                rng=ctx.rng,
                polish=False,
                init=init,
                updating="deferred",
                vectorized=True,
                constraints=constraints,
            )
        return Status.CONVERGED


# ---------------------------------------------------------------------------
# BLAS thread count
# ---------------------------------------------------------------------------

@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run the block with every BLAS of this process on one thread, then restore.

    scipy's SLSQP updates its BFGS factors with ``dtpmv`` (L D L' s, one call per
    iteration). The OpenBLAS 0.3.29 of scipy 1.16's wheels threads ``dtpmv`` at
    any size (later sources from n = 50 on, still reached by a large design
    vector), and its threaded no-transpose path (per-thread partial results,
    then added) rounds differently from the serial one: from n = 4 on, the
    product differs in its last bits between 1 and 2 threads. SLSQP's iterates,
    and the plan, then depended on OpenBLAS's thread count, i.e. on the number
    of CPUs in the affinity mask (``taskset``, containers, another host) and on
    ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS``. On one thread the arithmetic
    is the serial arithmetic on every machine; the problems here are far too
    small for BLAS threads to pay.

    threadpoolctl limits every BLAS loaded in the process (numpy's, scipy's,
    casadi's; any vendor, any platform) and restores the former counts.
    """
    with threadpool_limits(limits=1, user_api="blas"):
        yield


# ---------------------------------------------------------------------------
# SLSQP multistart
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class SLSQPSettings:
    """SLSQP multistart settings.

    Attributes
    ----------
    n_starts : int
        Maximum number of starts (0: as many as the budget allows), >= 0.
    maxiter : int
        SLSQP iterations per start, >= 1.
    ftol : float
        SLSQP's ``ftol``, > 0.
    fd_step : float
        Forward-difference step as a fraction of each variable's range, in (0, 0.1].
    gradients : {"auto", "fd"}
        "auto": if the problem offers a smooth reformulation with exact
        gradients (``problem.smooth_nlp()`` not None, e.g. the rigid bspline
        DLCC / min time), solve that; "fd": always forward differences on
        (F, G).
    exact_starts : int
        Starts of the exact-gradient mode (0: as many as the budget allows),
        >= 0. Each start converges in a few tens of iterations, so a handful
        suffices; ``n_starts``, if set, caps both modes.
    """

    n_starts: int = 0
    maxiter: int = 100
    ftol: float = 1e-9
    fd_step: float = 1e-7
    gradients: str = "auto"
    exact_starts: int = 5

    def __post_init__(self) -> None:
        check_range("slsqp.exact_starts", self.exact_starts, 0, integer=True)
        if self.gradients not in ("auto", "fd"):
            raise ConfigError("slsqp.gradients", self.gradients, "one of auto, fd")
        check_range("slsqp.n_starts", self.n_starts, 0, integer=True)
        check_range("slsqp.maxiter", self.maxiter, 1, integer=True)
        check_range("slsqp.ftol", self.ftol, 0, lo_open=True)
        check_range("slsqp.fd_step", self.fd_step, 0, 0.1, lo_open=True)


@register
class SLSQPMultistart(Optimizer):
    """``scipy.optimize.minimize(method='SLSQP')`` from random starts until the budget is used."""

    name = "slsqp"
    Settings = SLSQPSettings
    checkpoint_mode = "replay"

    def run(self, ctx: RunContext, state: dict | None = None) -> Status | None:
        with single_threaded_blas():          # SLSQP's dtpmv: see single_threaded_blas
            return self._run(ctx)

    def _run(self, ctx: RunContext) -> Status | None:
        s = self.settings
        build = getattr(ctx.problem, "smooth_nlp", None) if s.gradients == "auto" else None
        nlp = build() if callable(build) else None
        if nlp is not None:
            return self._run_smooth(ctx, nlp)
        cache = _BatchCache(ctx)
        width = ctx.xu - ctx.xl
        n = ctx.n_var
        nc = ctx.n_con

        def point(x: np.ndarray) -> tuple[float, np.ndarray]:
            f, _, G = cache.get(np.asarray(x, dtype=float).reshape(1, n))
            return float(f[0]), G[0]

        def gradients(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            x = np.asarray(x, dtype=float)
            h = s.fd_step * width
            h = np.where(x + h > ctx.xu, -h, h)
            P = np.repeat(x[None, :], n, axis=0) + np.diag(h)
            cache.ensure(np.vstack([x[None, :], P]))
            f0, _, G0 = cache.get(x[None, :])
            fp, _, Gp = cache.get(P)
            df = (fp - f0[0]) / h
            dG = (Gp - G0[0]).T / h  # (n_con, n)
            return df, dG

        cons = []
        if nc:
            cons.append(
                {
                    "type": "ineq",
                    "fun": lambda x: -point(x)[1],
                    "jac": lambda x: -gradients(x)[1],
                }
            )
        starts = 0
        warm = [] if ctx.x0 is None else list(ctx.x0)
        while not ctx.should_stop() and (s.n_starts == 0 or starts < s.n_starts):
            x0 = ctx.xl + ctx.rng.random(n) * width
            if starts < len(warm):
                x0 = warm[starts]
            starts += 1
            ctx.nit += 1
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                try:
                    so.minimize(
                        lambda x: point(x)[0],
                        x0,
                        jac=lambda x: gradients(x)[0],
                        method="SLSQP",
                        bounds=so.Bounds(ctx.xl, ctx.xu),
                        constraints=cons,
                        options={"maxiter": s.maxiter, "ftol": s.ftol},
                    )
                except (ValueError, FloatingPointError, np.linalg.LinAlgError):
                    # non-finite values from a failed evaluation end this start only
                    pass
            cache.clear()
        return Status.CONVERGED

    def _run_smooth(self, ctx: RunContext, nlp) -> Status | None:
        """SLSQP on the problem's smooth NLP with exact gradients, from each start.

        The NLP (``nlp.lower/upper``, ``objective(y)``, ``constraints(y)`` with
        ``c >= 0``, ``lift(x)``, ``design(y)``, ``refine(y)`` -> True if it
        added samples and wants another solve, ``reset()`` back to its initial
        samples) is solved by SLSQP; the start and
        every iterate's design vector are evaluated by the problem itself
        (``ctx.evaluate``), so the budget counts those evaluations and the best
        point is the problem's own verdict, not the NLP's. Optional: an NLP with
        ``evaluate_iterates = False`` has only the start and each solve's result
        evaluated (expensive evaluations), and ``constraint_values(y)`` gives the
        values without the Jacobian (used for SLSQP's function values).
        """
        s = self.settings
        width = ctx.xu - ctx.xl
        warm = [] if ctx.x0 is None else list(ctx.x0)
        values = getattr(nlp, "constraint_values", None) or (lambda y: nlp.constraints(y)[0])
        cons = [{"type": "ineq", "fun": values, "jac": lambda y: nlp.constraints(y)[1]}]
        each = getattr(nlp, "evaluate_iterates", True)
        caps = [k for k in (s.n_starts, s.exact_starts) if k > 0]
        limit = min(caps) if caps else 0
        starts = 0
        while not ctx.should_stop() and (limit == 0 or starts < limit):
            x0 = ctx.xl + ctx.rng.random(ctx.n_var) * width
            if starts < len(warm):
                x0 = warm[starts]
            starts += 1
            ctx.nit += 1
            ctx.evaluate(x0[None])
            y0 = nlp.lift(x0)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                try:
                    for _ in range(4):          # exchange rounds (nlp.refine adds samples)
                        res = so.minimize(
                            lambda y: nlp.objective(y)[0], y0,
                            jac=lambda y: nlp.objective(y)[1], method="SLSQP",
                            bounds=so.Bounds(nlp.lower, nlp.upper), constraints=cons,
                            callback=(lambda y: ctx.evaluate(nlp.design(y)[None])) if each
                            else None,
                            options={"maxiter": s.maxiter, "ftol": s.ftol})
                        ctx.evaluate(nlp.design(res.x)[None])
                        y0 = res.x
                        if not nlp.refine(res.x):
                            break
                except (ValueError, FloatingPointError, np.linalg.LinAlgError):
                    pass
            nlp.reset()
        return Status.CONVERGED
