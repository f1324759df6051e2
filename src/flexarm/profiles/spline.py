"""Clamped cubic spline profile through two interior knots (ERRATA item 6).

The paper does not state the spline's parameterization; flexarm offers two,
each with the paper's design vector (za1, zb1, ..., zam, zbm):

* ``"blend"`` (default): knots at zeta = 0, za, zb, 1 with the values the
  smooth trapezoid takes at its blend points, q0 + D za/(1 + zb - za) and
  q0 + D (2 zb - za)/(1 + zb - za). The spline is the C2 cubic through the
  trapezoid's corners, so both profiles share the meaning of (za, zb).
  Coincident knots (za = zb) are split symmetrically by ``min_gap``.
* ``"via"``: knots at the fixed times 1/3 and 2/3 with the values
  q0 + D za and q0 + D zb (za, zb are fractions of the motion done).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from flexarm.errors import ConfigError

from .base import PairProfile
from .piecewise import PiecewisePoly

__all__ = ["Spline"]


def _clamped_spline_slopes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Knot slopes of the clamped (zero end slope) C2 cubic through 4 knots.

    Parameters
    ----------
    t : array, shape (..., 4)
        Strictly increasing knot times.
    y : array, shape (..., 4)

    Returns
    -------
    array, shape (..., 4)
        Slopes; the end ones are zero.
    """
    h = np.diff(t, axis=-1)            # (..., 3)
    dy = np.diff(y, axis=-1) / h       # secant slopes
    # C2 at knot i (i = 1, 2): h_i s_{i-1} + 2 (h_{i-1} + h_i) s_i + h_{i-1} s_{i+1}
    #                         = 3 (h_i dy_{i-1} + h_{i-1} dy_i), with s_0 = s_3 = 0.
    a11 = 2 * (h[..., 0] + h[..., 1])
    a12 = h[..., 0]
    a21 = h[..., 2]
    a22 = 2 * (h[..., 1] + h[..., 2])
    r1 = 3 * (h[..., 1] * dy[..., 0] + h[..., 0] * dy[..., 1])
    r2 = 3 * (h[..., 2] * dy[..., 1] + h[..., 1] * dy[..., 2])
    det = a11 * a22 - a12 * a21
    s1 = (r1 * a22 - a12 * r2) / det
    s2 = (a11 * r2 - a21 * r1) / det
    zero = np.zeros_like(s1)
    return np.stack([zero, s1, s2, zero], axis=-1)


def _hermite(t: np.ndarray, y: np.ndarray, s: np.ndarray, z: np.ndarray):
    """Evaluate piecewise cubic Hermite data (..., 4) at z (N,); returns (..., N) x3."""
    # segment index by comparisons (4 knots only); z broadcasts over the batch
    zz = z[..., :]
    seg = (zz[None] >= t[..., 1:2]).astype(int) + (zz[None] >= t[..., 2:3]).astype(int)
    take = lambda a, k: np.take_along_axis(a, seg + k, axis=-1)  # noqa: E731
    t0, t1, y0, y1 = take(t, 0), take(t, 1), take(y, 0), take(y, 1)
    s0, s1 = take(s, 0), take(s, 1)
    h = t1 - t0
    u = (zz[None] - t0) / h
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    h11 = u**3 - u**2
    f = h00 * y0 + h10 * h * s0 + h01 * y1 + h11 * h * s1
    d00 = 6 * u**2 - 6 * u
    d10 = 3 * u**2 - 4 * u + 1
    d01 = -6 * u**2 + 6 * u
    d11 = 3 * u**2 - 2 * u
    g = (d00 * y0 + d01 * y1) / h + d10 * s0 + d11 * s1
    e00 = 12 * u - 6
    e10 = 6 * u - 4
    e01 = -12 * u + 6
    e11 = 6 * u - 2
    hh = (e00 * y0 + e01 * y1) / h**2 + (e10 * s0 + e11 * s1) / h
    return f, g, hh


@dataclass(frozen=True)
class Spline(PairProfile):
    """Clamped cubic spline through two interior knots (see module docstring)."""

    parameterization: Literal["blend", "via"] = "blend"
    min_gap: float = 1e-3

    #: The flexible DLCC optimum (paper-table3: za2 ~ 0.1 on a ridge ~0.05 wide) lies
    #: far from the rigid optima, and the pipeline without its survey ends 2-4 % below
    #: it (``docs/performance.md``, *The spline family*).
    flexible_survey: ClassVar[bool] = True

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.parameterization not in ("blend", "via"):
            raise ConfigError("profile.parameterization", self.parameterization,
                              "must be 'blend' or 'via'")

    def shaper_conflict(self) -> str | None:
        if self.parameterization == "via":
            return ("cannot take --spline-parameterization via: the shaped motion does not "
                    "pass through the via points")
        return None

    def knots(self, x: np.ndarray, q0: np.ndarray, q1: np.ndarray):
        """Knot times and values, each shape (B, m, 4)."""
        za, zb = self.split(x)
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        B, m = za.shape
        if self.parameterization == "blend":
            # Knots at the blend times; coincident knots (za = zb) are split
            # symmetrically by min_gap so that the spline stays defined.
            gap = np.maximum(zb - za, self.min_gap)
            mid = 0.5 * (za + zb)
            ta = np.clip(mid - 0.5 * gap, self.min_gap, 1 - 2 * self.min_gap)
            tb = np.clip(ta + gap, 2 * self.min_gap, 1 - self.min_gap)
            c = 1.0 / (1.0 + zb - za)
            fa, fb = c * za, c * (2 * zb - za)
            ta_, tb_ = ta, tb
        else:
            ta_ = np.full((B, m), 1.0 / 3.0)
            tb_ = np.full((B, m), 2.0 / 3.0)
            fa, fb = za, zb
        t = np.stack([np.zeros((B, m)), ta_, tb_, np.ones((B, m))], axis=-1)
        f = np.stack([np.zeros((B, m)), fa, fb, np.ones((B, m))], axis=-1)
        y = q0[None, :, None] + d[None, :, None] * f
        return t, y

    def pieces(self, X, q0, q1):
        """Three cubic pieces per joint between the knots (local powers)."""
        t, y = self.knots(X, q0, q1)
        s = _clamped_spline_slopes(t, y)
        h = np.diff(t, axis=-1)                 # (B, m, 3)
        y0, y1, s0, s1 = y[..., :-1], y[..., 1:], s[..., :-1], s[..., 1:]
        sec = (y1 - y0) / h
        c2 = (3 * sec - 2 * s0 - s1) / h
        c3 = (s0 + s1 - 2 * sec) / h**2
        return PiecewisePoly(t, np.stack([y0, s0, c2, c3], axis=-1))

    def evaluate(self, x, zeta, q0, q1):
        zeta = np.asarray(zeta, dtype=float)
        if zeta.ndim != 1:
            return super().evaluate(x, zeta, q0, q1)
        t, y = self.knots(x, q0, q1)
        s = _clamped_spline_slopes(t, y)
        f, g, h = _hermite(t, y, s, zeta)       # (B, m, N)
        return (np.swapaxes(f, -1, -2), np.swapaxes(g, -1, -2), np.swapaxes(h, -1, -2))
