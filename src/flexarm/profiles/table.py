"""A sampled joint motion as a profile: quintic Hermite pieces between the samples.

``Table(n_joints, t=..., q=..., dq=..., ddq=...)`` is the motion through the samples
``(t_k, q_k, qdot_k, qddot_k)``, on every interval the quintic polynomial with those
values at both ends: the interpolant of the flexible simulator itself
(:func:`flexarm.dynamics._kernels.hermite5`), C2, exact for polynomials up to degree 5
(the optimal-control bound's cubics). Without rates and accelerations the samples are
interpolated by the quintic spline through q (``scipy.interpolate.make_interp_spline``,
k = 5) with zero rate and acceleration at both ends (rest to rest), and its rates and
accelerations at the samples define the pieces (the same quintic). No design variables:
the family has one member, its duration ``t[-1]`` must be the task's T, and it must start
and end at the task's poses (within :data:`POSE_TOL`).

``flexarm simulate --motion FILE.csv`` reads such a table (:func:`read_motion`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexarm.errors import ConfigError

from .base import Profile, as_batch
from .piecewise import PiecewisePoly

__all__ = ["POSE_TOL", "Table", "read_motion"]

POSE_TOL = 1e-6
"""Largest distance, rad, of the table's first and last angles from the task's poses."""


def _hermite_coef(w, q0, v0, a0, q1, v1, a1) -> np.ndarray:
    """Ascending coefficients (..., 6) of the quintic on [0, w] with the end values."""
    d = q1 - q0
    c3 = (20 * d - (8 * v1 + 12 * v0) * w - (3 * a0 - a1) * w**2) / (2 * w**3)
    c4 = (-30 * d + (14 * v1 + 16 * v0) * w + (3 * a0 - 2 * a1) * w**2) / (2 * w**4)
    c5 = (12 * d - 6 * (v1 + v0) * w - (a0 - a1) * w**2) / (2 * w**5)
    return np.stack([q0, v0, a0 / 2, c3, c4, c5], axis=-1)


@dataclass(frozen=True, eq=False)
class Table(Profile):
    """A sampled motion (see the module docstring).

    Parameters
    ----------
    n_joints : int
    t : array, shape (K,), optional
        Sample times, s: t[0] = 0, strictly increasing, K >= 2.
    q : array, shape (K, m), optional
        Joint angles, rad.
    dq, ddq : arrays, shape (K, m), optional
        Rates (rad/s) and accelerations (rad/s^2); both or neither.
    source : str
        What the user gave, for messages (e.g. ``"--motion run/motion.csv"``).
    """

    t: np.ndarray | None = None
    q: np.ndarray | None = None
    dq: np.ndarray | None = None
    ddq: np.ndarray | None = None
    source: str = "motion"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.t is None and self.q is None:
            return                      # the registry's empty member (no motion yet)
        src = self.source
        t = np.array(self.t, dtype=float)
        q = np.array(self.q, dtype=float)
        if q.ndim == 1:
            q = q[:, None]
        if t.ndim != 1 or t.size < 2 or q.shape != (t.size, self.n_joints):
            raise ConfigError(src, f"t {t.shape}, q {q.shape}",
                              f"needs t (K,) with K >= 2 and q (K, {self.n_joints})")
        if (self.dq is None) != (self.ddq is None):
            raise ConfigError(src, "dq" if self.ddq is None else "ddq",
                              "give both rates and accelerations, or neither")
        if not np.all(np.isfinite(t)) or not np.all(np.isfinite(q)):
            raise ConfigError(src, "non-finite values", "times and angles must be finite")
        if t[0] != 0.0:
            raise ConfigError(src, f"t[0] = {t[0]!r}", "the first time must be 0")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0)) + 2
            raise ConfigError(src, f"row {k}", "times must increase strictly")
        if self.dq is None:
            from scipy.interpolate import make_interp_spline

            rest = [(1, np.zeros(self.n_joints)), (2, np.zeros(self.n_joints))]
            if t.size < 3:
                raise ConfigError(src, f"{t.size} rows", "a quintic spline needs >= 3 rows")
            spl = make_interp_spline(t, q, k=5, bc_type=(rest, rest))
            dq, ddq = spl(t, 1), spl(t, 2)
        else:
            dq = np.array(self.dq, dtype=float).reshape(q.shape)
            ddq = np.array(self.ddq, dtype=float).reshape(q.shape)
            if not (np.all(np.isfinite(dq)) and np.all(np.isfinite(ddq))):
                raise ConfigError(src, "non-finite values", "rates and accelerations must "
                                  "be finite")
        for name, arr in (("t", t), ("q", q), ("dq", dq), ("ddq", ddq)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_params(self) -> int:
        return 0

    @property
    def param_names(self) -> list[str]:
        return []

    @property
    def duration(self) -> float:
        """t[-1], s."""
        self._need()
        return float(self.t[-1])

    def bounds(self):
        return np.zeros(0), np.zeros(0)

    def validate(self, X):
        if X is None or np.ndim(X) < 2:
            X = np.zeros((1, 0)) if X is None or np.size(X) == 0 else X
        return as_batch(X, 0)

    def _need(self) -> None:
        if self.t is None:
            raise ConfigError("profile table", "no motion",
                              "needs a sampled motion (t, q[, dq, ddq]): --motion FILE.csv")

    def pieces(self, X, q0, q1):
        """Quintic Hermite pieces in zeta = t / t[-1] (breaks at the samples)."""
        self._need()
        B = self.validate(X).shape[0]
        for name, pose, row in (("start", q0, self.q[0]), ("goal", q1, self.q[-1])):
            gap = np.abs(np.asarray(pose, float) - row)
            if np.any(gap > POSE_TOL):
                j = int(np.argmax(gap))
                raise ConfigError(self.source, f"q{j + 1} = {row[j]:.9g} rad at the "
                                  f"{name}", f"must equal the task's {name} pose "
                                  f"{float(pose[j]):.9g} rad (within {POSE_TOL:g} rad)")
        T = float(self.t[-1])
        z = self.t / T
        w = np.diff(z)[:, None]                                   # (K-1, 1)
        v, a = self.dq * T, self.ddq * T**2                       # zeta derivatives
        c = _hermite_coef(w, self.q[:-1], v[:-1], a[:-1], self.q[1:], v[1:], a[1:])
        coef = np.broadcast_to(np.swapaxes(c, 0, 1)[None], (B,) + c.shape[1:2] + c.shape[:1]
                               + (6,)).copy()
        breaks = np.broadcast_to(z, (B, self.n_joints, z.size)).copy()
        breaks[..., 0], breaks[..., -1] = 0.0, 1.0
        return PiecewisePoly(breaks, coef)


def read_motion(path: str | Path, n_joints: int) -> Table:
    """A :class:`Table` from a CSV with columns ``t, q1..qm`` (and optionally
    ``dq1..dqm, ddq1..ddqm``), e.g. the ``motion.csv`` of ``flexarm bound``.

    Raises
    ------
    ConfigError
        Unreadable file, missing columns, or a bad table (naming the file).
    """
    from flexarm import io

    source = f"--motion {path}"
    header, data = io.read_input_csv(path, source,
                                     ["t"] + [f"q{j + 1}" for j in range(n_joints)])

    def cols(prefix):
        names = [f"{prefix}{j + 1}" for j in range(n_joints)]
        if not all(c in header for c in names):
            return None
        return data[:, [header.index(c) for c in names]]

    return Table(n_joints=n_joints, t=data[:, header.index("t")], q=cols("q"), dq=cols("dq"),
                 ddq=cols("ddq"), source=source)
