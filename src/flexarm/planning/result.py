"""PlanResult: everything a planning run produced, as plain data."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flexarm.arm import Scenario
from flexarm.io import to_jsonable as _clean
from flexarm.models import Response, Trajectory
from flexarm.results import Outcome

from .constraints import Margin, margins_from_dict
from .problems import OBJECTIVES

__all__ = ["PlanResult"]


def hold_keys(hold: dict | None) -> dict:
    """Top-level ``result.json`` keys of the hold (None values without a hold)."""
    if hold is None:
        return {"residual_amplitude": None, "settling_time": None, "settled": None}
    return {"residual_amplitude": hold["residual_amplitude"],
            "settling_time": hold["settling_time"], "settled": hold["settled"],
            "hold_simulated": hold["hold_simulated"]}


def hold_line(hold: dict) -> str:
    """One summary line of the hold metrics."""
    ts = hold["settling_time"]
    settle = (f"settling time {ts:.4g} s after T" if ts is not None else
              f"NOT settled within the {hold['settle_window']:g} s hold")
    text = (f"hold {hold['settle_window']:g} s: residual amplitude "
            f"{1e3 * hold['residual_amplitude']:.4g} mm, {settle} "
            f"(band {1e3 * hold['settle_band']:.4g} mm)")
    if not hold["hold_simulated"]:
        text += "; rigid model: settles trivially (tip at the goal from T on), not simulated"
    return text


def m_ok(v) -> bool:
    """True for a finite number (not None)."""
    return v is not None and math.isfinite(v)


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :func:`flexarm.planning.plan`.

    Attributes
    ----------
    objective : str
        A name of :data:`~.problems.OBJECTIVES` ("dlcc", "min-time", "min-effort",
        "min-residual", "min-settled-time", or one registered at run time).
    value : float
        The optimum in the objective's unit (``spec.unit``): m* (kg), T* (s), the
        effort (1), the residual amplitude (m) or T + settling time (s); nan if none
        feasible.
    unit : str
        The objective's unit ("kg", "s", "1", "m").
    x : array, shape (n_var,)
        Optimal design vector, in the order of ``param_names``.
    param_names : list of str
    profile : str
        Profile family name; ``profile_options`` its options.
    feasible : bool
        True if the optimum meets every constraint when re-checked on the dense
        grid (re-simulated).
    margins : tuple of Margin
        Every margin at the optimum (CONSTRAINTS order).
    duration : float
        Transfer time of the optimal motion, s.
    payload : float
        Tip mass of the optimal motion, kg.
    trajectory : Trajectory
        Optimal joint motion on the constraint grid.
    response : Response or None
        Model response of the optimal motion on the same grid.
    scenario : Scenario
    nfev : int
        Design vectors evaluated by the optimizer.
    n_model_evals : int
        Model evaluations (simulations; rigid batch rows count one each).
    history_nfev, history_best : arrays, shape (k,)
        Best feasible objective (natural sign) after each evaluation.
    wall_s : float
        Wall time of the whole plan() call, s.
    optimizer : str
    settings : dict
        Optimizer settings, seed, budget, model options, grid, problem options.
    info : dict
        Facts about the optimum (binding constraint, time bands...).
    message : str
        Optimizer status message.
    status : Outcome
        :class:`flexarm.results.Outcome` (a ``StrEnum``: equal to its string):
        "optimal"; "unbounded": the DLCC optimum reached ``mass_max`` (``value`` is
        the cap, a lower bound of m*; raise ``mass_max``); "infeasible": no design
        re-checked feasible (:attr:`reason` says why); "" when not set.

    The result family (:mod:`flexarm.results`): ``from_dict`` inverts ``to_dict``
    (without the time series).
    """

    objective: str
    value: float
    unit: str
    x: np.ndarray
    param_names: list[str]
    profile: str
    profile_options: dict
    feasible: bool
    margins: tuple[Margin, ...]
    duration: float
    payload: float
    trajectory: Trajectory
    response: Response | None
    scenario: Scenario
    nfev: int
    n_model_evals: int
    history_nfev: np.ndarray
    history_best: np.ndarray
    wall_s: float
    optimizer: str
    settings: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)
    message: str = ""
    status: Outcome = Outcome.UNSET

    def __post_init__(self) -> None:
        if self.status not in ("", "optimal", "unbounded", "infeasible"):
            raise ValueError(f"PlanResult.status {self.status!r} is not one of "
                             "optimal, unbounded, infeasible")
        object.__setattr__(self, "status", Outcome(self.status))

    @classmethod
    def from_dict(cls, data: dict) -> PlanResult:
        """The inverse of :meth:`to_dict` (``result.json``): every field it holds; the
        time series (``trajectory``, ``response``) are not in it and are None, the
        history's evaluation counts are 1, 2, ... (``history_best`` is per evaluation)."""
        from flexarm.config import scenario_from_dict

        def num(v):
            return math.nan if v is None else float(v)

        best = np.array([num(v) for v in data.get("history_best", [])], dtype=float)
        return cls(objective=data["objective"], value=num(data["value"]), unit=data["unit"],
                   x=np.array([num(v) for v in data["x"]], dtype=float),
                   param_names=list(data["param_names"]), profile=data["profile"],
                   profile_options=dict(data.get("profile_options") or {}),
                   feasible=bool(data["feasible"]),
                   margins=margins_from_dict(data.get("margins", {})),
                   duration=num(data["duration"]), payload=num(data["payload"]),
                   trajectory=None, response=None,
                   scenario=scenario_from_dict(data["scenario"]), nfev=int(data["nfev"]),
                   n_model_evals=int(data["n_model_evals"]),
                   history_nfev=np.arange(1, best.size + 1), history_best=best,
                   wall_s=num(data["wall_s"]), optimizer=data["optimizer"],
                   settings=dict(data.get("settings") or {}),
                   info=dict(data.get("info") or {}), message=data.get("message", ""),
                   status=data.get("status") or "")

    @property
    def reason(self) -> str:
        """One line saying why the result is infeasible or unbounded ("" if optimal)."""
        if self.status == "unbounded":
            cap = self.info.get("mass_max", self.value)
            return (f"no constraint limits the tip mass below mass_max = {cap:.6g} kg "
                    "(raise mass_max / --mass-max to search further)")
        if self.feasible:
            return ""
        info = self.info
        if "simulation_error" in info:
            return f"simulation failed: {info['simulation_error']}"
        sag = info.get("static_goal_error")
        tol = self.scenario.task.tolerance
        if sag is not None and sag > tol:
            return (f"static sag at the goal {sag:.4g} m exceeds epsilon = {tol:.4g} m "
                    "(no transfer time can meet the end-point accuracy)")
        imposed = info.get("constraints")     # the objective's constraints (None: all)
        bad = [m for m in self.margins if m.value < 0 and (imposed is None or m.name in imposed)]
        if bad:
            worst = min(bad, key=lambda m: m.value)
            where = []
            if m_ok(worst.time):
                where.append(f"t = {worst.time:.4g} s")
            if worst.joint is not None:
                where.append(f"joint {worst.joint}")
            at = f" at {', '.join(where)}" if where else ""
            if m_ok(worst.quantity) and m_ok(worst.limit):
                return (f"{worst.name} limit violated by {-100 * worst.value:.3g} %: "
                        f"{worst.quantity:.6g} vs {worst.limit:.6g} {worst.unit}{at}")
            return f"{worst.name} margin {worst.value:+.4g} < 0{at}"
        if info.get("feasible_set") == [] or info.get("T_lower") == math.inf:
            return "the torque limit admits no transfer time (empty torque band)"
        if "phi0" in info and info["phi0"] < 0:
            return "infeasible even without payload (torque or end-point margin < 0 at m = 0)"
        if "phi_at_time_max" in info:
            return "no transfer time up to time_max meets the torque and end-point limits"
        return "no feasible design found within the budget"

    @property
    def hold(self) -> dict | None:
        """Hold metrics over [T, T + S] (``task.settle_time`` > 0), else None.

        Keys ``residual_amplitude`` (m), ``settling_time`` (s after T, None if
        not settled within S), ``settled``, ``settle_band``, ``settle_window``,
        ``hold_simulated`` (False on the rigid model, which settles trivially).
        """
        return self.info.get("hold")

    @property
    def active(self) -> list[str]:
        """Names of the active (margin <= 1e-3) or violated constraints."""
        return [m.name for m in self.margins if m.is_active()]

    def margin(self, name: str) -> Margin:
        """The margin called ``name``."""
        for m in self.margins:
            if m.name == name:
                return m
        raise KeyError(name)

    def summary(self) -> str:
        """Multi-line human-readable summary."""
        cls = OBJECTIVES.get(self.objective)
        label = self.objective if cls is None else cls.spec.label
        xs = ", ".join(f"{n}={v:.6g}" for n, v in zip(self.param_names, self.x, strict=True))
        if self.status == "unbounded":
            head = f"{label}: >= {self.value:.6g} {self.unit}   (UNBOUNDED: {self.reason})"
        elif self.feasible:
            head = f"{label}: {self.value:.6g} {self.unit}   (feasible)"
        else:
            head = f"{label}: {self.value:.6g} {self.unit}   (INFEASIBLE: {self.reason})"
        lines = [
            head,
            f"model {self.scenario.model.kind}, profile {self.profile}, T = {self.duration:.6g} s,"
            f" m_tip = {self.payload:.6g} kg",
            f"x: {xs}",
            "margins (>= 0 satisfied; * active):",
        ]
        for m in self.margins:
            where = []
            if m.time is not None and math.isfinite(m.time):
                where.append(f"t = {m.time:.4g} s")
            if m.joint is not None:
                where.append(f"joint {m.joint}")
            flag = "*" if m.is_active() else " "
            q = "" if not math.isfinite(m.quantity) else \
                f"  ({m.quantity:.6g} vs {m.limit:.6g} {m.unit})"
            lines.append(f" {flag} {m.name:<13s}{m.value:+.5f}  {', '.join(where)}{q}")
        hold = self.hold
        if hold is not None:
            lines.append(hold_line(hold))
        comp = self.info.get("compensated_poses")
        if comp is not None:
            lines.append("static deflection compensation: joint corrections start "
                         + ", ".join(f"{v:+.4g}" for v in comp["correction_start"])
                         + " rad, goal "
                         + ", ".join(f"{v:+.4g}" for v in comp["correction_goal"]) + " rad")
        lines.append(f"optimizer {self.optimizer}: {self.nfev} evaluations, "
                     f"{self.n_model_evals} model evaluations, {self.wall_s:.2f} s"
                     + (f" ({self.message})" if self.message else ""))
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-able dict for ``result.json``.

        Keys: ``objective``, ``value``, ``unit``, ``status``, ``reason``, ``x``, ``param_names``,
        ``feasible``, ``margins`` ({name: {value, time, joint, quantity, limit,
        unit, satisfied, active}}), ``active``, ``duration``, ``payload``,
        ``nfev``, ``n_model_evals``, ``wall_s``, ``optimizer``, ``profile``,
        ``profile_options``, ``model``, ``settings``, ``info``, ``message``,
        ``history_best`` (best value after each evaluation), ``scenario``.
        """
        from flexarm.config import scenario_to_dict

        return _clean({
            "objective": self.objective,
            "value": float(self.value),
            "unit": self.unit,
            "status": self.status.value,
            "reason": self.reason,
            "x": np.asarray(self.x, float),
            "param_names": list(self.param_names),
            "feasible": bool(self.feasible),
            "margins": {m.name: m.to_dict() for m in self.margins},
            "active": self.active,
            "duration": float(self.duration),
            "payload": float(self.payload),
            "nfev": int(self.nfev),
            "n_model_evals": int(self.n_model_evals),
            "wall_s": float(self.wall_s),
            "optimizer": self.optimizer,
            "profile": self.profile,
            "profile_options": dict(self.profile_options),
            "model": self.scenario.model.kind,
            "settings": dict(self.settings),
            "info": dict(self.info),
            "message": self.message,
            "history_best": np.asarray(self.history_best, float),
            **hold_keys(self.hold),
            "scenario": scenario_to_dict(self.scenario),
        })
