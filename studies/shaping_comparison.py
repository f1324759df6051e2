"""Input shaping against optimal and robust plans (issue 23, part 4), reduced study.

Rows, all on table3-physical (T = 2 s, 0.5 s hold, 1 % modal damping):

* ``trapezoid``: the rigid DLCC optimum of the trapezoid family (the classical plan);
* ``trapezoid+zv``, ``trapezoid+zvd``: the rigid DLCC optimum of the shaped trapezoid,
  the shaper tuned to the first locked-joint mode at the start pose carrying the
  unshaped plan's payload (the payload it is built for);
* ``settled``: the DLCC optimum of the trapezoid on the flexible model with the hold;
* ``robust settled``: the same over links.stiffness x [0.8, 1.2] and payload.mass x
  [0.9, 1.1] (nominal + 4 corners).

Each row's motion is then simulated on the flexible model at every model of that robust
set (payload = the row's payload times the model's payload factor): residual amplitude
and settling time at the nominal model, the worst margin over the set and where. The
sensitivity curves over the stiffness go into one figure.

Reduced by default (small model, 2 elements per link, 4 ms steps, 501 samples, budgets
of 40 flexible designs) so that it runs in minutes; ``--full`` uses the large model with
the preset's settings and the default budgets (hours; not run for the note).

    .venv/bin/python studies/shaping_comparison.py --out runs/shaping
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from flexarm import shaping
from flexarm.config import load_preset
from flexarm.perturb import FactorRange, scaled
from flexarm.planning.api import plan
from flexarm.planning.robust import ModelSet
from flexarm.simulation import simulate
from flexarm.study.robustness import Motion, sensitivity
from flexarm.study.robustness_plots import sensitivity_figure

ROBUST = (FactorRange("links.stiffness", 0.8, 1.2), FactorRange("payload.mass", 0.9, 1.1))


def _flexible(full: bool):
    if full:
        return load_preset("table3-physical", [("model.kind", "large")])
    return load_preset("table3-physical", [("model.kind", "small"), ("links.elements", 2),
                                           ("model.time_step", 0.004), ("model.grid", 501)])


def _check(sc, profile, x, popts, mass, models):
    """Hold metrics at the nominal model, worst margin over the set and its model."""
    worst = (np.inf, "", None)
    nominal = None
    for f in models:
        s = scaled(sc, {"links.stiffness": f["links.stiffness"]})
        s = replace(s, arm=s.arm.with_payload(mass * f["payload.mass"]))
        sim = simulate(s, profile, x, **popts)
        mg = min(sim.margins, key=lambda m: m.value)
        if mg.value < worst[0]:
            worst = (float(mg.value), mg.name, f)
        if nominal is None:
            nominal = sim
    hold = nominal.hold
    nom = min(nominal.margins, key=lambda m: m.value)
    return {"residual_amplitude_mm": 1e3 * hold.residual_amplitude,
            "settling_time_s": hold.settling_time, "nominal_worst_margin": float(nom.value),
            "nominal_worst_constraint": nom.name, "worst_margin": worst[0],
            "worst_constraint": worst[1], "worst_model": worst[2]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--budget", type=int, default=None)
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    flex = _flexible(args.full)
    rigid = replace(flex, model=replace(flex.model, kind="rigid"))
    budget = args.budget or (None if args.full else 40)
    models = ModelSet(ROBUST).factors()
    rows, motions = [], []

    def record(label, res, sc, seconds, n_models=1):
        popts = dict(res.profile_options)
        chk = _check(flex, "trapezoid", res.x, popts, res.value, models)
        rows.append({"row": label, "payload_kg": res.value, "feasible_planned": res.feasible,
                     "evaluations": res.nfev * n_models, "wall_s": seconds, **chk})
        motions.append((label, Motion(replace(flex, arm=flex.arm.with_payload(res.value)),
                                      "trapezoid", res.x, popts, label)))
        print(json.dumps(rows[-1], default=str), flush=True)

    t = time.perf_counter()
    base = plan(rigid, "dlcc", "trapezoid", budget=4000, seed=0)
    record("trapezoid", base, rigid, time.perf_counter() - t)
    tuned = replace(flex, arm=flex.arm.with_payload(base.value))
    for kind in ("zv", "zvd"):
        t = time.perf_counter()
        popts = shaping.resolve_options(tuned, {"shaper": kind})
        res = plan(rigid, "dlcc", "trapezoid", budget=4000, seed=0, **popts)
        record(f"trapezoid+{kind}", res, rigid, time.perf_counter() - t)
    t = time.perf_counter()
    res = plan(flex, "dlcc", "trapezoid", budget=budget, seed=0, fidelity="full",
               workers=args.workers, x0=base.x)
    record("settled", res, flex, time.perf_counter() - t)
    t = time.perf_counter()
    res_r = plan(flex, "dlcc", "trapezoid", budget=budget, seed=0, fidelity="full",
                 workers=args.workers, x0=res.x, robust=ModelSet(ROBUST))
    record("robust settled", res_r, flex, time.perf_counter() - t, len(models))
    curves = [sensitivity(m, [FactorRange("links.stiffness", 0.7, 1.3, 7, "--vary")],
                          workers=args.workers) for _, m in motions]
    sensitivity_figure(args.out / "shaping_sensitivity.png", curves,
                       [lab for lab, _ in motions])
    (args.out / "shaping_comparison.json").write_text(json.dumps(
        {"rows": rows, "curves": [c.to_dict() for c in curves]}, indent=1, default=str))


if __name__ == "__main__":
    main()
