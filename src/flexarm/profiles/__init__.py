"""Joint profiles on normalized time zeta = t / T (Section 4).

A profile maps a batch of design vectors ``x`` (shape (B, n_params)) and a grid
``zeta`` (shape (N,) or (B, N)) to q, q' = dq/dzeta and q'' = d2q/dzeta2, each
of shape (B, N, m). Time derivatives follow from q_dot = q'/T and
q_ddot = q''/T^2 (eq. 3.3). Every family also gives its motion as piecewise
polynomials (:meth:`Profile.pieces`, :class:`PiecewisePoly`), from which the
planning layer checks kinematic limits exactly and builds the
:func:`adapted_grid` of the sampled constraints.

Each family owns its design vector (``bounds``, ``repair``, ``validate``,
``order_margin``). A new family is one module plus one line in
:data:`PROFILES`.

Families
--------
trapezoid
    The smooth trapezoid of eq. (4.1), :mod:`.trapezoid`.
spline
    A clamped cubic spline per joint, :mod:`.spline` (ERRATA item 6).
quintic
    Rest-to-rest quintic, no design variables, :mod:`.quintic`.
bspline
    Clamped quintic B-spline with K free control points per joint, :mod:`.bspline`.
table
    A sampled motion (t, q[, qdot, qddot]), quintic Hermite pieces, :mod:`.table`.
"""

from __future__ import annotations

from flexarm.errors import ConfigError

from .base import PairProfile, Profile
from .bspline import BSpline
from .piecewise import PiecewisePoly, adapted_grid, real_roots_in
from .quintic import Quintic
from .spline import Spline
from .table import Table
from .trapezoid import Trapezoid

__all__ = [
    "PROFILES",
    "BSpline",
    "PairProfile",
    "PiecewisePoly",
    "Profile",
    "Quintic",
    "Spline",
    "Table",
    "Trapezoid",
    "adapted_grid",
    "get_profile",
    "real_roots_in",
]

PROFILES: dict[str, type[Profile]] = {
    "trapezoid": Trapezoid,
    "spline": Spline,
    "quintic": Quintic,
    "bspline": BSpline,
    "table": Table,
}
"""Registry of profile families by name."""


def get_profile(name: str, n_joints: int, **options) -> Profile:
    """Profile family by name: one of ``PROFILES``."""
    try:
        cls = PROFILES[name]
    except KeyError:
        raise ConfigError("--profile", name, "must be one of " + ", ".join(PROFILES)) from None
    try:
        return cls(n_joints=n_joints, **options)
    except TypeError as exc:
        raise ConfigError(f"profile {name} options", sorted(options), str(exc)) from None
