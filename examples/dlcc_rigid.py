"""Maximum payload (DLCC, eq. 3.2) of the paper's Section 5.1 arm on the rigid model.

Run:  python examples/dlcc_rigid.py [budget]
"""

import sys

from flexarm.config import load_preset
from flexarm.planning.api import plan

budget = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
scenario = load_preset("paper-table3")
result = plan(scenario, "dlcc", "trapezoid", optimizer="de", seed=1, budget=budget)
print(result.summary())
print("active constraints:", ", ".join(result.active))
