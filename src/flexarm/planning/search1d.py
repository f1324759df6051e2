"""One-dimensional searches over a feasible set that need not be an interval.

On a flexible arm the margin phi(m) of a fixed design against the tip mass,
or phi(T) against the transfer time, is not monotone: a heavier payload or a
longer motion can excite the first mode less, and with a settling hold the
end-point margin swings with the phase at which the tip arrives. The feasible
set {phi >= 0} is then a union of windows. These searches scan the interval
on a grid, refine every sign change with Brent's method and report all the
windows found, so a caller can take the highest mass (DLCC) or the earliest
time (minimum time) *and* say what else is feasible.

Resolution: a window (or gap) narrower than the scan step can be missed; the
step is a parameter and is reported with the result.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import brentq

__all__ = ["GUESS_WIDTH", "Windows", "false_position", "feasible_windows"]


@dataclass(frozen=True)
class Windows:
    """Feasible windows of phi on [lo, hi].

    Attributes
    ----------
    windows : tuple of (float, float)
        Disjoint intervals [a, b] with phi >= 0 (to ``xtol``), ascending.
    step : float
        Largest scan step, the resolution of the search.
    n_eval : int
        Function evaluations.
    top_feasible : bool
        phi(hi) >= 0: the feasible set may extend beyond ``hi``.
    """

    windows: tuple[tuple[float, float], ...]
    step: float
    n_eval: int
    top_feasible: bool

    @property
    def lowest(self) -> float:
        """Lower end of the first window (nan if none)."""
        return self.windows[0][0] if self.windows else math.nan

    @property
    def highest(self) -> float:
        """Upper end of the last window (nan if none)."""
        return self.windows[-1][1] if self.windows else math.nan

    def to_list(self) -> list[list[float]]:
        """JSON-able windows."""
        return [[float(a), float(b)] for a, b in self.windows]


def feasible_windows(phi: Callable[[float], float], lo: float, hi: float, *, n: int = 16,
                     xtol: float = 1e-6, geometric: bool = False,
                     refine: Literal["all", "first", "last"] = "all",
                     values: dict[float, float] | None = None) -> Windows:
    """Windows of {phi >= 0} in [lo, hi] by a scan and Brent refinement.

    Parameters
    ----------
    phi : callable float -> float
        Margin; >= 0 feasible. A failed evaluation should return a negative value.
    lo, hi : float
        Search interval, lo < hi (lo > 0 when ``geometric``).
    n : int
        Scan intervals.
    xtol : float
        Absolute tolerance of the window ends. Each end is returned on its feasible
        side (phi >= 0 at the reported point).
    geometric : bool
        Geometric instead of uniform scan points.
    refine : {"all", "first", "last"}
        Which window ends are refined by Brent: all of them, only the lower end
        of the first window (a minimum-time search) or only the upper end of the
        last window (a maximum-mass search). Unrefined ends are the feasible scan
        point next to the sign change (resolution ``step``).
    values : dict, optional
        Known values phi(v) by v (reused instead of evaluating phi again).

    Returns
    -------
    Windows
    """
    if not (hi > lo) or n < 1:
        raise ValueError("feasible_windows needs lo < hi and n >= 1")
    if refine not in ("all", "first", "last"):
        raise ValueError(f"feasible_windows refine {refine!r} not in all, first, last")
    xs = np.geomspace(lo, hi, n + 1) if geometric else np.linspace(lo, hi, n + 1)
    count = 0

    known = dict(values or {})

    def f(v: float) -> float:
        nonlocal count
        v = float(v)
        if v in known:
            return known[v]
        count += 1
        val = float(phi(v))
        val = val if math.isfinite(val) else -1.0
        known[v] = val
        return val

    fs = [f(v) for v in xs]
    changes = [i for i in range(n) if (fs[i] >= 0) != (fs[i + 1] >= 0)]
    if refine == "first":
        chosen = set(changes[:1]) if changes and fs[changes[0]] < 0 else set()
    elif refine == "last":
        chosen = set(changes[-1:]) if changes and fs[changes[-1]] >= 0 else set()
    else:
        chosen = set(changes)

    def edge(a: float, fa: float, b: float, fb: float) -> float:
        """Boundary between a and b, returned on the feasible side."""
        r = brentq(f, a, b, xtol=xtol, rtol=1e-12, maxiter=100)
        feas_a = fa >= 0
        # step towards the feasible end until phi >= 0 there
        for k in range(4):
            if f(r) >= 0:
                return r
            r = min(b, r + xtol * 2**k) if not feas_a else max(a, r - xtol * 2**k)
        return a if feas_a else b

    wins: list[tuple[float, float]] = []
    start = xs[0] if fs[0] >= 0 else None
    for i in range(n):
        a, b, fa, fb = xs[i], xs[i + 1], fs[i], fs[i + 1]
        if (fa >= 0) == (fb >= 0):
            continue
        if i in chosen:
            e = edge(a, fa, b, fb)
        else:                # the feasible scan point next to the change
            e = a if fa >= 0 else b
        if fa < 0:           # entering a window
            start = e
        else:                # leaving one
            wins.append((float(start), float(e)))
            start = None
    if start is not None:
        wins.append((float(start), float(xs[-1])))
    return Windows(windows=tuple(wins), step=float(np.max(np.diff(xs))), n_eval=count,
                   top_feasible=bool(fs[-1] >= 0))


#: Relative half-width of the first bracket of a root search started at a guess
#: (:func:`~.dlcc.fast_mass`, :func:`~.min_time.fast_time`).
GUESS_WIDTH = 0.03


def false_position(phi, a: float, fa: float, b: float, fb: float, tol: float,
                    maxit: int = 30) -> tuple[float, float, float, float]:
    """Illinois false position on a bracket with fa >= 0 > fb; returns the bracket.

    The returned ``a`` always has an evaluated ``phi(a) >= 0``.
    """
    side = 0
    for _ in range(maxit):
        if abs(b - a) <= tol:
            break
        c = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
        # keep the trial strictly inside, at least tol/2 from either end
        lo, hi = min(a, b), max(a, b)
        c = min(max(c, lo + 0.5 * tol), hi - 0.5 * tol)
        fc = phi(c)
        if fc >= 0:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
    return a, fa, b, fb
