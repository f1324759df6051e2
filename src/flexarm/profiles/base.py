"""The profile-family protocol: a design vector and the joint motion it defines.

A profile family owns its design vector: its length and names, the box bounds,
the repair applied before evaluation, the validation of user input and any
ordering constraint (``order_margin``). Planning code only calls these methods
and never assumes a layout such as (za, zb) pairs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from flexarm.errors import ConfigError

from .piecewise import PiecewisePoly

__all__ = ["PairProfile", "Profile", "as_batch"]


def as_batch(x: np.ndarray, n_params: int) -> np.ndarray:
    """Design vectors as an array of shape (B, n_params) (ConfigError otherwise)."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != n_params:
        raise ConfigError("--params", x.tolist(), f"needs {n_params} values per design vector")
    if not np.all(np.isfinite(x)):
        raise ConfigError("--params", x.tolist(), "must be finite numbers")
    return x


def _no_order(B: int) -> dict:
    nan = np.full(B, np.nan)
    return {"order": (np.full(B, np.inf), nan, np.full(B, -1), nan, nan)}


@dataclass(frozen=True)
class Profile:
    """Base class: a joint-profile family for an m-joint arm.

    Subclasses implement :attr:`n_params`, :attr:`param_names` and
    :meth:`pieces`; :meth:`evaluate` defaults to evaluating the pieces.
    """

    n_joints: int

    #: Whether the flexible DLCC optima of this family are known to lie off the rigid
    #: optima, on ridges that the multi-fidelity pipeline's rigid stage and short
    #: screening miss: its survey (:func:`flexarm.planning.multifidelity.survey`) is
    #: then run by default. Measured per family (``docs/performance.md``).
    flexible_survey: ClassVar[bool] = False

    #: Whether the family is free-form (design vectors in joint angles with ``fit`` and
    #: ``refine``): :func:`flexarm.planning.plan` then gives it default warm starts.
    free_form: ClassVar[bool] = False

    def __post_init__(self) -> None:
        if isinstance(self.n_joints, bool) or not isinstance(self.n_joints, (int, np.integer)) \
                or self.n_joints < 1:
            raise ConfigError("profile joints", self.n_joints, "must be an integer >= 1")

    @property
    def n_params(self) -> int:
        """Length of the design vector."""
        raise NotImplementedError

    @property
    def param_names(self) -> list[str]:
        """Names of the design variables, in order."""
        raise NotImplementedError

    # -- the design vector --------------------------------------------------------
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the design vector, each shape (n_params,)."""
        eps = 1e-3
        return np.full(self.n_params, eps), np.full(self.n_params, 1.0 - eps)

    def for_task(self, q0: np.ndarray, q1: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray) -> Profile:
        """The family bound to a task, for a box that depends on it (default: itself).

        Parameters
        ----------
        q0, q1 : array, shape (m,)
            Start and goal joint angles, rad.
        lower, upper : array, shape (m,)
            Absolute range of each joint's motion, rad (-inf / +inf: none).
        """
        return self

    def shaper_conflict(self) -> str | None:
        """Why this family's options cannot take an input shaper (:mod:`.shaped`), or None."""
        return None

    def repair(self, X: np.ndarray) -> np.ndarray:
        """Map a batch (B, n_params) into the feasible design set (clip to the bounds)."""
        X = np.array(np.atleast_2d(X), dtype=float, copy=True)
        lo, hi = self.bounds()
        return np.clip(X, lo, hi) if self.n_params else X

    def validate(self, X: np.ndarray) -> np.ndarray:
        """Check user design vectors; returns them as shape (B, n_params)."""
        return as_batch(X, self.n_params)

    def order_margin(self, X: np.ndarray) -> dict:
        """The ``"order"`` margin ``{name: (value, time, joint, quantity, limit)}``.

        +inf for a family without an ordering constraint.
        """
        return _no_order(np.atleast_2d(X).shape[0])

    # -- the motion --------------------------------------------------------------------
    def pieces(self, X: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> PiecewisePoly:
        """The profile as piecewise polynomials in zeta.

        Parameters
        ----------
        X : array, shape (B, n_params) or (n_params,)
        q0, q1 : array, shape (m,)
            Start and goal joint angles.

        Returns
        -------
        PiecewisePoly
            breaks (B, m, P + 1), coef (B, m, P, D + 1).
        """
        raise NotImplementedError

    def evaluate(self, x: np.ndarray, zeta: np.ndarray, q0: np.ndarray,
                 q1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Profile values and zeta-derivatives.

        Parameters
        ----------
        x : array, shape (B, n_params) or (n_params,)
        zeta : array, shape (N,) or (B, N)
            Normalized times in [0, 1].
        q0, q1 : array, shape (m,)
            Start and goal joint angles.

        Returns
        -------
        q, dq, ddq : arrays, shape (B, N, m)
        """
        return self.pieces(x, q0, q1).evaluate(zeta)


@dataclass(frozen=True)
class PairProfile(Profile):
    """A family whose design vector is one (za, zb) pair per joint, 0 < za <= zb < 1."""

    @property
    def n_params(self) -> int:
        return 2 * self.n_joints

    @property
    def param_names(self) -> list[str]:
        return [f"{s}{j + 1}" for j in range(self.n_joints) for s in ("za", "zb")]

    def split(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(za, zb), each shape (B, m), of valid design vectors."""
        X = self.validate(X)
        return X[:, 0::2], X[:, 1::2]

    def repair(self, X: np.ndarray) -> np.ndarray:
        """Clip to the bounds and sort each (za, zb) pair so that za <= zb."""
        X = super().repair(X)
        pairs = X.reshape(X.shape[:-1] + (self.n_joints, 2))
        return np.sort(pairs, axis=-1).reshape(X.shape)

    def validate(self, X: np.ndarray) -> np.ndarray:
        X = as_batch(X, self.n_params)
        za, zb = X[:, 0::2], X[:, 1::2]
        bad = ~((za > 0) & (zb < 1) & (za <= zb))
        if np.any(bad):
            b, j = np.argwhere(bad)[0]
            raise ConfigError(f"--params (joint {j + 1})", [float(za[b, j]), float(zb[b, j])],
                              "needs 0 < za <= zb < 1")
        return X

    def order_margin(self, X: np.ndarray) -> dict:
        """min_j (zb_j - za_j): the ordering margin, at the joint where it is smallest."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        B = X.shape[0]
        gap = X[:, 1::2] - X[:, 0::2]
        j = np.argmin(gap, axis=1)
        g = gap[np.arange(B), j]
        return {"order": (g, np.full(B, np.nan), j, g, np.zeros(B))}
