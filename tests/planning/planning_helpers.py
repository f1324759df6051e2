"""Shared helpers of the planning tests."""
import numpy as np
import pytest

from flexarm.config import load_preset, parse_override


def preset(name="paper-table3", **over):
    return load_preset(name, [parse_override(f"{k}={v}") for k, v in over.items()])


def small_scenario(**over):
    """paper-table3 with the small model, G = 1.6e10, 2 elements (skip if unavailable)."""
    from flexarm.arm import ModelOptions
    from flexarm.models import get_model
    try:
        get_model(ModelOptions(kind="small"))
    except Exception as exc:  # pragma: no cover
        pytest.skip(f"small model unavailable: {exc}")
    base = {"model.kind": '"small"', "links.shear_modulus": "1.6e10", "links.elements": "2"}
    base.update(over)
    return preset(**base)


def random_designs(rng, n, n_joints=2, lo=0.05, hi=0.95):
    x = rng.uniform(lo, hi, size=(n, 2 * n_joints))
    pairs = np.sort(x.reshape(n, n_joints, 2), axis=-1)
    return pairs.reshape(n, 2 * n_joints)
