"""End-to-end: the served app in real headless Chromium.

Every page is opened, driven like a student would (slider, grid edit, uploads,
a short evolution, a comparison), checked for real rendering -- plotly traces in
the DOM, and the meshcat WebGL canvas's pixels (magenta support feet, many
colours) -- and screenshotted into tests/artifacts/ (docs/images/make.py makes the README's). Every request
the page makes must go to the app's own server.
"""

from __future__ import annotations

import io
import statistics
import time
from urllib.parse import urlparse

import numpy as np
import pytest
from PIL import Image

import hexlab
from hexlab.gait import gait_to_csv

pytestmark = pytest.mark.browser

IDLE = '[data-testid="stApp"][data-test-script-state="notRunning"]'
VIEWER = '[data-testid="stCustomComponentV1"]'  # the pages' persistent 3-D viewers (apps/viewer_component.py)
VIEWER_FRAMES = (VIEWER, "iframe#viewer")  # its meshcat canvas is in a nested iframe (viewer.html)
SCREENSHOT_LIMIT_BYTES = 300_000


# ------------------------------------------------------------------ helpers


def wait_idle(page, timeout_ms=60_000):
    """Wait until the script run that the last action started has finished."""
    page.wait_for_timeout(150)  # let the rerun request reach the server
    page.wait_for_selector(IDLE, timeout=timeout_ms)
    page.wait_for_selector('[data-testid="stStatusWidget"] >> text=Running', state="detached", timeout=timeout_ms)


def open_page(page, path=""):
    """Open a page and wait for its first run (on a fresh server that includes warming the model)."""
    page.goto(f"{page.app_url}/{path}")
    page.wait_for_selector("h1", timeout=120_000)
    wait_idle(page, timeout_ms=120_000)


def assert_offline(page):
    host = urlparse(page.app_url).netloc
    external = [u for u in page.requests_seen
                if not (u.startswith(("data:", "blob:", "about:")) or urlparse(u).netloc == host)]
    assert not external, f"the page reached outside the app's server: {external[:5]}"


def canvas_stats(page, index=0, frames=VIEWER_FRAMES):
    """Pixel statistics of the WebGL canvas inside the ``index``-th 3-D viewer (``frames``: nested iframes)."""
    frame = page.locator(frames[0]).nth(index).content_frame
    for inner in frames[1:]:
        frame = frame.locator(inner).first.content_frame
    canvas = frame.locator("canvas").first
    canvas.wait_for(state="visible", timeout=20_000)
    page.wait_for_timeout(500)  # a few animation frames
    img = np.asarray(Image.open(io.BytesIO(canvas.screenshot())).convert("RGB")).astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    magenta = int(((r > 110) & (b > 110) & (r - g > 70) & (b - g > 70)).sum())  # lit magenta spheres
    colours = len(np.unique(img.reshape(-1, 3) // 8, axis=0))
    return {"shape": img.shape, "magenta_px": magenta, "colours": colours, "std": float(img.std())}


def assert_canvas_rendered(page, index=0, feet=True, frames=VIEWER_FRAMES):
    stats = canvas_stats(page, index, frames)
    assert stats["shape"][0] > 200 and stats["shape"][1] > 200, stats
    assert stats["std"] > 10 and stats["colours"] > 30, f"meshcat canvas looks blank: {stats}"
    if feet:
        assert stats["magenta_px"] > 20, f"no magenta support feet drawn: {stats}"
    return stats


def plotly_traces(page):
    """Number of drawn traces in each plotly chart on the page (0 means the chart did not render)."""
    return page.evaluate("""() => Array.from(document.querySelectorAll('.js-plotly-plot')).map(
        el => el.querySelectorAll('.scatterlayer .trace path.js-line, .scatterlayer .trace .point, .heatmaplayer image').length)""")


def metric(page, label):
    box = page.locator('[data-testid="stMetric"]', has_text=label).first
    return box.locator('[data-testid="stMetricValue"]').inner_text().strip()


def screenshot(page, path, height=1500):
    """A tall viewport screenshot, palette-compressed to stay under ~300 KB."""
    page.set_viewport_size({"width": 1400, "height": height})
    page.wait_for_timeout(1200)  # layout, plotly resize, WebGL redraw
    img = Image.open(io.BytesIO(page.screenshot())).convert("RGB")
    for colours in (256, 128, 64):
        buf = io.BytesIO()
        img.quantize(colours, method=Image.Quantize.MEDIANCUT).save(buf, "PNG", optimize=True)
        if buf.tell() <= SCREENSHOT_LIMIT_BYTES:
            break
    path.write_bytes(buf.getvalue())
    page.set_viewport_size({"width": 1400, "height": 900})
    return buf.tell()


def set_number(page, label, value):
    box = page.locator('[data-testid="stNumberInput"]', has_text=label).first.locator("input")
    box.fill(str(value))
    box.press("Enter")
    wait_idle(page)


def run_comparison(page, population, generations, timeout_ms=300_000):
    """On the Compare page: set the population and generations, run every strategy, wait for the table."""
    set_number(page, "Population", population)
    set_number(page, "Generations", generations)
    page.get_by_role("button", name="Run comparison").click()
    page.locator('[data-testid="stDataFrame"]').first.wait_for(timeout=timeout_ms)
    wait_idle(page, timeout_ms=timeout_ms)


def run_illumination(page, evaluations, timeout_ms=300_000):
    """On the Illuminate page: fill a map with ``evaluations`` evaluations and wait for its metrics."""
    set_number(page, "Evaluations", evaluations)
    page.get_by_role("button", name="Illuminate").click()
    page.locator('[data-testid="stMetric"]', has_text="Cells filled").wait_for(timeout=timeout_ms)
    wait_idle(page, timeout_ms=timeout_ms)


def download_gait(page) -> np.ndarray:
    """The Gait page's current gait, through its Download CSV button: ``(18, 9)`` states."""
    with page.expect_download() as info:
        page.get_by_role("button", name="Download CSV").click()
    states = hexlab.parse_gait(open(info.value.path(), encoding="utf-8").read(), fmt="csv").states
    return states


def wait_for_gait(page, expected, timeout_s=90):
    """Download the Gait page's gait until it is ``expected`` (the rerun an edit starts may not have begun
    or ended yet when the page looks idle); fail with the last download after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while True:
        wait_idle(page, timeout_ms=120_000)
        got = download_gait(page)
        if np.array_equal(got, expected) or time.monotonic() > deadline:
            np.testing.assert_array_equal(got, expected)
            return
        page.wait_for_timeout(500)  # poll interval


GRID = '[data-testid="stDataFrame"]'  # the LUT editor is the page's first data frame
ROW_PX, COL_PX = 35, 44  # Streamlit's row (and header) height; the LUT columns' width (apps/views/gait.py)


def wait_grid(page, timeout_ms=120_000):
    """Wait until the LUT editor is drawn with its cells (its accessible cell FR_pelvis p1 exists)."""
    page.locator(f'{GRID} [data-testid="glide-cell-1-0"]').first.wait_for(state="attached", timeout=timeout_ms)


def type_into_grid(page, servo: int, position: int, text: str) -> None:
    """Double-click the grid cell (servo row, position column; 0-based), type ``text`` and press Enter."""
    editor = page.locator("textarea.gdg-input").first  # glide-data-grid's overlay editor
    for attempt in range(6):  # a rerun re-drawing the grid, or a download just before, can swallow the double-click
        wait_grid(page)
        grid = page.locator(GRID).first
        grid.scroll_into_view_if_needed()
        box = grid.bounding_box()
        index_px = box["width"] - 9 * COL_PX  # the row-label column takes the rest of the content-sized grid
        x = box["x"] + index_px + (position + 0.5) * COL_PX - 1
        y = box["y"] + ROW_PX * (servo + 1) + ROW_PX / 2
        page.mouse.dblclick(x, y)
        try:
            editor.wait_for(state="visible", timeout=5_000)
            break
        except Exception:
            if attempt == 5:
                raise
            wait_idle(page, timeout_ms=120_000)
    editor.press("Control+a")
    editor.type(text, delay=20)
    editor.press("Enter")
    editor.wait_for(state="hidden", timeout=30_000)


# ------------------------------------------------------------------ pages


def test_pose_page_slider_updates_view_and_readouts(page, images_dir, record_property):
    from hexlab.viz import pose_update, viewer_scene

    open_page(page)
    assert_canvas_rendered(page, frames=VIEWER_FRAMES)
    assert metric(page, "Height") == "110.4 mm"
    frame = page.locator(VIEWER).first.element_handle().content_frame()
    frame.wait_for_function("() => window.hexlabViewer && window.hexlabViewer.applied > 0", timeout=20_000)
    frame.evaluate("() => { window.hexlabLoadedOnce = window.hexlabViewer.marked = true; }")  # gone on a reload

    # The user orbits the camera (drag on the canvas); pose changes must leave it there.
    camera = "() => window.hexlabViewer.viewer.camera.position.toArray()"
    box = page.locator(VIEWER).first.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] / 2 + 120, box["y"] + box["height"] / 2 + 40, steps=8)
    page.mouse.up()
    orbited = frame.evaluate(camera)

    thumb = page.locator('[data-testid="stSlider"]', has_text="MR hip").locator('input[type="range"]')
    moves = ["ArrowLeft"] * 6 + ["ArrowRight"] * 4 + ["ArrowLeft"] * 2  # 4.5 deg each: ends at -18 deg
    latencies_readout, latencies_view = [], []
    for key in moves:
        before_height = metric(page, "Height")
        applied = frame.evaluate("() => window.hexlabViewer.applied")
        thumb.focus()
        start = time.perf_counter()
        thumb.press(key)
        page.wait_for_function(
            """(old) => Array.from(document.querySelectorAll('[data-testid="stMetric"]')).some(
                  m => m.innerText.includes('Height') && !m.innerText.includes(old))""",
            arg=before_height, timeout=10_000, polling=10)
        latencies_readout.append(time.perf_counter() - start)
        frame.wait_for_function("(n) => window.hexlabViewer.applied > n", arg=applied, timeout=10_000, polling=10)
        latencies_view.append(time.perf_counter() - start)  # transforms applied and the frame drawn
        wait_idle(page)
    assert float(thumb.get_attribute("value")) == -18.0
    assert metric(page, "Height") != "110.4 mm"
    state = frame.evaluate("() => ({builds: window.hexlabViewer.builds, error: window.hexlabViewer.error, "
                           "once: window.hexlabLoadedOnce === true && window.hexlabViewer.marked === true, "
                           "pose: window.hexlabViewer.pose})")
    assert state["error"] is None, state["error"]
    assert state["once"] and state["builds"] == 1, "the viewer must stay loaded and build its scene once"
    assert np.allclose(frame.evaluate(camera), orbited, atol=1e-9), "a pose change moved the user's camera"

    # The browser shows exactly the library's update for the final pose.
    robot = hexlab.default_robot()
    angles = np.zeros((6, 3))
    angles[1, 1] = -18.0  # MR hip
    final, neutral = hexlab.static_pose(robot, angles), hexlab.static_pose(robot, np.zeros((6, 3)))
    scene = viewer_scene(neutral.points, neutral.support)
    expected = pose_update(final.points, final.support, scene=scene, triangle=final.triangle)
    assert state["pose"]["scene"] == scene["id"]
    assert state["pose"]["support"] == expected["support"]
    np.testing.assert_allclose(state["pose"]["matrices"], expected["matrices"], atol=1e-6)
    np.testing.assert_allclose(state["pose"]["overlay"], expected["overlay"], atol=1e-6)  # triangle, centre of mass

    stats = assert_canvas_rendered(page, frames=VIEWER_FRAMES)  # WebGL pixels, magenta support feet
    readout, view = statistics.median(latencies_readout), statistics.median(latencies_view)
    record_property("slider_readout_s", readout)
    record_property("slider_view_s", view)
    print(f"\nPose slider ({len(moves)} moves) -> readouts updated: median {readout * 1000:.0f} ms "
          f"(max {max(latencies_readout) * 1000:.0f}); 3-D view updated: median {view * 1000:.0f} ms "
          f"(max {max(latencies_view) * 1000:.0f}); canvas {stats}")
    # Latency is measured and reported (record_property, docs/app.md), not asserted: a timed
    # assertion measures the machine's load. Each move above must still land within 10 s.

    page.get_by_role("button", name="Reset to neutral").click()
    wait_idle(page)
    assert metric(page, "Height") == "110.4 mm"
    page.locator('[data-testid="stSlider"]', has_text="FR hip").locator('input[type="range"]').press("ArrowRight")
    wait_idle(page)
    for _ in range(4):
        thumb.press("ArrowLeft")
    wait_idle(page)
    page.wait_for_timeout(500)
    size = screenshot(page, images_dir / "app_pose.png", height=1250)
    assert size <= SCREENSHOT_LIMIT_BYTES
    assert_offline(page)


def test_gait_page_edit_upload_and_simulate(page, images_dir, tmp_path):
    open_page(page, "gait")
    wait_grid(page)

    # Edit one entry (FR_hip, p1: tripod has 10, set 7) with the "Set one entry" widgets; checked
    # through the CSV download. (Typing into the canvas-drawn grid is not reliable under headless
    # Playwright: keys are dropped. The grid path is covered by tests/test_app.py's table logic.)
    page.locator('[data-testid="stSelectbox"]', has_text="Servo").locator("input").click()
    page.keyboard.type("FR_hip")
    page.keyboard.press("Enter")
    wait_idle(page)
    state = page.locator('[data-testid="stSlider"]', has_text="State").locator('input[type="range"]')
    for _ in range(3):
        state.press("ArrowLeft")
    page.wait_for_timeout(500)
    wait_idle(page)
    assert state.get_attribute("value") == "7"
    page.get_by_role("button", name="Set entry").click()
    wait_idle(page)
    with page.expect_download() as info:
        page.get_by_role("button", name="Download CSV").click()
    edited = hexlab.parse_gait(open(info.value.path(), encoding="utf-8").read(), fmt="csv")
    changed = np.argwhere(edited.states != hexlab.load_preset("tripod").states)
    assert changed.tolist() == [[1, 0]] and edited.states[1, 0] == 7, edited.states

    assert_canvas_rendered(page)  # the walking animation
    traces = plotly_traces(page)
    assert len(traces) >= 2 and all(t > 0 for t in traces[:2]), f"plotly charts not drawn: {traces}"
    assert page.locator('[data-testid="stDataFrame"]').count() >= 2  # the LUT editor and the score table

    # A bad upload shows the error and leaves the (edited) gait alone; a good one replaces it.
    uploader = page.locator('[data-testid="stFileUploaderDropzoneInput"]')
    bad = tmp_path / "broken.csv"
    bad.write_text("\n".join(gait_to_csv(hexlab.load_preset("wave")).splitlines()[:-1]))  # 17 servo rows
    uploader.set_input_files(str(bad))
    alert = page.locator('[data-testid="stAlertContainer"]', has_text="expected 18 rows")
    alert.wait_for(timeout=15_000)
    assert "current gait is unchanged" in alert.inner_text()
    wait_idle(page)
    assert page.locator("h3", has_text="tripod").count() == 1
    good = tmp_path / "wave_upload.csv"
    good.write_text(gait_to_csv(hexlab.load_preset("wave")))
    uploader.set_input_files(str(good))
    page.get_by_text("Loaded wave_upload.csv").wait_for(timeout=15_000)
    wait_idle(page)
    assert page.locator("h3", has_text="wave_upload").count() == 1
    assert_canvas_rendered(page)

    page.get_by_role("button", name="Load preset").click()  # back to tripod for the screenshot
    wait_idle(page)
    size = screenshot(page, images_dir / "app_gait.png", height=2300)
    assert size <= SCREENSHOT_LIMIT_BYTES
    assert_offline(page)


def test_gait_grid_keeps_every_edit_refuses_invalid_and_undoes(page):
    tripod = hexlab.load_preset("tripod").states
    open_page(page, "gait")
    wait_grid(page)
    expected = tripod.copy()

    # Quick edits in a row (no waiting for the reruns they start), then one after the page has settled.
    for servo, position, value in ((2, 0, 4), (2, 4, 3), (4, 1, 15)):  # FR_knee p1, FR_knee p5, MR_hip p2
        type_into_grid(page, servo, position, str(value))
        expected[servo, position] = value
    wait_idle(page)
    page.wait_for_timeout(6000)  # the scenario, not a wait: the edit 5-9 s after the first one was lost
    type_into_grid(page, 17, 8, "0")  # RL_knee p9
    expected[17, 8] = 0
    wait_for_gait(page, expected)
    assert not page.locator('[data-testid="stAlertContainer"]', has_text="Not applied").count()

    # Invalid entries are refused with a message naming the cell and the entry; the other cells stay.
    for text, why in (("25", "is outside 0…19"), ("-3", "is outside 0…19"), ("2.5", "is not a whole number"),
                      ("abc", "is not a number")):
        type_into_grid(page, 8, 2, text)  # RR_knee p3
        shown = repr(text) if why == "is not a number" else text
        alert = page.locator('[data-testid="stAlertContainer"]', has_text=f"RR_knee p3: {shown} {why}")
        alert.wait_for(timeout=60_000)  # this entry's message (the one before names another entry)
        assert "Not applied" in alert.inner_text(), alert.inner_text()
        wait_for_gait(page, expected)

    # Undo goes back one change at a time: the last edit first.
    page.get_by_role("button", name="Undo").click()
    expected[17, 8] = tripod[17, 8]
    wait_for_gait(page, expected)
    type_into_grid(page, 0, 0, "12")  # the grid still takes edits after an undo
    expected[0, 0] = 12
    wait_for_gait(page, expected)
    assert_offline(page)


def test_evolve_page_runs_live_stops_and_opens_best(page, images_dir, browser, app_url, record_property):
    open_page(page, "evolve")
    page.get_by_role("button", name="Start").click()  # defaults: paper strategy, 100 gaits, 100 generations
    page.locator('[data-testid="stProgress"]').first.wait_for(timeout=15_000)
    live = page.locator('[data-testid="stProgress"]').first.inner_text()
    page.locator('[data-testid="stMetric"]', has_text="Wall time in the app").wait_for(timeout=90_000)
    wait_idle(page)
    wall = float(metric(page, "Wall time in the app").split()[0])
    record_property("evolve_100_generations_s", wall)
    print(f"\n100 generations x 100 gaits in the app: {wall:.1f} s (live text seen: {live!r})")
    assert metric(page, "Generations") == "100"
    assert "generation" in live
    traces = plotly_traces(page)
    assert traces and all(t > 0 for t in traces), f"plotly charts not drawn: {traces}"

    # Another browser session does not see this session's run.
    other = browser.new_context(viewport={"width": 1200, "height": 800}).new_page()
    other.goto(f"{app_url}/evolve")
    other.get_by_text("press Start").wait_for(timeout=20_000)
    assert other.locator('[data-testid="stMetric"]').count() == 0
    other.context.close()

    size = screenshot(page, images_dir / "app_evolve.png", height=1300)
    assert size <= SCREENSHOT_LIMIT_BYTES

    # The best gait opens in the Gait page.
    page.get_by_role("button", name="Open the best gait in the Gait page").click()
    page.locator("h3", has_text="best").wait_for(timeout=20_000)
    wait_idle(page)
    assert_canvas_rendered(page, feet=False)

    # A long run can be stopped.
    open_page(page, "evolve")
    set_number(page, "Generations", 500)
    page.get_by_role("button", name="Start").click()
    page.locator('[data-testid="stProgress"]').first.wait_for(timeout=15_000)
    page.wait_for_timeout(1000)
    page.get_by_role("button", name="Stop").click()
    try:
        page.locator('[data-testid="stCaptionContainer"]', has_text="Status: stopped").wait_for(timeout=20_000)
    finally:
        page.screenshot(path=str(images_dir / "evolve_stop.png"))
    assert int(metric(page, "Generations")) < 500
    assert_offline(page)


def test_compare_page_side_by_side(page, images_dir):
    open_page(page, "compare")
    run_comparison(page, 30, 40)
    traces = plotly_traces(page)
    assert len(traces) == 2 and all(t > 0 for t in traces), f"plotly charts not drawn: {traces}"
    table = page.locator('[data-testid="stDataFrame"]').first
    table.wait_for()
    size = screenshot(page, images_dir / "app_compare.png", height=1350)
    assert size <= SCREENSHOT_LIMIT_BYTES
    assert_offline(page)
