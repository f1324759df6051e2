"""Dynamics models: the rigid model and the registry lookup :func:`get_model`.

The protocol (:class:`Trajectory`, :class:`Response`, :class:`Model`) lives in
:mod:`flexarm.dynamics.protocol`, below every implementation, and is re-exported
here so ``from flexarm.models import Trajectory, Response, get_model`` keeps
working. Planning code calls models only through that protocol.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from flexarm import kinematics
from flexarm.arm import Arm, ModelOptions
from flexarm.dynamics import rigid
from flexarm.dynamics.protocol import MODELS, Model, Response, Trajectory, register_model
from flexarm.errors import ConfigError

__all__ = [
    "MODELS",
    "Model",
    "Response",
    "RigidModel",
    "Trajectory",
    "get_model",
    "model_names",
    "register_model",
]


@dataclass(frozen=True)
class RigidModel:
    """Rigid links (Section 2 with w = psi = 0)."""

    options: ModelOptions = field(default_factory=ModelOptions)
    name: str = "rigid"
    #: capabilities (:class:`~flexarm.dynamics.protocol.Model`): rigid links, torques by
    #: :func:`flexarm.dynamics.rigid.inverse_dynamics` (the closed forms apply)
    deforms: ClassVar[bool] = False
    closed_form: ClassVar[bool] = True

    def prescribed(self, arm: Arm, traj: Trajectory) -> Response:
        """The motor torques of a prescribed motion: inverse dynamics plus the joint
        friction of ``arm.joints`` (:mod:`flexarm.dynamics.friction`)."""
        from flexarm.dynamics.friction import with_friction

        if arm.joints.elastic:      # Spong's elastic joints: the link side is dynamic
            from flexarm.dynamics.elastic import elastic_prescribed

            return elastic_prescribed(arm, traj)
        tau = with_friction(arm.joints, traj.dq,
                            rigid.inverse_dynamics(arm, traj.q, traj.dq, traj.ddq))
        return self._response(arm, traj.t, traj.q, traj.dq, traj.ddq, tau)

    def open_loop(self, arm: Arm, t, tau, q0, dq0=None) -> Response:
        from flexarm.dynamics.friction import refuse_open_loop

        refuse_open_loop(arm)
        if arm.joints.elastic:
            raise ConfigError("joints.stiffness", list(arm.joints.stiffness),
                              "an open-loop replay (--torques) of elastic joints is not "
                              "implemented; simulate a prescribed profile")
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


register_model("rigid", RigidModel)


def model_names() -> list[str]:
    """Names of every registered model, loading the flexible models first."""
    _load_flexible()
    return sorted(MODELS)


def _load_flexible() -> None:
    try:  # the flexible models register themselves on import
        import flexarm.dynamics.flexible  # noqa: F401
    except ImportError as exc:  # pragma: no cover
        raise ConfigError("model.kind", "small/large",
                          f"flexible models are unavailable: {exc}") from None


def get_model(options: ModelOptions | str) -> Model:
    """The model selected by ``options.kind`` ("rigid", "small", "large")."""
    if isinstance(options, str):
        options = ModelOptions(kind=options)
    if options.kind not in MODELS:
        _load_flexible()
    if options.kind not in MODELS:
        raise ConfigError("model.kind", options.kind,
                          "must be one of " + ", ".join(sorted(MODELS)))
    return MODELS[options.kind](options=options)
