"""FlexibleBoundResult: the flexible bound, its two re-simulations and the solver report."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexarm.arm import Scenario

from .result import VIOLATION_TOL

__all__ = ["AGREE_RTOL", "FlexibleBoundResult"]

AGREE_RTOL = 5e-3
"""Largest relative gap between the NLP's value and the re-simulated one (issue 21: 0.5 %)."""

_UNITS = {"dlcc": "kg", "min-time": "s"}


def _clean(v):
    return float(v) if v is not None and math.isfinite(v) else None


@dataclass(frozen=True)
class FlexibleBoundResult:
    """Result of :func:`flexarm.bound.flexible_api.flexible_bound`.

    Attributes
    ----------
    objective : {"dlcc", "min-time"}
    value : float
        The NLP's optimum: tip mass (kg) or T (s); nan if IPOPT did not converge.
    unit : str
    feasible : bool
        IPOPT converged and the standard re-simulation at the NLP's mass and T violates
        no margin by more than :data:`flexarm.bound.VIOLATION_TOL` (relative).
    resimulated_value : float
        dlcc: the largest tip mass the optimal joint motion carries in the standard
        simulation; min-time: T if that simulation is feasible (nan otherwise).
    duration, payload : float
        T (s) and tip mass (kg) of the optimum.
    q_start, q_goal : arrays (m,)
    margins : tuple of Margin
        The standard re-simulation's margins (at the NLP's mass).
    max_violation : float
    verification : dict or None
        :func:`flexarm.bound.flexible_verify.verify_solution` (None when not verified).
    solution : FlexibleSolution
    settings : FlexibleSettings
    rounds : list of dict
        One entry per solve (several with ``model.damping_ratio``: beta of the mass).
    rigid : dict
        The rigid warm start's value, status, solve time.
    scenario : Scenario
    wall_s : float
    info : dict
    unbounded : bool
        dlcc at ``mass_max``.
    """

    objective: str
    value: float
    unit: str
    feasible: bool
    resimulated_value: float
    duration: float
    payload: float
    q_start: np.ndarray
    q_goal: np.ndarray
    margins: tuple
    max_violation: float
    verification: dict | None
    solution: Any
    settings: Any
    rounds: list
    rigid: dict
    scenario: Scenario
    wall_s: float
    info: dict[str, Any] = field(default_factory=dict)
    unbounded: bool = False

    @classmethod
    def build(cls, *, scenario, objective, solution, settings, q0, q1, beta, rounds, rigid,
              verification, mass_max, wall_s) -> FlexibleBoundResult:
        """Assemble the result and decide feasibility from the standard re-simulation."""
        sol = solution
        value = (sol.mass if objective == "dlcc" else sol.T) if sol.success else math.nan
        std = (verification or {}).get("standard", {})
        res = std.get("result")
        margins = tuple(res.margins) if res is not None else ()
        worst = std.get("worst_margin", -math.inf) if verification else -math.inf
        max_violation = max(0.0, -worst) if math.isfinite(worst) else math.inf
        feasible = bool(sol.success and verification is not None
                        and max_violation <= VIOLATION_TOL)
        unbounded = bool(objective == "dlcc" and sol.success
                         and sol.mass >= mass_max * (1 - 1e-6))
        info = {"beta": beta, "substeps": sol.grid.substeps,
                "steps": sol.grid.steps, "hold_steps": sol.grid.hold_steps,
                "variables": sol.variables, "constraints": sol.constraints,
                "holding_torques": sol.holding.tolist(), "mass_max": mass_max}
        return cls(objective=objective, value=float(value), unit=_UNITS[objective],
                   feasible=feasible,
                   resimulated_value=float(std.get("value", math.nan)),
                   duration=float(sol.T), payload=float(sol.mass), q_start=q0, q_goal=q1,
                   margins=margins, max_violation=float(max_violation),
                   verification=verification, solution=sol, settings=settings,
                   rounds=rounds, rigid=rigid, scenario=scenario, wall_s=float(wall_s),
                   info=info, unbounded=unbounded)

    @property
    def status(self) -> str:
        """IPOPT's return status (of the last solve)."""
        return self.solution.status

    @property
    def converged(self) -> bool:
        return bool(self.solution.success)

    @property
    def outcome(self) -> str:
        """"optimal", "unbounded" or "infeasible"."""
        if not self.feasible:
            return "infeasible"
        return "unbounded" if self.unbounded else "optimal"

    @property
    def value_gap(self) -> float:
        """resimulated_value / value - 1."""
        if not (math.isfinite(self.value) and self.value > 0):
            return math.nan
        return self.resimulated_value / self.value - 1.0

    @property
    def agrees(self) -> bool:
        """The NLP's and the re-simulated value agree to :data:`AGREE_RTOL`."""
        return bool(math.isfinite(self.value_gap) and abs(self.value_gap) <= AGREE_RTOL)

    def violations(self) -> dict[str, float]:
        """Relative violation (-margin) of every violated margin of the re-simulation."""
        return {mg.name: -mg.value for mg in self.margins
                if math.isfinite(mg.value) and mg.value < 0}

    def to_dict(self) -> dict:
        """JSON-able dict (``result.json`` of ``flexarm bound --model small|large``)."""
        sol, st = self.solution, self.settings
        ver = self.verification or {}
        std = {k: v for k, v in ver.get("standard", {}).items() if k != "result"}
        res = ver.get("standard", {}).get("result")
        return {
            "command": "bound",
            "objective": self.objective,
            "value": _clean(self.value),
            "unit": self.unit,
            "feasible": self.feasible,
            "status": self.outcome,
            "model": self.scenario.model.kind,
            "resimulated_value": _clean(self.resimulated_value),
            "value_gap": _clean(self.value_gap),
            "duration": _clean(self.duration),
            "payload": _clean(self.payload),
            "q_start": np.asarray(self.q_start).tolist(),
            "q_goal": np.asarray(self.q_goal).tolist(),
            "intervals": st.intervals,
            "substeps": sol.grid.substeps,
            "elements": [int(e) for e in (lk.elements for lk in self.scenario.arm.links)],
            "rest": st.rest,
            "jerk": st.jerk,
            "hessian": st.hessian,
            "solver": "ipopt",
            "solver_status": sol.status,
            "iterations": sol.iterations,
            "solve_s": float(sum(r["solve_s"] for r in self.rounds)),
            "wall_s": self.wall_s,
            "rounds": self.rounds,
            "rigid_warm_start": self.rigid,
            "verification": {
                "same_steps": ver.get("same_steps"),
                "standard": {**{k: (_clean(v) if isinstance(v, float) else v)
                                for k, v in std.items()},
                             "max_violation": _clean(self.max_violation),
                             "tolerance": VIOLATION_TOL,
                             "violations": self.violations()},
                "simulate_s": ver.get("simulate_s"),
            },
            "margins": {mg.name: mg.to_dict() for mg in self.margins},
            "hold": None if res is None or res.hold is None else res.hold.to_dict(),
            "peak_torque": np.abs(sol.tau).max(axis=0).tolist(),
            "info": dict(self.info),
        }

    def summary(self) -> str:
        """Human-readable report (``summary.txt``)."""
        sol, st = self.solution, self.settings
        names = {"dlcc": "largest tip mass", "min-time": "shortest transfer time"}
        kind = self.scenario.model.kind
        lines = [f"flexarm bound: {names[self.objective]} of any {kind}-model flexible "
                 f"rest-to-rest motion ({self.scenario.arm.name})"
                 + (", arriving at rest" if st.rest else "")]
        val = f"{self.value:.6g} {self.unit}" if math.isfinite(self.value) else "none"
        tag = "feasible" if self.feasible else "NOT feasible"
        if self.unbounded:
            tag = f"UNBOUNDED: at mass_max = {self.info['mass_max']:g} kg"
        lines.append(f"  value     {val}   ({tag})")
        rv = self.resimulated_value
        if math.isfinite(rv):
            lines.append(f"  re-simulated (standard simulate) {rv:.6g} {self.unit}, "
                         f"gap {self.value_gap:+.3%}"
                         + ("" if self.agrees else "  (MORE than 0.5 %)"))
        lines.append(f"  T = {self.duration:.6g} s, m_tip = {self.payload:.6g} kg, "
                     f"N = {st.intervals} intervals x {sol.grid.substeps} substeps, "
                     f"hold {sol.grid.hold_steps} steps"
                     + (f", jerk <= {st.jerk:g} rad/s^3" if st.jerk else ""))
        lines.append(f"  IPOPT     {sol.status}, {sol.iterations} iterations, "
                     f"{sum(r['solve_s'] for r in self.rounds):.3g} s "
                     f"({len(self.rounds)} solve(s), {st.hessian} Hessian, "
                     f"{sol.variables} variables)")
        same = (self.verification or {}).get("same_steps") or {}
        if "torque" in same:
            lines.append(f"  same-step re-simulation: torque {same['torque']:.2g} of tau_max, "
                         f"tip {same['tip']:.2g} of epsilon, q_f {same['qf']:.2g}")
        lines.append(f"  re-check  max relative violation {self.max_violation:.3g} "
                     f"(tolerance {VIOLATION_TOL:g})")
        for name, v in self.violations().items():
            lines.append(f"    VIOLATED {name}: {v:.3g} of the limit")
        lines.append("  margins (>= 0 satisfied):")
        for mg in self.margins:
            if not math.isfinite(mg.value):
                continue
            where = f"t = {mg.time:.4g} s" if math.isfinite(mg.time) else ""
            if mg.joint is not None:
                where += f", joint {mg.joint}"
            lines.append(f"    {mg.name:13s} {mg.value:+.4f}  {where}")
        return "\n".join(lines)
