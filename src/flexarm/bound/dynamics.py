"""CasADi expression of the planar m-link rigid inverse dynamics (eq. 3.1, rigid).

The same recursive Newton-Euler algorithm as :func:`flexarm.dynamics.rigid.inverse_dynamics`
(uniform slender links, point payload of mass ``m_tip`` with rotary inertia ``I_tip`` at the
tip, gravity along -Z), written once with CasADi operations so that IPOPT gets exact
derivatives. The payload mass and inertia are inputs (a decision variable of the DLCC bound).
"""

from __future__ import annotations

import casadi as ca

from flexarm.arm import Arm

__all__ = ["inverse_dynamics_function"]


def _perp(v):
    return ca.vertcat(-v[1], v[0])


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def inverse_dynamics_function(arm: Arm) -> ca.Function:
    """CasADi function ``tau = f(q, dq, ddq, m_tip, I_tip)`` of one sample.

    .. math:: \\tau = M(q) \\ddot q + C(q, \\dot q) + Q(q)   \\quad (eq. 3.1, w = 0)

    Parameters
    ----------
    arm : Arm
        Link lengths and masses and gravity are taken from it; the payload is an input.

    Returns
    -------
    casadi.Function
        Inputs ``q, dq, ddq`` (m x 1), ``m_tip``, ``I_tip`` (1 x 1); output ``tau`` (m x 1).
        Use ``.map(N)`` for N samples (inputs m x N, payload 1 x 1 broadcast).
    """
    m = arm.n_links
    lengths = [float(v) for v in arm.lengths]
    masses = [float(v) for v in arm.masses]
    q = ca.SX.sym("q", m)
    dq = ca.SX.sym("dq", m)
    ddq = ca.SX.sym("ddq", m)
    mt = ca.SX.sym("m_tip")
    it = ca.SX.sym("I_tip")
    phi = ca.cumsum(q)
    om = ca.cumsum(dq)
    al = ca.cumsum(ddq)
    a = ca.vertcat(0.0, float(arm.gravity))     # gravity as a base acceleration +g z
    a_com = []
    r_list = []
    for i in range(m):
        r = lengths[i] * ca.vertcat(ca.cos(phi[i]), ca.sin(phi[i]))
        r_list.append(r)
        a_com.append(a + al[i] * _perp(0.5 * r) - om[i] ** 2 * 0.5 * r)
        a = a + al[i] * _perp(r) - om[i] ** 2 * r
    f = mt * a                                  # force on the payload
    n = it * al[m - 1]                          # moment about the tip
    tau = [None] * m
    for i in reversed(range(m)):
        r = r_list[i]
        fi = masses[i] * a_com[i]
        n = n + masses[i] * lengths[i] ** 2 / 12.0 * al[i] + _cross(0.5 * r, fi) + _cross(r, f)
        f = f + fi
        tau[i] = n
    return ca.Function("rigid_id", [q, dq, ddq, mt, it], [ca.vertcat(*tau)],
                       ["q", "dq", "ddq", "m_tip", "I_tip"], ["tau"])
