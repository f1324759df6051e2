"""Robust plans: every constraint on every model of a set of model errors (``--robust``).

A :class:`ModelSet` holds relative ranges ``KEY=LO:HI`` of numeric config keys
(:mod:`flexarm.perturb`; ``links.stiffness`` ties E and G). Its models are the
nominal one, the 2^k corners of the box and ``samples`` scrambled Sobol points
inside it (:class:`scipy.stats.qmc.Sobol`, seeded from a
:class:`numpy.random.Generator`).

:class:`RobustProblem` wraps one problem of the objective per model (built by
:func:`flexarm.planning.api.make` on each scaled scenario) behind the problem
interface the optimizers see:

* ``G = max_i G_i`` row-wise: a design is feasible only if it is on every model;
* ``F = max_i F_i``: the worst model's objective (F is minimized: for DLCC,
  F = -m*, so the value is the smallest m* over the models, the payload every
  model carries; for min-effort the largest peak torque...). A ``payload.mass``
  factor f on a DLCC model means that model carries f m when the nominal payload
  is m, so its m* counts as m*_i / f.

The optimum is then re-checked (:meth:`RobustProblem.candidate`) on every model
at the robust value (T and the payload of each model), and ``info["robust"]``
reports, per constraint, the worst margin over the models and the model it came
from. A plan is feasible only if every model meets every constraint there.

Not supported yet (a ConfigError, never a silent non-robust answer): the
multi-fidelity pipeline (flexible dlcc and min-time: give ``fidelity="full"``),
the exact-gradient SLSQP path (SLSQP runs on finite differences of the robust
problem instead), ``--resume``, and the objectives whose value is a time
(min-time, min-settled-time: T* per model is searched, but the robust T is not
verified to be feasible on every model when the feasible set in T is not an
interval, so they are refused).
"""

from __future__ import annotations

import copy
import itertools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexarm.arm import Scenario
from flexarm.errors import ConfigError
from flexarm.perturb import FactorRange, check_keys, scaled

__all__ = ["MAX_KEYS", "SUPPORTED", "ModelSet", "RobustProblem", "build", "summary_line"]

MAX_KEYS = 8
"""Largest number of ranges (2^8 = 256 corners)."""

SUPPORTED = ("dlcc", "min-effort", "min-residual")
"""Objectives planned robustly (the others raise a ConfigError)."""


@dataclass(frozen=True)
class ModelSet:
    """Relative model errors: ranges, extra Sobol samples and their seed.

    Attributes
    ----------
    ranges : tuple of FactorRange
    samples : int
        Sobol points inside the box, besides the nominal model and the corners.
    seed : int
        Seed of the Generator that scrambles the Sobol sequence.
    """

    ranges: tuple[FactorRange, ...]
    samples: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "ranges", tuple(self.ranges))
        if not self.ranges:
            raise ConfigError("--robust", None, "give at least one KEY=LO:HI")
        keys = [r.key for r in self.ranges]
        dup = sorted({k for k in keys if keys.count(k) > 1})
        if dup:
            raise ConfigError("--robust", dup[0], "is given twice")
        if len(keys) > MAX_KEYS:
            raise ConfigError("--robust", keys, f"at most {MAX_KEYS} ranges (2^k corners)")
        if isinstance(self.samples, bool) or not isinstance(self.samples, (int, np.integer)) \
                or not 0 <= self.samples <= 4096:
            raise ConfigError("--robust-samples", self.samples, "must be an integer in "
                              "[0, 4096]")

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(r.key for r in self.ranges)

    def factors(self) -> list[dict[str, float]]:
        """The models as ``{key: factor}``: nominal, the corners, the Sobol points."""
        out = [{k: 1.0 for k in self.keys}]
        for corner in itertools.product(*[sorted({r.lo, r.hi}) for r in self.ranges]):
            f = dict(zip(self.keys, map(float, corner), strict=True))
            if f not in out:
                out.append(f)
        if self.samples:
            from scipy.stats import qmc

            sob = qmc.Sobol(d=len(self.ranges), scramble=True,
                            seed=np.random.default_rng(self.seed))
            with warnings.catch_warnings():      # N need not be a power of 2
                warnings.simplefilter("ignore", UserWarning)
                u = sob.random(self.samples)
            lo = np.array([r.lo for r in self.ranges])
            hi = np.array([r.hi for r in self.ranges])
            for row in lo + u * (hi - lo):
                out.append(dict(zip(self.keys, map(float, row), strict=True)))
        return out

    @classmethod
    def from_options(cls, texts, samples: int | None, seed: int) -> ModelSet | None:
        """The set of ``--robust KEY=LO:HI`` (repeatable) and ``--robust-samples N``, or
        None without ranges."""
        texts = tuple(texts or ())
        if not texts:
            if samples:
                raise ConfigError("--robust-samples", samples, "needs --robust KEY=LO:HI")
            return None
        return cls(tuple(FactorRange.parse(t, "--robust") for t in texts),
                   int(samples or 0), int(seed))

    def to_dict(self) -> dict[str, Any]:
        return {"ranges": [r.to_dict() for r in self.ranges], "samples": int(self.samples),
                "seed": int(self.seed), "models": self.factors()}


def _payload_factor(f: dict[str, float]) -> float:
    return float(f.get("payload.mass", 1.0))


@dataclass
class RobustProblem:
    """The problems of one objective on every model of a :class:`ModelSet`, as one problem.

    Other attributes (``profile``, ``spec``, ``repair``, ``value_of``...) are the
    nominal problem's.

    Attributes
    ----------
    nominal : PlanningProblem
    problems : list of PlanningProblem
        One per model, ``problems[0]`` the nominal one.
    models : ModelSet
    factors : list of dict
        ``models.factors()``.
    payload : float or None
        The fixed payload the objective was given (scaled per model by payload.mass).
    """

    nominal: Any
    problems: list
    models: ModelSet
    factors: list = field(default_factory=list)

    def __getattr__(self, name: str):
        if name.startswith("__") or "nominal" not in self.__dict__:
            raise AttributeError(name)
        return getattr(self.__dict__["nominal"], name)

    # -- the optimizer's view -------------------------------------------------------
    @property
    def n_sim(self) -> int:
        """Simulations over every model."""
        return int(sum(pb.n_sim for pb in self.problems))

    def _dlcc(self) -> bool:
        return self.nominal.spec.name == "dlcc"

    def _scale_F(self, F: np.ndarray, i: int) -> np.ndarray:
        f = _payload_factor(self.factors[i])
        return F / f if self._dlcc() and f != 1.0 else F

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """F (B,) = max_i F_i and G (B, n_con) = max_i G_i over the models."""
        F = G = None
        for i, pb in enumerate(self.problems):
            Fi, Gi = pb.evaluate(X)
            Fi = self._scale_F(np.asarray(Fi, float), i)
            F = Fi if F is None else np.maximum(F, Fi)
            G = Gi if G is None else np.maximum(G, Gi)
        return F, G

    def smooth_nlp(self):
        """None: the exact-gradient NLP is the nominal model's, not the robust problem's."""
        return None

    def solve(self, x: np.ndarray) -> tuple[float, float, float, dict]:
        """(value, T, payload, info) of the worst model (value in the natural sign)."""
        sols = [pb.solve(x) for pb in self.problems]
        vals = []
        for i, (v, *_rest) in enumerate(sols):
            f = _payload_factor(self.factors[i])
            vals.append(v / f if self._dlcc() else v)
        vals = np.array(vals, float)
        sense = self.nominal.spec.sense
        bad = ~np.isfinite(vals)
        if np.any(bad):
            k = int(np.argmax(bad))
        else:
            k = int(np.argmin(vals) if sense == "max" else np.argmax(vals))
        value, T, mass, info = sols[k]
        if self._dlcc():
            value = vals[k]
            mass = vals[k]
        info = dict(info, robust_worst_model=k)
        return float(value), float(T), float(mass), info

    # -- the optimum, checked on every model -------------------------------------------
    def candidate(self, x: np.ndarray):
        """The nominal model's candidate at the robust value, margins worst over the models.

        Every model is simulated at the robust operating point (T; the payload times the
        model's payload.mass factor for DLCC, its own payload for the others).
        """
        from .base import Candidate

        x = self.nominal.repair(np.asarray(x, float))[0]
        value, T, mass, info = self.solve(x)
        if not (math.isfinite(T) and T > 0):
            T = self.nominal.duration
        if not math.isfinite(mass):
            mass = 0.0
        cands = []
        for i, pb in enumerate(self.problems):
            mi = mass * _payload_factor(self.factors[i]) if self._dlcc() else pb.payload
            at = copy.copy(pb)
            at.solve = (lambda _x, _v=value, _T=T, _m=mi:         # noqa: E731
                        (_v, _T, _m, {}))
            cands.append(at.candidate(x))
            pb.n_sim = at.n_sim
        names = [mg.name for mg in cands[0].margins] if cands[0].margins else \
            list(self.nominal.con_names)
        worst: dict[str, dict] = {}
        margins = []
        for j, name in enumerate(names):
            best = None
            for i, c in enumerate(cands):
                if j >= len(c.margins):
                    continue
                mg = c.margins[j]
                if best is None or mg.value < best[1].value:
                    best = (i, mg)
            if best is None:
                continue
            i, mg = best
            margins.append(mg)
            worst[name] = {"value": float(mg.value), "model": i, "factors": self.factors[i]}
        failed = [i for i, c in enumerate(cands) if not c.margins]
        feasible = (not failed and math.isfinite(value)
                    and all(c.feasible for c in cands))
        nom = cands[0]
        rec = {"models": self.factors, "samples": self.models.samples,
               "seed": self.models.seed, "worst_margins": worst,
               "infeasible_models": [i for i, c in enumerate(cands) if not c.feasible],
               "failed_models": failed,
               "value_per_model": [float(v) for v in self._values(x)],
               "worst_model": info.get("robust_worst_model"), "n_models": len(self.problems)}
        info_out = dict(nom.info, robust=rec)
        return Candidate(x=x, value=float(value), feasible=bool(feasible), duration=float(T),
                         payload=float(mass), margins=tuple(margins) if margins else (),
                         trajectory=nom.trajectory, response=nom.response, info=info_out)

    def _values(self, x) -> list[float]:
        out = []
        for i, pb in enumerate(self.problems):
            v = pb.solve(x)[0]
            f = _payload_factor(self.factors[i])
            out.append(v / f if self._dlcc() else v)
        return out


def build(make, scenario: Scenario, objective: str, profile: str, models: ModelSet, *,
          payload: float | None = None, tip_inertia=None, make_options: dict | None = None,
          **profile_options: Any) -> RobustProblem:
    """A :class:`RobustProblem`: ``make(scaled scenario, objective, profile, ...)`` per model.

    Parameters
    ----------
    make : callable
        :func:`flexarm.planning.api.make` (passed in: no import circle).
    payload : float, optional
        Fixed payload of min-effort / min-residual (times each model's payload.mass).
    tip_inertia : TipInertia, optional
        Its constant is scaled by each model's payload.inertia factor.
    make_options : dict, optional
        The other keyword arguments of ``make``.
    **profile_options
        Of the profile family (a shaper's tuning resolved on the nominal scenario).
    """
    from dataclasses import replace

    if objective not in SUPPORTED:
        raise ConfigError("--robust", list(models.keys), f"is not supported yet with "
                          f"--objective {objective} (supported: {', '.join(SUPPORTED)})")
    check_keys(scenario, models.keys, "--robust")
    from flexarm import shaping

    # a shaper keeps the tuning of the nominal model on every model of the set
    profile_options = shaping.resolve_options(scenario, profile_options)
    factors = models.factors()
    problems = []
    for f in factors:
        sc = scaled(scenario, {k: v for k, v in f.items() if v != 1.0}, "--robust")
        ti = tip_inertia
        if ti is not None and "payload.inertia" in f:
            ti = replace(ti, constant=ti.constant * f["payload.inertia"])
        pl = None if payload is None else payload * f.get("payload.mass", 1.0)
        problems.append(make(sc, objective, profile, payload=pl, tip_inertia=ti,
                             **(make_options or {}), **profile_options))
    return RobustProblem(nominal=problems[0], problems=problems, models=models,
                         factors=factors)


def summary_line(rec: dict) -> str:
    """One line of ``info["robust"]``: the models, the smallest worst margin and its model."""
    finite = {k: v for k, v in rec["worst_margins"].items() if math.isfinite(v["value"])}
    text = f"robust over {len(rec['models'])} models ({rec['samples']} Sobol samples)"
    if finite:
        k, v = min(finite.items(), key=lambda kv: kv[1]["value"])
        at = ", ".join(f"{key} x{f:g}" for key, f in v["factors"].items())
        text += f": worst margin {k} {v['value']:+.5g} at {at}"
    bad = rec["infeasible_models"]
    text += "; infeasible on models " + ", ".join(map(str, bad)) if bad else \
        "; feasible on every model"
    return text
