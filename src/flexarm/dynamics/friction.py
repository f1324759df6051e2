"""Joint friction in the motor torque: viscous plus smoothed Coulomb (issue 24, item 4).

The motor of joint i supplies the link-side torque of the dynamics plus its friction,

.. math:: \\tau_{m,i} = \\tau_i + b_i \\dot q_i + \\tau_{c,i} \\tanh(\\dot q_i / w),

with b the viscous coefficient (``joints.viscous``, N m s/rad), tau_c the Coulomb
friction (``joints.coulomb``, N m) and w the smoothing width (``joints.coulomb_width``,
rad/s, default 0.01). The tanh is continuous and odd, so every torque margin stays a
continuous function of the design vector and the friction of a joint at rest is 0;
|tanh(x)| is within 1 % of 1 for |x| >= 2.65.
"""

from __future__ import annotations

import numpy as np

from flexarm.arm import Joints

__all__ = ["friction_torque", "refuse_open_loop", "with_friction"]


def friction_torque(joints: Joints, dq: np.ndarray) -> np.ndarray | None:
    """Friction torque of every joint, same shape as ``dq`` (..., m), N m.

    Parameters
    ----------
    joints : Joints
    dq : array, shape (..., m)
        Joint rates, rad/s.

    Returns
    -------
    array, shape (..., m), or None
        None when the joints have no friction (nothing to add).
    """
    if not joints.has_friction:
        return None
    dq = np.asarray(dq, dtype=float)
    m = dq.shape[-1]
    out = np.zeros_like(dq)
    if joints.viscous is not None:
        out = out + np.asarray(joints.viscous, float)[:m] * dq
    if joints.coulomb is not None:
        out = out + np.asarray(joints.coulomb, float)[:m] * np.tanh(dq / joints.coulomb_width)
    return out


def with_friction(joints: Joints, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``tau`` plus :func:`friction_torque` (``tau`` itself without friction)."""
    f = friction_torque(joints, dq)
    return tau if f is None else np.asarray(tau, float) + f


def refuse_open_loop(arm) -> None:
    """Raise ConfigError for an open-loop replay of an arm with joint friction (the
    replayed torques would have to overcome the friction inside the integrator, which
    is not modelled yet)."""
    if arm.joints.has_friction:
        from flexarm.errors import ConfigError

        raise ConfigError("joints.viscous/coulomb", "set", "an open-loop replay (--torques) "
                          "does not model joint friction yet; remove the friction or "
                          "simulate a prescribed profile")
