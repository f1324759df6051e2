"""Relative model errors (issue 23): scaled scenarios and the KEY=LO:HI(:N) ranges."""

from __future__ import annotations

import pytest

from flexarm.config import load_preset
from flexarm.errors import ConfigError
from flexarm.perturb import FactorRange, check_keys, scaled


def test_stiffness_scales_both_moduli_of_every_link(table3):
    sc = scaled(table3, {"links.stiffness": 0.8})
    for a, b in zip(table3.arm.links, sc.arm.links, strict=True):
        assert b.youngs_modulus == pytest.approx(0.8 * a.youngs_modulus, rel=1e-15)
        assert b.shear_modulus == pytest.approx(0.8 * a.shear_modulus, rel=1e-15)
        assert b.density == a.density


def test_scaled_equals_the_config_override_of_the_absolute_value():
    base = load_preset("paper-table3", [("payload.mass", 2.0)])
    sc = scaled(base, {"links.2.density": 1.1, "payload.mass": 0.9, "limits.torque": 1.2,
                       "model.damping_ratio": 2.0, "gravity": 0.5})
    ref = load_preset("paper-table3", [
        ("payload.mass", 2.0 * 0.9), ("links.2.density", base.arm.links[1].density * 1.1),
        ("limits.torque", [t * 1.2 for t in base.arm.limits.torque]),
        ("model.damping_ratio", base.model.damping_ratio * 2.0),
        ("gravity", base.arm.gravity * 0.5)])
    assert sc == ref


@pytest.mark.parametrize("text, msg", [
    ("payload.mass=1.2:0.8", "LO <= HI"),
    ("payload.mass=0:1", "> 0"),
    ("payload.mass=-1:1", "> 0"),
    ("payload.mass=0.8", "KEY=LO:HI"),
    ("payload.mass=a:b", "KEY=LO:HI"),
    ("payload.mass=nan:1", "> 0"),
])
def test_bad_ranges(text, msg):
    with pytest.raises(ConfigError, match=msg):
        FactorRange.parse(text)


@pytest.mark.parametrize("key, msg", [
    ("links.nonsense", "unknown key"), ("payload.nope", "unknown key"),
    ("foo.bar", "unknown key"), ("links.3.density", "link number"),
    ("model.kind", "not a numeric"), ("links.elements", "not a numeric"),
    ("model.grid", "not a numeric"),
])
def test_bad_keys(table3, key, msg):
    with pytest.raises(ConfigError, match=msg):
        check_keys(table3, [key])
    with pytest.raises(ConfigError, match=msg):
        scaled(table3, {key: 1.1})


def test_a_factor_that_makes_the_scenario_invalid(table3):
    with pytest.raises(ConfigError, match="invalid scenario"):
        scaled(load_preset("table3-physical"), {"model.damping_ratio": 200.0})
