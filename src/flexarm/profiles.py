"""Joint profiles on normalized time zeta = t / T (Section 4).

A profile maps a batch of design vectors ``x`` (shape (B, n_params)) and a grid
``zeta`` (shape (N,)) to q, q' = dq/dzeta and q'' = d2q/dzeta2, each of shape
(B, N, m). Time derivatives follow from q_dot = q'/T and q_ddot = q''/T^2
(eq. 3.3).

Families
--------
trapezoid
    The smooth trapezoid of eq. (4.1), design vector (za1, zb1, ..., zam, zbm)
    with 0 < za <= zb < 1 per joint. Quartic blends: q, q', q'' continuous,
    q'(0) = q'(1) = 0 and q''(0) = q''(1) = 0.
spline
    A clamped cubic spline per joint (zero end velocities). The paper does not
    state its parameterization (ERRATA item 6); flexarm offers two, each with
    the paper's design vector (za1, zb1, ..., zam, zbm):

    * ``"blend"`` (default): knots at zeta = 0, za, zb, 1 with the values the
      smooth trapezoid takes at its blend points, q0 + D za/(1 + zb - za) and
      q0 + D (2 zb - za)/(1 + zb - za). The spline is the C2 cubic through the
      trapezoid's corners, so both profiles share the meaning of (za, zb).
    * ``"via"``: knots at the fixed times 1/3 and 2/3 with the values
      q0 + D za and q0 + D zb (za, zb are fractions of the motion done).
quintic
    Rest-to-rest quintic q0 + D (10 z^3 - 15 z^4 + 6 z^5); no design variables.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from flexarm.errors import ConfigError

__all__ = [
    "PROFILES",
    "Profile",
    "Quintic",
    "Spline",
    "Trapezoid",
    "get_profile",
]


def _as_batch(x: np.ndarray, n_params: int) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != n_params:
        raise ConfigError("--params", x.tolist(), f"needs {n_params} values per design vector")
    return x


def _check_pairs(x: np.ndarray, strict: bool) -> tuple[np.ndarray, np.ndarray]:
    za, zb = x[:, 0::2], x[:, 1::2]
    bad = ~((za > 0) & (zb < 1) & ((za < zb) if strict else (za <= zb)))
    if np.any(bad):
        b, j = np.argwhere(bad)[0]
        rel = "<" if strict else "<="
        raise ConfigError(f"--params (joint {j + 1})", [float(za[b, j]), float(zb[b, j])],
                          f"needs 0 < za {rel} zb < 1")
    return za, zb


@dataclass(frozen=True)
class Profile:
    """Base class: a joint-profile family for an m-joint arm."""

    n_joints: int

    @property
    def n_params(self) -> int:
        """Length of the design vector."""
        raise NotImplementedError

    @property
    def param_names(self) -> list[str]:
        """Names of the design variables, in order."""
        raise NotImplementedError

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the design vector, each shape (n_params,)."""
        eps = 1e-3
        return np.full(self.n_params, eps), np.full(self.n_params, 1.0 - eps)

    def repair(self, x: np.ndarray) -> np.ndarray:
        """Sort each (za, zb) pair so that za <= zb; shape (B, n_params) kept."""
        x = np.array(x, dtype=float, copy=True)
        if self.n_params:
            pairs = x.reshape(x.shape[:-1] + (self.n_joints, 2))
            x = np.sort(pairs, axis=-1).reshape(x.shape)
        return x

    def validate(self, x: np.ndarray) -> np.ndarray:
        """Check a batch of design vectors; returns it as shape (B, n_params)."""
        x = _as_batch(x, self.n_params)
        if self.n_params:
            _check_pairs(x, strict=False)
        return x

    def evaluate(self, x: np.ndarray, zeta: np.ndarray, q0: np.ndarray,
                 q1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Profile values and zeta-derivatives.

        Parameters
        ----------
        x : array, shape (B, n_params) or (n_params,)
        zeta : array, shape (N,)
            Normalized times in [0, 1].
        q0, q1 : array, shape (m,)
            Start and goal joint angles.

        Returns
        -------
        q, dq, ddq : arrays, shape (B, N, m)
        """
        raise NotImplementedError


@dataclass(frozen=True)
class _PairProfile(Profile):
    """A family whose design vector is one (za, zb) pair per joint."""

    @property
    def n_params(self) -> int:
        return 2 * self.n_joints

    @property
    def param_names(self) -> list[str]:
        return [f"{s}{j + 1}" for j in range(self.n_joints) for s in ("za", "zb")]


@dataclass(frozen=True)
class Trapezoid(_PairProfile):
    """Smooth trapezoidal profile, eq. (4.1)."""

    def evaluate(self, x, zeta, q0, q1):
        x = self.validate(x)
        za, zb = _check_pairs(x, strict=False)
        za = za[:, None, :]
        zb = zb[:, None, :]
        z = np.asarray(zeta, dtype=float)[None, :, None]
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        c = 1.0 / (1.0 + zb - za)
        # acceleration blend 0 <= z < za
        s1 = z / za
        f1 = c * za * (2 * s1**3 - s1**4)
        g1 = c * (6 * s1**2 - 4 * s1**3)
        h1 = c * (12 * s1 - 12 * s1**2) / za
        # cruise za <= z < zb
        f2 = c * (2 * z - za)
        g2 = 2 * c + 0 * z
        h2 = 0 * z + 0 * za
        # deceleration blend zb <= z <= 1, in the reversed variable u = 1 - z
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
class Spline(_PairProfile):
    """Clamped cubic spline through two interior knots (see module docstring)."""

    parameterization: Literal["blend", "via"] = "blend"
    min_gap: float = 1e-3

    def __post_init__(self) -> None:
        if self.parameterization not in ("blend", "via"):
            raise ConfigError("profile.parameterization", self.parameterization,
                              "must be 'blend' or 'via'")

    def knots(self, x: np.ndarray, q0: np.ndarray, q1: np.ndarray):
        """Knot times and values, each shape (B, m, 4)."""
        x = self.validate(x)
        za, zb = _check_pairs(x, strict=False)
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

    def evaluate(self, x, zeta, q0, q1):
        t, y = self.knots(x, q0, q1)
        s = _clamped_spline_slopes(t, y)
        z = np.asarray(zeta, dtype=float)
        f, g, h = _hermite(t, y, s, z)          # (B, m, N)
        return (np.swapaxes(f, -1, -2), np.swapaxes(g, -1, -2), np.swapaxes(h, -1, -2))


@dataclass(frozen=True)
class Quintic(Profile):
    """Rest-to-rest quintic polynomial (zero end velocity and acceleration)."""

    @property
    def n_params(self) -> int:
        return 0

    @property
    def param_names(self) -> list[str]:
        return []

    def bounds(self):
        return np.zeros(0), np.zeros(0)

    def evaluate(self, x, zeta, q0, q1):
        x = self.validate(np.zeros((1, 0)) if x is None or np.size(x) == 0 else x)
        B = x.shape[0]
        z = np.asarray(zeta, dtype=float)[None, :, None]
        q0 = np.asarray(q0, dtype=float)
        d = np.asarray(q1, dtype=float) - q0
        f = 10 * z**3 - 15 * z**4 + 6 * z**5
        g = 30 * z**2 - 60 * z**3 + 30 * z**4
        h = 60 * z - 180 * z**2 + 120 * z**3
        shape = (B, z.shape[1], len(q0))
        return (np.broadcast_to(q0 + d * f, shape).copy(), np.broadcast_to(d * g, shape).copy(),
                np.broadcast_to(d * h, shape).copy())


PROFILES = {"trapezoid": Trapezoid, "spline": Spline, "quintic": Quintic}


def get_profile(name: str, n_joints: int, **options) -> Profile:
    """Profile family by name: one of ``PROFILES``."""
    try:
        cls = PROFILES[name]
    except KeyError:
        raise ConfigError("--profile", name, "must be one of " + ", ".join(PROFILES)) from None
    return cls(n_joints=n_joints, **options)
