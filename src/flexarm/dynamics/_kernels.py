"""Compiled (numba) kernels of the flexible chain: inertia/gravity assembly,
elastic assembly, a small dense LU solver and quintic Hermite interpolation.

Two kinds of evaluation: the assembled matrices (:func:`chain_inertia` for M and
h, :func:`chain_elastic` for f and K; the iteration matrix, the statics and the
reference integrator) and the matrix-free forces of the fast integrator
(:func:`chain_forces` for ``M qdd + h`` without forming M, O(n) instead of
O(n^2) per Gauss point; :func:`chain_elastic_fast` with the closed-form element of
:func:`flexarm.dynamics.beam.element_forces_reduced`). Both are checked against
each other to rounding in ``tests/dynamics/test_fast_integrator.py``.

Generalized coordinates ``q = [theta_1..theta_m, (w, psi) of nodes 1..n_e of
link 1, ..., of link m]`` (node 0 of each link is clamped to its joint). Link i
occupies ``q[off[i] : off[i] + 2 ne[i]]``.

All kernels take the chain description as plain arrays (see
``flexible._Chain``): ``lk, rhoA, rhoI`` (m,) floats, ``ne, off`` (m,) ints,
``sc = [m_tip, I_tip, g]``, ``flags = [complete, rotary, large, full_shear]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from flexarm.dynamics.beam import element_forces_ws, element_terms_reduced

_R3 = 0.5 / math.sqrt(3.0)


@njit(cache=True)
def chain_inertia(q, dq, lk, ne, off, rhoA, rhoI, sc, flags, M, h, out):
    """Mass matrix, velocity-product + gravity forces, tip position, gravity energy.

    The inertia forces follow from virtual work at the Gauss points (eqs. 2.3,
    2.4): ``M = sum rhoA J^T J (+ rhoI J_w^T J_w)``, ``h = sum rhoA J^T (Jdot qdot
    + g e_z)`` where ``J = dp/dq`` of the material point p and ``J_w`` the
    Jacobian of the section's absolute rotation (rotary inertia option). Two
    Gauss points per element integrate these exactly (p is linear in x inside
    an element).

    Parameters
    ----------
    q, dq : (n,) coordinates and rates.
    M : (n, n), h : (n,) outputs (overwritten).
    out : (4,) output: tip x, tip z, gravity potential energy, (unused).
    """
    m = lk.shape[0]
    n = q.shape[0]
    complete = flags[0]
    rotary = flags[1]
    mt = sc[0]
    It = sc[1]
    g = sc[2]
    for a in range(n):
        h[a] = 0.0
        for b in range(n):
            M[a, b] = 0.0
    Jrx = np.zeros(n)
    Jrz = np.zeros(n)
    isphi = np.zeros(n)
    cols = np.empty(3 * m + 4, dtype=np.int64)
    kc = np.empty(3 * m + 8, dtype=np.int64)
    jx = np.empty(3 * m + 8)
    jz = np.empty(3 * m + 8)
    jw = np.empty(3 * m + 8)
    nup = 0
    phi = 0.0
    dphi = 0.0
    rx = 0.0
    rz = 0.0
    arx = 0.0
    arz = 0.0
    pe = 0.0
    for i in range(m):
        phi += q[i]
        dphi += dq[i]
        cols[nup] = i
        isphi[i] = 1.0
        nup += 1
        c = math.cos(phi)
        s = math.sin(phi)
        enx = -s
        enz = c
        he = lk[i] / ne[i]
        for e in range(ne[i]):
            ia = off[i] + 2 * (e - 1) if e > 0 else -1
            ib = off[i] + 2 * e
            wa = q[ia] if ia >= 0 else 0.0
            wad = dq[ia] if ia >= 0 else 0.0
            wb = q[ib]
            wbd = dq[ib]
            for ip in range(2):
                xi = 0.5 - _R3 if ip == 0 else 0.5 + _R3
                wt = 0.5 * he
                Na = 1.0 - xi
                Nb = xi
                x = (e + xi) * he
                w = Na * wa + Nb * wb
                wd = Na * wad + Nb * wbd
                Rsx = c * x - s * w
                Rsz = s * x + c * w
                ax = arx - dphi * dphi * Rsx - 2.0 * dphi * wd * c
                az = arz - dphi * dphi * Rsz - 2.0 * dphi * wd * s
                pe += wt * rhoA[i] * g * (rz + Rsz)
                k = 0
                for j in range(nup):
                    cc = cols[j]
                    kc[k] = cc
                    jx[k] = Jrx[cc] - isphi[cc] * Rsz
                    jz[k] = Jrz[cc] + isphi[cc] * Rsx
                    jw[k] = isphi[cc]
                    k += 1
                if ia >= 0:
                    kc[k] = ia
                    jx[k] = Na * enx
                    jz[k] = Na * enz
                    jw[k] = 0.0
                    k += 1
                    kc[k] = ia + 1
                    jx[k] = 0.0
                    jz[k] = 0.0
                    jw[k] = Na
                    k += 1
                kc[k] = ib
                jx[k] = Nb * enx
                jz[k] = Nb * enz
                jw[k] = 0.0
                k += 1
                kc[k] = ib + 1
                jx[k] = 0.0
                jz[k] = 0.0
                jw[k] = Nb
                k += 1
                mA = wt * rhoA[i]
                mI = wt * rhoI[i] if rotary else 0.0
                for a in range(k):
                    ca = kc[a]
                    h[ca] += mA * (jx[a] * ax + jz[a] * (az + g))
                    for b in range(k):
                        M[ca, kc[b]] += mA * (jx[a] * jx[b] + jz[a] * jz[b]) + mI * jw[a] * jw[b]
        # advance to the tip of link i
        itw = off[i] + 2 * (ne[i] - 1)
        wtip = q[itw]
        wtipd = dq[itw]
        Rsx = c * lk[i] - s * wtip
        Rsz = s * lk[i] + c * wtip
        for j in range(nup):
            cc = cols[j]
            Jrx[cc] -= isphi[cc] * Rsz
            Jrz[cc] += isphi[cc] * Rsx
        arx += -dphi * dphi * Rsx - 2.0 * dphi * wtipd * c
        arz += -dphi * dphi * Rsz - 2.0 * dphi * wtipd * s
        rx += Rsx
        rz += Rsz
        Jrx[itw] = enx
        Jrz[itw] = enz
        cols[nup] = itw
        nup += 1
        cols[nup] = itw + 1
        nup += 1
        if complete:
            isphi[itw + 1] = 1.0
            if i < m - 1:
                phi += q[itw + 1]
                dphi += dq[itw + 1]
    # payload: point mass at the tip and its rotary inertia
    for a in range(nup):
        ca = cols[a]
        h[ca] += mt * (Jrx[ca] * arx + Jrz[ca] * (arz + g))
        for b in range(nup):
            cb = cols[b]
            M[ca, cb] += mt * (Jrx[ca] * Jrx[cb] + Jrz[ca] * Jrz[cb]) + It * isphi[ca] * isphi[cb]
    pe += mt * g * rz
    out[0] = rx
    out[1] = rz
    out[2] = pe


@njit(cache=True)
def chain_elastic(q, lk, ne, off, EA, EI, kGA, flags, f, K):
    """Elastic forces f = dU/dq (n,) and tangent K (n, n); returns U (eq. 2.5)."""
    return chain_elastic_t(q, lk, ne, off, EA, EI, kGA, flags, f, K, 1)


@njit(cache=True)
def chain_elastic_t(q, lk, ne, off, EA, EI, kGA, flags, f, K, tangent):
    """:func:`chain_elastic`; ``tangent = 0`` computes f and U only (K untouched)."""
    m = lk.shape[0]
    n = q.shape[0]
    large = flags[2]
    full = flags[3]
    for a in range(n):
        f[a] = 0.0
    if tangent:
        for a in range(m, n):
            for b in range(m, n):
                K[a, b] = 0.0
    u = np.empty(4)
    fe = np.empty(4)
    Ke = np.empty((4, 4))
    idx = np.empty(4, dtype=np.int64)
    g = np.empty(3)
    H = np.empty((3, 3))
    B = np.zeros((3, 4))
    U = 0.0
    for i in range(m):
        he = lk[i] / ne[i]
        for e in range(ne[i]):
            if e > 0:
                idx[0] = off[i] + 2 * (e - 1)
                idx[1] = idx[0] + 1
            else:
                idx[0] = -1
                idx[1] = -1
            idx[2] = off[i] + 2 * e
            idx[3] = idx[2] + 1
            for a in range(4):
                u[a] = q[idx[a]] if idx[a] >= 0 else 0.0
            U += element_forces_ws(u, he, EA[i], EI[i], kGA[i], large, full, fe, Ke, g, H, B,
                                   tangent)
            for a in range(4):
                if idx[a] < 0:
                    continue
                f[idx[a]] += fe[a]
                if not tangent:
                    continue
                for b in range(4):
                    if idx[b] >= 0:
                        K[idx[a], idx[b]] += Ke[a, b]
    return U


@njit(cache=True)
def chain_elastic_fast(q, lk, ne, off, EA, EI, kGA, flags, f, K, tangent, fe, Ke):
    """:func:`chain_elastic_t` with the closed-form element, no allocation.

    The element is :func:`flexarm.dynamics.beam.element_forces_reduced` (one-point
    shear, the models' rule); with ``flags[3]`` (full shear, tests only) the
    generic :func:`flexarm.dynamics.beam.element_forces_ws`. fe (4,) and Ke (4, 4)
    are work arrays. Returns U.
    """
    m = lk.shape[0]
    n = q.shape[0]
    large = flags[2]
    full = flags[3]
    for a in range(n):
        f[a] = 0.0
    if tangent:
        for a in range(m, n):
            for b in range(m, n):
                K[a, b] = 0.0
    U = 0.0
    for i in range(m):
        he = lk[i] / ne[i]
        for e in range(ne[i]):
            ib = off[i] + 2 * e
            ia = ib - 2 if e > 0 else -1            # -1: node 0 clamped to the joint
            wa = q[ia] if ia >= 0 else 0.0
            pa = q[ia + 1] if ia >= 0 else 0.0
            if full:
                u = np.empty(4)
                u[0] = wa
                u[1] = pa
                u[2] = q[ib]
                u[3] = q[ib + 1]
                U += element_forces_ws(u, he, EA[i], EI[i], kGA[i], large, full, fe, Ke,
                                       np.empty(3), np.empty((3, 3)), np.zeros((3, 4)), tangent)
                g0, g1, g2, g3 = fe[0], fe[1], fe[2], fe[3]
            else:
                Ue, g0, g1, g2, g3 = element_terms_reduced(
                    wa, pa, q[ib], q[ib + 1], he, EA[i], EI[i], kGA[i], large, Ke, tangent)
                U += Ue
            if ia >= 0:
                f[ia] += g0
                f[ia + 1] += g1
            f[ib] += g2
            f[ib + 1] += g3
            if tangent:
                a0 = 0 if ia >= 0 else 2
                for a in range(a0, 4):
                    ga = ia + a if a < 2 else ib + a - 2
                    for b in range(a0, 4):
                        gb = ia + b if b < 2 else ib + b - 2
                        K[ga, gb] += Ke[a, b]
    return U


@njit(cache=True)
def chain_forces(q, dq, ddq, y, lk, ne, off, rhoA, rhoI, sc, flags, F, FY, Jrx, Jrz, isphi,
                 cols, out, energy):
    """Inertia and gravity forces ``F = M(q) ddq + h(q, dq)`` without forming M.

    The virtual work of :func:`chain_inertia` at the same Gauss points, summed
    as forces: at each point the absolute acceleration ``p_ddot = J ddq + Jdot dq``
    (recursively along the chain, the root acceleration of link i carried from the
    tip of link i-1) gives the force ``rhoA w (p_ddot + g e_z)`` and, with rotary
    inertia, the moment ``rhoI w (phi_ddot + psi_ddot)``. The local coordinates take
    them with their shape functions, the upstream ones (joints, upstream tip
    nodes) through the link's resultant force and moment, so the cost is O(n) per
    link instead of O(n^2) per point. The kinetic energy ``1/2 dq^T M dq`` is summed
    on the way.

    Parameters
    ----------
    q, dq, ddq : (n,) coordinates, rates and accelerations.
    y : (n,) or (0,)
        With n entries, also ``FY = M(q) y`` (the mass-proportional damping term).
    F, FY : (n,) outputs (overwritten; FY only with y).
    Jrx, Jrz, isphi : (n,) float, cols : (n,) int
        Work arrays.
    out : (4,) output
        Tip x, tip z, gravity potential energy, kinetic energy.
    energy : int
        0 skips the two energies (out[2] = out[3] = 0): the Newton iterations need
        the forces only.
    """
    m = lk.shape[0]
    n = q.shape[0]
    complete = flags[0]
    rotary = flags[1]
    mt = sc[0]
    It = sc[1]
    g = sc[2]
    use_y = y.shape[0] == n
    for a in range(n):
        F[a] = 0.0
        if use_y:
            FY[a] = 0.0
        Jrx[a] = 0.0
        Jrz[a] = 0.0
        isphi[a] = 0.0
    nup = 0
    phi = 0.0
    dphi = 0.0
    ddphi = 0.0
    yphi = 0.0
    rx = 0.0        # root of link i: position, velocity, acceleration, (M y)-"acceleration"
    rz = 0.0
    vrx = 0.0
    vrz = 0.0
    arx = 0.0
    arz = 0.0
    ryx = 0.0
    ryz = 0.0
    pe = 0.0
    ke = 0.0
    itw = 0
    for i in range(m):
        phi += q[i]
        dphi += dq[i]
        ddphi += ddq[i]
        if use_y:
            yphi += y[i]
        cols[nup] = i
        isphi[i] = 1.0
        nup += 1
        c = math.cos(phi)
        s = math.sin(phi)
        enx = -s
        enz = c
        he = lk[i] / ne[i]
        mA = 0.5 * he * rhoA[i]
        mI = 0.5 * he * rhoI[i] if rotary else 0.0
        SFx = 0.0       # resultant force and moment (about the root) of link i
        SFz = 0.0
        Smo = 0.0
        SYx = 0.0
        SYz = 0.0
        SYm = 0.0
        for e in range(ne[i]):
            ib = off[i] + 2 * e
            ia = ib - 2 if e > 0 else -1
            wa = 0.0
            wad = 0.0
            wadd = 0.0
            pad = 0.0
            padd = 0.0
            ywa = 0.0
            ypa = 0.0
            ywb = 0.0
            ypb = 0.0
            if ia >= 0:
                wa = q[ia]
                wad = dq[ia]
                wadd = ddq[ia]
                pad = dq[ia + 1]
                padd = ddq[ia + 1]
                if use_y:
                    ywa = y[ia]
                    ypa = y[ia + 1]
            if use_y:
                ywb = y[ib]
                ypb = y[ib + 1]
            wb = q[ib]
            wbd = dq[ib]
            wbdd = ddq[ib]
            pbd = dq[ib + 1]
            pbdd = ddq[ib + 1]
            ga = 0.0        # generalized forces on the element's own coordinates
            gpa = 0.0
            gb = 0.0
            gpb = 0.0
            ya = 0.0
            ypsa = 0.0
            yb = 0.0
            ypsb = 0.0
            for ip in range(2):
                xi = 0.5 - _R3 if ip == 0 else 0.5 + _R3
                Na = 1.0 - xi
                Nb = xi
                x = (e + xi) * he
                w = Na * wa + Nb * wb
                wd = Na * wad + Nb * wbd
                wdd = Na * wadd + Nb * wbdd
                Rsx = c * x - s * w
                Rsz = s * x + c * w
                ax = arx - ddphi * Rsz - dphi * dphi * Rsx - 2.0 * dphi * wd * c + wdd * enx
                az = arz + ddphi * Rsx - dphi * dphi * Rsz - 2.0 * dphi * wd * s + wdd * enz
                if energy:
                    vx = vrx - dphi * Rsz + wd * enx
                    vz = vrz + dphi * Rsx + wd * enz
                    om = dphi + Na * pad + Nb * pbd
                    ke += 0.5 * (mA * (vx * vx + vz * vz) + mI * om * om)
                    pe += mA * g * (rz + Rsz)
                Fx = mA * ax
                Fz = mA * (az + g)
                Mr = mI * (ddphi + Na * padd + Nb * pbdd)
                Fn = Fx * enx + Fz * enz
                ga += Na * Fn
                gb += Nb * Fn
                gpa += Na * Mr
                gpb += Nb * Mr
                SFx += Fx
                SFz += Fz
                Smo += Rsx * Fz - Rsz * Fx + Mr
                if use_y:   # M y: the same with y in place of ddq, no velocity or gravity
                    wy = Na * ywa + Nb * ywb
                    Yx = mA * (ryx - yphi * Rsz + wy * enx)
                    Yz = mA * (ryz + yphi * Rsx + wy * enz)
                    Ym = mI * (yphi + Na * ypa + Nb * ypb)
                    Yn = Yx * enx + Yz * enz
                    ya += Na * Yn
                    yb += Nb * Yn
                    ypsa += Na * Ym
                    ypsb += Nb * Ym
                    SYx += Yx
                    SYz += Yz
                    SYm += Rsx * Yz - Rsz * Yx + Ym
            if ia >= 0:
                F[ia] += ga
                F[ia + 1] += gpa
            F[ib] += gb
            F[ib + 1] += gpb
            if use_y:
                if ia >= 0:
                    FY[ia] += ya
                    FY[ia + 1] += ypsa
                FY[ib] += yb
                FY[ib + 1] += ypsb
        for j in range(nup):
            cc = cols[j]
            F[cc] += Jrx[cc] * SFx + Jrz[cc] * SFz + isphi[cc] * Smo
            if use_y:
                FY[cc] += Jrx[cc] * SYx + Jrz[cc] * SYz + isphi[cc] * SYm
        # advance to the tip of link i
        itw = off[i] + 2 * (ne[i] - 1)
        wtip = q[itw]
        wtipd = dq[itw]
        wtipdd = ddq[itw]
        Rsx = c * lk[i] - s * wtip
        Rsz = s * lk[i] + c * wtip
        for j in range(nup):
            cc = cols[j]
            Jrx[cc] -= isphi[cc] * Rsz
            Jrz[cc] += isphi[cc] * Rsx
        if energy:
            vrx += -dphi * Rsz + wtipd * enx
            vrz += dphi * Rsx + wtipd * enz
        arx += -ddphi * Rsz - dphi * dphi * Rsx - 2.0 * dphi * wtipd * c + wtipdd * enx
        arz += ddphi * Rsx - dphi * dphi * Rsz - 2.0 * dphi * wtipd * s + wtipdd * enz
        if use_y:
            ryx += -yphi * Rsz + y[itw] * enx
            ryz += yphi * Rsx + y[itw] * enz
        rx += Rsx
        rz += Rsz
        Jrx[itw] = enx
        Jrz[itw] = enz
        cols[nup] = itw
        nup += 1
        cols[nup] = itw + 1
        nup += 1
        if complete:
            isphi[itw + 1] = 1.0
            if i < m - 1:
                phi += q[itw + 1]
                dphi += dq[itw + 1]
                ddphi += ddq[itw + 1]
                if use_y:
                    yphi += y[itw + 1]
    # payload: point mass at the tip and its rotary inertia (turning with the tip section
    # under "complete" kinematics)
    om = dphi
    al = ddphi
    if complete:
        om += dq[itw + 1]
        al += ddq[itw + 1]
        if use_y:
            yphi += y[itw + 1]
    Fx = mt * arx
    Fz = mt * (arz + g)
    Mo = It * al
    Yx = mt * ryx
    Yz = mt * ryz
    Ym = It * yphi
    for j in range(nup):
        cc = cols[j]
        F[cc] += Jrx[cc] * Fx + Jrz[cc] * Fz + isphi[cc] * Mo
        if use_y:
            FY[cc] += Jrx[cc] * Yx + Jrz[cc] * Yz + isphi[cc] * Ym
    if energy:
        ke += 0.5 * (mt * (vrx * vrx + vrz * vrz) + It * om * om)
        pe += mt * g * rz
    out[0] = rx
    out[1] = rz
    out[2] = pe
    out[3] = ke


@njit(cache=True)
def lu_factor(A, piv):
    """In-place LU factorization with partial pivoting; returns 0 or 1 if singular."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for r in range(k + 1, n):
            if abs(A[r, k]) > big:
                big = abs(A[r, k])
                p = r
        piv[k] = p
        if big == 0.0 or not math.isfinite(big):
            return 1
        if p != k:
            for cidx in range(n):
                tmp = A[k, cidx]
                A[k, cidx] = A[p, cidx]
                A[p, cidx] = tmp
        inv = 1.0 / A[k, k]
        for r in range(k + 1, n):
            A[r, k] *= inv
            lrk = A[r, k]
            if lrk != 0.0:
                for cidx in range(k + 1, n):
                    A[r, cidx] -= lrk * A[k, cidx]
    return 0


@njit(cache=True)
def lu_solve(A, piv, b):
    """Solve in place A x = b with the factors of :func:`lu_factor`."""
    n = A.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for r in range(n):
        acc = b[r]
        for cidx in range(r):
            acc -= A[r, cidx] * b[cidx]
        b[r] = acc
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for cidx in range(r + 1, n):
            acc -= A[r, cidx] * b[cidx]
        b[r] = acc / A[r, r]


@njit(cache=True)
def lu_inverse_t(A, piv, AinvT):
    """AinvT = (A^-1)^T from the factors of :func:`lu_factor`.

    For an iteration matrix kept over many solves: ``x = A^-1 b`` is then
    ``x = sum_j b_j AinvT[j, :]``, row updates that vectorize (the triangular solves
    of :func:`lu_solve` are chains of dependent updates). The inverse is built with
    whole-row operations as well: ``A^T = U^T L^T P``, so ``(A^T)^-1 = P^T L^-T U^-T``,
    solved row-wise on the identity.
    """
    n = A.shape[0]
    X = AinvT
    for a in range(n):
        for b in range(n):
            X[a, b] = 0.0
        X[a, a] = 1.0
    # rows of W = U^-T: W[r] = (e_r - sum_{c<r} U[c, r] W[c]) / U[r, r]
    for r in range(n):
        for c in range(r):
            u = A[c, r]
            if u != 0.0:
                for b in range(n):
                    X[r, b] -= u * X[c, b]
        inv = 1.0 / A[r, r]
        for b in range(n):
            X[r, b] *= inv
    # rows of L^-T W: Z[r] = W[r] - sum_{c>r} L[c, r] Z[c], from the last row up
    for r in range(n - 1, -1, -1):
        for c in range(r + 1, n):
            lv = A[c, r]
            if lv != 0.0:
                for b in range(n):
                    X[r, b] -= lv * X[c, b]
    # P^T: undo the row interchanges in reverse order
    for k in range(n - 1, -1, -1):
        p = piv[k]
        if p != k:
            for b in range(n):
                tmp = X[k, b]
                X[k, b] = X[p, b]
                X[p, b] = tmp


@njit(cache=True)
def hermite5(tau, d, q0, v0, a0, q1, v1, a1, q, v, a):
    """Quintic Hermite interpolation on one interval of length d at tau in [0, 1]."""
    t2 = tau * tau
    t3 = t2 * tau
    t4 = t3 * tau
    t5 = t4 * tau
    H0 = 1 - 10 * t3 + 15 * t4 - 6 * t5
    H1 = tau - 6 * t3 + 8 * t4 - 3 * t5
    H2 = 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5
    H3 = 0.5 * t3 - t4 + 0.5 * t5
    H4 = -4 * t3 + 7 * t4 - 3 * t5
    H5 = 10 * t3 - 15 * t4 + 6 * t5
    D0 = -30 * t2 + 60 * t3 - 30 * t4
    D1 = 1 - 18 * t2 + 32 * t3 - 15 * t4
    D2 = tau - 4.5 * t2 + 6 * t3 - 2.5 * t4
    D3 = 1.5 * t2 - 4 * t3 + 2.5 * t4
    D4 = -12 * t2 + 28 * t3 - 15 * t4
    D5 = 30 * t2 - 60 * t3 + 30 * t4
    E0 = -60 * tau + 180 * t2 - 120 * t3
    E1 = -36 * tau + 96 * t2 - 60 * t3
    E2 = 1 - 9 * tau + 18 * t2 - 10 * t3
    E3 = 3 * tau - 12 * t2 + 10 * t3
    E4 = -24 * tau + 84 * t2 - 60 * t3
    E5 = 60 * tau - 180 * t2 + 120 * t3
    for j in range(q0.shape[0]):
        q[j] = (H0 * q0[j] + d * H1 * v0[j] + d * d * H2 * a0[j] + d * d * H3 * a1[j]
                + d * H4 * v1[j] + H5 * q1[j])
        v[j] = (D0 * q0[j] + d * D1 * v0[j] + d * d * D2 * a0[j] + d * d * D3 * a1[j]
                + d * D4 * v1[j] + D5 * q1[j]) / d
        a[j] = (E0 * q0[j] + d * E1 * v0[j] + d * d * E2 * a0[j] + d * d * E3 * a1[j]
                + d * E4 * v1[j] + E5 * q1[j]) / (d * d)
