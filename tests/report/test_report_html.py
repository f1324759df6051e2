"""report.html of every command, ``flexarm report``, ``--no-report``, ``flexarm animate`` and
their bad inputs (no browser here: tests/report/test_report_browser.py opens the pages)."""

import json
import re

import numpy as np
import pytest

from flexarm import io
from flexarm.cli import main
from flexarm.report.html import MAX_FRAMES, REPORT_NAME, write_report

SIM = ["simulate", "--preset", "paper-table3", "--model", "rigid", "--params",
       "0.25,0.75,0.25,0.75", "--no-plots", "--quiet"]


def embedded(path):
    """The data the page hands to its JavaScript (window.FLEXARM)."""
    text = path.read_text("utf-8")
    m = re.search(r"<script>window\.FLEXARM = (.*?);</script>", text, re.S)
    assert m, "no embedded data"
    return json.loads(m.group(1))


def listing(d):
    return sorted(p.name for p in d.iterdir())


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "sim"
    assert main(SIM + ["--payload", "1.5", "--out", str(out)]) == 0
    return out


def test_simulate_writes_a_self_contained_report(sim):
    page = sim / REPORT_NAME
    text = page.read_text("utf-8")
    assert "plotly.js (basic - minified)" in text          # the vendored bundle, inlined
    # nothing is fetched: no external script, stylesheet, image or frame
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)=", text)
    assert "http://" not in text.split("<script")[0] and "https://" not in text.split("<script")[0]
    assert page.stat().st_size < 5e6
    data = embedded(page)
    ids = [f["id"] for f in data["figures"]]
    assert ids[:2] == ["fig-torques", "fig-q"] and "fig-tip-path" in ids
    assert all(f'id="{i}"' in text for i in ids)
    for name in ("torque", "velocity", "acceleration", "endpoint"):   # the margins table
        assert f"<td>{name}</td>" in text


def test_report_data_are_the_run_files(sim):
    cols, ts = io.read_timeseries(sim / "timeseries.csv")
    data = embedded(sim / REPORT_NAME)
    fig = next(f for f in data["figures"] if f["id"] == "fig-torques")
    tau1 = np.array(fig["data"][0]["y"], float)
    np.testing.assert_allclose(tau1, ts[:, cols.index("tau1")], rtol=1e-5, atol=1e-9)
    arm = data["arm"]
    assert len(arm["t"]) == min(len(ts), MAX_FRAMES)
    lim = json.loads((sim / "result.json").read_text())["scenario"]["limits"]["torque"]
    assert arm["tau_max"] == pytest.approx(np.broadcast_to(lim, (2,)).tolist())
    # the frame's tip error is |tip - goal| of the CSV at the frame's time
    goal = np.array(arm["goal"])
    i = len(arm["t"]) // 2
    k = int(np.argmin(np.abs(ts[:, 0] - arm["t"][i])))
    tip = ts[k, [cols.index("tip_x"), cols.index("tip_z")]]
    assert arm["tip_error"][i] == pytest.approx(np.hypot(*(tip - goal)), rel=1e-5)


def test_report_command_regenerates_the_same_page(sim, capsys):
    before = (sim / REPORT_NAME).read_bytes()
    (sim / REPORT_NAME).unlink()
    assert main(["report", str(sim)]) == 0
    assert "report.html" in capsys.readouterr().out
    assert (sim / REPORT_NAME).read_bytes() == before


def test_no_report_skips_it_and_keeps_the_shapes(tmp_path):
    out = tmp_path / "sim"
    assert main(SIM + ["--no-report", "--out", str(out)]) == 0
    assert REPORT_NAME not in listing(out) and "shapes.npz" in listing(out)


@pytest.mark.parametrize("what", ["not-a-dir", "empty", "no-timeseries", "bad-timeseries"])
def test_report_and_animate_refuse_what_is_not_a_run(what, sim, tmp_path, capsys):
    d = tmp_path / what
    if what != "not-a-dir":
        d.mkdir()
    if what in ("no-timeseries", "bad-timeseries"):
        for name in ("result.json", "config.toml", "shapes.npz"):
            (d / name).write_bytes((sim / name).read_bytes())
    if what == "bad-timeseries":
        (d / "timeseries.csv").write_text("a,b\n1,2\n")
    before = listing(d) if d.exists() else None
    for args in (["report", str(d)], ["animate", str(d), "--out", str(tmp_path / "m.gif")]):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("flexarm: error:"), err
        assert str(d) in err
        assert (listing(d) if d.exists() else None) == before
        assert not (tmp_path / "m.gif").exists()


@pytest.mark.parametrize("args, msg", [
    (["--out", "m.avi"], "--out = 'm.avi': must end in .mp4 or .gif"),
    (["--out", "m.gif", "--fps", "0"], "--fps = 0"),
    (["--out", "m.gif", "--magnify", "-1"], "--magnify = -1.0"),
    (["--out", "m.gif", "--magnify", "nan"], "--magnify = nan")])
def test_animate_bad_options(args, msg, sim, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["animate", str(sim)] + args) == 2
    assert msg in capsys.readouterr().err
    assert listing(tmp_path) == []


def test_animate_gif_runs_in_real_time(sim, tmp_path, capsys):
    from PIL import Image

    out = tmp_path / "motion.gif"
    assert main(["animate", str(sim), "--out", str(out), "--fps", "3", "--magnify", "50"]) == 0
    T = io.read_timeseries(sim / "timeseries.csv")[1][-1, 0]
    with Image.open(out) as im:
        assert im.n_frames == int(np.floor(T * 3)) + 1
        assert abs(im.info["duration"] - 1000 / 3) <= 10      # GIF counts centiseconds
    assert listing(tmp_path) == ["motion.gif"]            # no temp file left


def test_animate_mp4(sim, tmp_path):
    pytest.importorskip("imageio_ffmpeg", reason="MP4 needs the video extra (imageio-ffmpeg)")
    out = tmp_path / "motion.mp4"
    assert main(["animate", str(sim), "--out", str(out), "--fps", "4", "--quiet"]) == 0
    assert out.read_bytes()[4:8] == b"ftyp"               # an MP4 container


def test_sweep_report_links_every_point_to_its_report(tmp_path):
    out = tmp_path / "sw"
    assert main(["sweep", "--preset", "paper-table3", "--vary", "payload=0.5,1.5",
                 "--simulate", "--model", "rigid", "--params", "0.25,0.75,0.25,0.75",
                 "--out", str(out), "--quiet"]) == 0
    data = embedded(out / REPORT_NAME)
    links = [c for tr in data["figures"][0]["data"] for c in tr["customdata"]]
    assert len(links) == 2
    for link in links:
        assert (out / link).is_file()
        assert "fig-torques" in (out / link).read_text("utf-8")


def test_compare_and_pareto_reports(tmp_path):
    cmp_ = tmp_path / "cmp"
    assert main(["compare", "--preset", "paper-table3", "--objective", "min-time", "--model",
                 "rigid", "--payload", "1", "--optimizers", "random,de", "--seeds", "2",
                 "--budget", "12", "--out", str(cmp_), "--quiet"]) == 0
    fig = embedded(cmp_ / REPORT_NAME)["figures"][0]
    values = json.loads((cmp_ / "compare.json").read_text())["runs"]
    assert [tr["name"] for tr in fig["data"]] == ["random", "de"]
    assert sum(len(tr["y"]) for tr in fig["data"]) == len(values) == 4
    par = tmp_path / "par"
    assert main(["pareto", "--preset", "paper-table3", "--model", "rigid", "--profile",
                 "trapezoid", "--payloads", "0:2:2", "--budget", "12", "--out", str(par),
                 "--quiet"]) == 0
    rows = json.loads((par / "pareto.json").read_text())["rows"]
    fig = embedded(par / REPORT_NAME)["figures"][0]
    points = [tr for tr in fig["data"] if "all points" in tr["name"]]
    assert sum(len(tr["x"]) for tr in points) == len(rows)
    for tr in points:                    # each point opens its plan's report
        for link, t in zip(tr["customdata"], tr["x"], strict=True):
            if t is None:                # an infeasible point has no time
                continue
            res = json.loads((par / link).parent.joinpath("result.json").read_text())
            assert res["objective"] == "min-time" and res["value"] == pytest.approx(t, 1e-5)


def test_bound_writes_shapes_and_report(tmp_path):
    out = tmp_path / "bd"
    assert main(["bound", "--preset", "paper-table3", "--objective", "min-time", "--payload",
                 "1", "--intervals", "20", "--no-plots", "--quiet", "--out", str(out)]) == 0
    assert {"shapes.npz", REPORT_NAME} <= set(listing(out))
    assert embedded(out / REPORT_NAME)["arm"]["elements"] == [0, 0]


def test_a_report_bug_keeps_the_run(tmp_path, monkeypatch, capsys):
    from flexarm.report import html_pages

    def broken(d):
        raise RuntimeError("boom")

    monkeypatch.setitem(html_pages.BUILDERS, "motion", broken)
    out = tmp_path / "sim"
    assert main(SIM + ["--out", str(out)]) == 0
    assert "report.html not written: RuntimeError: boom" in capsys.readouterr().err
    assert "timeseries.csv" in listing(out) and REPORT_NAME not in listing(out)
    with pytest.raises(RuntimeError):
        write_report(out)
