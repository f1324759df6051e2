"""Sensitivity of the flexible Table 4/5 values to the choices the paper leaves open.

Usage::

    python studies/sensitivity.py DEFAULTS.jsonl OUT.jsonl [--polish 40]
           [--cases dlcc:trapezoid:small,...] [--variants G6,shear,...]

Each variant re-optimizes locally: Nelder-Mead (``--polish`` evaluations)
from the default-settings optimum of the same case in DEFAULTS.jsonl (comma-separated files written
by ``studies/flexible_optima.py``), so the value is a lower bound on the
variant's optimum (DLCC) / an upper bound (minimum time) that is exact when the
optimum does not move to another basin. The "via" spline variant has its own
design space: it runs DE (``--via-budget``) plus the polish from the rigid
"via" optimum.
"""

from __future__ import annotations

import argparse

try:
    from flexible_optima import main as run
except ImportError:  # run from the repository root
    from studies.flexible_optima import main as run

VARIANTS = {
    "G6": ["links.shear_modulus=1.6e6"],
    "shear-paper": ["model.shear=\"paper\""],
    "complete": ["model.kinematics=\"complete\""],
    "el2": ["links.elements=2"],
    "el8": ["links.elements=8"],
    "damping": ["model.damping_stiffness=1e-3"],
    "axial-none": ["model.axial_strain=\"none\""],
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("defaults")
    ap.add_argument("out")
    ap.add_argument("--polish", type=int, default=40)
    ap.add_argument("--via-budget", type=int, default=100)
    ap.add_argument("--cases", default="dlcc:trapezoid:small,dlcc:trapezoid:large,"
                    "min-time:trapezoid:small,min-time:trapezoid:large")
    ap.add_argument("--variants", default=",".join([*VARIANTS, "via"]))
    a = ap.parse_args(argv)
    for v in a.variants.split(","):
        if v == "via":
            cases = ",".join(c.replace("trapezoid", "spline") for c in a.cases.split(","))
            run([a.out, "--cases", cases, "--budget", str(a.via_budget), "--popsize", "5",
                 "--polish", str(a.polish), "--spline-parameterization", "via",
                 "--tag", "via"])
            continue
        cases = a.cases.split(",")
        if v == "axial-none":  # only the large model has an axial strain
            cases = [c for c in cases if c.endswith(":large")]
        sets = [x for s in VARIANTS[v] for x in ("--set", s)]
        run([a.out, "--cases", ",".join(cases), "--budget", "0", "--polish", str(a.polish),
             "--start", a.defaults, "--tag", v, *sets])


if __name__ == "__main__":
    main()
