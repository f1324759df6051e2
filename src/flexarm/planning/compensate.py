"""Static deflection compensation of the rest poses (``task.compensate = "static"``).

The flexible arm held at rest at joint angles theta sags under gravity and the
payload: its deformed tip X_s(theta) is not the rigid tip of eq. (5.3). With
compensation the start and goal joint angles are the solutions of

.. math:: X_s(\\theta) = X_{\\text{point}},

found by a Newton iteration that uses the rigid Jacobian J(theta) of
:func:`flexarm.kinematics.jacobian` as the iteration matrix (the static
deflection changes slowly with theta, so the iteration contracts quickly)
and stops when the deformed tip is within ``tol`` of the point. The elbow
branch is that of the uncompensated inverse kinematics, which seeds the
iteration. The rigid model needs no compensation.
"""

from __future__ import annotations

import numpy as np

from flexarm import kinematics
from flexarm.errors import InfeasibleTaskError, SimulationError

__all__ = ["compensated_pose", "static_tip"]


def static_tip(model, arm, q_joint) -> np.ndarray:
    """Deformed tip (x, z) of the arm held at rest at ``q_joint`` (static equilibrium), m.

    Parameters
    ----------
    model : FlexibleModel
    arm : Arm
    q_joint : array, shape (m,)

    Returns
    -------
    array, shape (2,)
    """
    ch = model.chain(arm)
    qf, _ = model.static_state(arm, q_joint, ch)
    q = np.concatenate([np.asarray(q_joint, dtype=float), qf])
    _, _, out = ch.inertia(q, np.zeros(ch.n))
    return out[:2].copy()


def compensated_pose(model, arm, point, q_seed, *, tol: float = 1e-9,
                     maxiter: int = 50) -> tuple[np.ndarray, dict]:
    """Joint angles whose statically deflected tip is at ``point``.

    Parameters
    ----------
    model : Model
        Any model; a rigid model returns ``q_seed`` unchanged.
    arm : Arm
        With its payload (the sag depends on it).
    point : array, shape (2,)
        Target end-effector point, m.
    q_seed : array, shape (m,)
        Uncompensated inverse kinematics of ``point`` (selects the branch).
    tol : float
        Accepted tip error, m.

    Returns
    -------
    q : array, shape (m,)
    info : dict
        ``iterations``, ``tip_error`` (m), ``correction`` (q - q_seed, rad).

    Raises
    ------
    InfeasibleTaskError
        If the iteration does not reach ``tol`` (the point is out of reach of the
        sagging arm, or the static equilibrium fails).
    """
    point = np.asarray(point, dtype=float)
    q = np.asarray(q_seed, dtype=float).copy()
    if not model.deforms:
        return q, {"iterations": 0, "tip_error": 0.0, "correction": np.zeros_like(q)}
    lengths = arm.lengths
    err = np.inf
    for it in range(1, maxiter + 1):
        try:
            r = static_tip(model, arm, q) - point
        except SimulationError as exc:
            raise InfeasibleTaskError(f"static deflection compensation: {exc}") from None
        err = float(np.hypot(*r))
        if err <= tol:
            return q, {"iterations": it - 1, "tip_error": err, "correction": q - q_seed}
        J = kinematics.jacobian(lengths, q)
        dq = np.linalg.lstsq(J, -r, rcond=None)[0]
        q = q + dq
    raise InfeasibleTaskError(
        f"static deflection compensation did not converge: tip error {err:.3g} m after "
        f"{maxiter} iterations (the point may be out of reach of the sagging arm)")
