"""The motion of one design on one model: rest poses, the trajectory with its hold, the
hold's metrics (issue 22 part 2).

One implementation shared by the planning problems
(:class:`~.base.PlanningProblem`: ``poses``, ``trajectory``, ``hold``) and
:func:`flexarm.simulation.simulate`, so that a planned design and its simulation
are posed, sampled and held alike:

* :func:`rest_poses`: the start and goal joint angles; with
  ``task.compensate = "static"`` on a model whose links deform, the poses whose
  statically deflected tip is on the task's points
  (:func:`~.compensate.compensated_pose`);
* :func:`hold_spacing` and :func:`motion_trajectory`: the profile on the simulation
  grid (:func:`~.constraints.simulation_grid`: every blend sampled) times T, then
  the hold [T, T + S] (joints at rest at the goal) on a model whose links deform;
* :func:`hold_of`: the residual amplitude and settling time over the hold
  (:func:`~.settle.hold_metrics`; :func:`~.settle.rigid_hold` for rigid links,
  nothing simulated).

The rest poses' holding torques are :func:`~.constraints.rest_holding_torques` and
the margins :func:`~.constraints.motion_margins`, shared the same way.
"""

from __future__ import annotations

import numpy as np

from flexarm.arm import Arm, Task
from flexarm.dynamics.protocol import Trajectory

from .constraints import simulation_grid
from .settle import HoldMetrics, hold_metrics, hold_trajectory, rigid_hold

__all__ = ["hold_of", "hold_spacing", "motion_trajectory", "rest_poses"]


def rest_poses(model, arm: Arm, task: Task, q0: np.ndarray, q1: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, dict | None]:
    """Start and goal joint angles of the motion (rad, shapes (m,)).

    Parameters
    ----------
    model : Model
        Its capability ``deforms`` decides whether the poses are compensated.
    arm : Arm
        With the payload the poses are compensated for.
    task : Task
    q0, q1 : arrays, shape (m,)
        The inverse kinematics of the task's points (:func:`~.poses.joint_endpoints`).

    Returns
    -------
    qa, qb : arrays, shape (m,)
        ``q0, q1`` unless ``task.compensate = "static"`` and ``model.deforms``; then
        the compensated poses.
    compensation : dict or None
        ``q_start``, ``q_goal``, ``correction_start``, ``correction_goal`` (rad) and
        ``tip_error_start``, ``tip_error_goal`` (m) of the compensated poses; None if
        not compensated.

    Raises
    ------
    InfeasibleTaskError
        The compensation does not converge (a point out of reach of the sagging arm).
    """
    if task.compensate != "static" or not model.deforms:
        return q0, q1, None
    from .compensate import compensated_pose

    qa, ia = compensated_pose(model, arm, task.start, q0)
    qb, ib = compensated_pose(model, arm, task.goal, q1)
    return qa, qb, {"q_start": qa.tolist(), "q_goal": qb.tolist(),
                    "correction_start": ia["correction"].tolist(),
                    "correction_goal": ib["correction"].tolist(),
                    "tip_error_start": ia["tip_error"], "tip_error_goal": ib["tip_error"]}


def hold_spacing(T: float, zeta_step: float, time_step: float) -> float:
    """Sample spacing of the simulated hold after T, s.

    The uniform grid's spacing ``T * zeta_step``, but not below the model's time
    step: the integrator steps to every output sample, and a hold sampled finer than
    the step would cost steps without adding accuracy (bench/bench_settle.py).
    """
    return max(float(T) * float(zeta_step), float(time_step))


def motion_trajectory(profile, x: np.ndarray, q0: np.ndarray, q1: np.ndarray, T: float,
                      uniform: np.ndarray | None, per_piece: int, settle_time: float = 0.0,
                      spacing: float | None = None) -> tuple[Trajectory, np.ndarray]:
    """One design's trajectory over [0, T], plus the hold [T, T + S] if S > 0.

    Parameters
    ----------
    profile : Profile
    x : array, shape (n_params,)
    q0, q1 : arrays, shape (m,)
        Rest poses (:func:`rest_poses`).
    T : float
        Transfer time, s.
    uniform : array, shape (N,), or None
        Uniform grid in zeta joined with the adapted grid (None: the adapted grid
        alone, enough for a model that does not integrate).
    per_piece : int
        Samples between consecutive break points of the adapted grid.
    settle_time : float
        S, s (0: no hold; the rigid links' hold is never simulated).
    spacing : float, optional
        Hold sample spacing (:func:`hold_spacing`).

    Returns
    -------
    trajectory : Trajectory
    phase : array of str, shape (N_total,)
        "move" for t <= T, "hold" after.
    """
    pp = profile.pieces(np.atleast_2d(x), q0, q1)
    z = simulation_grid(pp, 0, uniform, per_piece)
    q, dq, ddq = pp.evaluate(z[None])
    T = float(T)
    traj = Trajectory(t=z * T, q=q[0], dq=dq[0] / T, ddq=ddq[0] / T**2)
    if settle_time > 0:
        return hold_trajectory(traj, settle_time, spacing=spacing)
    return traj, np.full(traj.t.size, "move")


def hold_of(resp, T: float, task: Task, deforms: bool) -> HoldMetrics | None:
    """:class:`~.settle.HoldMetrics` of a response over [T, T + S] (None if S = 0, or
    no response of a model whose links deform).

    Rigid links settle trivially (:func:`~.settle.rigid_hold`, nothing simulated).
    """
    if task.settle_time <= 0:
        return None
    if not deforms:
        return rigid_hold(task.settle_band, task.settle_time)
    if resp is None:
        return None
    return hold_metrics(resp.t, resp.tip, task.goal, T, task.settle_band, task.settle_time)
