"""Forward sensitivities of the flexible prescribed-motion simulation (issue 20, part 3).

Reference: central differences of the models' own simulation
(``FlexibleModel.prescribed``, the fast integrator, a separate code path with its
own Newton iteration) at newton_tol = 1e-13, in three directions: a smooth bump added
to the joint motion (the design), the tip mass (with the static initial deflection
and a tip inertia that moves with it) and the transfer time T (the samples' times,
rates and interval lengths scale together). Measured: 2e-9 to 1e-8 relative to
the largest derivative, on both models, with mass and stiffness damping; asserted
1e-6 (the target of the issue).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.dynamics.flexible import LargeModel, SmallModel
from flexarm.dynamics.protocol import Trajectory
from flexarm.dynamics.sensitivity import prescribed_sensitivities

Q0 = np.array([-1.4, 1.0])
Q1 = np.array([-1.0, 1.3])
T0 = 0.31                  # 61 samples: 5.17 ms intervals, 6 substeps of 0.86 ms
A0 = 0.2
MASS, INERTIA = 2.0, 0.01  # kg, kg m^2 (inertia per kg: RADIUS2)
RADIUS2 = 0.005


def _traj(T: float, a: float) -> Trajectory:
    t = np.linspace(0.0, 1.0, 61) * T
    z = t / T
    s = 10 * z**3 - 15 * z**4 + 6 * z**5
    ds = (30 * z**2 - 60 * z**3 + 30 * z**4) / T
    dds = (60 * z - 180 * z**2 + 120 * z**3) / T**2
    sn, cs = np.sin(np.pi * z), np.cos(np.pi * z)
    b, db = sn**3, 3 * sn**2 * cs * np.pi / T
    ddb = (6 * sn * cs**2 - 3 * sn**3) * np.pi**2 / T**2
    w = np.array([1.0, -0.5])
    return Trajectory(t=t, q=Q0 + np.outer(s, Q1 - Q0) + a * np.outer(b, w),
                      dq=np.outer(ds, Q1 - Q0) + a * np.outer(db, w),
                      ddq=np.outer(dds, Q1 - Q0) + a * np.outer(ddb, w))


def _setup(cls):
    sc = load_preset("paper-table3")
    opts = replace(sc.model, newton_tol=1e-13, damping_mass=0.5, damping_stiffness=1e-4)
    links = tuple(replace(lk, elements=2) for lk in sc.arm.links)
    return cls(opts), replace(sc.arm, links=links)


@pytest.mark.parametrize("cls", [SmallModel, LargeModel])
def test_sensitivities_match_central_differences(cls):
    model, arm = _setup(cls)
    tr = _traj(T0, A0)
    N = tr.t.size
    e = 1e-6
    tp, tm = _traj(T0, A0 + e), _traj(T0, A0 - e)       # the bump's direction is exact
    P = 3
    dq, ddq, dddq = np.zeros((N, 2, P)), np.zeros((N, 2, P)), np.zeros((N, 2, P))
    dq[..., 0] = (tp.q - tm.q) / (2 * e)
    ddq[..., 0] = (tp.dq - tm.dq) / (2 * e)
    dddq[..., 0] = (tp.ddq - tm.ddq) / (2 * e)
    ddq[..., 2] = -tr.dq / T0                            # T: q(zeta) fixed, rates scale
    dddq[..., 2] = -2 * tr.ddq / T0
    d_int = np.zeros((N - 1, P))
    d_int[:, 2] = np.diff(tr.t) / T0
    d_mass = np.zeros((2, P))
    d_mass[:, 1] = (1.0, RADIUS2)
    res = prescribed_sensitivities(model, arm.with_payload(MASS, INERTIA), tr, dq, ddq, dddq,
                                   d_int, d_mass)
    ref = model.prescribed(arm.with_payload(MASS, INERTIA), tr)
    # the values: the same discrete solution to the Newton tolerance
    assert np.abs(res.tau - ref.tau).max() <= 1e-9 * np.abs(ref.tau).max()
    assert np.abs(res.tip - ref.tip).max() <= 1e-12

    def sim(a=A0, dm=0.0, T=T0):
        return model.prescribed(arm.with_payload(MASS + dm, INERTIA + RADIUS2 * dm), _traj(T, a))

    cases = [(lambda h: sim(a=A0 + h), 1e-5), (lambda h: sim(dm=h), 1e-4),
             (lambda h: sim(T=T0 + h), 1e-6)]
    for p, (f, h) in enumerate(cases):
        rp, rm = f(h), f(-h)
        for got, fd in ((res.d_tau[..., p], (rp.tau - rm.tau) / (2 * h)),
                        (res.d_tip[..., p], (rp.tip - rm.tip) / (2 * h)),
                        (res.d_q[:, 2:, p], (rp.qf - rm.qf) / (2 * h))):
            assert np.abs(got - fd).max() <= 1e-6 * np.abs(fd).max(), p
