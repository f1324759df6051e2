"""Simulate one motion on the rigid, small and large models, and replay the rigid
torques open loop on the large-deformation arm (the paper's Figs. 3-4).

Run:  python examples/flexible_replay.py
"""

import numpy as np

from flexarm import kinematics
from flexarm.config import load_preset
from flexarm.models import Trajectory, get_model
from flexarm.profiles import get_profile

sc = load_preset("paper-table3", [("links.shear_modulus", 1.6e10), ("payload.mass", 1.5)])
q0 = kinematics.inverse(sc.arm.lengths, sc.task.start, sc.task.elbow)
q1 = kinematics.inverse(sc.arm.lengths, sc.task.goal, sc.task.elbow)
traj = Trajectory.from_profile(get_profile("trapezoid", 2), [0.25, 0.75, 0.25, 0.75], q0, q1,
                               sc.task.duration, 2001)
goal = np.asarray(sc.task.goal)
responses = {}
for kind in ("rigid", "small", "large"):
    responses[kind] = get_model(kind).prescribed(sc.arm, traj)
    r = responses[kind]
    print(f"{kind:5s}: peak |tau| = {np.abs(r.tau).max(axis=0).round(2)} N m, "
          f"tip error at T = {1e3 * np.linalg.norm(r.tip[-1] - goal):.2f} mm")
open_loop = get_model("large").open_loop(sc.arm, traj.t, responses["rigid"].tau, q0)
print(f"rigid torques on the large model, open loop: tip error at T = "
      f"{1e3 * np.linalg.norm(open_loop.tip[-1] - goal):.2f} mm")
