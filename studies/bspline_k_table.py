"""K-table of the default ``bspline`` plan against the rigid bound (issue 20).

Usage::

    python studies/bspline_k_table.py OUT.json [--ks 2,4,7,8,13,16,24]
        [--objectives dlcc,min-time] [--model rigid]

For the paper-table3 preset, DLCC at T = 2 s and minimum time at m_tip = 1.5 kg: the
default command ``plan(..., "bspline", optimizer="slsqp", control_points=K)`` (its
default starts: the quintic, the fit of the rigid bound's motion, K-continuation) for
each K, and the rigid optimal-control bound (:func:`flexarm.bound.bound`, 200
intervals) as the yardstick. Prints a markdown table (value, gap to the bound,
binding constraints, wall time, the starts' wall times) and writes every number to
OUT.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

from flexarm.bound import bound
from flexarm.config import load_preset
from flexarm.planning import plan

CASES = {"dlcc": {"duration": 2.0}, "min-time": {"payload": 1.5}}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--ks", default="2,4,7,8,13,16,24")
    ap.add_argument("--objectives", default="dlcc,min-time")
    ap.add_argument("--model", default="rigid")
    args = ap.parse_args()
    sc = load_preset("paper-table3")
    sc = dataclasses.replace(sc, model=dataclasses.replace(sc.model, kind=args.model))
    rigid = load_preset("paper-table3")
    rows = []
    for objective in args.objectives.split(","):
        kw = CASES[objective]
        b = bound(rigid, objective, intervals=200, **kw)
        print(f"\n**{objective}** (bound {b.value:.6g}, {b.wall_s:.1f} s)\n")
        print("| K | value | gap to the bound | binding | wall [s] | starts [s] |")
        print("|---|---|---|---|---|---|")
        for K in (int(k) for k in args.ks.split(",")):
            t0 = time.perf_counter()
            r = plan(sc, objective, "bspline", optimizer="slsqp", seed=0, control_points=K,
                     **kw)
            wall = time.perf_counter() - t0
            gap = 100.0 * (r.value / b.value - 1.0)
            binding = ", ".join(m.name for m in r.margins if abs(m.value) < 1e-3)
            starts = ", ".join(f"{s['kind']} {s['wall_s']:.1f}" + ("" if s["ok"] else " (skip)")
                               for s in r.info.get("starts", []))
            print(f"| {K} | {r.value:.6f} | {gap:+.3f} % | {binding} | {wall:.1f} | {starts} |",
                  flush=True)
            rows.append({"objective": objective, "K": K, "value": r.value, "bound": b.value,
                         "gap_percent": gap, "feasible": r.feasible, "wall_s": wall,
                         "binding": binding, "starts": r.info.get("starts", []),
                         "x": list(map(float, r.x))})
            with open(args.out, "w") as fh:
                json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
