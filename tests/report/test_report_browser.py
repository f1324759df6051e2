"""report.html in a real headless browser: Debian's chromium driven by Playwright.

One flexible run (large model, 2 elements per link) is shared by the module. Without
Playwright or /usr/bin/chromium the tests are skipped with the reason (and fail under CI,
which installs chromium: .ci/run). ``FLEXARM_UPDATE_SCREENSHOT=1`` writes the README's
screenshot docs/figures/report.png from this run.
"""

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from flexarm import io
from flexarm.cli import main
from flexarm.report.html import REPORT_NAME
from flexarm.report.shapes import Shapes, node_positions

CHROMIUM = os.environ.get("FLEXARM_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SCREENSHOT = Path(__file__).resolve().parents[2] / "docs" / "figures" / "report.png"


def _unavailable() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright is not installed (pip install -e '.[test]')"
    if shutil.which(CHROMIUM) is None:
        return f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium)"
    return None


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    reason = _unavailable()
    if reason is not None:
        if os.environ.get("CI"):
            pytest.fail(f"CI must run the browser tests: {reason}")
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")), executable_path=CHROMIUM,
            headless=True, args=ARGS, viewport={"width": 1280, "height": 900})
        yield ctx
        ctx.close()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser") / "large"
    assert main(["simulate", "--preset", "paper-table3", "--model", "large", "--elements", "2",
                 "--set", "model.time_step=0.004", "--payload", "2", "--params",
                 "0.2,0.6,0.3,0.7", "--samples", "201", "--no-plots", "--quiet",
                 "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def loaded(browser, run_dir):
    """The report, loaded once for the module (loading draws seven plots)."""
    pg = browser.new_page()
    errors = []
    pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto((run_dir / REPORT_NAME).as_uri())
    pg.wait_for_function("document.body.getAttribute('data-plots') === 'ready'",
                         timeout=90_000)
    yield pg, errors
    pg.close()


@pytest.fixture
def page(loaded):
    """The loaded report at frame 0, magnification 1, paused."""
    pg, errors = loaded
    pg.evaluate("window.flexarmReport.playing && document.getElementById('arm-play').click();"
                "window.flexarmReport.setFrame(0); window.flexarmReport.setMagnify(0);"
                "document.getElementById('arm-speed').value = '1'")
    return pg, errors


def _canvas(pg) -> str:
    return pg.evaluate("document.getElementById('arm-canvas').toDataURL()")


def test_no_console_errors_and_every_plot_rendered(page):
    pg, errors = page
    figs = pg.evaluate("window.FLEXARM.figures.map(f => [f.id, f.data.length])")
    assert len(figs) == 7
    for fid, n in figs:
        assert pg.locator(f"#{fid} .main-svg").count() >= 1, fid
        # every trace drawn, each with a path of points
        assert pg.locator(f"#{fid} .scatterlayer g.trace").count() == n, fid
        assert pg.locator(f"#{fid} .scatterlayer g.trace path").count() >= 1, fid
    assert errors == []


def test_pressing_play_changes_the_frame(page):
    pg, errors = page
    assert pg.evaluate("window.flexarmReport.frame") == 0
    before, label = _canvas(pg), pg.inner_text("#arm-time-label")
    pg.select_option("#arm-speed", "0.25")                 # 4x slow motion
    pg.click("#arm-play")
    pg.wait_for_function("window.flexarmReport.frame > 5", timeout=30_000)
    # pause (unless a loaded machine let the motion reach its end, which pauses it)
    pg.evaluate("window.flexarmReport.playing && document.getElementById('arm-play').click()")
    assert not pg.evaluate("window.flexarmReport.playing")
    assert pg.inner_text("#arm-play") == "▶ play"
    assert _canvas(pg) != before
    assert pg.inner_text("#arm-time-label") != label
    assert int(pg.input_value("#arm-time")) == pg.evaluate("window.flexarmReport.frame")
    assert errors == []


def _shapes_at(pg, frame) -> Shapes:
    a = pg.evaluate("(f) => { const A = window.FLEXARM.arm; return {t: A.t[f], q: A.q[f], "
                    "qf: A.qf[f], lengths: A.lengths, elements: A.elements, "
                    "complete: A.complete}; }", frame)
    return Shapes(t=np.array([a["t"]]), q=np.array([a["q"]]), qf=np.array([a["qf"]]),
                  lengths=np.array(a["lengths"]), elements=np.array(a["elements"]),
                  complete=a["complete"])


def test_magnification_slider_changes_the_drawn_shape(page, run_dir):
    pg, errors = page
    slider = pg.locator("#arm-time")                       # the time slider, moved
    slider.evaluate("el => { el.value = '60'; el.dispatchEvent(new Event('input')); }")
    frame = pg.evaluate("window.flexarmReport.frame")
    assert frame == 60
    drawn1 = np.array(pg.evaluate("window.flexarmReport.drawn"))
    # K = 1: the drawn tip is the model's deformed tip of timeseries.csv at that time
    cols, ts = io.read_timeseries(run_dir / "timeseries.csv")
    t = pg.evaluate(f"window.FLEXARM.arm.t[{frame}]")
    k = int(np.argmin(np.abs(ts[:, 0] - t)))
    np.testing.assert_allclose(drawn1[-1], ts[k, [cols.index("tip_x"), cols.index("tip_z")]],
                               atol=1e-5)
    before = _canvas(pg)
    mag = pg.locator("#arm-magnify")
    mag.focus()
    mag.press("End")
    K = pg.evaluate("window.flexarmReport.magnify")
    assert K == 1000 and pg.inner_text("#arm-magnify-label") == "1000"
    drawnK = np.array(pg.evaluate("window.flexarmReport.drawn"))
    assert _canvas(pg) != before
    assert np.max(np.hypot(*(drawnK - drawn1).T)) > 0.05     # visibly another shape
    # the JavaScript centre line is flexarm.report.shapes.node_positions
    s = _shapes_at(pg, frame)
    np.testing.assert_allclose(drawnK, node_positions(s, K)[0], atol=1e-9)
    np.testing.assert_allclose(drawn1, node_positions(s, 1.0)[0], atol=1e-9)
    assert errors == []


def test_clicking_a_time_series_moves_the_arm(page):
    pg, errors = page
    box = pg.locator("#fig-torques .nsewdrag").first.bounding_box()
    x, y = box["x"] + 0.75 * box["width"], box["y"] + 0.5 * box["height"]
    pg.mouse.move(x - 5, y)
    pg.mouse.move(x, y)
    pg.locator("#fig-torques .hoverlayer .legend, #fig-torques .hoverlayer .hovertext"
               ).first.wait_for(timeout=10_000)
    pg.mouse.click(x, y)
    pg.wait_for_function("window.flexarmReport.frame > 0", timeout=10_000)
    t = pg.evaluate("window.FLEXARM.arm.t[window.flexarmReport.frame]")
    T = pg.evaluate("window.FLEXARM.arm.t[window.FLEXARM.arm.t.length - 1]")
    assert 0.6 * T < t < 0.9 * T
    assert errors == []


def test_screenshot(page, tmp_path):
    pg, errors = page
    pg.evaluate("window.flexarmReport.setFrame(Math.round(0.55 * "
                "(window.FLEXARM.arm.t.length - 1)))")
    pg.evaluate("window.flexarmReport.setMagnify(5)")      # x 50
    pg.set_viewport_size({"width": 1280, "height": 1000})
    pg.mouse.move(1, 1)                                    # no hover label, no focus ring
    pg.evaluate("document.activeElement && document.activeElement.blur()")
    pg.wait_for_timeout(300)
    target = SCREENSHOT if os.environ.get("FLEXARM_UPDATE_SCREENSHOT") == "1" else \
        tmp_path / "report.png"
    target.parent.mkdir(parents=True, exist_ok=True)
    pg.screenshot(path=str(target), clip={"x": 0, "y": 0, "width": 1280, "height": 1000})
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert errors == []
