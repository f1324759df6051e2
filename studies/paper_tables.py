"""Paper Tables 4 and 5 on the paper-table3 preset (Esfandiar & Korayem 2016, Sec. 5).

Usage::

    python studies/paper_tables.py OUT.md [--budget N] [--flex-budget N] [--grid N]
           [--seeds K] [--models rigid,small,large] [--set KEY=VALUE ...]

For each profile (trapezoid, spline) and model it computes the DLCC at T = 2 s
(Table 4) and the minimum time with m_tip = 1.5 kg (Table 5) with
:func:`flexarm.planning.plan`, and for the rigid model verifies the optimum
independently: a dense grid over the four design variables (every za <= zb
pair on ``--grid`` levels, constraints on a 401-sample grid) polished by
Nelder-Mead, then re-evaluated on the dense constraint grid. For the flexible
models it also reports the rigid optimum re-simulated on the flexible model
(a feasible design, hence a bound). Writes OUT.md and OUT.csv.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize as sp_minimize

from flexarm.config import load_preset, parse_override
from flexarm.dynamics import rigid
from flexarm.planning import evaluate_candidate, make, plan

PAPER = {("dlcc", "trapezoid"): {"rigid": 8.4, "small": 6.9, "large": 5.6},
         ("dlcc", "spline"): {"rigid": 8.4, "small": 3.3, "large": 2.4},
         ("min-time", "trapezoid"): {"rigid": 0.8794, "small": 0.9152, "large": 1.5603},
         ("min-time", "spline"): {"rigid": 1.6583, "small": 1.7562, "large": 2.2011}}


def grid_check(scenario, objective, profile, levels, payload):
    """Best design on a dense grid of (za, zb) pairs per joint, polished by Nelder-Mead."""
    pb = make(scenario, objective, profile, payload=payload, min_samples=401)
    g = np.linspace(0.01, 0.99, levels)
    pairs = np.array([(a, b) for a in g for b in g if a <= b])
    best_f, best_x = np.inf, None
    for i in range(len(pairs)):
        X = np.hstack([np.repeat(pairs[i:i + 1], len(pairs), 0), pairs])
        F, G = pb.evaluate(X)
        F = np.where((G <= 0).all(1), F, np.inf)
        k = int(np.argmin(F))
        if F[k] < best_f:
            best_f, best_x = float(F[k]), X[k]
    fine = make(scenario, objective, profile, payload=payload)

    def pen(x):
        F, G = fine.evaluate(x[None])
        return F[0] + 1e3 * np.maximum(G[0], 0).sum()

    r = sp_minimize(pen, best_x, method="Nelder-Mead",
                    options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 3000})
    x = fine.repair(r.x)[0]
    c = fine.candidate(x)
    return float(fine.value_of(best_f)), c


def static_limit(scenario):
    pb = make(scenario, "dlcc", "trapezoid")
    out = {}
    for name, q in (("start", pb.q0), ("goal", pb.q1)):
        Q0 = rigid.gravity(scenario.arm, q)
        Q1 = rigid.gravity(scenario.arm, q, payload_mass=1.0) - Q0
        out[name] = float(np.min((np.array(scenario.arm.limits.torque) - np.abs(Q0)) / Q1))
    return out


def fmt_margins(margins):
    act = [m for m in margins if m.is_active()]
    return "; ".join(f"{m.name} (joint {m.joint}, t={m.time:.3g} s)" if m.joint else
                     f"{m.name} (t={m.time:.3g} s)" for m in act) or "none"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--budget", type=int, default=None, help="rigid budget (default plan's)")
    ap.add_argument("--flex-budget", type=int, default=0,
                    help="flexible optimizer budget (0: only re-simulate the rigid optimum)")
    ap.add_argument("--grid", type=int, default=24, help="grid levels per design variable")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--models", default="rigid,small,large")
    ap.add_argument("--profiles", default="trapezoid,spline")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    a = ap.parse_args(argv)
    overrides = [parse_override(s) for s in a.overrides]
    base = load_preset("paper-table3", overrides)
    rows = []
    lines = ["# Paper Tables 4 and 5 (paper-table3)", "",
             f"overrides: {a.overrides or 'none'}", ""]
    st = static_limit(base)
    lines += [f"static holding limit (rest, joint torque = tau_max): start {st['start']:.4f} kg,"
              f" goal {st['goal']:.4f} kg", ""]
    rigid_opt = {}
    for objective, payload in (("dlcc", None), ("min-time", 1.5)):
        for profile in a.profiles.split(","):
            for model in a.models.split(","):
                sc = load_preset("paper-table3",
                                 overrides + [parse_override(f'model.kind="{model}"')])
                t0 = time.perf_counter()
                if model == "rigid":
                    vals = []
                    for seed in range(a.seeds):
                        r = plan(sc, objective, profile, seed=seed, budget=a.budget,
                                 payload=payload)
                        vals.append(r.value)
                    rigid_opt[(objective, profile)] = r.x
                    gv, gc = grid_check(sc, objective, profile, a.grid, payload)
                    wall = time.perf_counter() - t0
                    rows.append({"objective": objective, "profile": profile, "model": model,
                                 "value": r.value, "paper": PAPER[(objective, profile)][model],
                                 "unit": r.unit, "x": np.round(r.x, 6).tolist(),
                                 "active": fmt_margins(r.margins), "seeds": vals,
                                 "grid": gv, "grid_polished": gc.value,
                                 "grid_x": np.round(gc.x, 6).tolist(),
                                 "grid_feasible": gc.feasible, "wall_s": round(wall, 1),
                                 "nfev": r.nfev})
                else:
                    x0 = rigid_opt.get((objective, profile))
                    c = evaluate_candidate(sc, objective, profile, x0, payload=payload) \
                        if x0 is not None else None
                    row = {"objective": objective, "profile": profile, "model": model,
                           "rigid_x_value": c.value if c else None,
                           "rigid_x_active": fmt_margins(c.margins) if c else "",
                           "paper": PAPER[(objective, profile)][model]}
                    if a.flex_budget:
                        r = plan(sc, objective, profile, seed=0, budget=a.flex_budget,
                                 payload=payload)
                        row.update(value=r.value, unit=r.unit, x=np.round(r.x, 6).tolist(),
                                   active=fmt_margins(r.margins), nfev=r.nfev,
                                   n_model_evals=r.n_model_evals)
                    row["wall_s"] = round(time.perf_counter() - t0, 1)
                    rows.append(row)
    keys = sorted({k for r in rows for k in r})
    with open(Path(a.out).with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow(r)
    lines += ["| objective | profile | model | flexarm | paper | active constraints | check |",
              "|---|---|---|---|---|---|---|"]
    for r in rows:
        val = r.get("value")
        chk = (f"grid {r['grid']:.5g}, polished {r['grid_polished']:.5g}" if "grid" in r
               else f"rigid optimum on this model: {r.get('rigid_x_value')}")
        lines.append(f"| {r['objective']} | {r['profile']} | {r['model']} | "
                     f"{'' if val is None else f'{val:.5g}'} | {r['paper']} | "
                     f"{r.get('active', r.get('rigid_x_active', ''))} | {chk} |")
    Path(a.out).write_text("\n".join(lines) + "\n")
    return rows


if __name__ == "__main__":
    main()
