"""The pages of ``report.html``: what each kind of run directory shows.

Each builder reads a run directory and returns a page: ``title``, ``subtitle``,
``sections`` (HTML strings), ``figures`` (Plotly JSON: ``{"id", "data", "layout",
"time"}``, ``time`` for the time-series plots that show the animation's time cursor,
``links`` for a study figure whose points open their run's report) and ``arm`` (the
animation's data, :func:`arm_data`). :mod:`flexarm.report.html` renders them.
"""

from __future__ import annotations

import json
import math
from html import escape
from pathlib import Path
from typing import Any

import numpy as np

from flexarm.errors import ConfigError

__all__ = ["BUILDERS", "MAGNIFICATIONS", "MAX_FRAMES", "MAX_SAMPLES", "REPORT_NAME", "SUB_RUNS",
           "arm_data", "motion_page", "run_key"]

#: File name of the report in a run directory.
REPORT_NAME = "report.html"
#: Largest number of animation frames embedded (the samples are thinned evenly above it).
MAX_FRAMES = 800
#: Largest number of samples per time-series trace (thinned evenly above it).
MAX_SAMPLES = 6000
#: Deflection magnifications of the report's slider.
MAGNIFICATIONS = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000)
#: The folder of a study's runs, whose reports its page links to (by kind of study).
SUB_RUNS = {"sweep": "points", "reproduce": "cases", "pareto": "runs"}

_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]
_MODEL_COLORS = {"rigid": "#1f77b4", "small": "#ff7f0e", "large": "#2ca02c"}


# ----------------------------------------------------------------------------- reading
def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text("utf-8"))
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "<file>", f"cannot be read as JSON: "
                          f"{getattr(exc, 'strerror', None) or exc}") from None


def _scenario(d: Path):
    from flexarm import config as cfg

    path = d / "config.toml"
    if not path.is_file():
        raise ConfigError(str(path), "<missing>", "the run directory has no config.toml "
                          "(the limits and the task come from it)")
    return cfg.load_config(path)


def _timeseries(d: Path) -> dict[str, np.ndarray]:
    from flexarm import io

    path = d / "timeseries.csv"
    if not path.is_file():
        raise ConfigError(str(path), "<missing>", "the run has no timeseries.csv: there is "
                          "nothing to plot (run the command again)")
    cols, data = io.read_timeseries(path)
    need = {"t", "q1", "tau1", "tip_x", "tip_z"}
    if not need <= set(cols):
        raise ConfigError(str(path), "<file>", "lacks the columns "
                          + ", ".join(sorted(need - set(cols))) + " of a flexarm timeseries")
    return {c: data[:, i] for i, c in enumerate(cols)}


def _thin(n: int, most: int) -> np.ndarray:
    """At most ``most`` evenly spread indices of 0..n-1, first and last included."""
    if n <= most:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, most)).astype(int))


def _fmt(v: Any, digits: int = 6) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}" if math.isfinite(v) else "–"
    if isinstance(v, list | tuple):
        return ", ".join(_fmt(x, digits) for x in v)
    return str(v)


def _table(header: list[str], rows: list[list[Any]], cls: str = "", raw: bool = False) -> str:
    """An HTML table; cells are escaped unless ``raw`` (then they are HTML already)."""
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = []
    for r in rows:
        cells = "".join(f"<td>{c if raw else escape(_fmt(c))}</td>" for c in r)
        body.append(f"<tr>{cells}</tr>")
    return (f'<table class="{cls}"><thead><tr>{head}</tr></thead>'
            f'<tbody>{"".join(body)}</tbody></table>')


def _files(d: Path) -> str:
    names = sorted(p.name + ("/" if p.is_dir() else "") for p in d.iterdir()
                   if not p.name.startswith(".") and p.name != REPORT_NAME)
    items = "".join(f'<li><a href="{escape(n)}">{escape(n)}</a></li>' for n in names)
    return f'<section id="files"><h2>Files</h2><ul class="files">{items}</ul></section>'


# ----------------------------------------------------------------------------- figures
def _layout(title: str, xtitle: str, ytitle: str, **extra) -> dict:
    return {"title": {"text": title, "x": 0.02}, "height": 360,
            "margin": {"l": 60, "r": 20, "t": 40, "b": 80},
            "xaxis": {"title": {"text": xtitle}, "zeroline": False},
            "yaxis": {"title": {"text": ytitle}, "zeroline": False},
            "legend": {"orientation": "h", "y": -0.3}, "hovermode": "x unified", **extra}


def _line(x, y, name, color=None, dash=None, **extra) -> dict:
    tr = {"type": "scatter", "mode": "lines", "x": x, "y": y, "name": name,
          "line": {"width": 1.6, **({"color": color} if color else {}),
                   **({"dash": dash} if dash else {})}}
    tr.update(extra)
    return tr


def _limit_lines(t0: float, t1: float, limit: np.ndarray, what: str) -> list[dict]:
    out = []
    for j, lim in enumerate(np.atleast_1d(limit)):
        if not math.isfinite(float(lim)):
            continue
        color = _COLORS[j % len(_COLORS)]
        for sign in (1, -1):
            out.append(_line([t0, t1], [sign * lim, sign * lim],
                             f"±{what}{j + 1} limit" if len(np.atleast_1d(limit)) > 1
                             else f"±{what} limit", color, "dash", showlegend=sign == 1,
                             hoverinfo="skip", legendgroup=f"lim{j}"))
    return out


def _hold_shape(T: float, t_end: float) -> list[dict]:
    if t_end <= T * (1 + 1e-9):
        return []
    return [{"type": "rect", "xref": "x", "yref": "paper", "x0": T, "x1": t_end, "y0": 0,
             "y1": 1, "fillcolor": "#888", "opacity": 0.12, "line": {"width": 0},
             "layer": "below"}]


def _motion_figures(ts, sc, T: float, idx: np.ndarray) -> list[dict]:
    t = ts["t"][idx]
    m = sum(1 for k in ts if k.startswith("tau"))
    lim = sc.arm.limits
    t0, t1 = float(t[0]), float(t[-1])
    hold = _hold_shape(T, t1)
    figs = []
    data = [_line(t, ts[f"tau{j + 1}"][idx], f"τ{j + 1}", _COLORS[j]) for j in range(m)]
    data += _limit_lines(t0, t1, np.asarray(lim.torque), "τ")
    figs.append({"id": "fig-torques", "time": True, "data": data,
                 "layout": _layout("Joint torques", "time t [s]", "torque [N·m]",
                                   shapes=list(hold))})
    for key, name, unit, limit in (("q", "Joint angles", "rad", None),
                                   ("dq", "Joint velocities", "rad/s", lim.velocity),
                                   ("ddq", "Joint accelerations", "rad/s²", lim.acceleration)):
        sym = {"q": "θ", "dq": "θ̇", "ddq": "θ̈"}[key]
        data = [_line(t, ts[f"{key}{j + 1}"][idx], f"{sym}{j + 1}", _COLORS[j])
                for j in range(m) if f"{key}{j + 1}" in ts]
        if limit is not None:
            data += _limit_lines(t0, t1, np.asarray(limit), sym)
        figs.append({"id": f"fig-{key}", "time": True, "data": data,
                     "layout": _layout(name, "time t [s]", f"{name.split()[-1]} [{unit}]",
                                       shapes=list(hold))})
    goal = np.asarray(sc.task.goal, float)
    err = ts["tip_error"][idx] if "tip_error" in ts else np.hypot(ts["tip_x"][idx] - goal[0],
                                                                   ts["tip_z"][idx] - goal[1])
    eps = float(sc.task.tolerance)
    band = [{"type": "rect", "xref": "paper", "yref": "y", "x0": 0, "x1": 1, "y0": 0,
             "y1": eps, "fillcolor": "#2ca02c", "opacity": 0.15, "line": {"width": 0},
             "layer": "below"}]
    data = [_line(t, err, "|X_tip − X_goal|", "#000"),
            _line([t0, t1], [eps, eps], f"ε = {eps:g} m", "#2ca02c", "dash", hoverinfo="skip")]
    top = float(np.nanmax(err)) if np.any(np.isfinite(err)) else eps
    low = max(float(np.nanmin(err)) if np.any(np.isfinite(err)) else 0.0, eps / 100)
    yaxis = {"title": {"text": "tip error [m] (log)"}, "type": "log",
             "range": [math.log10(low) - 0.1, math.log10(max(top, eps)) + 0.1]}
    band[0]["y0"] = low / 10
    figs.append({"id": "fig-tip-error", "time": True, "data": data,
                 "layout": _layout("Tip error (green: the ε band; grey: the hold after T)",
                                   "time t [s]", "", shapes=band + hold, yaxis=yaxis)})
    defl = [k for k in ts if k.startswith("defl")]
    if defl and np.any(np.abs(np.column_stack([ts[k] for k in defl])) > 0):
        data = [_line(t, 1e3 * ts[k][idx], f"w{k[4:]}(l) link {k[4:]}", _COLORS[i])
                for i, k in enumerate(defl)]
        figs.append({"id": "fig-deflection", "time": True, "data": data,
                     "layout": _layout("Link tip deflections (own frame)", "time t [s]",
                                       "deflection [mm]", shapes=list(hold))})
    figs.append(_tip_path_figure(ts, sc, idx))
    return figs


def _circle(center, r) -> dict:
    return {"type": "circle", "xref": "x", "yref": "y", "x0": center[0] - r,
            "x1": center[0] + r, "y0": center[1] - r, "y1": center[1] + r,
            "line": {"color": "#2ca02c", "dash": "dot"}, "fillcolor": "rgba(44,160,44,0.08)"}


def _tip_path_figure(ts, sc, idx) -> dict:
    start, goal = np.asarray(sc.task.start, float), np.asarray(sc.task.goal, float)
    data = [_line(ts["tip_x"][idx], ts["tip_z"][idx], "deformed tip", "#000",
                  customdata=ts["t"][idx],
                  hovertemplate="x %{x:.4f} m<br>z %{y:.4f} m<br>t %{customdata:.3f} s"
                                "<extra></extra>")]
    if "rigid_tip_x" in ts:
        data.append(_line(ts["rigid_tip_x"][idx], ts["rigid_tip_z"][idx], "rigid tip",
                          "#1f77b4", "dash", hoverinfo="skip"))
    data.append({"type": "scatter", "mode": "markers+text", "x": [start[0], goal[0]],
                 "y": [start[1], goal[1]], "text": ["start", "goal"],
                 "textposition": "top center", "name": "start, goal",
                 "marker": {"size": 9, "color": ["#555", "#2ca02c"]}})
    lay = _layout(f"Tip path (ε = {sc.task.tolerance:g} m circle at the goal)", "x [m]",
                  "z [m]", shapes=[_circle(goal, float(sc.task.tolerance))],
                  hovermode="closest", height=420)
    lay["yaxis"]["scaleanchor"] = "x"
    return {"id": "fig-tip-path", "time": False, "data": data, "layout": lay}


# ----------------------------------------------------------------------------- the arm
def arm_data(d: Path, ts: dict[str, np.ndarray], sc, T: float) -> dict:
    """The animation's data: thinned frames of the nodal shapes (``shapes.npz``; without it
    straight links from the joint angles), the frame's torques and tip error, the limits,
    start, goal and ε."""
    from flexarm.report.shapes import SHAPES_NAME, Shapes, read_shapes

    path = d / SHAPES_NAME
    m = sum(1 for k in ts if k.startswith("tau"))
    note = ""
    if path.is_file():
        s = read_shapes(path)
    else:
        q = np.column_stack([ts[f"q{j + 1}"] for j in range(m)])
        s = Shapes(t=ts["t"], q=q, qf=np.zeros((len(q), 0)),
                   lengths=np.asarray(sc.arm.lengths, float),
                   elements=np.zeros(m, dtype=np.int64), complete=False)
        note = f"no {SHAPES_NAME} in the run directory: the links are drawn straight"
    idx = _thin(len(s.t), MAX_FRAMES)
    ft = s.t[idx]
    tau = np.column_stack([np.interp(ft, ts["t"], ts[f"tau{j + 1}"]) for j in range(m)])
    goal = np.asarray(sc.task.goal, float)
    tip = np.column_stack([np.interp(ft, ts["t"], ts["tip_x"]),
                           np.interp(ft, ts["t"], ts["tip_z"])])
    err = np.hypot(tip[:, 0] - goal[0], tip[:, 1] - goal[1])
    pidx = _thin(len(ts["t"]), 2000)
    return {**s.to_dict(idx), "tau": tau, "tip_error": err, "tip": tip,
            "tau_max": np.asarray(sc.arm.limits.torque, float), "goal": goal,
            "start": np.asarray(sc.task.start, float), "tolerance": float(sc.task.tolerance),
            "duration": T, "path": np.column_stack([ts["tip_x"][pidx], ts["tip_z"][pidx]]),
            "note": note}


_ARM_PANEL = """<section id="animation"><h2>The arm in motion</h2>
<div class="arm-row"><div class="arm">
<canvas id="arm-canvas" width="600" height="450"></canvas>
<div class="controls">
<button id="arm-play" type="button">▶ play</button>
<label>time <input id="arm-time" type="range" min="0" max="0" step="1" value="0"></label>
<span id="arm-time-label"></span>
<label>deflection ×<input id="arm-magnify" type="range" min="0" max="{kmax}" step="1"
value="0"></label><span id="arm-magnify-label">1</span>
<label>speed <select id="arm-speed"><option value="0.25">0.25×</option>
<option value="0.5">0.5×</option><option value="1" selected>1×</option>
<option value="2">2×</option></select></label>
</div></div>
<div class="arm-side"><div id="arm-readout" class="readout"></div>
<div class="plot" id="fig-torques"></div>
<p class="note" id="arm-note"></p></div></div></section>"""


# ----------------------------------------------------------------------------- pages
def _margin_rows(margins: dict) -> list[list[Any]]:
    rows = []
    for name, mg in sorted(margins.items(), key=lambda kv: (kv[1].get("value") is None,
                                                            kv[1].get("value") or 0.0)):
        rows.append([name, mg.get("value"), mg.get("quantity"), mg.get("limit"),
                     mg.get("unit"), mg.get("time"), mg.get("joint"), mg.get("satisfied"),
                     mg.get("active")])
    return rows


def motion_page(d: Path) -> dict:
    """The page of ``simulate``, ``plan`` and ``bound``."""
    result = _json(d / "result.json")
    if not isinstance(result, dict):
        raise ConfigError(str(d / "result.json"), "<file>", "is not a flexarm result")
    ts = _timeseries(d)
    sc = _scenario(d)
    command = ("bound" if (d / "nodes.csv").is_file() else
               result.get("command") or ("plan" if "objective" in result else "simulate"))
    if command == "simulate":
        T = float(sc.task.duration) if result.get("mode") == "prescribed" else \
            float(ts["t"][-1])
    else:
        T = float(result.get("duration") or sc.task.duration)
    kind = result.get("model") or sc.model.kind
    title = (f"flexarm {command}: {result.get('objective', result.get('profile') or '')}, "
             f"{kind} model").replace(": ,", ":")
    summary: list[list[Any]] = []
    if "value" in result:
        summary.append(["value", f"{_fmt(result.get('value'))} {result.get('unit') or ''}"])
    for key in ("status", "feasible", "reason", "profile", "optimizer", "duration", "payload",
                "nfev", "tip_error_final", "peak_torque", "peak_deflection", "wall_s",
                "message"):
        if result.get(key) not in (None, "", []):
            summary.append([key, result[key]])
    active = result.get("active")
    binding = (", ".join(active) if isinstance(active, list) else active) or "none"
    if active is None:
        binding = ", ".join(n for n, mg in result.get("margins", {}).items()
                            if mg.get("active")) or "none"
    top = (f'<div id="summary"><h2>Summary</h2><p class="binding">Binding '
           f'constraints: <b>{escape(binding)}</b></p>' + _table(["", ""], summary, "kv")
           + "</div>")
    margins = result.get("margins") or {}
    if margins:
        top += ('<div id="margins"><h2>Margins</h2>'
                '<p class="note">Normalized margin: ≥ 0 satisfied, 0 binding; the '
                'time and joint where each is tightest.</p>'
                + _table(["constraint", "margin", "quantity", "limit", "unit",
                          "time [s]", "joint", "satisfied", "binding"],
                         _margin_rows(margins), "margins") + "</div>")
    sections = [f'<section class="side">{top}</section>']
    sections.append(_ARM_PANEL.replace("{kmax}", str(len(MAGNIFICATIONS) - 1)))
    arm = {**arm_data(d, ts, sc, T), "magnifications": list(MAGNIFICATIONS)}
    idx = _thin(len(ts["t"]), MAX_SAMPLES)
    figs = _motion_figures(ts, sc, T, idx)
    sections.append('<section id="plots"><h2>Time series</h2><p class="note">Drag to zoom, '
                    'double-click to reset; click a curve to move the arm to that time.</p>'
                    + '<div class="grid">'
                    + "".join(f'<div class="plot" id="{f["id"]}"></div>' for f in figs
                              if f["id"] != "fig-torques")
                    + "</div></section>")
    sections.append(_files(d))
    sub = (f"{sc.arm.name} · T = {T:g} s · {sc.arm.n_links} links · payload "
           f"{_fmt(result.get('payload', sc.arm.payload.mass))} kg")
    return {"title": title, "subtitle": sub, "sections": sections, "figures": figs,
            "arm": arm}


def sub_reports(d: Path, folder: str) -> dict[str, str]:
    """``{name: relative link}`` of the reports in the run directories ``d/folder/*/``
    (:func:`flexarm.report.html.write_report` writes them before the study's page)."""
    base = d / folder
    return {sub.name: f"{folder}/{sub.name}/{REPORT_NAME}"
            for sub in (sorted(base.iterdir()) if base.is_dir() else [])
            if (sub / REPORT_NAME).is_file()}


def run_key(row: dict[str, Any]) -> str:
    """Folder of a pareto point's plan in the pareto directory's ``runs/``."""
    return f"{row['model']}-m{row['payload_requested']:g}"


def _link(href: str | None, text: str = "report") -> str:
    return f'<a href="{escape(href)}">{escape(text)}</a>' if href else "–"


def _float(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def sweep_page(d: Path) -> dict:
    """The page of ``sweep``: the value against the varied keys, each point linked."""
    import csv as _csv

    spec = _json(d / "sweep.json")
    labels = [v["label"] for v in spec.get("varies", [])] if isinstance(spec, dict) else []
    path = d / "sweep.csv"
    if not path.is_file():
        raise ConfigError(str(path), "<missing>", "the sweep has no sweep.csv")
    with path.open(encoding="utf-8", newline="") as fh:
        rows = list(_csv.DictReader(fh))
    links = {str(int(name)): href for name, href in sub_reports(d, SUB_RUNS["sweep"]).items()
             if name.isdigit()}
    x_label = labels[0] if labels else "index"
    groups: dict[str, list[dict]] = {}
    for r in rows:
        key = ", ".join(f"{lab}={r.get(lab)}" for lab in labels[1:]) or "points"
        groups.setdefault(key, []).append(r)
    data = []
    for i, (name, rs) in enumerate(groups.items()):
        xs = [_float(r.get(x_label)) for r in rs]
        if not all(math.isfinite(x) for x in xs):
            xs = [r.get(x_label) for r in rs]
        data.append({"type": "scatter", "mode": "lines+markers", "name": name, "x": xs,
                     "y": [_float(r.get("value")) for r in rs],
                     "customdata": [links.get(r.get("index"), "") for r in rs],
                     "text": [f"point {r.get('index')}: {r.get('status')}, active "
                              f"{r.get('active') or '-'}" for r in rs],
                     "marker": {"size": 9, "color": _COLORS[i % len(_COLORS)]},
                     "hovertemplate": "%{x}: %{y:.6g}<br>%{text}<br>click: its report"
                                      "<extra></extra>"})
    unit = next((r.get("unit") for r in rows if r.get("unit")), "")
    fig = {"id": "fig-sweep", "time": False, "links": True, "data": data,
           "layout": _layout("Sweep: click a point to open its run's report", x_label,
                             f"value [{unit}]", hovermode="closest", height=420)}
    header = ["point", *labels, "value", "unit", "feasible", "active", "status", "report"]
    trs = [[escape(r.get("index", "")), *(escape(r.get(lab, "")) for lab in labels),
            escape(r.get("value", "")), escape(r.get("unit", "")),
            escape(r.get("feasible", "")), escape(r.get("active", "")),
            escape(r.get("status", "")), _link(links.get(r.get("index")))] for r in rows]
    sections = [f'<section id="summary"><h2>Sweep over {escape(", ".join(labels))}</h2>'
                f'<p>{len(rows)} finished points of {spec.get("mode", "")} runs.</p></section>',
                '<section id="plots"><div class="plot" id="fig-sweep"></div></section>',
                '<section id="points"><h2>Points</h2>' + _table(header, trs, "margins", True)
                + "</section>", _files(d)]
    return {"title": "flexarm sweep", "subtitle": "", "sections": sections,
            "figures": [fig]}


def pareto_page(d: Path) -> dict:
    """The page of ``pareto``: minimum time against payload per model, the fronts."""
    info = _json(d / "pareto.json")
    rows = info.get("rows", []) if isinstance(info, dict) else []
    links = sub_reports(d, SUB_RUNS["pareto"])

    def link(r: dict) -> str:
        try:
            return links.get(run_key(r), "")
        except (KeyError, TypeError, ValueError):
            return ""
    data = []
    for model in info.get("models", []):
        rs = [r for r in rows if r.get("model") == model]
        color = _MODEL_COLORS.get(model, "#000")
        front = sorted((r for r in rs if r.get("on_front")), key=lambda r: r["min_time"])
        data.append({"type": "scatter", "mode": "markers", "name": f"{model}: all points",
                     "x": [r.get("min_time") for r in rs], "y": [r.get("payload") for r in rs],
                     "marker": {"size": 8, "color": color, "symbol": "circle-open"},
                     "text": [f"requested {r.get('payload_requested')} kg, active "
                              f"{r.get('active') or '-'}" for r in rs],
                     "customdata": [link(r) for r in rs],
                     "hovertemplate": "T %{x:.4g} s, m %{y:.4g} kg<br>%{text}<br>click: its "
                                      "report<extra></extra>"})
        data.append({"type": "scatter", "mode": "lines+markers", "name": f"{model}: front",
                     "x": [r["min_time"] for r in front], "y": [r["payload"] for r in front],
                     "line": {"color": color, "shape": "hv"}, "marker": {"color": color}})
    fig = {"id": "fig-pareto", "time": False, "links": True, "data": data,
           "layout": _layout("Payload–time fronts: click a point to open its plan's report",
                             "minimum time [s]", "payload [kg]", hovermode="closest",
                             height=440)}
    header = ["model", "payload requested [kg]", "min time [s]", "payload [kg]", "on front",
              "active", "error", "plan"]
    trs = [[*(escape(_fmt(r.get(c))) for c in ("model", "payload_requested", "min_time",
                                                "payload", "on_front", "active", "error")),
            _link(link(r) or None)] for r in rows]
    sections = ['<section id="plots"><div class="plot" id="fig-pareto"></div></section>',
                '<section id="points"><h2>Points</h2>' + _table(header, trs, "margins", True)
                + "</section>", _files(d)]
    return {"title": "flexarm pareto", "subtitle": f"profile {info.get('profile')}",
            "sections": sections, "figures": [fig]}


def compare_page(d: Path) -> dict:
    """The page of ``compare``: every run's value per optimizer, and the table."""
    info = _json(d / "compare.json")
    runs = info.get("runs", []) if isinstance(info, dict) else []
    names = [r.get("optimizer") for r in info.get("rows", [])]
    data = []
    for i, name in enumerate(names):
        rs = [r for r in runs if r.get("optimizer") == name]
        data.append({"type": "scatter", "mode": "markers", "name": name,
                     "x": [name] * len(rs), "y": [r.get("value") for r in rs],
                     "marker": {"color": _COLORS[i % len(_COLORS)], "size": 9,
                                "opacity": 0.7},
                     "text": [f"seed {r.get('seed')}" for r in rs],
                     "hovertemplate": "%{y:.6g} (%{text})<extra></extra>"})
    unit = info.get("unit", "")
    fig = {"id": "fig-compare", "time": False, "data": data,
           "layout": _layout(f"{info.get('objective')}: value of every run", "optimizer",
                             f"value [{unit}]", hovermode="closest", showlegend=False)}
    cols = ["optimizer", "runs", "feasible_runs", "reached", "median", "best", "worst",
            "median_nfev_to_target", "median_wall_s"]
    trs = [[r.get(c) for c in cols] for r in info.get("rows", [])]
    sections = [f'<section id="summary"><h2>{escape(str(info.get("objective")))}, '
                f'{escape(str(info.get("model")))} model, {escape(str(info.get("profile")))}'
                f'</h2><p>Best known: {_fmt(info.get("best_known"))} {escape(unit)}; budget '
                f'{info.get("budget")} evaluations per run.</p>'
                + _table(cols, trs, "margins") + "</section>",
                '<section id="plots"><div class="plot" id="fig-compare"></div></section>',
                _files(d)]
    return {"title": "flexarm compare", "subtitle": "", "sections": sections,
            "figures": [fig]}


def reproduce_page(d: Path) -> dict:
    """The page of ``reproduce``: Tables 4 and 5 side by side, each row linked to its case."""
    info = _json(d / "reproduce.json")
    links = sub_reports(d, SUB_RUNS["reproduce"])
    sections = [f'<section id="summary"><h2>The paper\'s Tables 4 and 5</h2><p>Budget '
                f'{escape(str(info.get("level")))}, optimizer {escape(str(info.get("optimizer")))}'
                f', seed {info.get("seed")}; wall time {_fmt(info.get("wall_s"), 4)} s.</p>'
                '<div class="side">']
    figs = []
    for table, unit in (("table4", "kg"), ("table5", "s")):
        rows = info.get(table, [])
        trs = []
        for r in rows:
            key = f"{table}-{r.get('profile')}-{r.get('model')}"
            trs.append([escape(str(r.get("profile"))), escape(str(r.get("model"))),
                        escape(_fmt(r.get("paper"), 4)), escape(_fmt(r.get("flexarm"), 5)),
                        escape(_fmt(r.get("bound"), 5)), escape(_fmt(r.get("feasible"))),
                        escape(str(r.get("active"))),
                        _link(links.get(key))])
        name = "Table 4: DLCC [kg]" if table == "table4" else "Table 5: minimum time [s]"
        sections[-1] += (f'<div><h3>{name}</h3>' + _table(
            ["profile", "model", "paper", "flexarm", "bound", "feasible", "active", "run"],
            trs, "margins", True) + "</div>")
        labels = [f"{r.get('profile')} {r.get('model')}" for r in rows]
        figs.append({"id": f"fig-{table}", "time": False, "data": [
            {"type": "bar", "name": "paper", "x": labels, "y": [r.get("paper") for r in rows]},
            {"type": "bar", "name": "flexarm", "x": labels,
             "y": [r.get("flexarm") for r in rows]}],
            "layout": _layout(name, "", unit, barmode="group", hovermode="closest")})
    sections[-1] += "</div></section>"
    sections.append('<section id="plots">' + "".join(
        f'<div class="plot" id="{f["id"]}"></div>' for f in figs) + "</section>")
    sections.append(_files(d))
    return {"title": "flexarm reproduce", "subtitle": "", "sections": sections,
            "figures": figs}


def robustness_page(d: Path) -> dict:
    """The page of ``robustness``: the sensitivity curves (residual amplitude, settling
    time, peak torque over tau_max, worst margin) against each key's factor, with the
    limits, and the table of every re-simulation."""
    info = _json(d / "robustness.json")
    if not isinstance(info, dict) or "rows" not in info:
        raise ConfigError(str(d / "robustness.json"), "<unreadable>", "holds no rows")
    rows, lim = info["rows"], info.get("limits", {})
    keys = list(dict.fromkeys(r.get("key") for r in rows))
    panels = (("residual_amplitude", "residual amplitude over the hold [m]",
               lim.get("tolerance"), "ε"),
              ("settling_time", "settling time after T [s]", lim.get("settle_time"), "hold"),
              ("peak_torque", "peak |τ| / τ_max", lim.get("torque"), "τ_max"),
              ("worst_margin", "worst margin", lim.get("margin"), "0"))
    figures, divs = [], []
    for col, ytitle, limit, lname in panels:
        data = []
        for i, key in enumerate(keys):
            rs = sorted((r for r in rows if r.get("key") == key), key=lambda r: r["factor"])
            data.append(_line([r["factor"] for r in rs],
                              [_float(r.get(col)) for r in rs], key,
                              _COLORS[i % len(_COLORS)], mode="lines+markers"))
        if limit is not None and rows:
            lo = min(r["factor"] for r in rows)
            hi = max(r["factor"] for r in rows)
            data.append(_line([lo, hi], [limit, limit], f"limit ({lname})", "#c00", "dash"))
        fid = f"fig-robust-{col}"
        figures.append({"id": fid, "time": False, "data": data,
                        "layout": _layout(ytitle, "factor on the nominal value", ytitle,
                                          hovermode="closest", height=320)})
        divs.append(f'<div class="plot" id="{fid}"></div>')
    nom = info.get("nominal", {})
    cols = ["key", "factor", "residual_amplitude", "settling_time", "peak_torque",
            "worst_margin", "worst_constraint", "feasible", "error"]
    trs = [[r.get(c) for c in cols] for r in rows]
    sections = [f'<section id="summary"><h2>Sensitivity of the {escape(str(info.get("profile")))}'
                f' motion of {escape(str(info.get("source")))}</h2><p>Nominal: worst margin '
                f'{_fmt(nom.get("worst_margin"))} ({escape(str(nom.get("worst_constraint")))}),'
                f' residual amplitude {_fmt(nom.get("residual_amplitude"))} m.</p></section>',
                '<section id="plots">' + "".join(divs) + "</section>",
                '<section id="points"><h2>Re-simulations</h2>' + _table(cols, trs, "margins")
                + "</section>", _files(d)]
    return {"title": "flexarm robustness", "subtitle": ", ".join(str(k) for k in keys),
            "sections": sections, "figures": figures}


BUILDERS = {"motion": motion_page, "sweep": sweep_page, "pareto": pareto_page,
            "compare": compare_page, "reproduce": reproduce_page,
            "robustness": robustness_page}
