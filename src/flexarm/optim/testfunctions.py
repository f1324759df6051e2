"""Standard test problems with known optima, as batch-evaluated :class:`Problem` objects.

All are plain picklable dataclasses.  ``f_opt`` is the known global minimum
and ``x_opt`` a minimizer.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flexarm.errors import ConfigError

__all__ = ["Sphere", "Rosenbrock", "Rastrigin", "G06", "PressureVessel", "SortedPair"]


def _n_check(n: int) -> None:
    if not isinstance(n, int) or n < 1:
        raise ConfigError("n", n, "an integer >= 1")


@dataclasses.dataclass(frozen=True)
class _Unconstrained:
    n: int = 2

    n_con = 0

    def __post_init__(self) -> None:
        _n_check(self.n)

    @property
    def n_var(self) -> int:
        return self.n

    def _f(self, X: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``X (pop, n) -> (F (pop,), G (pop, 0))``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return self._f(X), np.zeros((X.shape[0], 0))


@dataclasses.dataclass(frozen=True)
class Sphere(_Unconstrained):
    """``f = sum x_i^2`` on [-5.12, 5.12]^n; minimum 0 at the origin."""

    f_opt = 0.0

    @property
    def xl(self) -> np.ndarray:
        return np.full(self.n, -5.12)

    @property
    def xu(self) -> np.ndarray:
        return np.full(self.n, 5.12)

    @property
    def x_opt(self) -> np.ndarray:
        return np.zeros(self.n)

    def _f(self, X: np.ndarray) -> np.ndarray:
        return np.sum(X**2, axis=1)


@dataclasses.dataclass(frozen=True)
class Rosenbrock(_Unconstrained):
    """``f = sum 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2`` on [-5, 10]^n; minimum 0 at ones."""

    f_opt = 0.0

    @property
    def xl(self) -> np.ndarray:
        return np.full(self.n, -5.0)

    @property
    def xu(self) -> np.ndarray:
        return np.full(self.n, 10.0)

    @property
    def x_opt(self) -> np.ndarray:
        return np.ones(self.n)

    def _f(self, X: np.ndarray) -> np.ndarray:
        return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


@dataclasses.dataclass(frozen=True)
class Rastrigin(_Unconstrained):
    """``f = 10 n + sum x_i^2 - 10 cos(2 pi x_i)`` on [-5.12, 5.12]^n; minimum 0 at the origin."""

    f_opt = 0.0

    @property
    def xl(self) -> np.ndarray:
        return np.full(self.n, -5.12)

    @property
    def xu(self) -> np.ndarray:
        return np.full(self.n, 5.12)

    @property
    def x_opt(self) -> np.ndarray:
        return np.zeros(self.n)

    def _f(self, X: np.ndarray) -> np.ndarray:
        return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2.0 * np.pi * X), axis=1)


@dataclasses.dataclass(frozen=True)
class G06:
    """CEC 2006 problem g06 (Floudas & Pardalos).

    .. math::
        \\min (x_1 - 10)^3 + (x_2 - 20)^3 \\quad \\text{s.t.}\\quad
        100 - (x_1 - 5)^2 - (x_2 - 5)^2 \\le 0,\\;
        (x_1 - 6)^2 + (x_2 - 5)^2 - 82.81 \\le 0,

    with 13 <= x1 <= 100, 0 <= x2 <= 100.  Minimum -6961.81387558015 at
    (14.095, 0.8429607892154795) (Liang et al. 2006, CEC 2006 technical report).
    """

    n_var = 2
    n_con = 2
    f_opt = -6961.81387558015

    @property
    def xl(self) -> np.ndarray:
        return np.array([13.0, 0.0])

    @property
    def xu(self) -> np.ndarray:
        return np.array([100.0, 100.0])

    @property
    def x_opt(self) -> np.ndarray:
        return np.array([14.095, 0.8429607892154795])

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``X (pop, 2) -> (F (pop,), G (pop, 2))``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        x1, x2 = X[:, 0], X[:, 1]
        F = (x1 - 10.0) ** 3 + (x2 - 20.0) ** 3
        G = np.column_stack(
            [100.0 - (x1 - 5.0) ** 2 - (x2 - 5.0) ** 2, (x1 - 6.0) ** 2 + (x2 - 5.0) ** 2 - 82.81]
        )
        return F, G


@dataclasses.dataclass(frozen=True)
class PressureVessel:
    """Pressure-vessel design, continuous version (Sandgren 1990; Kannan & Kramer 1994).

    Variables (Ts, Th, R, L), cost
    ``0.6224 Ts R L + 1.7781 Th R^2 + 3.1661 Ts^2 L + 19.84 Ts^2 R`` subject to
    ``-Ts + 0.0193 R <= 0``, ``-Th + 0.00954 R <= 0``,
    ``-pi R^2 L - 4/3 pi R^3 + 1296000 <= 0``, ``L - 240 <= 0`` on
    [0, 99] x [0, 99] x [10, 200] x [10, 200].  Continuous minimum 5885.3327736
    at (0.7781686, 0.3846492, 40.3196187, 200) (e.g. Coello & Montes 2002
    report the same point for this bound set).
    """

    n_var = 4
    n_con = 4
    f_opt = 5885.332773616

    @property
    def xl(self) -> np.ndarray:
        return np.array([0.0, 0.0, 10.0, 10.0])

    @property
    def xu(self) -> np.ndarray:
        return np.array([99.0, 99.0, 200.0, 200.0])

    @property
    def x_opt(self) -> np.ndarray:
        return np.array([0.7781686, 0.3846492, 40.3196187, 200.0])

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``X (pop, 4) -> (F (pop,), G (pop, 4))``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        ts, th, r, length = X.T
        F = 0.6224 * ts * r * length + 1.7781 * th * r**2 + 3.1661 * ts**2 * length
        F = F + 19.84 * ts**2 * r
        G = np.column_stack(
            [
                -ts + 0.0193 * r,
                -th + 0.00954 * r,
                (-np.pi * r**2 * length - 4.0 / 3.0 * np.pi * r**3 + 1296000.0) / 1296000.0,
                length - 240.0,
            ]
        )
        return F, G


@dataclasses.dataclass(frozen=True)
class SortedPair:
    """Toy problem with a ``repair``: minimize ``(a - 0.2)^2 + (b - 0.3)^2`` with a <= b.

    The box is [0, 1]^2; ``repair`` sorts the pair so that ``a <= b`` (the same
    repair the planning problem uses for (zeta_a, zeta_b)).  Minimum 0 at
    (0.2, 0.3); ``evaluate`` returns nan for a row with ``a > b`` so that a
    missed repair would be visible.
    """

    n_var = 2
    n_con = 0
    f_opt = 0.0

    @property
    def xl(self) -> np.ndarray:
        return np.zeros(2)

    @property
    def xu(self) -> np.ndarray:
        return np.ones(2)

    def repair(self, X: np.ndarray) -> np.ndarray:
        """Sort each row, ``(pop, 2) -> (pop, 2)``."""
        return np.sort(X, axis=1)

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        F = (X[:, 0] - 0.2) ** 2 + (X[:, 1] - 0.3) ** 2
        F = np.where(X[:, 0] <= X[:, 1], F, np.nan)
        return F, np.zeros((X.shape[0], 0))
