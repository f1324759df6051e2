"""Fused compiled kernel of the rigid evaluation strategy (issue 12, target 1).

One numba call per batch takes a piecewise-polynomial profile (raw arrays), the
planar m-link arm of :mod:`flexarm.dynamics.rigid` and returns the closed-form
DLCC mass interval (eq. 3.2) or the minimum-time torque bands (eqs. 3.4-3.6)
together with the torque margin of :func:`flexarm.planning.constraints.torque_margin`,
without building any ``(B, N, m)`` array: each candidate is evaluated on its own
grid in ``(m, N)`` scratch arrays reused for the whole batch.

Profile representation
----------------------
``breaks`` (B, m, P+1), ``breaks[..., 0] = 0``, ``breaks[..., -1] = 1``,
non-decreasing (zero-width pieces allowed) and ``coef`` (B, m, P, D+1): on
piece k of joint j,

.. math:: q_j(\\zeta) = \\sum_d c_{bjkd} (\\zeta - \\zeta_{bjk})^d ,

used for ``breaks[k] <= zeta < breaks[k+1]`` (the last piece also at 1).

Adapted grid
------------
For candidate b, K is the sorted concatenation of ``breaks[b, j, :]`` over the
joints (length m(P+1), duplicates kept); every consecutive pair
``(K_i, K_{i+1})`` contributes ``K_i + (K_{i+1} - K_i) k / per_piece``,
``k = 0..per_piece-1``, and the grid ends with 1.0, N = (m(P+1)-1) per_piece + 1
(:func:`adapted_grid`). A zero-width pair only repeats the first point of the
next pair, so the kernel skips it: no margin, time or joint changes. Two static
rest samples (q = q(0) and q = q(1), zero rate and acceleration: the holding
torque before and after the motion) also count in the torque constraint
(``rest=True``); they are reported at t = 0 and t = T (zeta = 0 and 1).

Dynamics
--------
With zeta = t / T, q_dot = q' / T and q_ddot = q'' / T^2, the planar RNEA of
:func:`flexarm.dynamics.rigid.inverse_dynamics` splits exactly into five terms
per sample and joint (eq. 3.4 with an affine payload):

.. math:: \\tau_i = \\frac{1}{T^2}\\left(h^L_i + m_t h^T_i + I_t \\alpha_m\\right)
          + Q^L_i + m_t Q^T_i ,

``h^L`` the links' inertial torque in zeta units, ``h^T`` the torque of a unit
tip mass' inertial force, ``alpha_m`` the absolute angular acceleration of the
last link (times the tip inertia), ``Q^L`` and ``Q^T`` the gravity torques of the
links and of a unit tip mass. The DLCC split ``tau = tau_0 + m tau_1`` with a
tip inertia ``I(m) = c + r^2 m`` (:class:`flexarm.planning.problems.TipInertia`)
is ``tau_0 = (h^L + c alpha_m)/T^2 + Q^L`` and
``tau_1 = (h^T + r^2 alpha_m)/T^2 + Q^T``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flexarm.arm import Arm
from flexarm.errors import ConfigError

__all__ = [
    "adapted_grid",
    "dlcc_batch",
    "inverse_dynamics_terms",
    "mintime_batch",
    "profile_states",
]


# ----------------------------------------------------------------------------- helpers
@njit(cache=True)
def _grid(br, per_piece, zfixed, z):
    """Sample points of one candidate into z; returns their number.

    ``per_piece > 0``: the adapted grid of ``br`` (m, P+1) without repeated points
    of zero-width pairs; otherwise a copy of ``zfixed``.
    """
    if per_piece <= 0:
        for n in range(zfixed.shape[0]):
            z[n] = zfixed[n]
        return zfixed.shape[0]
    K = np.sort(br.ravel())
    n = 0
    for i in range(K.shape[0] - 1):
        a = K[i]
        d = K[i + 1] - a
        if d > 0.0:
            for k in range(per_piece):
                z[n] = a + d * k / per_piece
                n += 1
    z[n] = 1.0
    return n + 1


@njit(cache=True)
def _profile(br, cf, z, N, q, dq, ddq):
    """q, q', q'' of one candidate at z[:N] (increasing) into (m, N) arrays."""
    m, P1 = br.shape
    P = P1 - 1
    D = cf.shape[2] - 1
    for j in range(m):
        n = 0
        for k in range(P):
            if k == P - 1:
                hi = N
            else:
                hi = n
                edge = br[j, k + 1]
                while hi < N and z[hi] < edge:
                    hi += 1
            z0 = br[j, k]
            for s_i in range(n, hi):
                s = z[s_i] - z0
                p = cf[j, k, D]
                p1 = 0.0
                p2 = 0.0
                for d in range(D - 1, -1, -1):
                    p2 = p2 * s + p1
                    p1 = p1 * s + p
                    p = p * s + cf[j, k, d]
                q[j, s_i] = p
                dq[j, s_i] = p1
                ddq[j, s_i] = 2.0 * p2
            n = hi


@njit(cache=True)
def _terms(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al_m, cs, sn, acx, acz):
    """The five torque terms (module docstring) at N states given as (m, N) arrays.

    ``q, dq, ddq`` are joint angles and their derivatives (relative angles). On
    return ``q, dq, ddq`` hold absolute angles, rates and accelerations
    (cumulative sums), ``hL, hT, QL, QT`` (m, N) and ``al_m`` (N,) the terms.
    """
    m = q.shape[0]
    for i in range(1, m):
        for n in range(N):
            q[i, n] += q[i - 1, n]
            dq[i, n] += dq[i - 1, n]
            ddq[i, n] += ddq[i - 1, n]
    for i in range(m):
        for n in range(N):
            cs[i, n] = math.cos(q[i, n])
            sn[i, n] = math.sin(q[i, n])
    # per sample: forward pass (joint and centre-of-mass accelerations, gravity
    # excluded), then backward pass accumulating the five terms
    for n in range(N):
        ax = 0.0
        az = 0.0
        for i in range(m):
            rx = L[i] * cs[i, n]
            rz = L[i] * sn[i, n]
            a = ddq[i, n]
            w2 = dq[i, n] * dq[i, n]
            # a + alpha perp(r) - omega^2 r, perp(r) = (-rz, rx)
            acx[i, n] = ax + 0.5 * (-a * rz - w2 * rx)
            acz[i, n] = az + 0.5 * (a * rx - w2 * rz)
            ax = ax - a * rz - w2 * rx
            az = az + a * rx - w2 * rz
        # backward pass
        fx = 0.0
        fz = 0.0
        nl = 0.0
        nt = 0.0
        fg = 0.0
        ng = 0.0
        xt = 0.0
        for i in range(m - 1, -1, -1):
            rx = L[i] * cs[i, n]
            rz = L[i] * sn[i, n]
            fix = mass[i] * acx[i, n]
            fiz = mass[i] * acz[i, n]
            nl += Ic[i] * ddq[i, n] + 0.5 * (rx * fiz - rz * fix) + (rx * fz - rz * fx)
            fx += fix
            fz += fiz
            hL[i, n] = nl
            nt += rx * az - rz * ax
            hT[i, n] = nt
            ng += (0.5 * mass[i] * g) * rx + rx * fg
            fg += mass[i] * g
            QL[i, n] = ng
            xt += rx
            QT[i, n] = g * xt
        al_m[n] = ddq[m - 1, n]


@njit(cache=True)
def _rest_pose(br, cf, at_end, out):
    """q at zeta = 0 (at_end False) or 1 of one candidate into out (m,)."""
    m, P1 = br.shape
    D = cf.shape[2] - 1
    k = 0 if not at_end else P1 - 2
    for j in range(m):
        s = (1.0 - br[j, k]) if at_end else 0.0
        p = cf[j, k, D]
        for d in range(D - 1, -1, -1):
            p = p * s + cf[j, k, d]
        out[j] = p


@njit(cache=True)
def _rest_terms(q, L, mass, g, QLr, QTr):
    """Gravity terms Q^L, Q^T (m,) at one static pose q (m,) (relative angles)."""
    m = q.shape[0]
    phi = 0.0
    rxs = np.empty(m)
    for i in range(m):
        phi += q[i]
        rxs[i] = L[i] * math.cos(phi)
    fg = 0.0
    ng = 0.0
    xt = 0.0
    for i in range(m - 1, -1, -1):
        rx = rxs[i]
        ng += (0.5 * mass[i] * g) * rx + rx * fg
        fg += mass[i] * g
        QLr[i] = ng
        xt += rx
        QTr[i] = g * xt


# ----------------------------------------------------------------------------- DLCC
@njit(cache=True)
def _dlcc_kernel(breaks, coef, per_piece, zfixed, rest, T, i0, r2, mass_max, L, mass, Ic, g,
                 tmax, Nmax, out_f, out_i):
    """Closed-form DLCC of a batch; fills out_f (B, 7) and out_i (B, 2).

    out_f columns: m_lo, m_hi, t_hi, margin, t_margin, |tau|, limit;
    out_i columns: j_hi, j_margin.
    """
    B, m = breaks.shape[0], breaks.shape[1]
    z = np.empty(Nmax)
    w = np.empty((11, m, Nmax))
    al = np.empty(Nmax)
    t0 = np.empty((m, Nmax + 2))
    t1 = np.empty((m, Nmax + 2))
    tz = np.empty(Nmax + 2)
    qr = np.empty(m)
    QLr = np.empty(m)
    QTr = np.empty(m)
    iT2 = 1.0 / (T * T)
    inf = np.inf
    for b in range(B):
        br = breaks[b]
        cf = coef[b]
        N = _grid(br, per_piece, zfixed, z)
        _profile(br, cf, z, N, w[0], w[1], w[2])
        _terms(w[0], w[1], w[2], N, L, mass, Ic, g, w[3], w[4], w[5], w[6], al, w[7], w[8],
               w[9], w[10])
        # samples in order: [rest at 0], grid..., [rest at 1]; tz in zeta
        off = 0
        if rest:
            _rest_pose(br, cf, False, qr)
            _rest_terms(qr, L, mass, g, QLr, QTr)
            for j in range(m):
                t0[j, 0] = QLr[j]
                t1[j, 0] = QTr[j]
            tz[0] = 0.0
            off = 1
        for j in range(m):
            for n in range(N):
                a = al[n]
                t0[j, off + n] = (w[3, j, n] + i0 * a) * iT2 + w[5, j, n]
                t1[j, off + n] = (w[4, j, n] + r2 * a) * iT2 + w[6, j, n]
        for n in range(N):
            tz[off + n] = z[n]
        Ns = N + off
        if rest:
            _rest_pose(br, cf, True, qr)
            _rest_terms(qr, L, mass, g, QLr, QTr)
            for j in range(m):
                t0[j, Ns] = QLr[j]
                t1[j, Ns] = QTr[j]
            tz[Ns] = 1.0
            Ns += 1
        # mass interval: first minimum of the upper bounds in (sample, joint) order
        up_best = inf
        k_best = -1
        j_best = 0
        lo_best = -inf
        for n in range(Ns):
            for j in range(m):
                a0 = t0[j, n]
                a1 = t1[j, n]
                tm = tmax[j]
                if a1 > 0.0:
                    up = (tm - a0) / a1
                    lo = (-tm - a0) / a1
                elif a1 < 0.0:
                    up = (-tm - a0) / a1
                    lo = (tm - a0) / a1
                elif abs(a0) > tm:
                    up = -inf
                    lo = inf
                else:
                    up = inf
                    lo = -inf
                if k_best < 0 or up < up_best:
                    up_best = up
                    k_best = n
                    j_best = j
                if lo > lo_best:
                    lo_best = lo
        m_hi = min(up_best, mass_max)
        ms = max(m_hi, 0.0)
        # torque margin at m*: first maximum of |tau| / tau_max
        r_best = -1.0
        kr = 0
        jr = 0
        q_best = 0.0
        for n in range(Ns):
            for j in range(m):
                tq = abs(t0[j, n] + ms * t1[j, n])
                r = tq / tmax[j]
                if r > r_best:
                    r_best = r
                    kr = n
                    jr = j
                    q_best = tq
        out_f[b, 0] = lo_best
        out_f[b, 1] = m_hi
        out_f[b, 2] = tz[k_best] * T
        out_f[b, 3] = 1.0 - r_best
        out_f[b, 4] = tz[kr] * T
        out_f[b, 5] = q_best
        out_f[b, 6] = tmax[jr]
        out_i[b, 0] = j_best
        out_i[b, 1] = jr


# ----------------------------------------------------------------------------- min time
@njit(cache=True)
def _mintime_kernel(breaks, coef, per_piece, zfixed, rest, Mt, It, T_eval, L, mass, Ic, g,
                    tmax, kv, ka, Nmax, out_f, out_i):
    """Rigid time bands of a batch; fills out_f (B, 10) and out_i (B, 3).

    out_f columns: T_v, T_A, T_lower, T_upper, z_lower, z_upper, margin, t_margin,
    |tau|, limit; out_i columns: j_lower, j_upper, j_margin.
    """
    B, m = breaks.shape[0], breaks.shape[1]
    z = np.empty(Nmax)
    w = np.empty((11, m, Nmax))
    al = np.empty(Nmax)
    hh = np.empty((m, Nmax + 2))
    QQ = np.empty((m, Nmax + 2))
    tz = np.empty(Nmax + 2)
    qr = np.empty(m)
    QLr = np.empty(m)
    QTr = np.empty(m)
    inf = np.inf
    for b in range(B):
        br = breaks[b]
        cf = coef[b]
        N = _grid(br, per_piece, zfixed, z)
        _profile(br, cf, z, N, w[0], w[1], w[2])
        # kinematic peaks of the profile (relative rates), before _terms sums them
        vmax = 0.0
        amax = 0.0
        for j in range(m):
            for n in range(N):
                v = abs(w[1, j, n]) / kv[j]
                a = abs(w[2, j, n]) / ka[j]
                if v > vmax:
                    vmax = v
                if a > amax:
                    amax = a
        _terms(w[0], w[1], w[2], N, L, mass, Ic, g, w[3], w[4], w[5], w[6], al, w[7], w[8],
               w[9], w[10])
        off = 0
        if rest:
            _rest_pose(br, cf, False, qr)
            _rest_terms(qr, L, mass, g, QLr, QTr)
            for j in range(m):
                hh[j, 0] = 0.0
                QQ[j, 0] = QLr[j] + Mt * QTr[j]
            tz[0] = 0.0
            off = 1
        for j in range(m):
            for n in range(N):
                hh[j, off + n] = w[3, j, n] + Mt * w[4, j, n] + It * al[n]
                QQ[j, off + n] = w[5, j, n] + Mt * w[6, j, n]
        for n in range(N):
            tz[off + n] = z[n]
        Ns = N + off
        if rest:
            _rest_pose(br, cf, True, qr)
            _rest_terms(qr, L, mass, g, QLr, QTr)
            for j in range(m):
                hh[j, Ns] = 0.0
                QQ[j, Ns] = QLr[j] + Mt * QTr[j]
            tz[Ns] = 1.0
            Ns += 1
        # bands (timescale.torque_bands), first max of T_L and first min of T_R
        TLb = -1.0
        TRb = inf
        kl = 0
        jl = 0
        kr = -1
        jr = 0
        for n in range(Ns):
            for j in range(m):
                hb = hh[j, n] / tmax[j]
                Qb = QQ[j, n] / tmax[j]
                a = 1.0 - Qb
                bb = 1.0 + Qb
                TL = 0.0
                TR = inf
                empty = False
                if hb > 0.0:
                    if a > 0.0:
                        TL = math.sqrt(hb / a)
                    else:
                        empty = True
                    if bb < 0.0:
                        TR = math.sqrt(hb / -bb)
                elif hb < 0.0:
                    if bb > 0.0:
                        TL = math.sqrt(-hb / bb)
                    else:
                        empty = True
                    if a < 0.0:
                        TR = math.sqrt(hb / a)
                elif abs(Qb) > 1.0:
                    empty = True
                if empty:
                    TL = inf
                    TR = 0.0
                if TL > TLb:
                    TLb = TL
                    kl = n
                    jl = j
                if kr < 0 or TR < TRb:
                    TRb = TR
                    kr = n
                    jr = j
        Te = T_eval[b]
        if not Te > 0.0:
            # MinTimeProblem's evaluation time: T_min if finite, else the kinematic bound
            Tk = max(vmax, math.sqrt(amax))
            Te = max(Tk, TLb)
            if not Te < inf:
                Te = Tk
        iT2 = 1.0 / (Te * Te)
        r_best = -1.0
        km = 0
        jm = 0
        q_best = 0.0
        for n in range(Ns):
            for j in range(m):
                tq = abs(hh[j, n] * iT2 + QQ[j, n])
                r = tq / tmax[j]
                if r > r_best:
                    r_best = r
                    km = n
                    jm = j
                    q_best = tq
        T_eval[b] = Te
        out_f[b, 0] = vmax
        out_f[b, 1] = math.sqrt(amax)
        out_f[b, 2] = TLb
        out_f[b, 3] = TRb
        out_f[b, 4] = tz[kl]
        out_f[b, 5] = tz[kr]
        out_f[b, 6] = 1.0 - r_best
        out_f[b, 7] = tz[km] * Te
        out_f[b, 8] = q_best
        out_f[b, 9] = tmax[jm]
        out_i[b, 0] = jl if TLb > 0.0 else -1
        out_i[b, 1] = jr if TRb < inf else -1
        out_i[b, 2] = jm


# ----------------------------------------------------------------------------- debug
@njit(cache=True)
def _states_kernel(breaks, coef, per_piece, zfixed, Nmax, q, dq, ddq, zout, nout):
    m = breaks.shape[1]
    z = np.empty(Nmax)
    w0 = np.empty((m, Nmax))
    w1 = np.empty((m, Nmax))
    w2 = np.empty((m, Nmax))
    for b in range(breaks.shape[0]):
        N = _grid(breaks[b], per_piece, zfixed, z)
        _profile(breaks[b], coef[b], z, N, w0, w1, w2)
        for n in range(N):
            zout[b, n] = z[n]
            for j in range(m):
                q[b, n, j] = w0[j, n]
                dq[b, n, j] = w1[j, n]
                ddq[b, n, j] = w2[j, n]
        nout[b] = N


@njit(cache=True)
def _terms_kernel(q, dq, ddq, L, mass, Ic, g, hL, hT, QL, QT, al):
    m, N = q.shape
    cs = np.empty((m, N))
    sn = np.empty((m, N))
    acx = np.empty((m, N))
    acz = np.empty((m, N))
    _terms(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al, cs, sn, acx, acz)


# ----------------------------------------------------------------------------- wrappers
def _arm_arrays(arm: Arm):
    L = np.ascontiguousarray(arm.lengths, dtype=float)
    mass = np.ascontiguousarray(arm.masses, dtype=float)
    return L, mass, mass * L**2 / 12.0, float(arm.gravity)


def _check_profile(arm: Arm, breaks, coef):
    breaks = np.ascontiguousarray(breaks, dtype=float)
    coef = np.ascontiguousarray(coef, dtype=float)
    if breaks.ndim != 3 or breaks.shape[2] < 2:
        raise ConfigError("breaks", breaks.shape, "must have shape (B, m, P+1), P >= 1")
    B, m, P1 = breaks.shape
    if m != arm.n_links:
        raise ConfigError("breaks", breaks.shape, f"needs m = {arm.n_links} joints")
    if coef.ndim != 4 or coef.shape[:3] != (B, m, P1 - 1) or coef.shape[3] < 1:
        raise ConfigError("coef", coef.shape, f"must have shape ({B}, {m}, {P1 - 1}, D+1)")
    if not (np.all(np.isfinite(breaks)) and np.all(np.isfinite(coef))):
        raise ConfigError("breaks/coef", "non-finite", "must be finite")
    if np.any(breaks[..., 0] != 0.0) or np.any(breaks[..., -1] != 1.0) or np.any(
            np.diff(breaks, axis=-1) < 0):
        raise ConfigError("breaks", "not a partition", "must run from 0 to 1, non-decreasing")
    return breaks, coef


def _grid_args(breaks: np.ndarray, per_piece, zeta):
    B, m, P1 = breaks.shape
    if zeta is not None:
        z = np.ascontiguousarray(zeta, dtype=float)
        if z.ndim != 1 or z.size < 1 or np.any(np.diff(z) < 0) or z[0] < 0 or z[-1] > 1:
            raise ConfigError("zeta", z.shape, "must be a non-decreasing grid in [0, 1]")
        return 0, z, z.size
    if isinstance(per_piece, bool) or int(per_piece) != per_piece or per_piece < 1:
        raise ConfigError("per_piece", per_piece, "must be an integer >= 1")
    per_piece = int(per_piece)
    return per_piece, np.zeros(1), (m * P1 - 1) * per_piece + 1


def adapted_grid(breaks: np.ndarray, per_piece: int) -> np.ndarray:
    """The adapted constraint grid of each candidate (module docstring), duplicates kept.

    Parameters
    ----------
    breaks : array, shape (B, m, P+1)
    per_piece : int

    Returns
    -------
    array, shape (B, N), N = (m (P+1) - 1) per_piece + 1
    """
    breaks = np.asarray(breaks, dtype=float)
    B = breaks.shape[0]
    K = np.sort(breaks.reshape(B, -1), axis=-1)
    k = np.arange(per_piece)
    pts = K[:, :-1, None] + (K[:, 1:, None] - K[:, :-1, None]) * k / per_piece
    return np.concatenate([pts.reshape(B, -1), np.ones((B, 1))], axis=1)


def profile_states(breaks: np.ndarray, coef: np.ndarray, per_piece: int | None = None,
                   zeta: np.ndarray | None = None):
    """Debug entry: the kernel's grid and q, q', q'' (zero-width pairs skipped).

    Returns
    -------
    z : list of B arrays (N_b,)
    q, dq, ddq : lists of B arrays (N_b, m)
    """
    breaks = np.ascontiguousarray(breaks, dtype=float)
    coef = np.ascontiguousarray(coef, dtype=float)
    pp, zf, Nmax = _grid_args(breaks, per_piece, zeta)
    B, m = breaks.shape[:2]
    q, dq, ddq = (np.empty((B, Nmax, m)) for _ in range(3))
    zout = np.empty((B, Nmax))
    nout = np.empty(B, dtype=np.int64)
    _states_kernel(breaks, coef, pp, zf, Nmax, q, dq, ddq, zout, nout)
    return ([zout[b, :nout[b]] for b in range(B)], [q[b, :nout[b]] for b in range(B)],
            [dq[b, :nout[b]] for b in range(B)], [ddq[b, :nout[b]] for b in range(B)])


def inverse_dynamics_terms(arm: Arm, q: np.ndarray, dq: np.ndarray,
                           ddq: np.ndarray) -> dict[str, np.ndarray]:
    """Debug entry: the five torque terms of the kernel at states (N, m).

    Parameters
    ----------
    q, dq, ddq : arrays, shape (N, m)
        Relative joint angles, rates, accelerations (any time unit).

    Returns
    -------
    dict
        ``hL, hT, QL, QT`` (N, m) and ``al`` (N,): the torque at tip mass m_t and
        inertia I_t is ``hL + m_t hT + I_t al[:, None] + QL + m_t QT``.
    """
    L, mass, Ic, g = _arm_arrays(arm)
    qq, vv, aa = (np.ascontiguousarray(np.asarray(x, float).T) for x in (q, dq, ddq))
    m, N = qq.shape
    hL, hT, QL, QT = (np.empty((m, N)) for _ in range(4))
    al = np.empty(N)
    _terms_kernel(qq, vv, aa, L, mass, Ic, g, hL, hT, QL, QT, al)
    return {"hL": hL.T, "hT": hT.T, "QL": QL.T, "QT": QT.T, "al": al}


def dlcc_batch(arm: Arm, breaks: np.ndarray, coef: np.ndarray, per_piece: int | None, T: float,
               inertia_const: float, inertia_radius: float, mass_max: float, *,
               zeta: np.ndarray | None = None, rest: bool = True) -> dict:
    """Closed-form rigid DLCC of a batch (eq. 3.2), fused.

    Parameters
    ----------
    arm : Arm
        Its payload is ignored (the tip mass is the unknown).
    breaks : array, shape (B, m, P+1)
    coef : array, shape (B, m, P, D+1)
        The profile (module docstring).
    per_piece : int
        Samples per pair of the adapted grid (ignored when ``zeta`` is given).
    T : float
        Transfer time, s.
    inertia_const, inertia_radius : float
        Tip inertia ``I(m) = inertia_const + inertia_radius**2 m``.
    mass_max : float
        Cap of m_hi, kg.
    zeta : array, shape (N,), optional
        A fixed grid for every candidate instead of the adapted one.
    rest : bool
        Include the two rest samples (holding torque at q(0) and q(1)).

    Returns
    -------
    dict
        ``m_lo``, ``m_hi`` (B,) as ``DLCCProblem.rigid_mass_bounds`` (every
        sample bounds m on one side, m_hi capped at mass_max); ``t_hi``, ``j_hi``
        (B,): time (s) and 0-based joint of the sample binding m_hi; ``torque``:
        ``(value, time, joint, quantity, limit)`` (B,) arrays of the torque margin
        at m* = max(m_hi, 0), as :func:`flexarm.planning.constraints.torque_margin`.
    """
    breaks, coef = _check_profile(arm, breaks, coef)
    if not (np.isfinite(T) and T > 0):
        raise ConfigError("T", T, "must be a finite number > 0")
    pp, zf, Nmax = _grid_args(breaks, per_piece, zeta)
    L, mass, Ic, g = _arm_arrays(arm)
    tmax = np.ascontiguousarray(arm.limits.torque, dtype=float)
    B = breaks.shape[0]
    out_f = np.empty((B, 7))
    out_i = np.empty((B, 2), dtype=np.int64)
    _dlcc_kernel(breaks, coef, pp, zf, bool(rest), float(T), float(inertia_const),
                 float(inertia_radius) ** 2, float(mass_max), L, mass, Ic, g, tmax, Nmax,
                 out_f, out_i)
    return {"m_lo": out_f[:, 0], "m_hi": out_f[:, 1], "t_hi": out_f[:, 2], "j_hi": out_i[:, 0],
            "torque": (out_f[:, 3], out_f[:, 4], out_i[:, 1], out_f[:, 5], out_f[:, 6])}


def mintime_batch(arm: Arm, breaks: np.ndarray, coef: np.ndarray, per_piece: int | None,
                  payload: float, inertia: float, T_eval: np.ndarray | float | None = None, *,
                  zeta: np.ndarray | None = None, rest: bool = True) -> dict:
    """Rigid minimum-time bands of a batch (eqs. 3.3-3.6), fused.

    With u = 1/T^2 every sample and joint gives ``|h u + Q| <= tau_max``
    (``h`` the torque's 1/T^2 part in zeta units, eq. 3.4); a rest sample has
    h = 0 and needs ``|Q| <= tau_max`` whatever T.

    Parameters
    ----------
    arm : Arm
        Its payload is ignored.
    breaks, coef, per_piece, zeta, rest
        As :func:`dlcc_batch`.
    payload, inertia : float
        Tip mass (kg) and tip inertia (kg m^2).
    T_eval : float or array, shape (B,), optional
        Times at which the torque margin is reported (default: T_min where finite,
        else max(T_v, T_A), as ``MinTimeProblem``).

    Returns
    -------
    dict
        ``T_v``, ``T_A`` (B,) on the kernel's grid (eq. 3.3); ``T_lower``,
        ``T_upper`` (B,) as :class:`flexarm.planning.timescale.TimeBands`
        (``inf, 0`` when empty, ``T_upper = inf`` when unbounded); ``T_min``,
        ``feasible`` (B,) as its properties; ``z_lower``, ``j_lower``,
        ``z_upper``, ``j_upper``: zeta and 0-based joint of the binding band ends
        (joint -1 where none, as ``where_lower``/``where_upper``); ``T_eval`` (B,);
        ``torque``: ``(value, time, joint, quantity, limit)`` at ``T_eval``.
    """
    breaks, coef = _check_profile(arm, breaks, coef)
    pp, zf, Nmax = _grid_args(breaks, per_piece, zeta)
    L, mass, Ic, g = _arm_arrays(arm)
    lim = arm.limits
    tmax = np.ascontiguousarray(lim.torque, dtype=float)
    kv = np.ascontiguousarray(lim.velocity, dtype=float)
    ka = np.ascontiguousarray(lim.acceleration, dtype=float)
    B = breaks.shape[0]
    out_f = np.empty((B, 10))
    out_i = np.empty((B, 3), dtype=np.int64)
    if T_eval is None:
        Te = np.zeros(B)     # <= 0: chosen inside the kernel
    else:
        Te = np.array(np.broadcast_to(np.asarray(T_eval, float), (B,)))
        if not np.all(np.isfinite(Te) & (Te > 0)):
            raise ConfigError("T_eval", T_eval, "must be finite numbers > 0")
    _mintime_kernel(breaks, coef, pp, zf, bool(rest), float(payload), float(inertia), Te, L,
                    mass, Ic, g, tmax, kv, ka, Nmax, out_f, out_i)
    T_v, T_A, T_lo, T_up = out_f[:, 0], out_f[:, 1], out_f[:, 2], out_f[:, 3]
    T_min = np.maximum(np.maximum(T_v, T_A), T_lo)
    feasible = np.isfinite(T_min) & (T_min <= T_up)
    return {"T_v": T_v, "T_A": T_A, "T_lower": T_lo, "T_upper": T_up, "T_min": T_min,
            "feasible": feasible, "z_lower": out_f[:, 4], "j_lower": out_i[:, 0],
            "z_upper": out_f[:, 5], "j_upper": out_i[:, 1], "T_eval": Te,
            "torque": (out_f[:, 6], out_f[:, 7], out_i[:, 2], out_f[:, 8], out_f[:, 9])}
