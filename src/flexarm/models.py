"""The dynamics-model protocol shared by the rigid, small and large models.

Planning code calls models only through this protocol:

* :meth:`Model.prescribed` — the joint angles follow a given trajectory (the
  planning case); the model returns the joint torques (joint rows of eq. 5.2),
  the flexible response and the deformed tip path.
* :meth:`Model.open_loop` — the joints are driven by given torques.

Both return a :class:`Response`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from flexarm import kinematics
from flexarm.arm import Arm, ModelOptions
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError

__all__ = [
    "MODELS",
    "Model",
    "Response",
    "RigidModel",
    "Trajectory",
    "get_model",
    "register_model",
]


@dataclass(frozen=True)
class Trajectory:
    """Joint motion sampled in time.

    Attributes
    ----------
    t : array, shape (N,)
        Times, s, increasing, t[0] = 0.
    q, dq, ddq : arrays, shape (N, m)
        Joint angles (rad), rates (rad/s), accelerations (rad/s^2).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray

    @classmethod
    def from_profile(cls, profile, x: np.ndarray, q0: np.ndarray, q1: np.ndarray,
                     duration: float, n: int) -> Trajectory:
        """Sample one design vector of a profile family at n points over [0, T]."""
        zeta = np.linspace(0.0, 1.0, n)
        q, dq, ddq = profile.evaluate(np.atleast_2d(x), zeta, q0, q1)
        return cls(t=zeta * duration, q=q[0], dq=dq[0] / duration, ddq=ddq[0] / duration**2)


@dataclass(frozen=True)
class Response:
    """What a model returns for one motion.

    Attributes
    ----------
    t : array, shape (N,)
    q, dq, ddq : arrays, shape (N, m)
        Joint motion (prescribed, or simulated under torques).
    tau : array, shape (N, m)
        Joint torques, N m.
    tip : array, shape (N, 2)
        End-effector (x, z) with the links deformed, m.
    rigid_tip : array, shape (N, 2)
        End-effector of the rigid chain at the same joint angles (eq. 5.3), m.
    deflection : array, shape (N, m)
        Transverse tip deflection of each link in its own frame, m (0 if rigid).
    qf : array, shape (N, n_f)
        Flexible coordinates (empty for the rigid model).
    energy : dict of str to array (N,)
        Energy terms where the model provides them ("kinetic", "strain", "gravity", ...).
    info : dict
        Model-specific facts (element counts, steps, Newton iterations...).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    tip: np.ndarray
    rigid_tip: np.ndarray
    deflection: np.ndarray
    qf: np.ndarray
    energy: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Model(Protocol):
    """A dynamics model: rigid, small- or large-deformation."""

    name: str
    options: ModelOptions

    def prescribed(self, arm: Arm, traj: Trajectory) -> Response:
        """Response to a prescribed joint motion (inverse dynamics)."""
        ...

    def open_loop(self, arm: Arm, t: np.ndarray, tau: np.ndarray, q0: np.ndarray,
                  dq0: np.ndarray | None = None) -> Response:
        """Response to joint torques tau (N, m) tabulated at times t (N,)."""
        ...


@dataclass(frozen=True)
class RigidModel:
    """Rigid links (Section 2 with w = psi = 0)."""

    options: ModelOptions = field(default_factory=ModelOptions)
    name: str = "rigid"

    def prescribed(self, arm: Arm, traj: Trajectory) -> Response:
        tau = rigid.inverse_dynamics(arm, traj.q, traj.dq, traj.ddq)
        return self._response(arm, traj.t, traj.q, traj.dq, traj.ddq, tau)

    def open_loop(self, arm: Arm, t, tau, q0, dq0=None) -> Response:
        q0 = np.asarray(q0, dtype=float)
        dq0 = np.zeros_like(q0) if dq0 is None else np.asarray(dq0, dtype=float)
        q, dq, ddq = rigid.simulate_torques(arm, t, tau, q0, dq0)
        return self._response(arm, np.asarray(t, dtype=float), q, dq, ddq,
                              np.asarray(tau, dtype=float))

    def _response(self, arm, t, q, dq, ddq, tau) -> Response:
        tip = kinematics.forward(arm.lengths, q)
        ke, pe = rigid.energy(arm, q, dq)
        return Response(t=t, q=q, dq=dq, ddq=ddq, tau=tau, tip=tip, rigid_tip=tip.copy(),
                        deflection=np.zeros_like(q), qf=np.zeros((len(t), 0)),
                        energy={"kinetic": ke, "gravity": pe}, info={"model": "rigid"})


MODELS: dict[str, Any] = {"rigid": RigidModel}


def register_model(kind: str, factory: Any) -> None:
    """Register a model factory ``factory(options) -> Model`` under ``kind``."""
    MODELS[kind] = factory


def get_model(options: ModelOptions | str) -> Model:
    """The model selected by ``options.kind`` ("rigid", "small", "large")."""
    if isinstance(options, str):
        options = ModelOptions(kind=options)
    if options.kind not in MODELS:
        try:  # the flexible models register themselves on import
            import flexarm.dynamics.flexible  # noqa: F401
        except ImportError as exc:  # pragma: no cover
            raise ConfigError("model.kind", options.kind,
                              f"flexible models are unavailable: {exc}") from None
    if options.kind not in MODELS:
        raise ConfigError("model.kind", options.kind,
                          "must be one of " + ", ".join(sorted(MODELS)))
    return MODELS[options.kind](options=options)
