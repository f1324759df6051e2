"""DLCC objective: maximum tip mass at fixed T.

DLCC (eq. 3.2)
    ``F = -m*`` where m* is the largest tip mass for which the candidate meets
    every constraint at the fixed transfer time T.

    *Rigid model*: the torque is affine in the tip mass,
    ``tau(m) = tau_0 + m tau_1`` (also with a tip inertia affine in m, see
    :class:`TipInertia`), so each sample and joint bounds m on one side and the
    maximum is closed-form over the grid.

    *Flexible models*: the response is not affine in m (the payload changes the
    vibration) and the end-point accuracy can bind, so m* is the top of the
    feasible set of ``phi(m) = min(torque margin, end-point margin)``, which
    need not be an interval: a scan over [0, 1.5 m*_rigid] finds its windows
    and Brent refines the upper end of the highest (one simulation per
    function value; :meth:`DLCCProblem.flexible_mass`). With
    ``task.settle_time`` S > 0 each simulation covers the hold [T, T + S] and
    the end-point margin is the worst over it.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np
from scipy.optimize import brentq

from flexarm.arm import Scenario
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError
from flexarm.profiles import Profile

from .base import ClosedForm, ObjectiveOption, ObjectiveSpec, PlanningProblem, Search
from .constraints import with_rest_samples
from .search1d import GUESS_WIDTH, false_position

__all__ = ["DLCCProblem", "fast_mass", "survey_mass"]

log = logging.getLogger(__name__)


class DLCCProblem(PlanningProblem):
    """Maximum dynamic load carrying capacity at fixed T (eq. 3.2).

    Extra parameters
    ----------------
    mass_max : float
        Upper end of the search for m*, kg (default 1000). A candidate whose m*
        reaches it is reported with ``info["unbounded"] = True`` and the result
        status "unbounded" (the value is the cap, a lower bound of m*); raise
        it to search further.
    mass_tol : float
        Absolute tolerance of the flexible root-find, kg.
    mass_scan : int
        Scan intervals of the flexible search over the feasible windows in m
        (:meth:`flexible_mass`).
    """

    spec = ObjectiveSpec(
        name="dlcc", label="DLCC (max tip mass)", unit="kg", sense="max", fixes=("duration",),
        budgets=(("rigid", 4000), ("flexible", 600)),
        options=(ObjectiveOption("mass_max", 1e3, "upper end of the search for m*, kg"),
                 ObjectiveOption("mass_tol", 1e-4, "tolerance of the flexible root-find, kg"),
                 ObjectiveOption("mass_scan", 6, "scan intervals of the flexible search in m")),
        multifidelity=True, survey=True, smooth="mass", bound=True)
    objective = spec.name
    unit = spec.unit

    def __init__(self, scenario: Scenario, profile: Profile, *, mass_max: float = 1e3,
                 mass_tol: float = 1e-4, mass_scan: int = 6, **kw: Any) -> None:
        if isinstance(mass_scan, bool) or not isinstance(mass_scan, (int, np.integer)) \
                or not 1 <= mass_scan <= 1000:
            raise ConfigError("mass_scan", mass_scan, "must be an integer in [1, 1000]")
        self.mass_scan = int(mass_scan)
        for name, v in (("mass_max", mass_max), ("mass_tol", mass_tol)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) \
                    or not (math.isfinite(v) and v > 0):
                raise ConfigError(name, v, "must be a finite number > 0 (kg)")
        self.mass_max = float(mass_max)
        self.mass_tol = float(mass_tol)
        super().__init__(scenario, profile, **kw)

    # -- hooks of the multi-fidelity pipeline ------------------------------------------
    def estimate(self, x, tol, guess=None):
        """(F = -m*, G, n_sim) from :func:`fast_mass` (the static margins first)."""
        g = self.static_g(x, self.duration)
        if np.any(g > 0):
            return 0.0, g, 0
        m, n = fast_mass(self, x, tol, None if guess is None else -guess)
        if not math.isfinite(m):
            g[self.con_names.index("torque")] = 1.0
            return 0.0, g, n
        return -m, g, n

    def epigraph_point(self, v):
        """The epigraph scalar is the tip mass at the fixed T: (T, v)."""
        return self.duration, float(v)

    @property
    def value_cap(self):
        return self.mass_max

    def survey_value(self, x, m_ref):
        """:func:`survey_mass` (two simulations at fixed tip masses)."""
        return survey_mass(self, x, m_ref)

    def rigid_mass_bounds(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Closed-form tip-mass interval of the torque limit, rigid model.

        With ``tau = tau_0 + m tau_1`` every sample and joint gives
        ``-tau_max <= tau_0 + m tau_1 <= tau_max``, a bound on m of either sign.

        Returns
        -------
        dict
            ``m_lo``, ``m_hi`` (B,): the interval (m_hi capped at ``mass_max``);
            ``t_hi`` (B,), ``j_hi`` (B,): sample time and joint of the bound m_hi.
        """
        X = np.atleast_2d(X)
        T = self.duration
        zeta, q, dq, ddq = with_rest_samples(*self.path(X), *self.poses())
        arm = self.scenario.arm
        i0 = float(self.tip_inertia(0.0))
        i1 = float(self.tip_inertia(1.0)) - i0
        tau0 = rigid.inverse_dynamics(arm, q, dq / T, ddq / T**2, payload_mass=0.0,
                                      payload_inertia=i0)
        tau1 = rigid.inverse_dynamics(arm, q, dq / T, ddq / T**2, payload_mass=1.0,
                                      payload_inertia=i0 + i1) - tau0
        tmax = np.asarray(arm.limits.torque, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(tau1 > 0, (tmax - tau0) / tau1,
                          np.where(tau1 < 0, (-tmax - tau0) / tau1, np.inf))
            lo = np.where(tau1 > 0, (-tmax - tau0) / tau1,
                          np.where(tau1 < 0, (tmax - tau0) / tau1, -np.inf))
        bad = (tau1 == 0) & (np.abs(tau0) > tmax)
        up = np.where(bad, -np.inf, up)
        lo = np.where(bad, np.inf, lo)
        B, N, m = up.shape
        flat = up.reshape(B, -1)
        k = np.argmin(flat, axis=1)
        m_hi = np.minimum(flat[np.arange(B), k], self.mass_max)
        m_lo = lo.reshape(B, -1).max(axis=1)
        it, j = np.divmod(k, m)
        return {"m_lo": m_lo, "m_hi": m_hi, "t_hi": zeta[np.arange(B), it] * T, "j_hi": j}

    def flexible_mass(self, x: np.ndarray) -> tuple[float, dict]:
        """m* of one candidate on a flexible model: the top of the feasible set in m.

        The feasible set {m : phi(m) >= 0} need not be an interval (a heavier
        payload detunes the first mode; with a hold the end-point margin swings
        with the phase of arrival), so the search does not bracket one root:

        1. scan ``[0, M]`` with ``mass_scan`` equal intervals, M = 1.5 x the
           rigid closed-form m* (at least 0.15 kg, at most ``mass_max``), and
           refine the upper end of the highest feasible window by Brent
           (:func:`~.search1d.feasible_windows`, ``refine="last"``);
        2. if phi(M) >= 0, expand upwards (x 1.5) until phi < 0 or ``mass_max``
           and refine the last sign change.

        Resolution: a window or gap narrower than the scan step M / mass_scan
        (reported as ``info["scan_step"]``) can be missed; above M only the
        first sign change of the expansion is found.

        Returns
        -------
        m_star : float
            Largest tip mass of the feasible windows found (nan if none).
        info : dict
            ``phi0``, ``windows`` (list of [a, b] in kg), ``scan_step``, ``n_sim``.
        """
        from .search1d import feasible_windows

        n0 = self.n_sim
        T = self.duration
        known: dict[float, float] = {}

        def phi(mm: float) -> float:
            mm = float(mm)
            if mm not in known:
                known[mm] = self.phi(x, T, mm)
            return known[mm]

        guess = float(self.rigid_mass_bounds(x)["m_hi"][0])
        top = min(max(1.5 * guess, 0.15), self.mass_max)
        w = feasible_windows(phi, 0.0, top, n=self.mass_scan, xtol=self.mass_tol,
                             refine="last")
        info: dict = {"phi0": known.get(0.0, phi(0.0)), "scan_step": w.step}
        windows = [list(v) for v in w.to_list()]
        if w.top_feasible:
            lo, hi = top, top
            while phi(hi) >= 0 and hi < self.mass_max:
                lo = hi
                hi = min(self.mass_max, max(1.5 * hi, hi + 0.5))
            if phi(hi) >= 0:
                windows[-1][1] = hi
                info.update(windows=windows, bracket=[lo, hi], n_sim=self.n_sim - n0)
                return self.mass_max, info
            root = brentq(phi, lo, hi, xtol=self.mass_tol, rtol=1e-10, maxiter=60)
            m_star = float(root)
            for _ in range(3):       # brentq's root may sit outside by < xtol: step back
                if phi(m_star) >= 0:
                    break
                m_star = max(lo, m_star - self.mass_tol)
            windows[-1][1] = m_star
            info["bracket"] = [lo, hi]
        elif windows:
            m_star = float(windows[-1][1])
            k = min(int(m_star // w.step), self.mass_scan - 1)   # the scan cell refined
            info["bracket"] = [k * w.step, min((k + 1) * w.step, top)]
        else:
            m_star = math.nan
        info.update(windows=windows, n_sim=self.n_sim - n0)
        return m_star, info


def fast_mass(pb, x: np.ndarray, tol: float, guess: float | None = None
              ) -> tuple[float, int]:
    """Short estimate of the flexible m* of one DLCC candidate.

    phi(m) = min(torque margin, end-point margin) (one simulation each) is
    nearly affine in m; start from the rigid closed form (or from ``guess``),
    bracket, and refine by Illinois false position until the bracket is narrower
    than ``tol``.

    Parameters
    ----------
    pb : DLCCProblem
    x : array, shape (n_var,)
    tol : float
        Bracket width at the end, kg.
    guess : float, optional
        A nearby design's m* (a local search's best so far): the bracket starts
        at ``guess (1 -+ GUESS_WIDTH)`` instead of [0, rigid m*] (in a polish about
        one motion simulation fewer per estimate, 5.5 -> 4.6; the result has the same
        meaning: the feasible end of an evaluated bracket narrower than ``tol``).

    Returns
    -------
    m : float
        The feasible end of the final bracket (phi(m) >= 0 was simulated); nan
        if phi(0) < 0; ``pb.mass_max`` if still feasible there.
    n_sim : int
        Simulations used.
    """
    n0 = pb.n_sim
    T = pb.duration

    def phi(m):
        return pb.phi(x, T, m)

    a = b = fb = math.nan
    if guess is not None and math.isfinite(guess) and guess > 0:
        lo = min(guess * (1 - GUESS_WIDTH), pb.mass_max)
        f_lo = phi(lo)
        if f_lo >= 0:
            a, fa = lo, f_lo
            b = min(guess * (1 + GUESS_WIDTH), pb.mass_max)
            fb = phi(b) if b > a else f_lo
        else:
            b, fb = lo, f_lo
    if not math.isfinite(a):           # no feasible end yet: from m = 0
        a, fa = 0.0, phi(0.0)
        if fa < 0:
            return math.nan, pb.n_sim - n0
        if not math.isfinite(b):
            g = float(pb.rigid_mass_bounds(x)["m_hi"][0])
            b = min(max(g, 0.1), pb.mass_max)
            fb = phi(b)
    while fb >= 0:
        if b >= pb.mass_max:
            return pb.mass_max, pb.n_sim - n0
        # secant extrapolation of the (nearly affine) margin, at least 10 % further
        step = fb * (b - a) / max(fa - fb, 1e-12)
        a, fa = b, fb
        b = min(pb.mass_max, max(b + step * 1.05, 1.1 * b))
        fb = phi(b)
    a, fa, b, fb = false_position(phi, a, fa, b, fb, tol)
    return a, pb.n_sim - n0


def survey_mass(pb, x: np.ndarray, m_ref: float) -> tuple[float, np.ndarray]:
    """(F, G) of one DLCC candidate from two simulations at fixed tip masses.

    The torque margin is nearly affine in the tip mass, so the root of the line
    through phi(0) and phi(m_ref) predicts m* (F = -m*). Both masses are the same
    for every candidate, so the holding torques of the rest poses are simulated
    once per problem, and an estimate costs two motion simulations, against 5-7 for
    :func:`fast_mass` from [0, rigid m*] plus two rest simulations for each new mass
    (~12 counted simulations per estimate on the screening model). A *ranking* value for
    the survey (:class:`~.multifidelity.SurveyProblem`), not a feasible bound: the designs it finds
    are re-estimated by :meth:`DLCCProblem.estimate` before they are used.

    Parameters
    ----------
    pb : DLCCProblem
    x : array, shape (n_var,)
    m_ref : float
        Second tip mass, kg (near the expected optimum: the prediction is exact
        there for a margin affine in m).

    Returns
    -------
    F : float
        -m* predicted (0 for a design infeasible at m = 0).
    G : array, shape (n_con,)
        The static margins' g; the torque entry 1 where phi(0) < 0.
    """
    g = pb.static_g(x, pb.duration)
    if np.any(g > 0):
        return 0.0, g
    T = pb.duration
    p0 = pb.phi(x, T, 0.0)
    if p0 < 0:
        g[pb.con_names.index("torque")] = 1.0
        return 0.0, g
    p1 = pb.phi(x, T, m_ref)
    return -min(m_ref * p0 / max(p0 - p1, 1e-12), pb.mass_max), g


class DLCCReference(ClosedForm):
    """Rigid closed form of :class:`DLCCProblem`, numpy reference path.

    Builds (rows, N, m) arrays over the adapted grid a few rows at a time; kept
    callable (``rigid_strategy="reference"``) as the independent check of the
    fused path :class:`DLCCClosedForm`.
    """

    name = "reference"

    def rows(self, X):
        pb = self.problem
        mb = pb.rigid_mass_bounds(X)
        m_star = np.maximum(mb["m_hi"], 0.0)
        bm = pb.rigid_margins(X, pb.duration, m_star)
        G = bm.G(pb.con_names)
        return -np.where(mb["m_hi"] >= np.maximum(mb["m_lo"], 0.0), mb["m_hi"], 0.0), G

    def solve(self, x):
        pb = self.problem
        mb = pb.rigid_mass_bounds(x)
        ok = mb["m_hi"][0] >= max(mb["m_lo"][0], 0.0)
        m = float(mb["m_hi"][0]) if ok else math.nan
        info = {"binding_time": float(mb["t_hi"][0]), "binding_joint": int(mb["j_hi"][0]) + 1,
                "mass_interval": [float(mb["m_lo"][0]), float(mb["m_hi"][0])],
                "feasible": bool(ok)}
        return _finish(pb, m, info)


class DLCCClosedForm(DLCCReference):
    """Rigid closed form of :class:`DLCCProblem` through the fused kernel.

    The mass interval and the torque margin at m* = max(m_hi, 0) come from one
    compiled call over the batch (:func:`flexarm.planning._rigid_kernel.dlcc_batch`,
    on the problem's adapted grid with the rest samples, eq. 3.2); the other
    margins (exact kinematic, singularity, order, end point) are batched numpy
    over the pieces (B, m, P), never over the grid. F and G equal
    :class:`DLCCReference`'s to 1e-9 (``tests/planning/test_fused_strategy.py``).
    """

    name = "closed-form"

    def evaluate(self, X):
        from . import _rigid_kernel as rk

        pb = self.problem
        X = np.atleast_2d(X)
        pp = pb.pieces(X)
        tin = pb.tip_inertia
        out = rk.dlcc_batch(pb.scenario.arm, pp.breaks, pp.coef, pb.per_piece, pb.duration,
                            tin.constant, tin.radius, pb.mass_max)
        G = pb.rigid_static_G(X, pp, pb.duration, {"torque": out["torque"]})
        feasible = out["m_hi"] >= np.maximum(out["m_lo"], 0.0)
        return -np.where(feasible, out["m_hi"], 0.0), G


class DLCCSearch(Search):
    """Simulation-based search of :class:`DLCCProblem` (any model)."""

    def one(self, x):
        pb = self.problem
        T = pb.duration
        X = x[None]
        parts = pb._static_margins(X, pb.pieces(X), np.array([T]))
        static_names = ("position", "velocity", "acceleration", "singularity", "order")
        g = np.array([-parts[k][0][0] if k in parts else 0.0 for k in pb.con_names])
        g = np.where(np.isposinf(-g), -1.0, g)
        if np.any(g[[pb.con_names.index(k) for k in static_names]] > 0):
            g[pb.con_names.index("torque")] = 0.0
            g[pb.con_names.index("endpoint")] = 0.0
            return 0.0, g
        m_star, info = pb.flexible_mass(x)
        if not math.isfinite(m_star):
            g[pb.con_names.index("torque")] = -info["phi0"]
            g[pb.con_names.index("endpoint")] = 0.0
            return 0.0, g
        g[pb.con_names.index("torque")] = 0.0
        g[pb.con_names.index("endpoint")] = 0.0
        return -m_star, g

    def solve(self, x):
        pb = self.problem
        m, info = pb.flexible_mass(x)
        info["feasible"] = bool(math.isfinite(m))
        return _finish(pb, m, info)


def _finish(pb: DLCCProblem, m: float, info: dict) -> tuple[float, float, float, dict]:
    """(value, T, mass, info) with the unbounded flag (m* reached mass_max)."""
    info["mass_max"] = pb.mass_max
    info["unbounded"] = bool(math.isfinite(m) and m >= pb.mass_max)
    if info["unbounded"]:
        info.pop("binding_time", None)
        info.pop("binding_joint", None)
    return m, pb.duration, (m if math.isfinite(m) else 0.0), info


DLCCProblem.strategies = {"closed-form": DLCCClosedForm, "reference": DLCCReference,
                          "search": DLCCSearch}
