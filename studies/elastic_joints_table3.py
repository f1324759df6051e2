"""paper-table3 on harmonic-drive-like elastic joints against rigid joints (issue 24).

For DLCC (T = 2 s) and min time (m_tip = 0) with the trapezoid and the bspline (K = 4):

1. plan on rigid joints (rigid links, small budget);
2. re-evaluate that optimum on elastic joints (Spong; the joint constants below), the
   motor side being the planned motion: its m* or T* (the same search the planner uses),
   without a hold (the paper's end-point check at T) and with a 1 s hold ("settled": the
   end point is the worst over [T, T + 1 s]);
3. (``--plan``) plan on the elastic joints themselves with a small budget.

Joint constants: k = 2e4 N m/rad (a size-25 harmonic drive's low-torque stiffness is
1.3e4-2.5e4 N m/rad), d = 20 N m s/rad, reflected rotor inertia 0.5 kg m^2
(n = 100, 5e-5 kg m^2 rotor). Usage::

    python studies/elastic_joints_table3.py [--budget 200] [--plan]
"""

from __future__ import annotations

import argparse
import json
import math
import time

from flexarm.config import load_preset
from flexarm.planning import make, plan

ELASTIC = [("joints.stiffness", 2e4), ("joints.damping", 20.0),
           ("joints.motor_inertia", 0.5)]
CASES = [("dlcc", "trapezoid", {}), ("min-time", "trapezoid", {}),
         ("dlcc", "bspline", {"control_points": 4}),
         ("min-time", "bspline", {"control_points": 4})]


def evaluate(objective, profile, opts, x, sets):
    sc = load_preset("paper-table3", sets)
    pb = make(sc, objective, profile, **opts)
    c = pb.candidate(x)
    hold = c.info.get("hold")
    return {"value": c.value, "feasible": c.feasible,
            "binding": min((m for m in c.margins if m.name in pb.con_names),
                           key=lambda m: m.value).name,
            "residual_mm": None if hold is None else 1e3 * hold["residual_amplitude"]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=200)
    ap.add_argument("--plan", action="store_true", help="also plan on the elastic joints")
    args = ap.parse_args()
    rows = []
    for objective, profile, opts in CASES:
        t0 = time.perf_counter()
        rigid = plan(load_preset("paper-table3"), objective, profile, budget=args.budget,
                     **opts)
        row = {"objective": objective, "profile": profile, "rigid_joints": rigid.value,
               "rigid_wall_s": time.perf_counter() - t0}
        for label, extra in (("elastic", []), ("elastic_settled", [("task.settle_time", 1.0)])):
            t0 = time.perf_counter()
            row[label] = evaluate(objective, profile, opts, rigid.x, ELASTIC + extra)
            row[label]["wall_s"] = time.perf_counter() - t0
        if args.plan:
            t0 = time.perf_counter()
            el = plan(load_preset("paper-table3", ELASTIC), objective, profile,
                      budget=max(20, args.budget // 10), **opts)
            row["elastic_plan"] = {"value": el.value, "feasible": el.feasible,
                                   "nfev": el.nfev, "wall_s": time.perf_counter() - t0}
        rows.append(row)
        print(json.dumps(row, default=lambda v: None if isinstance(v, float)
                         and not math.isfinite(v) else v), flush=True)


if __name__ == "__main__":
    main()
