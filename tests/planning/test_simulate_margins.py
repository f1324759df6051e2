"""`flexarm simulate` of a profile motion: exact kinematic margins, blends sampled."""
import json

import numpy as np

from flexarm.cli import main


def test_issue_reproducer_tiny_blends_are_caught(tmp_path):
    """Issue 9 item 1: with 3e-4 blends the default 2001-sample grid reported every
    margin satisfied; a 1e6-sample brute force shows |q''| far above k_a."""
    out = tmp_path / "x"
    code = main(["simulate", "--preset", "paper-table3", "--model", "rigid", "--payload", "8.3",
                 "--params", "3e-4,3e-4,0.5,0.5", "--no-plots", "-q", "--out", str(out)])
    assert code == 0
    d = json.loads((out / "result.json").read_text())
    mg = d["margins"]
    assert not mg["acceleration"]["satisfied"] and not mg["torque"]["satisfied"]
    # independent reference: eq. (4.1) peak |q''| = 3 c |D| / za with c = 1 / (1 + zb - za)
    from flexarm.config import load_preset
    from flexarm.planning.problems import joint_endpoints
    q0, q1 = joint_endpoints(load_preset("paper-table3"))
    peak = 3 * np.abs(q1[0] - q0[0]) / 3e-4 / 2.0**2          # za = zb: c = 1; T = 2 s
    assert abs(mg["acceleration"]["quantity"] - peak) <= 1e-9 * peak
    assert mg["acceleration"]["joint"] == 1
