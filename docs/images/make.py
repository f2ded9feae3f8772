"""Re-make the app screenshots in docs/images/ (the README's and docs/app.md's).

    .venv/bin/python docs/images/make.py                 # every page
    .venv/bin/python docs/images/make.py pose gait       # some of them

Serves the app on a free 127.0.0.1 port (its runs in a temporary folder), drives each page in
Debian's headless Chromium as a student would -- the same server, browser flags and helpers
as the browser tests (tests/e2e) -- and saves a 1400 px wide, palette-compressed PNG
(at most ~300 KB) per page: app_<page>.png. Adapt uses the map Illuminate made in the
same browser session. Takes a few minutes (Evolve runs 100 generations of 100 gaits).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = ROOT / "docs" / "images"
sys.path.insert(0, str(ROOT / "tests" / "e2e"))

from conftest import VIEWPORT, launch_chromium, serve_app  # noqa: E402
from test_app_browser import (VIEWER, metric, open_page, run_comparison,  # noqa: E402
                              run_illumination, screenshot, wait_grid, wait_idle)


def wait_views(page, timeout_ms=180_000):
    """Wait until every 3-D view on the page has drawn (each viewer's first pose or walk)."""
    for i in range(page.locator(VIEWER).count()):
        frame = page.locator(VIEWER).nth(i).element_handle().content_frame()
        frame.wait_for_function("() => window.hexlabViewer && window.hexlabViewer.applied > 0", timeout=timeout_ms)
    page.wait_for_function("() => Array.from(document.querySelectorAll('.js-plotly-plot')).every("
                           "el => el.querySelector('.main-svg'))", timeout=timeout_ms)


def pose(page):
    open_page(page)
    for label, key, times in (("FR hip", "ArrowRight", 1), ("MR hip", "ArrowLeft", 4)):  # a pose that tilts
        thumb = page.locator('[data-testid="stSlider"]', has_text=label).locator('input[type="range"]')
        for _ in range(times):
            thumb.press(key)
            wait_idle(page, timeout_ms=120_000)
    return 1250


def gait(page):
    open_page(page, "gait")
    wait_grid(page)
    return 2300


def evolve(page):
    open_page(page, "evolve")
    page.get_by_role("button", name="Start").click()  # defaults: paper strategy, 100 gaits, 100 generations
    page.locator('[data-testid="stMetric"]', has_text="Wall time in the app").wait_for(timeout=600_000)
    wait_idle(page, timeout_ms=120_000)
    print(f"  evolve: 100 x 100 in {metric(page, 'Wall time in the app')}")
    return 1300


def compare(page):
    open_page(page, "compare")
    run_comparison(page, 30, 40, timeout_ms=600_000)
    return 1350


def design(page):
    open_page(page, "design")
    return 1250


def robot(page):
    open_page(page, "robot")
    return 1100


def illuminate(page):
    open_page(page, "illuminate")
    run_illumination(page, 1000, timeout_ms=600_000)
    return 1300


def adapt(page):
    if not page.locator("h1", has_text="Illuminate").count():
        illuminate(page)  # Adapt needs a map in this browser session
    page.locator('[data-testid="stSidebarNav"] a', has_text="Adapt").click()
    page.locator("h1", has_text="Adapt").wait_for(timeout=120_000)
    wait_idle(page, timeout_ms=120_000)
    page.get_by_role("button", name="Run the trials").click()
    page.locator('[data-testid="stMetric"]', has_text="Recovered").wait_for(timeout=600_000)
    wait_idle(page, timeout_ms=120_000)
    return 1500


PAGES = {f.__name__: f for f in (pose, gait, evolve, compare, design, robot, illuminate, adapt)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", nargs="*", metavar="PAGE", help=f"some of: {', '.join(PAGES)} (default: all)")
    names = parser.parse_args().pages or list(PAGES)
    unknown = [n for n in names if n not in PAGES]
    if unknown:
        parser.error(f"unknown page {unknown[0]!r}; choose from {', '.join(PAGES)}")
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory(prefix="hexlab-images-") as tmp, \
            serve_app(Path(tmp), Path(tmp) / "streamlit.log") as url, sync_playwright() as pw:
        browser = launch_chromium(pw)
        page = browser.new_context(viewport=VIEWPORT, device_scale_factor=1).new_page()
        page.app_url = url
        for name in names:  # one session: Adapt follows Illuminate
            start = time.monotonic()
            height = PAGES[name](page)
            wait_views(page)
            size = screenshot(page, HERE / f"app_{name}.png", height=height)
            print(f"app_{name}.png: {size / 1000:.0f} KB, {time.monotonic() - start:.0f} s")
        browser.close()


if __name__ == "__main__":
    main()
