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
the iteration matrix ``S = M + gamma' D + beta' K_T`` (the derivatives of the
inertia and velocity terms are left out of S, which only slows convergence by a
factor ~1e-3 per iteration at h = 1 ms).
Convergence: ``|dq|_inf <= tol * max(|q_f|_inf, 1e-6)`` for the last correction dq.

Two prescribed-motion loops solve the same equations to that tolerance:

* :func:`prescribed_loop` (the models' default, "fast"): S is kept over steps and
  refactored when the contraction of the iteration, ``theta = |dq_k| /
  |dq_{k-1}|``, exceeds :data:`THETA_REFRESH` with a matrix from an earlier step,
  when the step size changed by more than :data:`STEP_RTOL`, and at the latest
  after :data:`MAX_AGE` steps; it is kept as an
  explicit inverse (:func:`flexarm.dynamics._kernels.lu_inverse_t`). The residual is
  matrix-free (:func:`flexarm.dynamics._kernels.chain_forces`,
  :func:`~flexarm.dynamics._kernels.chain_elastic_fast`): no mass matrix or
  tangent is assembled in a step that keeps S. The outputs at the samples are
  evaluated at the converged state.
* :func:`prescribed_loop_reference` (``integrator = "reference"``): S assembled and
  factored at the first iterate of every step, the residual from the assembled M
  and h, the sample outputs from the last iterate (the algorithm before issue 20).

On the bench (paper-table3, 2 s, 4 + 4 elements, 1 ms) the fast loop takes ~2.4
iterations and 0.1 factorizations per step against 2.6 and 1, at about a third
of the cost per iteration; its torques are as close to a solution at newton_tol
1e-13 as the reference's (``tests/dynamics/test_fast_integrator.py``,
docs/performance.md).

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
    chain_elastic_fast,
    chain_elastic_t,
    chain_forces,
    chain_inertia,
    hermite5,
    lu_factor,
    lu_inverse_t,
    lu_solve,
)
from flexarm.errors import ConfigError

__all__ = ["DIRECT_WORK", "MAX_AGE", "MAX_STEPS", "STEP_RTOL", "THETA_REFRESH", "alpha_parameters",
           "check_steps", "count_steps", "open_loop_loop", "prescribed_loop",
           "prescribed_loop_reference", "run_loop", "static_equilibrium"]

MAX_STEPS = 50_000_000
"""Largest number of integration steps one simulation may take (about 10-30 min of
computing on the paper's arm); :func:`check_steps` refuses longer runs up front."""

ABORTED = 4
"""``stats[0]`` of a loop stopped through its ``abort`` flag."""

THETA_REFRESH = 0.01
"""Contraction ``|dq_k| / |dq_{k-1}|`` of the Newton iteration above which
:func:`prescribed_loop` refactors an iteration matrix kept from an earlier step.
A fresh S contracts by ~1e-3 at h = 1 ms and the first correction of a step is
~1e3-3e4 x the tolerance (measured on the bench run), so at most 0.01 keeps a step
at 3 iterations. With :data:`MAX_AGE` it does not trigger on the bench run (0.003
to 1: the same 5469 iterations, 200 factorizations, measured with the linear
predictor); it refreshes a matrix that goes stale faster (the soft, damped run of
the tests: 332 factorizations in 2000 steps with the linear predictor)."""

MAX_AGE = 10
"""Steps after which :func:`prescribed_loop` refactors S whatever the contraction. The
contraction test sees the max-norm of the corrections, which the stiff coordinates
dominate; a matrix kept for long (the joint angles, so M, having moved) converges
slowly in the massive directions, whose remaining error then passes the tolerance
test and adds up over the steps. Measured against the reference at newton_tol 1e-13
on five runs (large/small, G = 1.6e10/1.6e6, damping, payload, adapted grid): without
a limit the torques differed by up to 7e-8 of the peak (small, G = 1.6e6, S kept for
~200 steps), with 50 / 20 / 10 steps by up to 6e-9 / 9e-10 / 3e-10, the last no more
than the reference's own (3.4e-10), for 4 % more work than no limit on the bench
(measured with the linear predictor)."""

STEP_RTOL = 1e-3
"""Relative change of the step size above which :func:`prescribed_loop` refactors S
(``beta' K`` scales with h^2, so S changes by ~2e-3 at most below it: the order of
the terms S leaves out anyway). Output intervals of equal length give step sizes
that differ in the last bits."""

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
def prescribed_loop_reference(t, th, dth, ddth, qf0, vf0, af0, dt, lk, ne, off, rhoA, rhoI, EA,
                              EI, kGA, sc, flags, ad, bd, K0, rho, tol, maxit, Q, V, A, TAU, TIP,
                              EN, stats, abort):
    """Prescribed joint motion, the reference algorithm (see the module docstring).

    Arguments and outputs as :func:`prescribed_loop` (``stats[5]``, the
    factorizations, is the step count here).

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
    stats[5] = steps


@njit(cache=True)
def _power(vf, FY, K0, m, ad, bd):
    """Rayleigh dissipation power ``vf^T (alpha M_ff + beta K0) vf`` with ``FY = M [0; vf]``."""
    nf = vf.shape[0]
    p = 0.0
    for a in range(nf):
        if ad != 0.0:
            p += ad * vf[a] * FY[m + a]
        if bd != 0.0:
            for b in range(nf):
                p += bd * vf[a] * K0[a, b] * vf[b]
    return p


@njit(cache=True)
def _store_forces(k, q, v, acc, m, F, out, U, Q, V, A, TAU, TIP, EN, edis):
    """Store output sample k from :func:`flexarm.dynamics._kernels.chain_forces` at the state."""
    n = q.shape[0]
    for a in range(n):
        Q[k, a] = q[a]
        V[k, a] = v[a]
        A[k, a] = acc[a]
    for a in range(m):
        TAU[k, a] = F[a]       # the elastic forces have no joint rows
    TIP[k, 0] = out[0]
    TIP[k, 1] = out[1]
    EN[k, 0] = out[3]
    EN[k, 1] = U
    EN[k, 2] = out[2]
    EN[k, 3] = edis


@njit(cache=True, nogil=True)
def prescribed_loop(t, th, dth, ddth, qf0, vf0, af0, dt, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc,
                    flags, ad, bd, K0, rho, tol, maxit, Q, V, A, TAU, TIP, EN, stats, abort):
    """Prescribed joint motion: integrate the flexible rows of eq. (5.2).

    t (N,), th/dth/ddth (N, m): the joint motion at the output samples; between
    samples it is the quintic Hermite interpolant. qf0, vf0, af0 (n_f,): initial
    flexible state and accelerations (see ``flexible._initial_accelerations``).
    Outputs Q, V, A (N, n), TAU (N, m), TIP (N, 2), EN (N, 4)
    [kinetic, strain, gravity, dissipated]; stats (6,) [status, time reached,
    steps, Newton iterations, max Newton iterations per step, factorizations of
    S]. abort (1,) int64: the loop returns with status 4 at the next step once
    ``abort[0] != 0``.

    The iteration matrix is kept over steps (module docstring): it is refactored
    at the current iterate when the iteration contracts by less than
    :data:`THETA_REFRESH` with a matrix of an earlier step, when the step size
    changed by more than :data:`STEP_RTOL`, and, from the predictor again, when a
    kept matrix makes the iteration grow or leave the finite numbers. ``maxit``
    bounds all iterations of a step.

    Two factored matrices are kept, for the current step size and for the last one
    used over more than one step: on the planning's adapted grids the regular step
    alternates with pairs of short steps to the pieces' breaks, and returning to the
    regular step reuses its S (within :data:`MAX_AGE`).

    The predictor extrapolates qddot quadratically (the reference: linearly), and a
    step takes at least two iterations: with a kept S the tolerance test on a single
    correction can pass while the massive directions have barely converged (measured:
    torques 1.5e-9 of the peak from the tight solution on the soft small model with
    single-correction steps allowed, 4e-12 without). On the bench run this is 4740
    iterations instead of 5469 with the linear predictor.
    """
    N = t.shape[0]
    m = lk.shape[0]
    nf = qf0.shape[0]
    n = m + nf
    am, af, gam, bet = alpha_parameters(rho)
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    hM = np.zeros(n)
    oM = np.zeros(4)
    F = np.zeros(n)
    FY = np.zeros(n)
    fel = np.zeros(n)
    Jrx = np.zeros(n)
    Jrz = np.zeros(n)
    isphi = np.zeros(n)
    cols = np.zeros(n, dtype=np.int64)
    out = np.zeros(4)
    fe = np.zeros(4)
    Ke = np.zeros((4, 4))
    S = np.empty((nf, nf))
    Si = np.empty((nf, nf))        # (S^-1)^T
    Si_alt = np.empty((nf, nf))    # the one of the previous step size (uneven output grids)
    piv = np.empty(nf, dtype=np.int64)
    r = np.empty(nf)
    res = np.empty(nf)
    apred = np.empty(nf)
    use_y = ad != 0.0
    y = np.zeros(n if use_y else 0)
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
        acc[m + a] = af0[a]
        if use_y:
            y[m + a] = vf0[a]
    qo = q[m:].copy()
    vo = v[m:].copy()
    ao = acc[m:].copy()        # qddot_n
    aoo = acc[m:].copy()       # qddot_{n-1}
    aooo = acc[m:].copy()      # qddot_{n-2}
    alo = acc[m:].copy()       # a_n (generalized-alpha variable)
    an = np.empty(nf)
    chain_forces(q, v, acc, y, lk, ne, off, rhoA, rhoI, sc, flags, F, FY, Jrx, Jrz, isphi, cols,
                 out, 1)
    U = chain_elastic_fast(q, lk, ne, off, EA, EI, kGA, flags, fel, K, 0, fe, Ke)
    edis = 0.0
    pdis_old = _power(vo, FY, K0, m, ad, bd)
    _store_forces(0, q, v, acc, m, F, out, U, Q, V, A, TAU, TIP, EN, edis)
    steps = 0
    nit_tot = 0
    nit_max = 0
    nfac = 0
    h_fac = -1.0               # step size of the factored S; -1: none, or refactor
    age = 0                    # steps completed since it was factored
    uses = 0                   # steps taken with it
    h_alt = -1.0               # the same for Si_alt
    age_alt = 0
    uses_alt = 0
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
            for a in range(nf):          # predictor: quadratic extrapolation of qddot
                if steps > 1:
                    apred[a] = 3.0 * (ao[a] - aoo[a]) + aooo[a]
                elif steps == 1:
                    apred[a] = 2.0 * ao[a] - aoo[a]
                else:
                    apred[a] = ao[a]
                acc[m + a] = apred[a]
            if abs(h_fac - hs) > STEP_RTOL * hs:
                if abs(h_alt - hs) <= STEP_RTOL * hs and age_alt < MAX_AGE:
                    Si, Si_alt = Si_alt, Si          # back to the previous step size
                    h_fac, h_alt = h_alt, h_fac
                    age, age_alt = age_alt, age
                    uses, uses_alt = uses_alt, uses
                else:
                    if h_fac > 0.0 and uses > 1:     # keep a step size used more than once
                        Si, Si_alt = Si_alt, Si
                        h_alt = h_fac
                        age_alt = age
                        uses_alt = uses
                    h_fac = -1.0
            if age >= MAX_AGE:
                h_fac = -1.0
            conv = False
            fresh = False              # S factored in this step
            err_old = 0.0
            scale = 0.0
            for it in range(maxit + 1):
                scale = 0.0
                for a in range(nf):
                    an[a] = ((1.0 - af) * acc[m + a] + af * ao[a] - am * alo[a]) / (1.0 - am)
                    q[m + a] = qo[a] + hs * vo[a] + hs * hs * ((0.5 - bet) * alo[a] + bet * an[a])
                    v[m + a] = vo[a] + hs * ((1.0 - gam) * alo[a] + gam * an[a])
                    scale = max(scale, abs(q[m + a]))
                if conv or it == maxit:
                    break
                if h_fac < 0.0:
                    chain_inertia(q, v, lk, ne, off, rhoA, rhoI, sc, flags, M, hM, oM)
                    chain_elastic_fast(q, lk, ne, off, EA, EI, kGA, flags, fel, K, 1, fe, Ke)
                    for a in range(nf):
                        for b in range(nf):
                            S[a, b] = (M[m + a, m + b] * (1.0 + gp * ad)
                                       + gp * bd * K0[a, b] + bp * K[m + a, m + b])
                    if lu_factor(S, piv) != 0:
                        stats[0] = 3
                        stats[1] = tt - hs
                        return
                    lu_inverse_t(S, piv, Si)
                    h_fac = hs
                    fresh = True
                    err_old = 0.0
                    nfac += 1
                    age = 0
                    uses = 0
                if use_y:
                    for a in range(nf):
                        y[m + a] = v[m + a]
                chain_forces(q, v, acc, y, lk, ne, off, rhoA, rhoI, sc, flags, F, FY, Jrx, Jrz,
                             isphi, cols, out, 0)
                U = chain_elastic_fast(q, lk, ne, off, EA, EI, kGA, flags, fel, K, 0, fe, Ke)
                for a in range(nf):
                    rr = F[m + a] + fel[m + a]
                    if use_y:
                        rr += ad * FY[m + a]
                    if bd != 0.0:
                        for b in range(nf):
                            rr += bd * K0[a, b] * v[m + b]
                    res[a] = rr
                for a in range(nf):            # r = S^-1 res, by rows of Si = S^-T
                    r[a] = 0.0
                for b in range(nf):
                    rb = res[b]
                    for a in range(nf):
                        r[a] += rb * Si[b, a]
                err = 0.0
                for a in range(nf):
                    acc[m + a] -= r[a]
                    err = max(err, abs(r[a]))
                    if not math.isfinite(r[a]):
                        err = math.inf
                err *= bp
                nit_tot += 1
                if not fresh and (not math.isfinite(err) or (err_old > 0.0 and err >= err_old)):
                    for a in range(nf):        # a kept S that does not contract: start again
                        acc[m + a] = apred[a]
                    h_fac = -1.0
                    continue
                if not math.isfinite(err):
                    stats[0] = 2
                    stats[1] = tt - hs
                    return
                if it > 0 and err <= tol * max(scale, 1e-6):
                    conv = True
                    nit_max = max(nit_max, it + 1)
                elif not fresh and err_old > 0.0 and err > THETA_REFRESH * err_old:
                    h_fac = -1.0           # refactor at the current iterate
                err_old = err
            if not conv:
                stats[0] = 1
                stats[1] = tt - hs
                stats[2] = steps
                stats[3] = nit_tot
                stats[5] = nfac
                return
            if scale > 10.0 * (lk.sum() + 1.0):
                stats[0] = 2
                stats[1] = tt
                return
            for a in range(nf):
                qo[a] = q[m + a]
                vo[a] = v[m + a]
                aooo[a] = aoo[a]
                aoo[a] = ao[a]
                ao[a] = acc[m + a]
                alo[a] = an[a]
            pdis = _power(vo, FY, K0, m, ad, bd)
            edis += 0.5 * hs * (pdis + pdis_old)
            pdis_old = pdis
            steps += 1
            age += 1
            age_alt += 1
            uses += 1
        # the outputs at the converged state (U: the last iterate's, within the tolerance)
        chain_forces(q, v, acc, y[:0], lk, ne, off, rhoA, rhoI, sc, flags, F, FY, Jrx, Jrz, isphi,
                     cols, out, 1)
        _store_forces(k + 1, q, v, acc, m, F, out, U, Q, V, A, TAU, TIP, EN, edis)
    stats[0] = 0
    stats[1] = t[N - 1]
    stats[2] = steps
    stats[3] = nit_tot
    stats[4] = nit_max
    stats[5] = nfac


@njit(cache=True, nogil=True)
def open_loop_loop(t, tau, q0, v0, a0, dt, lk, ne, off, rhoA, rhoI, EA, EI, kGA, sc, flags, ad, bd,
                   K0, rho, tol, maxit, Q, V, A, TAU, TIP, EN, stats, abort):
    """Joint torques tau (N, m) given (linear between samples): integrate all of eq. (5.2).

    q0, v0, a0 (n,): initial state and accelerations. Outputs as :func:`prescribed_loop` (TAU is
    filled with the residual joint torque M qdd + h, equal to tau on exit). The algorithm of
    :func:`prescribed_loop_reference` (S factored every step) on all n coordinates.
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
    stats[5] = steps
