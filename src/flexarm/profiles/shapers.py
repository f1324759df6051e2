"""Input shapers: ZV, ZVD and EI impulse sequences, and their residual vibration.

A shaper is a sequence of impulses (amplitudes A_i >= 0, sum 1, at times
t_0 = 0 < t_1 < ... < t_{n-1}). Convolving a command with it leaves a
second-order mode of natural circular frequency omega and damping ratio zeta
with the residual vibration (Singer & Seering 1990, eq. 4)

.. math:: V(\\omega, \\zeta) = e^{-\\zeta \\omega t_{n-1}}
          \\left| \\sum_i A_i e^{(\\zeta \\omega + i \\omega_d) t_i} \\right|,
          \\qquad \\omega_d = \\omega \\sqrt{1 - \\zeta^2},

relative to a single impulse (:func:`residual_vibration`). With
``K = exp(-zeta pi / sqrt(1 - zeta^2))`` and the damped period
``T_d = 2 pi / omega_d`` (closed forms, Singer & Seering 1990; Singhose,
Seering & Singer 1994):

* ZV: ``A = (1, K) / (1 + K)``, ``t = (0, T_d / 2)``: V = 0 at omega;
* ZVD: ``A = (1, 2K, K^2) / (1 + K)^2``, ``t = (0, T_d / 2, T_d)``: V = 0 and
  dV/domega = 0 at omega;
* EI (extra insensitive, tolerance ``V_tol``, default 5 %): undamped, ``A = ((1 + V_tol) / 4,
  (1 - V_tol) / 2, (1 + V_tol) / 4)``, ``t = (0, T_d / 2, T_d)``: V = V_tol at omega, a
  maximum there, and V = 0 at two frequencies on either side. With damping the same
  conditions (sum A = 1, V(omega) = V_tol, dV/domega(omega) = 0, zero residual at two
  frequencies, 7 equations) are solved for (A_0, A_1, A_2, t_1, t_2) and the two zeros
  from the undamped closed form with the amplitudes weighted by 1, K, K^2 (the common
  approximation), instead of using published curve fits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from flexarm.errors import ConfigError

__all__ = ["EI_TOLERANCE", "SHAPERS", "Shaper", "residual_vibration"]

SHAPERS = ("zv", "zvd", "ei")
"""Names of the shapers, ``--shaper``."""

EI_TOLERANCE = 0.05
"""V_tol of the EI shaper: the residual allowed at the design frequency (Singhose's 5 %)."""


def residual_vibration(amplitudes, times, omega, zeta: float = 0.0) -> np.ndarray:
    """Residual vibration V of a shaper on a mode, relative to one unit impulse.

    Parameters
    ----------
    amplitudes, times : arrays, shape (n,)
        Impulse amplitudes and times, s.
    omega : float or array, shape (K,)
        Natural circular frequencies of the mode, rad/s.
    zeta : float
        Damping ratio of the mode, in [0, 1).

    Returns
    -------
    array, shape of ``omega``
        V(omega, zeta) of Singer & Seering (module docstring).
    """
    A = np.asarray(amplitudes, dtype=float)
    t = np.asarray(times, dtype=float)
    w = np.asarray(omega, dtype=float)
    wd = w * math.sqrt(1.0 - zeta * zeta)
    ph = np.exp(np.multiply.outer(zeta * w, t - t[-1]) + 1j * np.multiply.outer(wd, t))
    return np.abs(ph @ A)


def _ei_undamped(v: float) -> tuple[np.ndarray, np.ndarray]:
    """EI amplitudes and times (in units of T_d) without damping (closed form)."""
    return (np.array([(1 + v) / 4, (1 - v) / 2, (1 + v) / 4]), np.array([0.0, 0.5, 1.0]))


@lru_cache(maxsize=64)
def _ei_damped(zeta: float, v: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """EI amplitudes and times (units of T_d, omega = 2 pi / sqrt(1 - zeta^2)) with damping.

    Solves the seven EI conditions (module docstring) with scipy's ``fsolve``.
    """
    from scipy.optimize import fsolve

    s = math.sqrt(1.0 - zeta * zeta)
    w0 = 2.0 * math.pi / s                 # natural frequency giving T_d = 1
    K = math.exp(-zeta * math.pi / s)
    A0, _ = _ei_undamped(v)
    A0 = A0 * np.array([1.0, K, K * K])
    A0 = A0 / A0.sum()
    # the undamped zeros: cos(w tau) = -(1 - v) / (1 + v), tau = T_d / 2
    c = math.acos(-(1 - v) / (1 + v))
    guess = np.array([*A0, 0.5, 1.0, w0 * c / math.pi, w0 * (2 * math.pi - c) / math.pi])
    lam = zeta + 1j * s

    def R(A, t, w):
        return np.sum(A * np.exp(lam * w * t))

    def eqs(p):
        A = p[:3]
        t = np.array([0.0, p[3], p[4]])
        wl, wh = p[5], p[6]
        r = R(A, t, w0)
        dr = np.sum(A * t * lam * np.exp(lam * w0 * t))
        scale = math.exp(-zeta * w0 * t[-1])
        V2 = scale**2 * abs(r) ** 2
        dV2 = scale**2 * (-2 * zeta * t[-1] * abs(r) ** 2 + 2 * (np.conj(r) * dr).real)
        rl, rh = R(A, t, wl), R(A, t, wh)
        return [A.sum() - 1.0, math.sqrt(max(V2, 0.0)) - v, dV2, rl.real, rl.imag,
                rh.real, rh.imag]

    sol, _, ok, msg = fsolve(eqs, guess, full_output=True, xtol=1e-13)
    res = np.max(np.abs(eqs(sol)))
    if ok != 1 or res > 1e-9 or np.any(sol[:3] <= 0) or not 0 < sol[3] < sol[4]:
        raise ConfigError("--shaper-damping", zeta, f"the EI shaper has no solution ({msg})")
    return tuple(sol[:3].tolist()), (0.0, float(sol[3]), float(sol[4]))


@dataclass(frozen=True)
class Shaper:
    """An input shaper tuned to one mode.

    Parameters
    ----------
    kind : {"zv", "zvd", "ei"}
    frequency : float
        Natural frequency of the mode, Hz (> 0).
    damping : float
        Damping ratio of the mode, in [0, 1).
    tolerance : float
        V_tol of the EI shaper, in (0, 1) (ignored by ZV and ZVD).
    """

    kind: str
    frequency: float
    damping: float = 0.0
    tolerance: float = EI_TOLERANCE

    def __post_init__(self) -> None:
        if self.kind not in SHAPERS:
            raise ConfigError("--shaper", self.kind, "must be one of " + ", ".join(SHAPERS))
        f = self.frequency
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) \
                or f <= 0:
            raise ConfigError("--shaper-frequency", f, "must be a frequency > 0, Hz")
        z = self.damping
        if isinstance(z, bool) or not isinstance(z, (int, float)) or not 0.0 <= z < 1.0:
            raise ConfigError("--shaper-damping", z, "must be a damping ratio in [0, 1)")
        v = self.tolerance
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 < v < 1.0:
            raise ConfigError("shaper tolerance", v, "must be in (0, 1)")
        object.__setattr__(self, "frequency", float(f))
        object.__setattr__(self, "damping", float(z))

    @property
    def omega(self) -> float:
        """Natural circular frequency, rad/s."""
        return 2.0 * math.pi * self.frequency

    @property
    def damped_period(self) -> float:
        """T_d = 2 pi / omega_d, s."""
        return 2.0 * math.pi / (self.omega * math.sqrt(1.0 - self.damping**2))

    def impulses(self) -> tuple[np.ndarray, np.ndarray]:
        """Amplitudes (n,) and times (n,), s, of the impulses (closed forms, module doc)."""
        z = self.damping
        K = math.exp(-z * math.pi / math.sqrt(1.0 - z * z))
        Td = self.damped_period
        if self.kind == "zv":
            A, t = np.array([1.0, K]) / (1.0 + K), np.array([0.0, 0.5])
        elif self.kind == "zvd":
            A, t = np.array([1.0, 2.0 * K, K * K]) / (1.0 + K) ** 2, np.array([0.0, 0.5, 1.0])
        elif z == 0.0:
            A, t = _ei_undamped(self.tolerance)
        else:
            a, tt = _ei_damped(z, float(self.tolerance))
            A, t = np.array(a), np.array(tt)
        return A, t * Td

    @property
    def duration(self) -> float:
        """Time of the last impulse, s: how much later the shaped motion ends."""
        return float(self.impulses()[1][-1])

    def residual(self, omega, zeta: float | None = None) -> np.ndarray:
        """:func:`residual_vibration` of this shaper (damping default: the design's)."""
        A, t = self.impulses()
        return residual_vibration(A, t, omega, self.damping if zeta is None else zeta)

    def to_dict(self) -> dict:
        """Plain JSON-able description: kind, frequency, damping, impulses."""
        A, t = self.impulses()
        out = {"kind": self.kind, "frequency_hz": self.frequency, "damping": self.damping,
               "amplitudes": A.tolist(), "times_s": t.tolist(), "duration_s": float(t[-1])}
        if self.kind == "ei":
            out["tolerance"] = self.tolerance
        return out
