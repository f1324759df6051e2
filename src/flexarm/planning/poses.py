"""The poses of a task: the start and goal joint angles and each joint's range of motion.

The one home of :func:`joint_endpoints` (the inverse kinematics of the task's start
and goal points on its elbow branch) and :func:`control_ranges` (the absolute box of
a profile's joint motion). Below the margins (:mod:`.constraints`), the motion
(:mod:`.motion`) and the problems (:mod:`.base`), which all import it; it imports
only :mod:`flexarm.kinematics`. The statically compensated poses of a flexible arm
are :func:`.compensate.compensated_pose` (they need a model).
"""

from __future__ import annotations

import numpy as np

from flexarm import kinematics
from flexarm.arm import Scenario

__all__ = ["control_ranges", "joint_endpoints"]


def joint_endpoints(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal joint angles from the task's points and elbow branch."""
    lengths = scenario.arm.lengths
    q0 = kinematics.inverse(lengths, scenario.task.start, scenario.task.elbow)
    q1 = kinematics.inverse(lengths, scenario.task.goal, scenario.task.elbow, seed=None
                            if len(lengths) == 2 else q0)
    return np.asarray(q0, float), np.asarray(q1, float)


def control_ranges(scenario: Scenario, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Absolute range of each joint's motion for a profile's box, rad.

    ``limits.position`` where given, intersected for the inner joints (2..m) with
    the singularity band of the start, ``(k pi + s, (k + 1) pi - s)`` with
    ``k = floor(q0_j / pi)`` and s = ``task.singularity_margin`` (s > 0 only: with
    s = 0 a motion may pass a singular configuration). -inf / +inf where a joint
    has no limit on that side.

    Parameters
    ----------
    scenario : Scenario
    q0 : array, shape (m,)
        Start joint angles.

    Returns
    -------
    lower, upper : arrays, shape (m,)
    """
    q0 = np.asarray(q0, dtype=float)
    m = q0.size
    lo, hi = np.full(m, -np.inf), np.full(m, np.inf)
    if scenario.arm.limits.position is not None:
        lo, hi = (np.array(a, dtype=float) for a in np.array(scenario.arm.limits.position).T)
    s = float(scenario.task.singularity_margin)
    if m >= 2 and s > 0:
        band_lo, band_hi = kinematics.singularity_band(q0, s)
        lo[1:] = np.maximum(lo[1:], band_lo)
        hi[1:] = np.minimum(hi[1:], band_hi)
    bad = lo >= hi
    if np.any(bad):         # a position range outside the band: the band alone (infeasible
        lo[bad] = -np.inf   # either way; the margins say so)
        hi[bad] = np.inf
    return lo, hi
