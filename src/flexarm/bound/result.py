"""BoundResult: the optimal-control bound, its dense re-check and its solver report."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexarm.arm import Scenario
from flexarm.models import Response
from flexarm.planning.constraints import Margin
from flexarm.results import Outcome

__all__ = ["VIOLATION_TOL", "BoundResult"]

VIOLATION_TOL = 1e-3
"""Largest relative violation on the dense re-check that still counts as feasible."""


@dataclass(frozen=True)
class BoundResult:
    """Result of :func:`flexarm.bound.bound`.

    Attributes
    ----------
    objective : {"dlcc", "min-time", "min-effort"}
    value : float
        Optimal tip mass (kg), transfer time (s) or peak |tau|/tau_max (1); nan if the
        solver did not converge.
    unit : str
    feasible : bool
        The solver converged and the dense re-check's worst violation is at most
        :data:`VIOLATION_TOL` (relative).
    duration : float
        T, s.
    payload : float
        Tip mass, kg.
    q_start, q_goal : arrays, shape (m,)
    intervals : int
        N.
    jerk : float or None
        Jerk bound, rad/s^3.
    solver_status : str
        IPOPT's return status (``status`` is the result's :class:`~flexarm.results.Outcome`).
    iterations : int
    solve_s : float
        IPOPT wall time, s.
    margins : tuple of Margin
        Every margin of the dense re-check (planning layer's code).
    max_violation : float
        max(0, -min margin) over the re-check, relative.
    recheck_samples : int
        Samples of the dense re-check grid.
    nodes_t : array, shape (N + 1,)
    nodes_q, nodes_dq : arrays, shape (N + 1, m)
    controls_a0, controls_a1 : arrays, shape (N, m)
        The transcription's accelerations at the start and end of each interval (linear
        in between).
    response : Response
        Rigid model response on the dense grid.
    scenario : Scenario
    wall_s : float
        Total wall time (build, solve, re-check), s.
    info : dict
        ``holding_margin``, ``refine``, ``tol``, ``max_iter``; dlcc: ``mass_max``;
        min-effort: ``recheck_effort``, ``effort_excess``.
    unbounded : bool
        dlcc: the optimum reached ``mass_max`` (``info["mass_max"]``) below the static
        holding limit: no constraint of the arm limits the mass there, ``value`` is the
        cap, a lower bound of the largest tip mass (raise ``mass_max`` / ``--mass-max``).
    """

    objective: str
    value: float
    unit: str
    feasible: bool
    duration: float
    payload: float
    q_start: np.ndarray
    q_goal: np.ndarray
    intervals: int
    jerk: float | tuple[float, ...] | None
    solver_status: str
    iterations: int
    solve_s: float
    margins: tuple[Margin, ...]
    max_violation: float
    recheck_samples: int
    nodes_t: np.ndarray
    nodes_q: np.ndarray
    nodes_dq: np.ndarray
    controls_a0: np.ndarray
    controls_a1: np.ndarray
    response: Response
    scenario: Scenario
    wall_s: float
    info: dict[str, Any] = field(default_factory=dict)
    unbounded: bool = False

    @property
    def outcome(self) -> str:
        """"optimal", "unbounded" or "infeasible" (the ``status`` of ``plan``'s result)."""
        if not self.feasible:
            return "infeasible"
        return "unbounded" if self.unbounded else "optimal"

    # -- the result family (flexarm.results) ---------------------------------------------
    @property
    def status(self) -> Outcome:
        """:class:`~flexarm.results.Outcome` of :attr:`outcome` (IPOPT's: ``solver_status``)."""
        return Outcome(self.outcome)

    @property
    def x(self) -> np.ndarray:
        """The design: the nodal joint angles, shape (N + 1, m), rad."""
        return self.nodes_q

    @property
    def message(self) -> str:
        """IPOPT's status and, if unbounded, the reason."""
        return f"IPOPT: {self.solver_status}" + (f"; {self.reason}" if self.unbounded else "")

    @property
    def reason(self) -> str:
        """One line saying why the result is unbounded ("" otherwise)."""
        if not self.unbounded:
            return ""
        cap = self.info.get("mass_max", self.value)
        return (f"no constraint limits the tip mass below mass_max = {cap:.6g} kg "
                "(raise --mass-max to search further)")

    @property
    def converged(self) -> bool:
        """IPOPT reported convergence."""
        return self.solver_status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")

    def violations(self) -> dict[str, float]:
        """Relative violation (-margin) of every violated constraint of the re-check."""
        return {mg.name: -mg.value for mg in self.margins
                if math.isfinite(mg.value) and mg.value < 0}

    def to_dict(self) -> dict:
        """JSON-able dict (the ``result.json`` of ``flexarm bound``)."""
        def clean(v):
            return float(v) if v is not None and math.isfinite(v) else None
        return {
            "command": "bound",
            "objective": self.objective,
            "value": clean(self.value),
            "unit": self.unit,
            "feasible": bool(self.feasible),
            "status": self.outcome,
            "model": "rigid",
            "duration": clean(self.duration),
            "payload": clean(self.payload),
            "q_start": np.asarray(self.q_start).tolist(),
            "q_goal": np.asarray(self.q_goal).tolist(),
            "intervals": int(self.intervals),
            "jerk": self.jerk,
            "solver": "ipopt",
            "solver_status": self.solver_status,
            "iterations": int(self.iterations),
            "solve_s": float(self.solve_s),
            "wall_s": float(self.wall_s),
            "recheck": {"samples": int(self.recheck_samples),
                        "max_violation": float(self.max_violation),
                        "tolerance": VIOLATION_TOL,
                        "violations": self.violations()},
            "margins": {mg.name: mg.to_dict() for mg in self.margins},
            "peak_torque": np.abs(self.response.tau).max(axis=0).tolist(),
            "peak_velocity": np.abs(self.response.dq).max(axis=0).tolist(),
            "peak_acceleration": np.abs(self.response.ddq).max(axis=0).tolist(),
            "info": dict(self.info),
        }

    def summary(self) -> str:
        """Human-readable report (``summary.txt``)."""
        names = {"dlcc": "largest tip mass", "min-time": "shortest transfer time",
                 "min-effort": "lowest peak |tau|/tau_max"}
        lines = [f"flexarm bound: {names[self.objective]} of any rigid rest-to-rest motion "
                 f"({self.scenario.arm.name})"]
        unit = "" if self.unit == "1" else f" {self.unit}"
        val = f"{self.value:.6g}{unit}" if math.isfinite(self.value) else "none"
        if self.unbounded:
            lines.append(f"  value     >= {val}   (UNBOUNDED: {self.reason})")
        else:
            lines.append(f"  value     {val}   "
                         f"({'feasible' if self.feasible else 'NOT feasible'})")
        lines.append(f"  T = {self.duration:.6g} s, m_tip = {self.payload:.6g} kg, "
                     f"N = {self.intervals} intervals"
                     + (f", jerk <= {_jerk_text(self.jerk)} rad/s^3" if self.jerk else ""))
        lines.append(f"  IPOPT     {self.solver_status}, {self.iterations} iterations, "
                     f"{self.solve_s:.3g} s")
        lines.append(f"  re-check  {self.recheck_samples} samples, max relative violation "
                     f"{self.max_violation:.3g} (tolerance {VIOLATION_TOL:g})")
        for name, v in self.violations().items():
            lines.append(f"    VIOLATED {name}: {v:.3g} of the limit")
        lines.append("  margins (>= 0 satisfied):")
        if "holding_margin" in self.info:
            lines.append(f"    {'holding':13s} {self.info['holding_margin']:+.4f}  static torque "
                         "at the rest poses")
        for mg in self.margins:
            if not math.isfinite(mg.value):
                continue
            where = f"t = {mg.time:.4g} s" if math.isfinite(mg.time) else ""
            if mg.joint is not None:
                where += f", joint {mg.joint}"
            lines.append(f"    {mg.name:13s} {mg.value:+.4f}  {where}")
        return "\n".join(lines)


def _jerk_text(jerk) -> str:
    """The jerk bound for the summary: one number, or one per joint."""
    if isinstance(jerk, tuple):
        return "[" + ", ".join(f"{v:g}" for v in jerk) + "]"
    return f"{jerk:g}"
