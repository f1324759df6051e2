"""Flexible-model optima of paper Tables 4 and 5 (DE global search + Nelder-Mead polish).

Usage::

    python studies/flexible_optima.py OUT.jsonl [--cases dlcc:trapezoid:small,...]
           [--budget 160] [--popsize 4] [--seed 0] [--polish 120]
           [--start rigid|FILE.jsonl] [--set KEY=VALUE ...] [--tag NAME]
           [--spline-parameterization blend|via]

For each case (objective:profile:model) it

1. plans the rigid optimum (closed forms, DE, default budget) and evaluates it
   on the flexible model (a feasible design, hence a bound);
2. runs :func:`flexarm.planning.plan` with DE (``--budget`` design vectors,
   population ``--popsize`` x 4), unless ``--budget 0``;
3. polishes the best of the two (or the design of the same case in
   ``--start FILE``) with Nelder-Mead on the penalized objective
   (``--polish`` evaluations);
4. re-checks the final design with every margin (``evaluate_candidate``).

Appends one JSON line per case to OUT.jsonl (values, designs, active
constraints, simulations, wall times).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy.optimize import minimize as sp_minimize

from flexarm.config import load_preset, parse_override
from flexarm.planning import evaluate_candidate, make, plan

PAYLOAD = {"dlcc": None, "min-time": 1.5}


def active(c):
    return [{"name": m.name, "joint": m.joint, "t": round(m.time, 4), "margin": m.value}
            for m in c.margins if m.is_active()]


def run_case(objective, profile, kind, overrides, a, starts):
    popt = {"parameterization": a.spline_parameterization} if profile == "spline" else {}
    payload = PAYLOAD[objective]
    t0 = time.perf_counter()
    key = f"{objective}:{profile}:{kind}"
    rr = None
    if not (a.budget == 0 and key in starts):  # a polish-only run needs no rigid optimum
        rig = load_preset("paper-table3", overrides + [parse_override('model.kind="rigid"')])
        rr = plan(rig, objective, profile, seed=0, payload=payload, **popt)
    sc = load_preset("paper-table3", overrides + [parse_override(f'model.kind="{kind}"')])
    pb = make(sc, objective, profile, payload=payload, **popt)
    sign = -1.0 if objective == "dlcc" else 1.0

    def f(x):
        F, G = pb.evaluate(np.asarray(x)[None])
        return float(F[0] + 1e3 * np.maximum(G[0], 0).sum())

    cands = {} if rr is None else {"rigid_x": np.asarray(rr.x)}
    if key in starts:
        cands["start"] = np.asarray(starts[key])
    vals = {k: f(x) for k, x in cands.items()}
    out = {"case": key, "tag": a.tag, "overrides": a.overrides, "popt": popt}
    if rr is not None:
        out.update(rigid_value=rr.value, rigid_x=list(rr.x),
                   rigid_x_on_model=sign * vals["rigid_x"])
    if "start" in vals:
        out["start_on_model"] = sign * vals["start"]
    if a.budget:
        r = plan(sc, objective, profile, seed=a.seed, budget=a.budget, payload=payload,
                 optimizer_settings={"popsize": a.popsize}, **popt)
        cands["de"] = np.asarray(r.x)
        vals["de"] = f(r.x)
        out.update(de_value=r.value, de_x=list(r.x), de_nfev=r.nfev,
                   de_wall=round(r.wall_s, 1))
    best = min(vals, key=vals.get)
    nm_evals = 0
    x = cands[best]
    if a.polish:
        res = sp_minimize(f, x, method="Nelder-Mead",
                          options={"maxfev": a.polish, "xatol": 1e-4, "fatol": 1e-5,
                                   "initial_simplex": x + np.vstack([np.zeros(4),
                                                                     0.03 * np.eye(4)])})
        nm_evals = int(res.nfev)
        if res.fun <= vals[best]:
            x = pb.repair(np.clip(res.x, pb.xl, pb.xu))[0]
    c = evaluate_candidate(sc, objective, profile, x, payload=payload, **popt)
    out.update(start_of_polish=best, polish_nfev=nm_evals, value=c.value,
               feasible=c.feasible, x=list(map(float, c.x)), active=active(c),
               n_sim=pb.n_sim, wall_s=round(time.perf_counter() - t0, 1))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--cases", default=",".join(
        f"{o}:{p}:{k}" for o in ("dlcc", "min-time") for p in ("trapezoid", "spline")
        for k in ("small", "large")))
    ap.add_argument("--budget", type=int, default=160)
    ap.add_argument("--popsize", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--polish", type=int, default=120)
    ap.add_argument("--start", default="rigid", help="rigid, or JSONL files (comma-separated)")
    ap.add_argument("--tag", default="default")
    ap.add_argument("--spline-parameterization", default="blend")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    a = ap.parse_args(argv)
    overrides = [parse_override(s) for s in a.overrides]
    starts, best = {}, {}
    if a.start != "rigid":  # best feasible default-settings design per case
        for path in a.start.split(","):
            with open(path) as fh:
                for line in fh:
                    d = json.loads(line)
                    if d.get("overrides") or not d.get("feasible") \
                            or d.get("popt", {}).get("parameterization", "blend") != "blend":
                        continue
                    v = -d["value"] if d["case"].startswith("dlcc") else d["value"]
                    if v < best.get(d["case"], np.inf):
                        best[d["case"]], starts[d["case"]] = v, d["x"]
    for case in a.cases.split(","):
        objective, profile, kind = case.split(":")
        row = run_case(objective, profile, kind, overrides, a, starts)
        with open(a.out, "a") as fh:
            fh.write(json.dumps(row) + "\n")
        print(json.dumps({k: row.get(k) for k in ("case", "tag", "rigid_value",
                                                  "rigid_x_on_model", "start_on_model",
                                                  "value", "wall_s")}), flush=True)


if __name__ == "__main__":
    main()
