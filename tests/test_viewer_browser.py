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
    assert size < 120_000, size  # page overhead (HTML, CSS, JS) ~40 kB + the short run's data (~80 bytes a sample)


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


def _selected_text(page, select):
    return page.js(f"(() => {{ var s = document.getElementById('{select}'); return s.options[s.selectedIndex].text; }})()")


def test_controls_change_what_they_say(one):
    # each control says its state once: in its own box (the picture states the deflection scale too)
    controls = one.page.inner_text("#controls")
    assert controls.count("speed") == 1 and controls.count("deflection") == 1, controls
    one.page.select_option("#speed", "2")
    assert _selected_text(one, "speed") == "2×" and one.js("flexarm.speed()") == 2
    auto = one.js("flexarm.autoScale")
    assert _selected_text(one, "scale") == f"auto (×{auto:g})"
    assert one.js("flexarm.scaleText()") == f"deflection × {auto:g} (auto)"
    before = one.js("document.getElementById('scene-0').toDataURL()")
    one.js("flexarm.seek(flexarm.tRange[1])")
    at_end = one.js("document.getElementById('scene-0').toDataURL()")
    one.page.select_option("#scale", "1")
    assert _selected_text(one, "scale") == "×1 (true size)" and one.js("flexarm.scaleMode()") == "fixed"
    assert one.js("flexarm.scaleText()") == "deflection × 1"
    assert one.js("document.getElementById('scene-0').toDataURL()") != at_end  # the beam is drawn straighter
    one.page.select_option("#scale", "auto")
    assert one.js("flexarm.scaleText()").endswith("(auto)")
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
    # a misspelt column gets the closest one; an empty one is shown quoted (was "--signal : no such column")
    assert main(["view", str(short_runs["base"]), "--signal", "q11dot"]) == 2
    assert "--signal q11dot: no such column (did you mean 'q11_dot'?); the runs have: " in capsys.readouterr().err
    assert main(["view", str(short_runs["base"]), "--signal", ""]) == 2
    assert "--signal '': no such column; the runs have: " in capsys.readouterr().err


def test_write_viewer_from_python_names_its_keywords_not_the_commands_options(short_runs, tmp_path):
    """write_viewer called from Python names ``signals`` and ``out`` as keywords (the page is not written); flexarm
    view passes its options (--signal, --out: the test above)."""
    from flexarm.errors import ParameterError
    from flexarm.viz.html_viewer import write_viewer

    with pytest.raises(ParameterError, match=r"^signals 'q11dot': no such column \(did you mean 'q11_dot'\?\); "):
        write_viewer([short_runs["base"]], tmp_path / "v.html", signals=["q11dot"])
    (tmp_path / "mine.html").write_text("my notes", encoding="utf-8")
    (tmp_path / "link.html").symlink_to(tmp_path / "mine.html")
    with pytest.raises(ParameterError, match=r"^out '.*link\.html' is a symbolic link"):
        write_viewer([short_runs["base"]], tmp_path / "link.html")
    assert not (tmp_path / "v.html").exists() and (tmp_path / "mine.html").read_text(encoding="utf-8") == "my notes"


def _rgb(hex_colour):
    return tuple(int(hex_colour[k:k + 2], 16) for k in (1, 3, 5))


def _colour_near(pixels, x, y, dpr, colour, radius=2, tolerance=40):
    """Whether a pixel within ``radius`` CSS px of (x, y) has ``colour`` (RGB) to within ``tolerance``."""
    cx, cy = int(round(x * dpr)), int(round(y * dpr))
    r = int(math.ceil(radius * dpr))
    patch = pixels[max(cy - r, 0): cy + r + 1, max(cx - r, 0): cx + r + 1, :3].astype(int)
    return bool((np.abs(patch - colour).max(axis=-1) <= tolerance).any())


def test_overlaid_runs_draw_their_tip_paths_in_their_own_colours(two, short_runs):
    """Each run's tip path is drawn in its run's colour (it was one orange for every run): at points of the
    path, away from the arm drawn now, the run's own colour is there and no other run's."""
    two.js("flexarm.seek(flexarm.tRange[1])")
    colours = [_rgb(two.js(f"flexarm.tipPathColor({i})")) for i in (0, 1)]
    assert colours[0] != colours[1]
    scale = two.js("flexarm.scale()")
    pixels = two.canvas_pixels("scene-0")
    dpr = two.js("window.devicePixelRatio")
    for i, name in enumerate(("base", "fast")):
        g = ArmGeometry.from_run(short_runs[name])
        tip = two.js(f"flexarm.drawnTip({i})")
        own = other = checked = 0
        for fraction in (0.2, 0.35, 0.5, 0.65, 0.8):
            k = int(round(fraction * (len(g.t) - 1)))
            rigid = _columns(g.result, ("tip_rigid_x", "tip_rigid_y", "tip_rigid_z"), k)
            point = rigid + scale * (_columns(g.result, ("tip_x", "tip_y", "tip_z"), k) - rigid)
            at = two.js("p => flexarm.project(%d, p)" % i, point.tolist())
            if math.hypot(at["x"] - tip["x"], at["y"] - tip["y"]) < 15:
                continue  # where the payload is drawn now
            checked += 1
            own += _colour_near(pixels, at["x"], at["y"], dpr, colours[i])
            other += _colour_near(pixels, at["x"], at["y"], dpr, colours[1 - i], tolerance=20)
            assert not _colour_near(pixels, at["x"], at["y"], dpr, (0xFF, 0x7F, 0x0E), tolerance=30), (name, fraction)
        assert checked >= 3 and own >= checked - 1 and other <= 1, (name, checked, own, other)
    two.shot("tip_paths_in_run_colours")


def test_the_base_is_a_column_and_the_phi_drive_housing_turning_with_phi(browser, pages):
    """Under the pivot a column stands on a foot plate, and on it the φ drive's housing, a box that turns with
    φ: drawn where the page says, in their colours (the base was a dot)."""
    page = Page(browser, pages["two"])
    try:
        page.page.select_option("#layout", "side")  # scene-1: the fast run alone, φ 0 -> 0.5 rad
        colours = page.js("flexarm.baseColors")
        dpr = page.js("window.devicePixelRatio")
        corners = []
        for t in (0.0, 0.5):
            page.js(f"flexarm.seek({t})")
            base = page.js("flexarm.drawnBase(1)")
            pixels = page.canvas_pixels("scene-1")
            (x0, y0), (x1, y1) = base["column"]
            assert y0 - y1 > 40  # the foot is well below the housing on the screen
            for w in (0.3, 0.5, 0.7):
                assert _colour_near(pixels, x0 + w * (x1 - x0), y0 + w * (y1 - y0), dpr, _rgb(colours["column"]),
                                    tolerance=12), w
            faces = base["faces"]
            assert len(faces) == 3  # a box seen from outside: three faces turned to the eye
            shown = sum(_colour_near(pixels, *np.mean(f["corners"], axis=0), dpr, _rgb(f["color"]), radius=1,
                                     tolerance=12) for f in faces)
            assert shown >= 2  # the arm's beams may cross one face's centre
            corners.append(np.array([c for f in faces for c in f["corners"]]))
        assert np.abs(corners[1] - corners[0]).max() > 3  # it turned with φ
        page.shot("base_column_and_housing")
        assert page.errors == []
    finally:
        page.close()


def test_plots_have_round_ticks_on_both_axes(one):
    """Every plot has 3 to 5 value ticks and a time tick every 1-2-5 step (were three odd values and the two
    ends), each a whole multiple of its step, inside the plot."""
    t0, t1 = one.js("flexarm.tRange")
    for name in one.js("flexarm.selectedSignals()"):
        ticks = one.js(f"flexarm.plotTicks('{name}')")
        for axis, least in (("y", 3), ("t", 5)):
            step, values = ticks[axis]["step"], ticks[axis]["values"]
            mantissa = step / 10 ** math.floor(math.log10(step))
            assert min(abs(mantissa - m) for m in (1, 2, 5)) < 1e-9, (name, axis, step)
            assert least <= len(values) <= (5 if axis == "y" else 20), (name, axis, values)
            assert all(abs(v / step - round(v / step)) < 1e-6 for v in values)
            assert np.all(np.diff(values) > 0)
        assert t0 - 1e-12 <= ticks["t"]["values"][0] and ticks["t"]["values"][-1] <= t1 + 1e-12
        assert ticks["t"]["values"][0] == 0.0  # a run from t = 0 shows 0 on its time axis


def test_case1_beam1_coordinates_have_subscripts(opened):
    page = opened("case1")
    labels = page.page.inner_text("#signals")
    assert all(f"{s} [m]" in labels for s in ("v₁₁", "v₁₂", "w₁₁", "w₁₂", "q₁₁")), labels
    assert "v11" not in labels and "w12" not in labels


# --------------------------------------------------------------------------- hostile text

#: Text that can end a script element or reopen one (<!--<script> made the HTML parser swallow the viewer's
#: code into its data block), in several letter cases, a template placeholder and a line separator.
HOSTILE = ("<!--<script> </ScRiPt > <!-- </script><script>window.__pwned = 1</script> <SCRIPT>window.__pwned = 2"
           " --> {{SCRIPT}} {{DATA}} \u2028 & é")


def _hostile_run(source, folder):
    """A copy of run folder ``source`` with :data:`HOSTILE` in every field a user controls: name, description,
    the message, every unit, and a signal column named with it."""
    import json
    import shutil

    shutil.copytree(source, folder)
    record_path = folder / "run.json"
    record = json.loads(record_path.read_text(encoding="utf-8"))
    record.update(name="mine " + HOSTILE, description=HOSTILE, status="failed", message="stopped: " + HOSTILE)
    record["config"]["name"], record["config"]["description"] = record["name"], HOSTILE
    column = "x" + HOSTILE.replace(",", ";").replace("\u2028", "")
    units = record["columns"]
    if isinstance(units, dict):
        units = {c: (u or "") + " " + HOSTILE for c, u in units.items()}
        units[column] = HOSTILE
    record["columns"] = units
    record_path.write_text(json.dumps(record), encoding="utf-8")
    csv = folder / "timeseries.csv"
    lines = csv.read_text(encoding="utf-8").splitlines()
    csv.write_text("\n".join([lines[0] + "," + column] + [line + ",0.5" for line in lines[1:]]) + "\n",
                   encoding="utf-8")
    return folder, column


def _check_viewer_frame(frame):
    assert frame.evaluate("window.flexarm !== undefined && flexarm.frames() > 0")
    assert frame.evaluate("window.__pwned === undefined")
    assert frame.evaluate("document.getElementById('runs-info').textContent").count(HOSTILE) >= 2
    assert HOSTILE in frame.evaluate("document.getElementById('signals').textContent")
    assert frame.evaluate("document.querySelectorAll('script').length") == 2  # the data block and the code


def test_hostile_text_in_every_user_field_leaves_the_viewer_working(browser, short_runs, tmp_path, capsys):
    """A description, name, message, unit or column name holding <!--<script>, </script> or a placeholder
    is shown as text; the page's own code runs (<!--<script> blanked it)."""
    folder, column = _hostile_run(short_runs["base"], tmp_path / "hostile")
    out = tmp_path / "hostile.html"
    write_viewer([folder, short_runs["fast"]], out, signals=[column])
    text = out.read_text(encoding="utf-8")
    for needle in ("<!--", "<script>window", "</script><script>", "<SCRIPT>", "</ScRiPt"):
        assert needle not in text.split('<script type="application/json"')[1].split("</script>")[0]
    page = Page(browser, out)
    try:
        _check_viewer_frame(page.page.main_frame)
        assert HOSTILE in page.js("document.title")
        assert HOSTILE in page.js("document.getElementById('footer').textContent")
        assert column in page.js("flexarm.selectedSignals()")  # --signal: plotted from the start
        assert page.js("name => flexarm.plotTicks(name)", column)["y"]["values"]
        page.js("flexarm.seek(0.3)")
        assert page.errors == [] and page.requests == [page.url]
        page.shot("hostile_text")
    finally:
        page.close()
    # and through the command line: `flexarm run --set description=...` then --view
    run_out = tmp_path / "cli"
    assert main(["run", "base", "--set", "solver.t_end=0.1", "--set", f"description={HOSTILE}", "--view",
                 "--no-figures", "--out", str(run_out)]) == 0
    page = Page(browser, run_out / "viewer.html")
    try:
        assert page.js("window.__pwned === undefined")
        assert HOSTILE in page.js("document.getElementById('runs-info').textContent")
        assert page.errors == []
    finally:
        page.close()


def test_hostile_text_in_the_html_report_is_text_and_its_viewer_works(browser, short_runs, tmp_path):
    """The reproduce and compare reports (flexarm.presentation.html) escape every text they show, and a viewer
    embedded in one (sandboxed srcdoc) still runs with hostile text in its run."""
    from flexarm.presentation.html import write_html
    from flexarm.presentation.section import Figure, Page as EmbeddedPage, Section, Table

    folder, _ = _hostile_run(short_runs["base"], tmp_path / "hostile")
    viewer = write_viewer([folder], tmp_path / "viewer.html")
    png = tmp_path / "x.png"
    from PIL import Image

    Image.new("RGB", (4, 4), "white").save(png)
    sections = [Section(HOSTILE, paragraphs=[HOSTILE, f"`{HOSTILE}`"],
                        tables=[Table(HOSTILE, [HOSTILE, "b"], [[HOSTILE, "1"]])],
                        figures=[Figure(png, "", HOSTILE)],
                        pages=[EmbeddedPage(viewer, "viewer.html", HOSTILE, True)])]
    report = write_html(tmp_path / "report.html", sections, HOSTILE, [HOSTILE])
    page = Page.__new__(Page)
    page.page = browser.new_page()
    page.errors = []
    page.page.on("pageerror", lambda e: page.errors.append(str(e)))
    try:
        page.page.goto(report.resolve().as_uri())
        assert page.js("window.__pwned === undefined")
        assert page.js("document.querySelectorAll('script').length") == 0  # the report runs no code of its own
        body = page.js("document.body.textContent")
        assert body.count(HOSTILE) >= 6, body.count(HOSTILE)  # heading, paragraphs, caption, cells, figure
        assert HOSTILE in page.js("document.title")
        frame = next(f for f in page.page.frames if f != page.page.main_frame)
        end = time.monotonic() + 10
        while not frame.evaluate("window.flexarm !== undefined && flexarm.frames() > 0"):
            assert time.monotonic() < end, "the embedded viewer did not start"
            time.sleep(0.05)
        _check_viewer_frame(frame)
        assert page.errors == []
    finally:
        page.page.close()
