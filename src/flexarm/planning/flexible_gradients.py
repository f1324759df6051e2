"""Gradients of the sampled flexible margins in the design vector, the tip mass and T (issue 20).

The margins of one simulated motion on a flexible model, at every simulated sample
(the problem's simulation grid, :meth:`~.base.PlanningProblem.sim_zeta` times T, and
the hold's samples), as the problem's own verdict takes them:

* the joint torque margins ``1 - |tau_j(t_k)| / tau_max,j`` (eq. 3.2);
* the holding-torque margins at the start and goal poses (static equilibrium);
* the end-point margins ``1 - |X_tip(t_k) - X_goal| / epsilon`` at T and at the
  hold's samples (ERRATA item 5).

Their derivatives come from one forward-sensitivity simulation
(:func:`flexarm.dynamics.sensitivity.prescribed_sensitivities`): the design enters
through the joint motion on the simulation grid, which for a profile affine in its
design vector on fixed pieces (``bspline``) is ``q(zeta) = b(zeta) + J(zeta) x``
with J the profile's own values (evaluated at the unit vectors); T scales the time
axis (``dq/dt = q'/T``, ``d2q/dt2 = q''/T^2``, the motion's sample intervals
``d zeta T``, the hold's fixed); the tip mass enters the chain's inertia and
gravity (with the tip inertia ``I(m)`` of :class:`~.base.TipInertia`), the static
initial deflection, the holding torques and, with ``model.damping_ratio``, the
stiffness damping coefficient (whose mass derivative is taken by central
differences of the small modal eigenproblem, :data:`BETA_STEP`).

Exact for a profile affine in x; for any other profile :func:`affine_path` is None.
``task.compensate = "static"`` (poses that move with the mass) is not covered.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm.dynamics.protocol import Trajectory
from flexarm.dynamics.sensitivity import prescribed_sensitivities
from flexarm.errors import ConfigError

__all__ = ["BETA_STEP", "FlexibleMargins", "affine_path", "flexible_margins", "margin_values"]

BETA_STEP = 1e-3
"""Relative central-difference step of the tip mass in the modal damping coefficient."""


@dataclass(frozen=True)
class _Path:
    """The motion on the simulation grid: base values and design sensitivities."""

    zeta: np.ndarray        # (N,)
    q: np.ndarray           # (N, m) at x = 0, normalized time
    dq: np.ndarray
    ddq: np.ndarray
    Jq: np.ndarray          # (N, m, n)
    Jdq: np.ndarray
    Jddq: np.ndarray


def affine_path(pb) -> _Path | None:
    """The simulation grid's motion as an affine function of x, or None if not affine.

    Uses the flexible problem's grid (:meth:`~.base.PlanningProblem.sim_zeta`: the
    adapted grid joined with the uniform one) and checks affinity at two random
    designs (as :func:`.smooth._affine_path`).
    """
    if pb.scenario.task.compensate == "static":
        raise ConfigError("task.compensate", "static",
                          "flexible margin gradients need fixed poses (task.compensate = none)")
    prof = pb.profile
    n = prof.n_params
    lo, hi = prof.bounds()
    mid = 0.5 * (lo + hi)
    rng = np.random.default_rng(12345)
    trial = prof.repair(lo + rng.random((2, n)) * (hi - lo))
    z = pb.sim_zeta(mid)
    if any(pb.sim_zeta(x).shape != z.shape or np.any(pb.sim_zeta(x) != z) for x in trial):
        return None
    step = 0.25 * (hi - lo)
    X = np.vstack([mid, mid + np.diag(step)])
    q, dq, ddq = prof.evaluate(X, z, pb.q0, pb.q1)
    J = [np.moveaxis((a[1:] - a[:1]) / step[:, None, None], 0, -1) for a in (q, dq, ddq)]
    b = [a[0] - Ja @ mid for a, Ja in zip((q, dq, ddq), J, strict=True)]
    qt = prof.evaluate(trial, z, pb.q0, pb.q1)
    for a, ba, Ja in zip(qt, b, J, strict=True):
        pred = ba[None] + np.einsum("nmk,bk->bnm", Ja, trial)
        if not np.allclose(pred, a, rtol=1e-9, atol=1e-9 * (1 + np.abs(a).max())):
            return None
    return _Path(z, *b, *J)


@dataclass(frozen=True)
class FlexibleMargins:
    """Sampled margins of one candidate and their derivatives.

    Attributes
    ----------
    c : array, shape (K,)
        Margins (>= 0: met): torque (joint-major, every simulated sample),
        holding torques (start, goal; joint-major per pose), end-point (T and the
        hold's samples).
    dx : array, shape (K, n)
        Derivatives in the design vector.
    dT : array, shape (K,)
        Derivatives in T, 1/s.
    dm : array, shape (K,)
        Derivatives in the tip mass, 1/kg.
    names : tuple of str
        The kind of each row ("torque", "holding", "endpoint"), shape (K,).
    """

    c: np.ndarray
    dx: np.ndarray
    dT: np.ndarray
    dm: np.ndarray
    names: tuple


def _beta_slope(pb, mass: float) -> float:
    """d beta / d m_tip of ``model.damping_ratio`` (0 without it), central differences."""
    model = pb.model
    if model.options.damping_ratio <= 0:
        return 0.0
    h = BETA_STEP * max(1.0, abs(mass))
    lo = max(mass - h, 0.0)
    hi = lo + 2.0 * h if mass - h < 0 else mass + h
    b = [model.stiffness_damping(pb.arm_with(mm), pb.q0) for mm in (lo, hi)]
    return (b[1] - b[0]) / (hi - lo)


def _end_index(t: np.ndarray, T: float) -> np.ndarray:
    """Indices of the samples at T and after it (the hold), shape (E,)."""
    return np.flatnonzero(t >= T * (1.0 - 1e-12))


def _holding(pb, mass: float, d_inertia: float, dbeta: float) -> tuple[np.ndarray, np.ndarray]:
    """Holding torques (2, m) at the start and goal poses and their mass derivatives (2, m)."""
    arm = pb.arm_with(mass)
    dt = pb.scenario.model.time_step
    taus, dtaus = [], []
    for q in (pb.q0, pb.q1):
        qq = np.broadcast_to(q, (3, q.size)).copy()
        z = np.zeros_like(qq)
        tr = Trajectory(t=np.arange(3) * float(dt), q=qq, dq=z, ddq=z)
        zz = np.zeros((3, q.size, 1))
        r = prescribed_sensitivities(pb.model, arm, tr, zz, zz, zz, np.zeros((2, 1)),
                                     d_mass=np.array([[1.0], [d_inertia]]),
                                     d_beta=np.array([dbeta]))
        taus.append(r.tau[0])
        dtaus.append(r.d_tau[0, :, 0])
    return np.stack(taus), np.stack(dtaus)


def flexible_margins(pb, path: _Path, x: np.ndarray, T: float, mass: float
                     ) -> FlexibleMargins:
    """Sampled margins of design x at T and tip mass ``mass``, with their gradients.

    Parameters
    ----------
    pb : PlanningProblem
        On a flexible model.
    path : from :func:`affine_path` (pb)
    x : array, shape (n,)
    T : float
        Transfer time, s.
    mass : float
        Tip mass, kg.

    Returns
    -------
    FlexibleMargins
    """
    x = np.asarray(x, float)
    T = float(T)
    mass = float(mass)
    task = pb.scenario.task
    lim = np.asarray(pb.scenario.arm.limits.torque, float)
    n = x.size
    P = n + 2                                  # (x, T, m)
    N, m = path.q.shape
    q = path.q + path.Jq @ x
    dq = path.dq + path.Jdq @ x
    ddq = path.ddq + path.Jddq @ x
    t = path.zeta * T
    dQ = np.zeros((N, m, P))
    dV = np.zeros((N, m, P))
    dA = np.zeros((N, m, P))
    dQ[..., :n] = path.Jq
    dV[..., :n] = path.Jdq / T
    dA[..., :n] = path.Jddq / T**2
    dV[..., n] = -dq / T**2                    # d(q'/T)/dT
    dA[..., n] = -2.0 * ddq / T**3
    dI = np.zeros((N - 1, P))
    dI[:, n] = np.diff(path.zeta)
    tr = Trajectory(t=t, q=q, dq=dq / T, ddq=ddq / T**2)
    S = pb.settle_time
    if S > 0:
        from .settle import hold_trajectory

        tr, _ = hold_trajectory(tr, S, spacing=pb.hold_spacing(T))
        Nh = tr.t.size - N
        pad = np.zeros((Nh, m, P))
        dQ = np.concatenate([dQ, pad + dQ[-1:]])     # the goal pose: fixed (no design change)
        dV = np.concatenate([dV, pad])
        dA = np.concatenate([dA, pad])
        dI = np.concatenate([dI, np.zeros((Nh, P))])
    d_inertia = float(pb.tip_inertia(1.0) - pb.tip_inertia(0.0))
    dsc = np.zeros((2, P))
    dsc[:, n + 1] = (1.0, d_inertia)
    dbeta = np.zeros(P)
    dbeta[n + 1] = _beta_slope(pb, mass)
    arm = pb.arm_with(mass)
    pb.n_sim += 1
    res = prescribed_sensitivities(pb.model, arm, tr, dQ, dV, dA, dI, d_mass=dsc, d_beta=dbeta)
    tau, dtau = res.tau, res.d_tau                                   # (N, m), (N, m, P)
    sg = np.sign(tau)
    c_tau = (1.0 - np.abs(tau) / lim).T.ravel()
    d_tau = (-(sg / lim)[..., None] * dtau).transpose(1, 0, 2).reshape(-1, P)
    hold, dhold = _holding(pb, mass, d_inertia, dbeta[n + 1])
    c_hold = (1.0 - np.abs(hold) / lim).ravel()
    d_hold = np.zeros((c_hold.size, P))
    d_hold[:, n + 1] = (-(np.sign(hold) / lim) * dhold).ravel()
    end = _end_index(res.t, T)
    tip, dtip = res.tip[end], res.d_tip[end]                        # (E, 2), (E, 2, P)
    e = tip - np.asarray(task.goal, float)
    r = np.linalg.norm(e, axis=1)
    c_end = 1.0 - r / task.tolerance
    d_end = -np.einsum("ei,eip->ep", e / np.maximum(r, 1e-300)[:, None], dtip) / task.tolerance
    c = np.concatenate([c_tau, c_hold, c_end])
    D = np.concatenate([d_tau, d_hold, d_end])
    names = ("torque",) * c_tau.size + ("holding",) * c_hold.size + ("endpoint",) * c_end.size
    return FlexibleMargins(c=c, dx=D[:, :n], dT=D[:, n], dm=D[:, n + 1], names=names)



def _rows(pb, t, tau, tip, hold, T: float):
    """Margin values (K,) of :func:`flexible_margins` from a response (t, tau, tip)."""
    lim = np.asarray(pb.scenario.arm.limits.torque, float)
    task = pb.scenario.task
    r = np.linalg.norm(tip[_end_index(t, T)] - np.asarray(task.goal, float), axis=1)
    return np.concatenate([(1.0 - np.abs(tau) / lim).T.ravel(),
                           (1.0 - np.abs(np.asarray(hold, float)) / lim).ravel(),
                           1.0 - r / task.tolerance])


def margin_values(pb, x: np.ndarray, T: float, mass: float) -> np.ndarray:
    """The margins of :func:`flexible_margins` without gradients, shape (K,).

    One simulation by the model's own integrator (:meth:`~.base.PlanningProblem.simulate`)
    and the cached holding torques; raises SimulationError as the simulation does.
    """
    T = float(T)
    resp = pb.simulate(np.asarray(x, float), T, float(mass))
    hold = pb.holding_torques(float(mass))
    return _rows(pb, np.asarray(resp.t, float), np.asarray(resp.tau, float),
                 np.asarray(resp.tip, float), hold, T)
