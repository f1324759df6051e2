"""Implicit time integration of the flexible chain (generalized-alpha, numba).

The scheme is the generalized-alpha method of Chung & Hulbert (1993) in the
form of Arnold & Bruls (2007) for nonlinear multibody systems: the equations
of motion are satisfied exactly at every step,

.. math:: M(q_{n+1}) \\ddot q_{n+1} + h(q_{n+1}, \\dot q_{n+1}) + f(q_{n+1})
          + D \\dot q_{n+1} = \\tau_{n+1},

with the acceleration-like variable a,

.. math:: (1-\\alpha_m) a_{n+1} + \\alpha_m a_n = (1-\\alpha_f)\\ddot q_{n+1}
          + \\alpha_f \\ddot q_n, \\quad
          q_{n+1} = q_n + h \\dot q_n + h^2 (1/2 - \\beta) a_n + h^2 \\beta a_{n+1},
          \\quad \\dot q_{n+1} = \\dot q_n + h (1-\\gamma) a_n + h \\gamma a_{n+1},

alpha_m = (2 rho - 1)/(rho + 1), alpha_f = rho/(rho + 1), gamma = 1/2 + alpha_f -
alpha_m, beta = (gamma + 1/2)^2 / 4 (second order, unconditionally stable,
spectral radius rho at infinite frequency; rho = 1 is the trapezoidal rule).

Each step is solved by a modified Newton iteration on the accelerations with
the iteration matrix ``S = M + gamma' D + beta' K_T`` (factored once per step;
the derivatives of the inertia and velocity terms are left out of S, which
only slows convergence by a factor ~1e-3 per iteration at h = 1 ms).
Convergence: ``|dq|_inf <= tol * max(|q_f|_inf, 1e-6)``.

Status codes returned in ``stats[0]``: 0 ok, 1 Newton did not converge,
2 non-finite or diverged state, 3 singular iteration matrix, 4 aborted.

Interrupts and size limit
-------------------------
The compiled loops release the GIL (``nogil``) and look at an ``abort`` flag
(int64 array of length 1) once per time step.  :func:`run_loop` runs a long
loop in a helper thread while the main thread waits in short slices, so Ctrl-C
is seen within ~0.1 s: it sets the flag, the loop returns at the next step and
KeyboardInterrupt is re-raised.  The hand-over to the helper thread and back
costs wall time per simulation: 0.1-0.6 ms in ``bench/bench_interrupt.py`` (a
3-sample rest run 1.9x), and ~1.7 ms on average when both cores are busy (a
flexible DLCC plan of ~3000 simulations spent 2-8 s more wall than CPU time in
``bench/bench_plan_flexible.py``). So a short loop (at most :data:`DIRECT_WORK`
steps x n^2, ~0.1 s: the planning models' motion and rest simulations) is
called directly, and Ctrl-C is seen when it returns.

A run whose step count (:func:`count_steps`) would exceed :data:`MAX_STEPS`
is refused up front by :func:`check_steps`; the limit is a module constant
that may be raised (``flexarm.dynamics.integrate.MAX_STEPS = 10**9``).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from flexarm.dynamics._kernels import (
    chain_elastic,
    chain_elastic_t,
    chain_inertia,
    hermite5,
    lu_factor,
    lu_solve,
)
from flexarm.errors import ConfigError

__all__ = ["DIRECT_WORK", "MAX_STEPS", "alpha_parameters", "check_steps", "count_steps",
           "open_loop_loop", "prescribed_loop", "run_loop", "static_equilibrium"]

MAX_STEPS = 50_000_000
"""Largest number of integration steps one simulation may take (about 10-30 min of
computing on the paper's arm); :func:`check_steps` refuses longer runs up front."""

ABORTED = 4
"""``stats[0]`` of a loop stopped through its ``abort`` flag."""

_WAIT_S = 0.05


def count_steps(t: np.ndarray, dt: float) -> int:
    """Integration steps the loops take over the output times.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Increasing output times, s.
    dt : float
        Largest step, s (each interval is split into ``ceil(d / dt)`` equal steps).
    """
    d = np.diff(np.asarray(t, dtype=float))
    return int(np.sum(np.maximum(1.0, np.ceil(d / dt - 1e-9))))


def check_steps(t: np.ndarray, dt: float) -> int:
    """Step count of a simulation, or ConfigError if it exceeds :data:`MAX_STEPS`."""
    n = count_steps(t, dt)
    if n > MAX_STEPS:
        span = float(t[-1] - t[0])
        raise ConfigError("simulation", f"{span:g} s at time_step {dt:g} s",
                          f"would need {n:,} integration steps, more than the limit "
                          f"{MAX_STEPS:,} (flexarm.dynamics.integrate.MAX_STEPS); shorten the "
                          "duration or raise model.time_step or the limit")
    return n


#: Largest ``steps x n^2`` (n: coordinates of the chain) of a loop that
#: :func:`run_loop` calls directly instead of in a helper thread. The paper's full model
#: (n = 18, ~2640 steps: 0.86e6, ~50 ms) is below it; a loop at the limit takes ~0.1 s
#: at the measured ~20 us per step of n = 18 (the cost per step grows at least as n^2).
DIRECT_WORK = 2_000_000


def run_loop(loop: Callable[..., None], *args: Any, work: float | None = None) -> None:
    """Call a compiled loop with an ``abort`` flag appended, interruptible by Ctrl-C.

    In the main thread a long loop runs in a helper thread (it releases the GIL)
    while this thread waits in slices of 50 ms; a KeyboardInterrupt sets the
    flag, waits for the loop to return (within one time step) and is
    re-raised. In other threads, and for a short loop (``work`` = steps x n^2 at
    most :data:`DIRECT_WORK`) that is already compiled, the loop is called
    directly: a Ctrl-C then raises when it returns, within ~0.1 s. A numba loop's
    first call in a process (its compilation or cache load, seconds in a fresh
    clone) always goes through the helper thread: a Ctrl-C inside llvmlite's
    cache callback would be printed as an ignored exception with a traceback and
    lost.
    """
    abort = np.zeros(1, dtype=np.int64)
    compiled = bool(getattr(loop, "signatures", True))   # numba: [] before the first call
    if threading.current_thread() is not threading.main_thread() or (
            work is not None and work <= DIRECT_WORK and compiled):
        loop(*args, abort)
        return
    failure: list[BaseException] = []

    def target() -> None:
        try:
            loop(*args, abort)
        except BaseException as exc:  # pragma: no cover - re-raised below
            failure.append(exc)

    worker = threading.Thread(target=target, name="flexarm-integrator", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(_WAIT_S)
    except BaseException:
        abort[0] = 1
        worker.join()
        raise
    if failure:  # pragma: no cover - the loops do not raise
        raise failure[0]


@njit(cache=True)
def alpha_parameters(rho):
    """(alpha_m, alpha_f, gamma, beta) of the generalized-alpha method."""
    am = (2.0 * rho - 1.0) / (rho + 1.0)
    af = rho / (rho + 1.0)
    gam = 0.5 + af - am
    bet = 0.25 * (gam + 0.5) ** 2
    return am, af, gam, bet


@njit(cache=True)
def static_equilibrium(q, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, tol, maxit):
    """Solve f(q_f) + Q_f(q) = 0 for the flexible coordinates, joints fixed.

    q (n,) is updated in place (its flexible part is the initial guess).
    Returns the number of iterations, or -1 if Newton failed.
    """
    n = q.shape[0]
    m = lk.shape[0]
    nf = n - m
    v = np.zeros(n)
    M = np.zeros((n, n))
    h = np.zeros(n)
    f = np.zeros(n)
    K = np.zeros((n, n))
    out = np.zeros(4)
    S = np.empty((nf, nf))
    piv = np.empty(nf, dtype=np.int64)
    r = np.empty(nf)
    for it in range(maxit):
        chain_inertia(q, v, lk, ne, off, rhoA, rhoI, sc, flags, M, h, out)
        chain_elastic(q, lk, ne, off, EA, EI, kGA, flags, f, K)
        for a in range(nf):
            r[a] = h[m + a] + f[m + a]
            for b in range(nf):
                S[a, b] = K[m + a, m + b]
        if lu_factor(S, piv) != 0:
            return -1
        lu_solve(S, piv, r)
        err = 0.0
        scale = 0.0
        for a in range(nf):
            q[m + a] -= r[a]
            err = max(err, abs(r[a]))
            scale = max(scale, abs(q[m + a]))
        if not math.isfinite(err):
            return -1
        if err <= tol * max(scale, 1e-6):
            return it + 1
    return -1


@njit(cache=True)
def _record(k, q, v, acc, m, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, M, h, f, K, out,
            Q, V, A, TAU, TIP, EN, edis):
    """Store the state at output sample k and its joint torques/energies."""
    chain_inertia(q, v, lk, ne, off, rhoA, rhoI, sc, flags, M, h, out)
    U = chain_elastic_t(q, lk, ne, off, EA, EI, kGA, flags, f, K, 0)  # f, U only
    _store(k, q, v, acc, m, M, h, f, out, U, Q, V, A, TAU, TIP, EN, edis)


@njit(cache=True)
def _store(k, q, v, acc, m, M, h, f, out, U, Q, V, A, TAU, TIP, EN, edis):
    """:func:`_record` with the mass matrix, forces, tip and energies already evaluated."""
    n = q.shape[0]
    ke = 0.0
    for a in range(n):
        Q[k, a] = q[a]
        V[k, a] = v[a]
        A[k, a] = acc[a]
        row = 0.0
        for b in range(n):
            ke += 0.5 * v[a] * M[a, b] * v[b]
            row += M[a, b] * acc[b]
        if a < m:
            TAU[k, a] = row + h[a] + f[a]
    TIP[k, 0] = out[0]
    TIP[k, 1] = out[1]
    EN[k, 0] = ke
    EN[k, 1] = U
    EN[k, 2] = out[2]
    EN[k, 3] = edis


@njit(cache=True)
def _newton_update(acc, r, off, count):
    """acc[off:off+count] -= r[:count]; returns max |r| (inf if any entry is not finite)."""
    err = 0.0
    for a in range(count):
        acc[off + a] -= r[a]
        err = max(err, abs(r[a]))
        if not math.isfinite(r[a]):
            err = math.inf
    return err


@njit(cache=True)
def _dissipation(vf, M, K0, m, ad, bd):
    """Rayleigh dissipation power vf^T (alpha M_ff + beta K0) vf."""
    nf = vf.shape[0]
    p = 0.0
    if ad == 0.0 and bd == 0.0:
        return 0.0
    for a in range(nf):
        for b in range(nf):
            p += vf[a] * (ad * M[m + a, m + b] + bd * K0[a, b]) * vf[b]
    return p


@njit(cache=True, nogil=True)
def prescribed_loop(t, th, dth, ddth, qf0, vf0, af0, dt, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc,
                    flags, ad, bd, K0, rho, tol, maxit, Q, V, A, TAU, TIP, EN, stats, abort):
    """Prescribed joint motion: integrate the flexible rows of eq. (5.2).

    t (N,), th/dth/ddth (N, m): the joint motion at the output samples; between
    samples it is the quintic Hermite interpolant. qf0, vf0, af0 (n_f,): initial
    flexible state and accelerations (see ``flexible._initial_accelerations``).
    Outputs Q, V, A (N, n), TAU (N, m), TIP (N, 2), EN (N, 4)
    [kinetic, strain, gravity, dissipated]; stats (5,) [status, time reached,
    steps, Newton iterations, max Newton iterations per step]. abort (1,) int64:
    the loop returns with status 4 at the next step once ``abort[0] != 0``.
    """
    N = t.shape[0]
    m = lk.shape[0]
    nf = qf0.shape[0]
    n = m + nf
    am, af, gam, bet = alpha_parameters(rho)
    M = np.zeros((n, n))
    h = np.zeros(n)
    f = np.zeros(n)
    K = np.zeros((n, n))
    out = np.zeros(4)
    S = np.empty((nf, nf))
    piv = np.empty(nf, dtype=np.int64)
    r = np.empty(nf)
    q = np.zeros(n)
    v = np.zeros(n)
    acc = np.zeros(n)
    thq = np.empty(m)
    thv = np.empty(m)
    tha = np.empty(m)
    for j in range(m):
        q[j] = th[0, j]
        v[j] = dth[0, j]
        acc[j] = ddth[0, j]
    for a in range(nf):
        q[m + a] = qf0[a]
        v[m + a] = vf0[a]
    for a in range(nf):
        acc[m + a] = af0[a]
    chain_inertia(q, v, lk, ne, off, rhoA, rhoI, sc, flags, M, h, out)
    qo = q[m:].copy()
    vo = v[m:].copy()
    ao = acc[m:].copy()        # qddot_n
    aoo = acc[m:].copy()       # qddot_{n-1}
    alo = acc[m:].copy()       # a_n (generalized-alpha variable)
    an = np.empty(nf)
    U = 0.0
    edis = 0.0
    pdis_old = _dissipation(vo, M, K0, m, ad, bd)
    _record(0, q, v, acc, m, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, M, h, f, K, out,
            Q, V, A, TAU, TIP, EN, edis)
    steps = 0
    nit_tot = 0
    nit_max = 0
    for k in range(N - 1):
        d = t[k + 1] - t[k]
        ns = max(1, int(math.ceil(d / dt - 1e-9)))
        hs = d / ns
        c1 = (1.0 - af) / (1.0 - am)
        bp = hs * hs * bet * c1
        gp = hs * gam * c1
        for js in range(ns):
            tt = t[k] + (js + 1) * hs
            if abort[0] != 0:
                stats[0] = 4
                stats[1] = tt - hs
                stats[2] = steps
                return
            if js == ns - 1:
                for j in range(m):
                    thq[j] = th[k + 1, j]
                    thv[j] = dth[k + 1, j]
                    tha[j] = ddth[k + 1, j]
            else:
                hermite5((js + 1.0) / ns, d, th[k], dth[k], ddth[k], th[k + 1], dth[k + 1],
                         ddth[k + 1], thq, thv, tha)
            for j in range(m):
                q[j] = thq[j]
                v[j] = thv[j]
                acc[j] = tha[j]
            for a in range(nf):          # predictor: linear extrapolation of qddot
                acc[m + a] = 2.0 * ao[a] - aoo[a] if steps > 0 else ao[a]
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
                chain_inertia(q, v, lk, ne, off, rhoA, rhoI, sc, flags, M, h, out)
                U = chain_elastic_t(q, lk, ne, off, EA, EI, kGA, flags, f, K,
                                    1 if it == 0 else 0)
                for a in range(nf):
                    rr = h[m + a] + f[m + a]
                    for b in range(n):
                        rr += M[m + a, b] * acc[b]
                    for b in range(nf):
                        rr += (ad * M[m + a, m + b] + bd * K0[a, b]) * v[m + b]
                    r[a] = rr
                if it == 0:
                    for a in range(nf):
                        for b in range(nf):
                            S[a, b] = (M[m + a, m + b] * (1.0 + gp * ad)
                                       + gp * bd * K0[a, b] + bp * K[m + a, m + b])
                    if lu_factor(S, piv) != 0:
                        stats[0] = 3
                        stats[1] = tt - hs
                        return
                lu_solve(S, piv, r)
                err = _newton_update(acc, r, m, nf) * bp
                nit_tot += 1
                if not math.isfinite(err):
                    stats[0] = 2
                    stats[1] = tt - hs
                    return
                if err <= tol * max(scale, 1e-6):
                    conv = True
                    nit_max = max(nit_max, it + 1)
            if not conv:
                stats[0] = 1
                stats[1] = tt - hs
                stats[2] = steps
                stats[3] = nit_tot
                return
            if scale > 10.0 * (lk.sum() + 1.0):
                stats[0] = 2
                stats[1] = tt
                return
            for a in range(nf):
                qo[a] = q[m + a]
                vo[a] = v[m + a]
                aoo[a] = ao[a]
                ao[a] = acc[m + a]
                alo[a] = an[a]
            pdis = _dissipation(vo, M, K0, m, ad, bd)
            edis += 0.5 * hs * (pdis + pdis_old)
            pdis_old = pdis
            steps += 1
        # M, h, f, the tip and U of the last Newton iterate, whose flexible coordinates
        # differ from the converged ones by at most the Newton tolerance (the final
        # correction): recomputing them here would cost a third of the step
        _store(k + 1, q, v, acc, m, M, h, f, out, U, Q, V, A, TAU, TIP, EN, edis)
    stats[0] = 0
    stats[1] = t[N - 1]
    stats[2] = steps
    stats[3] = nit_tot
    stats[4] = nit_max


@njit(cache=True, nogil=True)
def open_loop_loop(t, tau, q0, v0, a0, dt, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd,
                   K0, rho, tol, maxit, Q, V, A, TAU, TIP, EN, stats, abort):
    """Joint torques tau (N, m) given (linear between samples): integrate all of eq. (5.2).

    q0, v0, a0 (n,): initial state and accelerations. Outputs as :func:`prescribed_loop` (TAU is
    filled with the residual joint torque M qdd + h, equal to tau on exit).
    """
    N = t.shape[0]
    m = lk.shape[0]
    n = q0.shape[0]
    nf = n - m
    am, af, gam, bet = alpha_parameters(rho)
    M = np.zeros((n, n))
    h = np.zeros(n)
    f = np.zeros(n)
    K = np.zeros((n, n))
    out = np.zeros(4)
    S = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    r = np.empty(n)
    q = q0.copy()
    v = v0.copy()
    acc = np.zeros(n)
    tq = np.empty(m)
    acc = a0.copy()
    chain_inertia(q, v, lk, ne, off, rhoA, rhoI, sc, flags, M, h, out)
    qo = q.copy()
    vo = v.copy()
    ao = acc.copy()
    alo = acc.copy()
    an = np.empty(n)
    edis = 0.0
    pdis_old = _dissipation(vo[m:], M, K0, m, ad, bd)
    _record(0, q, v, acc, m, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, M, h, f, K, out,
            Q, V, A, TAU, TIP, EN, edis)
    steps = 0
    nit_tot = 0
    nit_max = 0
    for k in range(N - 1):
        d = t[k + 1] - t[k]
        ns = max(1, int(math.ceil(d / dt - 1e-9)))
        hs = d / ns
        c1 = (1.0 - af) / (1.0 - am)
        bp = hs * hs * bet * c1
        gp = hs * gam * c1
        for js in range(ns):
            tt = t[k] + (js + 1) * hs
            if abort[0] != 0:
                stats[0] = 4
                stats[1] = tt - hs
                stats[2] = steps
                return
            s = (js + 1.0) / ns
            for j in range(m):
                tq[j] = (1.0 - s) * tau[k, j] + s * tau[k + 1, j]
            for a in range(n):
                acc[a] = ao[a]
            conv = False
            for it in range(maxit + 1):
                scale = 0.0
                for a in range(n):
                    an[a] = ((1.0 - af) * acc[a] + af * ao[a] - am * alo[a]) / (1.0 - am)
                    q[a] = qo[a] + hs * vo[a] + hs * hs * ((0.5 - bet) * alo[a] + bet * an[a])
                    v[a] = vo[a] + hs * ((1.0 - gam) * alo[a] + gam * an[a])
                    if a >= m:
                        scale = max(scale, abs(q[a]))
                if conv or it == maxit:
                    break
                chain_inertia(q, v, lk, ne, off, rhoA, rhoI, sc, flags, M, h, out)
                chain_elastic_t(q, lk, ne, off, EA, EI, kGA, flags, f, K, 1 if it == 0 else 0)
                for a in range(n):
                    rr = h[a] + f[a] - (tq[a] if a < m else 0.0)
                    for b in range(n):
                        rr += M[a, b] * acc[b]
                    if a >= m:
                        for b in range(nf):
                            rr += (ad * M[a, m + b] + bd * K0[a - m, b]) * v[m + b]
                    r[a] = rr
                if it == 0:
                    for a in range(n):
                        for b in range(n):
                            S[a, b] = M[a, b]
                            if a >= m and b >= m:
                                S[a, b] += (gp * (ad * M[a, b] + bd * K0[a - m, b - m])
                                            + bp * K[a, b])
                    if lu_factor(S, piv) != 0:
                        stats[0] = 3
                        stats[1] = tt - hs
                        return
                lu_solve(S, piv, r)
                err = _newton_update(acc, r, 0, n) * bp
                nit_tot += 1
                if not math.isfinite(err):
                    stats[0] = 2
                    stats[1] = tt - hs
                    return
                if err <= tol * max(scale, 1e-6):
                    conv = True
                    nit_max = max(nit_max, it + 1)
            if not conv:
                stats[0] = 1
                stats[1] = tt - hs
                stats[2] = steps
                stats[3] = nit_tot
                return
            if scale > 10.0 * (lk.sum() + 1.0):
                stats[0] = 2
                stats[1] = tt
                return
            for a in range(n):
                qo[a] = q[a]
                vo[a] = v[a]
                ao[a] = acc[a]
                alo[a] = an[a]
            pdis = _dissipation(vo[m:], M, K0, m, ad, bd)
            edis += 0.5 * hs * (pdis + pdis_old)
            pdis_old = pdis
            steps += 1
        _record(k + 1, q, v, acc, m, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, M, h, f,
                K, out, Q, V, A, TAU, TIP, EN, edis)
    stats[0] = 0
    stats[1] = t[N - 1]
    stats[2] = steps
    stats[3] = nit_tot
    stats[4] = nit_max
