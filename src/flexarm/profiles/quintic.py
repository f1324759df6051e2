"""Rest-to-rest quintic: q0 + D (10 z^3 - 15 z^4 + 6 z^5); no design variables."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Profile, as_batch
from .piecewise import PiecewisePoly

__all__ = ["Quintic"]


@dataclass(frozen=True)
class Quintic(Profile):
    """Rest-to-rest quintic polynomial (zero end velocity and acceleration), one piece."""

    @property
    def n_params(self) -> int:
        return 0

    @property
    def param_names(self) -> list[str]:
        return []

    def bounds(self):
        return np.zeros(0), np.zeros(0)

    def validate(self, X):
        if X is None or np.ndim(X) < 2:
            X = np.zeros((1, 0)) if X is None or np.size(X) == 0 else X
        return as_batch(X, 0)

    def pieces(self, X, q0, q1):
        B = self.validate(X).shape[0]
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        m = q0.size
        coef = np.zeros((B, m, 1, 6))
        coef[..., 0, 0] = q0
        coef[..., 0, 3] = 10 * d
        coef[..., 0, 4] = -15 * d
        coef[..., 0, 5] = 6 * d
        breaks = np.broadcast_to(np.array([0.0, 1.0]), (B, m, 2)).copy()
        return PiecewisePoly(breaks, coef)
