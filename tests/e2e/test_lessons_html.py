"""`hexlab lessons --html` as a teacher runs it, and the page it writes opened offline in headless Chromium.

The page must draw its plotly figures, typeset its equations (MathJax) and show its 3-D views
(meshcat WebGL canvases in iframes) while requesting nothing but itself and the scripts it
shares with the other lessons' pages (one copy each, in lesson-assets/ beside the pages).
"""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.notebooks]

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def lesson_page(tmp_path_factory):
    out = tmp_path_factory.mktemp("lessons")
    result = subprocess.run([sys.executable, "-m", "hexlab", "lessons", "--html", str(out), "--only", "01",
                             "--param", "N_RANDOM_POSES=300"], capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    page = out / "01_static_model.html"
    assert f"wrote {page}" in result.stdout
    assert "without encryption" not in result.stderr, "the kernel's connection is encrypted: no warning per lesson"
    shared = sorted(p.name for p in (out / "lesson-assets").iterdir())
    assert shared == ["mathjax-tex-svg.js", "meshcat.min.js", "plotly.min.js"], shared
    assert page.stat().st_size < 2_000_000, f"{page.stat().st_size} bytes: a shared script inlined again?"
    return page


def test_lesson_page_renders_offline(browser, lesson_page):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    requests = []
    page.on("request", lambda request: requests.append(request.url))
    page.goto(lesson_page.as_uri(), wait_until="domcontentloaded", timeout=180_000)  # ~15 MB of inlined JS
    # Equations: MathJax typesets every $...$ and $$...$$ into SVG (its fonts are built in).
    page.wait_for_function("() => window.MathJax && MathJax.startup && MathJax.startup.promise", timeout=180_000)
    page.evaluate("() => MathJax.startup.promise")
    maths = page.evaluate("() => document.querySelectorAll('mjx-container svg').length")
    raw = page.evaluate("() => document.body.innerText.includes('$$') || document.body.innerText.includes('\\\\varphi')")
    assert maths >= 10 and not raw, f"equations not typeset: {maths} typeset, raw TeX left: {raw}"
    # Figures: every plotly div is drawn (an SVG with traces).
    page.wait_for_function("() => document.querySelectorAll('.js-plotly-plot .main-svg').length > 0", timeout=60_000)
    plots = page.evaluate("""() => Array.from(document.querySelectorAll('.plotly-graph-div')).map(
        el => el.querySelector('.main-svg') ? el.querySelectorAll('g.trace, .heatmaplayer image').length : 0)""")
    assert len(plots) >= 2 and all(n > 0 for n in plots), f"plotly figures not drawn: {plots}"
    # 3-D views: meshcat pages in iframes, each drawing a WebGL canvas with the robot on it.
    frames = page.locator("iframe")
    assert frames.count() >= 2
    frames.first.scroll_into_view_if_needed()
    canvas = frames.first.content_frame.locator("canvas").first
    canvas.wait_for(state="visible", timeout=30_000)
    page.wait_for_timeout(1000)
    img = np.asarray(Image.open(io.BytesIO(canvas.screenshot())).convert("RGB")).astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    assert img.std() > 10 and int(((r > 110) & (b > 110) & (r - g > 70)).sum()) > 20, "3-D view blank or no feet"
    external = [u for u in requests if not u.startswith(("file:", "data:", "blob:", "about:"))]
    assert not external, f"the exported page reached out: {external[:5]}"
    files = {u.rsplit("/", 2)[-2] + "/" + u.rsplit("/", 1)[-1] for u in requests if u.startswith("file:")}
    assert files <= {f"{lesson_page.parent.name}/{lesson_page.name}", "lesson-assets/mathjax-tex-svg.js",
                     "lesson-assets/plotly.min.js", "lesson-assets/meshcat.min.js"}, files
    context.close()
