"""``flexarm reproduce``: the paper's Tables 4 and 5 and the Table-2 validation case.

Paper values are those printed in Esfandiar & Korayem (2016), Table 4 (DLCC at
T = 2 s) and Table 5 (minimum time with m_tip = 1.5 kg), on the Section 5.1 arm
(preset ``paper-table3``). The validation case of Table 2 (preset
``paper-table2``) has no printed numbers (its Figs. 3-4 are missing from the
text, ERRATA item 9), so it is reported qualitatively.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from flexarm import config as cfg
from flexarm import io
from flexarm.executors import Executor, get_executor, workers_label
from flexarm.report.html import after_run, write_cases
from flexarm.report.outputs import scenario_at
from flexarm.report.progress import progress_bar
from flexarm.report.yardstick import gap_percent, rigid_bounds

__all__ = ["BUDGETS", "PAPER_TABLE4", "PAPER_TABLE5", "Case", "reproduce"]

#: Table 4 of the paper: DLCC [kg] at T = 2 s.
PAPER_TABLE4: dict[tuple[str, str], float] = {
    ("trapezoid", "rigid"): 8.4, ("trapezoid", "small"): 6.9, ("trapezoid", "large"): 5.6,
    ("spline", "rigid"): 8.4, ("spline", "small"): 3.3, ("spline", "large"): 2.4,
}
#: Table 5 of the paper: minimum transfer time [s] with m_tip = 1.5 kg.
PAPER_TABLE5: dict[tuple[str, str], float] = {
    ("trapezoid", "rigid"): 0.8794, ("trapezoid", "small"): 0.9152,
    ("trapezoid", "large"): 1.5603, ("spline", "rigid"): 1.6583,
    ("spline", "small"): 1.7562, ("spline", "large"): 2.2011,
}
TABLE5_PAYLOAD = 1.5

#: Evaluation budgets (design vectors) per level and model class. "flexible": the
#: screening budget of the multi-fidelity pipeline of ``plan`` (its local searches and the
#: polish on the full model come on top, see ``MultiFidelity.scaled``). "warm": the
#: flexible bspline rows, which start from the rigid bspline optimum: a short pipeline
#: whose first local search starts there. (Until 2026-12-17 those rows ran the optimizer
#: on the full model; with 40 and 400 evaluations HS never improved on the start, and 400
#: cost ~1300 s of CPU.)
BUDGETS: dict[str, dict[str, int]] = {
    "quick": {"rigid": 300, "flexible": 16, "effort": 200, "warm": 10},
    "full": {"rigid": 20000, "flexible": 100, "effort": 5000, "warm": 20},
}

PROFILES = ("trapezoid", "spline")
MODELS = ("rigid", "small", "large")
#: Profile families reported beside the paper's (no paper value): the yardstick rows of
#: issue 11. The rigid bspline row is planned with exact-gradient SLSQP, the flexible rows
#: are warm-started from the rigid bspline optimum (budget "warm" of :data:`BUDGETS`).
EXTRA_PROFILES = ("bspline",)
BSPLINE_CONTROL_POINTS = 8
#: Transcription intervals of the rigid optimal-control bound (4 digits on paper-table3).
BOUND_INTERVALS = 200


@dataclasses.dataclass(frozen=True)
class Case:
    """One row of a reproduced table."""

    table: str
    objective: str
    profile: str
    model: str
    paper: float
    unit: str

    @property
    def key(self) -> str:
        return f"{self.table}-{self.profile}-{self.model}"


def cases() -> list[Case]:
    """The twelve cases of Tables 4 and 5 in the paper's order, then the bspline rows."""
    out = []
    for table, objective, paper, unit in (("table4", "dlcc", PAPER_TABLE4, "kg"),
                                          ("table5", "min-time", PAPER_TABLE5, "s")):
        for profile in PROFILES + EXTRA_PROFILES:
            for model in MODELS:
                out.append(Case(table, objective, profile, model,
                                paper.get((profile, model), math.nan), unit))
    return out


def _row(case: Case, res, scenario) -> dict[str, Any]:
    link = scenario.arm.links[0]
    value = float(res.value)
    diff = value - case.paper if math.isfinite(value) else math.nan
    return {
        "table": case.table, "profile": case.profile, "model": case.model,
        "paper": case.paper, "flexarm": value, "difference": diff,
        "relative_difference": diff / case.paper if math.isfinite(diff) else math.nan,
        "bound": math.nan, "gap_to_bound_percent": math.nan,
        "unit": case.unit, "feasible": bool(res.feasible),
        "active": ";".join(res.active) or "-",
        "x": ";".join(f"{v:.6g}" for v in res.x),
        "optimizer": res.optimizer, "budget": res.settings.get("budget"),
        "seed": res.settings.get("seed"), "nfev": res.nfev,
        "model_evals": res.n_model_evals, "wall_s": res.wall_s,
        "G": link.shear_modulus, "elements": link.elements,
        "shear": scenario.model.shear, "kinematics": scenario.model.kinematics,
        "time_step": scenario.model.time_step,
    }


#: The hold of the physical check of every optimum (s) and the physical model options.
PHYSICAL_HOLD = 0.5
PHYSICAL_OPTIONS = {"kinematics": "complete", "rotary_inertia": True, "axial_strain": "none"}


def physical_hold(res, kind: str | None = None, settle_time: float = PHYSICAL_HOLD) -> dict:
    """Residual vibration of an optimal motion under the arm's physics (issue 10 item 6).

    The optimum's joint motion (design ``res.x``, its T and payload) is simulated
    on a flexible model with the physical options :data:`PHYSICAL_OPTIONS`
    (kinematics complete, rotary inertia, axial strain none; no damping) and
    held at the goal for ``settle_time`` s (:mod:`flexarm.planning.settle`).

    Parameters
    ----------
    res : PlanResult
    kind : {"small", "large"}, optional
        Model; default the row's own flexible model, "large" for a rigid row.
    settle_time : float
        Hold, s.

    Returns
    -------
    dict
        ``hold_model``, ``residual_amplitude`` (m), ``settling_time`` (s after T or
        None), ``within_eps`` (residual <= epsilon over the whole hold),
        ``torque_margin_physical`` (1 - max |tau| / tau_max over [0, T + S]).
    """
    from flexarm.simulation import simulate

    sc = res.scenario
    kind = kind or ("large" if sc.model.kind == "rigid" else sc.model.kind)
    task = dataclasses.replace(sc.task, duration=float(res.duration),
                               settle_time=float(settle_time))
    model = dataclasses.replace(sc.model, kind=kind, **PHYSICAL_OPTIONS)
    s2 = dataclasses.replace(sc, arm=sc.arm.with_payload(float(res.payload)), task=task,
                             model=model)
    sim = simulate(s2, res.profile, res.x, **res.profile_options)
    hm = sim.hold
    tq = {m.name: m for m in sim.margins}["torque"]
    return {"hold_model": kind, "residual_amplitude": hm.residual_amplitude,
            "settling_time": hm.settling_time,
            "within_eps": bool(hm.residual_amplitude <= sc.task.tolerance),
            "torque_margin_physical": tq.value}


def _cost(job: tuple) -> float:
    """Rough seconds of a job on one core (full budgets, 2026-12-17): the executor gets the
    jobs longest first, so that the workers finish together."""
    kind = job[0]
    if kind == "bounds":
        return 3.0
    if kind == "validation":
        return 25.0
    _, case, _, optimizer, _, budget, kw = job
    if case.model == "rigid":
        return 5.0 if optimizer == "slsqp" else 16.0 if optimizer == "hs" else 3.0
    # the multi-fidelity pipeline: ~0.05 s per screening evaluation on the coarse model,
    # then local searches and a polish (~25 s at the default sizes, less below budget 60)
    return 0.05 * budget + 25.0 * min(1.0, budget / 60) + 2.0


def _complete(res) -> None:
    """KeyboardInterrupt if a plan was cut short by Ctrl-C (it returns the best design so
    far, which is no table row: the run stops and writes nothing, as a parallel run does)."""
    if res.info.get("optimizer_status") == "INTERRUPTED" or res.info.get("polish_interrupted"):
        raise KeyboardInterrupt


def run_job(job: tuple) -> Any:
    """One independent piece of ``reproduce`` (in a worker of the executor).

    ``("case", Case, scenario, optimizer, seed, budget, plan_kw)``: the case's plan
    (``workers=1``: the executor parallelizes over cases) and the physical hold of its
    optimum; returns ``(PlanResult, row)``, the row without the bound columns.
    ``("bounds", scenario)``: :func:`rigid_bounds` of both tables.
    ``("validation", budget, optimizer, seed, overrides)``: :func:`_validation`.
    """
    kind = job[0]
    if kind == "bounds":
        base = job[1]
        return rigid_bounds(base, duration=float(base.task.duration), payload=TABLE5_PAYLOAD,
                            intervals=BOUND_INTERVALS)
    if kind == "validation":
        return _validation(*job[1:])
    from flexarm.planning.api import plan
    from flexarm.planning.settings import ProblemSettings, RunSettings, SearchSettings

    _, case, sc, optimizer, seed, budget, kw = job
    kw = dict(kw)
    res = plan(sc, case.objective, case.profile,
               problem=ProblemSettings(payload=kw.pop("payload", None)),
               search=SearchSettings(optimizer=optimizer, seed=seed, budget=budget,
                                     x0=kw.pop("x0", None)),
               run=RunSettings(workers=1), profile_options=kw)
    _complete(res)
    row = _row(case, res, sc)
    if res.response is not None and math.isfinite(res.value):
        row.update(physical_hold(res))
    else:
        row.update(hold_model="-", residual_amplitude=math.nan, settling_time=None,
                   within_eps=False, torque_margin_physical=math.nan)
    return res, row


def _case_job(case: Case, base, budgets: dict, optimizer: str, seed: int,
              results: dict) -> tuple:
    sc = dataclasses.replace(base, model=dataclasses.replace(base.model, kind=case.model))
    budget = budgets["rigid" if case.model == "rigid" else "flexible"]
    if case.profile in EXTRA_PROFILES and case.model != "rigid":
        budget = budgets.get("warm", budget)
    kw: dict[str, Any] = {}
    if case.table == "table5":          # Table 5: minimum time at a fixed tip mass
        kw["payload"] = TABLE5_PAYLOAD
    opt_name = optimizer
    if case.profile == "bspline":
        kw["control_points"] = BSPLINE_CONTROL_POINTS
        if case.model == "rigid":
            opt_name = "slsqp"    # exact gradients on the rigid model
        else:
            warm = results.get(f"{case.table}-bspline-rigid")
            if warm is not None and np.all(np.isfinite(warm.x)):
                kw["x0"] = warm.x
    return ("case", case, sc, opt_name, seed, budget, kw)


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _hold_cell(r: dict) -> str:
    """The physical-hold cell of a row: residual / settling time / within eps / torque."""
    amp = r.get("residual_amplitude", math.nan)
    if amp is None or not math.isfinite(amp):
        return "n/a"
    ts = r.get("settling_time")
    tss = "not settled" if ts is None else f"{ts:.3f}"
    return (f"{r['hold_model']}: {1e3 * amp:.1f} / {tss} / "
            f"{'yes' if r['within_eps'] else 'NO'} / {r['torque_margin_physical']:+.3f}")


def _md_table(rows: list[dict], unit: str) -> str:
    head = (f"| profile | model | paper [{unit}] | flexarm [{unit}] | difference "
            f"| gap to the rigid bound | feasible "
            "| active constraint | design vector | evals | wall [s] "
            f"| physical, {PHYSICAL_HOLD:g} s hold: residual [mm] / settling time [s] / "
            "within ε / torque margin |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        val = "n/a" if not math.isfinite(r["flexarm"]) else f"{r['flexarm']:.4f}"
        dif = "n/a" if not math.isfinite(r["difference"]) else \
            f"{r['difference']:+.4f} ({100 * r['relative_difference']:+.1f} %)"
        gap = r.get("gap_to_bound_percent", math.nan)
        gaps = "n/a" if not math.isfinite(gap) else f"{gap:+.1f} %"
        paper = "-" if not math.isfinite(r["paper"]) else f"{r['paper']:g}"
        lines.append(f"| {r['profile']} | {r['model']} | {paper} | {val} | {dif} | {gaps} | "
                     f"{'yes' if r['feasible'] else 'NO'} | {r['active']} | {r['x']} | "
                     f"{r['nfev']} | {r['wall_s']:.1f} | {_hold_cell(r)} |")
    return "\n".join(lines)


def reproduce(out: Path, level: str = "quick", workers: int | str | Executor = 1,
              optimizer: str = "de",
              seed: int = 0, overrides: list[tuple[str, Any]] | None = None,
              fmt: str = "png", echo: Callable[[str], None] | None = None,
              progress: bool = False) -> dict[str, Any]:
    """Run every case and write tables, report and figures into ``out``.

    Parameters
    ----------
    out : Path
        Output directory (written atomically: complete or not at all).
    level : {"quick", "full"}
        Budget level, see :data:`BUDGETS`.
    workers : int, str or Executor
        Executor of the cases (:func:`flexarm.executors.get_executor`), made once for
        all of them: each case is one task (its plan runs with ``workers=1``), in two
        rounds (the rigid bspline rows and the bound, then the rest, longest first).
        The tables do not depend on it; the echo lines come in completion order.
    optimizer : str
        Optimizer of every case (default "de"; the paper's Harmony Search with its
        settings HMS = 10, HMCR = 0.75, PAR = 0.25 is "hs").
    seed : int
    overrides : list of (key, value), optional
        Config overrides applied to both presets (e.g. links.shear_modulus).
    echo : callable, optional
        Receives one line per finished case (in completion order).
    progress : bool
        Show a progress bar over the cases.

    Returns
    -------
    dict
        ``{"table4": rows, "table5": rows, "validation": {...}, "wall_s": ...}``.
    """
    from flexarm.errors import ConfigError

    if level not in BUDGETS:
        raise ConfigError("--budget", level, "must be 'quick' or 'full'")
    budgets = BUDGETS[level]
    started = time.perf_counter()
    base = cfg.load_preset("paper-table3", overrides or [])
    results: dict[str, Any] = {}
    case_rows: dict[str, dict] = {}
    all_cases = cases()
    bar = progress_bar(len(all_cases) + 1, "reproduce", "case", enabled=progress)
    out_of: dict[str, Any] = {}

    def finished(job: tuple, value: Any) -> None:
        """Collect one job's result (in the calling process, completion order)."""
        kind = job[0]
        if kind == "bounds":
            out_of["bounds"] = value
            return
        if kind == "validation":
            out_of["validation"] = value
            if echo is not None:
                echo(f"table2 validation: min-effort {value['value']:.4f} "
                     f"(peak |tau|/tau_max), {value['wall_s']:.1f} s")
        else:
            case = job[1]
            res, row = value
            results[case.key], case_rows[case.key] = res, row
            if echo is not None:
                paper = (f"paper {case.paper:g}" if math.isfinite(case.paper)
                         else "no paper value")
                echo(f"{case.table} {case.profile:9s} {case.model:5s}: flexarm "
                     f"{row['flexarm']:.4f} {case.unit} ({paper}), "
                     f"active {row['active']}, {row['wall_s']:.1f} s")
        if bar is not None:
            bar.update(1)

    def run_round(jobs: list[tuple]) -> None:
        jobs = sorted(jobs, key=lambda j: -_cost(j))     # stable: the paper's order on ties
        ex.map(run_job, jobs, on_result=lambda i, v: finished(jobs[i], v))

    ex = get_executor(workers)  # one executor (pool, cluster) for every case
    try:
        # round 1: what others depend on: the rigid bspline rows (the flexible bspline rows
        # start from their optimum) and the yardstick, the rigid optimal-control bound
        first = [c for c in all_cases if c.profile in EXTRA_PROFILES and c.model == "rigid"]
        run_round([("bounds", base)] + [_case_job(c, base, budgets, optimizer, seed, results)
                                        for c in first])
        # round 2: every other case and the Table-2 validation, longest first
        run_round([_case_job(c, base, budgets, optimizer, seed, results)
                   for c in all_cases if c not in first]
                  + [("validation", budgets["effort"], optimizer, seed, overrides)])
    finally:
        if ex is not workers:
            ex.close()
        if bar is not None:
            bar.close()
    bounds, validation = out_of["bounds"], out_of["validation"]
    rows: dict[str, list[dict]] = {"table4": [], "table5": []}
    for case in all_cases:                          # the paper's order, whatever the workers
        row = case_rows[case.key]
        b = bounds[case.objective]
        if b.feasible:
            row["bound"] = float(b.value)
            row["gap_to_bound_percent"] = gap_percent(row["flexarm"], float(b.value))
        rows[case.table].append(row)
    wall = time.perf_counter() - started
    with io.output_dir(out) as stage:
        io.write_rows(stage / "table4.csv", rows["table4"], cell=_cell)
        io.write_rows(stage / "table5.csv", rows["table5"], cell=_cell)
        io.write_json(stage / "reproduce.json", {
            "level": level, "optimizer": optimizer, "seed": seed,
            "workers": workers_label(workers),
            "budgets": budgets, "overrides": [list(o) for o in overrides or []],
            "table4": rows["table4"], "table5": rows["table5"],
            "bound": {k: _bound_summary(b) for k, b in bounds.items()},
            "validation": {k: v for k, v in validation.items() if not k.startswith("_")},
            "wall_s": wall})
        io.atomic_write_text(stage / "config.toml", cfg.dump_toml(base))
        io.atomic_write_text(stage / "config-table2.toml",
                             cfg.dump_toml(validation["_scenario"]))
        figures = _figures(stage, base, results, validation, fmt)
        io.atomic_write_text(stage / "report.md", _report(rows, validation, level, optimizer,
                                                          seed, budgets, base, wall,
                                                          figures, bounds))
        write_cases(stage, results)
        after_run(stage)
    return {"table4": rows["table4"], "table5": rows["table5"],
            "validation": {k: v for k, v in validation.items() if not k.startswith("_")},
            "wall_s": wall}


def _validation(budget: int, optimizer: str, seed: int, overrides) -> dict[str, Any]:
    """Table-2 case: min-effort plan on the rigid model, replayed on small and large.

    The optimal joint motion is prescribed to the flexible arms (their torques
    oscillate about the rigid ones) and the rigid torques are replayed open loop
    on the flexible arms (their tips miss the goal), the paper's Figs. 3-4.
    """
    from flexarm.models import get_model
    from flexarm.planning.api import plan

    t0 = time.perf_counter()
    sc = cfg.load_preset("paper-table2", [o for o in overrides or []
                                          if not o[0].startswith("links.")])
    from flexarm.planning.settings import SearchSettings

    res = plan(sc, "min-effort", "trapezoid",
               search=SearchSettings(optimizer=optimizer, seed=seed, budget=budget))
    _complete(res)
    traj = res.trajectory
    prescribed = {"rigid": res.response}
    open_loop = {}
    for kind in ("small", "large"):
        opts = dataclasses.replace(sc.model, kind=kind)
        mdl = get_model(opts)
        prescribed[kind] = mdl.prescribed(sc.arm, traj)
        open_loop[kind] = mdl.open_loop(sc.arm, traj.t, res.response.tau, traj.q[0],
                                        traj.dq[0])
    goal = np.asarray(sc.task.goal)
    out = {
        "value": float(res.value), "feasible": bool(res.feasible), "x": res.x.tolist(),
        "active": res.active, "wall_s": time.perf_counter() - t0,
        "peak_torque": {k: np.abs(r.tau).max(axis=0).tolist() for k, r in prescribed.items()},
        "tip_error_prescribed": {k: float(np.linalg.norm(r.tip[-1] - goal))
                                 for k, r in prescribed.items()},
        "tip_error_open_loop": {k: float(np.linalg.norm(r.tip[-1] - goal))
                                for k, r in open_loop.items()},
        "_scenario": sc, "_prescribed": prescribed, "_open_loop": open_loop, "_plan": res,
    }
    return out


def _figures(stage: Path, base, results: dict, validation: dict, fmt: str) -> list[str]:
    from flexarm.report import plots

    files: list[str] = []
    for table, label in (("table4", "dlcc"), ("table5", "min-time")):
        for profile in PROFILES:
            keyed = [(m, results.get(f"{table}-{profile}-{m}")) for m in MODELS]
            keyed = [(m, r) for m, r in keyed if r is not None and r.response is not None]
            if not keyed:
                continue
            unit = keyed[0][1].unit
            labels = [f"{m} ({r.value:.4g} {unit})" for m, r in keyed]
            resps = [r.response for _, r in keyed]
            sc = scenario_at(keyed[0][1])
            stem = f"{table}_{profile}"
            files.append(plots.joint_figure(sc, resps, labels,
                                            stage / f"{stem}_joints.{fmt}").name)
            files.append(plots.torque_figure(sc, resps, labels,
                                             stage / f"{stem}_torques.{fmt}").name)
            files.append(plots.tip_path_figure(sc, resps, labels,
                                               stage / f"{stem}_tip_path.{fmt}").name)
            flex = [(lab, r) for lab, r in zip(labels, resps, strict=True)
                    if not lab.startswith("rigid")]
            if flex:
                files.append(plots.deflection_figure(
                    sc, [r for _, r in flex], [lab for lab, _ in flex],
                    stage / f"{stem}_deflection.{fmt}").name)
            curves = [(r.history_nfev, r.history_best) for _, r in keyed]
            files.append(plots.convergence_figure(
                curves, labels, stage / f"{stem}_convergence.{fmt}",
                ylabel=f"best feasible {label} [{keyed[0][1].unit}]",
                title=f"{keyed[0][1].optimizer} convergence: {label}, {profile}").name)
    vsc = validation["_scenario"]
    pres = validation["_prescribed"]
    labels = list(pres)
    files.append(plots.torque_figure(vsc, [pres[k] for k in labels], labels,
                                     stage / f"table2_torques.{fmt}").name)
    ol = validation["_open_loop"]
    tip_labels = ["rigid"] + [f"{k}" for k in ol]
    files.append(plots.tip_path_figure(vsc, [pres["rigid"]] + [ol[k] for k in ol], tip_labels,
                                       stage / f"table2_tip_open_loop.{fmt}").name)
    files.append(plots.tip_path_figure(vsc, [pres[k] for k in labels], labels,
                                       stage / f"table2_tip_prescribed.{fmt}").name)
    return files


def _bound_summary(b) -> dict[str, Any]:
    return {"value": float(b.value), "unit": b.unit, "feasible": bool(b.feasible),
            "intervals": int(b.intervals), "status": b.solver_status, "solve_s": float(b.solve_s),
            "duration": float(b.duration), "payload": float(b.payload),
            "max_violation": float(b.max_violation)}


def _report(rows, validation, level, optimizer, seed, budgets, base, wall, figures,
            bounds) -> str:
    link = base.arm.links[0]
    bd, bt = bounds["dlcc"], bounds["min-time"]
    lines = [
        "# flexarm: reproduction of Esfandiar & Korayem (2016)",
        "",
        f"Budget level `{level}` (evaluations: rigid {budgets['rigid']}, flexible "
        f"{budgets['flexible']}, flexible bspline from the rigid optimum "
        f"{budgets.get('warm', budgets['flexible'])}, validation {budgets['effort']}), "
        f"optimizer `{optimizer}`"
        + (" (the paper's Harmony Search, HMS = 10, HMCR = 0.75, PAR = 0.25)"
           if optimizer == "hs" else
           "; the paper's Harmony Search (HMS = 10, HMCR = 0.75, PAR = 0.25) runs with "
           "`--optimizer hs`")
        + f", seed {seed}. Flexible rows: the multi-fidelity pipeline of `flexarm plan` "
        "(the optimizer screens a coarse model; local searches from the rigid optima; "
        f"verified on the full model). Total wall time {wall:.1f} s.",
        "",
        f"Arm `paper-table3`: G = {link.shear_modulus:g} Pa, k = {link.shear_factor:.4g}, "
        f"{link.elements} elements per link, shear `{base.model.shear}`, kinematics "
        f"`{base.model.kinematics}`, rotary inertia {base.model.rotary_inertia}, time step "
        f"{base.model.time_step:g} s, start `{base.model.initial}`.",
        "",
        f"Last column: each optimal motion (its T and payload) simulated with the physical "
        f"model options ({', '.join(f'{k} = {v}' for k, v in PHYSICAL_OPTIONS.items())}; no "
        f"damping) on the row's flexible model (rigid rows: large model), joints held at "
        f"the goal for {PHYSICAL_HOLD:g} s after T: the residual amplitude max |X_tip - "
        "X_goal| over the hold, the settling time after T (band ε), whether the tip stays "
        "within ε = "
        f"{1e3 * base.task.tolerance:g} mm over the whole hold, and the torque margin "
        "1 - max|τ|/τ_max over [0, T + S].",
        "",
        "The yardstick (issue 11): the rigid optimal-control bound of `flexarm bound` "
        f"({bd.intervals} intervals) is {bd.value:.4f} kg at T = {bd.duration:g} s and "
        f"{bt.value:.4f} s at m_tip = {bt.payload:g} kg: no rigid motion under the same "
        "constraints does better. The gap column compares every row with it (flexible rows "
        f"only approximately: the bound is rigid). The bspline rows (K = "
        f"{BSPLINE_CONTROL_POINTS} control points per joint) have no paper value; the rigid "
        "one is planned with exact-gradient SLSQP, the flexible ones start from it.",
        "",
        "## Table 4: maximum dynamic load carrying capacity at T = 2 s",
        "",
        _md_table(rows["table4"], "kg"),
        "",
        f"## Table 5: minimum transfer time with m_tip = {TABLE5_PAYLOAD} kg",
        "",
        _md_table(rows["table5"], "s"),
        "",
        "## Table 2 validation case (Figs. 3-4; no printed values)",
        "",
        f"Minimum peak |τ|/τ_max on the rigid model: {validation['value']:.4f} "
        f"({'feasible' if validation['feasible'] else 'infeasible'}), x = "
        + ", ".join(f"{v:.4g}" for v in validation["x"]) + ".",
        "",
        "| model | peak τ1 [N·m] | peak τ2 [N·m] | final tip error, prescribed joints [mm] "
        "| final tip error, rigid torques open loop [mm] |",
        "|---|---|---|---|---|",
    ]
    for k, pk in validation["peak_torque"].items():
        ol = validation["tip_error_open_loop"].get(k)
        lines.append(f"| {k} | {pk[0]:.3f} | {pk[1]:.3f} | "
                     f"{1e3 * validation['tip_error_prescribed'][k]:.2f} | "
                     f"{'-' if ol is None else f'{1e3 * ol:.2f}'} |")
    lines += ["", "## Figures", ""] + [f"- `{f}`" for f in figures] + [""]
    return "\n".join(lines)
