"""The optimal motions in the plane: arm snapshots of several runs side by side (issue 20).

Usage::

    python studies/free_motion_figure.py OUT.png RUN_DIR[=LABEL] [RUN_DIR[=LABEL] ...]
        [--snapshots 9]

Each RUN_DIR is the output of ``flexarm plan`` or ``flexarm simulate`` (its
``timeseries.csv`` and ``config.toml``). Per run one panel: the rigid arm (joint angles
q(t)) at ``--snapshots`` equally spaced instants, light to dark, the tip path (the
flexible tip where the run has one, else the rigid one), the start and goal points, and
the payload in the title (``result.json``'s value for a DLCC plan, else its payload).
"""

from __future__ import annotations

import argparse
import csv
import json
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from flexarm import kinematics  # noqa: E402


def load(run: Path) -> dict:
    with open(run / "timeseries.csv") as fh:
        rows = list(csv.DictReader(fh))
    cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    cfg = tomllib.loads((run / "config.toml").read_text())
    res = json.loads((run / "result.json").read_text())
    m = sum(1 for k in cols if k.startswith("q") and k[1:].isdigit())
    return {"t": cols["t"], "q": np.stack([cols[f"q{j + 1}"] for j in range(m)], 1),
            "tip": np.stack([cols["tip_x"], cols["tip_z"]], 1),
            "lengths": np.array([lk["length"] for lk in cfg["links"]]),
            "task": cfg["task"], "result": res, "kind": cfg["model"]["kind"],
            "payload": float(cfg.get("payload", {}).get("mass", 0.0))}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--snapshots", type=int, default=9)
    a = ap.parse_args()
    runs = [(Path(r.split("=")[0]), r.split("=", 1)[1] if "=" in r else r) for r in a.runs]
    fig, axes = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 4.4), squeeze=False)
    for ax, (run, label) in zip(axes[0], runs, strict=True):
        d = load(run)
        idx = np.linspace(0, d["t"].size - 1, a.snapshots).round().astype(int)
        for n, i in enumerate(idx):
            pts = kinematics.joint_positions(d["lengths"], d["q"][i])
            shade = 0.25 + 0.75 * n / max(1, len(idx) - 1)
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=(0.1, 0.2, 0.6, shade), ms=3, lw=1.5)
        ax.plot(d["tip"][:, 0], d["tip"][:, 1], color="tab:red", lw=1, label="tip path")
        ax.plot(*d["task"]["start"], "ks", ms=6, label="start")
        ax.plot(*d["task"]["goal"], "k*", ms=9, label="goal")
        res = d["result"]
        mass = res["value"] if res.get("objective") == "dlcc" else d["payload"]
        ax.set_title(f"{label}\n{d['kind']} model, payload {mass:.4g} kg", fontsize=9)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_xlabel("x [m]")
    axes[0][0].set_ylabel("z [m]")
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print(a.out)


if __name__ == "__main__":
    main()
