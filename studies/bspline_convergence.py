"""K-convergence of the ``bspline`` profile on the rigid model (issue 11, part 3).

Usage::

    python studies/bspline_convergence.py OUT.json [--ks 4,5,6,8,12,16,24]
        [--de-budget 1200] [--starts 4] [--reference-budget 4000]

For the paper-table3 preset, rigid model, rigid DLCC at T = 2 s and minimum
time at m_tip = 1.5 kg:

* ``bspline`` for each K: DE with a modest budget (``--de-budget``), then
  SLSQP on the exact-gradient epigraph NLP (:mod:`flexarm.planning.smooth`)
  started from the DE optimum, the least-squares fit of the quintic (exactly
  representable), the fit of the previous K's optimum (continuation in K) and
  random points (``--starts`` starts in all). The best
  value re-checked by ``plan`` (every margin, exact kinematics, adapted grid)
  is reported with the wall time of each stage.
* the trapezoid and spline optima (DE, ``--reference-budget``, seeds 0 and 1),
  re-checked with the same exact constraints.

Prints a markdown table and writes every number to OUT.json.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from flexarm.config import load_preset
from flexarm.planning import make, plan
from flexarm.profiles import Quintic

CASES = {"dlcc": {"duration": 2.0}, "min-time": {"payload": 1.5}}


def quintic_fit(sc, objective, kw, K):
    pb = make(sc, objective, "bspline", control_points=K, **kw)
    z = np.linspace(0.0, 1.0, 401)
    q, _, _ = Quintic(pb.profile.n_joints).evaluate(None, z, pb.q0, pb.q1)
    return pb.profile.fit(z, q[0], pb.q0, pb.q1)


def previous_fit(sc, objective, kw, K, prev):
    """Least-squares fit, at K, of the motion of the previous K's optimum (continuation)."""
    if prev is None:
        return None
    pk = make(sc, objective, "bspline", control_points=prev["K"], **kw)
    pb = make(sc, objective, "bspline", control_points=K, **kw)
    z = np.linspace(0.0, 1.0, 801)
    q, _, _ = pk.profile.evaluate(np.asarray(prev["x"]), z, pk.q0, pk.q1)
    return pb.profile.fit(z, q[0], pb.q0, pb.q1)


def bspline_row(sc, objective, kw, K, de_budget, starts, seed=0, prev=None):
    t0 = time.perf_counter()
    de = plan(sc, objective, "bspline", optimizer="de", budget=de_budget, seed=seed,
              control_points=K, **kw)
    t_de = time.perf_counter() - t0
    rows = [de.x, quintic_fit(sc, objective, kw, K)]
    fit = previous_fit(sc, objective, kw, K, prev)
    if fit is not None:
        rows.append(fit)
    x0 = np.vstack(rows)
    t0 = time.perf_counter()
    sq = plan(sc, objective, "bspline", optimizer="slsqp", budget=100_000, seed=seed,
              control_points=K, x0=x0, optimizer_settings={"exact_starts": starts}, **kw)
    t_sq = time.perf_counter() - t0
    best = sq if (sq.feasible and (not de.feasible or (
        sq.value > de.value if objective == "dlcc" else sq.value < de.value))) else de
    return {"K": K, "n_var": int(2 * K), "de_value": de.value, "de_feasible": de.feasible,
            "de_nfev": de.nfev, "de_wall_s": t_de, "slsqp_value": sq.value,
            "slsqp_feasible": sq.feasible, "slsqp_nfev": sq.nfev, "slsqp_wall_s": t_sq,
            "value": best.value, "x": best.x.tolist(),
            "binding": [m.name for m in best.margins if m.is_active()]}


VERIFIED = {  # docs/paper_reproduction.md section 2.1 (4 digits): (za1, zb1, za2, zb2)
    ("dlcc", "trapezoid"): (0.7212, 0.9370, 0.9204, 0.9204),
    ("dlcc", "spline"): (0.5176, 0.9486, 0.9219, 0.9833),
    ("min-time", "trapezoid"): (0.4695, 0.5878, 0.4359, 0.4359),
    ("min-time", "spline"): (0.4458, 0.5837, 0.4463, 0.4804),
}


def recheck_verified(sc, objective, kw, profile, others=()):
    """The verified optimum re-evaluated with the exact constraints, then Nelder-Mead polished.

    The polish optimizes the re-checked value (infeasible designs count as worst)
    from the best feasible of the docs' 4-digit design and ``others`` (e.g. DE
    optima); returns the value at the docs' design and the polished one.
    """
    from scipy.optimize import minimize as nm

    pb = make(sc, objective, profile, **kw)
    sign = -1.0 if objective == "dlcc" else 1.0
    x_doc = np.array(VERIFIED[(objective, profile)])

    def f(x):
        c = pb.candidate(pb.repair(x)[0])
        return sign * c.value if c.feasible else np.inf

    t0 = time.perf_counter()
    start = pb.candidate(x_doc)
    cands = [x_doc, *[np.asarray(o, float) for o in others]]
    x0 = min(cands, key=f)
    res = nm(f, x0, method="Nelder-Mead", options={"maxfev": 600, "xatol": 1e-7,
                                                   "fatol": 1e-10})
    best = pb.candidate(pb.repair(res.x)[0])
    return {"design": x0.tolist(), "value_at_design": start.value,
            "feasible_at_design": start.feasible, "polished": best.value,
            "polished_feasible": best.feasible, "polished_x": best.x.tolist(),
            "wall_s": time.perf_counter() - t0}


def reference_rows(sc, objective, kw, budget):
    out = {}
    for prof in ("trapezoid", "spline"):
        runs = []
        for seed in (0, 1):
            t0 = time.perf_counter()
            r = plan(sc, objective, prof, optimizer="de", budget=budget, seed=seed, **kw)
            runs.append({"seed": seed, "value": r.value, "feasible": r.feasible,
                         "x": r.x.tolist(), "wall_s": time.perf_counter() - t0})
        ver = recheck_verified(sc, objective, kw, prof, [r["x"] for r in runs])
        vals = [r["value"] for r in runs if r["feasible"]]
        if ver["polished_feasible"]:
            vals.append(ver["polished"])
        out[prof] = {"runs": runs, "verified": ver,
                     "best": (max(vals) if objective == "dlcc" else min(vals))
                     if vals else float("nan")}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--ks", default="4,5,6,8,12,16,24")
    ap.add_argument("--de-budget", type=int, default=1200)
    ap.add_argument("--starts", type=int, default=4)
    ap.add_argument("--reference-budget", type=int, default=4000)
    a = ap.parse_args()
    ks = [int(k) for k in a.ks.split(",") if k.strip()]
    sc = load_preset("paper-table3")
    res: dict = {"ks": ks, "de_budget": a.de_budget, "starts": a.starts}
    for objective, kw in CASES.items():
        ref = reference_rows(sc, objective, kw, a.reference_budget)
        rows = []
        for K in ks:
            row = bspline_row(sc, objective, kw, K, a.de_budget, a.starts,
                              prev=rows[-1] if rows else None)
            rows.append(row)
            print(f"{objective} K={K}: DE {row['de_value']:.5g} ({row['de_wall_s']:.1f} s), "
                  f"SLSQP {row['slsqp_value']:.5g} ({row['slsqp_wall_s']:.1f} s)", flush=True)
        res[objective] = {"reference": ref, "bspline": rows}
        with open(a.out, "w") as fh:
            json.dump(res, fh, indent=2)
    for objective in CASES:
        unit = "kg" if objective == "dlcc" else "s"
        r = res[objective]
        print(f"\n{objective}: trapezoid {r['reference']['trapezoid']['best']:.5g} {unit}, "
              f"spline {r['reference']['spline']['best']:.5g} {unit}")
        print(f"| K | DE [{unit}] | DE wall [s] | DE + SLSQP [{unit}] | SLSQP wall [s] | "
              f"bound [{unit}] |")
        print("|---|---|---|---|---|---|")
        for row in r["bspline"]:
            print(f"| {row['K']} | {row['de_value']:.5g} | {row['de_wall_s']:.1f} | "
                  f"{row['value']:.5g} | {row['slsqp_wall_s']:.1f} | (H4) |")


if __name__ == "__main__":
    main()
