"""The rigid optimal-control bound (issue 11 part 1): direct transcription with CasADi/IPOPT.

``bound(scenario, objective, ...)`` returns the best rigid rest-to-rest motion under the
same constraints as ``plan`` (no profile family), re-checked on a 10x finer grid by the
planning layer's own margin code. CasADi is imported only when this package is.
:mod:`.starts` provides the ``bound`` start of the free-form profiles (registered by
``flexarm/__init__.py`` in :data:`flexarm.providers.START_PROVIDERS`).
"""

from .api import bound, dense_trajectory
from .result import VIOLATION_TOL, BoundResult
from .transcription import OBJECTIVES, TranscriptionSettings

__all__ = ["OBJECTIVES", "VIOLATION_TOL", "BoundResult", "TranscriptionSettings", "bound",
           "dense_trajectory"]
