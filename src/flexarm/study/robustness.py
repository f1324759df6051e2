"""Sensitivity curves of a plan: its motion re-simulated over each parameter's relative error.

``flexarm robustness RUN_DIR --vary KEY=LO:HI:N`` reads the motion of a plan (or
of a simulation) from ``RUN_DIR/result.json`` (profile, options, design vector,
T, payload) and simulates that same motion on the scenario with KEY scaled by
each of N factors in [LO, HI] (:func:`flexarm.perturb.scaled`; one key at a time,
the others nominal), through :func:`flexarm.simulation.simulate`: the shaper of
a shaped plan keeps the frequency it was tuned to. Each point gives

``residual_amplitude``, ``settling_time``
    over the hold (``task.settle_time``; nan without a hold, 0 on the rigid model);
``peak_torque``
    max over joints and samples of |tau_j| / tau_max,j (1 = the limit);
``worst_margin``, ``worst_constraint``
    the smallest constraint margin (< 0: the motion breaks that constraint).

The points are independent and evaluated through the executor layer
(:mod:`flexarm.executors`); results are in input order whatever the workers.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flexarm.arm import Scenario
from flexarm.errors import ConfigError, FlexarmError
from flexarm.perturb import FactorRange, check_keys, scaled

__all__ = ["COLUMNS", "Motion", "SensitivityResult", "evaluate_point", "load_motion",
           "sensitivity"]

COLUMNS = ("key", "factor", "residual_amplitude", "settling_time", "peak_torque",
           "worst_margin", "worst_constraint", "feasible", "tip_error_final", "error")
"""Columns of ``robustness.csv``."""


@dataclass(frozen=True)
class Motion:
    """A motion to re-simulate: the nominal scenario (payload and T of the run) and the
    profile.

    Attributes
    ----------
    scenario : Scenario
        With the run's payload (mass, inertia) and T as ``task.duration``.
    profile : str
    x : array, shape (n_params,)
    profile_options : dict
        Including a shaper's tuned frequency and damping.
    source : str
        Where it was read from.
    """

    scenario: Scenario
    profile: str
    x: np.ndarray
    profile_options: dict = field(default_factory=dict)
    source: str = ""


def load_motion(run_dir: str | Path) -> Motion:
    """The motion of a ``flexarm plan`` or ``flexarm simulate`` output directory.

    Raises
    ------
    ConfigError
        No readable result.json, or a run that is not a prescribed profile motion
        (a bound's nodal motion, an open-loop run): not supported.
    """
    from dataclasses import replace

    from flexarm.config import scenario_from_dict

    path = Path(run_dir) / "result.json"
    try:
        data = json.loads(path.read_text("utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError("RUN_DIR", str(run_dir), f"holds no readable result.json ({exc})") \
            from None
    if data.get("command") == "simulate":
        if data.get("mode") != "prescribed":
            raise ConfigError("RUN_DIR", str(run_dir), "is an open-loop simulation: only a "
                              "prescribed profile motion can be re-simulated")
        sc = scenario_from_dict(data["scenario"])
        return Motion(sc, data["profile"], np.asarray(data["params"] or [], float),
                      dict(data.get("profile_options") or {}), str(path))
    if "objective" not in data or "profile" not in data or data.get("x") is None:
        raise ConfigError("RUN_DIR", str(run_dir), "is not the output of flexarm plan or "
                          "flexarm simulate (a bound's motion is not supported yet)")
    if not data.get("feasible") and data.get("payload") is None:
        raise ConfigError("RUN_DIR", str(run_dir), "holds no motion (infeasible plan)")
    sc = scenario_from_dict(data["scenario"])
    ti = (data.get("settings") or {}).get("tip_inertia") or {}
    mass = float(data["payload"])
    inertia = float(ti.get("constant", sc.arm.payload.inertia)) \
        + float(ti.get("radius", 0.0)) ** 2 * mass
    sc = replace(sc, arm=sc.arm.with_payload(mass, inertia),
                 task=replace(sc.task, duration=float(data["duration"])))
    return Motion(sc, data["profile"], np.asarray(data["x"], float),
                  dict(data.get("profile_options") or {}), str(path))


def evaluate_point(item: tuple[Motion, str, float]) -> dict[str, Any]:
    """One re-simulation: the motion on the scenario with ``key`` scaled by ``factor``.

    A failed simulation (divergence, a pose out of reach) is a row with nan values,
    ``feasible`` False and its message in ``error``.
    """
    from flexarm.simulation import simulate

    motion, key, factor = item
    row: dict[str, Any] = {"key": key, "factor": float(factor)}
    try:
        sc = scaled(motion.scenario, {key: factor}, "--vary")
        sim = simulate(sc, motion.profile, motion.x, **motion.profile_options)
    except FlexarmError as exc:
        row.update(residual_amplitude=math.nan, settling_time=math.nan, peak_torque=math.nan,
                   worst_margin=math.nan, worst_constraint="", feasible=False,
                   tip_error_final=math.nan, error=str(exc))
        return row
    hold = sim.hold
    ts = math.nan if hold is None or hold.settling_time is None else float(hold.settling_time)
    worst = min(sim.margins, key=lambda mg: mg.value)
    lim = np.asarray(sc.arm.limits.torque, float)
    row.update(residual_amplitude=math.nan if hold is None else float(hold.residual_amplitude),
               settling_time=ts, peak_torque=float(np.max(sim.peak_torque / lim)),
               worst_margin=float(worst.value), worst_constraint=worst.name,
               feasible=bool(sim.feasible), tip_error_final=float(sim.tip_error_final),
               error="")
    return row


@dataclass(frozen=True)
class SensitivityResult:
    """Rows of a sensitivity study, one per (key, factor), in the order of the ranges.

    Attributes
    ----------
    motion : Motion
    ranges : tuple of FactorRange
    rows : tuple of dict
        :data:`COLUMNS` each.
    nominal : dict
        The row at factor 1 (every key nominal).
    limits : dict
        ``tolerance`` (epsilon, m), ``settle_band`` (m), ``settle_time`` (the hold, s),
        ``torque`` (1: tau_max), ``margin`` (0).
    wall_s : float
    """

    motion: Motion
    ranges: tuple[FactorRange, ...]
    rows: tuple[dict, ...]
    nominal: dict
    limits: dict
    wall_s: float = 0.0

    def curves(self, key: str) -> dict[str, np.ndarray]:
        """Column arrays of one key's rows (``factor``, ``residual_amplitude``, ...)."""
        rows = [r for r in self.rows if r["key"] == key]
        return {c: np.array([r[c] for r in rows]) for c in COLUMNS if c not in ("key",)}

    def summary(self) -> str:
        lines = [f"sensitivity of {self.motion.profile} motion ({self.motion.source}): "
                 f"nominal worst margin {self.nominal['worst_margin']:+.4g} "
                 f"({self.nominal['worst_constraint']})"]
        for rg in self.ranges:
            c = self.curves(rg.key)
            bad = c["factor"][~c["feasible"].astype(bool)]
            text = "feasible over the whole range" if bad.size == 0 else \
                f"infeasible at {bad.size} of {c['factor'].size} factors " \
                f"({bad.min():.4g}..{bad.max():.4g})"
            lines.append(f"  {rg.key} x [{rg.lo:g}, {rg.hi:g}]: worst margin "
                         f"{np.nanmin(c['worst_margin']):+.4g}; {text}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {"command": "robustness", "source": self.motion.source,
                "profile": self.motion.profile, "x": self.motion.x.tolist(),
                "profile_options": dict(self.motion.profile_options),
                "ranges": [r.to_dict() for r in self.ranges], "limits": dict(self.limits),
                "nominal": dict(self.nominal), "rows": [dict(r) for r in self.rows],
                "wall_s": self.wall_s}


def sensitivity(motion: Motion, ranges, workers: Any = 1) -> SensitivityResult:
    """Re-simulate ``motion`` over every factor of every range (module docstring).

    Parameters
    ----------
    motion : Motion
    ranges : sequence of FactorRange
        With ``n`` points each.
    workers : int, str or Executor
        :func:`flexarm.executors.get_executor`.
    """
    import time

    from flexarm.executors import executor_context

    ranges = tuple(ranges)
    if not ranges:
        raise ConfigError("--vary", None, "give at least one KEY=LO:HI:N")
    check_keys(motion.scenario, [r.key for r in ranges], "--vary")
    items = [(motion, ranges[0].key, 1.0)]
    items += [(motion, r.key, float(f)) for r in ranges for f in r.factors()]
    t0 = time.perf_counter()
    with executor_context(workers) as ex:
        rows = ex.map(evaluate_point, items)
    task = motion.scenario.task
    limits = {"tolerance": task.tolerance, "settle_band": task.settle_band,
              "settle_time": task.settle_time, "torque": 1.0, "margin": 0.0}
    nominal = dict(rows[0], key="nominal")
    return SensitivityResult(motion, ranges, tuple(rows[1:]), nominal, limits,
                             time.perf_counter() - t0)
