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

Any family takes an input shaper (``shaper="zv" | "zvd" | "ei"``, options
``shaper_frequency`` and ``shaper_damping``): :mod:`.shaped`, :mod:`.shapers`.
"""

from __future__ import annotations

from flexarm.errors import ConfigError

from .base import PairProfile, Profile
from .bspline import BSpline
from .piecewise import PiecewisePoly, adapted_grid, real_roots_in
from .quintic import Quintic
from .shaped import ShapedProfile
from .spline import Spline
from .trapezoid import Trapezoid

__all__ = [
    "PROFILES",
    "BSpline",
    "PairProfile",
    "PiecewisePoly",
    "Profile",
    "Quintic",
    "ShapedProfile",
    "Spline",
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
}
"""Registry of profile families by name."""


#: Profile options of the input shaper (:mod:`.shaped`), taken by every family.
SHAPER_OPTIONS = ("shaper", "shaper_frequency", "shaper_damping")


def get_profile(name: str, n_joints: int, **options) -> Profile:
    """Profile family by name: one of ``PROFILES``.

    ``shaper`` ("zv", "zvd", "ei"; with ``shaper_frequency`` Hz and
    ``shaper_damping``) wraps the family in a :class:`~.shaped.ShapedProfile`, to be
    bound to a scenario and a duration (:func:`flexarm.shaping.bind`).
    """
    shaping = {k: options.pop(k) for k in SHAPER_OPTIONS if k in options}
    kind = shaping.get("shaper")
    if kind is None:
        extra = sorted(k for k, v in shaping.items() if v is not None)
        if extra:
            raise ConfigError("--" + extra[0].replace("_", "-"), shaping[extra[0]],
                              "needs --shaper zv|zvd|ei")
        return _family(name, n_joints, options)
    base = _family(name, n_joints, options)
    conflict = base.shaper_conflict()
    if conflict is not None:
        raise ConfigError("--shaper", kind, conflict)
    return ShapedProfile(n_joints=n_joints, base=base, shaper=kind,
                         frequency=shaping.get("shaper_frequency"),
                         damping=shaping.get("shaper_damping"))


def _family(name: str, n_joints: int, options: dict) -> Profile:
    try:
        cls = PROFILES[name]
    except KeyError:
        raise ConfigError("--profile", name, "must be one of " + ", ".join(PROFILES)) from None
    try:
        return cls(n_joints=n_joints, **options)
    except TypeError as exc:
        raise ConfigError(f"profile {name} options", sorted(options), str(exc)) from None
