"""Gradient-based epigraph search on a flexible model: DLCC (issue 20).

The smooth epigraph NLP of :mod:`.smooth` with the rigid torque rows replaced by the
sampled margins of one simulation of the flexible model and their exact gradients
(:mod:`.flexible_gradients`, forward sensitivities of the integrator):

DLCC (eq. 3.2), y = (x, m), T fixed
    maximize m subject to the torque margins at every simulated sample (the
    problem's simulation grid and the hold's), the holding torques at the two rest
    poses, the end-point margins at T and over the hold, and the kinematic rows of
    :mod:`.smooth`.
Minimum time (eq. 3.6), y = (x, s), s = 1/T^2, tip mass fixed
    maximize s subject to the same margins at T = s^(-1/2).

SLSQP (scipy) solves it through the optimizer library's exact-gradient mode
(:class:`flexarm.optim.adapters.SLSQPMultistart`, ``problem.smooth_nlp()``). Why
SLSQP: the NLP has ~20 variables and a few thousand inequality rows of which a
few tens are near-active (torque crests, the end point), dense Jacobians, and
each function value costs one simulation; SLSQP's quasi-Newton active-set steps
need one Jacobian per iteration and few line-search values, and it is the solver
the rigid NLP already uses (IPOPT's interior point would evaluate every row's
barrier at every iterate and needs casadi's callback machinery for a black-box
simulation, with no gain at this size).

Constraint values alone (the line search) come from one plain simulation
(:meth:`FlexibleEpigraphNLP.constraint_values`, the fast integrator); values
with the Jacobian from one sensitivity simulation. The exchange step on the
kinematic limits is :meth:`.smooth.EpigraphNLP.refine`. As for the rigid NLP,
the design of each solve is re-evaluated by the problem itself (its root search
on the full grid with exact kinematic margins), which is what is reported; the
iterates are not (``evaluate_iterates = False``): each problem evaluation of a
flexible candidate costs some thirty simulations.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from flexarm.errors import FlexarmError

from .flexible_gradients import affine_path, flexible_margins, margin_values
from .smooth import EpigraphNLP, _affine_path

__all__ = ["FlexibleEpigraphNLP", "flexible_epigraph_nlp"]

log = logging.getLogger(__name__)


#: Samples per piece of the kinematic rows (denser than the rigid NLP's: an exchange
#: round restarts SLSQP, which costs some twenty simulations on a flexible model).
KIN_PER_PIECE = 32

#: Initial back-off of the normalized velocity and acceleration rows: between
#: :data:`KIN_PER_PIECE` samples the exact extrema exceed the sampled ones by less,
#: so that the exchange step (:meth:`.smooth.EpigraphNLP.refine`) rarely triggers;
#: it costs at most this fraction of a kinematic limit.
KIN_BACKOFF = 1e-4

#: Simulated rows whose value at the start exceeds this are left out of SLSQP's problem (its
#: quadratic subproblems cost in proportion to the rows: with every torque sample and
#: kinematic row, ~8000 on paper-table3, they took a third of the wall time). A left-out
#: row that binds at a solution is taken in again by :meth:`FlexibleEpigraphNLP.refine`.
KEEP = 0.5


OBJECTIVES = ("dlcc",)
"""Objectives the flexible NLP is offered for. Minimum time (y = (x, 1/T^2), written
below) is left out: on a short settled test problem SLSQP ended 4 % above a random
neighbour of its result (its T moves the hold's samples and the step counts), so it
is not a default until that is understood; SLSQP on it uses forward differences."""

JACOBIAN = "sensitivity"
"""How :class:`FlexibleEpigraphNLP` computes the Jacobian of the simulated rows:
"sensitivity" (forward sensitivities, one simulation) or "fd" (forward differences
of the plain simulation, one per variable; for the comparison of
``bench/bench_flexible_gradient.py``). Read when an NLP is built."""

#: Upper bound of the mass in a solve, relative to the start's value (as the COBYLA
#: search's :data:`.epigraph.V_RANGE`).
V_STEP = 1.5

#: Value of every simulated row when the simulation fails (margins are O(1)): the
#: line search's merit function must see such a point as much worse than any other.
FAILED = -10.0

#: Forward-difference step of :data:`JACOBIAN` = "fd", relative to each variable's range.
FD_STEP = 1e-6


class FlexibleEpigraphNLP(EpigraphNLP):
    """:class:`.smooth.EpigraphNLP` with the flexible model's sampled margins."""

    evaluate_iterates = False

    def __init__(self, problem, path, sim_path, per_piece: int = KIN_PER_PIECE) -> None:
        self.sim_path = sim_path
        self.n_sim_rows = None
        if JACOBIAN not in ("sensitivity", "fd"):
            raise ValueError(f"JACOBIAN must be 'sensitivity' or 'fd', not {JACOBIAN!r}")
        self.jacobian = JACOBIAN
        super().__init__(problem, path, per_piece)
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.backoff.update(velocity=KIN_BACKOFF, acceleration=KIN_BACKOFF)
        self.keep = None

    # -- the rows SLSQP sees: those within KEEP of binding at the start -------------------
    def _select(self, y: np.ndarray) -> None:
        c = self._full_values(y)
        self.keep = self._simulated_rows(c.size) <= (c < KEEP)

    def _simulated_rows(self, size: int) -> np.ndarray:
        """True on the rows from the simulation (the kinematic and linear ones are kept)."""
        k = size - self.A.shape[0]
        mask = np.zeros(size, dtype=bool)
        mask[k - (self.n_sim_rows or 0):k] = True
        return mask

    def constraints(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, J = super().constraints(y)
        if self.keep is None or self.keep.size != c.size:
            return c, J
        return c[self.keep], J[self.keep]

    def constraint_values(self, y: np.ndarray) -> np.ndarray:
        """Constraint values c(y) from one plain simulation (no gradients)."""
        c = self._full_values(y)
        if self.keep is None or self.keep.size != c.size:
            return c
        return c[self.keep]

    def refine(self, y: np.ndarray, tol: float = 0.0) -> bool:
        """The exchange step: a mass that ended at the solve's cap (:data:`V_STEP`) gets a
        higher cap, rows left out that bind at y are taken in, and the exact
        kinematic extrema are added to the samples (:meth:`.smooth.EpigraphNLP.refine`);
        True if another solve from y is needed."""
        cap = self.problem.mass_max
        if not self.min_time and self.upper[-1] < cap and y[-1] >= (1 - 1e-6) * self.upper[-1]:
            self.upper[-1] = min(cap, V_STEP * float(y[-1]))      # ended at the cap: raise it
            return True
        c = self._full_values(y)
        if self.keep is not None and self.keep.size == c.size and np.any(c[~self.keep] < 0):
            self.keep |= self._simulated_rows(c.size) & (c < KEEP)
            return True
        if super().refine(y, tol):
            self._select(y)
            return True
        return False

    def _setup(self) -> None:
        super()._setup()
        if self.min_time:
            self.lower[-1] = 1.0 / self.problem.time_max**2
        else:
            self.upper[-1] = self.problem.mass_max

    def lift(self, x: np.ndarray) -> np.ndarray:
        self._setup_bounds()
        y = super().lift(x)
        if not self.min_time and y[-1] > 0:
            # SLSQP has no trust region: a step far up in m leaves the simulation's range
            # (it fails, every simulated row FAILED) and can end the solve there
            self.upper[-1] = min(self.upper[-1], V_STEP * float(y[-1]))
            y[-1] = min(y[-1], self.upper[-1])
        self._select(y)
        return y

    def _setup_bounds(self) -> None:
        self.upper[-1] = self.problem.mass_max if not self.min_time else self.upper[-1]

    def _tm(self, v: float) -> tuple[float, float]:
        pb = self.problem
        if self.min_time:
            return 1.0 / math.sqrt(max(v, 1e-12)), float(pb.payload)
        return float(pb.duration), float(v)

    def _full_values(self, y: np.ndarray) -> np.ndarray:
        """Every row's value at y, from one plain simulation (no gradients)."""
        y = np.asarray(y, float)
        if self._key == y.tobytes() and self._val is not None:
            return self._val[0]
        x, v = y[: self.nx], float(y[-1])
        cs, _ = self._kinematic_rows(x, v)
        T, mass = self._tm(v)
        try:
            c = margin_values(self.problem, x, T, mass)
        except FlexarmError:
            c = None
        if c is None or (self.n_sim_rows is not None and c.size != self.n_sim_rows):
            c = np.full(self.n_sim_rows or 1, FAILED)
        return np.concatenate([a.reshape(-1) for a in cs] + [c]
                              + [self.A @ x + self.b - self.backoff["linear"]])

    def _torque_rows(self, x, v):
        T, mass = self._tm(v)
        pb = self.problem
        if self.jacobian == "fd":
            return self._fd_rows(x, v)
        try:
            fm = flexible_margins(pb, self.sim_path, x, T, mass)
        except FlexarmError as exc:      # a failed simulation: every sampled row -1, flat
            log.info("sensitivity simulation failed (x=%s, T=%g, m=%g): %s", x, T, mass, exc)
            k = self.n_sim_rows or 1
            return [np.full(k, FAILED)], [np.zeros((k, self.n))]
        self.n_sim_rows = fm.c.size
        dv = fm.dT * (-0.5 * T**3) if self.min_time else fm.dm
        return [fm.c], [np.concatenate([fm.dx, dv[:, None]], axis=1)]


    def _fd_rows(self, x, v):
        """The simulated rows and their forward-difference Jacobian (n + 1 more simulations)."""
        y = np.append(x, v)
        width = self.upper - self.lower
        width = np.where(np.isfinite(width), width, np.maximum(abs(v), 1.0))
        def rows(yy):
            T, mass = self._tm(float(yy[-1]))
            return margin_values(self.problem, yy[:-1], T, mass)
        try:
            c0 = rows(y)
            J = np.empty((c0.size, self.n))
            for i in range(self.n):
                h = FD_STEP * width[i]
                h = -h if y[i] + h > self.upper[i] else h
                yy = y.copy()
                yy[i] += h
                J[:, i] = (rows(yy) - c0) / h
        except FlexarmError:
            k = self.n_sim_rows or 1
            return [np.full(k, FAILED)], [np.zeros((k, self.n))]
        self.n_sim_rows = c0.size
        return [c0], [J]


def flexible_epigraph_nlp(problem, per_piece: int = KIN_PER_PIECE
                          ) -> FlexibleEpigraphNLP | None:
    """The flexible epigraph NLP of a DLCC or min-time problem on a flexible model, or None.

    None unless the model is flexible (small or large), the objective is in
    :data:`OBJECTIVES` ("dlcc"), the poses are fixed (``task.compensate = "none"``) and
    the profile is affine in its design vector on fixed pieces (bspline).
    """
    if getattr(problem, "closed_form", False) or problem.kind == "rigid" \
            or problem.objective not in OBJECTIVES \
            or problem.scenario.task.compensate == "static":
        return None
    path = _affine_path(problem, per_piece)
    if path is None:
        return None
    sim_path = affine_path(problem)
    if sim_path is None:
        return None
    return FlexibleEpigraphNLP(problem, path, sim_path, per_piece)
