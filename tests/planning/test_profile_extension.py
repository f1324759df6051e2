"""A profile family whose design vector is not (za, zb) pairs plugs into planning."""
from dataclasses import dataclass

import numpy as np
import pytest
from planning_helpers import preset

from flexarm import profiles
from flexarm.planning import make, plan
from flexarm.profiles import Profile, Trapezoid


@dataclass(frozen=True)
class SymmetricBlend(Profile):
    """One blend fraction s_j per joint: the trapezoid with za = s, zb = 1 - s."""

    @property
    def n_params(self):
        return self.n_joints

    @property
    def param_names(self):
        return [f"s{j + 1}" for j in range(self.n_joints)]

    def bounds(self):
        return np.full(self.n_joints, 0.01), np.full(self.n_joints, 0.5)

    def pieces(self, X, q0, q1):
        s = self.validate(X)
        return Trapezoid(self.n_joints).pieces(np.stack([s, 1 - s], -1).reshape(len(s), -1),
                                               q0, q1)


@pytest.fixture()
def registered(monkeypatch):
    monkeypatch.setitem(profiles.PROFILES, "symmetric", SymmetricBlend)


def test_non_pair_profile_in_dlcc(registered):
    sc = preset()
    pb = make(sc, "dlcc", "symmetric")
    X = np.array([[0.4, 0.1], [0.05, 0.3]])
    np.testing.assert_array_equal(pb.repair(X), X)          # no pair sorting
    F, G = pb.evaluate(X)
    assert np.all(G[:, pb.con_names.index("order")] == -1.0)  # no ordering constraint: +inf
    ref = make(sc, "dlcc", "trapezoid").evaluate(
        np.array([[0.4, 0.6, 0.1, 0.9], [0.05, 0.95, 0.3, 0.7]]))
    np.testing.assert_allclose(F, ref[0], rtol=1e-12)
    r = plan(sc, "dlcc", "symmetric", budget=60)
    assert r.param_names == ["s1", "s2"] and r.feasible and np.isposinf(r.margin("order").value)
