"""Default warm starts of a free-form profile family (issue 20, part 2).

The free-form family (``bspline``) has a wide joint-space box (offsets of up to half a
turn), in which random starts rarely find the basin of the best motions: those fold
the elbow far off the straight line. :func:`free_form_starts` gives the optimizer
design vectors in or near that basin, each as a least-squares fit
(:meth:`flexarm.profiles.BSpline.fit`) or an exact refinement
(:meth:`flexarm.profiles.BSpline.refine`) of a motion computed on the rigid arm:

``quintic``
    d = 0: the quintic rest-to-rest motion along the joint-space segment.
``bound``
    The rigid optimal-control bound's motion (the objective's ``rigid_surrogate``,
    :data:`BOUND_INTERVALS` intervals: the fit of a K <= 25 spline does not need the
    bound's default 200), from the provider registered by the composition root
    (:data:`START_PROVIDERS`, :mod:`flexarm.providers`, :mod:`flexarm.bound.starts`).
``continuation``
    K-continuation by knot insertion: the rigid optimum of the same family at the
    largest K' < K whose space this one contains (:meth:`BSpline.coarser`), itself
    planned with these starts, refined exactly to K. So the value of nested K is
    monotone whenever the coarse optimum is a start.
``rigid``
    On a flexible model: the rigid optimum of the same family at the same K.
``trapezoid``
    The fit of the trapezoid optimum: on the rigid model the rigid one (HS,
    :data:`TRAPEZOID_BUDGET` evaluations); on a flexible model the trapezoid's default
    plan on the same model and objective (DE, its multi-fidelity pipeline: minutes). Not
    a default: on paper-table3's rigid DLCC it costs more than the bspline plan and starts
    19 % below the bound, far below the bound's own fit. On a settled flexible problem
    (table3-physical) it is the start that works: docs/bspline.md.

:data:`DEFAULT_STARTS` lists the defaults per model class. A start that cannot be made
(the task infeasible for the surrogate, IPOPT failing) is skipped and recorded.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from flexarm.errors import ConfigError, FlexarmError
from flexarm.providers import START_PROVIDERS as _PROVIDERS

from .problems import objective_spec

__all__ = ["BOUND_INTERVALS", "DEFAULT_STARTS", "START_KINDS", "START_PROVIDERS",
           "TRAPEZOID_BUDGET", "free_form_starts", "register_start", "resolve_starts",
           "surrogate_inputs"]

log = logging.getLogger(__name__)

START_KINDS = ("quintic", "bound", "continuation", "rigid", "trapezoid")
"""Every kind of start, in the order they are given to the optimizer."""

DEFAULT_STARTS = {"rigid": ("quintic", "bound", "continuation"),
                  "flexible": ("quintic", "bound", "rigid")}
"""The default starts (``starts="auto"``) per model class."""

BOUND_INTERVALS = 50
"""Intervals of the bound's transcription for a start. On paper-table3 DLCC it gives
the same m* as 200 intervals to 1e-9 relative (8.41904 kg) in less than half the time."""

TRAPEZOID_BUDGET = 1000
"""Evaluations of the rigid trapezoid plan of the ``trapezoid`` start."""


def resolve_starts(starts: str | Sequence[str], profile, kind: str) -> tuple[str, ...]:
    """The start kinds of a ``starts`` setting.

    Parameters
    ----------
    starts : "auto", "none" or sequence of str
        "auto": :data:`DEFAULT_STARTS` for a free-form family (every optimizer: in
        the wide joint-space box even a global one rarely finds the good basin, or
        a feasible point, on a small budget), none otherwise; a comma-separated
        string or a sequence of :data:`START_KINDS`.
    profile : Profile
    kind : str
        Model kind ("rigid", "small", "large").

    Returns
    -------
    tuple of str
        In :data:`START_KINDS` order, without duplicates.
    """
    free = bool(getattr(profile, "free_form", False))
    if isinstance(starts, str):
        if starts == "auto":
            if not free:
                return ()
            return DEFAULT_STARTS["rigid" if kind == "rigid" else "flexible"]
        if starts in ("none", ""):
            return ()
        starts = [s.strip() for s in starts.split(",")]
    names = list(starts)
    bad = [s for s in names if s not in START_KINDS]
    if bad:
        raise ConfigError("--starts", ",".join(map(str, names)),
                          "must be auto, none or a comma-separated list of "
                          + ", ".join(START_KINDS))
    if names and not free:
        raise ConfigError("--starts", ",".join(names),
                          f"applies to a free-form profile only (bspline), not "
                          f"{type(profile).__name__.lower()}")
    if "rigid" in names and kind == "rigid":
        raise ConfigError("--starts", ",".join(names),
                          "'rigid' is a start of a flexible model (on the rigid model it is "
                          "the plan itself)")
    return tuple(k for k in START_KINDS if k in names)


def _rigid(scenario):
    return dataclasses.replace(scenario, model=dataclasses.replace(scenario.model, kind="rigid"))


def _surrogate_inputs(problem) -> dict[str, float | None]:
    fixes = problem.spec.fixes
    return {"duration": problem.duration if "duration" in fixes else None,
            "payload": problem.payload if "payload" in fixes else None}


#: Providers of starts made outside the planning layer, by kind:
#: ``provider(problem) -> x`` (a design vector of the problem's profile), the registry of
#: :mod:`flexarm.providers`. The composition root (``flexarm/__init__.py``) registers
#: "bound" (:func:`flexarm.bound.starts.bound_start`): the planning layer sits below the
#: bound (which re-checks with its margins), so it is handed the provider rather than
#: importing it.
START_PROVIDERS: dict[str, Callable[[Any], np.ndarray]] = _PROVIDERS


def register_start(kind: str, provider: Callable[[Any], np.ndarray]) -> None:
    """Register ``provider(problem) -> x`` for the start ``kind`` (one of
    :data:`START_KINDS`)."""
    if kind not in START_KINDS:
        raise ValueError(f"start kind {kind!r} not in {START_KINDS}")
    START_PROVIDERS[kind] = provider


def surrogate_inputs(problem) -> dict[str, float | None]:
    """(duration, payload) of the rigid surrogate of ``problem``'s objective: the
    problem's fixed values, None for what the surrogate finds itself."""
    inputs = _surrogate_inputs(problem)
    for name in objective_spec(problem.spec.surrogate).finds:
        inputs[name] = None
    return inputs


def _bound_start(problem) -> np.ndarray:
    provider = START_PROVIDERS.get("bound")
    if provider is None:
        raise FlexarmError("no provider of the bound start is registered "
                           "(flexarm.providers.START_PROVIDERS)")
    return provider(problem)


def _plan_start(problem, plan: Callable[..., Any], seed: int, profile: str, *,
                same_model: bool = False, **kw) -> np.ndarray:
    """The optimum of a plan, as a design vector of this K: on the rigid model with the
    surrogate objective, or (``same_model``) on the problem's own model and objective."""
    if same_model:
        inputs = {k: getattr(problem, k) for k in ("duration", "payload")
                  if k in problem.spec.fixes}
        res = plan(problem.scenario, problem.spec.name, profile, seed=seed, **inputs, **kw)
    else:
        res = plan(_rigid(problem.scenario), problem.spec.surrogate, profile, seed=seed,
                   **_surrogate_inputs(problem), **kw)
    if not res.feasible:
        raise FlexarmError("no feasible motion")
    if profile == "bspline":
        return np.asarray(res.x, float)
    t, q = res.trajectory.t, res.trajectory.q
    keep = t <= res.duration * (1 + 1e-12)            # the motion, not a hold after it
    return problem.profile.fit(t[keep] / res.duration, q[keep], problem.q0, problem.q1)


def free_form_starts(problem, kinds: Sequence[str], plan: Callable[..., Any], *,
                     seed: int = 0) -> tuple[np.ndarray, list[dict]]:
    """Warm starts of a free-form family's problem (module docstring).

    Parameters
    ----------
    problem : PlanningProblem
        Its profile is free-form (``fit``, ``refine``, ``coarser``).
    kinds : sequence of str
        From :func:`resolve_starts`.
    plan : callable
        :func:`flexarm.planning.plan` (passed in: this module sits below it).
    seed : int
        Seed of the nested plans.

    Returns
    -------
    X0 : array, shape (k, n_params)
        The starts that could be made, in ``kinds`` order (k may be 0).
    record : list of dict
        Per kind: ``kind``, ``ok``, ``wall_s`` and ``error`` (if skipped).
    """
    prof = problem.profile
    opts = {"smooth_ends": bool(prof.smooth_ends)}
    out, record = [], []
    for kind in kinds:
        t0 = time.perf_counter()
        try:
            if kind == "quintic":
                x = np.zeros(prof.n_params)
            elif kind == "bound":
                x = _bound_start(problem)
            elif kind == "continuation":
                K2 = prof.coarser()
                if K2 is None:
                    raise FlexarmError(f"K = {prof.control_points} has no coarser nested K")
                # the default plan at K' (its own starts and settings), so that its value is
                # that of `flexarm plan --control-points K'` and nested K are monotone
                xc = _plan_start(problem, plan, seed, "bspline", control_points=K2,
                                 optimizer="slsqp", **opts)
                coarse = dataclasses.replace(prof, control_points=K2)
                x = coarse.refine(xc, control_points=int(prof.control_points))[1][0]
            elif kind == "rigid":
                x = _plan_start(problem, plan, seed, "bspline",
                                control_points=int(prof.control_points), optimizer="slsqp",
                                **opts)
            elif kind == "trapezoid" and problem.scenario.model.kind == "rigid":
                x = _plan_start(problem, plan, seed, "trapezoid", optimizer="hs",
                                budget=TRAPEZOID_BUDGET)
            elif kind == "trapezoid":          # the flexible trapezoid optimum, same model
                x = _plan_start(problem, plan, seed, "trapezoid", same_model=True,
                                optimizer="de")
            else:                                       # pragma: no cover (resolve_starts)
                raise ConfigError("--starts", kind, "unknown start")
        except (FlexarmError, np.linalg.LinAlgError) as exc:
            log.info("start %s skipped: %s", kind, exc)
            record.append({"kind": kind, "ok": False, "wall_s": time.perf_counter() - t0,
                           "error": str(exc)})
            continue
        out.append(np.asarray(x, float).reshape(-1))
        record.append({"kind": kind, "ok": True, "wall_s": time.perf_counter() - t0})
    X0 = np.vstack(out) if out else np.zeros((0, prof.n_params))
    return X0, record
