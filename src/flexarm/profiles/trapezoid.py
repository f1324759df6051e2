"""Smooth trapezoidal profile, eq. (4.1): quartic blend, cruise, quartic blend."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import PairProfile
from .piecewise import PiecewisePoly

__all__ = ["Trapezoid"]


@dataclass(frozen=True)
class Trapezoid(PairProfile):
    """Smooth trapezoidal profile, eq. (4.1), design vector (za1, zb1, ..., zam, zbm).

    With c = 1 / (1 + zb - za) and D = q1 - q0 the normalized motion is

    * ``0 <= z < za``: ``c za (2 s^3 - s^4)``, s = z / za;
    * ``za <= z < zb``: ``c (2 z - za)`` (cruise at q' = 2 c D);
    * ``zb <= z <= 1``: ``1 - c (1 - zb)(2 w^3 - w^4)``, w = (1 - z) / (1 - zb).

    Peaks (closed form): |q'| = 2 c |D|, |q''| = 3 c |D| / min(za, 1 - zb).
    """

    def pieces(self, X, q0, q1):
        """Three pieces per joint: quartic, linear, quartic (local powers)."""
        za, zb = self.split(X)
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        B, m = za.shape
        c = 1.0 / (1.0 + zb - za)
        L = 1.0 - zb
        z = np.zeros((B, m))
        with np.errstate(divide="ignore", invalid="ignore"):
            p1 = np.stack([z, z, z, 2 * c / za**2, -c / za**3], axis=-1)
            p2 = np.stack([c * za, 2 * c, z, z, z], axis=-1)
            p3 = np.stack([1 - c * L, 2 * c, z, -2 * c / L**2, c / L**3], axis=-1)
        f = np.stack([p1, p2, p3], axis=2)                      # (B, m, 3, 5)
        coef = f * d[None, :, None, None]
        coef[..., 0] += q0[None, :, None]
        breaks = np.stack([z, za, zb, np.ones((B, m))], axis=-1)
        return PiecewisePoly(breaks, coef)

    def evaluate(self, x, zeta, q0, q1):
        za, zb = self.split(x)
        za = za[:, None, :]
        zb = zb[:, None, :]
        zeta = np.asarray(zeta, dtype=float)
        z = zeta[None, :, None] if zeta.ndim == 1 else zeta[:, :, None]
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        c = 1.0 / (1.0 + zb - za)
        with np.errstate(divide="ignore", invalid="ignore"):
            s1 = z / za
            f1 = c * za * (2 * s1**3 - s1**4)
            g1 = c * (6 * s1**2 - 4 * s1**3)
            h1 = c * (12 * s1 - 12 * s1**2) / za
            f2 = c * (2 * z - za)
            g2 = 2 * c + 0 * z
            h2 = 0 * z + 0 * za
            u = (1 - z) / (1 - zb)
            f3 = 1 - c * (1 - zb) * (2 * u**3 - u**4)
            g3 = c * (6 * u**2 - 4 * u**3)
            h3 = -c * (12 * u - 12 * u**2) / (1 - zb)
        first = z < za
        second = (z >= za) & (z < zb)
        f = np.where(first, f1, np.where(second, f2, f3))
        g = np.where(first, g1, np.where(second, g2, g3))
        h = np.where(first, h1, np.where(second, h2, h3))
        return q0 + d * f, d * g, d * h
