"""`flexarm view` in a real headless Chromium (the Debian package, driven by Playwright with executable_path):
the page loads offline with no console error and no request, draws the arm, plays, puts the drawn tip where
the data say when scrubbed, and its controls change what they say.  Screenshots go to test-artifacts/viewer/.

Outside CI (env CI unset) the tests skip, with the reason, when /usr/bin/chromium or Playwright is missing;
in CI they fail.  Local run: `apt-get install chromium` (root), `pip install -e '.[test]'`, then
`python3 -m pytest tests/test_viewer_browser.py`.
"""

import base64
import io
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.viz.geometry import ArmGeometry
from flexarm.viz.html_viewer import write_viewer

CHROMIUM = Path(os.environ.get("FLEXARM_CHROMIUM", "/usr/bin/chromium"))
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--no-first-run", "--disable-sync"]
ARTIFACTS = Path(__file__).resolve().parents[1] / "test-artifacts" / "viewer"
PAYLOAD = (0xD6, 0x27, 0x28)


def _unavailable(reason: str):
    if os.environ.get("CI"):
        pytest.fail(f"browser tests cannot run in CI: {reason} (.ci/run installs the Debian chromium package and "
                    "the test extra)", pytrace=False)
    pytest.skip(f"{reason}; install the Debian package `chromium` and `pip install -e '.[test]'` to run them")


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    if not CHROMIUM.exists():
        _unavailable(f"{CHROMIUM} not found")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("the Python package playwright is not installed")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as pw:
        profile = tempfile.mkdtemp(prefix="chromium-profile-", dir=tmp_path_factory.mktemp("browser"))
        context = pw.chromium.launch_persistent_context(profile, executable_path=str(CHROMIUM), headless=True,
                                                        args=FLAGS, viewport={"width": 1200, "height": 1000})
        yield context
        context.close()


@pytest.fixture(scope="module")
def pages(short_runs, viewer_runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("viewers")
    one = write_viewer([short_runs["base"]], out / "base.html")
    two = write_viewer([short_runs["base"], short_runs["fast"]], out / "base_fast.html")
    case1 = write_viewer([viewer_runs["case1"]], out / "case1.html")
    trapezoid = write_viewer([viewer_runs["trapezoid"]], out / "trapezoid.html")
    return {"one": one, "two": two, "case1": case1, "trapezoid": trapezoid}


class Page:
    """A loaded viewer with what it logged: console messages, page errors, requests."""

    def __init__(self, context, path):
        self.page = context.new_page()
        self.console, self.errors, self.requests = [], [], []
        self.page.on("console", lambda m: self.console.append((m.type, m.text)))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.url = path.resolve().as_uri()
        self.page.goto(self.url)
        self.wait_until("window.flexarm !== undefined && flexarm.frames() > 0")

    def js(self, code, arg=None):
        return self.page.evaluate(code, arg)

    def wait_until(self, condition, timeout=10.0):
        """Poll ``condition`` (a JS expression) until true (the page's CSP forbids Playwright's
        wait_for_function, which evaluates strings inside the page)."""
        end = time.monotonic() + timeout
        while not self.js(condition):
            if time.monotonic() > end:
                raise AssertionError(f"timed out waiting for {condition}")
            time.sleep(0.02)

    def canvas_pixels(self, canvas_id):
        """RGBA pixels of a canvas (device pixels) as an array (h, w, 4), through its PNG."""
        from PIL import Image

        url = self.js("id => document.getElementById(id).toDataURL('image/png')", canvas_id)
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGBA"))

    def shot(self, name):
        self.page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)

    def close(self):
        self.page.close()


@pytest.fixture
def one(browser, pages):
    page = Page(browser, pages["one"])
    yield page
    page.close()


@pytest.fixture
def two(browser, pages):
    page = Page(browser, pages["two"])
    yield page
    page.close()


@pytest.fixture
def opened(browser, pages):
    """Open the page of ``pages`` named ``name`` (closed after the test)."""
    loaded = []

    def _open(name):
        loaded.append(Page(browser, pages[name]))
        return loaded[-1]

    yield _open
    for page in loaded:
        page.close()


def _payload_near(pixels, x, y, dpr, radius=3):
    """Whether a payload-coloured pixel lies within ``radius`` CSS px of (x, y)."""
    cx, cy = int(round(x * dpr)), int(round(y * dpr))
    r = int(math.ceil(radius * dpr))
    patch = pixels[max(cy - r, 0): cy + r + 1, max(cx - r, 0): cx + r + 1, :3].astype(int)
    return bool((np.abs(patch - PAYLOAD).max(axis=-1) <= 30).any())


def test_page_loads_offline_with_no_console_errors_and_no_requests(one, pages):
    one.shot("loaded")
    assert one.errors == []
    assert [m for m in one.console if m[0] in ("error", "warning")] == []
    assert one.requests == [one.url]  # the file itself, nothing else: no script, font or image is fetched
    assert not one.page.is_visible("#show-reference")  # a step reference: only the goal is drawn
    text = pages["one"].read_text(encoding="utf-8")
    assert "default-src 'none'" in text and "<script src" not in text and "http://" not in text.split("<script")[0]
    size = pages["one"].stat().st_size
    assert size < 120_000, size  # page overhead (HTML, CSS, JS) ~25 kB + the short run's data


def test_canvas_draws_the_arm(one):
    pixels = one.canvas_pixels("scene-0")
    background = np.array([0xFB, 0xFB, 0xFB])
    drawn = (np.abs(pixels[..., :3].astype(int) - background).max(axis=-1) > 10).mean()
    assert drawn > 0.005, drawn  # grid, beams, payload, texts
    tip = one.js("flexarm.drawnTip(0)")
    assert _payload_near(pixels, tip["x"], tip["y"], one.js("window.devicePixelRatio"))


def test_play_changes_the_picture_and_the_time(one):
    before = one.js("document.getElementById('scene-0').toDataURL()")
    t_before = one.js("flexarm.time()")
    one.js("flexarm.setSpeed(0.25)")
    one.page.click("#play")
    assert one.page.inner_text("#play") == "Pause"
    one.wait_until(f"flexarm.time() > {t_before} + 0.05")
    one.page.click("#play")  # pause
    assert one.page.inner_text("#play") == "Play" and not one.js("flexarm.playing()")
    after = one.js("document.getElementById('scene-0').toDataURL()")
    assert after != before
    assert one.js("flexarm.time()") > t_before
    one.shot("after_play")


def _columns(result, names, k):
    return np.array([float(result.data[c][k]) for c in names])


@pytest.mark.parametrize("name, run, fraction", [("one", "base", 0.3), ("one", "base", 0.62), ("one", "base", 1.0),
                                                  ("case1", "case1", 0.5), ("case1", "case1", 1.0)])
def test_scrubbing_puts_the_drawn_tip_where_the_data_say(opened, short_runs, viewer_runs, name, run, fraction):
    """Move the time slider as a user does; the payload is drawn within a few pixels of the run's tip (its
    tip_x/y/z columns, the model's tip: case 2, and case 1 with both beams bending), at the page's deflection
    scale (rigid tip + scale × deflection), projected by the page's camera, and visibly away from the
    undeflected tip; at true scale it is the tip column itself."""
    page = opened(name)
    folder = (viewer_runs if run in viewer_runs else short_runs)[run]
    g = ArmGeometry.from_run(folder)
    k = int(round(fraction * (len(g.t) - 1)))
    t = float(g.t[k])
    page.page.eval_on_selector("#scrub", "(el, t) => { el.value = String(t); el.dispatchEvent(new Event('input')); }", t)
    assert page.js("flexarm.time()") == pytest.approx(t, abs=1e-9)
    assert page.page.inner_text("#time-label").startswith(f"t = {t:.3f} s")
    scale = page.js("flexarm.scale()")
    assert scale == g.auto_scale()
    tip = _columns(g.result, ("tip_x", "tip_y", "tip_z"), k)
    rigid_tip = _columns(g.result, ("tip_rigid_x", "tip_rigid_y", "tip_rigid_z"), k)
    data_tip = rigid_tip + scale * (tip - rigid_tip)
    projected = page.js("p => flexarm.project(0, p)", data_tip.tolist())
    undeflected = page.js("p => flexarm.project(0, p)", rigid_tip.tolist())
    drawn = page.js("flexarm.drawnTip(0)")
    assert drawn["canvas"] == projected["canvas"] == "scene-0"
    # float32 data in the page: the same point to well under a pixel
    assert math.hypot(drawn["x"] - projected["x"], drawn["y"] - projected["y"]) < 0.5
    pixels = page.canvas_pixels("scene-0")
    dpr = page.js("window.devicePixelRatio")
    assert _payload_near(pixels, projected["x"], projected["y"], dpr, radius=3)
    separation = math.hypot(projected["x"] - undeflected["x"], projected["y"] - undeflected["y"])
    if separation > 12:  # the deflection is visible at this time: nothing is drawn where the rigid tip is
        assert not _payload_near(pixels, undeflected["x"], undeflected["y"], dpr, radius=3)
    if fraction == 1.0:
        assert separation > 12  # at the end of the short run the scaled deflection is plainly visible
        page.shot(f"scrubbed_end_{run}")
        page.js("flexarm.setScale(1)")  # true size: the drawn tip is the tip column
        true_size = page.js("p => flexarm.project(0, p)", tip.tolist())
        drawn = page.js("flexarm.drawnTip(0)")
        assert math.hypot(drawn["x"] - true_size["x"], drawn["y"] - true_size["y"]) < 0.5
    assert page.errors == [] and [m for m in page.console if m[0] in ("error", "warning")] == []


def test_goal_and_moving_reference_tip(opened, viewer_runs):
    """A trapezoid reference: the star is at the rigid tip at the reference's final value (run.json's
    tip_goal), the circle at the rigid tip at the reference's value now; the toggle hides it."""
    page = opened("trapezoid")
    g = ArmGeometry.from_run(viewer_runs["trapezoid"])
    np.testing.assert_allclose(page.js("flexarm.goal(0)"), g.result.metadata["tip_goal"], atol=1e-12)
    assert page.js("flexarm.showReference()") and page.page.is_visible("#show-reference")
    for t in (0.1, 0.25):
        page.js(f"flexarm.seek({t})")
        expected = page.js("p => flexarm.project(0, p)", g.reference_tip_path([t])[0].tolist())
        drawn = page.js("flexarm.drawnReference(0)")
        assert math.hypot(drawn["x"] - expected["x"], drawn["y"] - expected["y"]) < 0.5, t
    page.shot("moving_reference")
    page.page.uncheck("#show-reference")
    assert page.js("flexarm.drawnReference(0)") is None and not page.js("flexarm.showReference()")
    assert page.errors == []


def test_controls_change_what_they_say(one):
    one.page.select_option("#speed", "2")
    assert one.page.inner_text("#speed-label") == "speed 2×" and one.js("flexarm.speed()") == 2
    auto = one.js("flexarm.autoScale")
    assert one.page.inner_text("#scale-label") == f"deflection × {auto:g} (auto)"
    before = one.js("document.getElementById('scene-0').toDataURL()")
    one.js("flexarm.seek(flexarm.tRange[1])")
    at_end = one.js("document.getElementById('scene-0').toDataURL()")
    one.page.select_option("#scale", "1")
    assert one.page.inner_text("#scale-label") == "deflection × 1" and one.js("flexarm.scaleMode()") == "fixed"
    assert one.js("document.getElementById('scene-0').toDataURL()") != at_end  # the beam is drawn straighter
    one.page.select_option("#scale", "auto")
    assert one.page.inner_text("#scale-label").endswith("(auto)")
    assert before != at_end
    # plots: a checkbox adds one, and the cursor follows the time
    plots = one.js("document.querySelectorAll('#plots canvas').length")
    one.page.check("#signal-F_c")
    assert one.js("document.querySelectorAll('#plots canvas').length") == plots + 1
    assert "F_c" in one.js("flexarm.selectedSignals()")
    for t in (0.1, 0.4):
        one.js(f"flexarm.seek({t})")
        where = one.js(f"flexarm.plotX('theta', {t})")
        pixels = one.canvas_pixels(where["canvas"])
        dpr = one.js("window.devicePixelRatio")
        row = pixels[int(60 * dpr)]
        red = np.flatnonzero((np.abs(row[:, :3].astype(int) - PAYLOAD).max(axis=-1) <= 30))
        assert red.size and abs(red.mean() / dpr - where["x"]) <= 1.5, (t, red, where)
    # clicking a plot jumps to that time
    box = one.page.locator("#plot-theta").bounding_box()
    target = one.js("flexarm.plotX('theta', 0.2)")["x"]
    one.page.mouse.click(box["x"] + target, box["y"] + box["height"] / 2)
    assert one.js("flexarm.time()") == pytest.approx(0.2, abs=0.01)
    one.shot("controls")


def test_two_runs_overlaid_and_side_by_side(two):
    assert two.js("flexarm.runs") == ["base", "fast"]
    assert two.js("document.querySelectorAll('#scenes canvas').length") == 1
    two.js("flexarm.seek(0.4)")
    tips = [two.js(f"flexarm.drawnTip({i})") for i in (0, 1)]
    assert tips[0]["canvas"] == tips[1]["canvas"] == "scene-0"
    assert math.hypot(tips[0]["x"] - tips[1]["x"], tips[0]["y"] - tips[1]["y"]) > 3  # the fast servo is ahead
    two.shot("two_runs_overlaid")
    two.page.select_option("#layout", "side")
    assert two.js("flexarm.layout()") == "side"
    assert two.js("document.querySelectorAll('#scenes canvas').length") == 2
    tips = [two.js(f"flexarm.drawnTip({i})") for i in (0, 1)]
    assert [t["canvas"] for t in tips] == ["scene-0", "scene-1"]
    dpr = two.js("window.devicePixelRatio")
    for i, tip in enumerate(tips):
        assert _payload_near(two.canvas_pixels(tip["canvas"]), tip["x"], tip["y"], dpr), i
    assert two.errors == [] and two.requests == [two.url]
    two.shot("two_runs_side_by_side")


def test_view_command_writes_one_file_and_refuses_what_is_not_an_arm_run(short_runs, tmp_path, capsys):
    out = tmp_path / "v.html"
    assert main(["view", str(short_runs["base"]), str(short_runs["fast"]), "--out", str(out),
                 "--signal", "q11_dot"]) == 0
    err = capsys.readouterr().err
    assert out.exists() and "kB, self-contained" in err
    assert '"q11_dot"' in out.read_text(encoding="utf-8")
    assert main(["view", str(short_runs["two-mass"])]) == 2
    assert "two-mass model has no arm to draw" in capsys.readouterr().err
    assert main(["view", str(short_runs["base"]), "--signal", "nope"]) == 2
    assert "--signal nope: no such column" in capsys.readouterr().err
