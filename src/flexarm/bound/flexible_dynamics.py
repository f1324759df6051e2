"""The flexible chain's equations as CasADi expressions, from the simulator's own kernels.

One model definition (issue 21, part 3): the element and chain equations exist once, as the
numba kernels :func:`flexarm.dynamics._kernels.chain_forces` (``M(q) qdd + h(q, qd)``, the
deformed tip) and :func:`flexarm.dynamics._kernels.chain_elastic_fast` (the elastic forces
of :func:`flexarm.dynamics.beam.element_terms_reduced`). They are written in scalar Python
that numba compiles; here the *same* Python functions (their ``py_func``, the source numba
compiled) are executed with CasADi ``SX`` scalars in object arrays, with ``math.cos`` and
``math.sin`` bound to CasADi's. The result is an exact expression graph of eq. (5.2) whose
derivatives of any order CasADi computes by automatic differentiation: no hand-written
second copy of the element equations, no finite differences. The numeric values agree with
the compiled kernels to rounding (``tests/bound/test_flexible_dynamics.py``).

:func:`step_functions` builds the functions of one generalized-alpha step of the
prescribed-motion integrator (:func:`flexarm.dynamics.integrate.prescribed_loop`): the
residual of the flexible rows of eq. (5.2),

.. math:: R_f = [M(q) \\ddot q + h(q, \\dot q)]_f + f_f(q_f) + \\alpha [M(q) y]_f
          + \\beta K_0 \\dot q_f, \\qquad y = [0; \\dot q_f],

the joint torques ``tau = [M(q) qdd + h(q, qd)]_r`` (joint rows, eq. 5.2; the elastic
forces have no joint rows) and the deformed tip, at the state of the step.
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass

import casadi as ca
import numpy as np

from flexarm.dynamics import _kernels, beam
from flexarm.dynamics.flexible import Chain

__all__ = ["StepFunctions", "numeric_step", "step_functions", "symbolic_kernel"]


class _CasadiMath:
    """The part of :mod:`math` the kernels call, on CasADi scalars (and floats)."""

    cos = staticmethod(ca.cos)
    sin = staticmethod(ca.sin)
    sqrt = staticmethod(ca.sqrt)
    isfinite = staticmethod(math.isfinite)


def symbolic_kernel(kernel, **replace) -> types.FunctionType:
    """The Python source of a numba kernel, with ``math`` bound to CasADi's functions.

    Parameters
    ----------
    kernel : numba dispatcher
        A kernel of :mod:`flexarm.dynamics._kernels` or :mod:`flexarm.dynamics.beam`.
    **replace
        Further names of its module to rebind (the kernels it calls).

    Returns
    -------
    function
        The same code object as ``kernel.py_func`` over a copy of its globals.
    """
    py = kernel.py_func
    glob = dict(py.__globals__)
    glob["math"] = _CasadiMath
    glob.update(replace)
    return types.FunctionType(py.__code__, glob, py.__name__, py.__defaults__, py.__closure__)


_element = symbolic_kernel(beam.element_terms_reduced)
_elastic = symbolic_kernel(_kernels.chain_elastic_fast, element_terms_reduced=_element)
_forces = symbolic_kernel(_kernels.chain_forces)


def _obj(x) -> np.ndarray:
    """A CasADi column vector as an object array of its scalar entries."""
    return np.array([x[i] for i in range(x.shape[0])], dtype=object)


def chain_terms(ch: Chain, q, dq, ddq, y, mass):
    """``M qdd + h``, ``M y``, elastic forces and the deformed tip as CasADi expressions.

    Parameters
    ----------
    ch : Chain
        Kernel arrays of the arm (its payload mass is replaced by ``mass``).
    q, dq, ddq : SX, shape (n, 1)
    y : SX of shape (n, 1), or None
        The vector multiplied by M (mass-proportional damping), None to skip.
    mass : SX or float
        Tip mass, kg.

    Returns
    -------
    F, FY, fel : lists of n SX
        Inertia + gravity forces, ``M y`` (zeros without y), elastic forces.
    tip : (SX, SX)
        Deformed tip (x, z), m.
    """
    n = ch.n
    obj = np.zeros(n, dtype=object)
    F, FY, fel = obj.copy(), obj.copy(), obj.copy()
    Jrx, Jrz, isphi = obj.copy(), obj.copy(), obj.copy()
    cols = np.zeros(n, dtype=np.int64)
    out = np.zeros(4, dtype=object)
    sc = np.array([mass, float(ch.sc[1]), float(ch.sc[2])], dtype=object)
    yy = np.zeros(0, dtype=object) if y is None else _obj(y)
    _forces(_obj(q), _obj(dq), _obj(ddq), yy, ch.lk, ch.ne, ch.off, ch.rhoA, ch.rhoI, sc,
            ch.flags, F, FY, Jrx, Jrz, isphi, cols, out, 0)
    _elastic(_obj(q), ch.lk, ch.ne, ch.off, ch.EA, ch.EI, ch.kGA, ch.flags, fel,
             np.zeros((n, n)), 0, np.zeros(4), np.zeros((4, 4)))
    return list(F), list(FY), list(fel), (out[0], out[1])


@dataclass(frozen=True)
class StepFunctions:
    """CasADi functions of one step of the flexible chain (prescribed joints).

    Attributes
    ----------
    step : casadi.Function
        ``(qf, vf, af, qr, vr, ar, mass) -> (R_f, tau, tip)``: qf, vf, af (n_f) flexible
        coordinates, rates, accelerations; qr, vr, ar (m) the prescribed joint motion;
        R_f (n_f) the residual of the flexible rows (module docstring), tau (m) the joint
        torques, tip (2) the deformed tip.
    start : casadi.Function
        ``(qf, af, qr, mass, bp) -> (R0, tau, tip)``: at rest with zero joint
        acceleration, the initial-acceleration equation of the simulator
        (``flexible._initial_accelerations``), ``R0 = [M qdd + h]_f + f_f + bp K_ff af``
        with ``qdd = [0; af]`` and ``K_ff af`` the directional derivative of f_f.
    static : casadi.Function
        ``(qf, qr, mass) -> (R_s, tau)``: static equilibrium residual ``h_f + f_f`` at
        rest and the holding torques.
    m, nf : int
    """

    step: ca.Function
    start: ca.Function
    static: ca.Function
    m: int
    nf: int


def step_functions(ch: Chain, damping_mass: float, beta: float, K0: np.ndarray
                   ) -> StepFunctions:
    """Build :class:`StepFunctions` for a chain and its Rayleigh damping.

    Parameters
    ----------
    ch : Chain
    damping_mass : float
        alpha, 1/s (``model.damping_mass``).
    beta : float
        Stiffness-proportional coefficient, s (``FlexibleModel.stiffness_damping``).
    K0 : array, shape (n_f, n_f)
        Linear stiffness at q_f = 0 (zeros when beta = 0).
    """
    m, nf = ch.m, ch.nf
    qf, vf, af = (ca.SX.sym(s, nf) for s in ("qf", "vf", "af"))
    qr, vr, ar = (ca.SX.sym(s, m) for s in ("qr", "vr", "ar"))
    mass = ca.SX.sym("mass")
    bp = ca.SX.sym("bp")
    q = ca.vertcat(qr, qf)
    y = ca.vertcat(ca.SX.zeros(m), vf) if damping_mass != 0.0 else None
    F, FY, fel, tip = chain_terms(ch, q, ca.vertcat(vr, vf), ca.vertcat(ar, af), y, mass)
    R = ca.vertcat(*[F[m + a] + fel[m + a] for a in range(nf)])
    if damping_mass != 0.0:
        R = R + damping_mass * ca.vertcat(*FY[m:])
    if beta != 0.0:
        R = R + beta * ca.mtimes(ca.DM(K0), vf)
    tau = ca.vertcat(*F[:m])
    tipv = ca.vertcat(*tip)
    step = ca.Function("flex_step", [qf, vf, af, qr, vr, ar, mass], [R, tau, tipv],
                       ["qf", "vf", "af", "qr", "vr", "ar", "mass"], ["R", "tau", "tip"])
    z = ca.SX.zeros(m)
    F0, _, fel0, tip0 = chain_terms(ch, q, ca.SX.zeros(m + nf), ca.vertcat(z, af), None, mass)
    felf = ca.vertcat(*fel0[m:])
    R0 = ca.vertcat(*[F0[m + a] for a in range(nf)]) + felf + bp * ca.jtimes(felf, qf, af)
    start = ca.Function("flex_start", [qf, af, qr, mass, bp],
                        [R0, ca.vertcat(*F0[:m]), ca.vertcat(*tip0)],
                        ["qf", "af", "qr", "mass", "bp"], ["R0", "tau", "tip"])
    Fs, _, fels, _ = chain_terms(ch, q, ca.SX.zeros(m + nf), ca.SX.zeros(m + nf), None, mass)
    Rs = ca.vertcat(*[Fs[m + a] + fels[m + a] for a in range(nf)])
    static = ca.Function("flex_static", [qf, qr, mass], [Rs, ca.vertcat(*Fs[:m])],
                         ["qf", "qr", "mass"], ["R", "tau"])
    return StepFunctions(step=step, start=start, static=static, m=m, nf=nf)


def numeric_step(ch: Chain, qf, vf, af, qr, vr, ar, damping_mass: float, beta: float,
                 K0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The residual, torques and tip of one step with the compiled kernels, as the
    simulator's loop forms them (:func:`flexarm.dynamics.integrate.prescribed_loop`).

    The reference of the residual-equality test; the payload mass is the chain's.

    Returns
    -------
    R_f : array (n_f,), tau : array (m,), tip : array (2,)
    """
    m, n = ch.m, ch.n
    q = np.concatenate([qr, qf]).astype(float)
    v = np.concatenate([vr, vf]).astype(float)
    acc = np.concatenate([ar, af]).astype(float)
    y = np.zeros(n) if damping_mass != 0.0 else np.zeros(0)
    if damping_mass != 0.0:
        y[m:] = vf
    F, FY = np.zeros(n), np.zeros(n)
    work = (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64))
    out = np.zeros(4)
    _kernels.chain_forces(q, v, acc, y, *ch.args()[:5], ch.sc, ch.flags, F, FY, *work, out, 0)
    fel = np.zeros(n)
    _kernels.chain_elastic_fast(q, ch.lk, ch.ne, ch.off, ch.EA, ch.EI, ch.kGA, ch.flags, fel,
                                np.zeros((n, n)), 0, np.zeros(4), np.zeros((4, 4)))
    R = F[m:] + fel[m:]
    if damping_mass != 0.0:
        R = R + damping_mass * FY[m:]
    if beta != 0.0:
        R = R + beta * (K0 @ np.asarray(vf, float))
    return R, F[:m].copy(), out[:2].copy()
