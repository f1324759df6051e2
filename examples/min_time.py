"""Minimum transfer time (eq. 3.6) with a 1.5 kg payload, rigid model, by the time
bands of Table 1, then the same motion re-checked on the small-deformation model.

Run:  python examples/min_time.py [budget]
"""

import sys

import numpy as np

from flexarm.config import load_preset
from flexarm.models import get_model
from flexarm.planning.api import plan

budget = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
scenario = load_preset("paper-table3", [("links.shear_modulus", 1.6e10)])
result = plan(scenario, "min-time", "trapezoid", optimizer="hs", seed=0, budget=budget,
              payload=1.5)
print(result.summary())

# the rigid optimum replayed on the flexible arm: how much do torques and tip change?
small = get_model("small")
resp = small.prescribed(scenario.arm.with_payload(1.5), result.trajectory)
rigid_peak = np.abs(result.response.tau).max(axis=0)
small_peak = np.abs(resp.tau).max(axis=0)
miss = np.linalg.norm(resp.tip[-1] - np.asarray(scenario.task.goal))
print(f"peak |tau| rigid {rigid_peak.round(1)} N m, small model {small_peak.round(1)} N m")
print(f"small-model tip misses the goal by {miss * 1e3:.1f} mm (tolerance 20 mm)")
