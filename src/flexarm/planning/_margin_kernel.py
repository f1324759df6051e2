"""Compiled values of the exact kinematic margins of a batch (the rigid fast path).

:func:`flexarm.planning.constraints.exact_kinematic_margins` finds the extrema of
q, q' and q'' on every polynomial piece in batched numpy; on one candidate at a
time (Harmony Search improvises one harmony per call) that is ~1 ms of numpy
call overhead for ~10 us of arithmetic. :func:`static_values` computes the same
margin *values* (not their times, joints or quantities, which ``evaluate`` does
not return) in one compiled pass, operation for operation as the numpy code:
the same derivative coefficients, the same closed-form quadratic roots, the same
Horner evaluations, the first-occurrence arg-extrema of numpy (a NaN wins) and
numpy's floating remainder. The results are bitwise those of the numpy path
(``tests/planning/test_margin_kernel.py``), so a search that uses it takes the
same decisions.

Roots of a derivative of degree above 2 are found by numpy's companion-matrix
eigenvalues (:func:`flexarm.profiles.real_roots_in`), outside the kernel and
passed in, for q' only: the kernel supports pieces of degree <= 4 (trapezoid 4,
spline 3); a higher degree returns None and the caller uses the numpy path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["MAX_DEGREE", "static_values"]

MAX_DEGREE = 4
"""Highest piece degree of the compiled path (q'' and q''' roots in closed form)."""

_JIT = {"cache": True, "error_model": "numpy"}
_NAN = np.nan
_INF = np.inf


@njit(**_JIT)
def _quadratic_pair(c0, c1, c2):
    """The two roots of c0 + c1 z + c2 z^2 as ``profiles.piecewise._quadratic_roots``
    computes them, term by term (nan where none)."""
    disc = c1 * c1 - 4.0 * c2 * c0
    sq = math.sqrt(disc) if disc >= 0 else _NAN
    qq = -0.5 * (c1 + (1.0 if c1 >= 0 else -1.0) * sq)
    if c2 != 0:
        r1 = qq / c2
    elif c1 != 0:
        r1 = -c0 / c1
    else:
        r1 = _NAN
    if c2 != 0:
        r2 = c0 / qq if qq != 0 else r1
    else:
        r2 = _NAN
    return r1, r2


@njit(**_JIT)
def _arg_extreme(v, n, sign):
    """numpy.argmin (sign = 1) or numpy.argmax (sign = -1) of v[:n]: the first extreme
    value; the first NaN if any (negation is exact, so the comparisons are numpy's)."""
    best = v[0]
    if math.isnan(best):
        return 0
    k = 0
    for i in range(1, n):
        x = v[i]
        if math.isnan(x):
            return i
        if sign * x < sign * best:
            best = x
            k = i
    return k


@njit(**_JIT)
def _argmin(v, n):
    """numpy.argmin of v[:n]: the first minimum; the first NaN if any."""
    return _arg_extreme(v, n, 1.0)


@njit(**_JIT)
def _argmax(v, n):
    """numpy.argmax of v[:n]: the first maximum; the first NaN if any."""
    return _arg_extreme(v, n, -1.0)


@njit(**_JIT)
def _minimum(a, b):
    """numpy.minimum of two floats (NaN propagates, b on ties)."""
    return a if (a < b or math.isnan(a)) else b


@njit(**_JIT)
def _mod(a, b):
    """numpy.mod (npy_divmod's remainder, the sign of the divisor) for b > 0."""
    mod = np.fmod(a, b)
    if mod != 0.0:
        if (b < 0.0) != (mod < 0.0):
            mod += b
    else:
        mod = math.copysign(0.0, b)
    return mod


@njit(**_JIT)
def _derivative(c, deg, out):
    """Coefficients of the derivative of c[:deg+1] into out; returns its degree
    (PiecewisePoly.derivative: c[1:] * (1..deg), the zero polynomial for deg 0)."""
    if deg == 0:
        out[0] = 0.0
        return 0
    for i in range(deg):
        out[i] = c[i + 1] * (i + 1.0)
    return deg - 1


@njit(**_JIT)
def _roots(dc, n, w, out):
    """real_roots_in of the polynomial dc[:n+1], n <= 2, in (0, w): out[:max(n, 1)]."""
    R = max(n, 1)
    if n == 0:
        for i in range(R):
            out[i] = _NAN
        return R
    c0 = dc[0]
    c1 = dc[1]
    c2 = dc[2] if n == 2 else 0.0
    r1, r2 = _quadratic_pair(c0, c1, c2)
    out[0] = r1 if (r1 > 0 and r1 < w) else _NAN
    if R > 1:
        out[1] = r2 if (r2 > 0 and r2 < w) else _NAN
    return R


@njit(**_JIT)
def _extrema(c, deg, w, roots, R, cand, vlo, vhi):
    """PiecewisePoly.extrema of one piece: (lo, hi) of c[:deg+1] on [0, w], the
    candidates 0, w and the R roots of the derivative (NaN: not a candidate)."""
    nc = 2 + R
    cand[0] = 0.0
    cand[1] = w
    for i in range(R):
        cand[2 + i] = roots[i]
    for i in range(nc):
        u = cand[i]
        ok = math.isfinite(u)
        if not ok:
            u = 0.0
        v = c[deg]
        for d in range(deg - 1, -1, -1):
            v = v * u + c[d]
        vlo[i] = v if ok else _INF
        vhi[i] = v if ok else -_INF
    return vlo[_argmin(vlo, nc)], vhi[_argmax(vhi, nc)]


@njit(**_JIT)
def _peak(lo, hi, P, a):
    """PiecewisePoly.peak_abs of one joint from its per-piece (lo, hi)."""
    for k in range(P):
        a[k] = -lo[k] if -lo[k] > hi[k] else hi[k]
    return a[_argmax(a, P)]


@njit(**_JIT)
def _static_kernel(breaks, coef, rootsq, have_rootsq, T, kv, ka, has_pos, plo, phi, s,
                   scale, out, q_end):
    B, m, P1 = breaks.shape
    P = P1 - 1
    D = coef.shape[3] - 1
    c1 = np.empty(D + 1)
    c2 = np.empty(D + 1)
    dc = np.empty(D + 1)
    roots = np.empty(max(D, 1) + 1)
    cand = np.empty(max(D, 1) + 3)
    vlo = np.empty(max(D, 1) + 3)
    vhi = np.empty(max(D, 1) + 3)
    lo = np.empty((m, P))
    hi = np.empty((m, P))
    lo1 = np.empty(P)
    hi1 = np.empty(P)
    lo2 = np.empty(P)
    hi2 = np.empty(P)
    a = np.empty(P)
    pv = np.empty(m)
    pa = np.empty(m)
    flat = np.empty(m * P)
    rat = np.empty(m)
    half = 0.5 * (phi - plo)
    pi = np.pi
    for b in range(B):
        for j in range(m):
            for k in range(P):
                w = breaks[b, j, k + 1] - breaks[b, j, k]
                c = coef[b, j, k]
                # q: extrema from the roots of q'
                n1 = _derivative(c, D, c1)
                if have_rootsq:
                    R = rootsq.shape[3]
                    for i in range(R):
                        roots[i] = rootsq[b, j, k, i]
                else:
                    R = _roots(c1, n1, w, roots)
                lo[j, k], hi[j, k] = _extrema(c, D, w, roots, R, cand, vlo, vhi)
                # q' = c1: extrema from the roots of q''
                n2 = _derivative(c1, n1, c2)
                R = _roots(c2, n2, w, roots)
                lo1[k], hi1[k] = _extrema(c1, n1, w, roots, R, cand, vlo, vhi)
                # q'' = c2: extrema from the roots of q'''
                n3 = _derivative(c2, n2, dc)
                R = _roots(dc, n3, w, roots)
                lo2[k], hi2[k] = _extrema(c2, n2, w, roots, R, cand, vlo, vhi)
            pv[j] = _peak(lo1, hi1, P, a)
            pa[j] = _peak(lo2, hi2, P, a)
            # q(1) as PiecewisePoly.value: the last piece (every inner break <= 1)
            c = coef[b, j, P - 1]
            u = 1.0 - breaks[b, j, P - 1]
            v = c[D]
            for d in range(D - 1, -1, -1):
                v = v * u + c[d]
            q_end[b, j] = v
        Tb = T[b]
        for j in range(m):
            rat[j] = pv[j] / Tb / kv[j]
        out[b, 1] = 1.0 - rat[_argmax(rat, m)]
        T2 = Tb * Tb
        for j in range(m):
            rat[j] = pa[j] / T2 / ka[j]
        out[b, 2] = 1.0 - rat[_argmax(rat, m)]
        for j in range(m):
            rat[j] = pv[j] / kv[j]
        out[b, 4] = rat[_argmax(rat, m)]
        for j in range(m):
            rat[j] = pa[j] / ka[j]
        out[b, 5] = math.sqrt(rat[_argmax(rat, m)])
        if has_pos:
            for j in range(m):
                for k in range(P):
                    dlo = (lo[j, k] - plo[j]) / half[j]
                    dhi = (phi[j] - hi[j, k]) / half[j]
                    flat[j * P + k] = dhi if dhi < dlo else dlo
            out[b, 0] = flat[_argmin(flat, m * P)]
        else:
            out[b, 0] = _INF
        if m < 2:
            out[b, 3] = _INF
        else:
            for j in range(1, m):
                for k in range(P):
                    ml = _mod(lo[j, k], pi)
                    mh = _mod(hi[j, k], pi)
                    dist = _minimum(_minimum(ml, pi - ml), _minimum(mh, pi - mh))
                    kpi = math.ceil(lo[j, k] / pi) * pi
                    flat[(j - 1) * P + k] = 0.0 if kpi <= hi[j, k] else dist
            out[b, 3] = (flat[_argmin(flat, (m - 1) * P)] - s) / scale


@njit(**_JIT)
def _scaled_degrees(s, deg):
    """real_roots_in's effective degrees of the piece-scaled polynomials s (K, n + 1)."""
    K, n1 = s.shape
    n = n1 - 1
    for i in range(K):
        big = abs(s[i, 0])                  # np.max of |s|: NaN if any
        isnan = math.isnan(big)
        for d in range(1, n1):
            a = abs(s[i, d])
            if math.isnan(a):
                isnan = True
            elif a > big:
                big = a
        if isnan:
            big = _NAN
        thr = 1e-13 * (big if big > 0 else 1.0)
        dg = 0
        for d in range(n, -1, -1):          # the highest coefficient above the threshold
            if abs(s[i, d]) > thr:
                dg = d
                break
        deg[i] = dg


@njit(**_JIT)
def _low_roots_and_companions(s, deg, top, rx, comp):
    """Closed-form roots of the degree-1 and -2 rows of s into rx; the companion
    matrices of the degree-``top`` rows into comp (in row order)."""
    K = s.shape[0]
    nc = 0
    dc = np.empty(3)
    for i in range(K):
        dd = deg[i]
        if dd == 1 or dd == 2:
            dc[0] = s[i, 0]
            dc[1] = s[i, 1]
            dc[2] = s[i, 2] if dd == 2 else 0.0
            _quadratic(dc[0], dc[1], dc[2], rx, i)
        elif dd == top:
            for a in range(dd):
                for c in range(dd):
                    comp[nc, a, c] = 0.0
            for a in range(1, dd):
                comp[nc, a, a - 1] = 1.0
            for a in range(dd):
                comp[nc, a, dd - 1] = -s[i, a] / s[i, dd]
            nc += 1
    return nc


@njit(**_JIT)
def _quadratic(c0, c1, c2, rx, i):
    """_quadratic_roots(c0, c1, c2) into rx[i, :2] (nan where none)."""
    rx[i, 0], rx[i, 1] = _quadratic_pair(c0, c1, c2)


@njit(**_JIT)
def _polish(s, deg, top, ev_re, ev_im, rx):
    """Real eigenvalues of the companion matrices, one Newton step each, into rx."""
    K = s.shape[0]
    nc = 0
    for i in range(K):
        if deg[i] != top:
            continue
        for a in range(top):
            re = ev_re[nc, a]
            ar = abs(re)
            mx = ar if (ar >= 1.0 or math.isnan(ar)) else 1.0      # np.maximum(1, |re|)
            rr = re if abs(ev_im[nc, a]) <= 1e-7 * mx else _NAN
            p = 0.0
            dp = 0.0
            for d in range(top, -1, -1):
                dp = dp * rr + p
                p = p * rr + s[i, d]
            step = p / dp if dp != 0 else 0.0
            rx[i, a] = rr - step
        nc += 1


@njit(**_JIT)
def _inside(rx, w, width, out):
    """Roots rx (scaled by w) in the open piece (0, width), nan elsewhere."""
    K, R = out.shape
    for i in range(K):
        for a in range(R):
            r = rx[i, a] * w[i]
            out[i, a] = r if (r > 0 and r < width[i]) else _NAN


def _cubic_roots_in(coef: np.ndarray, width: np.ndarray) -> np.ndarray:
    """:func:`flexarm.profiles.real_roots_in` for polynomials of degree n = 3, bitwise:
    the same scaling, degree test, closed forms and Newton step, compiled, and the same
    companion-matrix eigenvalues (numpy's LAPACK)."""
    n = coef.shape[-1] - 1
    if n != 3:
        raise ValueError(f"_cubic_roots_in needs degree 3, got {n}")
    shape = coef.shape[:-1]
    w = np.where(width > 0, width, 1.0)[..., None]
    s = np.ascontiguousarray((coef * w ** np.arange(n + 1)).reshape(-1, n + 1))
    K = s.shape[0]
    deg = np.empty(K, dtype=np.int64)
    _scaled_degrees(s, deg)
    rx = np.full((K, n), np.nan)
    comp = np.empty((K, n, n))
    nc = _low_roots_and_companions(s, deg, n, rx, comp)
    if nc:
        ev = np.linalg.eigvals(comp[:nc])
        _polish(s, deg, n, np.ascontiguousarray(ev.real), np.ascontiguousarray(ev.imag), rx)
    out = np.empty((K, n))
    _inside(rx, np.ascontiguousarray(w.reshape(-1)),
            np.ascontiguousarray(width, dtype=float).reshape(-1), out)
    return out.reshape(shape + (n,))


def static_values(pp, T, limits, task) -> dict | None:
    """Values of the exact kinematic margins and the kinematic times of a batch.

    Parameters
    ----------
    pp : PiecewisePoly
        breaks (B, m, P + 1), coef (B, m, P, D + 1).
    T : float or array, shape (B,)
        Time scale of the velocity and acceleration margins, s.
    limits : Limits
    task : Task

    Returns
    -------
    dict or None
        ``position``, ``velocity``, ``acceleration``, ``singularity`` (the
        ``value`` of :func:`~.constraints.exact_kinematic_margins`) and ``T_v``,
        ``T_A`` (:func:`~.timescale.kinematic_times`), arrays (B,), and ``q_end``
        (B, m), ``pp.value(1)``: bitwise equal to the numpy path; None if a piece
        has degree > :data:`MAX_DEGREE`.
    """
    B, m, P, D = pp.shape
    if D > MAX_DEGREE:
        return None
    breaks = np.ascontiguousarray(pp.breaks, dtype=float)
    coef = np.ascontiguousarray(pp.coef, dtype=float)
    if D - 1 > 2:   # q' of degree 3: numpy's eigenvalue roots, as PiecewisePoly.extrema
        rootsq = _cubic_roots_in(coef[..., 1:] * np.arange(1, D + 1, dtype=float),
                                 np.diff(breaks, axis=-1))
        have = True
    else:
        rootsq = np.empty((1, 1, 1, 1))
        have = False
    Tb = np.ascontiguousarray(np.broadcast_to(np.asarray(T, dtype=float), (B,)))
    kv = np.ascontiguousarray(limits.velocity, dtype=float)
    ka = np.ascontiguousarray(limits.acceleration, dtype=float)
    if limits.position is None:
        plo = phi = np.zeros(m)
    else:
        plo, phi = (np.ascontiguousarray(a) for a in np.array(limits.position, dtype=float).T)
    s = float(task.singularity_margin)
    scale = s if s > 0 else 0.5 * np.pi
    out = np.empty((B, 6))
    q_end = np.empty((B, m))
    _static_kernel(breaks, coef, rootsq, have, Tb, kv, ka, limits.position is not None,
                   plo, phi, s, scale, out, q_end)
    return {"position": out[:, 0], "velocity": out[:, 1], "acceleration": out[:, 2],
            "singularity": out[:, 3], "T_v": out[:, 4], "T_A": out[:, 5], "q_end": q_end}
