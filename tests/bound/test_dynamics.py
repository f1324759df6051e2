"""The CasADi rigid inverse dynamics against flexarm.dynamics.rigid (random states)."""

import numpy as np
import pytest

pytest.importorskip("casadi")

from flexarm import config as cfg  # noqa: E402
from flexarm.arm import Arm, Limits, Link, Payload  # noqa: E402
from flexarm.bound.dynamics import inverse_dynamics_function  # noqa: E402
from flexarm.dynamics import rigid  # noqa: E402


def _arm3() -> Arm:
    links = tuple(Link(length=L, area=2e-3, density=2700.0, second_moment=1e-7,
                       youngs_modulus=7e10, shear_modulus=2.6e10) for L in (0.7, 0.5, 0.3))
    lim = Limits(velocity=(3.0,) * 3, acceleration=(10.0,) * 3, torque=(200.0,) * 3)
    return Arm(links=links, limits=lim, payload=Payload(1.0, 0.01), gravity=9.81)


@pytest.mark.parametrize("arm", [cfg.load_preset("paper-table3").arm, _arm3()],
                         ids=["table3", "three-link"])
def test_casadi_matches_numpy(arm):
    rng = np.random.default_rng(7)
    n, m = 200, arm.n_links
    q = rng.uniform(-np.pi, np.pi, (n, m))
    dq = rng.uniform(-3, 3, (n, m))
    ddq = rng.uniform(-10, 10, (n, m))
    mt = rng.uniform(0, 10, n)
    it = rng.uniform(0, 0.5, n)
    ref = rigid.inverse_dynamics(arm, q, dq, ddq, payload_mass=mt, payload_inertia=it)
    f = inverse_dynamics_function(arm).map(n)
    got = np.asarray(f(q.T, dq.T, ddq.T, mt[None], it[None])).T
    assert np.max(np.abs(got - ref)) <= 1e-10 * max(1.0, np.max(np.abs(ref)))
