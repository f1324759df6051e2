"""Minimum-effort objective at fixed T and tip mass.

Minimum effort (ERRATA item 9, the paper's Table-2 validation objective)
    At fixed T and tip mass, ``F = max_{t,i} |tau_i| / tau_max,i`` ("peak",
    default) or ``F = (1/T) integral sum_i (tau_i / tau_max,i)^2 dt``
    ("integral").
"""

from __future__ import annotations

import logging
import math
from typing import Any, Literal

import numpy as np
from scipy.integrate import trapezoid

from flexarm.arm import Scenario
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError, SimulationError
from flexarm.profiles import Profile, adapted_grid

from .base import ClosedForm, ObjectiveOption, ObjectiveSpec, PlanningProblem, Search

__all__ = ["MinEffortProblem"]

log = logging.getLogger(__name__)


class MinEffortProblem(PlanningProblem):
    """Minimum torque effort at fixed T and tip mass (ERRATA item 9).

    Extra parameters
    ----------------
    effort : {"peak", "integral"}
        ``max_{t,i} |tau_i| / tau_max,i`` or
        ``(1/T) integral sum_i (tau_i / tau_max,i)^2 dt`` (trapezoidal rule).
    """

    spec = ObjectiveSpec(
        name="min-effort", label="minimum effort", unit="1", sense="min",
        fixes=("duration", "payload"), budgets=(("rigid", 4000), ("flexible", 400)),
        options=(ObjectiveOption("effort", "peak", "effort measure",
                                 choices=("peak", "integral")),), bound=True)
    objective = spec.name
    unit = spec.unit

    def __init__(self, scenario: Scenario, profile: Profile, *,
                 effort: Literal["peak", "integral"] = "peak", **kw: Any) -> None:
        if effort not in ("peak", "integral"):
            raise ConfigError("effort", effort, "must be 'peak' or 'integral'")
        self.effort = effort
        super().__init__(scenario, profile, **kw)

    def _effort(self, t: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Effort of a batch: tau (B, N, m), t (N,) or (B, N) increasing -> (B,)."""
        r = tau / np.asarray(self.scenario.arm.limits.torque, float)
        if self.effort == "peak":
            return np.max(np.abs(r), axis=(1, 2))
        t = np.broadcast_to(t, r.shape[:2])
        return trapezoid((r**2).sum(-1), t, axis=-1) / (t[:, -1] - t[:, 0])



class MinEffortClosedForm(ClosedForm):
    """Rigid closed form of :class:`MinEffortProblem`."""

    def rows(self, X):
        pb = self.problem
        T = pb.duration
        pp = pb.pieces(X)
        # the effort on the uniform grid joined with the adapted one (sorted, for the
        # quadrature of "integral"); the margins on the adapted grid
        B = pp.breaks.shape[0]
        zeta = np.sort(np.concatenate([adapted_grid(pp, pb.per_piece),
                                       np.broadcast_to(pb.zeta, (B, pb.zeta.size))],
                                      axis=1), axis=1)
        q, dq, ddq = pp.evaluate(zeta)
        mass = pb.payload
        tau = rigid.inverse_dynamics(pb.scenario.arm, q, dq / T, ddq / T**2,
                                     payload_mass=mass,
                                     payload_inertia=float(pb.tip_inertia(mass)))
        F = pb._effort(zeta * T, tau)
        G = pb.rigid_G(X, T, mass)
        return F, G

    def solve(self, x):
        pb = self.problem
        F, _ = self.rows(np.atleast_2d(x))
        return float(F[0]), pb.duration, pb.payload, {}


class MinEffortSearch(Search):
    """Simulation-based search of :class:`MinEffortProblem` (any model)."""

    def one(self, x):
        pb = self.problem
        T = pb.duration
        try:
            resp = pb.simulate(x, T, pb.payload)
        except SimulationError:
            return math.inf, np.full(pb.n_con, math.inf)
        bm = pb.response_margins(x, resp, T)
        F = pb._effort(np.asarray(resp.t, float), np.asarray(resp.tau)[None])[0]
        return F, bm.G(pb.con_names)[0]

    def solve(self, x):
        pb = self.problem
        F, _ = self.one(x)
        return float(F), pb.duration, pb.payload, {}


MinEffortProblem.strategies = {"closed-form": MinEffortClosedForm, "reference": MinEffortClosedForm,
                              "search": MinEffortSearch}
