"""The dynamics-model protocol: :class:`Trajectory`, :class:`Response`, :class:`Model`.

This module sits *below* every model implementation (:mod:`flexarm.models` for the
rigid model, :mod:`flexarm.dynamics.flexible` for the small and large models), so
the implementations import it and it imports none of them: there is no import
cycle between the protocol and the models. The registry :data:`MODELS` and
:func:`register_model` live here too, so an implementation registers itself
without importing :mod:`flexarm.models`; :func:`flexarm.models.get_model` reads it.

* :meth:`Model.prescribed` -- the joint angles follow a given trajectory (the
  planning case); the model returns the joint torques (joint rows of eq. 5.2),
  the flexible response and the deformed tip path.
* :meth:`Model.open_loop` -- the joints are driven by given torques.

Both return a :class:`Response`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from flexarm.arm import Arm, ModelOptions

__all__ = ["MODELS", "DeformableModel", "Model", "Response", "Trajectory", "register_model"]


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
    qlink : array, shape (N, m), or None
        Link-side joint angles of elastic joints (``joints.stiffness``), rad; ``q`` is then
        the motor side. None for rigid joints.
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
    qlink: np.ndarray | None = None


@runtime_checkable
class Model(Protocol):
    """A dynamics model: rigid, small- or large-deformation.

    Capabilities (class attributes) tell the planning layer what a model needs,
    instead of tests of its name:

    ``deforms``
        The links deform: the arm sags at rest (the holding torques and the
        compensated poses come from the model's static state, the motion is
        integrated on a uniform grid, and the hold after arrival is simulated);
        such a model also implements :class:`DeformableModel`.
    ``closed_form``
        Its prescribed torques are :func:`flexarm.dynamics.rigid.inverse_dynamics`
        of the arm, so the planning layer's rigid closed forms (affine tip mass,
        time bands) apply.
    """

    name: str
    options: ModelOptions
    deforms: bool
    closed_form: bool

    def prescribed(self, arm: Arm, traj: Trajectory) -> Response:
        """Response to a prescribed joint motion (inverse dynamics)."""
        ...

    def open_loop(self, arm: Arm, t: np.ndarray, tau: np.ndarray, q0: np.ndarray,
                  dq0: np.ndarray | None = None) -> Response:
        """Response to joint torques tau (N, m) tabulated at times t (N,)."""
        ...


#: Model factories by ``model.kind``: ``factory(options=ModelOptions) -> Model``.
MODELS: dict[str, Callable[..., Model]] = {}


def register_model(kind: str, factory: Callable[..., Model]) -> None:
    """Register a model factory ``factory(options=...) -> Model`` under ``kind``."""
    MODELS[kind] = factory


@runtime_checkable
class DeformableModel(Model, Protocol):
    """A model with ``deforms = True``: what the static compensation
    (:mod:`flexarm.planning.compensate`) and the modal analysis
    (:mod:`flexarm.dynamics.modal`) need of it beyond :class:`Model`."""

    def chain(self, arm: Arm, elements: int | None = None) -> Any:
        """The assembled chain of ``arm`` (the kernel arrays of the model's options)."""
        ...

    def static_state(self, arm: Arm, q_joint: np.ndarray, chain: Any = None
                     ) -> tuple[np.ndarray, int]:
        """Static equilibrium under gravity with the joints held at ``q_joint``:
        the flexible coordinates q_f (n_f,) and the Newton iterations."""
        ...

    def damping_matrix(self, chain: Any) -> np.ndarray:
        """K_0, the linear stiffness of the flexible coordinates at q_f = 0, (n_f, n_f)
        (the stiffness-proportional damping is beta K_0)."""
        ...
