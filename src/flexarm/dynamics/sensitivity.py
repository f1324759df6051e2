"""Forward sensitivities of a prescribed-motion simulation of the flexible chain (issue 20).

The generalized-alpha step of :mod:`flexarm.dynamics.integrate` solves, for the
flexible accelerations ``a_f`` of step n+1, the residual

.. math:: R = \\Phi_f(q_{n+1}, \\dot q_{n+1}, \\ddot q_{n+1}; p) = 0,
          \\qquad \\Phi = M(q)\\ddot q + h(q, \\dot q) + f(q) + D \\dot q_f
          \\quad\\text{(eq. 5.2)},

with ``q_f, qdot_f`` affine in ``a_f`` through the generalized-alpha relations and
the joint rows of ``q, qdot, qddot`` prescribed. At the converged step the implicit
function theorem gives the sensitivity to any parameter p (design vector,
tip mass, transfer time):

.. math:: J \\, \\frac{d a_f}{dp} = -\\Bigl(\\frac{\\partial \\Phi_f}{\\partial q}
          \\frac{dq^*}{dp} + \\frac{\\partial \\Phi_f}{\\partial \\dot q}
          \\frac{d\\dot q^*}{dp} + M_{f\\cdot}\\frac{d\\ddot q^*}{dp}
          + \\frac{\\partial \\Phi_f}{\\partial p}\\Bigr), \\qquad
          J = M_{ff} + \\gamma' \\frac{\\partial \\Phi_f}{\\partial \\dot q_f}
          + \\beta' \\frac{\\partial \\Phi_f}{\\partial q_f},

where the starred terms are the parts that do not depend on ``a_f`` of step n+1
(the previous state's sensitivities, the prescribed joint motion's, and, for T,
the step size's), ``gamma' = h gamma c``, ``beta' = h^2 beta c``,
``c = (1 - alpha_f) / (1 - alpha_m)``. J is the *exact* Newton matrix (the
integrator's iteration matrix leaves the inertia and velocity derivatives out).
The sensitivities are propagated step by step with the state; they are exact
derivatives of the discrete scheme (to the Newton tolerance), so they match
central differences of the simulation, not of the continuous equations.

The partial derivatives of Phi, at each converged step:

* ``dPhi / d qddot = M(q)``, assembled (:func:`~._kernels.chain_inertia`);
* ``dPhi / d qdot``: central differences of the compiled inertia forces
  (:func:`~._kernels.chain_forces`), which are quadratic in ``qdot``, so the
  differences are exact to rounding at a unit step, plus ``beta K_0``;
* ``dPhi / d q``: the elastic tangent (:func:`~._kernels.chain_elastic_fast`,
  exact) plus central differences of the inertia forces at a step of
  :data:`DQ` (trigonometric in the joint angles, polynomial in the nodal
  coordinates: relative error ~1e-10);
* the tip mass: the inertia forces are affine in ``(m_tip, I_tip)``, so one
  difference of unit step is exact; the stiffness damping coefficient:
  ``K_0 qdot_f``.

The joint motion between output samples is the quintic Hermite interpolant of
the samples (:func:`~._kernels.hermite5`), linear in the samples and smooth in
the interval length; both derivatives are propagated. The initial state (the
static deflection, :func:`~.integrate.static_equilibrium`, and the regularized
initial accelerations of ``flexible._initial_accelerations``) is differentiated
the same way.

Why forward sensitivities (not complex step or AD): the compiled kernels are real
numba code (complex step would need a second, complex copy of every kernel; no AD
tool reaches into them), the number of parameters (K m + 2, ~18) is small, and
the step's exact Jacobian is what a full Newton iteration needs anyway: one
simulation gives the state and all its derivatives, at about the cost of
forward differences (one simulation per parameter) but exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from flexarm.dynamics._kernels import (
    chain_elastic_fast,
    chain_forces,
    chain_inertia,
    hermite5,
    lu_factor,
    lu_solve,
)
from flexarm.dynamics.integrate import alpha_parameters, check_steps

__all__ = ["DQ", "SensitivityResult", "prescribed_sensitivities"]

DQ = 1e-5
"""Central-difference step of the inertia forces in the coordinates (rad, m)."""

_DV = 1.0
"""Central-difference step in the rates (the forces are quadratic in them: exact)."""

_STATUS = {1: "Newton iteration did not converge", 2: "non-finite or diverged state",
           3: "singular Jacobian"}


@njit(cache=True)
def _inertial(q, v, acc, lk, ne, off, rhoA, rhoI, sc, flags, ad, y, F, FY, Jrx, Jrz, isphi,
              cols, out, res):
    """res = M acc + h (+ alpha M_ff v_f on the flexible rows); out[0:2] the tip."""
    m = lk.shape[0]
    n = q.shape[0]
    use_y = ad != 0.0
    if use_y:
        for a in range(n):
            y[a] = v[a] if a >= m else 0.0
        chain_forces(q, v, acc, y, lk, ne, off, rhoA, rhoI, sc, flags, F, FY, Jrx, Jrz, isphi,
                     cols, out, 0)
    else:
        chain_forces(q, v, acc, y[:0], lk, ne, off, rhoA, rhoI, sc, flags, F, FY, Jrx, Jrz,
                     isphi, cols, out, 0)
    for a in range(n):
        res[a] = F[a]
        if use_y and a >= m:
            res[a] += ad * FY[a]


@njit(cache=True)
def _partials(q, v, acc, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd, K0,
              W, Phi, Jq, Jv, Ja, Jsc, Jb, tip, Jtip, Kel):
    """Phi (n,), its partials Jq, Jv, Ja (n, n), Jsc (n, 2) in (m_tip, I_tip), Jb (n,) in beta,
    the tip (2,) and its Jacobian Jtip (2, n); Kel (n, n) the elastic tangent.

    W: tuple of work arrays (F, FY, Jrx, Jrz, isphi, cols, out, res, y, qq, fel, fe, Ke, M, hM,
    oM, sc2, fw2).
    """
    F, FY, Jrx, Jrz, isphi, cols, out, res, y, qq, fel, fe, Ke, M, hM, oM, sc2, fw2 = W
    m = lk.shape[0]
    n = q.shape[0]
    chain_inertia(q, v, lk, ne, off, rhoA, rhoI, sc, flags, M, hM, oM)
    for a in range(n):
        for b in range(n):
            Ja[a, b] = M[a, b]
    chain_elastic_fast(q, lk, ne, off, EA, EI, kGA, flags, fel, Kel, 1, fe, Ke)
    _inertial(q, v, acc, lk, ne, off, rhoA, rhoI, sc, flags, ad, y, F, FY, Jrx, Jrz, isphi,
              cols, out, res)
    tip[0] = out[0]
    tip[1] = out[1]
    for a in range(n):
        Phi[a] = res[a] + fel[a]
        Jb[a] = 0.0
    for a in range(m, n):
        s = 0.0
        for b in range(m, n):
            s += K0[a - m, b - m] * v[b]
        Phi[a] += bd * s
        Jb[a] = s
    # tip mass and inertia: the forces are affine in them (one unit difference each)
    for c in range(2):
        sc2[0] = sc[0] + (1.0 if c == 0 else 0.0)
        sc2[1] = sc[1] + (1.0 if c == 1 else 0.0)
        sc2[2] = sc[2]
        _inertial(q, v, acc, lk, ne, off, rhoA, rhoI, sc2, flags, ad, y, F, FY, Jrx, Jrz, isphi,
                  cols, out, fw2)
        for a in range(n):
            Jsc[a, c] = fw2[a] - res[a]
    # coordinates and rates: central differences of the inertia forces
    for b in range(n):
        qq[:] = q
        qq[b] = q[b] + DQ
        _inertial(qq, v, acc, lk, ne, off, rhoA, rhoI, sc, flags, ad, y, F, FY, Jrx, Jrz, isphi,
                  cols, out, res)
        for a in range(n):
            Jq[a, b] = res[a]
        tx, tz = out[0], out[1]
        qq[b] = q[b] - DQ
        _inertial(qq, v, acc, lk, ne, off, rhoA, rhoI, sc, flags, ad, y, F, FY, Jrx, Jrz, isphi,
                  cols, out, res)
        for a in range(n):
            Jq[a, b] = (Jq[a, b] - res[a]) / (2.0 * DQ) + Kel[a, b] * (a >= m and b >= m)
        Jtip[0, b] = (tx - out[0]) / (2.0 * DQ)
        Jtip[1, b] = (tz - out[1]) / (2.0 * DQ)
        qq[:] = v
        qq[b] = v[b] + _DV
        _inertial(q, qq, acc, lk, ne, off, rhoA, rhoI, sc, flags, ad, y, F, FY, Jrx, Jrz, isphi,
                  cols, out, res)
        for a in range(n):
            Jv[a, b] = res[a]
        qq[b] = v[b] - _DV
        _inertial(q, qq, acc, lk, ne, off, rhoA, rhoI, sc, flags, ad, y, F, FY, Jrx, Jrz, isphi,
                  cols, out, res)
        for a in range(n):
            Jv[a, b] = (Jv[a, b] - res[a]) / (2.0 * _DV)
            if a >= m and b >= m:
                Jv[a, b] += bd * K0[a - m, b - m]
    # leave the tip at the state in out
    _inertial(q, v, acc, lk, ne, off, rhoA, rhoI, sc, flags, ad, y, F, FY, Jrx, Jrz, isphi,
              cols, out, res)


@njit(cache=True)
def _work(n):
    return (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
            np.zeros(n, dtype=np.int64), np.zeros(4), np.zeros(n), np.zeros(n), np.zeros(n),
            np.zeros(n), np.zeros(4), np.zeros((4, 4)), np.zeros((n, n)), np.zeros(n),
            np.zeros(4), np.zeros(3), np.zeros(n))


@njit(cache=True)
def _combine(Jq, Jv, Ja, Jsc, Jb, dq, dv, da, dscp, dbp, rows0, rows1, out):
    """out[a - rows0] = (Jq dq + Jv dv + Ja da + Jsc dscp + Jb dbp)[a] for rows0 <= a < rows1."""
    n = dq.shape[0]
    for a in range(rows0, rows1):
        s = Jsc[a, 0] * dscp[0] + Jsc[a, 1] * dscp[1] + Jb[a] * dbp
        for b in range(n):
            s += Jq[a, b] * dq[b] + Jv[a, b] * dv[b] + Ja[a, b] * da[b]
        out[a - rows0] = s


@njit(cache=True)
def sensitivity_loop(t, th, dth, ddth, dTH, dDTH, dDDTH, dD, dsc, dbeta, static, dt, lk, ne, off,
                     rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd, K0, rho, tol, maxit, qf0, Q, V, A,
                     TAU, TIP, dQ, dV, dA, dTAU, dTIP, stats):
    """The prescribed-motion simulation and its forward sensitivities to P parameters.

    t (N,), th/dth/ddth (N, m): the joint motion at the output samples, quintic Hermite
    in between (as :func:`flexarm.dynamics.integrate.prescribed_loop`). dTH, dDTH, dDDTH
    (N, m, P): their derivatives; dD (N-1, P): the derivatives of the intervals' lengths;
    dsc (2, P): of (m_tip, I_tip); dbeta (P,): of the stiffness damping coefficient bd.
    static: 1 if the initial flexible state is the static equilibrium qf0 (n_f,) at the
    start pose (its sensitivity follows), 0 if it is qf0 = 0 held fixed. Outputs Q, V, A
    (N, n), TAU (N, m), TIP (N, 2) and their sensitivities dQ, dV, dA (N, n, P),
    dTAU (N, m, P), dTIP (N, 2, P); stats (4,): status, time reached, steps, iterations.

    Each step is solved by Newton with the exact Jacobian of the previous step's
    converged state (rescaled to this step's size), to the integrator's tolerance
    test ``|dq|_inf <= tol max(|q_f|_inf, 1e-6)``.
    """
    N = t.shape[0]
    m = lk.shape[0]
    nf = qf0.shape[0]
    n = m + nf
    P = dsc.shape[1]
    am, af, gam, bet = alpha_parameters(rho)
    c1 = (1.0 - af) / (1.0 - am)
    W = _work(n)
    Phi = np.zeros(n)
    Jq = np.zeros((n, n))
    Jv = np.zeros((n, n))
    Ja = np.zeros((n, n))
    Kel = np.zeros((n, n))
    Jsc = np.zeros((n, 2))
    Jb = np.zeros(n)
    tip = np.zeros(2)
    Jtip = np.zeros((2, n))
    S = np.zeros((nf, nf))
    piv = np.zeros(nf, dtype=np.int64)
    r = np.zeros(nf)
    q = np.zeros(n)
    v = np.zeros(n)
    acc = np.zeros(n)
    dscp = np.zeros(2)
    # sensitivities of the state, (n, P)
    sq = np.zeros((n, P))
    sv = np.zeros((n, P))
    sa = np.zeros((n, P))
    sal = np.zeros((nf, P))            # of the generalized-alpha variable a_n
    col = np.zeros(n)
    colv = np.zeros(n)
    cola = np.zeros(n)
    tmp = np.zeros(nf)
    thq = np.empty(m)
    thv = np.empty(m)
    tha = np.empty(m)
    dthq = np.empty(m)
    dthv = np.empty(m)
    dtha = np.empty(m)
    e0 = np.zeros(m)
    for j in range(m):
        q[j] = th[0, j]
        v[j] = dth[0, j]
        acc[j] = ddth[0, j]
        for p in range(P):
            sq[j, p] = dTH[0, j, p]
            sv[j, p] = dDTH[0, j, p]
            sa[j, p] = dDDTH[0, j, p]
    for a in range(nf):
        q[m + a] = qf0[a]
    # the static state's sensitivity: Phi_f(q, 0, 0) = 0
    zero = np.zeros(n)
    if static:
        _partials(q, zero, zero, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd, K0, W,
                  Phi, Jq, Jv, Ja, Jsc, Jb, tip, Jtip, Kel)
        for a in range(nf):
            for b in range(nf):
                S[a, b] = Jq[m + a, m + b]
        if lu_factor(S, piv) != 0:
            stats[0] = 3
            return
        for p in range(P):
            for a in range(nf):
                s = Jsc[m + a, 0] * dsc[0, p] + Jsc[m + a, 1] * dsc[1, p]
                for b in range(m):
                    s += Jq[m + a, b] * sq[b, p]
                r[a] = -s
            lu_solve(S, piv, r)
            for a in range(nf):
                sq[m + a, p] = r[a]
    # initial accelerations: Phi_f(q, v, [ddth; a_f]) + beta'_0 K_ff a_f = 0 (regularized)
    d0 = t[1] - t[0]
    ns0 = max(1, int(math.ceil(d0 / dt - 1e-9)))
    h0 = d0 / ns0
    bp0 = h0 * h0 * bet * c1
    _partials(q, v, acc, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd, K0, W,
              Phi, Jq, Jv, Ja, Jsc, Jb, tip, Jtip, Kel)
    for a in range(nf):
        for b in range(nf):
            S[a, b] = Ja[m + a, m + b] + bp0 * Kel[m + a, m + b]
        r[a] = -Phi[m + a]
    if lu_factor(S, piv) != 0:
        stats[0] = 3
        return
    lu_solve(S, piv, r)
    for a in range(nf):
        acc[m + a] = r[a]
    Kp = np.zeros((n, n))
    Km = np.zeros((n, n))
    fw = np.zeros(n)
    qq = np.zeros(n)
    _partials(q, v, acc, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd, K0, W,
              Phi, Jq, Jv, Ja, Jsc, Jb, tip, Jtip, Kel)
    for p in range(P):
        dscp[0] = dsc[0, p]
        dscp[1] = dsc[1, p]
        for a in range(n):
            col[a] = sq[a, p]
            colv[a] = sv[a, p]
            cola[a] = sa[a, p] if a < m else 0.0
        _combine(Jq, Jv, Ja, Jsc, Jb, col, colv, cola, dscp, dbeta[p], m, n, tmp)
        # d(beta'_0) K a_f and beta'_0 (dK[dq]) a_f (central differences of the tangent)
        dbp0 = 2.0 * bp0 * dD[0, p] / d0
        for b in range(n):
            qq[b] = q[b] + DQ * col[b]
        chain_elastic_fast(qq, lk, ne, off, EA, EI, kGA, flags, fw, Kp, 1, W[11], W[12])
        for b in range(n):
            qq[b] = q[b] - DQ * col[b]
        chain_elastic_fast(qq, lk, ne, off, EA, EI, kGA, flags, fw, Km, 1, W[11], W[12])
        for a in range(nf):
            s = tmp[a]
            for b in range(nf):
                s += (dbp0 * Kel[m + a, m + b]
                      + bp0 * (Kp[m + a, m + b] - Km[m + a, m + b]) / (2.0 * DQ)) * acc[m + b]
            r[a] = -s
        lu_solve(S, piv, r)
        for a in range(nf):
            sa[m + a, p] = r[a]
            sal[a, p] = r[a]
    _store(0, q, v, acc, Phi, tip, Jq, Jv, Ja, Jsc, Jb, Jtip, sq, sv, sa, dsc, dbeta, m, Q, V, A, TAU,
           TIP, dQ, dV, dA, dTAU, dTIP)
    # old state
    qo = q[m:].copy()
    vo = v[m:].copy()
    ao = acc[m:].copy()
    alo = acc[m:].copy()
    aoo = acc[m:].copy()
    an = np.zeros(nf)
    Jq_o = Jq.copy()
    Jv_o = Jv.copy()
    Ja_o = Ja.copy()
    steps = 0
    nit = 0
    for k in range(N - 1):
        d = t[k + 1] - t[k]
        ns = max(1, int(math.ceil(d / dt - 1e-9)))
        hs = d / ns
        bp = hs * hs * bet * c1
        gp = hs * gam * c1
        for js in range(ns):
            tau_ = (js + 1.0) / ns
            if js == ns - 1:
                for j in range(m):
                    thq[j] = th[k + 1, j]
                    thv[j] = dth[k + 1, j]
                    tha[j] = ddth[k + 1, j]
            else:
                hermite5(tau_, d, th[k], dth[k], ddth[k], th[k + 1], dth[k + 1], ddth[k + 1],
                         thq, thv, tha)
            for j in range(m):
                q[j] = thq[j]
                v[j] = thv[j]
                acc[j] = tha[j]
            for a in range(nf):
                acc[m + a] = 2.0 * ao[a] - aoo[a] if steps > 0 else ao[a]
            # Newton with the previous converged state's exact Jacobian
            for a in range(nf):
                for b in range(nf):
                    S[a, b] = Ja_o[m + a, m + b] + gp * Jv_o[m + a, m + b] + bp * Jq_o[m + a, m + b]
            if lu_factor(S, piv) != 0:
                stats[0] = 3
                stats[1] = t[k]
                return
            conv = False
            for it in range(maxit + 1):
                scale = 0.0
                for a in range(nf):
                    an[a] = ((1.0 - af) * acc[m + a] + af * ao[a] - am * alo[a]) / (1.0 - am)
                    q[m + a] = qo[a] + hs * vo[a] + hs * hs * ((0.5 - bet) * alo[a] + bet * an[a])
                    v[m + a] = vo[a] + hs * ((1.0 - gam) * alo[a] + gam * an[a])
                    scale = max(scale, abs(q[m + a]))
                if conv or it == maxit:
                    break
                _residual(q, v, acc, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd, K0,
                          W, r)
                lu_solve(S, piv, r)
                err = 0.0
                for a in range(nf):
                    acc[m + a] -= r[a]
                    err = max(err, abs(r[a]))
                    if not math.isfinite(r[a]):
                        err = math.inf
                err *= bp
                nit += 1
                if not math.isfinite(err):
                    stats[0] = 2
                    stats[1] = t[k]
                    return
                if it > 0 and err <= tol * max(scale, 1e-6):
                    conv = True
            if not conv:
                stats[0] = 1
                stats[1] = t[k]
                return
            # joint motion's sensitivities at this step
            for p in range(P):
                _joint_tangent(p, k, js, ns, tau_, d, th, dth, ddth, dTH, dDTH, dDDTH, dD,
                               thq, thv, tha, dthq, dthv, dtha, e0)
                for j in range(m):
                    sq[j, p] = dthq[j]
                    sv[j, p] = dthv[j]
                    sa[j, p] = dtha[j]
            # exact partials at the converged state, tangent step
            _partials(q, v, acc, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd,
                      K0, W, Phi, Jq, Jv, Ja, Jsc, Jb, tip, Jtip, Kel)
            for a in range(nf):
                for b in range(nf):
                    S[a, b] = Ja[m + a, m + b] + gp * Jv[m + a, m + b] + bp * Jq[m + a, m + b]
            if lu_factor(S, piv) != 0:
                stats[0] = 3
                stats[1] = t[k]
                return
            for p in range(P):
                dh = dD[k, p] / ns
                for a in range(nf):
                    dan = (af * sa[m + a, p] - am * sal[a, p]) / (1.0 - am)
                    colq = (sq[m + a, p] + dh * vo[a] + hs * sv[m + a, p]
                            + 2.0 * hs * dh * ((0.5 - bet) * alo[a] + bet * an[a])
                            + hs * hs * ((0.5 - bet) * sal[a, p] + bet * dan))
                    colvv = (sv[m + a, p] + dh * ((1.0 - gam) * alo[a] + gam * an[a])
                             + hs * ((1.0 - gam) * sal[a, p] + gam * dan))
                    col[m + a] = colq
                    colv[m + a] = colvv
                    cola[m + a] = 0.0
                    tmp[a] = dan
                # the dh terms of beta' and gamma' act on a_f through the relations above
                for j in range(m):
                    col[j] = sq[j, p]
                    colv[j] = sv[j, p]
                    cola[j] = sa[j, p]
                dscp[0] = dsc[0, p]
                dscp[1] = dsc[1, p]
                _combine(Jq, Jv, Ja, Jsc, Jb, col, colv, cola, dscp, dbeta[p], m, n, r)
                for a in range(nf):
                    r[a] = -r[a]
                lu_solve(S, piv, r)
                for a in range(nf):
                    sa[m + a, p] = r[a]
                    sal[a, p] = tmp[a] + c1 * r[a]
                    sq[m + a, p] = col[m + a] + bp * r[a]
                    sv[m + a, p] = colv[m + a] + gp * r[a]
            for a in range(nf):
                qo[a] = q[m + a]
                vo[a] = v[m + a]
                aoo[a] = ao[a]
                ao[a] = acc[m + a]
                alo[a] = an[a]
            Jq_o[:, :] = Jq
            Jv_o[:, :] = Jv
            Ja_o[:, :] = Ja
            steps += 1
        _store(k + 1, q, v, acc, Phi, tip, Jq, Jv, Ja, Jsc, Jb, Jtip, sq, sv, sa, dsc, dbeta, m, Q, V,
               A, TAU, TIP, dQ, dV, dA, dTAU, dTIP)
    stats[0] = 0
    stats[1] = t[N - 1]
    stats[2] = steps
    stats[3] = nit


@njit(cache=True)
def _residual(q, v, acc, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd, K0, W, r):
    """r (n_f,) = Phi_f(q, v, acc)."""
    F, FY, Jrx, Jrz, isphi, cols, out, res, y, qq, fel, fe, Ke, M, hM, oM, sc2, fw2 = W
    m = lk.shape[0]
    n = q.shape[0]
    _inertial(q, v, acc, lk, ne, off, rhoA, rhoI, sc, flags, ad, y, F, FY, Jrx, Jrz, isphi, cols,
              out, res)
    chain_elastic_fast(q, lk, ne, off, EA, EI, kGA, flags, fel, M, 0, fe, Ke)
    for a in range(m, n):
        s = res[a] + fel[a]
        if bd != 0.0:
            for b in range(m, n):
                s += bd * K0[a - m, b - m] * v[b]
        r[a - m] = s


@njit(cache=True)
def _joint_tangent(p, k, js, ns, tau_, d, th, dth, ddth, dTH, dDTH, dDDTH, dD, thq, thv, tha,
                   dq, dv, da, e0):
    """Derivative of the joint motion at substep js of interval k in parameter p."""
    m = th.shape[1]
    if js == ns - 1:
        for j in range(m):
            dq[j] = dTH[k + 1, j, p]
            dv[j] = dDTH[k + 1, j, p]
            da[j] = dDDTH[k + 1, j, p]
        return
    hermite5(tau_, d, dTH[k, :, p], dDTH[k, :, p], dDDTH[k, :, p], dTH[k + 1, :, p],
             dDTH[k + 1, :, p], dDDTH[k + 1, :, p], dq, dv, da)
    dd = dD[k, p]
    if dd != 0.0:
        # d/dd of the interpolant: hermite5 of (0, v/d, 2a/d) gives (dq, dv + v/d, da + 2a/d)
        gq = np.empty(m)
        gv = np.empty(m)
        ga = np.empty(m)
        hermite5(tau_, d, e0, dth[k] / d, 2.0 * ddth[k] / d, e0, dth[k + 1] / d,
                 2.0 * ddth[k + 1] / d, gq, gv, ga)
        for j in range(m):
            dq[j] += dd * gq[j]
            dv[j] += dd * (gv[j] - thv[j] / d)
            da[j] += dd * (ga[j] - 2.0 * tha[j] / d)


@njit(cache=True)
def _store(k, q, v, acc, Phi, tip, Jq, Jv, Ja, Jsc, Jb, Jtip, sq, sv, sa, dsc, dbeta, m, Q, V, A, TAU,
           TIP, dQ, dV, dA, dTAU, dTIP):
    n = q.shape[0]
    P = sq.shape[1]
    for a in range(n):
        Q[k, a] = q[a]
        V[k, a] = v[a]
        A[k, a] = acc[a]
    TIP[k, 0] = tip[0]
    TIP[k, 1] = tip[1]
    for j in range(m):
        TAU[k, j] = Phi[j]
    # TAU = the joint rows of Phi (no elastic or damping terms there)
    for p in range(P):
        for a in range(n):
            dQ[k, a, p] = sq[a, p]
            dV[k, a, p] = sv[a, p]
            dA[k, a, p] = sa[a, p]
        for j in range(m):
            s = Jsc[j, 0] * dsc[0, p] + Jsc[j, 1] * dsc[1, p]
            for b in range(n):
                s += Jq[j, b] * sq[b, p] + Jv[j, b] * sv[b, p] + Ja[j, b] * sa[b, p]
            dTAU[k, j, p] = s
        for i in range(2):
            s = 0.0
            for b in range(n):
                s += Jtip[i, b] * sq[b, p]
            dTIP[k, i, p] = s


@dataclass(frozen=True)
class SensitivityResult:
    """A prescribed-motion simulation with its forward sensitivities.

    Attributes
    ----------
    t : array, shape (N,)
        Output times, s.
    q, dq, ddq : arrays, shape (N, n)
        Generalized coordinates (joints first), rates and accelerations.
    tau : array, shape (N, m)
        Joint torques, N m.
    tip : array, shape (N, 2)
        Deformed tip position (x, z), m.
    d_q, d_dq, d_ddq : arrays, shape (N, n, P)
        Their derivatives in the P parameters.
    d_tau : array, shape (N, m, P)
    d_tip : array, shape (N, 2, P)
    info : dict
        ``steps``, ``newton_iterations``.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    tip: np.ndarray
    d_q: np.ndarray
    d_dq: np.ndarray
    d_ddq: np.ndarray
    d_tau: np.ndarray
    d_tip: np.ndarray
    info: dict


def prescribed_sensitivities(model, arm, traj, d_q, d_dq, d_ddq, d_interval, d_mass=None,
                             d_beta=None) -> SensitivityResult:
    """Simulate a prescribed joint motion and its forward sensitivities (module docstring).

    Parameters
    ----------
    model : FlexibleModel
        The small or large model (its options: time step, tolerance, damping, initial).
    arm : Arm
        With the payload.
    traj : Trajectory
        Joint motion at the output samples (N,), (N, m).
    d_q, d_dq, d_ddq : arrays, shape (N, m, P)
        Derivatives of ``traj.q, traj.dq, traj.ddq`` in the P parameters (rad, rad/s, rad/s^2
        per unit).
    d_interval : array, shape (N - 1, P)
        Derivatives of the output intervals ``t[k+1] - t[k]`` (s per unit; the substep
        counts are held fixed).
    d_mass : array, shape (P,), optional
        Derivatives of the tip mass (kg per unit; with it the tip inertia moves by
        ``d_mass * d_inertia``, see ``d_inertia`` in ``arm``'s caller); default 0.
    d_beta : array, shape (P,), optional
        Derivatives of the stiffness damping coefficient (s per unit); default 0.

    Returns
    -------
    SensitivityResult
    """
    from flexarm.dynamics.flexible import MAX_NEWTON, RHO_INF
    from flexarm.errors import SimulationError

    ch = model.chain(arm)
    t = np.ascontiguousarray(traj.t, dtype=float)
    th = np.ascontiguousarray(traj.q, dtype=float)
    dth = np.ascontiguousarray(traj.dq, dtype=float)
    ddth = np.ascontiguousarray(traj.ddq, dtype=float)
    o = model.options
    check_steps(t, o.time_step)
    N, m = th.shape
    dTH, dDTH, dDDTH = (np.ascontiguousarray(a, dtype=float) for a in (d_q, d_dq, d_ddq))
    P = dTH.shape[2]
    dD = np.ascontiguousarray(d_interval, dtype=float).reshape(N - 1, P)
    dsc = np.zeros((2, P))
    if d_mass is not None:
        dsc = np.ascontiguousarray(np.asarray(d_mass, dtype=float).reshape(2, P))
    dbeta = np.zeros(P) if d_beta is None else np.ascontiguousarray(d_beta, dtype=float)
    beta = model.stiffness_damping(arm, th[0])
    K0 = model._damping_matrix(ch) if (beta > 0 or np.any(dbeta != 0)) else np.zeros((ch.nf, ch.nf))
    static = o.initial == "static"
    qf0 = model.static_state(arm, th[0], ch)[0] if static else np.zeros(ch.nf)
    n = ch.n
    out = (np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, m)),
           np.zeros((N, 2)), np.zeros((N, n, P)), np.zeros((N, n, P)), np.zeros((N, n, P)),
           np.zeros((N, m, P)), np.zeros((N, 2, P)))
    stats = np.zeros(4)
    sensitivity_loop(t, th, dth, ddth, dTH, dDTH, dDDTH, dD, dsc, dbeta, int(static),
                     o.time_step, *ch.args(), o.damping_mass, beta, K0, RHO_INF, o.newton_tol,
                     MAX_NEWTON, qf0, *out, stats)
    if stats[0] != 0:
        raise SimulationError(f"{model.name} model sensitivities: "
                              f"{_STATUS.get(int(stats[0]), 'failure')}", float(stats[1]))
    Q, V, A, TAU, TIP, dQ, dV, dA, dTAU, dTIP = out
    return SensitivityResult(t=t, q=Q, dq=V, ddq=A, tau=TAU, tip=TIP, d_q=dQ, d_dq=dV, d_ddq=dA,
                             d_tau=dTAU, d_tip=dTIP,
                             info={"steps": int(stats[2]), "newton_iterations": int(stats[3])})
