"""Piecewise-polynomial view of a joint profile, exact extrema and the adapted grid.

Every profile family can describe its design vectors as piecewise polynomials
in normalized time zeta (:class:`PiecewisePoly`). The planning layer uses that
view twice:

* kinematic limits (joint range, velocity, acceleration, singularity) are
  checked *exactly*: the extrema of q, q' and q'' on each piece are at the piece
  ends or at real roots of the next derivative inside the piece
  (:meth:`PiecewisePoly.extrema`);
* the torque and every other sampled quantity are evaluated on a grid adapted
  to the pieces (:func:`adapted_grid`): every interval between consecutive
  break points of any joint gets the same number of samples, however narrow, so
  a blend narrower than a uniform grid's spacing cannot slip between samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PiecewisePoly", "adapted_grid", "hermite_coefficients", "hermite_pieces",
           "real_roots_in"]


@dataclass(frozen=True)
class PiecewisePoly:
    """Piecewise polynomials q(zeta) per candidate and joint, in local ascending powers.

    On piece k (``breaks[..., k] <= zeta <= breaks[..., k + 1]``)

    .. math:: q(\\zeta) = \\sum_{d=0}^{D} c_{k,d} (\\zeta - \\zeta_k)^d .

    Attributes
    ----------
    breaks : array, shape (B, m, P + 1)
        Normalized break times: ``breaks[..., 0] = 0``, ``breaks[..., -1] = 1``,
        non-decreasing; zero-width pieces are allowed.
    coef : array, shape (B, m, P, D + 1)
        ``coef[b, j, k, d]``: coefficient of ``(zeta - breaks[b, j, k])**d``.
    """

    breaks: np.ndarray
    coef: np.ndarray

    def __post_init__(self) -> None:
        br = np.asarray(self.breaks, dtype=float)
        co = np.asarray(self.coef, dtype=float)
        if br.ndim != 3 or co.ndim != 4 or co.shape[:3] != br.shape[:2] + (br.shape[2] - 1,):
            raise ValueError(f"breaks {br.shape} and coef {co.shape} do not match "
                             "(B, m, P + 1) and (B, m, P, D + 1)")
        if br.shape[2] < 2 or co.shape[3] < 1:
            raise ValueError("a PiecewisePoly needs >= 1 piece and >= 1 coefficient")
        if np.any(np.diff(br, axis=-1) < 0):
            raise ValueError("breaks must be non-decreasing")
        if not (np.all(br[..., 0] == 0.0) and np.all(br[..., -1] == 1.0)):
            raise ValueError("breaks must start at 0 and end at 1")
        object.__setattr__(self, "breaks", br)
        object.__setattr__(self, "coef", co)

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(B, m, P, D)."""
        B, m, P, D1 = self.coef.shape
        return B, m, P, D1 - 1

    @property
    def widths(self) -> np.ndarray:
        """Piece widths, shape (B, m, P)."""
        return np.diff(self.breaks, axis=-1)

    def derivative(self) -> PiecewisePoly:
        """The zeta-derivative, degree D - 1 (a zero polynomial of degree 0 for D = 0)."""
        B, m, P, D = self.shape
        if D == 0:
            return PiecewisePoly(self.breaks, np.zeros((B, m, P, 1)))
        d = np.arange(1, D + 1, dtype=float)
        return PiecewisePoly(self.breaks, self.coef[..., 1:] * d)

    def _local(self, zeta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Piece index (B, m, N) and local variable (B, m, N) of zeta (B, N)."""
        z = np.asarray(zeta, dtype=float)
        B, m, P, _ = self.shape
        z = np.broadcast_to(z, (B, z.shape[-1])) if z.ndim == 1 else z
        inner = self.breaks[..., 1:P]                           # (B, m, P - 1)
        k = (z[:, None, :, None] >= inner[:, :, None, :]).sum(-1)   # (B, m, N)
        start = np.take_along_axis(self.breaks, k, axis=-1)
        return k, z[:, None, :] - start

    def _horner(self, k: np.ndarray, u: np.ndarray) -> np.ndarray:
        c = np.take_along_axis(self.coef, k[..., None], axis=2)   # (B, m, N, D + 1)
        out = c[..., -1].copy()
        for d in range(c.shape[-1] - 2, -1, -1):
            out = out * u + c[..., d]
        return out

    def value(self, zeta: np.ndarray) -> np.ndarray:
        """q at zeta (B, N) or (N,); shape (B, N, m)."""
        k, u = self._local(zeta)
        return np.swapaxes(self._horner(k, u), 1, 2)

    def evaluate(self, zeta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q' and q'' at zeta.

        Parameters
        ----------
        zeta : array, shape (B, N) or (N,)

        Returns
        -------
        q, dq, ddq : arrays, shape (B, N, m)
        """
        k, u = self._local(zeta)
        c = np.take_along_axis(self.coef, k[..., None], axis=2)   # (B, m, N, D + 1)
        D = c.shape[-1] - 1
        q = c[..., D].copy()
        dq = np.zeros_like(q)
        ddq = np.zeros_like(q)
        for d in range(D - 1, -1, -1):          # Horner for p, p' and p'' together
            ddq = ddq * u + 2.0 * dq
            dq = dq * u + q
            q = q * u + c[..., d]
        return tuple(np.swapaxes(a, 1, 2) for a in (q, dq, ddq))

    def extrema(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Exact minimum and maximum of q on each piece.

        Candidates are the piece ends and the real roots of q' inside the piece
        (:func:`real_roots_in`).

        Returns
        -------
        lo, hi : arrays, shape (B, m, P)
            Smallest and largest value on the piece.
        z_lo, z_hi : arrays, shape (B, m, P)
            Normalized times where they are taken.
        """
        w = self.widths
        roots = real_roots_in(self.derivative().coef, w)           # (B, m, P, R)
        cand = np.concatenate([np.zeros(w.shape + (1,)), w[..., None], roots], axis=-1)
        ok = np.isfinite(cand)
        u = np.where(ok, cand, 0.0)
        c = self.coef
        v = np.broadcast_to(c[..., -1:], u.shape).copy()
        for d in range(c.shape[-1] - 2, -1, -1):
            v = v * u + c[..., d:d + 1]
        vlo = np.where(ok, v, np.inf)
        vhi = np.where(ok, v, -np.inf)
        ilo = np.argmin(vlo, axis=-1)[..., None]
        ihi = np.argmax(vhi, axis=-1)[..., None]
        z0 = self.breaks[..., :-1]
        return (np.take_along_axis(vlo, ilo, -1)[..., 0], np.take_along_axis(vhi, ihi, -1)[..., 0],
                z0 + np.take_along_axis(u, ilo, -1)[..., 0],
                z0 + np.take_along_axis(u, ihi, -1)[..., 0])

    def peak_abs(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact max |q| over [0, 1] per candidate and joint.

        Returns
        -------
        peak : array, shape (B, m)
        zeta : array, shape (B, m)
            Where it is taken.
        """
        lo, hi, zlo, zhi = self.extrema()
        a = np.where(-lo > hi, -lo, hi)
        z = np.where(-lo > hi, zlo, zhi)
        k = np.argmax(a, axis=-1)[..., None]
        return np.take_along_axis(a, k, -1)[..., 0], np.take_along_axis(z, k, -1)[..., 0]


def _quadratic_roots(c0, c1, c2):
    """Real roots of c0 + c1 u + c2 u^2 (nan where none), shape (..., 2)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = c1 * c1 - 4 * c2 * c0
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        # numerically stable form; q = -(c1 + sign(c1) sqrt(disc)) / 2
        qq = -0.5 * (c1 + np.where(c1 >= 0, 1.0, -1.0) * sq)
        r1 = np.where(c2 != 0, qq / c2, np.where(c1 != 0, -c0 / c1, np.nan))
        r2 = np.where(c2 != 0, np.where(qq != 0, c0 / qq, r1), np.nan)
    return np.stack([r1, r2], axis=-1)


def real_roots_in(coef: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Real roots of polynomials inside their pieces (0, width).

    Degree <= 2: closed form. Higher degree: eigenvalues of the companion matrix,
    batched over all polynomials of the same effective degree (leading
    coefficients below 1e-13 of the largest, in the piece-scaled variable, are
    dropped so that zero leading terms do not create spurious roots).

    Parameters
    ----------
    coef : array, shape (..., n + 1)
        Ascending coefficients of polynomials in the local variable u.
    width : array, shape (...)
        Piece widths (>= 0).

    Returns
    -------
    array, shape (..., max(n, 1))
        Roots in the open interval (0, width), nan elsewhere.
    """
    coef = np.asarray(coef, dtype=float)
    width = np.asarray(width, dtype=float)
    n = coef.shape[-1] - 1
    R = max(n, 1)
    out = np.full(coef.shape[:-1] + (R,), np.nan)
    if n == 0:
        return out
    if n <= 2:
        c = [coef[..., i] for i in range(n + 1)] + [np.zeros(coef.shape[:-1])] * (2 - n)
        r = _quadratic_roots(c[0], c[1], c[2])[..., :R]
    else:
        # scale to x = u / w in [0, 1] so that the size test is meaningful
        w = np.where(width > 0, width, 1.0)[..., None]
        s = coef * w ** np.arange(n + 1)
        big = np.max(np.abs(s), axis=-1, keepdims=True)
        nz = np.abs(s) > 1e-13 * np.where(big > 0, big, 1.0)
        deg = np.where(nz.any(-1), n - np.argmax(nz[..., ::-1], axis=-1), 0)
        flat_s = s.reshape(-1, n + 1)
        flat_deg = deg.reshape(-1)
        rx = np.full((flat_s.shape[0], R), np.nan)
        for dd in range(1, n + 1):
            idx = np.nonzero(flat_deg == dd)[0]
            if idx.size == 0:
                continue
            cs = flat_s[idx, :dd + 1]
            if dd <= 2:
                c2 = cs[:, 2] if dd == 2 else np.zeros(idx.size)
                rx[idx, :2] = _quadratic_roots(cs[:, 0], cs[:, 1], c2)
                continue
            comp = np.zeros((idx.size, dd, dd))
            comp[:, 1:, :-1] = np.eye(dd - 1)
            comp[:, :, -1] = -cs[:, :dd] / cs[:, dd:dd + 1]
            ev = np.linalg.eigvals(comp)
            real = np.abs(ev.imag) <= 1e-7 * np.maximum(1.0, np.abs(ev.real))
            rr = np.where(real, ev.real, np.nan)
            # one Newton polish step on the scaled polynomial
            p = np.zeros_like(rr)
            dp = np.zeros_like(rr)
            for d in range(dd, -1, -1):
                dp = dp * rr + p
                p = p * rr + cs[:, d:d + 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(dp != 0, p / dp, 0.0)
            rx[idx, :dd] = rr - step
        r = rx.reshape(coef.shape[:-1] + (R,)) * w
    inside = (r > 0) & (r < width[..., None])
    out[...] = np.where(inside, r, np.nan)
    return out


def adapted_grid(pp: PiecewisePoly, per_piece: int) -> np.ndarray:
    """Normalized-time grid with ``per_piece`` samples between consecutive break points.

    For candidate b let K be the sorted concatenation of ``breaks[b, j, :]`` over
    all joints j (length m (P + 1), duplicates kept). For each consecutive pair
    (K_i, K_{i+1}) the points ``K_i + (K_{i+1} - K_i) k / per_piece``,
    k = 0 .. per_piece - 1, are placed; then 1.0 is appended. Every blend thus
    gets its own dense samples whatever its width (zero-width intervals give
    repeated points, harmless for maxima).

    Parameters
    ----------
    pp : PiecewisePoly
        With breaks of shape (B, m, P + 1).
    per_piece : int
        >= 1.

    Returns
    -------
    array, shape (B, N)
        Non-decreasing, N = (m (P + 1) - 1) per_piece + 1.
    """
    per_piece = int(per_piece)
    if per_piece < 1:
        raise ValueError(f"per_piece must be >= 1, got {per_piece}")
    B = pp.breaks.shape[0]
    K = np.sort(pp.breaks.reshape(B, -1), axis=-1)              # (B, L)
    frac = np.arange(per_piece) / per_piece
    z = K[:, :-1, None] + np.diff(K, axis=-1)[:, :, None] * frac  # (B, L - 1, per_piece)
    return np.concatenate([z.reshape(B, -1), np.ones((B, 1))], axis=-1)


def hermite_coefficients(t: np.ndarray, q: np.ndarray, dq: np.ndarray,
                         ddq: np.ndarray) -> np.ndarray:
    """Quintic Hermite interpolant of samples: per interval the quintic matching q, q_dot
    and q_ddot at both ends (as :func:`flexarm.dynamics._kernels.hermite5`).

    Parameters
    ----------
    t : array, shape (N,)
        Strictly increasing times, s.
    q, dq, ddq : arrays, shape (N, m)

    Returns
    -------
    array, shape (N - 1, m, 6)
        Ascending coefficients in the local time s = t - t_k (s).
    """
    d = np.diff(t)[:, None]                               # (N - 1, 1) s
    c0, c1, c2 = q[:-1], dq[:-1], ddq[:-1] / 2
    r = q[1:] - (c0 + c1 * d + c2 * d**2)                 # residuals at s = d
    dv = dq[1:] - (c1 + 2 * c2 * d)
    da = ddq[1:] - 2 * c2
    c3 = (20 * r - 8 * dv * d + da * d**2) / (2 * d**3)
    c4 = (-30 * r + 14 * dv * d - 2 * da * d**2) / (2 * d**4)
    c5 = (12 * r - 6 * dv * d + da * d**2) / (2 * d**5)
    return np.stack([c0, c1, c2, c3, c4, c5], axis=-1)


def hermite_pieces(t: np.ndarray, q: np.ndarray, dq: np.ndarray,
                   ddq: np.ndarray) -> PiecewisePoly:
    """The quintic Hermite interpolant of samples (:func:`hermite_coefficients`) as
    pieces on zeta = t / t[-1] (t[0] = 0).

    Returns
    -------
    PiecewisePoly
        breaks (1, m, N), coef (1, m, N - 1, 6) in powers of the local zeta.
    """
    T = float(t[-1])
    coef = hermite_coefficients(t, q, dq, ddq) * T ** np.arange(6)
    m = q.shape[1]
    breaks = np.asarray(t, float) / T
    breaks[0], breaks[-1] = 0.0, 1.0
    return PiecewisePoly(np.broadcast_to(breaks, (1, m, breaks.size)).copy(),
                         np.transpose(coef, (1, 0, 2))[None].copy())
