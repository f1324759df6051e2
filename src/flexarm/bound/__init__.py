"""The rigid optimal-control bound (issue 11 part 1): direct transcription with CasADi/IPOPT.

``bound(scenario, objective, ...)`` returns the best rigid rest-to-rest motion under the
same constraints as ``plan`` (no profile family), re-checked on a 10x finer grid by the
planning layer's own margin code. CasADi is imported only when this package is.
Importing it registers the ``bound`` start of the free-form profiles
(:mod:`.starts`) with :data:`flexarm.planning.starts.START_PROVIDERS`.
"""

from flexarm.planning.starts import register_start

from .api import bound, dense_trajectory
from .result import VIOLATION_TOL, BoundResult
from .starts import bound_start
from .transcription import OBJECTIVES, TranscriptionSettings

register_start("bound", bound_start)      # the planning layer's "bound" start

__all__ = ["OBJECTIVES", "VIOLATION_TOL", "BoundResult", "TranscriptionSettings", "bound",
           "dense_trajectory"]
