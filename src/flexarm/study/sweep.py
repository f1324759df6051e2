"""Parameter sweeps: the Cartesian product of varied config keys, one plan or simulation each.

A sweep is described by a :class:`SweepSpec` (the base scenario, the varied
keys and what to run at each point) and run by :func:`run_sweep` through any
executor of :mod:`flexarm.executors`.  Its output directory holds

- ``sweep.json``: the spec (checked again by ``--resume``);
- ``points/NNNN/``: one directory per point, published atomically
  (:func:`flexarm.io.output_dir`) by the worker that computed it: ``point.json``
  (the row below, plus the error of a failed point), and for a successful
  point the files of ``flexarm plan`` / ``flexarm simulate`` (no figures);
- ``sweep.csv``: one row per finished point, rewritten atomically every
  :data:`CSV_EVERY` seconds while the sweep runs and when it ends (also on
  Ctrl-C), with the varied values, ``value``, ``unit``, ``feasible``,
  ``active`` (margins <= 1e-3, joined by "+"), ``tightest`` (the smallest
  margin), ``wall_s``, ``status`` and ``error``;
- figures of the value against the varied keys (:mod:`flexarm.study.plots`).

Every point is computed from its own scenario with its own seed, with no state
shared between points, so ``sweep.csv`` holds the same values (all columns but
``wall_s``) whatever the executor, the number of workers, the order in which
points finish, a resumed run or a worker that died and whose points ran again.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np

from flexarm import config as cfg
from flexarm import io
from flexarm.arm import Scenario
from flexarm.errors import ConfigError
from flexarm.executors import Executor, executor_context
from flexarm.report.html import after_run

__all__ = [
    "ALIASES",
    "MAX_POINTS",
    "PointOutcome",
    "SweepSpec",
    "Vary",
    "load_points",
    "parse_vary",
    "evaluate_point",
    "run_point",
    "run_sweep",
    "split_values",
]

FOUND_KEYS = {"payload": ("payload.mass", "the largest tip mass", "duration"),
              "duration": ("task.duration", "the shortest T", "payload")}
"""Per input an objective may find (:attr:`~flexarm.planning.ObjectiveSpec.finds`): the
config key a plan sweep may not vary then, what is found, and what to vary instead."""

ALIASES = {"duration": "task.duration", "payload": "payload.mass"}
"""Short names accepted by ``--vary`` besides every ``--set`` key."""

SPEC_NAME = "sweep.json"
CSV_NAME = "sweep.csv"
POINTS_DIR = "points"
CSV_EVERY = 2.0
"""Seconds between rewrites of sweep.csv while a sweep runs (and once at the end)."""
MAX_POINTS = 10_000
"""Largest sweep that is run (points of the Cartesian product, and values of one LO:HI:N);
a larger one is refused before any work, naming its size. Each point is a plan or a
simulation (about a second at least, on the rigid model) with its own directory, and
building and checking its scenario takes 2-5 ms (a million points: over 10 minutes of
silent checks, then a million directories). A library user may raise it
(``flexarm.study.sweep.MAX_POINTS = 100_000``)."""
RESULT_COLUMNS = ["value", "unit", "feasible", "active", "tightest", "wall_s", "status", "error"]


def split_values(text: str) -> list[str]:
    """Split a value list on the commas that are not inside ``[...]`` or quotes.

    >>> split_values("1,[2,3],'a,b'")
    ['1', '[2,3]', "'a,b'"]
    """
    out, depth, quote, cur = [], 0, None, []
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur).strip())
    return out


@dataclasses.dataclass(frozen=True)
class Vary:
    """One varied key and its values.

    Attributes
    ----------
    label : str
        The name as typed (``duration``, ``links.elements``...): a column of sweep.csv.
    key : str
        The config key it sets (``duration`` -> ``task.duration``).
    values : tuple
        Values in order (numbers, strings, lists: whatever TOML reads).
    """

    label: str
    key: str
    values: tuple

    def __post_init__(self) -> None:
        if not self.values:
            raise ConfigError("--vary", self.label, "needs at least one value")
        if len(set(map(repr, self.values))) != len(self.values):
            raise ConfigError("--vary", f"{self.label}={list(self.values)}",
                              "lists a value twice")

    def to_dict(self) -> dict:
        return {"label": self.label, "key": self.key, "values": list(self.values)}


def parse_vary(text: str) -> Vary:
    """Read ``KEY=V1,V2,...`` or ``KEY=LO:HI:N`` (N values from LO to HI, linspace).

    Values are read like ``--set`` values (TOML: ``1.5``, ``-1``, ``"large"``,
    ``[1,2]``; a bare word is a string).  ``duration`` and ``payload`` stand
    for ``task.duration`` and ``payload.mass``.  Whether the key exists and
    the values are allowed is checked when the scenarios are built
    (:meth:`SweepSpec.scenarios`).

    Raises
    ------
    ConfigError
        Naming the text as typed and the allowed forms.
    """
    forms = "use KEY=V1,V2,... or KEY=LO:HI:N, e.g. duration=1:3:5 or links.elements=2,4"
    if "=" not in text:
        raise ConfigError("--vary", text, forms)
    label, raw = (s.strip() for s in text.split("=", 1))
    if not label or not raw:
        raise ConfigError("--vary", text, forms)
    key = ALIASES.get(label, label)
    parts = raw.split(":")
    if len(parts) == 3 and "[" not in raw and not raw.startswith(("'", '"')):
        try:
            lo, hi = float(parts[0]), float(parts[1])
            n = int(parts[2])
        except ValueError:
            raise ConfigError("--vary", text, "LO:HI:N needs two numbers and an integer "
                              "count, e.g. duration=1:3:5") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or n < 1 or (n == 1 and lo != hi):
            raise ConfigError("--vary", text, "LO:HI:N needs finite LO, HI and N >= 2 "
                              "(N = 1 only with LO = HI)")
        if n > MAX_POINTS:
            raise ConfigError("--vary", text, f"N = {n:,} values: a sweep runs at most "
                              f"{MAX_POINTS:,} points (flexarm.study.sweep.MAX_POINTS)")
        values = tuple(float(v) for v in np.linspace(lo, hi, n))
    elif len(parts) in (2, 4) and all(_is_number(p) for p in parts if p):
        raise ConfigError("--vary", text, forms)
    else:
        items = split_values(raw)
        if any(not v for v in items):
            raise ConfigError("--vary", text, "has an empty value; " + forms)
        values = tuple(cfg.parse_override(f"{key}={v}")[1] for v in items)
    return Vary(label, key, values)


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


Mode = Literal["plan", "simulate"]


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs.

    Parameters
    ----------
    source : str
        ``preset:NAME`` or ``config:PATH``.
    sets : tuple of (str, value)
        Base overrides (``--set``, ``--model``...), applied before the varied keys.
    varies : tuple of Vary
        Varied keys; the points are their Cartesian product (last key fastest).
    mode : {"plan", "simulate"}
    objective : str, optional
        Plan objective ("dlcc", "min-time", "min-effort"); plan mode only.
    profile : str
    params : tuple of float
        Design vector of simulate mode.
    optimizer, budget, seed
        Plan mode: the optimizer, its budget (None: the objective's default) and seed.
    robust : tuple of str
        Plan mode: ``KEY=LO:HI`` model errors each point's plan must hold for
        (:mod:`flexarm.planning.robust`, relative to the point's scenario).
    robust_samples : int
        Sobol points of the robust set (seeded by ``seed``).
    """

    source: str
    sets: tuple = ()
    varies: tuple = ()
    mode: Mode = "simulate"
    objective: str | None = None
    profile: str = "trapezoid"
    params: tuple = ()
    optimizer: str = "de"
    budget: int | None = None
    seed: int = 0
    robust: tuple = ()
    robust_samples: int = 0

    def __post_init__(self) -> None:
        if not self.source.startswith(("preset:", "config:")):
            raise ConfigError("source", self.source, "must be preset:NAME or config:PATH")
        if not self.varies:
            raise ConfigError("--vary", None, "give at least one --vary KEY=VALUES")
        labels = [v.label for v in self.varies]
        keys = [v.key for v in self.varies]
        for i, k in enumerate(keys):
            if k in keys[:i]:
                raise ConfigError("--vary", labels[i], "is varied twice")
        if self.n_points > MAX_POINTS:
            sizes = " x ".join(f"{len(v.values):,} ({v.label})" for v in self.varies)
            raise ConfigError("--vary", sizes, f"{self.n_points:,} points: a sweep runs at "
                              f"most {MAX_POINTS:,} (flexarm.study.sweep.MAX_POINTS); split "
                              "it or use fewer values")
        if self.mode not in ("plan", "simulate"):
            raise ConfigError("mode", self.mode, "must be plan or simulate")
        if self.mode == "plan":
            from flexarm.planning.problems import OBJECTIVES

            if self.objective not in OBJECTIVES:
                raise ConfigError("--objective", self.objective,
                                  "--plan needs --objective " + "|".join(OBJECTIVES))
            for found in OBJECTIVES[self.objective].spec.finds:
                key, what, other = FOUND_KEYS[found]
                if key in keys:
                    raise ConfigError("--vary", labels[keys.index(key)],
                                      f"{self.objective} finds {what}; vary {other} instead")
            if self.params:
                raise ConfigError("--params", list(self.params), "only with --simulate")
            if self.budget is not None and self.budget < 1:
                raise ConfigError("--budget", self.budget, "must be a positive integer")
        elif self.objective is not None:
            raise ConfigError("--objective", self.objective, "only with --plan")
        object.__setattr__(self, "robust", tuple(self.robust))
        if self.robust and self.mode != "plan":
            raise ConfigError("--robust", list(self.robust), "only with --plan")
        self.model_set()      # validates the ranges

    def model_set(self):
        """The :class:`~flexarm.planning.robust.ModelSet` of ``robust``, or None."""
        from flexarm.planning.robust import ModelSet

        return ModelSet.from_options(self.robust, self.robust_samples, self.seed)

    @property
    def labels(self) -> list[str]:
        return [v.label for v in self.varies]

    @property
    def n_points(self) -> int:
        return math.prod(len(v.values) for v in self.varies)

    def points(self) -> list[dict[str, Any]]:
        """The varied values of every point, ``[{label: value}]`` in sweep order."""
        combos = itertools.product(*(v.values for v in self.varies))
        return [dict(zip(self.labels, c, strict=True)) for c in combos]

    def scenario(self, point: dict[str, Any], base: dict | None = None) -> Scenario:
        """The scenario of one point (base overrides, then the varied keys).

        ``base`` is the source's parsed document (:meth:`base_document`), to read it once
        for many points.
        """
        overrides = list(self.sets) + [(v.key, point[v.label]) for v in self.varies]
        if base is not None:
            return cfg.scenario_from_dict(cfg.apply_overrides(base, overrides))
        kind, _, name = self.source.partition(":")
        if kind == "preset":
            return cfg.load_preset(name, overrides)
        return cfg.load_config(name, overrides)

    def base_document(self) -> dict:
        """The parsed TOML of the source, without its description (as ``load_preset``)."""
        import tomllib
        from importlib import resources

        kind, _, name = self.source.partition(":")
        if kind == "preset":
            text = resources.files("flexarm.presets").joinpath(f"{name}.toml").read_text(
                "utf-8")
        else:
            text = Path(name).read_text("utf-8")
        data = tomllib.loads(text)
        data.pop("description", None)
        return data

    def scenarios(self) -> list[Scenario]:
        """Every point's scenario; a bad key or value fails here, before anything runs.

        Raises
        ------
        ConfigError
            Naming the ``--vary`` key and value that were rejected and why (or the
            whole point when no single varied key is to blame).
        """
        points = self.points()
        out = [self._checked_scenario(points[0], None)]  # reads the source, with its errors
        base = self.base_document()
        for point in points[1:]:
            out.append(self._checked_scenario(point, base))
        if self.mode == "simulate":
            from flexarm.profiles import get_profile

            prof = get_profile(self.profile, out[0].arm.n_links)
            if prof.n_params and len(self.params) != prof.n_params:
                raise ConfigError("--params", list(self.params),
                                  f"needs {prof.n_params} values: " + ",".join(prof.param_names))
            prof.validate(np.asarray(self.params, dtype=float))
        return out

    def _checked_scenario(self, point: dict[str, Any], base: dict | None) -> Scenario:
        try:
            return self.scenario(point, base)
        except ConfigError as exc:
            vary = self._vary_of_key(exc.key)
            if vary is not None:
                named = vary.label if exc.key == vary.label else f"{vary.label} ({exc.key})"
                raise ConfigError(f"--vary {named}", exc.value, exc.allowed) from None
            shown = ", ".join(f"{k}={v!r}" for k, v in point.items())
            raise ConfigError("--vary", shown, str(exc)) from None

    def _vary_of_key(self, key: str) -> Vary | None:
        """The varied key a config error's key names (``links.2.elements`` is
        ``links.elements``), or None."""
        def plain(k: str) -> str:
            parts = k.split("[")[0].split(".")
            return f"links.{parts[2]}" if len(parts) == 3 and parts[0] == "links" else \
                ".".join(parts)

        for v in self.varies:
            if key == v.key or plain(key) == plain(v.key):
                return v
        return None

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["varies"] = [v.to_dict() for v in self.varies]
        d["sets"] = [list(s) for s in self.sets]
        d["params"] = list(self.params)
        d["robust"] = list(self.robust)
        return io.to_jsonable(d)


@dataclasses.dataclass(frozen=True)
class PointOutcome:
    """One computed point, before it is written.

    Attributes
    ----------
    index : int
    row : dict
        The sweep.csv row (varied values and :data:`RESULT_COLUMNS`).
    result : object
        PlanResult (plan mode) or ``(response, result_dict)`` (simulate mode);
        None for a failed point.
    traceback : str
        Of a failed point ("" otherwise).
    """

    index: int
    row: dict
    result: Any = None
    traceback: str = ""


def run_point(task: tuple[SweepSpec, int, dict, Scenario, str]) -> dict:
    """Run one point and publish its directory (in a worker); returns its sweep.csv row.

    The worker writes the point's files itself, so the process that drives the
    sweep only collects rows; with a remote cluster the output directory must be
    on a filesystem the workers share.

    Parameters
    ----------
    task : (SweepSpec, index, point, Scenario, out)
        ``point`` is ``{label: value}``; ``out`` the sweep directory.
    """
    spec, index, point, sc, out = task
    outcome = evaluate_point(spec, index, point, sc)
    _write_point(Path(out), spec, outcome, sc)
    return outcome.row


def evaluate_point(spec: SweepSpec, index: int, point: dict, sc: Scenario) -> PointOutcome:
    """Compute one point.  Errors are caught and recorded, never raised."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {"index": index, **point}
    try:
        if spec.mode == "plan":
            result = _plan_point(spec, sc)
            res_row = {"value": result.value, "unit": result.unit or "",
                       "feasible": bool(result.feasible), "active": "+".join(result.active),
                       "tightest": _tightest(result.margins)}
        else:
            result, res_row = _simulate_point(spec, sc)
        row.update(res_row, wall_s=time.perf_counter() - t0, status="ok", error="")
        return PointOutcome(index, row, result)
    except Exception as exc:  # noqa: BLE001 - a failed point is data, the sweep goes on
        row.update(value=math.nan, unit="", feasible=False, active="", tightest="",
                   wall_s=time.perf_counter() - t0, status="failed",
                   error=f"{type(exc).__name__}: {exc}".replace("\n", " "))
        return PointOutcome(index, row, None, traceback.format_exc())


def _plan_point(spec: SweepSpec, sc: Scenario):
    from flexarm.planning.api import plan
    from flexarm.planning.settings import ProblemSettings, RunSettings, SearchSettings

    return plan(sc, spec.objective, spec.profile,
                problem=ProblemSettings(robust=spec.model_set()),
                search=SearchSettings(optimizer=spec.optimizer, seed=spec.seed,
                                      budget=spec.budget), run=RunSettings(workers=1))


def _simulate_point(spec: SweepSpec, sc: Scenario) -> tuple[Any, dict]:
    """``flexarm.simulate`` of ``spec.params``; value = max_j peak |tau_j| / tau_max_j."""
    from flexarm.simulation import simulate

    res = simulate(sc, spec.profile, np.asarray(spec.params, dtype=float))
    ratio = float(np.max(res.peak_torque / np.asarray(sc.arm.limits.torque)))
    result = {"command": "sweep/simulate", "peak_torque_ratio": ratio, **res.to_dict()}
    row = {"value": ratio, "unit": "peak|tau|/tau_max", "feasible": bool(res.feasible),
           "active": "+".join(m.name for m in res.margins if m.is_active()),
           "tightest": _tightest(res.margins)}
    return (res.response, result), row


def _tightest(margins) -> str:
    """Name of the smallest finite margin ("" if none can bind)."""
    finite = [m for m in margins if math.isfinite(m.value)]
    return min(finite, key=lambda m: m.value).name if finite else ""


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float | np.floating):
        return "" if math.isnan(v) else repr(float(v))
    if isinstance(v, list | tuple):
        return '"' + json.dumps(io.to_jsonable(v)) + '"'
    text = "" if v is None else str(v)
    if any(c in text for c in ',"\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def _point_dir(out: Path, index: int, n: int) -> Path:
    return out / POINTS_DIR / f"{index:0{max(4, len(str(n - 1)))}d}"


def load_points(out: Path, spec: SweepSpec | None = None) -> dict[int, dict]:
    """Rows of the finished points of a sweep directory, ``{index: row}``.

    A ``point.json`` that cannot be read, is not a record of this layout, or (with
    ``spec``) whose row is not the point of its directory (index, varied values,
    columns) is skipped: that point counts as not finished and runs again.
    """
    rows = {}
    pdir = Path(out) / POINTS_DIR
    points = spec.points() if spec is not None else None
    if pdir.is_dir():
        for f in sorted(pdir.glob("*/point.json")):
            try:
                rec = json.loads(f.read_text("utf-8"))
            except (OSError, ValueError):
                continue
            row = rec.get("row") if isinstance(rec, dict) else None
            index = row.get("index") if isinstance(row, dict) else None
            if isinstance(index, bool) or not isinstance(index, int):
                continue
            if points is not None and not _row_matches(row, index, f.parent.name, points,
                                                       spec):
                continue
            rows[index] = row
    return rows


def _row_matches(row: dict, index: int, dirname: str, points: list[dict],
                 spec: SweepSpec) -> bool:
    """``row`` is a complete sweep.csv row of point ``index``, stored in its own directory."""
    if not (0 <= index < len(points)) or not dirname.isdigit() or int(dirname) != index:
        return False
    if any(c not in row for c in [*spec.labels, *RESULT_COLUMNS]):
        return False
    return io.to_jsonable(points[index]) == {k: row[k] for k in spec.labels}


def _write_point(out: Path, spec: SweepSpec, outcome: PointOutcome, sc: Scenario) -> None:
    from flexarm.report.outputs import write_plan, write_simulation

    with io.output_dir(_point_dir(out, outcome.index, spec.n_points)) as stage:
        if outcome.result is not None:
            if spec.mode == "plan":
                write_plan(stage, outcome.result, plots=False)
            else:
                resp, result = outcome.result
                write_simulation(stage, sc, resp, result, plots=False)
        else:
            io.atomic_write_text(stage / "config.toml", cfg.dump_toml(sc))
        io.write_json(stage / "point.json", {"row": outcome.row,
                                             "traceback": outcome.traceback})


def _remove_partials(out: Path) -> None:
    """Remove staging folders left by points that were interrupted while writing."""
    import shutil

    for stage in (out / POINTS_DIR).glob(".*.partial-*"):
        shutil.rmtree(stage, ignore_errors=True)


def _write_csv(out: Path, spec: SweepSpec, rows: dict[int, dict]) -> None:
    cols = ["index", *spec.labels, *RESULT_COLUMNS]
    ordered = [rows[i] for i in sorted(rows)]
    if ordered:
        io.write_rows(out / CSV_NAME, ordered, cols, cell=_cell)
    else:
        io.atomic_write_text(out / CSV_NAME, ",".join(cols) + "\n")


def run_sweep(spec: SweepSpec, out: str | Path, workers: int | str | Executor = 1,
              scheduler: str | None = None, resume: bool = False, plots: bool = True,
              fmt: str = "png",
              progress: Callable[[int, int, dict], None] | None = None) -> list[dict]:
    """Run a sweep into ``out`` (see the module docstring for the files).

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output directory.  Without ``resume`` it must not hold a sweep already.
    workers : int, str or Executor
        Executor of the points (:func:`flexarm.executors.get_executor`).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of an existing Dask scheduler.
    resume : bool
        Skip the points of ``out`` that finished successfully (failed points
        run again); the spec must be the one stored in ``out/sweep.json``.
    plots : bool
        Write the figures at the end.
    progress : callable, optional
        ``progress(done, total, row)`` after each point.

    Returns
    -------
    list of dict, length spec.n_points
        The rows of sweep.csv, in sweep order.

    Raises
    ------
    ConfigError
        Bad keys or values (before anything runs), a resume whose spec differs.
    KeyboardInterrupt
        Passed on after the finished points have been written.
    """
    out = Path(out)
    scenarios = spec.scenarios()  # validates every point before anything runs
    stored = out / SPEC_NAME
    if resume:
        if not stored.is_file():
            raise ConfigError("--resume", str(out), f"holds no {SPEC_NAME} of an earlier sweep")
        try:
            old = json.loads(stored.read_text("utf-8"))
        except (OSError, ValueError) as exc:
            raise ConfigError("--resume", str(out), f"its {SPEC_NAME} cannot be read "
                              f"({getattr(exc, 'strerror', None) or exc}); it is not the "
                              "record of an earlier sweep: give another --out") from None
        if not isinstance(old, dict):
            raise ConfigError("--resume", str(out), f"its {SPEC_NAME} holds a JSON "
                              f"{type(old).__name__}, not the record of an earlier sweep: "
                              "give another --out")
        if old != spec.to_dict():
            diff = sorted(k for k in spec.to_dict() if old.get(k) != spec.to_dict()[k])
            raise ConfigError("--resume", str(out), "was a different sweep (differs in "
                              + ", ".join(diff) + "); give the same options")
        rows = {i: r for i, r in load_points(out, spec).items() if r.get("status") == "ok"}
    else:
        if stored.exists():
            raise ConfigError("--out", str(out), f"already holds a sweep ({SPEC_NAME}); use "
                              "--resume DIR to continue it, or another --out")
        rows = {}
    points = spec.points()
    todo = [(spec, i, p, scenarios[i], str(out.resolve())) for i, p in enumerate(points)
            if i not in rows]
    ex_cm = executor_context(workers, scheduler)  # an unreachable scheduler fails here
    out.mkdir(parents=True, exist_ok=True)
    _remove_partials(out)
    io.write_json(stored, spec.to_dict())
    _write_csv(out, spec, rows)
    last = [time.monotonic()]

    def on_result(_: int, row: dict) -> None:
        rows[int(row["index"])] = row
        if time.monotonic() - last[0] > CSV_EVERY or len(rows) == len(points):
            _write_csv(out, spec, rows)  # throttled: O(N) per write, not per point
            last[0] = time.monotonic()
        if progress is not None:
            progress(len(rows), len(points), row)

    try:
        with ex_cm as ex:
            ex.map(run_point, todo, on_result=on_result)
    finally:  # Ctrl-C, a lost cluster: sweep.csv lists every finished point
        _write_csv(out, spec, rows)
        _remove_partials(out)
    ordered = [rows[i] for i in range(len(points))]
    if plots:
        from flexarm.study.plots import sweep_figures

        sweep_figures(out, spec, ordered, fmt=fmt)
    after_run(out)
    return ordered


def read_sweep_csv(path: str | Path) -> list[dict[str, str]]:
    """The rows of a sweep.csv as dicts of strings (for tests and reports)."""
    import csv

    with Path(path).open(encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))
