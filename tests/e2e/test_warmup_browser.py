"""End-to-end: how long a fresh app takes to give its first useful feedback (measured, not asserted).

Each measurement starts its own server (``streamlit run``) and times, from the moment the
server process is started:

* Pose: the page's first render -- the Height readout shown and the 3-D viewer's first pose drawn;
* Evolve: the page opened, Start pressed at once (defaults: 100 gaits), and the first
  generation shown in the progress text ("generation 1 / 100 ...").

Both with numba's cache cold (an empty ``NUMBA_CACHE_DIR``: the first start after an install,
every kernel compiled) and warm (the same folder again: kernels loaded from the cache). The
figures are printed, recorded (``record_property``) and written to
tests/artifacts/warmup.json; docs/app.md quotes them. Timing follows the machine's load, so
nothing here asserts a time; each step only has to happen within a generous wait.
"""

from __future__ import annotations

import json
import time

import pytest

from conftest import ARTIFACTS, VIEWPORT, serve_app
from test_app_browser import VIEWER, metric

pytestmark = pytest.mark.browser

WAIT_MS = 600_000  # a cold start compiles every kernel: minutes on a loaded machine


def first_pose(page, url, started):
    page.goto(url)
    page.locator('[data-testid="stMetric"]', has_text="Height").wait_for(timeout=WAIT_MS)
    frame = page.locator(VIEWER).first.element_handle(timeout=WAIT_MS).content_frame()
    frame.wait_for_function("() => window.hexlabViewer && window.hexlabViewer.applied > 0", timeout=WAIT_MS)
    assert metric(page, "Height") == "110.4 mm"
    return {"first_render_s": time.monotonic() - started}


def first_generation(page, url, started):
    page.goto(f"{url}/evolve")
    page.get_by_role("button", name="Start").click(timeout=WAIT_MS)
    pressed = time.monotonic()
    page.wait_for_function("""() => Array.from(document.querySelectorAll('[data-testid="stProgress"]')).some(
        p => /generation [1-9][0-9]* \\//.test(p.innerText))""", timeout=WAIT_MS, polling=50)
    now = time.monotonic()
    return {"first_generation_s": now - started, "start_to_first_generation_s": now - pressed,
            "page_ready_s": pressed - started}


@pytest.fixture(scope="module")
def figures():
    found = {}
    yield found
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    (ARTIFACTS / "warmup.json").write_text(json.dumps(found, indent=2))
    print("\nwarm-up, seconds from the server process's start:")
    for name, values in found.items():
        print(f"  {name}: " + ", ".join(f"{k} {v:.1f}" for k, v in values.items()))


@pytest.mark.parametrize("what", ["pose", "evolve"])
def test_time_to_first_feedback_cold_then_warm(what, browser, tmp_path, figures, record_property):
    cache = tmp_path / "numba_cache"  # empty: every kernel is compiled on the first start
    measure = first_pose if what == "pose" else first_generation
    for state in ("cold", "warm"):
        context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
        started = time.monotonic()
        with serve_app(tmp_path / f"runs_{state}", tmp_path / f"streamlit_{state}.log",
                       env={"NUMBA_CACHE_DIR": str(cache)}, ready_s=120) as url:
            result = {"server_ready_s": time.monotonic() - started, **measure(context.new_page(), url, started)}
        context.close()
        figures[f"{what} ({state} numba cache)"] = result
        for key, value in result.items():
            record_property(f"{what}_{state}_{key}", round(value, 2))
        print(f"\n{what}, {state} numba cache: " + ", ".join(f"{k} {v:.1f} s" for k, v in result.items()))
