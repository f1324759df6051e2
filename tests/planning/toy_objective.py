"""A toy objective, declared in this one module and registered at run time.

``toy-min-peak-speed``: at fixed T and tip mass, the smallest peak joint speed,
``F = max_{t,j} |dq_j/dt| / k_v,j``, subject to every margin of eq. (3.2). It
exists to show that a new objective is one module plus one registry line
(:func:`flexarm.planning.problems.register_objective`): ``plan``, ``compare`` and
``sweep`` take it without any other change (tests/planning/test_toy_objective.py).
"""

from __future__ import annotations

import math

import numpy as np

from flexarm.errors import SimulationError
from flexarm.planning.base import ClosedForm, ObjectiveSpec, PlanningProblem, Search

NAME = "toy-min-peak-speed"


class MinPeakSpeedProblem(PlanningProblem):
    """Minimum peak normalized joint speed at fixed T and tip mass."""

    spec = ObjectiveSpec(name=NAME, label="minimum peak joint speed", unit="1", sense="min",
                         fixes=("duration", "payload"), budgets=(("rigid", 300),
                                                                 ("flexible", 30)))
    objective = spec.name
    unit = spec.unit

    def peak_speed(self, X: np.ndarray) -> np.ndarray:
        """max_{t,j} |q'_j(zeta)| / (T k_v,j) of a batch, exact on the pieces (B,)."""
        pp = self.pieces(np.atleast_2d(X))
        peak, _ = pp.derivative().peak_abs()                  # (B, m), rad per unit zeta
        kv = np.asarray(self.scenario.arm.limits.velocity, float)
        return np.max(peak / (self.duration * kv), axis=1)


class PeakSpeedClosedForm(ClosedForm):
    """Rigid model: the peak from the pieces, the margins closed-form."""

    def rows(self, X):
        pb = self.problem
        return pb.peak_speed(X), pb.rigid_G(X, pb.duration, pb.payload)

    def solve(self, x):
        pb = self.problem
        return float(pb.peak_speed(x)[0]), pb.duration, pb.payload, {}


class PeakSpeedSearch(Search):
    """Any model: the peak from the pieces, the margins from one simulation."""

    def one(self, x):
        pb = self.problem
        try:
            resp = pb.simulate(x, pb.duration, pb.payload)
        except SimulationError:
            return math.inf, np.full(pb.n_con, math.inf)
        return float(pb.peak_speed(x)[0]), pb.response_margins(x, resp, pb.duration).G(
            pb.con_names)[0]

    def solve(self, x):
        pb = self.problem
        return float(pb.peak_speed(x)[0]), pb.duration, pb.payload, {}


MinPeakSpeedProblem.strategies = {"closed-form": PeakSpeedClosedForm,
                                  "search": PeakSpeedSearch}
