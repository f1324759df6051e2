"""The settled flexible DLCC optimum re-run on Exudyn's geometrically exact beam, motion plus
hold (issue 20 part 5).

The motion: the default ``plan`` of table3-physical, large model, DLCC, bspline K = 8 (the
gradient route; 8.37941 kg, settled at T, 2026-12-21, ``plan(load_preset("table3-physical",
[("model.kind", "large")]), "dlcc", "bspline")``): its design vector and payload are the
inputs below. Its joint motion over [0, T + S] (the 0.5-s hold at the goal) is prescribed to
both simulators, sampled every 2 ms from the profile's exact pieces (Exudyn's sensors write
at one period). The preset's 1 % modal damping is flexarm's stiffness-proportional damping
beta K_0 (beta from ``stiffness_damping``); Exudyn's beams get the same beta times their
bending, axial and shear stiffness as material damping. (It matters: undamped, the hold's
vibration lifts the peak torque to 265 N m and the design carries 6.21 kg.) Reference model
as in tests/dynamics/test_exudyn.py (its ``exudyn_prescribed``). Measured: peak torques
+0.30 % / +0.14 %, tip band over the hold -0.27 % (Exudyn against flexarm).
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.config import load_preset
from flexarm.models import Trajectory, get_model
from flexarm.planning.api import make

X = np.array([-0.07475635074095305, -0.2640335382324963, -0.4879281832527061,
              -0.6867360280337241, -1.1057693014511532, -1.3638642662656322,
              -0.4300731340298478, -0.08067272738909256, 0.07486378052044293,
              0.2473904682288957, 0.4059428254925168, 0.49188936184607185,
              0.7730354642487753, 1.0018986032441497, 0.41141747385468463,
              0.07442271255920817])
MASS = 8.379413570043747


def test_settled_optimum_on_exudyn():
    pytest.importorskip("exudyn")
    from test_exudyn import exudyn_prescribed

    sc = load_preset("table3-physical", [("model.kind", "large")])
    pb = make(sc, "dlcc", "bspline")
    T, S = float(sc.task.duration), float(sc.task.settle_time)
    q0, q1 = pb.poses(MASS)
    z = np.linspace(0.0, 1.0, 1001)                        # 2 ms over T, then the hold
    q, dq, ddq = (a[0] for a in pb.profile.pieces(X[None], q0, q1).evaluate(z[None]))
    th = np.arange(1, int(round(S / 2e-3)) + 1) * 2e-3
    traj = Trajectory(t=np.concatenate([z * T, T + th]),
                      q=np.vstack([q, np.repeat(q[-1:], th.size, 0)]),
                      dq=np.vstack([dq / T, np.zeros((th.size, 2))]),
                      ddq=np.vstack([ddq / T**2, np.zeros((th.size, 2))]))
    t = traj.t
    arm = pb.arm_with(MASS)
    dt = float(sc.model.time_step)
    model = get_model(sc.model)
    r = model.prescribed(arm, traj)
    beta = model.stiffness_damping(arm, q0)
    assert beta > 0
    te, tau_e, tip_e, _ = exudyn_prescribed(arm, traj, elements=arm.links[0].elements, dt=dt,
                                            beta=beta)
    tau_e = np.stack([np.interp(t, te, tau_e[:, j]) for j in range(2)], 1)
    tip_e = np.stack([np.interp(t, te, tip_e[:, j]) for j in range(2)], 1)
    tau_e = tau_e * np.sign((tau_e * r.tau).sum(0))        # multiplier sign convention
    peak_f, peak_e = np.abs(r.tau).max(0), np.abs(tau_e).max(0)
    goal = np.asarray(sc.task.goal)
    hold = t > T
    band_f = np.hypot(*(r.tip[hold] - goal).T).max()
    band_e = np.hypot(*(tip_e[hold] - goal).T).max()
    print(f"peak torque flexarm {peak_f}, exudyn {peak_e}; tip band over the hold "
          f"flexarm {1e3 * band_f:.3f} mm, exudyn {1e3 * band_e:.3f} mm")
    assert np.all(np.abs(peak_e / peak_f - 1) <= 5e-3), (peak_f, peak_e)
    assert abs(band_e / band_f - 1) <= 5e-3, (band_f, band_e)
