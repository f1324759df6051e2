"""``report.html``: one self-contained interactive page per run directory.

The page is built from the files of the run directory alone (``result.json``,
``timeseries.csv``, ``shapes.npz``, ``config.toml``; ``compare.json``, ``sweep.csv``,
``pareto.json``, ``reproduce.json`` for the studies), so ``flexarm report DIR`` regenerates
it and every command writes it the same way (:func:`after_run`). Plotly's JavaScript
(the basic bundle, vendored: :func:`plotly_js`) and the arm animation
(``assets/arm.js``) are inlined: the file opens offline from disk and can be sent as one
file. Figures are plain Plotly JSON built here; numbers are written with 6 significant
digits.
"""

from __future__ import annotations

import contextlib
import contextvars
import html
import json
import math
import sys
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from flexarm.errors import ConfigError
from flexarm.report import html_pages
from flexarm.report.html_pages import MAX_FRAMES, MAX_SAMPLES, REPORT_NAME, SUB_RUNS

__all__ = ["MAX_FRAMES", "MAX_SAMPLES", "REPORT_NAME", "after_run", "disabled", "enabled",
           "plotly_js", "run_kind", "write_cases", "write_report"]

#: The vendored plotly.js bundle (``assets/``) and its version.
PLOTLY_ASSET = "plotly-basic.min.js"

_ENABLED: contextvars.ContextVar[bool] = contextvars.ContextVar("flexarm_report", default=True)
_MARKERS = {"compare.json": "compare", "reproduce.json": "reproduce", "sweep.json": "sweep",
            "pareto.json": "pareto", "robustness.json": "robustness", "result.json": "motion"}


def enabled() -> bool:
    """Whether :func:`after_run` writes the report (False under ``--no-report``)."""
    return _ENABLED.get()


@contextlib.contextmanager
def disabled(flag: bool = True):
    """Within the block, :func:`after_run` writes no report when ``flag`` is true."""
    token = _ENABLED.set(not flag)
    try:
        yield
    finally:
        _ENABLED.reset(token)


def plotly_js() -> str:
    """plotly.js, the basic bundle (scatter, bar, pie), vendored in ``assets/``.

    ``plotly.js-basic-dist-min`` 4.2.0 from npm (MIT, ``assets/plotly-LICENSE.txt``): 1.2 MB
    against 4.8 MB for the full bundle of the ``plotly`` package; the report draws only
    scatter and bar traces, and needs no Python dependency for it.
    """
    return _asset(PLOTLY_ASSET)


def after_run(stage: Path) -> Path | None:
    """Write ``report.html`` into a run directory that a command has just written.

    Skipped under ``--no-report``; when the page cannot be built (a bug: the run's files
    are complete), the run's other files are kept and a one-line note goes to stderr.
    """
    if not enabled():
        return None
    try:
        return write_report(stage)
    except Exception as exc:  # noqa: BLE001 - the run's own files must survive a report bug
        _note(f"report.html not written: {type(exc).__name__}: {exc}")
    return None


def write_cases(stage: Path, results: dict[str, Any], folder: str = SUB_RUNS["reproduce"]
                ) -> None:
    """Write the files of each plan of a study (``flexarm plan``'s, without figures) into
    ``stage/folder/KEY/``, for the study's report to link to.

    Parameters
    ----------
    stage : Path
        The study's (staged) output directory.
    results : dict of str to PlanResult
    """
    from flexarm.report.outputs import write_plan

    for key, res in results.items():
        if res is not None and getattr(res, "response", None) is not None:
            write_plan(stage / folder / key, res, plots=False)


def _note(text: str) -> None:
    sys.stderr.write(f"flexarm: note: {text}\n")


def run_kind(run_dir: str | Path) -> str:
    """What wrote ``run_dir``: "motion" (simulate, plan, bound), "compare", "reproduce",
    "sweep", "pareto" or "robustness".

    Raises
    ------
    ConfigError
        ``run_dir`` is not a directory or holds none of the files of a run.
    """
    d = Path(run_dir)
    if not d.is_dir():
        raise ConfigError("DIR", str(run_dir), "is not a directory")
    for name, kind in _MARKERS.items():
        if (d / name).is_file():
            return kind
    raise ConfigError("DIR", str(run_dir), "is not a flexarm run directory (it holds none of "
                      + ", ".join(_MARKERS) + ")")


def write_report(run_dir: str | Path) -> Path:
    """Build ``run_dir/report.html`` from the run's files and write it atomically.

    Returns
    -------
    Path
        The written report.

    Raises
    ------
    ConfigError
        Not a run directory, or a file the report needs is missing or unreadable
        (nothing is written).
    """
    from flexarm import io

    d = Path(run_dir)
    kind = run_kind(d)
    sub = d / SUB_RUNS.get(kind, "")
    if kind in SUB_RUNS and sub.is_dir():  # a study's runs first: its page links to them
        for run in sorted(p for p in sub.iterdir() if p.is_dir()):
            if (run / "result.json").is_file() and (run / "timeseries.csv").is_file():
                write_report(run)
    page = html_pages.BUILDERS[kind](d)
    js = plotly_js()
    text = render(page, js)
    path = d / REPORT_NAME
    io.atomic_write_text(path, text)
    return path


def _asset(name: str) -> str:
    return resources.files("flexarm.report").joinpath("assets", name).read_text("utf-8")


def render(page: dict[str, Any], plotly: str) -> str:
    """The HTML text of a page (``title``, ``sections`` of HTML, ``figures``, ``arm``)."""
    data = {"figures": page.get("figures", []), "arm": page.get("arm")}
    body = "\n".join(page["sections"])
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="flexarm">
<title>{html.escape(page['title'])}</title>
<style>{_asset('report.css')}</style>
</head><body>
<header><h1>{html.escape(page['title'])}</h1>
<p class="sub">{html.escape(page.get('subtitle', ''))}</p></header>
<main>
{body}
</main>
<footer>Written by flexarm; opens offline (plotly.js and the animation are inlined).</footer>
<script type="text/plain" id="flexarm-plotly">{_script_safe(plotly)}</script>
<script>window.FLEXARM = {_script_safe(dumps(data))};</script>
<script>{_asset('arm.js')}</script>
</body></html>
"""


def _script_safe(text: str) -> str:
    """Text safe inside a ``<script>`` element (no ``</script`` ends it early)."""
    return text.replace("</script", "<\\/script").replace("</SCRIPT", "<\\/SCRIPT")


# ----------------------------------------------------------------------------- JSON
def _num(v: float) -> str:
    return f"{v:.6g}" if math.isfinite(v) else "null"


def dumps(obj: Any) -> str:
    """Compact JSON; numpy arrays and floats with 6 significant digits, nan/inf as null."""
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fiub":
            a = np.asarray(obj, float)
            if a.ndim == 1:
                return "[" + ",".join(map(_num, a.tolist())) + "]"
            return "[" + ",".join(dumps(row) for row in a) + "]"
        return dumps(obj.tolist())
    if isinstance(obj, bool) or obj is None:
        return json.dumps(obj)
    if isinstance(obj, float | np.floating):
        return _num(float(obj))
    if isinstance(obj, int | np.integer):
        return str(int(obj))
    if isinstance(obj, dict):
        return "{" + ",".join(f"{json.dumps(str(k))}:{dumps(v)}" for k, v in obj.items()) + "}"
    if isinstance(obj, list | tuple):
        return "[" + ",".join(dumps(v) for v in obj) + "]"
    return json.dumps(str(obj) if not isinstance(obj, str) else obj)
