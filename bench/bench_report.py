"""Size and load time of report.html in headless Chromium (Debian's, via Playwright).

    .venv/bin/python bench/bench_report.py DIR        # a run directory with report.html
    .venv/bin/python bench/bench_report.py            # makes one: 2-s large-model simulate

Prints the file size, and the median of five loads of: the first screen (summary, margins,
the arm drawn: ``flexarmReport.drawnMs``), the first plot, and the last plot drawn
(``readyMs``), each from navigation start; the baseline, measured in the same run, is a page
that holds only the same inlined plotly.js (its parse and run time), and the ratios are
against it; and the CPU time the browser's processes spent on the whole load (from
/proc: what the page costs, whatever the machine's load). Nothing is asserted (the
targets: < 5 MB and the page open in < 2 s).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _run_dir() -> Path:
    from flexarm.cli import main

    out = Path(tempfile.mkdtemp()) / "large"
    t0 = time.perf_counter()
    assert main(["simulate", "--preset", "paper-table3", "--model", "large", "--params",
                 "0.25,0.75,0.25,0.75", "--no-plots", "--quiet", "--out", str(out)]) == 0
    print(f"made {out} (2-s large-model simulate, 4 elements per link) in "
          f"{time.perf_counter() - t0:.1f} s")
    return out


def _cpu_seconds(profile: str) -> float:
    """CPU time (user + system) of this browser's processes so far, s (Linux /proc): the
    browser started with ``--user-data-dir=profile`` and all its descendants (renderers,
    GPU/compositor, utilities). What the page costs, whatever the machine's load."""
    import os

    tick = os.sysconf("SC_CLK_TCK")
    stat, root = {}, None
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        stat[int(pid)] = (int(fields[1]), (int(fields[11]) + int(fields[12])) / tick)
        if f"--user-data-dir={profile}".encode() in cmd and b"--type=" not in cmd:
            root = int(pid)
    mine, grew = {root}, True
    while grew:
        new = {p for p, (ppid, _) in stat.items() if ppid in mine} - mine
        mine |= new
        grew = bool(new)
    return sum(stat[p][1] for p in mine if p in stat)


def main() -> None:
    from playwright.sync_api import sync_playwright

    from flexarm.report.html import plotly_js

    d = Path(sys.argv[1]) if len(sys.argv) > 1 else _run_dir()
    page = d / "report.html"
    base = Path(tempfile.mkdtemp()) / "plotly-only.html"
    base.write_text("<!DOCTYPE html><html><body><script>" + plotly_js() +
                    "</script><script>window.flexarmReport = {drawnMs: performance.now(), "
                    "firstMs: performance.now(), readyMs: performance.now()};"
                    "document.body.setAttribute('data-plots', 'ready')</script></body></html>")
    print(f"{page}: {page.stat().st_size / 1e6:.2f} MB")
    with sync_playwright() as p:
        profile = tempfile.mkdtemp(prefix="flexarm-bench-chromium-")
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path="/usr/bin/chromium", headless=True, args=ARGS,
            viewport={"width": 1280, "height": 900})
        res = {}
        for name, path in (("baseline (plotly.js only)", base), ("report", page)):
            rows = []
            for _ in range(5):
                pg = ctx.new_page()
                cpu0 = _cpu_seconds(profile)
                pg.goto(path.as_uri())
                pg.wait_for_function("document.body.getAttribute('data-plots') === 'ready'",
                                     timeout=120_000)
                cpu = _cpu_seconds(profile) - cpu0
                r = pg.evaluate("window.flexarmReport")
                rows.append((r["drawnMs"], r["firstMs"], r["readyMs"], 1e3 * cpu))
                pg.close()
            res[name] = [statistics.median(c) for c in zip(*rows, strict=True)]
        ctx.close()
    b = res["baseline (plotly.js only)"][0]
    for name, (drawn, first, ready, cpu) in res.items():
        print(f"{name:28s} first screen {drawn:7.0f} ms ({drawn / b:4.2f}x)  first plot "
              f"{first:7.0f} ms  all plots {ready:7.0f} ms ({ready / b:4.2f}x)  browser CPU "
              f"{cpu:6.0f} ms")


if __name__ == "__main__":
    main()
