"""End-to-end: the design controls (Pose page body pose, Design page, Robot page) in headless Chromium."""

from __future__ import annotations

import numpy as np
import pytest

import hexlab
from hexlab.designer import design_gait
from hexlab.ik import body_pose_feet, nearest_grid_pose
from test_app_browser import (SCREENSHOT_LIMIT_BYTES, VIEWER, VIEWER_FRAMES, assert_canvas_rendered,
                              assert_offline, metric, open_page, plotly_traces, screenshot, set_number, wait_idle)

pytestmark = pytest.mark.browser
ROBOT = hexlab.default_robot()


def slider(page, label):
    return page.locator('[data-testid="stSlider"]', has_text=label).locator('input[type="range"]')


def wait_walk(page, timeout_ms=120_000):
    """Wait for the 3-D viewer to have drawn (a walk or a pose)."""
    frame = page.locator(VIEWER).first.element_handle(timeout=timeout_ms).content_frame()
    frame.wait_for_function("() => window.hexlabViewer && window.hexlabViewer.applied > 0", timeout=timeout_ms)


def press(page, thumb, key, times):
    for _ in range(times):
        thumb.focus()
        thumb.press(key)
        wait_idle(page, timeout_ms=90_000)  # each key is a rerun with IK; slow on a loaded machine


def test_pose_page_body_pose_by_ik(page):
    open_page(page)
    frame = page.locator(VIEWER).first.element_handle().content_frame()
    frame.wait_for_function("() => window.hexlabViewer && window.hexlabViewer.applied > 0", timeout=20_000)
    page.get_by_text("Body pose by inverse kinematics").click()
    wait_idle(page)
    applied = frame.evaluate("() => window.hexlabViewer.applied")
    press(page, slider(page, "Roll: right side down"), "ArrowRight", 6)  # 0.5 deg each: 3 deg
    press(page, slider(page, "Body height"), "ArrowRight", 4)  # 1 mm each: 114.4 mm
    feet = body_pose_feet(ROBOT, roll_deg=3.0, height_mm=114.4)
    snapped = nearest_grid_pose(ROBOT, feet, hexlab.inverse_kinematics(ROBOT, feet).require()).angles_deg
    rest = hexlab.static_pose(ROBOT, snapped)
    assert metric(page, "Tilt φ") == f"{float(rest.tilt_deg):.1f}°"
    assert metric(page, "Height") == f"{float(rest.height_mm):.1f} mm"
    assert float(slider(page, "RR knee").get_attribute("value")) == snapped[2, 2]
    page.get_by_text("Solved exactly by IK: height 114.4 mm, tilt 3.0°").wait_for(timeout=10_000)
    frame.wait_for_function("(n) => window.hexlabViewer.applied > n", arg=applied, timeout=10_000)
    assert_canvas_rendered(page, frames=VIEWER_FRAMES)
    # out of reach: the message names a leg and the pose stays
    press(page, slider(page, "Stance"), "End", 1)
    page.get_by_text("Out of reach, the pose is unchanged: leg").wait_for(timeout=10_000)
    assert metric(page, "Tilt φ") == f"{float(rest.tilt_deg):.1f}°"
    assert_offline(page)


def test_design_page_walks_what_it_designs_and_opens_it(page, images_dir):
    open_page(page, "design")
    wait_walk(page)
    assert_canvas_rendered(page)
    press(page, slider(page, "Direction of travel"), "ArrowRight", 6)  # 5 deg each: 30 deg
    press(page, slider(page, "Turn per cycle"), "ArrowLeft", 10)  # 1 deg each: -10 deg
    made = design_gait(ROBOT, direction_deg=30.0, turn_deg=-10.0)
    got = hexlab.simulate(ROBOT, made.gait).summary
    assert metric(page, "Direction, model") == f"{float(got.direction_deg[0]):+.1f}°"
    assert metric(page, "Turn per cycle, model") == f"{float(got.heading_change_deg[0]):+.1f}°"
    assert metric(page, "Grid foot error") == f"{made.max_foot_error_mm:.1f} mm"
    wait_walk(page)
    assert_canvas_rendered(page)
    assert plotly_traces(page) and all(n > 0 for n in plotly_traces(page))
    size = screenshot(page, images_dir / "app_design.png", height=1200)
    assert size <= SCREENSHOT_LIMIT_BYTES
    page.get_by_role("button", name="Open in the Gait page").click()
    wait_idle(page)
    page.get_by_role("link", name="Gait").click()  # same session (a new URL would start a new one)
    page.wait_for_selector("h1:has-text('Gait')", timeout=30_000)
    wait_idle(page)
    assert metric(page, "Distance per cycle ρ") == f"{got.rho_mm[0]:.1f} mm"
    # an impossible design says why instead of drawing anything
    page.get_by_role("link", name="Design").click()
    page.wait_for_selector("h1:has-text('Design')", timeout=30_000)
    wait_idle(page)
    press(page, slider(page, "Stride"), "End", 1)
    press(page, slider(page, "Lift"), "End", 1)
    page.get_by_text("Cannot design this gait: position").wait_for(timeout=10_000)
    assert_offline(page)


def test_robot_page_edits_validates_and_is_used_everywhere(page, images_dir):
    open_page(page, "robot")
    wait_walk(page)
    assert_canvas_rendered(page)
    set_number(page, "Tibia", 0)
    page.get_by_text("Not a valid robot: the Robot page: tibia_mm must be > 0").wait_for(timeout=10_000)
    set_number(page, "Tibia", 141)
    set_number(page, "Femur", 70)
    mine = hexlab.Robot(**{**ROBOT.__dict__, "femur_mm": 70.0})
    height = float(hexlab.static_pose(mine, np.zeros((6, 3))).height_mm)
    assert metric(page, "Neutral height") == f"{height:.1f} mm"
    with page.expect_download() as download:
        page.get_by_role("button", name="Download robot TOML").click()
    path = download.value.path()
    assert hexlab.load_robot(path).femur_mm == 70.0
    page.get_by_role("button", name="Use this robot on every page").click()
    wait_idle(page)
    page.get_by_text("Every page now uses robot").wait_for(timeout=10_000)
    size = screenshot(page, images_dir / "app_robot.png", height=1100)
    assert size <= SCREENSHOT_LIMIT_BYTES
    page.get_by_role("link", name="Pose").click()
    page.wait_for_selector("h1:has-text('Pose')", timeout=30_000)
    wait_idle(page)
    assert metric(page, "Height") == f"{height:.1f} mm"
    assert_offline(page)
