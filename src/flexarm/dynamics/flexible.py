"""The flexible chain: small- and large-deformation Timoshenko models (paper Section 2).

Generalized coordinates (eq. 3.1): ``q = [q_r, q_f]`` with ``q_r = theta``
(m joint angles) and ``q_f`` the nodal ``(w, psi)`` of nodes 1..n_e of every
link (node 0 clamped to its joint, eq. 5.1), link by link.

Kinematics (eq. 2.4, ERRATA item 7): a material point of link i is

.. math:: p_i(x) = r_i + R(\\phi_i) [x, w_i(x)]^T, \\qquad r_{i+1} = p_i(l_i),

with ``phi_i = theta_1 + ... + theta_i`` ("paper") or that plus the tip section
rotations ``psi_j(l_j)`` of the upstream links ("complete": the motor of joint
i+1 sits on link i's tip section). Axial displacement is neglected (no
foreshortening), as in the paper. The kinetic energy (eq. 2.3) is that of the
centerline mass, the payload point mass and its rotary inertia, plus, with
``rotary_inertia = true``, ``1/2 rho I (phi_i_dot + psi_dot)^2``. Strain energy
(eq. 2.5) is in :mod:`flexarm.dynamics.beam`; gravity acts along -Z.

The equations of motion (eq. 5.2),

.. math:: M(q) \\ddot q + h(q, \\dot q) + f(q_f) + D \\dot q_f = [\\tau; 0],

are assembled numerically (:mod:`flexarm.dynamics._kernels`): M and the
velocity-product + gravity vector h by virtual work at Gauss points, f and its
tangent from the element energies. D = alpha M_ff + beta K_0 is optional
Rayleigh damping of the flexible coordinates (K_0: linear stiffness at q_f = 0).

Two models register themselves with :func:`flexarm.dynamics.protocol.register_model`:
``"small"`` (linear Timoshenko strain) and ``"large"`` (Green strains, eq. 2.2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from flexarm import kinematics
from flexarm.arm import Arm, ModelOptions
from flexarm.dynamics import _kernels, integrate
from flexarm.dynamics.beam import shear_stiffness
from flexarm.dynamics.protocol import Response, Trajectory, register_model
from flexarm.errors import ConfigError, SimulationError

__all__ = ["INTEGRATORS", "RHO_INF", "Chain", "FlexibleModel", "LargeModel", "SmallModel",
           "build_chain"]

#: Spectral radius at infinite frequency of the generalized-alpha integrator.
RHO_INF = 0.9
#: Maximum Newton iterations per time step / for the static equilibrium.
MAX_NEWTON = 25
MAX_STATIC = 100

_STATUS = {
    1: "Newton iteration of the implicit integrator did not converge",
    2: "the flexible simulation diverged (non-finite or unbounded state)",
    3: "singular iteration matrix in the flexible simulation",
    4: "aborted",
}


@dataclass(frozen=True)
class Chain:
    """Flat-array description of an arm for the compiled kernels."""

    lk: np.ndarray
    ne: np.ndarray
    off: np.ndarray
    rhoA: np.ndarray
    rhoI: np.ndarray
    EA: np.ndarray
    EI: np.ndarray
    kGA: np.ndarray
    sc: np.ndarray
    flags: np.ndarray

    @property
    def m(self) -> int:
        return int(self.lk.shape[0])

    @property
    def nf(self) -> int:
        return int(2 * self.ne.sum())

    @property
    def n(self) -> int:
        return self.m + self.nf

    @property
    def tip_w_index(self) -> np.ndarray:
        """Index in q of each link's tip deflection w_i(l_i), shape (m,)."""
        return self.off + 2 * (self.ne - 1)

    def inertia(self, q, dq):
        n = self.n
        M = np.zeros((n, n))
        h = np.zeros(n)
        out = np.zeros(4)
        _kernels.chain_inertia(q, dq, self.lk, self.ne, self.off, self.rhoA, self.rhoI,
                               self.sc, self.flags, M, h, out)
        return M, h, out

    def elastic(self, q):
        n = self.n
        f = np.zeros(n)
        K = np.zeros((n, n))
        U = _kernels.chain_elastic(q, self.lk, self.ne, self.off, self.EA, self.EI, self.kGA,
                                   self.flags, f, K)
        return f, K, U

    def args(self):
        return (self.lk, self.ne, self.off, self.rhoA, self.rhoI, self.EA, self.EI, self.kGA,
                self.sc, self.flags)


def build_chain(arm: Arm, options: ModelOptions, large: bool,
                elements: int | None = None, shear_integration: str = "reduced") -> Chain:
    """Arrays of the arm for the kernels (elements per link from the arm, or ``elements``).

    ``shear_integration``: "reduced" (default: one-point shear with MacNeal's
    residual bending flexibility, see :func:`flexarm.dynamics.beam.shear_stiffness`),
    "plain" (one-point shear only) or "full" (two-point shear: locks; tests only).
    """
    if shear_integration not in ("reduced", "plain", "full"):
        raise ConfigError("shear_integration", shear_integration,
                          "must be 'reduced', 'plain' or 'full'")
    links = arm.links
    ne = np.array([elements or lk.elements for lk in links], dtype=np.int64)
    rbf = shear_integration == "reduced"
    full_shear = shear_integration == "full"
    m = len(links)
    off = m + 2 * np.concatenate([[0], np.cumsum(ne)[:-1]]).astype(np.int64)
    f = np.array
    return Chain(
        lk=f([lk.length for lk in links], dtype=float),
        ne=ne,
        off=off.astype(np.int64),
        rhoA=f([lk.density * lk.area for lk in links], dtype=float),
        rhoI=f([lk.density * lk.second_moment for lk in links], dtype=float),
        EA=f([lk.youngs_modulus * lk.area * (options.axial_strain == "green")
              for lk in links], dtype=float),
        EI=f([lk.youngs_modulus * lk.second_moment for lk in links], dtype=float),
        kGA=f([shear_stiffness(lk.shear_factor, lk.shear_modulus, lk.area, options.shear,
                               lk.youngs_modulus * lk.second_moment, lk.length / n, rbf)
               for lk, n in zip(links, ne, strict=True)], dtype=float),
        sc=f([arm.payload.mass, arm.payload.inertia, arm.gravity], dtype=float),
        flags=np.array([options.kinematics == "complete", options.rotary_inertia, large,
                        full_shear], dtype=np.int64),
    )


#: Prescribed-motion loops by ``FlexibleModel.integrator`` (see :mod:`flexarm.dynamics.integrate`).
INTEGRATORS = {"fast": integrate.prescribed_loop, "reference": integrate.prescribed_loop_reference}


@dataclass(frozen=True)
class FlexibleModel:
    """Flexible-link model behind the :class:`flexarm.dynamics.protocol.Model` protocol.

    ``integrator`` selects the prescribed-motion loop: "fast" (default: the
    iteration matrix kept over steps, matrix-free residuals) or "reference" (the
    matrix assembled and factored every step); both solve each step to
    ``options.newton_tol`` (:mod:`flexarm.dynamics.integrate`).
    """

    options: ModelOptions = field(default_factory=ModelOptions)
    name: str = "large"
    integrator: str = "fast"
    #: capabilities (:class:`~flexarm.dynamics.protocol.Model`): the links deform; the
    #: rigid closed forms do not apply
    deforms: ClassVar[bool] = True
    closed_form: ClassVar[bool] = False

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise ConfigError("integrator", self.integrator,
                              "must be one of " + ", ".join(sorted(INTEGRATORS)))

    @property
    def large(self) -> bool:
        return self.name == "large"

    def chain(self, arm: Arm, elements: int | None = None) -> Chain:
        """The kernel arrays of ``arm`` under this model's options."""
        return build_chain(arm, self.options, self.large, elements)

    # -- statics -----------------------------------------------------------------
    def static_state(self, arm: Arm, q_joint, chain: Chain | None = None) -> tuple[np.ndarray,
                                                                                    int]:
        """Static equilibrium under gravity with the joints held at ``q_joint``.

        Returns the flexible coordinates q_f (n_f,) and the Newton iterations.
        """
        ch = self.chain(arm) if chain is None else chain
        q = np.zeros(ch.n)
        q[: ch.m] = np.asarray(q_joint, dtype=float)
        it = integrate.static_equilibrium(q, *ch.args(), self.options.newton_tol, MAX_STATIC)
        if it < 0:
            raise SimulationError("static equilibrium: Newton iteration did not converge", 0.0)
        return q[ch.m:].copy(), int(it)

    def _initial(self, arm, ch, q_joint):
        if self.options.initial == "static":
            return self.static_state(arm, q_joint, ch)
        return np.zeros(ch.nf), 0

    def damping_matrix(self, ch):
        """K_0: the linear stiffness of the flexible coordinates at q_f = 0, (n_f, n_f)."""
        lin = Chain(**{**ch.__dict__, "flags": ch.flags * np.array([1, 1, 0, 1])})
        _, K, _ = lin.elastic(np.zeros(ch.n))
        return np.ascontiguousarray(K[ch.m:, ch.m:])

    _damping_matrix = damping_matrix          # the older private name

    def stiffness_damping(self, arm, q_joint) -> float:
        """Effective beta, s: ``model.damping_stiffness``, or the value that gives the
        first locked-joint mode at ``q_joint`` the damping ratio ``model.damping_ratio``
        (:mod:`flexarm.dynamics.modal`)."""
        o = self.options
        if o.damping_ratio > 0.0:
            from flexarm.dynamics.modal import stiffness_damping_for_ratio

            return stiffness_damping_for_ratio(self, arm, q_joint, o.damping_ratio)
        return o.damping_stiffness

    def _damping(self, ch, beta):
        if beta > 0.0:
            return self.damping_matrix(ch)
        return np.zeros((ch.nf, ch.nf))

    # -- protocol ----------------------------------------------------------------
    def prescribed(self, arm: Arm, traj: Trajectory) -> Response:
        """Prescribed joint motion (planning case): flexible response and torques (eq. 5.2)."""
        if arm.joints.elastic:
            raise ConfigError("joints.stiffness", list(arm.joints.stiffness),
                              "elastic joints are implemented for rigid links only (model.kind "
                              "= 'rigid'); flexible links on elastic joints are not done yet")
        ch = self.chain(arm)
        t = np.ascontiguousarray(traj.t, dtype=float)
        th = np.ascontiguousarray(traj.q, dtype=float)
        dth = np.ascontiguousarray(traj.dq, dtype=float)
        ddth = np.ascontiguousarray(traj.ddq, dtype=float)
        _check_samples(t, th, ch.m)
        steps = integrate.check_steps(t, self.options.time_step)
        qf0, nstat = self._initial(arm, ch, th[0])
        N = len(t)
        out = _outputs(N, ch)
        o = self.options
        beta = self.stiffness_damping(arm, th[0])
        K0 = self._damping(ch, beta)
        x0 = np.concatenate([th[0], qf0])
        v0 = np.concatenate([dth[0], np.zeros(ch.nf)])
        a0 = _initial_accelerations(ch, x0, v0, ddth[0], None, K0, o,
                                    _first_step(t, o.time_step), beta)
        integrate.run_loop(INTEGRATORS[self.integrator], t, th, dth, ddth, qf0, v0[ch.m:],
                           a0[ch.m:], o.time_step, *ch.args(), o.damping_mass,
                           beta, K0, RHO_INF, o.newton_tol, MAX_NEWTON, *out,
                           work=steps * ch.n**2)
        resp = self._response(arm, ch, t, out, None, nstat, qf0)
        if not arm.joints.has_friction:
            return resp
        from dataclasses import replace

        from flexarm.dynamics.friction import with_friction

        # the motor torque: the joint rows of eq. (5.2) plus the joint friction
        return replace(resp, tau=with_friction(arm.joints, resp.dq, resp.tau))

    def open_loop(self, arm: Arm, t, tau, q0, dq0=None) -> Response:
        """Joints driven by torques tau (N, m) at times t (N,), linear in between."""
        from flexarm.dynamics.friction import refuse_open_loop

        refuse_open_loop(arm)
        ch = self.chain(arm)
        t = np.ascontiguousarray(t, dtype=float)
        tau = np.ascontiguousarray(tau, dtype=float)
        _check_samples(t, tau, ch.m)
        steps = integrate.check_steps(t, self.options.time_step)
        q0 = np.asarray(q0, dtype=float)
        dq0 = np.zeros(ch.m) if dq0 is None else np.asarray(dq0, dtype=float)
        if q0.shape != (ch.m,) or dq0.shape != (ch.m,):
            raise ConfigError("q0", q0.tolist(), f"must have {ch.m} joint angles")
        qf0, nstat = self._initial(arm, ch, q0)
        x0 = np.concatenate([q0, qf0])
        v0 = np.concatenate([dq0, np.zeros(ch.nf)])
        N = len(t)
        out = _outputs(N, ch)
        o = self.options
        beta = self.stiffness_damping(arm, q0)
        K0 = self._damping(ch, beta)
        a0 = _initial_accelerations(ch, x0, v0, None, tau[0], K0, o,
                                    _first_step(t, o.time_step), beta)
        integrate.run_loop(integrate.open_loop_loop, t, tau, x0, v0, a0, o.time_step,
                           *ch.args(), o.damping_mass, beta, K0,
                           RHO_INF, o.newton_tol, MAX_NEWTON, *out, work=steps * ch.n**2)
        return self._response(arm, ch, t, out, tau, nstat, qf0)

    def _response(self, arm, ch, t, out, tau_in, nstat, qf0) -> Response:
        Q, V, A, TAU, TIP, EN, stats = out
        status = int(stats[0])
        if status != 0:
            raise SimulationError(f"{self.name} model: {_STATUS.get(status, 'failure')}",
                                  stats[1])
        m = ch.m
        q = Q[:, :m]
        tau = TAU if tau_in is None else tau_in
        energy = {"kinetic": EN[:, 0], "strain": EN[:, 1], "gravity": EN[:, 2]}
        o = self.options
        if o.damping_mass > 0 or o.damping_stiffness > 0 or o.damping_ratio > 0:
            energy["dissipated"] = EN[:, 3]
        defl = Q[:, ch.tip_w_index]
        rigid_tip = kinematics.forward(arm.lengths, q)
        info = {
            "model": self.name,
            "elements": tuple(int(e) for e in ch.ne),
            "n_flexible": ch.nf,
            "kinematics": self.options.kinematics,
            "rotary_inertia": self.options.rotary_inertia,
            "shear": self.options.shear,
            "initial": self.options.initial,
            "integrator": f"generalized-alpha (rho_inf = {RHO_INF})"
                          + (f", {self.integrator}" if tau_in is None else ""),
            "time_step": self.options.time_step,
            "steps": int(stats[2]),
            "newton_iterations": int(stats[3]),
            "newton_max": int(stats[4]),
            "factorizations": int(stats[5]),
            "static_iterations": nstat,
            "initial_deflection": qf0[ch.tip_w_index - m].copy(),
            "initial_tip_offset": float(np.hypot(*(TIP[0] - rigid_tip[0]))),
        }
        if tau_in is not None:
            info["residual_torque"] = TAU
        return Response(t=t, q=q.copy(), dq=V[:, :m].copy(), ddq=A[:, :m].copy(), tau=tau,
                        tip=TIP, rigid_tip=rigid_tip, deflection=defl, qf=Q[:, m:].copy(),
                        energy=energy, info=info)


def _initial_accelerations(ch, q, v, ddth, tau, K0, o, h0, beta):
    """Accelerations at t = 0 from eq. (5.2), regularized by the first step.

    M is singular without rotary inertia (psi carry no mass) and nearly
    singular in the direction "rotate link i's frame, counter-deform its w
    linearly" (a rigid rotation that the linear w field also represents).
    Those directions are stiff, not inertial: solving with the integrator's
    own iteration matrix ``M + beta' K`` of the first step (length h0) leaves
    them quasi-static while the massive ones get M^-1 (rhs) to O(beta' K / M).
    At rest in static equilibrium every acceleration is zero, exactly.
    """
    m = ch.m
    am, af, gam, bet = integrate.alpha_parameters(RHO_INF)
    bp = h0 * h0 * bet * (1.0 - af) / (1.0 - am)
    M, h, _ = ch.inertia(q, v)
    f, K, _ = ch.elastic(q)
    r = h + f
    r[m:] += (o.damping_mass * M[m:, m:] + beta * K0) @ v[m:]
    S = M + bp * K
    acc = np.zeros(ch.n)
    if ddth is not None:
        acc[:m] = ddth
        acc[m:] = np.linalg.solve(S[m:, m:], -(r[m:] + M[m:, :m] @ ddth))
    else:
        r[:m] -= tau
        acc[:] = np.linalg.solve(S, -r)
    return acc


def _first_step(t, dt):
    d = t[1] - t[0]
    return d / max(1, int(np.ceil(d / dt - 1e-9)))


def _check_samples(t, x, m):
    if t.ndim != 1 or len(t) < 2 or not np.all(np.diff(t) > 0):
        raise ConfigError("t", f"array of shape {t.shape}", "must be >= 2 increasing times")
    if x.shape != (len(t), m):
        raise ConfigError("trajectory", f"array of shape {x.shape}",
                          f"must have shape ({len(t)}, {m})")
    if not np.all(np.isfinite(x)):
        raise ConfigError("trajectory", "non-finite values", "must be finite")


def _outputs(N, ch):
    n = ch.n
    return (np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, ch.m)),
            np.zeros((N, 2)), np.zeros((N, 4)), np.zeros(6))


@dataclass(frozen=True)
class SmallModel(FlexibleModel):
    """Small deformation: linear Timoshenko strain on the nonlinear chain kinematics."""

    name: str = "small"


@dataclass(frozen=True)
class LargeModel(FlexibleModel):
    """Large deformation: Green strains of eq. (2.2)."""

    name: str = "large"


register_model("small", SmallModel)
register_model("large", LargeModel)
