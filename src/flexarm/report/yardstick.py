"""The yardstick of the reproduced tables: the rigid optimal-control bound and the gaps.

For Table 4 (DLCC at T = 2 s) and Table 5 (minimum time at m_tip = 1.5 kg) the
rigid bound of :func:`flexarm.bound.bound` (any motion under the same
constraints) says how far each profile family is from the best motion there is.
The gap is signed in the objective's sense: for DLCC ``(value - bound) / bound``
is <= 0 (a family carries less), for minimum time it is >= 0 (a family is
slower); a flexible row is compared with the *rigid* bound, which bounds it only
approximately (the flexible optimum can differ from the rigid one).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["gap_percent", "rigid_bounds"]


def rigid_bounds(scenario, *, duration: float, payload: float, intervals: int = 200
                 ) -> dict[str, Any]:
    """Rigid bounds of the two tables' objectives.

    Parameters
    ----------
    scenario : Scenario
        The paper-table3 scenario (any model kind: the bound is rigid).
    duration : float
        T of Table 4, s.
    payload : float
        m_tip of Table 5, kg.
    intervals : int
        Transcription intervals (200 gives 4 digits on paper-table3, docs/bound.md).

    Returns
    -------
    dict
        ``{"dlcc": BoundResult, "min-time": BoundResult}``.
    """
    import dataclasses

    from flexarm.bound import bound

    sc = dataclasses.replace(scenario, model=dataclasses.replace(scenario.model, kind="rigid"))
    return {"dlcc": bound(sc, "dlcc", duration=duration, intervals=intervals),
            "min-time": bound(sc, "min-time", payload=payload, intervals=intervals)}


def gap_percent(value: float, bound_value: float) -> float:
    """100 (value - bound) / bound; nan if either is not finite."""
    if not (math.isfinite(value) and math.isfinite(bound_value)) or bound_value == 0:
        return math.nan
    return 100.0 * (value - bound_value) / bound_value
