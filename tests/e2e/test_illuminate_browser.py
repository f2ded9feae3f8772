"""End-to-end: the Illuminate and Adapt pages in headless Chromium (click a map cell, watch it walk)."""

from __future__ import annotations

import pytest

from test_app_browser import (SCREENSHOT_LIMIT_BYTES, assert_canvas_rendered, assert_offline, metric, open_page,
                              plotly_traces, run_illumination, screenshot, wait_idle)

pytestmark = pytest.mark.browser


def test_illuminate_click_a_cell_and_adapt(page, images_dir):
    open_page(page, "illuminate")
    run_illumination(page, 1000, timeout_ms=240_000)
    filled = int(metric(page, "Cells filled").split()[0])
    assert filled > 50
    page.locator(".js-plotly-plot .scatterlayer .trace .point").first.wait_for(timeout=60_000)
    traces = plotly_traces(page)
    assert traces and traces[0] >= filled, traces  # one marker per filled cell
    first = page.locator("h3", has_text="Gait ranked").inner_text()
    assert_canvas_rendered(page, feet=True)

    # click another cell of the heatmap: its gait is shown and walks
    points = page.locator(".js-plotly-plot .scatterlayer .trace").first.locator(".point")
    box = points.nth(filled // 3).bounding_box()
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.wait_for_function(f"() => !document.querySelector('h3') || "
                           f"!Array.from(document.querySelectorAll('h3')).some(h => h.innerText.includes({first!r}))",
                           timeout=120_000)
    wait_idle(page, timeout_ms=120_000)
    assert page.locator("h3", has_text="Gait ranked").inner_text() != first
    assert_canvas_rendered(page, feet=True)
    assert screenshot(page, images_dir / "app_illuminate.png", height=1300) <= SCREENSHOT_LIMIT_BYTES

    page.get_by_role("button", name="Open in the Gait page").click()
    page.locator("h1", has_text="Gait").wait_for(timeout=120_000)
    wait_idle(page, timeout_ms=180_000)

    page.locator('[data-testid="stSidebarNav"] a', has_text="Adapt").click()  # same session: the map is kept
    page.locator("h1", has_text="Adapt").wait_for(timeout=120_000)
    wait_idle(page, timeout_ms=120_000)
    page.get_by_role("button", name="Run the trials").click()
    page.locator('[data-testid="stMetric"]', has_text="Recovered").wait_for(timeout=180_000)
    wait_idle(page, timeout_ms=180_000)
    assert float(metric(page, "Recovered").split()[0]) >= float(
        metric(page, "Intact best, on the damaged robot").split()[0])
    assert_canvas_rendered(page, index=0, feet=True)
    assert_canvas_rendered(page, index=1, feet=True)
    assert screenshot(page, images_dir / "app_adapt.png", height=1500) <= SCREENSHOT_LIMIT_BYTES
    assert_offline(page)
