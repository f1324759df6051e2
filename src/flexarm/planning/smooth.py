"""Smooth epigraph forms of the rigid DLCC and min-time problems, with exact gradients.

The rigid DLCC value m*(x) = min over samples of a torque bound, and the rigid
min time T*(x), are minima over samples: not differentiable where the binding
sample changes, which stalls a gradient method on them. Both have a smooth
epigraph form in the design vector x and one scalar v:

DLCC (eq. 3.2), v = m, T fixed
    maximize v subject to, at every sample k and joint j,
    ``|tau_0(x, t_k) + v tau_1(x, t_k)| <= tau_max`` (the torque is affine in the
    tip mass, :mod:`.dlcc`), the velocity and acceleration limits, the joint
    range and the singularity band.
Min time (eq. 3.6), v = s = 1 / T^2, mass fixed
    maximize s subject to ``|g(q_k) + s a(x, t_k)| <= tau_max`` with
    ``a = tau(q, q', q'') - g(q)`` in normalized time (the rigid torque at time
    scale T is ``g + (M q'' + h(q, q')) / T^2``), ``s q'^2 <= k_v^2``,
    ``s |q''| <= k_a``, the joint range and the singularity band.

It exists for a profile family that is **affine** in its design vector on a
fixed grid (``bspline``: the joint angles are linear in the control points and
the pieces do not move); :func:`epigraph_nlp` checks affinity numerically and
returns None otherwise (e.g. the trapezoid, whose blend times move the pieces).

Gradients are exact: the sensitivities of q, q', q'' to x are the profile's
own (affine) values, and the torque's partial derivatives in (q, q', q'') come
from complex-step differentiation of :func:`flexarm.dynamics.rigid.inverse_dynamics`
(step 1e-30i: no subtractive cancellation, exact to rounding) — the same
dynamics code, no second copy.

The NLP constrains the samples of an adapted grid with :data:`NLP_PER_PIECE`
points per piece plus the two rest poses (the holding torque). Kinematic limits
violated between the samples are caught by :meth:`EpigraphNLP.refine` (the
exact extrema are added to the samples and the limit is backed off by the
violation; solve again). The optimizer re-evaluates every iterate with the
problem's own closed form on its full grid and exact kinematic margins, which
is what is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flexarm import kinematics
from flexarm.dynamics import rigid
from flexarm.profiles import adapted_grid

__all__ = ["NLP_PER_PIECE", "EpigraphNLP", "epigraph_nlp"]

NLP_PER_PIECE = 32
"""Samples per piece of the NLP's constraint grid (the re-check uses the problem's grid)."""

_H = 1e-30

MARGIN = 1e-9
"""Initial back-off of the normalized kinematic and linear constraints of the NLP.

SLSQP meets its constraints to ~1e-12, from either side; the problem's exact
kinematic check has no tolerance, so an iterate on an active limit could be
rejected as infeasible by 1e-12 (which side is down to rounding). The NLP keeps
its kinematic constraints this far inside the limits instead.
"""


@dataclass
class _AffinePath:
    """q, q', q'' on a fixed grid as affine functions of the design vector.

    Attributes: ``zeta`` (N,), base values ``q, dq, ddq`` (N, m) at x = 0 and
    sensitivities ``Jq, Jdq, Jddq`` (N, m, n), the two rest samples appended.
    """

    zeta: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    Jq: np.ndarray
    Jdq: np.ndarray
    Jddq: np.ndarray

    def at(self, x: np.ndarray):
        return (self.q + self.Jq @ x, self.dq + self.Jdq @ x, self.ddq + self.Jddq @ x)


def _affine_path(problem, per_piece: int, extra: np.ndarray | None = None) -> _AffinePath | None:
    prof = problem.profile
    n = prof.n_params
    lo, hi = prof.bounds()
    base = 0.5 * (lo + hi)
    rng = np.random.default_rng(12345)
    trial = prof.repair(lo + rng.random((2, n)) * (hi - lo))
    pieces = [prof.pieces(x[None], problem.q0, problem.q1) for x in (base, *trial)]
    if any(p.breaks.shape != pieces[0].breaks.shape or np.any(p.breaks != pieces[0].breaks)
           for p in pieces[1:]):
        return None                                   # the pieces move with x: not affine
    pp = pieces[0]
    zeta = adapted_grid(pp, per_piece)[0]
    if extra is not None:
        zeta = np.concatenate([zeta, np.clip(np.asarray(extra, float).ravel(), 0.0, 1.0)])
    zeta = np.unique(zeta)
    X = np.vstack([base, base + np.eye(n) * 0.25 * (hi - lo)])
    q, dq, ddq = prof.evaluate(X, zeta, problem.q0, problem.q1)        # (n + 1, N, m)
    step = 0.25 * (hi - lo)
    J = [np.moveaxis((a[1:] - a[:1]) / step[:, None, None], 0, -1) for a in (q, dq, ddq)]
    b = [a[0] - Ja @ base for a, Ja in zip((q, dq, ddq), J, strict=True)]
    # affinity check at two random design vectors
    qt = prof.evaluate(trial, zeta, problem.q0, problem.q1)
    for a, ba, Ja in zip(qt, b, J, strict=True):
        pred = ba[None] + np.einsum("nmk,bk->bnm", Ja, trial)
        if not np.allclose(pred, a, rtol=1e-9, atol=1e-9 * (1 + np.abs(a).max())):
            return None
    m = problem.q0.size
    rest_q = np.stack([problem.q0, problem.q1])
    zero_J = np.zeros((2, m, n))
    return _AffinePath(
        zeta=np.concatenate([zeta, [0.0, 1.0]]),
        q=np.concatenate([b[0], rest_q]), dq=np.concatenate([b[1], np.zeros((2, m))]),
        ddq=np.concatenate([b[2], np.zeros((2, m))]),
        Jq=np.concatenate([J[0], zero_J]), Jdq=np.concatenate([J[1], zero_J]),
        Jddq=np.concatenate([J[2], zero_J]))


def _torque_and_partials(arm, q, dq, ddq, mass, inertia):
    """tau (N, m) and d tau / d(q, dq, ddq), each (N, m_out, m_in), by complex step."""
    N, m = q.shape
    E = np.eye(m) * (1j * _H)                                            # (m, m)
    base = (q, dq, ddq)
    Qs = []
    for which in range(3):
        parts = [np.broadcast_to(a[None], (m, N, m)).astype(complex) for a in base]
        parts[which] = parts[which] + E[:, None, :]
        Qs.append(parts)
    qq = np.concatenate([p[0] for p in Qs])                              # (3m, N, m)
    dd = np.concatenate([p[1] for p in Qs])
    aa = np.concatenate([p[2] for p in Qs])
    tau_c = rigid.inverse_dynamics(arm, qq, dd, aa, payload_mass=mass, payload_inertia=inertia)
    tau = tau_c[0].real
    d = (tau_c.imag / _H).reshape(3, m, N, m)                            # (which, in, N, out)
    return tau, [np.transpose(d[w], (1, 2, 0)) for w in range(3)]        # (N, out, in)


class EpigraphNLP:
    """Smooth NLP in y = (x, v): minimize -v subject to ``c(y) >= 0`` (module docstring).

    Attributes
    ----------
    n : int
        Length of y (design vector plus v).
    lower, upper : arrays, shape (n,)
        Bounds of y.
    """

    def __init__(self, problem, path: _AffinePath, per_piece: int = NLP_PER_PIECE) -> None:
        self.problem = problem
        self.path = path
        self.per_piece = int(per_piece)
        self._path0 = path
        #: amounts subtracted from the normalized kinematic constraints (:data:`MARGIN`,
        #: raised by :meth:`refine`)
        self.backoff = dict.fromkeys(("velocity", "acceleration", "linear"), MARGIN)
        self._setup()

    def refine(self, y: np.ndarray, tol: float = 0.0) -> bool:
        """Exchange step: add the exact extrema of q, q', q'' of ``design(y)`` to the grid.

        The kinematic limits hold on the NLP's samples only; where the problem's
        exact check (extrema of the pieces) finds one violated by more than
        ``tol``, the places of every piece's extrema are added to the samples
        (semi-infinite programming by exchange) and True is returned: solve
        again from y. False if the exact kinematic margins already hold.
        """
        from .constraints import exact_kinematic_margins

        pb = self.problem
        x = self.design(y)[None]
        pp = pb.profile.pieces(x, pb.q0, pb.q1)
        T = np.array([pb.duration if not self.min_time else 1.0 / math.sqrt(float(y[-1]))])
        marg = exact_kinematic_margins(pp, T, pb.scenario.arm.limits, pb.scenario.task)
        if self.min_time:
            # the closed form's T* = max(T_v, T_A, ...) meets the rate limits exactly
            marg = {k: marg[k] for k in ("position", "singularity")}
        if all(marg[k][0][0] >= -tol for k in marg):
            return False
        for k, group in (("velocity", "velocity"), ("acceleration", "acceleration"),
                         ("position", "linear"), ("singularity", "linear")):
            v = float(marg[k][0][0]) if k in marg else 0.0
            if v < -tol:     # back off by twice the violation between the samples
                self.backoff[group] = self.backoff[group] + 2.0 * (-v)
        pts = [self.path.zeta]
        d = pp
        for _ in range(3):
            _, _, zlo, zhi = d.extrema()
            pts += [zlo.ravel(), zhi.ravel()]
            d = d.derivative()
        path = _affine_path(pb, self.per_piece, np.concatenate(pts))
        if path is None or path.zeta.size <= self.path.zeta.size:
            return False
        self.path = path
        self._setup()
        return True

    def reset(self) -> None:
        """Back to the initial samples (before any :meth:`refine`)."""
        self.backoff = dict.fromkeys(("velocity", "acceleration", "linear"), MARGIN)
        if self.path is not self._path0:
            self.path = self._path0
            self._setup()

    def _setup(self) -> None:
        problem, path = self.problem, self.path
        self.arm = problem.scenario.arm
        lim = self.arm.limits
        self.tmax = np.asarray(lim.torque, float)
        self.kv = np.asarray(lim.velocity, float)
        self.ka = np.asarray(lim.acceleration, float)
        self.nx = problem.n_var
        self.n = self.nx + 1
        self.min_time = problem.spec.smooth == "time"        # v = 1/T^2, else v = m
        if self.min_time:
            vlo, vhi = 1.0 / problem.time_max**2, 1e6
        else:
            vlo, vhi = 0.0, problem.mass_max
        self.lower = np.concatenate([problem.xl, [vlo]])
        self.upper = np.concatenate([problem.xu, [vhi]])
        # linear constraints: joint range and singularity band, rows (A, b): A x + b >= 0
        rows_A, rows_b = [], []
        p = path
        if lim.position is not None:
            plo, phi = np.array(lim.position, float).T
            half = 0.5 * (phi - plo)
            rows_A += [p.Jq / half[:, None], -p.Jq / half[:, None]]    # (N, m, n) / (m, 1)
            rows_b += [(p.q - plo) / half, (phi - p.q) / half]
        m = problem.q0.size
        if m >= 2 and problem.scenario.task.singularity_margin > 0:
            s = float(problem.scenario.task.singularity_margin)
            lo_b, hi_b = kinematics.singularity_band(problem.q0, s)
            rows_A += [p.Jq[:, 1:] / s, -p.Jq[:, 1:] / s]
            rows_b += [(p.q[:, 1:] - lo_b) / s, (hi_b - p.q[:, 1:]) / s]
        if rows_A:
            self.A = np.concatenate([a.reshape(-1, self.nx) for a in rows_A])
            self.b = np.concatenate([b.reshape(-1) for b in rows_b])
        else:
            self.A, self.b = np.zeros((0, self.nx)), np.zeros(0)
        self._key: bytes | None = None
        self._val: tuple[np.ndarray, np.ndarray] | None = None

    # -- the design vector and v ----------------------------------------------------------
    def lift(self, x: np.ndarray) -> np.ndarray:
        """Start y = (x, v) with v from the problem's closed form at x (a feasible v if any)."""
        x = np.clip(np.asarray(x, float), self.problem.xl, self.problem.xu)
        value, T, _, info = self.problem.solve(x)
        if self.min_time:
            v = 1.0 / T**2 if math.isfinite(value) and value > 0 else self.lower[-1]
        else:
            v = value if math.isfinite(value) else 0.0
        return np.concatenate([x, [np.clip(v, self.lower[-1], self.upper[-1])]])

    def design(self, y: np.ndarray) -> np.ndarray:
        """The design vector of y."""
        return np.asarray(y, float)[: self.nx]

    def objective(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        """(-v, gradient), to be minimized."""
        g = np.zeros(self.n)
        g[-1] = -1.0
        return -float(y[-1]), g

    # -- constraints c(y) >= 0 ------------------------------------------------------------
    def constraints(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constraint values c (n_c,) and Jacobian (n_c, n); feasible iff c >= 0."""
        y = np.asarray(y, float)
        key = y.tobytes()
        if key != self._key:
            self._val = self._constraints(y)
            self._key = key
        return self._val

    def _constraints(self, y):
        x, v = y[: self.nx], float(y[-1])
        cs, Js = self._kinematic_rows(x, v)
        ct, Jt = self._torque_rows(x, v)
        c = np.concatenate([a.reshape(-1) for a in cs + ct]
                           + [self.A @ x + self.b - self.backoff["linear"]])
        J = np.concatenate([a.reshape(-1, self.n) for a in Js + Jt]
                           + [np.hstack([self.A, np.zeros((self.A.shape[0], 1))])])
        return c, J

    def _kinematic_rows(self, x, v):
        """The velocity and acceleration rows on the samples: lists of c and (.., n) J."""
        p = self.path
        _, dq, ddq = p.at(x)
        cs, Js = [], []
        bv, ba = self.backoff["velocity"], self.backoff["acceleration"]
        if self.min_time:
            # velocity: 1 - s dq^2 / kv^2 >= 0 ; acceleration: 1 -+ s ddq / ka >= 0
            cs += [(1.0 - bv) ** 2 - v * dq**2 / self.kv**2]
            Js += [np.concatenate([(-2 * v * dq / self.kv**2)[..., None] * p.Jdq,
                                   (-dq**2 / self.kv**2)[..., None]], -1)]
            for sg in (1.0, -1.0):
                cs.append(1.0 - ba - sg * v * ddq / self.ka)
                Js.append(np.concatenate([(-sg * v / self.ka)[..., None] * p.Jddq,
                                          (-sg * ddq / self.ka)[..., None]], -1))
        else:
            T = self.problem.duration
            dqT, ddqT = dq / T, ddq / T**2
            for sg in (1.0, -1.0):
                cs.append(1.0 - bv - sg * dqT / self.kv)
                Js.append(np.concatenate([(-sg / (T * self.kv))[None, :, None] * p.Jdq,
                                          np.zeros(dq.shape + (1,))], -1))
                cs.append(1.0 - ba - sg * ddqT / self.ka)
                Js.append(np.concatenate([(-sg / (T**2 * self.ka))[None, :, None] * p.Jddq,
                                          np.zeros(dq.shape + (1,))], -1))
        return cs, Js

    def _torque_rows(self, x, v):
        """The rigid torque rows ``1 -+ tau / tau_max >= 0``: lists of c and (.., n) J."""
        p = self.path
        q, dq, ddq = p.at(x)
        pb = self.problem
        if self.min_time:
            mass = pb.payload
            inertia = float(pb.tip_inertia(mass))
            tau, (Dq, Ddq, Dddq) = _torque_and_partials(self.arm, q, dq, ddq, mass, inertia)
            z = np.zeros_like(dq)
            grav, (Gq, _, _) = _torque_and_partials(self.arm, q, z, z, mass, inertia)
            a = tau - grav
            dtau_dx = np.einsum("noi,nik->nok", Dq - Gq, p.Jq) \
                + np.einsum("noi,nik->nok", Ddq, p.Jdq) + np.einsum("noi,nik->nok", Dddq, p.Jddq)
            dgrav_dx = np.einsum("noi,nik->nok", Gq, p.Jq)
            t = grav + v * a                                                   # (N, m)
            dt_dx = dgrav_dx + v * dtau_dx
            dt_dv = a
        else:
            T = pb.duration
            i0 = float(pb.tip_inertia(0.0))
            i1 = float(pb.tip_inertia(1.0)) - i0
            dqT, ddqT = dq / T, ddq / T**2
            t0, (A0q, A0d, A0a) = _torque_and_partials(self.arm, q, dqT, ddqT, 0.0, i0)
            t1p, (A1q, A1d, A1a) = _torque_and_partials(self.arm, q, dqT, ddqT, 1.0, i0 + i1)
            t1 = t1p - t0

            def chain(Dq, Dd, Da):
                return (np.einsum("noi,nik->nok", Dq, p.Jq)
                        + np.einsum("noi,nik->nok", Dd, p.Jdq) / T
                        + np.einsum("noi,nik->nok", Da, p.Jddq) / T**2)

            d0 = chain(A0q, A0d, A0a)
            d1 = chain(A1q - A0q, A1d - A0d, A1a - A0a)
            t = t0 + v * t1
            dt_dx = d0 + v * d1
            dt_dv = t1
        cs, Js = [], []
        for sg in (1.0, -1.0):                       # torque: 1 -+ tau / tau_max >= 0
            cs.append(1.0 - sg * t / self.tmax)
            Js.append(np.concatenate([(-sg / self.tmax)[None, :, None] * dt_dx,
                                      (-sg * dt_dv / self.tmax)[..., None]], -1))
        return cs, Js


def epigraph_nlp(problem, per_piece: int = NLP_PER_PIECE) -> EpigraphNLP | None:
    """The smooth epigraph NLP of a rigid DLCC or min-time problem, or None.

    None unless the problem uses the rigid closed forms, its objective declares a
    form (:attr:`~.base.ObjectiveSpec.smooth`: the tip mass at fixed T, or 1/T^2 at a
    fixed tip mass), and its profile is affine in the design vector on a fixed grid.
    """
    if not getattr(problem, "closed_form", False) or problem.spec.smooth is None:
        return None
    path = _affine_path(problem, per_piece)
    if path is None:
        return None
    return EpigraphNLP(problem, path, per_piece)
