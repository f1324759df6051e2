"""Settling study (issue 10 items 5, 6): the paper's optima under the arm's physics,
the four trapezoid cases on ``table3-physical`` and the printed G = 1.6e6 case
with static compensation.

Usage::

    python studies/settling.py OUT.jsonl [--parts optima,physical,compensated]
           [--budget 60] [--popsize 5] [--seed 0]

``optima``
    The twelve optima of Tables 4 and 5 under the paper's options: the rigid rows
    re-planned (closed forms, DE, default budget 4000), the flexible rows at the
    best verified designs of docs/paper_reproduction.md section 4 (re-evaluated,
    ``evaluate_candidate``). Each motion is then held 0.5 s at the goal with
    (a) the paper's options on the row's model and (b) the physical options
    (kinematics complete, rotary inertia, axial strain none; no damping; rigid
    rows on the large model; :func:`flexarm.report.reproduce.physical_hold`).
``physical``
    DLCC and min time (m_tip = 1.5 kg), trapezoid, small and large, planned on
    ``table3-physical`` (physical options, 0.5 s hold, 1 % damping): the paper-option
    best design re-evaluated there, and DE (``--budget`` design vectors, population
    ``--popsize`` x 4); the better feasible one is the value.
``compensated``
    paper-table3 with the printed G = 1.6e6, small model, ``task.compensate =
    "static"``: DLCC and min time (1.5 kg), trapezoid, DE (``--budget``).

Appends one JSON line per case to OUT.jsonl.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time

import numpy as np

from flexarm.config import load_preset
from flexarm.planning import evaluate_candidate, plan
from flexarm.report.reproduce import physical_hold

#: Best verified designs under the paper's options (docs/paper_reproduction.md section 4).
FLEX_BEST = {
    ("dlcc", "trapezoid", "small"): [0.6196, 0.9131, 0.6770, 0.6773],
    ("dlcc", "trapezoid", "large"): [0.6430, 0.9078, 0.6766, 0.6768],
    ("dlcc", "spline", "small"): [0.3567, 0.9534, 0.0976, 0.7135],
    ("dlcc", "spline", "large"): [0.3582, 0.9532, 0.0912, 0.7332],
    ("min-time", "trapezoid", "small"): [0.5215, 0.5935, 0.4454, 0.4519],
    ("min-time", "trapezoid", "large"): [0.4954, 0.6090, 0.4519, 0.4520],
    ("min-time", "spline", "small"): [0.4063, 0.6993, 0.1263, 0.6485],
    ("min-time", "spline", "large"): [0.4026, 0.6985, 0.1183, 0.6453],
}
PAYLOAD = {"dlcc": None, "min-time": 1.5}


class _Res:
    """The fields of a PlanResult that physical_hold reads, from a Candidate."""

    def __init__(self, sc, c, profile):
        self.scenario, self.x, self.duration, self.payload = sc, c.x, c.duration, c.payload
        self.profile, self.profile_options = profile, {}


def _holds(res) -> dict:
    paper = physical_hold(res)
    # the same hold with the paper's options (on the row's model; rigid rows: large)
    from flexarm.simulation import simulate

    sc = res.scenario
    kind = "large" if sc.model.kind == "rigid" else sc.model.kind
    s2 = dataclasses.replace(sc, arm=sc.arm.with_payload(float(res.payload)),
                             task=dataclasses.replace(sc.task, duration=float(res.duration),
                                                      settle_time=0.5),
                             model=dataclasses.replace(sc.model, kind=kind))
    sim = simulate(s2, res.profile, res.x)
    return {"physical": paper, "paper_options": {
        "hold_model": kind, "residual_amplitude": sim.hold.residual_amplitude,
        "settling_time": sim.hold.settling_time,
        "within_eps": bool(sim.hold.residual_amplitude <= sc.task.tolerance),
        "torque_margin": {m.name: m for m in sim.margins}["torque"].value}}


def optima(out, a):
    for objective in ("dlcc", "min-time"):
        for profile in ("trapezoid", "spline"):
            for kind in ("rigid", "small", "large"):
                t0 = time.perf_counter()
                sc = load_preset("paper-table3", [("model.kind", kind)])
                if kind == "rigid":
                    res = plan(sc, objective, profile, seed=0, payload=PAYLOAD[objective])
                    value, x = res.value, res.x
                else:
                    c = evaluate_candidate(sc, objective, profile,
                                           FLEX_BEST[(objective, profile, kind)],
                                           payload=PAYLOAD[objective])
                    res = _Res(sc, c, profile)
                    value, x = c.value, c.x
                row = {"part": "optima", "objective": objective, "profile": profile,
                       "model": kind, "value": value, "x": list(map(float, x)),
                       "T": res.duration, "payload": res.payload, **_holds(res),
                       "wall_s": time.perf_counter() - t0}
                _emit(out, row)


def _plan_row(part, sc, objective, kind, a, extra=None):
    t0 = time.perf_counter()
    res = plan(sc, objective, "trapezoid", optimizer="de", seed=a.seed, budget=a.budget,
               payload=PAYLOAD[objective], optimizer_settings={"popsize": a.popsize})
    row = {"part": part, "objective": objective, "profile": "trapezoid", "model": kind,
           "de_value": res.value, "de_feasible": res.feasible, "de_x": res.x.tolist(),
           "de_hold": res.hold, "de_T": res.duration, "de_payload": res.payload,
           "de_active": res.active, "de_reason": res.reason, "de_nfev": res.nfev,
           "de_model_evals": res.n_model_evals, "de_wall_s": res.wall_s,
           "compensation": res.info.get("compensated_poses"), **(extra or {})}
    row["wall_s"] = time.perf_counter() - t0
    return row, res


def physical(out, a):
    for objective in ("dlcc", "min-time"):
        for kind in ("small", "large"):
            sc = load_preset("table3-physical", [("model.kind", kind)])
            t0 = time.perf_counter()
            c = evaluate_candidate(sc, objective, "trapezoid",
                                   FLEX_BEST[(objective, "trapezoid", kind)],
                                   payload=PAYLOAD[objective])
            extra = {"paper_design_value": c.value if c.feasible else math.nan,
                     "paper_design_feasible": c.feasible, "paper_design_T": c.duration,
                     "paper_design_payload": c.payload, "paper_design_hold": c.info.get("hold"),
                     "paper_design_windows": c.info.get("windows"),
                     "paper_design_wall_s": time.perf_counter() - t0}
            row, res = _plan_row("physical", sc, objective, kind, a, extra)
            vals = [v for v in (row["paper_design_value"],
                                res.value if res.feasible else math.nan) if math.isfinite(v)]
            row["best"] = (max(vals) if objective == "dlcc" else min(vals)) if vals else None
            _emit(out, row)


def compensated(out, a):
    for objective in ("dlcc", "min-time"):
        sc = load_preset("paper-table3", [("model.kind", "small"),
                                          ("links.shear_modulus", 1.6e6),
                                          ("task.compensate", "static")])
        row, _ = _plan_row("compensated", sc, objective, "small", a)
        _emit(out, row)


def _emit(out, row):
    from flexarm.io import to_jsonable

    with open(out, "a") as fh:
        fh.write(json.dumps(to_jsonable(row)) + "\n")
    print(json.dumps({k: v for k, v in to_jsonable(row).items()
                      if k in ("part", "objective", "profile", "model", "value", "de_value",
                               "best", "paper_design_value", "wall_s")}), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--parts", default="optima,physical,compensated")
    ap.add_argument("--budget", type=int, default=60)
    ap.add_argument("--popsize", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    np.seterr(all="ignore")
    for part in a.parts.split(","):
        {"optima": optima, "physical": physical, "compensated": compensated}[part](a.out, a)


if __name__ == "__main__":
    main()
