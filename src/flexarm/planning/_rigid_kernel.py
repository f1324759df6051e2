"""Fused compiled kernel of the rigid evaluation strategy (issue 12, target 1).

One numba call per batch takes a piecewise-polynomial profile (raw arrays), the
planar m-link arm of :mod:`flexarm.dynamics.rigid` and returns the closed-form
DLCC mass interval (eq. 3.2) or the minimum-time torque bands (eqs. 3.4-3.6)
together with the torque margin of :func:`flexarm.planning.constraints.torque_margin`,
without building any ``(B, N, m)`` array: each candidate is evaluated on its own
grid, in blocks of :data:`_CHUNK` samples held in ``(m, _CHUNK)`` scratch rows, into
two ``(m, N + 2)`` rows (the torque's two parts) that the reductions scan; all
scratch is allocated once per call and reused over the batch.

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

Reductions follow numpy's conventions exactly: the binding sample and joint are
the *first* extremum in (sample, joint) order, samples ordered [rest at 0], grid,
[rest at 1], as ``argmin``/``argmax`` of a ``(N, m)`` array in
:mod:`flexarm.planning.problems` and :mod:`flexarm.planning.constraints`.

Implementation notes (speed on one core, ``bench/bench_rigid.py``): loops run over
the samples innermost so that LLVM vectorizes them; sin/cos are fdlibm's kernels
with a branch-free argument reduction (numba has no vector libm without SVML);
first-extremum scans use eight independent lanes; the time bands are reduced as
T^2 with one square root per candidate. No ``parallel=True``: the planning code
parallelizes over processes.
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
_CHUNK = 256
"""Samples per block: the block's (m, _CHUNK) scratch rows stay in the L1/L2 cache."""

_JIT = {"cache": True, "error_model": "numpy"}


@njit(**_JIT)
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


@njit(**_JIT)
def _profile(br, cf, z, c0, nC, ptr, q, dq, ddq):
    """q, q', q'' of one candidate at z[c0:c0+nC] (increasing) into (m, >= nC) rows.

    ``ptr`` (m,) holds the current piece of each joint and is advanced (blocks are
    visited in order). Piece k serves ``breaks[k] <= zeta < breaks[k+1]``, the last
    piece also zeta = 1.
    """
    m, P1 = br.shape
    P = P1 - 1
    D = cf.shape[2] - 1
    for j in range(m):
        n = 0
        k = ptr[j]
        while n < nC:
            if k == P - 1:
                hi = nC
            else:
                hi = n
                edge = br[j, k + 1]
                while hi < nC and z[c0 + hi] < edge:
                    hi += 1
            z0 = br[j, k]
            if D <= 5:
                a0 = cf[j, k, 0]
                a1 = cf[j, k, 1] if D >= 1 else 0.0
                a2 = cf[j, k, 2] if D >= 2 else 0.0
                a3 = cf[j, k, 3] if D >= 3 else 0.0
                a4 = cf[j, k, 4] if D >= 4 else 0.0
                a5 = cf[j, k, 5] if D >= 5 else 0.0
                for i in range(n, hi):
                    s = z[c0 + i] - z0
                    q[j, i] = a0 + s * (a1 + s * (a2 + s * (a3 + s * (a4 + s * a5))))
                    dq[j, i] = a1 + s * (2.0 * a2 + s * (3.0 * a3 + s * (4.0 * a4
                                                                     + s * (5.0 * a5))))
                    ddq[j, i] = 2.0 * a2 + s * (6.0 * a3 + s * (12.0 * a4 + s * (20.0 * a5)))
            else:
                for i in range(n, hi):
                    s = z[c0 + i] - z0
                    p = cf[j, k, D]
                    p1 = 0.0
                    p2 = 0.0
                    for d in range(D - 1, -1, -1):
                        p2 = p2 * s + p1
                        p1 = p1 * s + p
                        p = p * s + cf[j, k, d]
                    q[j, i] = p
                    dq[j, i] = p1
                    ddq[j, i] = 2.0 * p2
            n = hi
            if n < nC:
                k += 1
        ptr[j] = k


# fdlibm's kernels __kernel_sin / __kernel_cos on [-pi/4, pi/4] and a three-part
# Cody-Waite reduction by pi/2: within 1 ulp of libm for |x| < 1e5, and branch-free so
# that LLVM vectorizes it (numba has no SVML here; libm sin + cos is ~5x slower).
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624879595063154e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, \
    -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, \
    1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, \
    2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, \
    -1.13596475577881948265e-11


@njit(**_JIT)
def _sincos(x, N, c, s):
    """c[:N] = cos(x[:N]), s[:N] = sin(x[:N]) (libm beyond |x| = 1e5)."""
    big = False
    for n in range(N):
        if abs(x[n]) > 1e5 or x[n] != x[n]:
            big = True
    if big:
        for n in range(N):
            c[n] = math.cos(x[n])
            s[n] = math.sin(x[n])
        return
    for n in range(N):
        v = x[n]
        k = np.floor(v * (2.0 / np.pi) + 0.5)
        r = v - k * _PIO2_1
        r = r - k * _PIO2_2
        r = r - k * _PIO2_3
        z = r * r
        sr = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
        cr = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (
            _C5 + z * _C6)))))
        q = int(k) & 3
        # quadrant q: sin = (s, c, -s, -c)[q], cos = (c, -s, -c, s)[q]
        swap = (q & 1) == 1
        ss = cr if swap else sr
        cc = sr if swap else cr
        if q == 1 or q == 2:
            cc = -cc
        if q >= 2:
            ss = -ss
        c[n] = cc
        s[n] = ss


@njit(**_JIT)
def _terms(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al_m, cs, sn, acx, acz, v):
    """The five torque terms (module docstring) at N states given as (m, >= N) rows.

    ``q, dq, ddq`` are relative joint angles and their derivatives (overwritten).
    Outputs ``hL, hT, QL, QT`` (m, >= N) and ``al_m`` (>= N,). ``cs, sn, acx, acz``
    (m, >= N) and ``v`` (6, >= N) are scratch. Two links (both presets) take a fused
    single loop, about twice as fast; other m the general recursion.
    """
    if q.shape[0] == 2:
        _terms_2link(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al_m, cs, sn, v)
    else:
        _terms_generic(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al_m, cs, sn, acx, acz,
                       v)


@njit(**_JIT)
def _terms_2link(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al_m, cs, sn, v):
    """:func:`_terms` for m = 2 in one loop over the samples (same recursion, unrolled)."""
    c0 = cs[0]
    s0 = sn[0]
    c1 = cs[1]
    s1 = sn[1]
    ph1 = v[0]
    for n in range(N):
        ph1[n] = q[0, n] + q[1, n]
    _sincos(q[0], N, c0, s0)
    _sincos(ph1, N, c1, s1)
    L0 = L[0]
    L1 = L[1]
    m0 = mass[0]
    m1 = mass[1]
    I0 = Ic[0]
    I1 = Ic[1]
    hg0 = 0.5 * m0 * g
    hg1 = 0.5 * m1 * g
    g1 = m1 * g
    for n in range(N):
        w0 = dq[0, n]
        w1 = w0 + dq[1, n]
        a0 = ddq[0, n]
        a1 = a0 + ddq[1, n]
        rx0 = L0 * c0[n]
        rz0 = L0 * s0[n]
        rx1 = L1 * c1[n]
        rz1 = L1 * s1[n]
        ww0 = w0 * w0
        ww1 = w1 * w1
        # forward: each link's own acceleration alpha perp(r) - omega^2 r
        ux0 = -a0 * rz0 - ww0 * rx0
        uz0 = a0 * rx0 - ww0 * rz0
        ux1 = -a1 * rz1 - ww1 * rx1
        uz1 = a1 * rx1 - ww1 * rz1
        ax = ux0 + ux1                       # tip
        az = uz0 + uz1
        # backward, link 2 then link 1
        fx1 = m1 * (ux0 + 0.5 * ux1)
        fz1 = m1 * (uz0 + 0.5 * uz1)
        nl1 = I1 * a1 + 0.5 * (rx1 * fz1 - rz1 * fx1)
        nt1 = rx1 * az - rz1 * ax
        fx0 = m0 * (0.5 * ux0)
        fz0 = m0 * (0.5 * uz0)
        hL[0, n] = nl1 + I0 * a0 + 0.5 * (rx0 * fz0 - rz0 * fx0) + (rx0 * fz1 - rz0 * fx1)
        hL[1, n] = nl1
        hT[0, n] = nt1 + (rx0 * az - rz0 * ax)
        hT[1, n] = nt1
        QL[0, n] = hg1 * rx1 + (hg0 * rx0 + rx0 * g1)
        QL[1, n] = hg1 * rx1
        QT[0, n] = g * rx1 + g * rx0
        QT[1, n] = g * rx1
        al_m[n] = a1


@njit(**_JIT)
def _terms_generic(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al_m, cs, sn, acx, acz, v):
    """:func:`_terms` for any m: forward and backward passes, one link at a time."""
    m = q.shape[0]
    for i in range(1, m):
        for n in range(N):
            q[i, n] += q[i - 1, n]
            dq[i, n] += dq[i - 1, n]
            ddq[i, n] += ddq[i - 1, n]
    for i in range(m):
        _sincos(q[i], N, cs[i], sn[i])
    ax = v[0]
    az = v[1]
    for n in range(N):
        ax[n] = 0.0
        az[n] = 0.0
    # forward pass: centre-of-mass accelerations and the tip's (gravity excluded)
    for i in range(m):
        Li = L[i]
        for n in range(N):
            rx = Li * cs[i, n]
            rz = Li * sn[i, n]
            a = ddq[i, n]
            w2 = dq[i, n] * dq[i, n]
            # a + alpha perp(r) - omega^2 r, perp(r) = (-rz, rx)
            acx[i, n] = ax[n] + 0.5 * (-a * rz - w2 * rx)
            acz[i, n] = az[n] + 0.5 * (a * rx - w2 * rz)
            ax[n] = ax[n] - a * rz - w2 * rx
            az[n] = az[n] + a * rx - w2 * rz
    # backward pass: links' force (fx, fz) and moment nl, tip lever terms nt, xt
    fx = v[2]
    fz = v[3]
    nl = v[4]
    nt = v[5]
    for n in range(N):
        fx[n] = 0.0
        fz[n] = 0.0
        nl[n] = 0.0
        nt[n] = 0.0
    fg = 0.0
    for i in range(m - 1, -1, -1):
        Li = L[i]
        mi = mass[i]
        Ii = Ic[i]
        hg = 0.5 * mi * g
        for n in range(N):
            rx = Li * cs[i, n]
            rz = Li * sn[i, n]
            fix = mi * acx[i, n]
            fiz = mi * acz[i, n]
            nl[n] += Ii * ddq[i, n] + 0.5 * (rx * fiz - rz * fix) + (rx * fz[n] - rz * fx[n])
            fx[n] += fix
            fz[n] += fiz
            hL[i, n] = nl[n]
            nt[n] += rx * az[n] - rz * ax[n]
            hT[i, n] = nt[n]
            # gravity: the links' torque, and the tip lever arm (x) times g
            QL[i, n] = (QL[i + 1, n] if i + 1 < m else 0.0) + hg * rx + rx * fg
            QT[i, n] = (QT[i + 1, n] if i + 1 < m else 0.0) + g * rx
        fg += mi * g
    for n in range(N):
        al_m[n] = ddq[m - 1, n]


@njit(**_JIT)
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


@njit(**_JIT)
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


@njit(**_JIT)
def _argmax_row(v, N):
    """First maximum of v[:N] (N >= 1): (value, index), as numpy.argmax.

    Eight independent lanes (v[n], v[n+8], ...) break the compare-select chain;
    each lane keeps its first maximum, and lanes tie-break on the smaller index.
    """
    b0 = b1 = b2 = b3 = b4 = b5 = b6 = b7 = v[0]
    k0 = k1 = k2 = k3 = k4 = k5 = k6 = k7 = 0
    n = 0
    while n + 8 <= N:
        x = v[n + 0]
        if x > b0:
            b0 = x
            k0 = n + 0
        x = v[n + 1]
        if x > b1:
            b1 = x
            k1 = n + 1
        x = v[n + 2]
        if x > b2:
            b2 = x
            k2 = n + 2
        x = v[n + 3]
        if x > b3:
            b3 = x
            k3 = n + 3
        x = v[n + 4]
        if x > b4:
            b4 = x
            k4 = n + 4
        x = v[n + 5]
        if x > b5:
            b5 = x
            k5 = n + 5
        x = v[n + 6]
        if x > b6:
            b6 = x
            k6 = n + 6
        x = v[n + 7]
        if x > b7:
            b7 = x
            k7 = n + 7
        n += 8
    while n < N:
        x = v[n]
        if x > b0:
            b0 = x
            k0 = n
        n += 1
    best = b0
    k = k0
    if b1 > best or (b1 == best and k1 < k):
        best = b1
        k = k1
    if b2 > best or (b2 == best and k2 < k):
        best = b2
        k = k2
    if b3 > best or (b3 == best and k3 < k):
        best = b3
        k = k3
    if b4 > best or (b4 == best and k4 < k):
        best = b4
        k = k4
    if b5 > best or (b5 == best and k5 < k):
        best = b5
        k = k5
    if b6 > best or (b6 == best and k6 < k):
        best = b6
        k = k6
    if b7 > best or (b7 == best and k7 < k):
        best = b7
        k = k7
    return best, k


@njit(**_JIT)
def _max_row(v, N):
    """max(v[:N]) (N >= 1), eight lanes."""
    b0 = b1 = b2 = b3 = b4 = b5 = b6 = b7 = v[0]
    n = 0
    while n + 8 <= N:
        b0 = v[n + 0] if v[n + 0] > b0 else b0
        b1 = v[n + 1] if v[n + 1] > b1 else b1
        b2 = v[n + 2] if v[n + 2] > b2 else b2
        b3 = v[n + 3] if v[n + 3] > b3 else b3
        b4 = v[n + 4] if v[n + 4] > b4 else b4
        b5 = v[n + 5] if v[n + 5] > b5 else b5
        b6 = v[n + 6] if v[n + 6] > b6 else b6
        b7 = v[n + 7] if v[n + 7] > b7 else b7
        n += 8
    while n < N:
        b0 = v[n] if v[n] > b0 else b0
        n += 1
    return max(max(max(b0, b1), max(b2, b3)), max(max(b4, b5), max(b6, b7)))


@njit(**_JIT)
def _first_max(v, Ns):
    """First maximum of the (m, >= Ns) rows v[:, :Ns] in (sample, joint) order.

    Returns (value, sample, joint), as numpy's argmax of the (Ns, m) transpose.
    """
    best = 0.0
    kb = -1
    jb = 0
    for j in range(v.shape[0]):
        bj, kj = _argmax_row(v[j], Ns)
        if kb < 0 or bj > best or (bj == best and kj < kb):
            best = bj
            kb = kj
            jb = j
    return best, kb, jb


# ----------------------------------------------------------------------------- one candidate
@njit(**_JIT)
def _fill(br, cf, per_piece, zfixed, rest, L, mass, Ic, g, kv, ka, mode, s0, s1, s2, z, tz,
          w, v, ptr, qr, QLr, QTr, out0, out1, peaks):
    """Grid, profile and torque terms of one candidate, combined into (m, Ns) rows.

    ``mode`` 0 (DLCC, ``s0 = 1/T^2``, ``s1 = c``, ``s2 = r^2``):
    ``out0 = tau_0 = (hL + s1 al) s0 + QL`` and ``out1 = tau_1 = (hT + s2 al) s0 + QT``.
    ``mode`` 1 (min time, ``s1 = m_t``, ``s2 = I_t``): ``out0 = h = hL + s1 hT + s2 al``
    and ``out1 = Q = QL + s1 QT``. With ``rest`` the first and last columns are the
    rest samples (h = 0). ``tz`` gets each column's zeta; ``peaks`` the maxima of
    |q'| / kv and |q''| / ka over the grid. Returns Ns.
    """
    m = br.shape[0]
    N = _grid(br, per_piece, zfixed, z)
    off = 0
    if rest:
        _rest_pose(br, cf, False, qr)
        _rest_terms(qr, L, mass, g, QLr, QTr)
        for j in range(m):
            if mode == 0:
                out0[j, 0] = QLr[j]
                out1[j, 0] = QTr[j]
            else:
                out0[j, 0] = 0.0
                out1[j, 0] = QLr[j] + s1 * QTr[j]
        tz[0] = 0.0
        off = 1
    for j in range(m):
        ptr[j] = 0
    vmax = 0.0
    amax = 0.0
    C = w.shape[2]
    for c0 in range(0, N, C):
        nC = min(C, N - c0)
        _profile(br, cf, z, c0, nC, ptr, w[0], w[1], w[2])
        tmp = v[7]
        for j in range(m):
            ikv = 1.0 / kv[j]
            for n in range(nC):
                tmp[n] = abs(w[1, j, n]) * ikv
            vmax = max(vmax, _max_row(tmp, nC))
            ika = 1.0 / ka[j]
            for n in range(nC):
                tmp[n] = abs(w[2, j, n]) * ika
            amax = max(amax, _max_row(tmp, nC))
        _terms(w[0], w[1], w[2], nC, L, mass, Ic, g, w[3], w[4], w[5], w[6], v[6], w[7], w[8],
               w[9], w[10], v)
        al = v[6]
        o = off + c0
        for j in range(m):
            if mode == 0:
                for n in range(nC):
                    out0[j, o + n] = (w[3, j, n] + s1 * al[n]) * s0 + w[5, j, n]
                    out1[j, o + n] = (w[4, j, n] + s2 * al[n]) * s0 + w[6, j, n]
            else:
                for n in range(nC):
                    out0[j, o + n] = w[3, j, n] + s1 * w[4, j, n] + s2 * al[n]
                    out1[j, o + n] = w[5, j, n] + s1 * w[6, j, n]
        for n in range(nC):
            tz[o + n] = z[c0 + n]
    Ns = N + off
    if rest:
        _rest_pose(br, cf, True, qr)
        _rest_terms(qr, L, mass, g, QLr, QTr)
        for j in range(m):
            if mode == 0:
                out0[j, Ns] = QLr[j]
                out1[j, Ns] = QTr[j]
            else:
                out0[j, Ns] = 0.0
                out1[j, Ns] = QLr[j] + s1 * QTr[j]
        tz[Ns] = 1.0
        Ns += 1
    peaks[0] = vmax
    peaks[1] = amax
    return Ns


# ----------------------------------------------------------------------------- DLCC
@njit(**_JIT)
def _dlcc_kernel(breaks, coef, per_piece, zfixed, rest, T, i0, r2, mass_max, L, mass, Ic, g,
                 tmax, kv, ka, Nmax, out_f, out_i):
    """Closed-form DLCC of a batch; fills out_f (B, 7) and out_i (B, 2).

    out_f columns: m_lo, m_hi, t_hi, margin, t_margin, |tau|, limit;
    out_i columns: j_hi, j_margin.
    """
    B, m = breaks.shape[0], breaks.shape[1]
    C = min(_CHUNK, Nmax)
    z = np.empty(Nmax)
    w = np.empty((11, m, C))
    v = np.empty((8, C))
    ptr = np.empty(m, dtype=np.int64)
    t0 = np.empty((m, Nmax + 2))
    t1 = np.empty((m, Nmax + 2))
    nup = np.empty((m, Nmax + 2))
    lo = np.empty((m, Nmax + 2))
    tz = np.empty(Nmax + 2)
    qr = np.empty(m)
    QLr = np.empty(m)
    QTr = np.empty(m)
    peaks = np.empty(2)
    iT2 = 1.0 / (T * T)
    inf = np.inf
    for b in range(B):
        Ns = _fill(breaks[b], coef[b], per_piece, zfixed, rest, L, mass, Ic, g, kv, ka, 0, iT2,
                   i0, r2, z, tz, w, v, ptr, qr, QLr, QTr, t0, t1, peaks)
        # each sample bounds m on one side (DLCCProblem.rigid_mass_bounds); nup = -upper
        for j in range(m):
            tm = tmax[j]
            for n in range(Ns):
                a0 = t0[j, n]
                a1 = t1[j, n]
                ia = 1.0 / a1
                pu = (tm - a0) * ia
                nu = (-tm - a0) * ia
                stuck = inf if abs(a0) <= tm else -inf
                nup[j, n] = -(pu if a1 > 0.0 else (nu if a1 < 0.0 else stuck))
                lo[j, n] = nu if a1 > 0.0 else (pu if a1 < 0.0 else -stuck)
        lo_best = -inf
        for j in range(m):
            lo_best = max(lo_best, _max_row(lo[j], Ns))
        nup_best, k_best, j_best = _first_max(nup, Ns)
        m_hi = min(-nup_best, mass_max)
        ms = max(m_hi, 0.0)
        # torque margin at m*: first maximum of |tau| / tau_max
        for j in range(m):
            itm = 1.0 / tmax[j]
            for n in range(Ns):
                lo[j, n] = abs(t0[j, n] + ms * t1[j, n]) * itm
        r_best, kr, jr = _first_max(lo, Ns)
        out_f[b, 0] = lo_best
        out_f[b, 1] = m_hi
        out_f[b, 2] = tz[k_best] * T
        out_f[b, 3] = 1.0 - r_best
        out_f[b, 4] = tz[kr] * T
        out_f[b, 5] = abs(t0[jr, kr] + ms * t1[jr, kr])
        out_f[b, 6] = tmax[jr]
        out_i[b, 0] = j_best
        out_i[b, 1] = jr


# ----------------------------------------------------------------------------- min time
@njit(**_JIT)
def _mintime_kernel(breaks, coef, per_piece, zfixed, rest, Mt, It, T_eval, T_kin, L, mass, Ic,
                    g, tmax, kv, ka, Nmax, out_f, out_i):
    """Rigid time bands of a batch; fills out_f (B, 10) and out_i (B, 3).

    out_f columns: T_v, T_A, T_lower, T_upper, z_lower, z_upper, margin, t_margin,
    |tau|, limit; out_i columns: j_lower, j_upper, j_margin. ``T_eval[b] <= 0``
    selects T_min (or the kinematic bound if T_min is infinite) and is overwritten;
    ``T_kin[b] > 0`` replaces the grid's max(T_v, T_A) as the kinematic bound.
    """
    B, m = breaks.shape[0], breaks.shape[1]
    C = min(_CHUNK, Nmax)
    z = np.empty(Nmax)
    w = np.empty((11, m, C))
    v = np.empty((8, C))
    ptr = np.empty(m, dtype=np.int64)
    hh = np.empty((m, Nmax + 2))
    QQ = np.empty((m, Nmax + 2))
    TLa = np.empty((m, Nmax + 2))
    TRa = np.empty((m, Nmax + 2))
    tz = np.empty(Nmax + 2)
    qr = np.empty(m)
    QLr = np.empty(m)
    QTr = np.empty(m)
    peaks = np.empty(2)
    inf = np.inf
    for b in range(B):
        Ns = _fill(breaks[b], coef[b], per_piece, zfixed, rest, L, mass, Ic, g, kv, ka, 1, 1.0,
                   Mt, It, z, tz, w, v, ptr, qr, QLr, QTr, hh, QQ, peaks)
        # per-sample bands of timescale.torque_bands (ERRATA item 2), squared: sqrt is
        # monotone and correctly rounded, so sqrt(max T_L^2) = max T_L exactly
        for j in range(m):
            itm = 1.0 / tmax[j]
            for n in range(Ns):
                hb = hh[j, n] * itm
                Qb = QQ[j, n] * itm
                a = 1.0 - Qb
                bb = 1.0 + Qb
                pos = hb > 0.0
                neg = hb < 0.0
                TL = abs(hb / a if pos else -hb / bb)
                TL = TL if (pos & (a > 0.0)) | (neg & (bb > 0.0)) else 0.0
                TR = abs(hb / -bb if pos else hb / a)
                TR = TR if (pos & (bb < 0.0)) | (neg & (a < 0.0)) else inf
                empty = (pos & ~(a > 0.0)) | (neg & ~(bb > 0.0)) | (
                    ~(pos | neg) & (abs(Qb) > 1.0))
                TLa[j, n] = inf if empty else TL
                TRa[j, n] = -0.0 if empty else -TR
        TLb, kl, jl = _first_max(TLa, Ns)
        nTRb, kr, jr = _first_max(TRa, Ns)    # TRa holds -T_R^2
        TLb = math.sqrt(TLb)
        TRb = math.sqrt(-nTRb)
        vmax = peaks[0]
        TA = math.sqrt(peaks[1])
        Te = T_eval[b]
        if not Te > 0.0:
            # MinTimeProblem's evaluation time: T_min if finite, else the kinematic bound
            Tk = T_kin[b] if T_kin[b] > 0.0 else max(vmax, TA)
            Te = max(Tk, TLb)
            if not Te < inf:
                Te = Tk
        iT2 = 1.0 / (Te * Te)
        for j in range(m):
            itm = 1.0 / tmax[j]
            for n in range(Ns):
                TLa[j, n] = abs(hh[j, n] * iT2 + QQ[j, n]) * itm
        r_best, km, jm = _first_max(TLa, Ns)
        T_eval[b] = Te
        out_f[b, 0] = vmax
        out_f[b, 1] = TA
        out_f[b, 2] = TLb
        out_f[b, 3] = TRb
        out_f[b, 4] = tz[kl]
        out_f[b, 5] = tz[kr]
        out_f[b, 6] = 1.0 - r_best
        out_f[b, 7] = tz[km] * Te
        out_f[b, 8] = abs(hh[jm, km] * iT2 + QQ[jm, km])
        out_f[b, 9] = tmax[jm]
        out_i[b, 0] = jl if TLb > 0.0 else -1
        out_i[b, 1] = jr if TRb < inf else -1
        out_i[b, 2] = jm


# ----------------------------------------------------------------------------- debug
@njit(**_JIT)
def _states_kernel(breaks, coef, per_piece, zfixed, Nmax, q, dq, ddq, zout, nout):
    m = breaks.shape[1]
    z = np.empty(Nmax)
    w0 = np.empty((m, Nmax))
    w1 = np.empty((m, Nmax))
    w2 = np.empty((m, Nmax))
    ptr = np.zeros(m, dtype=np.int64)
    for b in range(breaks.shape[0]):
        N = _grid(breaks[b], per_piece, zfixed, z)
        ptr[:] = 0
        # two blocks, to exercise the piece pointers carried across blocks
        h = N // 2
        _profile(breaks[b], coef[b], z, 0, h, ptr, w0, w1, w2)
        _profile(breaks[b], coef[b], z, h, N - h, ptr, w0[:, h:], w1[:, h:], w2[:, h:])
        for n in range(N):
            zout[b, n] = z[n]
            for j in range(m):
                q[b, n, j] = w0[j, n]
                dq[b, n, j] = w1[j, n]
                ddq[b, n, j] = w2[j, n]
        nout[b] = N


@njit(**_JIT)
def _terms_kernel(q, dq, ddq, L, mass, Ic, g, hL, hT, QL, QT, al, generic):
    m, N = q.shape
    cs = np.empty((m, N))
    sn = np.empty((m, N))
    acx = np.empty((m, N))
    acz = np.empty((m, N))
    v = np.empty((6, N))
    if generic:
        _terms_generic(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al, cs, sn, acx, acz, v)
    else:
        _terms(q, dq, ddq, N, L, mass, Ic, g, hL, hT, QL, QT, al, cs, sn, acx, acz, v)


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


def inverse_dynamics_terms(arm: Arm, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                           generic: bool = False) -> dict[str, np.ndarray]:
    """Debug entry: the five torque terms of the kernel at states (N, m).

    Parameters
    ----------
    q, dq, ddq : arrays, shape (N, m)
        Relative joint angles, rates, accelerations (any time unit).
    generic : bool
        Use the general m-link recursion also for m = 2 (the batches use the fused
        two-link loop).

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
    _terms_kernel(qq, vv, aa, L, mass, Ic, g, hL, hT, QL, QT, al, bool(generic))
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
    kv = np.ascontiguousarray(arm.limits.velocity, dtype=float)
    ka = np.ascontiguousarray(arm.limits.acceleration, dtype=float)
    _dlcc_kernel(breaks, coef, pp, zf, bool(rest), float(T), float(inertia_const),
                 float(inertia_radius) ** 2, float(mass_max), L, mass, Ic, g, tmax, kv, ka,
                 Nmax, out_f, out_i)
    return {"m_lo": out_f[:, 0], "m_hi": out_f[:, 1], "t_hi": out_f[:, 2], "j_hi": out_i[:, 0],
            "torque": (out_f[:, 3], out_f[:, 4], out_i[:, 1], out_f[:, 5], out_f[:, 6])}


def mintime_batch(arm: Arm, breaks: np.ndarray, coef: np.ndarray, per_piece: int | None,
                  payload: float, inertia: float, T_eval: np.ndarray | float | None = None, *,
                  T_kin: np.ndarray | float | None = None, zeta: np.ndarray | None = None,
                  rest: bool = True) -> dict:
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
        else the kinematic bound, as ``MinTimeProblem``).
    T_kin : float or array, shape (B,), optional
        Kinematic lower bound of T to use instead of the grid's max(T_v, T_A)
        (e.g. the exact closed-form peaks of the profile, issue 9 item 1): it
        enters ``T_min``, ``feasible`` and the default ``T_eval``.

    Returns
    -------
    dict
        ``T_v``, ``T_A`` (B,) on the kernel's grid (eq. 3.3); ``T_lower``,
        ``T_upper`` (B,) as :class:`flexarm.planning.timescale.TimeBands`
        (``inf, 0`` when empty, ``T_upper = inf`` when unbounded); ``T_min``,
        ``feasible`` (B,) as its properties (with ``T_kin`` if given); ``z_lower``, ``j_lower``,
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
    if T_kin is None:
        Tk = np.zeros(B)     # <= 0: the grid's max(T_v, T_A)
    else:
        Tk = np.array(np.broadcast_to(np.asarray(T_kin, float), (B,)))
        if not np.all(np.isfinite(Tk) & (Tk > 0)):
            raise ConfigError("T_kin", T_kin, "must be finite numbers > 0")
    _mintime_kernel(breaks, coef, pp, zf, bool(rest), float(payload), float(inertia), Te, Tk,
                    L, mass, Ic, g, tmax, kv, ka, Nmax, out_f, out_i)
    T_v, T_A, T_lo, T_up = out_f[:, 0], out_f[:, 1], out_f[:, 2], out_f[:, 3]
    kin = np.maximum(T_v, T_A) if T_kin is None else Tk
    T_min = np.maximum(kin, T_lo)
    feasible = np.isfinite(T_min) & (T_min <= T_up)
    return {"T_v": T_v, "T_A": T_A, "T_lower": T_lo, "T_upper": T_up, "T_min": T_min,
            "feasible": feasible, "z_lower": out_f[:, 4], "j_lower": out_i[:, 0],
            "z_upper": out_f[:, 5], "j_upper": out_i[:, 1], "T_eval": Te,
            "torque": (out_f[:, 6], out_f[:, 7], out_i[:, 2], out_f[:, 8], out_f[:, 9])}
