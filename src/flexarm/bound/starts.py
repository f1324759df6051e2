"""The ``bound`` start of a free-form profile family, provided by the rigid bound.

:func:`bound_start` fits the profile to the rigid optimal-control motion of the
problem's rigid surrogate objective (:func:`flexarm.planning.starts.surrogate_inputs`,
:data:`flexarm.planning.starts.BOUND_INTERVALS` intervals). The composition root
(``flexarm/__init__.py``) registers it in :data:`flexarm.providers.START_PROVIDERS`:
the bound sits above the planning layer (it re-checks its motion with the planning
margins), so the planning layer does not import it.
"""

from __future__ import annotations

import numpy as np

from flexarm.errors import FlexarmError
from flexarm.planning.starts import BOUND_INTERVALS, surrogate_inputs

from .transcription import TranscriptionSettings, solve_transcription

__all__ = ["bound_start"]


def bound_start(problem) -> np.ndarray:
    """Design vector (n_params,) of ``problem``'s profile fitted to the rigid bound's
    motion (the transcription alone, not :func:`flexarm.bound.bound`, which re-checks
    with the planning layer's margins: the optimizer evaluates the start itself)."""
    inputs = surrogate_inputs(problem)
    sc = problem.scenario
    sol = solve_transcription(sc.arm, sc.task, problem.q0, problem.q1, problem.spec.surrogate,
                              duration=inputs["duration"], payload=inputs["payload"],
                              settings=TranscriptionSettings(intervals=BOUND_INTERVALS))
    if not sol.success:
        raise FlexarmError(f"the bound did not converge ({sol.status})")
    zeta = np.linspace(0.0, 1.0, sol.q.shape[0])
    return problem.profile.fit(zeta, sol.q, problem.q0, problem.q1)
