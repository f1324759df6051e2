"""Objective declarations (ObjectiveSpec) and evaluation strategies."""
import numpy as np
import pytest
from planning_helpers import preset

from flexarm.planning import DEFAULT_BUDGETS, OBJECTIVES, make
from flexarm.planning.base import ClosedForm, ObjectiveSpec, Search


def test_registry_declares_every_objective():
    assert set(OBJECTIVES) == {"dlcc", "min-time", "min-effort", "min-residual",
                               "min-settled-time"}
    fixes = {n: c.spec.fixes for n, c in OBJECTIVES.items()}
    assert fixes == {"dlcc": ("duration",), "min-time": ("payload",),
                     "min-effort": ("duration", "payload"),
                     "min-residual": ("duration", "payload"),
                     "min-settled-time": ("payload",)}
    assert DEFAULT_BUDGETS[("dlcc", "rigid")] == 4000
    assert DEFAULT_BUDGETS[("min-effort", "flexible")] == 400
    assert OBJECTIVES["dlcc"].spec.option_names == ("mass_max", "mass_tol", "mass_scan")
    with pytest.raises(ValueError):
        ObjectiveSpec("x", "x", "1", "max", ("speed",), (("rigid", 1), ("flexible", 1)))


def test_strategy_is_an_object_chosen_by_closed_form():
    pb = make(preset(), "dlcc", "trapezoid")
    assert isinstance(pb.strategy, ClosedForm)
    X = np.array([[0.3, 0.7, 0.25, 0.75]])
    F1, _ = pb.evaluate(X)
    pb.closed_form = False
    assert isinstance(pb.strategy, Search)
    F2, _ = pb.evaluate(X)            # the searched m* on the rigid model: same answer
    assert F2[0] == pytest.approx(F1[0], abs=2e-4)
