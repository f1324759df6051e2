"""The gradient route of a flexible free-form plan (issue 20, part 3).

A DLCC plan of a profile affine in its design vector (``bspline``)
on a flexible model is, by default, SLSQP on the flexible epigraph NLP with exact
gradients (:mod:`.flexible_nlp`, forward sensitivities of the integrator) on the
full model, from the fit of the rigid optimal-control bound's motion
(:mod:`.starts`), instead of the multi-fidelity pipeline (DE screening, local
searches without gradients; :mod:`.multifidelity`). Measured on paper-table3, large
model, K = 8 (``bench/bench_flexible_gradient.py``, docs/bspline.md): 8.3523 kg in
54 s against the pipeline's 8.2299 kg in ~300 s.

It applies when :func:`gradient_route` says so: ``fidelity="auto"`` and the
optimizer "slsqp" or the default "de" without settings; ``fidelity="multi"`` keeps
the pipeline, ``fidelity="full"`` with another optimizer runs that optimizer.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ROUTE_SETTINGS", "ROUTE_STARTS", "gradient_route", "order_starts"]

#: Default starts of the gradient route: the quintic and the fit of the rigid bound's
#: motion, the better one (:func:`order_starts`) first. The rigid optimum ("rigid",
#: ~10 s more) reaches the same optimum as the bound's fit on the bench problem
#: (8.35239 vs 8.35229 kg); on a short settled min-time problem the quintic is the
#: better start.
ROUTE_STARTS = ("quintic", "bound")

#: SLSQP settings of the route: one start, and ``ftol`` (on the mass, kg) that ends a
#: start once an iteration gains less: the last iterations of the bench problem
#: gained 1e-5 kg each, at one sensitivity simulation (~1.2 s) per iteration.
ROUTE_SETTINGS = {"exact_starts": 1, "ftol": 1e-5}


def gradient_route(problem, optimizer: str, fidelity: str, optimizer_settings: dict | None
                   ) -> bool:
    """True if :func:`~.api.plan` takes the gradient route (module docstring)."""
    if fidelity != "auto" or problem.kind == "rigid":
        return False
    if not (optimizer == "slsqp" or (optimizer == "de" and not optimizer_settings)):
        return False
    if problem.objective != "dlcc" or not problem.profile.free_form:
        return False
    if problem.scenario.task.compensate == "static":
        return False
    return problem.smooth_nlp() is not None


def order_starts(problem, X0: np.ndarray) -> np.ndarray:
    """The start designs (k, n) sorted by the problem's value, the best first.

    One problem evaluation each (the flexible root search); an infeasible start goes last.
    """
    F = np.array([problem.solve(x)[0] for x in X0], dtype=float)
    key = -F if problem.objective == "dlcc" else F
    key = np.where(np.isfinite(key), key, np.inf)
    return X0[np.argsort(key, kind="stable")]
