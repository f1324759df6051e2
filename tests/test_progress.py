"""Progress bar of a flexible plan (issue 12, target 5): ETA on a terminal, silent otherwise."""

from __future__ import annotations

import io
import re
import sys
from dataclasses import replace

from flexarm import cli as cli_mod
from flexarm.config import load_preset
from flexarm.planning.api import planned_evaluations
from flexarm.planning.multifidelity import MultiFidelity
from flexarm.report.progress import progress_bar


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_bar_shows_eta_on_a_terminal(monkeypatch):
    err = _Tty()
    monkeypatch.setattr(sys, "stderr", err)
    bar = cli_mod._Progress(50, "de dlcc large", quiet=False)
    assert bar.bar is not None
    bar(10, 6.5)
    bar.bar.refresh()
    bar.close()
    text = err.getvalue()
    assert "10/50" in text
    assert re.search(r"\d\d:\d\d<\d\d:\d\d", text)      # elapsed<remaining (the ETA)
    assert "best 6.5" in text


def test_bar_silent_when_quiet_or_not_a_terminal(monkeypatch):
    monkeypatch.setattr(sys, "stderr", _Tty())
    assert cli_mod._Progress(10, "x", quiet=True).bar is None
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert progress_bar(10, "x", "eval") is None


def test_total_counts_the_polish():
    sc = load_preset("paper-table3")
    large = replace(sc, model=replace(sc.model, kind="large"))
    mf = MultiFidelity()
    # screen + ridge and cover designs + starts x local evaluations + their re-rank
    # + the epigraph search on the screening model and its two designs' estimates
    # + the epigraph polish from up to two starts, each with two estimates
    full = (mf.ridge + mf.cover + mf.starts * mf.local_evals + mf.starts
            + mf.epigraph_evals + 2 + 2 * (mf.polish_evals + 2))
    assert planned_evaluations(large, "dlcc") == mf.screen_budget + full
    assert planned_evaluations(large, "dlcc", 100) == 100 + full    # the settings at most
    # a quick look (16 of 60): 1 start, local and polish scaled to round(40 * 16 / 60) = 11,
    # the cover to round(24 * 16 / 60) = 6, the epigraph search to round(120 * 16 / 60) = 32
    assert planned_evaluations(large, "dlcc", 16) == (16 + mf.ridge + 6 + 11 + 1 + 32 + 2
                                                      + 2 * (11 + 2))
    # the Nelder-Mead polish: its evaluations alone
    nm = MultiFidelity(polish_method="nelder-mead", epigraph_evals=0)
    assert nm.planned(60) == (60 + nm.ridge + nm.cover + nm.starts * nm.local_evals
                              + nm.starts + nm.polish_evals)
    assert planned_evaluations(large, "dlcc", 100, fidelity="full") == 100
    # the spline's DLCC adds its survey: the sample, the local searches and their estimates
    n, k, e = mf.scaled_survey(60, "dlcc", "spline")
    assert n and k and e
    # ... and its epigraph search runs from 3 local results (EPIGRAPH_SURVEY_STARTS)
    assert mf.epigraph_starts_for("spline") == 3 and mf.epigraph_starts_for("trapezoid") == 1
    assert planned_evaluations(large, "dlcc", profile="spline") == (
        mf.screen_budget + full + n + k * e + k + 2 * (mf.epigraph_evals + 2))
    assert planned_evaluations(large, "min-time", profile="spline") == (
        mf.screen_budget + full + 2 * (mf.epigraph_evals + 2))
    assert planned_evaluations(sc, "dlcc") == 4000               # rigid: the optimizer alone
