"""Input-shaped profiles: any family's joint reference convolved with a shaper's impulses.

With impulses (A_i, t_i) (:class:`~.shapers.Shaper`) and the shaped motion
ending at T, the family's own motion q_u is run over [0, T - t_{n-1}] (shortened
by the shaper's duration) and the shaped reference is

.. math:: q_s(t) = \\sum_i A_i \\, q_u(t - t_i),

with q_u = q0 before its start and q1 after its end, so that q_s goes from q0 at
0 to q1 at T. In normalized time zeta = t / T, with zeta_i = t_i / T and
s = 1 - zeta_{n-1}: ``q_s(zeta) = sum_i A_i q_u((zeta - zeta_i) / s)``. Each term
is the family's piecewise polynomial shifted and stretched, so the sum is again
piecewise polynomial, of the same degree, on the union of the shifted breaks
(:meth:`ShapedProfile.pieces`): the exact kinematic margins and the adapted grid
of :mod:`.piecewise` apply unchanged. A shaped rest-to-rest motion is again
rest-to-rest, and the amplitudes being positive, it stays in the convex hull of
the family's values (joint ranges hold if they held).

The shaped shape depends on T (the impulse times are in seconds), so a profile
is bound to one duration (:meth:`ShapedProfile.bound`); the objectives that
search T (min-time, min-settled-time) do not take a shaper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from math import comb

import numpy as np

from flexarm.errors import ConfigError

from .base import Profile
from .piecewise import PiecewisePoly
from .shapers import SHAPERS, Shaper

__all__ = ["ShapedProfile"]


def _shift_matrix(a: np.ndarray, s: float, D: int) -> np.ndarray:
    """M (..., D + 1, D + 1) with ``sum_d c_d (a + v / s)^d = sum_e (c @ M)_e v^e``."""
    d = np.arange(D + 1)
    C = np.array([[comb(i, j) if i >= j else 0 for j in range(D + 1)] for i in range(D + 1)],
                 dtype=float)
    expo = d[:, None] - d[None, :]                                  # d - e
    ap = np.where(expo >= 0, a[..., None, None] ** np.maximum(expo, 0), 0.0)
    return C * ap * (1.0 / s) ** d[None, :]


@dataclass(frozen=True)
class ShapedProfile(Profile):
    """A profile family's motion convolved with an input shaper (module docstring).

    The design vector, its bounds, repair, validation and ordering margin are the
    family's.

    Parameters
    ----------
    base : Profile
        The family shaped.
    shaper : str
        "zv", "zvd" or "ei".
    frequency : float or None
        Mode frequency the shaper is tuned to, Hz; None until bound
        (:func:`flexarm.shaping.bind`, default: the first locked-joint mode).
    damping : float or None
        Damping ratio of that mode; None until bound.
    duration : float or None
        T, s: the end of the shaped motion; None until bound.
    """

    base: Profile | None = None
    shaper: str = "zvd"
    frequency: float | None = None
    damping: float | None = None
    duration: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.base, Profile) or isinstance(self.base, ShapedProfile):
            raise ConfigError("--shaper", self.shaper, "needs a profile family to shape")
        if self.shaper not in SHAPERS:
            raise ConfigError("--shaper", self.shaper, "must be one of " + ", ".join(SHAPERS))
        if self.frequency is not None or self.damping is not None:
            Shaper(self.shaper, 1.0 if self.frequency is None else self.frequency,
                   0.0 if self.damping is None else self.damping)       # validates
        if self.duration is not None:
            T = self.duration
            if not (isinstance(T, (int, float)) and math.isfinite(T) and T > 0):
                raise ConfigError("duration", T, "must be > 0 s for a shaped profile")
            if self.tuned and self.impulses()[1][-1] >= T:
                sh = self.as_shaper()
                raise ConfigError("--shaper", self.shaper,
                                  f"lasts {sh.duration:.4g} s at {sh.frequency:.4g} Hz, not "
                                  f"shorter than the motion's T = {T:.4g} s: give a longer "
                                  "T or a higher --shaper-frequency")

    # -- binding ------------------------------------------------------------------
    @property
    def tuned(self) -> bool:
        """Whether the frequency and the damping are known."""
        return self.frequency is not None and self.damping is not None

    def bound(self, frequency: float, damping: float, duration: float) -> ShapedProfile:
        """The profile tuned to ``frequency`` (Hz), ``damping`` and ending at ``duration`` (s)."""
        return replace(self, frequency=float(frequency), damping=float(damping),
                       duration=float(duration))

    def as_shaper(self) -> Shaper:
        """The :class:`~.shapers.Shaper` of a tuned profile."""
        if not self.tuned:
            raise ConfigError("--shaper", self.shaper, "is not tuned to a frequency yet "
                              "(flexarm.shaping.bind)")
        return Shaper(self.shaper, float(self.frequency), float(self.damping))

    def impulses(self) -> tuple[np.ndarray, np.ndarray]:
        """Amplitudes (n,) and times (n,), s."""
        return self.as_shaper().impulses()

    # -- the design vector: the family's ------------------------------------------------
    @property
    def n_params(self) -> int:
        return self.base.n_params

    @property
    def param_names(self) -> list[str]:
        return self.base.param_names

    def bounds(self):
        return self.base.bounds()

    def for_task(self, q0, q1, lower, upper):
        return replace(self, base=self.base.for_task(q0, q1, lower, upper))

    def repair(self, X):
        return self.base.repair(X)

    def validate(self, X):
        return self.base.validate(X)

    def order_margin(self, X):
        return self.base.order_margin(X)

    # -- the motion -------------------------------------------------------------------
    def pieces(self, X, q0, q1) -> PiecewisePoly:
        """The shaped motion's pieces on the union of the shifted breaks.

        Returns
        -------
        PiecewisePoly
            breaks (B, m, n (P + 1)), coef (B, m, n (P + 1) - 1, D + 1) for a family
            with P pieces of degree D and a shaper of n impulses.
        """
        if self.duration is None:
            raise ConfigError("--shaper", self.shaper, "is not bound to a duration yet "
                              "(flexarm.shaping.bind)")
        A, t = self.impulses()
        zi = t / float(self.duration)
        s = 1.0 - zi[-1]
        q0 = np.asarray(q0, dtype=float)
        q1 = np.asarray(q1, dtype=float)
        pp = self.base.pieces(X, q0, q1)
        B, m, P, D = pp.shape
        br = pp.breaks
        Z = np.sort(np.concatenate([z + s * br for z in zi], axis=-1), axis=-1)
        Z = np.clip(Z, 0.0, 1.0)
        Z[..., 0] = 0.0
        Z[..., -1] = 1.0
        start = Z[..., :-1]
        mid = 0.5 * (Z[..., :-1] + Z[..., 1:])                        # (B, m, Q)
        coef = np.zeros(start.shape + (D + 1,))
        inner = br[..., 1:P]                                           # (B, m, P - 1)
        for A_i, z_i in zip(A, zi, strict=True):
            u = (mid - z_i) / s
            before = u <= 0.0
            after = u >= 1.0
            k = (u[..., None] >= inner[..., None, :]).sum(-1)           # (B, m, Q)
            c = np.take_along_axis(pp.coef, k[..., None], axis=2)       # (B, m, Q, D + 1)
            a = (start - z_i) / s - np.take_along_axis(br, k, axis=-1)
            shifted = np.einsum("...d,...de->...e", c, _shift_matrix(a, s, D))
            inside = ~(before | after)
            coef += A_i * np.where(inside[..., None], shifted, 0.0)
            coef[..., 0] += A_i * np.where(before, q0[None, :, None],
                                           np.where(after, q1[None, :, None], 0.0))
        return PiecewisePoly(Z, coef)

    def to_dict(self) -> dict:
        """The shaper's description (:meth:`~.shapers.Shaper.to_dict`) and T."""
        out = self.as_shaper().to_dict() if self.tuned else {"kind": self.shaper}
        out["motion_duration_s"] = self.duration
        return out
