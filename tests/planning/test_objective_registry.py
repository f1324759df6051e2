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


def test_specs_declare_what_the_pipeline_nlp_and_bound_read():
    """The flags the pipeline, the smooth NLP and the bound read instead of names (issue 22
    part 1) agree with the implementations: the rigid bound transcribes exactly the
    objectives with ``spec.bound``, its NLP variable is what each finds."""
    from flexarm.bound.transcription import FREE

    assert {n for n, c in OBJECTIVES.items() if c.spec.bound} == set(FREE)
    kind = {("payload",): "mass", ("duration",): "time", (): "effort"}
    assert {n: kind[OBJECTIVES[n].spec.finds] for n in FREE} == FREE
    assert [n for n, c in OBJECTIVES.items() if c.spec.multifidelity] == ["dlcc", "min-time"]
    assert {n: c.spec.smooth for n, c in OBJECTIVES.items() if c.spec.smooth} == {
        "dlcc": "mass", "min-time": "time"}
    for name, cls in OBJECTIVES.items():         # the pipeline's hooks exist where declared
        hooks = ("estimate", "epigraph_point", "value_cap")
        own = all(getattr(cls, h) is not getattr(ObjectiveSpec, h, None)
                  and h in vars(cls) for h in hooks)
        assert own == cls.spec.multifidelity, name
        assert OBJECTIVES[name].spec.sign == (-1.0 if cls.spec.sense == "max" else 1.0)
