"""Rigid rows of paper Tables 4 and 5: optimum checks and hypotheses for the paper's numbers.

Usage::

    python studies/rigid_hypotheses.py OUT.json [--grid 21] [--seeds 3]

Prints and writes (JSON) for the paper-table3 preset, rigid model:

* static holding limits (m_tip with |Q_i(q)| = tau_max at rest) at the start,
  the goal and along the optimal paths;
* DLCC at T = 2 s and minimum time at m_tip = 1.5 kg for the trapezoid and
  both spline parameterizations: DE from several seeds, a dense grid over the
  four design variables polished by Nelder-Mead, and a re-check of every
  margin of the optimum on a 4x denser constraint grid;
* hypotheses: elbow -1, gravity off, torque checked at t = 0 only (and at
  both ends), other T, restricted trapezoid families (za = zb, both joints
  equal, symmetric zb = 1 - za), kinematic limits only.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy.optimize import minimize as sp_minimize

from flexarm.config import load_preset, parse_override
from flexarm.dynamics import rigid
from flexarm.planning import evaluate_candidate, make, plan

PAPER = {"dlcc": {"trapezoid": 8.4, "spline": 8.4},
         "min-time": {"trapezoid": 0.8794, "spline": 1.6583}}


def scen(*sets):
    return load_preset("paper-table3", [parse_override(s) for s in sets])


def static_limit(sc, q):
    """Largest tip mass held at rest in configurations q (N, 2): min over samples."""
    q = np.atleast_2d(q)
    Q0 = rigid.gravity(sc.arm, q)
    Q1 = rigid.gravity(sc.arm, q, payload_mass=1.0) - Q0
    tmax = np.asarray(sc.arm.limits.torque, float)
    with np.errstate(divide="ignore"):
        m = np.where(Q1 != 0, (tmax - np.sign(Q1) * Q0) / np.abs(Q1), np.inf)
    k = np.unravel_index(np.argmin(m), m.shape)
    return float(m[k]), int(k[0]), int(k[1]) + 1


def pairs_grid(levels):
    g = np.linspace(0.02, 0.98, levels)
    return np.array([(a, b) for a in g for b in g if a <= b])


def best_on(pb, X, chunk=4000):
    best_f, best_x = np.inf, None
    for i in range(0, len(X), chunk):
        F, G = pb.evaluate(X[i:i + chunk])
        F = np.where((G <= 0).all(1), F, np.inf)
        k = int(np.argmin(F))
        if F[k] < best_f:
            best_f, best_x = float(F[k]), X[i + k]
    return best_f, best_x


def polish(pb, x, maxfev=800):
    def pen(z):
        F, G = pb.evaluate(np.asarray(z)[None])
        return float(F[0] + 1e3 * np.maximum(G[0], 0).sum())
    r = sp_minimize(pen, x, method="Nelder-Mead",
                    options={"xatol": 1e-8, "fatol": 1e-10, "maxfev": maxfev})
    return pb.repair(np.clip(r.x, pb.xl, pb.xu))[0]


def full_search(sc, objective, profile, levels, seeds, n_random=6, **popt):
    """DE seeds + grid/NM + random-start NM; returns the best design re-checked."""
    payload = 1.5 if objective == "min-time" else None
    pb = make(sc, objective, profile, payload=payload, min_samples=401, **popt)
    fine = make(sc, objective, profile, payload=payload, **popt)
    sign = -1.0 if objective == "dlcc" else 1.0
    t0 = time.perf_counter()
    de = [plan(sc, objective, profile, seed=s, payload=payload, **popt) for s in range(seeds)]
    t_de = time.perf_counter() - t0
    P = pairs_grid(levels)
    Xg = np.hstack([np.repeat(P, len(P), 0), np.tile(P, (len(P), 1))])
    gf, gx = best_on(pb, Xg)
    gxp = polish(fine, gx)
    rng = np.random.default_rng(1)
    rand = fine.repair(rng.uniform(0.05, 0.95, (n_random, 4)))
    starts = [gxp] + [polish(fine, r.x) for r in de] + [polish(fine, x) for x in rand]
    vals = [sign * fine.evaluate(x[None])[0][0] for x in starts]
    k = int(np.argmin([sign * v for v in vals]))
    xb = starts[k]
    c = evaluate_candidate(sc, objective, profile, xb, payload=payload, **popt)
    dense = make(sc, objective, profile, payload=payload, min_samples=8001, **popt)
    cd = dense.candidate(xb)
    return {"de_values": [r.value for r in de], "de_x": [list(r.x) for r in de],
            "de_wall_s": round(t_de, 1), "grid_levels": levels, "grid_points": len(Xg),
            "grid_value": sign * gf, "grid_x": list(gx), "polished_values": vals,
            "best": c.value, "best_x": list(map(float, xb)), "feasible": c.feasible,
            "dense_value": cd.value, "dense_min_margin": min(m.value for m in cd.margins),
            "margins": {m.name: [m.value, m.time, m.joint, m.quantity, m.limit]
                        for m in c.margins if np.isfinite(m.value)},
            "info": {k2: v for k2, v in c.info.items() if isinstance(v, (int, float, str))}}


def dlcc_at_samples(sc, profile, X, zeta_idx, T=2.0, **popt):
    """Closed-form DLCC with the torque checked only at grid samples zeta_idx
    (kinematic limits on the full grid)."""
    pb = make(sc, "dlcc", profile, duration=T, min_samples=401, **popt)
    q, dq, ddq = pb.path(X)
    sel = (slice(None), zeta_idx)
    tau0 = rigid.inverse_dynamics(sc.arm, q[sel], dq[sel] / T, ddq[sel] / T**2, payload_mass=0.0)
    tau1 = rigid.inverse_dynamics(sc.arm, q[sel], dq[sel] / T, ddq[sel] / T**2,
                                  payload_mass=1.0) - tau0
    tmax = np.asarray(sc.arm.limits.torque, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(tau1 > 0, (tmax - tau0) / tau1,
                      np.where(tau1 < 0, (-tmax - tau0) / tau1, np.inf))
    m = up.reshape(len(X), -1).min(1)
    G = pb.rigid_margins(X, T, np.zeros(len(X))).G(("velocity", "acceleration",
                                                      "singularity"))
    m = np.where((G <= 0).all(1), m, -np.inf)
    k = int(np.argmax(m))
    return float(m[k]), list(map(float, X[k]))


def restricted_min_time(sc, kind, levels=51):
    """Min time (m = 1.5) of the trapezoid over a restricted family."""
    pb = make(sc, "min-time", "trapezoid", payload=1.5, min_samples=401)
    g = np.linspace(0.005, 0.995, levels)
    if kind == "za=zb":      # no cruise phase, per-joint switch time
        X = np.array([(a, a, b, b) for a in g for b in g])
    elif kind == "same":     # both joints share (za, zb)
        X = np.array([(a, b, a, b) for a in g for b in g if a <= b])
    elif kind == "symmetric":  # zb = 1 - za per joint
        h = g[g <= 0.5]
        X = np.array([(a, 1 - a, b, 1 - b) for a in h for b in h])
    elif kind == "same+symmetric":
        X = np.array([(a, 1 - a, a, 1 - a) for a in g[g <= 0.5]])
    elif kind == "za=zb=0.5":
        X = np.array([(0.5, 0.5, 0.5, 0.5)])
    f, x = best_on(pb, X)
    if kind in ("za=zb", "same", "symmetric"):  # refine on the 2001-sample grid
        fine = make(sc, "min-time", "trapezoid", payload=1.5)
        lift = {"za=zb": lambda z: (z[0], z[0], z[1], z[1]),
                "same": lambda z: (min(z), max(z), min(z), max(z)),
                "symmetric": lambda z: (z[0], 1 - z[0], z[1], 1 - z[1])}[kind]
        z0 = {"za=zb": (x[0], x[2]), "same": (x[0], x[1]), "symmetric": (x[0], x[2])}[kind]

        def pen(z):
            F, G = fine.evaluate(np.array(lift(z))[None])
            return float(F[0] + 1e3 * np.maximum(G[0], 0).sum())
        r = sp_minimize(pen, z0, method="Nelder-Mead", options={"xatol": 1e-7, "maxfev": 300})
        if r.fun <= f:
            f, x = float(r.fun), np.array(lift(r.x))
    return f, list(map(float, x))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--grid", type=int, default=21)
    ap.add_argument("--seeds", type=int, default=3)
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    R: dict = {}
    base = scen()
    pb = make(base, "dlcc", "trapezoid")
    R["joint_endpoints"] = {"q0": list(pb.q0), "q1": list(pb.q1)}
    R["static_limit"] = {n: static_limit(base, q) for n, q in (("start", pb.q0),
                                                                ("goal", pb.q1))}
    R["static_limit_elbow-1"] = {}
    sc_e = scen("task.elbow=-1")
    pe = make(sc_e, "dlcc", "trapezoid")
    R["static_limit_elbow-1"] = {n: static_limit(sc_e, q) for n, q in (("start", pe.q0),
                                                                       ("goal", pe.q1))}
    print(json.dumps(R), flush=True)
    # main optima
    cases = [("dlcc", "trapezoid", {}), ("dlcc", "spline", {"parameterization": "blend"}),
             ("dlcc", "spline", {"parameterization": "via"}),
             ("min-time", "trapezoid", {}),
             ("min-time", "spline", {"parameterization": "blend"}),
             ("min-time", "spline", {"parameterization": "via"})]
    for obj, prof, popt in cases:
        key = f"{obj}:{prof}:{popt.get('parameterization', '')}"
        R[key] = full_search(base, obj, prof, a.grid, a.seeds, **popt)
        xb = np.array(R[key]["best_x"])
        q = make(base, obj, prof, **popt).path(xb[None])[0][0]
        R[key]["static_limit_along_path"] = static_limit(base, q)
        print(key, json.dumps({k: R[key][k] for k in ("de_values", "grid_value", "best",
                                                       "dense_value", "dense_min_margin")}),
              flush=True)
    # hypotheses, DLCC (paper 8.4 for both profiles)
    H: dict = {}
    for label, sets in (("elbow -1", ["task.elbow=-1"]), ("gravity 0", ["gravity=0"])):
        sc = scen(*sets)
        for prof, popt in (("trapezoid", {}), ("spline", {"parameterization": "blend"}),
                           ("spline", {"parameterization": "via"})):
            vals = [plan(sc, "dlcc", prof, seed=s, budget=2000, **popt).value
                    for s in range(1)]
            H[f"dlcc {label} {prof} {popt.get('parameterization', '')}"] = vals
            vals = [plan(sc, "min-time", prof, seed=s, payload=1.5, budget=2000, **popt).value
                    for s in range(1)]
            H[f"min-time {label} {prof} {popt.get('parameterization', '')}"] = vals
    rng = np.random.default_rng(0)
    Xr = rng.uniform(0.01, 0.99, (5000, 4))
    Xr[:, 0::2], Xr[:, 1::2] = np.minimum(Xr[:, 0::2], Xr[:, 1::2]), \
        np.maximum(Xr[:, 0::2], Xr[:, 1::2])
    for prof, popt in (("trapezoid", {}), ("spline", {"parameterization": "blend"}),
                       ("spline", {"parameterization": "via"})):
        n = make(base, "dlcc", prof, min_samples=401, **popt).zeta.size
        for label, idx in (("t=0 only", [0]), ("t=0 and T only", [0, n - 1])):
            H[f"dlcc torque {label} {prof} {popt.get('parameterization', '')}"] = \
                dlcc_at_samples(base, prof, Xr, idx, **popt)
    for T in (2.0, 2.5, 3.0, 4.0, 6.0, 10.0):
        for prof, popt in (("trapezoid", {}), ("spline", {"parameterization": "blend"})):
            H[f"dlcc T={T} {prof}"] = plan(base, "dlcc", prof, seed=0, duration=T,
                                           **popt).value
    for kind in ("za=zb", "same", "symmetric", "same+symmetric", "za=zb=0.5"):
        H[f"min-time trapezoid family {kind}"] = restricted_min_time(base, kind)
    # kinematic limits only: torque limit made irrelevant
    sc = scen("limits.torque=[1e9, 1e9]")
    for prof, popt in (("trapezoid", {}), ("spline", {"parameterization": "blend"}),
                       ("spline", {"parameterization": "via"})):
        H[f"min-time kinematic only {prof} {popt.get('parameterization', '')}"] = \
            plan(sc, "min-time", prof, seed=0, payload=1.5, budget=2000, **popt).value
    R["hypotheses"] = H
    for k, v in H.items():
        print(k, v, flush=True)
    R["wall_s"] = round(time.perf_counter() - t0, 1)
    with open(a.out, "w") as fh:
        json.dump(R, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
