"""Minimum peak torque (the paper's Table-2 validation objective) on the Table-2 arm,
which moves in a horizontal plane (ERRATA item 11).

Run:  python examples/min_effort.py [budget]
"""

import sys

from flexarm.config import load_preset
from flexarm.planning.api import plan

budget = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
scenario = load_preset("paper-table2")
result = plan(scenario, "min-effort", "trapezoid", optimizer="de", seed=0, budget=budget)
print(result.summary())
tau_max = scenario.arm.limits.torque
peak = abs(result.response.tau).max(axis=0)
pairs = zip(peak, tau_max, strict=True)
print("peak torques:", ", ".join(f"{p:.3f} of {t:g} N m" for p, t in pairs))
