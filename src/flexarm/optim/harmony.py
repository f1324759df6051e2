"""Harmony Search (HS) and its improved (IHS) and global-best (GHS) variants.

The mathematics are pure functions of a harmony memory and a
``numpy.random.Generator`` (or of explicit random draws, which is how the
operator tests check them by hand); the optimizer classes only orchestrate.

Harmony Search (Geem, Kim & Loganathan 2001, *Simulation* 76(2), 60-68).
A new harmony is improvised variable by variable: with probability HMCR the
value is taken from a random member of the harmony memory (memory
consideration), and then with probability PAR it is pitch adjusted,

.. math:: x_j \\leftarrow x_j + bw_j\\, u, \\qquad u \\sim U(-1, 1);

otherwise (probability 1 - HMCR) it is drawn uniformly from the bounds.  The
new harmony replaces the worst member of the memory if it is better.  Here
``bw`` is a fraction of the variable range, ``bw_j = bw (xu_j - xl_j)``, and
a value leaving the bounds is clipped to them.

Improved HS (Mahdavi, Fesanghary & Damangir 2007, *Appl. Math. Comput.* 188,
1567-1579): PAR rises linearly and bw shrinks exponentially over the run,

.. math::
    PAR(t) = PAR_{min} + (PAR_{max} - PAR_{min})\\, t, \\qquad
    bw(t) = bw_{max} \\exp\\big(\\ln(bw_{min} / bw_{max})\\, t\\big),

with ``t`` the fraction of the improvisation budget used.

Global-best HS (Omran & Mahdavi 2008, *Appl. Math. Comput.* 198, 643-656):
pitch adjustment copies a random component ``k`` of the best harmony,
``x_j <- x_best,k``, with PAR rising linearly as in IHS; there is no bw.

Comparison of harmonies (who is worst, is the new one better) follows the
selected constraint handling (Deb's rules by default, or a penalty).
Batch mode improvises ``batch_size`` harmonies from the same memory, evaluates
them in one call and then offers them to the memory one after another;
``batch_size = 1`` is the classic algorithm (and the paper preset).
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np

from flexarm.errors import ConfigError
from flexarm.validate import check_range

from .base import IterativeOptimizer
from .constraints import ConstraintHandling, better_one, check_handling, rank
from .context import RunContext
from .registry import register

__all__ = [
    "HSDraws",
    "draw_hs",
    "initialize_memory",
    "improvise_from_draws",
    "improvise",
    "ghs_improvise_from_draws",
    "ghs_improvise",
    "ihs_par",
    "ihs_bw",
    "update_memory",
    "HSSettings",
    "IHSSettings",
    "GHSSettings",
    "HarmonySearch",
    "ImprovedHarmonySearch",
    "GlobalBestHarmonySearch",
    "PAPER_HS",
    "DEFAULT_BW",
]

DEFAULT_BW = 0.001
"""Default HS bandwidth as a fraction of each variable's range (the paper gives none)."""


# ---------------------------------------------------------------------------
# pure operators
# ---------------------------------------------------------------------------


class HSDraws(NamedTuple):
    """Random numbers of ``k`` improvisations of ``n`` variables, each shape (k, n).

    Attributes
    ----------
    u_mem : ndarray
        U(0, 1): memory consideration if ``< hmcr``.
    idx : ndarray of int
        Member of the memory (0..hms-1) the value is taken from.
    u_par : ndarray
        U(0, 1): pitch adjustment if ``< par``.
    u_adj : ndarray
        HS/IHS: U(-1, 1) multiplier of the bandwidth.  GHS: integer index
        (0..n-1) of the component of the best harmony that is copied.
    u_rand : ndarray
        U(0, 1): position of a random value, ``xl + u_rand (xu - xl)``.
    """

    u_mem: np.ndarray
    idx: np.ndarray
    u_par: np.ndarray
    u_adj: np.ndarray
    u_rand: np.ndarray


def draw_hs(rng: np.random.Generator, k: int, n: int, hms: int, ghs: bool = False) -> HSDraws:
    """Draw the random numbers of ``k`` improvisations, in a fixed order.

    The order is ``u_mem, idx, u_par, u_adj, u_rand``, each a (k, n) array;
    all are drawn whatever branch is taken, so the Generator advances by the
    same amount for every improvisation.
    """
    u_mem = rng.random((k, n))
    idx = rng.integers(0, hms, size=(k, n))
    u_par = rng.random((k, n))
    u_adj = rng.integers(0, n, size=(k, n)) if ghs else rng.uniform(-1.0, 1.0, size=(k, n))
    u_rand = rng.random((k, n))
    return HSDraws(u_mem, idx, u_par, u_adj, u_rand)


def initialize_memory(
    rng: np.random.Generator, xl: np.ndarray, xu: np.ndarray, hms: int
) -> np.ndarray:
    """Uniform random harmony memory, shape (hms, n)."""
    return xl + rng.random((hms, xl.shape[0])) * (xu - xl)


def improvise_from_draws(
    memory: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    hmcr: float,
    par: float,
    bw: float | np.ndarray,
    draws: HSDraws,
) -> np.ndarray:
    """HS improvisation with given random numbers (deterministic).

    Parameters
    ----------
    memory : ndarray, shape (hms, n)
        Harmony memory.
    xl, xu : ndarray, shape (n,)
        Bounds.
    hmcr, par : float
        Memory consideration and pitch adjusting rates.
    bw : float or ndarray, shape (n,)
        Bandwidth as a fraction of ``xu - xl``.
    draws : HSDraws
        Random numbers, arrays of shape (k, n).

    Returns
    -------
    ndarray, shape (k, n)
        New harmonies, clipped to the bounds.
    """
    n = memory.shape[1]
    width = xu - xl
    from_memory = memory[draws.idx, np.arange(n)]
    adjust = draws.u_par < par
    from_memory = np.where(adjust, from_memory + np.asarray(bw) * width * draws.u_adj, from_memory)
    random_value = xl + draws.u_rand * width
    new = np.where(draws.u_mem < hmcr, from_memory, random_value)
    return np.clip(new, xl, xu)


def improvise(
    rng: np.random.Generator,
    memory: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    hmcr: float,
    par: float,
    bw: float | np.ndarray,
    k: int = 1,
) -> np.ndarray:
    """Improvise ``k`` new harmonies (HS/IHS), shape (k, n); see :func:`improvise_from_draws`."""
    draws = draw_hs(rng, k, memory.shape[1], memory.shape[0])
    return improvise_from_draws(memory, xl, xu, hmcr, par, bw, draws)


def ghs_improvise_from_draws(
    memory: np.ndarray,
    best: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    hmcr: float,
    par: float,
    draws: HSDraws,
) -> np.ndarray:
    """GHS improvisation with given random numbers (deterministic).

    Like :func:`improvise_from_draws`, but pitch adjustment sets
    ``x_j = best[draws.u_adj[:, j]]`` (a random component of the best harmony).

    Parameters
    ----------
    best : ndarray, shape (n,)
        Best harmony of the memory.

    Returns
    -------
    ndarray, shape (k, n)
    """
    n = memory.shape[1]
    from_memory = memory[draws.idx, np.arange(n)]
    from_memory = np.where(draws.u_par < par, best[draws.u_adj], from_memory)
    random_value = xl + draws.u_rand * (xu - xl)
    new = np.where(draws.u_mem < hmcr, from_memory, random_value)
    return np.clip(new, xl, xu)


def ghs_improvise(
    rng: np.random.Generator,
    memory: np.ndarray,
    best: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    hmcr: float,
    par: float,
    k: int = 1,
) -> np.ndarray:
    """Improvise ``k`` new harmonies (GHS), shape (k, n)."""
    draws = draw_hs(rng, k, memory.shape[1], memory.shape[0], ghs=True)
    return ghs_improvise_from_draws(memory, best, xl, xu, hmcr, par, draws)


def ihs_par(t: float, par_min: float, par_max: float) -> float:
    """IHS pitch adjusting rate at run fraction ``t`` in [0, 1] (linear rise)."""
    return par_min + (par_max - par_min) * t


def ihs_bw(t: float, bw_min: float, bw_max: float) -> float:
    """IHS bandwidth at run fraction ``t`` in [0, 1] (exponential decay bw_max -> bw_min)."""
    return bw_max * np.exp(np.log(bw_min / bw_max) * t)


def update_memory(
    memory: np.ndarray,
    f: np.ndarray,
    cv: np.ndarray,
    new_X: np.ndarray,
    new_f: np.ndarray,
    new_cv: np.ndarray,
    handling: ConstraintHandling = ConstraintHandling.DEB,
    penalty: float = 1e6,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Offer new harmonies to the memory, one after another.

    Each new harmony replaces the current worst member if it is strictly
    better (by ``handling``).  The inputs are not modified.

    Parameters
    ----------
    memory : ndarray, shape (hms, n)
    f, cv : ndarray, shape (hms,)
        Objectives and total violations of the memory.
    new_X : ndarray, shape (k, n)
    new_f, new_cv : ndarray, shape (k,)

    Returns
    -------
    memory, f, cv : new arrays of the same shapes.
    """
    memory, f, cv = memory.copy(), f.copy(), cv.copy()
    for i in range(new_X.shape[0]):
        worst = int(rank(f, cv, handling, penalty)[-1])
        if better_one(new_f[i], new_cv[i], f[worst], cv[worst], handling, penalty):
            memory[worst], f[worst], cv[worst] = new_X[i], new_f[i], new_cv[i]
    return memory, f, cv


# ---------------------------------------------------------------------------
# settings
# ---------------------------------------------------------------------------


def _check_common(prefix: str, s: object) -> None:
    check_range(f"{prefix}.hms", s.hms, 1, integer=True)
    check_range(f"{prefix}.hmcr", s.hmcr, 0, 1)
    check_range(f"{prefix}.batch_size", s.batch_size, 1, integer=True)
    check_handling(prefix, s)


@dataclasses.dataclass(frozen=True)
class HSSettings:
    """Harmony Search settings (defaults: the paper's HMS = 10, HMCR = 0.75, PAR = 0.25).

    Attributes
    ----------
    hms : int
        Harmony memory size, >= 1.
    hmcr : float
        Harmony memory considering rate, in [0, 1].
    par : float
        Pitch adjusting rate, in [0, 1].
    bw : float
        Bandwidth as a fraction of each variable's range, in (0, 1].  The
        paper gives none; 0.001 (see :data:`DEFAULT_BW`) is our choice.
    batch_size : int
        Harmonies improvised and evaluated per step (1 = classic HS).
    constraint_handling : ConstraintHandling
        "deb" (feasibility rules) or "penalty".
    penalty : float
        Penalty factor (only for "penalty"), > 0.
    """

    hms: int = 10
    hmcr: float = 0.75
    par: float = 0.25
    bw: float = DEFAULT_BW
    batch_size: int = 1
    constraint_handling: ConstraintHandling = ConstraintHandling.DEB
    penalty: float = 1e6

    def __post_init__(self) -> None:
        _check_common("hs", self)
        check_range("hs.par", self.par, 0, 1)
        check_range("hs.bw", self.bw, 0, 1, lo_open=True)


PAPER_HS = HSSettings()
"""The paper's preset (HMS = 10, HMCR = 0.75, PAR = 0.25, one harmony per step)."""


@dataclasses.dataclass(frozen=True)
class IHSSettings:
    """Improved HS settings (PAR rises par_min -> par_max, bw falls bw_max -> bw_min).

    Attributes
    ----------
    hms, hmcr, batch_size, constraint_handling, penalty
        As in :class:`HSSettings` (HMS and HMCR default to the paper's values).
    par_min, par_max : float
        Pitch adjusting rate at the start and end of the run, 0 <= par_min <= par_max <= 1.
    bw_min, bw_max : float
        Bandwidth (fraction of the range) at the end and start, 0 < bw_min <= bw_max <= 1.
    """

    hms: int = 10
    hmcr: float = 0.75
    par_min: float = 0.25
    par_max: float = 0.99
    bw_min: float = 1e-4
    bw_max: float = 0.05
    batch_size: int = 1
    constraint_handling: ConstraintHandling = ConstraintHandling.DEB
    penalty: float = 1e6

    def __post_init__(self) -> None:
        _check_common("ihs", self)
        check_range("ihs.par_min", self.par_min, 0, 1)
        check_range("ihs.par_max", self.par_max, self.par_min, 1)
        check_range("ihs.bw_max", self.bw_max, 0, 1, lo_open=True)
        check_range("ihs.bw_min", self.bw_min, 0, self.bw_max, lo_open=True)


@dataclasses.dataclass(frozen=True)
class GHSSettings:
    """Global-best HS settings (PAR rises par_min -> par_max; no bandwidth).

    Attributes
    ----------
    hms, hmcr, batch_size, constraint_handling, penalty
        As in :class:`HSSettings`.
    par_min, par_max : float
        Pitch adjusting rate at the start and end, 0 <= par_min <= par_max <= 1
        (Omran & Mahdavi use 0.01 and 0.99).
    """

    hms: int = 10
    hmcr: float = 0.75
    par_min: float = 0.01
    par_max: float = 0.99
    batch_size: int = 1
    constraint_handling: ConstraintHandling = ConstraintHandling.DEB
    penalty: float = 1e6

    def __post_init__(self) -> None:
        _check_common("ghs", self)
        check_range("ghs.par_min", self.par_min, 0, 1)
        check_range("ghs.par_max", self.par_max, self.par_min, 1)


# ---------------------------------------------------------------------------
# optimizers
# ---------------------------------------------------------------------------


class _HarmonyBase(IterativeOptimizer):
    def initialize(self, ctx: RunContext) -> dict[str, np.ndarray]:
        hms = self.settings.hms
        if ctx.remaining < hms:
            raise ConfigError("budget.max_nfev", ctx.budget.max_nfev, f">= hms = {hms}")
        X, f, cv = ctx.evaluate(ctx.with_x0(initialize_memory(ctx.rng, ctx.xl, ctx.xu, hms)))
        return {"memory": X, "f": f, "cv": cv}

    def _run_fraction(self, ctx: RunContext) -> float:
        hms = self.settings.hms
        return min(1.0, (ctx.nfev - hms) / max(1, ctx.budget.max_nfev - hms))

    def _new_harmonies(self, ctx: RunContext, state: dict, k: int) -> np.ndarray:
        raise NotImplementedError

    def step(self, ctx: RunContext, state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        s = self.settings
        k = min(s.batch_size, ctx.remaining)
        new = self._new_harmonies(ctx, state, k)
        X, f, cv = ctx.evaluate(new)
        memory, mf, mcv = update_memory(
            state["memory"], state["f"], state["cv"], X, f, cv, s.constraint_handling, s.penalty
        )
        return {"memory": memory, "f": mf, "cv": mcv}


@register
class HarmonySearch(_HarmonyBase):
    """Harmony Search of Geem, Kim & Loganathan (2001); settings :class:`HSSettings`."""

    name = "hs"
    Settings = HSSettings

    def _new_harmonies(self, ctx: RunContext, state: dict, k: int) -> np.ndarray:
        s = self.settings
        return improvise(ctx.rng, state["memory"], ctx.xl, ctx.xu, s.hmcr, s.par, s.bw, k)


@register
class ImprovedHarmonySearch(_HarmonyBase):
    """Improved HS of Mahdavi, Fesanghary & Damangir (2007); settings :class:`IHSSettings`."""

    name = "ihs"
    Settings = IHSSettings

    def _new_harmonies(self, ctx: RunContext, state: dict, k: int) -> np.ndarray:
        s = self.settings
        t = self._run_fraction(ctx)
        par = ihs_par(t, s.par_min, s.par_max)
        bw = ihs_bw(t, s.bw_min, s.bw_max)
        return improvise(ctx.rng, state["memory"], ctx.xl, ctx.xu, s.hmcr, par, bw, k)


@register
class GlobalBestHarmonySearch(_HarmonyBase):
    """Global-best HS of Omran & Mahdavi (2008); settings :class:`GHSSettings`."""

    name = "ghs"
    Settings = GHSSettings

    def _new_harmonies(self, ctx: RunContext, state: dict, k: int) -> np.ndarray:
        s = self.settings
        t = self._run_fraction(ctx)
        par = ihs_par(t, s.par_min, s.par_max)
        order = rank(state["f"], state["cv"], s.constraint_handling, s.penalty)
        best = state["memory"][order[0]]
        return ghs_improvise(ctx.rng, state["memory"], best, ctx.xl, ctx.xu, s.hmcr, par, k)
