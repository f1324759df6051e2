"""Known optima of standard functions reached within stated budgets.

Budgets and tolerances (all seeds must pass, seeds 0-2):

==================  ====================================  =======  ==========
function            optimizer                              budget   f - f* <
==================  ====================================  =======  ==========
sphere 2-D          HS, paper preset (bw = 0.001)           3 000   1e-6
rastrigin 2-D       HS, paper preset                        3 000   1e-4
sphere 10-D         HS hmcr .95, par .3, batch 10          10 000   1e-4
rastrigin 5-D       HS hmcr .95, par .3, batch 10          10 000   1e-3
rosenbrock 2-D      IHS defaults                            5 000   0.1
rosenbrock 5, 10-D  SLSQP multistart                        5 000   1e-5
g06 (Deb)           DE (Deb via total-violation)            5 000   1e-4 |f*|
g06 (Deb)           IHS defaults                           10 000   2e-2 |f*|
pressure vessel     SLSQP multistart                        3 000   1e-4 |f*|
pressure vessel     DE (Deb)                               20 000   2e-6 |f*|
==================  ====================================  =======  ==========

Harmony Search with fixed bandwidth is known to be weak on the curved valley
of Rosenbrock's function; at 20 000 evaluations HS/IHS get within 0.2-0.7 of
f* = 0 in 5-D (see the slow test), which is why the 5- and 10-D Rosenbrock
optimum is checked with the gradient-based reference.
"""

import numpy as np
import pytest

from flexarm.optim import get_optimizer, minimize
from flexarm.optim.testfunctions import G06, PressureVessel, Rastrigin, Rosenbrock, Sphere

SEEDS = (0, 1, 2)
BENCH = {"hmcr": 0.95, "par": 0.3, "bw": 0.001, "batch_size": 10}


def _errors(problem, name, budget, seeds=SEEDS, **settings):
    opt = get_optimizer(name, **settings)
    res = [minimize(problem, opt, budget, seed=s) for s in seeds]
    assert all(r.feasible for r in res)
    return np.array([r.fun - problem.f_opt for r in res]), res


@pytest.mark.parametrize(
    ("problem", "name", "settings", "budget", "tol"),
    [
        (Sphere(2), "hs", {}, 3000, 1e-6),
        (Rastrigin(2), "hs", {}, 3000, 1e-4),
        (Sphere(10), "hs", BENCH, 10_000, 1e-4),
        (Rastrigin(5), "hs", BENCH, 10_000, 1e-3),
        (Rosenbrock(2), "ihs", {}, 5000, 0.1),
        (Rosenbrock(5), "slsqp", {}, 5000, 1e-5),
        (Rosenbrock(10), "slsqp", {}, 5000, 1e-5),
    ],
    ids=lambda v: type(v).__name__ + str(getattr(v, "n", "")) if hasattr(v, "evaluate") else None,
)
def test_unconstrained_optimum(problem, name, settings, budget, tol):
    err, res = _errors(problem, name, budget, **settings)
    assert np.all(err >= -1e-12)
    assert np.all(err < tol), err
    assert all(r.nfev == budget for r in res)


@pytest.mark.parametrize(
    ("problem", "name", "budget", "rtol"),
    [
        (G06(), "de", 5000, 1e-4),
        (G06(), "ihs", 10_000, 2e-2),
        (PressureVessel(), "slsqp", 3000, 1e-4),
        (PressureVessel(), "de", 20_000, 2e-6),
    ],
    ids=["g06-de", "g06-ihs", "pv-slsqp", "pv-de"],
)
def test_constrained_optimum_with_deb_rules(problem, name, budget, rtol):
    err, res = _errors(problem, name, budget)
    # never better than the known optimum beyond rounding of the feasibility test
    assert np.all(err > -1e-6 * abs(problem.f_opt))
    assert np.all(err < rtol * abs(problem.f_opt)), err
    for r in res:
        assert r.cv == 0.0


def test_penalty_method_also_reaches_g06():
    err, _ = _errors(G06(), "de", 5000, constraint_handling="penalty", penalty=1e6)
    assert np.all(np.abs(err) < 1e-3 * abs(G06.f_opt)), err


@pytest.mark.slow
def test_hs_paper_preset_g06_full_budget():
    # the paper preset (HMCR 0.75, PAR 0.25, bw 0.001) within 1.2 % at 20 000 evaluations
    err, _ = _errors(G06(), "hs", 20_000, seeds=range(5))
    assert np.all(err < 1.2e-2 * abs(G06.f_opt)), err


@pytest.mark.slow
def test_hs_rosenbrock_5d_full_budget():
    err, _ = _errors(Rosenbrock(5), "ihs", 20_000, seeds=range(5), hmcr=0.95)
    assert np.all(err < 0.5), err
