"""Peer check against mealpy's Harmony Search at an equal evaluation budget.

mealpy's ``HS.OriginalHS`` is run with the paper's HMS = 10 (pop_size),
HMCR = 0.75 (c_r) and PAR = 0.25 (pa_r) and ``epoch = budget / 10 - 1``
(10 initial plus 10 per epoch evaluations = budget).  Our improved HS (IHS,
defaults: HMS 10, HMCR 0.75, PAR 0.25 -> 0.99, bw 0.05 -> 1e-4 of the range)
must not be worse in median.  "Not worse" is ``ours <= theirs`` or, where
both medians are below 1e-6 (both at the optimum to plotting accuracy, e.g.
sphere), a tie.  The medians of our classic HS (paper preset) are computed
and logged as well in the slow check; see the module's report for the figures.

The full check (20 seeds, 2-D and 5-D) is marked slow; the default suite runs
the 2-D functions with 20 seeds at a reduced budget of 1000.
"""

import logging

import numpy as np
import pytest

from flexarm.optim import minimize
from flexarm.optim.testfunctions import Rastrigin, Rosenbrock, Sphere

mealpy = pytest.importorskip("mealpy")

log = logging.getLogger(__name__)
SOLVED = 1e-6


def _mealpy_hs(problem, budget, seed):
    def f(x):
        return float(problem.evaluate(np.asarray(x)[None, :])[0][0])

    spec = {
        "obj_func": f,
        "bounds": mealpy.FloatVar(lb=problem.xl.tolist(), ub=problem.xu.tolist()),
        "minmax": "min",
        "log_to": None,
    }
    model = mealpy.HS.OriginalHS(epoch=budget // 10 - 1, pop_size=10, c_r=0.75, pa_r=0.25)
    return float(model.solve(spec, seed=seed).target.fitness)


def _medians(problem, budget, seeds, with_hs=True):
    theirs = np.median([_mealpy_hs(problem, budget, s) for s in seeds])
    ihs = np.median([minimize(problem, "ihs", budget, seed=s).fun for s in seeds])
    hs = (
        np.median([minimize(problem, "hs", budget, seed=s).fun for s in seeds])
        if with_hs
        else np.nan
    )
    log.info(
        "%s n=%d budget=%d: mealpy %.3g, ihs %.3g, hs %.3g",
        type(problem).__name__,
        problem.n_var,
        budget,
        theirs,
        ihs,
        hs,
    )
    return theirs, ihs, hs


def _not_worse(ours, theirs):
    return ours <= theirs or (ours < SOLVED and theirs < SOLVED)


@pytest.mark.parametrize("problem", [Sphere(2), Rosenbrock(2), Rastrigin(2)], ids=repr)
def test_ihs_not_worse_than_mealpy_reduced(problem):
    theirs, ihs, _ = _medians(problem, 1000, range(20), with_hs=False)
    assert _not_worse(ihs, theirs), (ihs, theirs)


@pytest.mark.slow
@pytest.mark.parametrize(
    "problem",
    [Sphere(2), Rosenbrock(2), Rastrigin(2), Sphere(5), Rosenbrock(5), Rastrigin(5)],
    ids=repr,
)
def test_ihs_not_worse_than_mealpy_full(problem):
    theirs, ihs, _ = _medians(problem, 3000, range(20))
    assert _not_worse(ihs, theirs), (ihs, theirs)
