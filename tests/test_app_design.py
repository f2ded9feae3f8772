"""The Design and Robot pages and the Pose page's body-pose controls, driven in-process by AppTest."""

from __future__ import annotations

import json
import re
import tomllib

import numpy as np
import pytest

pytest.importorskip("streamlit")

import hexlab  # noqa: E402
import hexlab.viz  # noqa: E402
from hexlab.designer import design_gait  # noqa: E402
from hexlab.ik import body_pose_feet, nearest_grid_pose  # noqa: E402
from hexlab.robot import robot_from_dict  # noqa: E402
from test_app import app, goto, metrics  # noqa: E402,F401  (the app fixture and helpers)


def test_body_pose_sliders_solve_ik_and_snap_the_pose(app):
    app.slider(key="body_roll_deg").set_value(8.0).run()
    assert not app.exception
    robot = hexlab.default_robot()
    feet = body_pose_feet(robot, roll_deg=8.0)
    want = nearest_grid_pose(robot, feet, hexlab.inverse_kinematics(robot, feet).require()).angles_deg
    got = np.array([[app.slider(key=f"pose_{leg}_{j}").value for j in hexlab.JOINT_NAMES] for leg in hexlab.LEG_NAMES])
    np.testing.assert_array_equal(got, want)
    rest = hexlab.static_pose(robot, want)
    assert metrics(app)["Tilt φ"] == f"{float(rest.tilt_deg):.1f}°"
    assert any("Solved exactly by IK: height 110.4 mm, tilt 8.0°" in c.value for c in app.caption)


def test_an_unreachable_body_pose_says_which_leg_and_keeps_the_pose(app):
    app.slider(key="body_height_mm").set_value(140.0).run()
    before = [s.value for s in app.slider if s.key.startswith("pose_")]
    app.slider(key="body_stance_mm").set_value(347.0).run()
    errors = [e.value for e in app.error]
    assert errors and errors[0].startswith("Out of reach, the pose is unchanged: leg ")
    assert "beyond femur + tibia" in errors[0] or "joint range" in errors[0]
    assert [s.value for s in app.slider if s.key.startswith("pose_")] == before


def test_design_page_designs_walks_and_opens_in_the_gait_page(app):
    goto(app, "design")
    assert not app.error
    app.slider(key="design_direction").set_value(90.0).run()
    app.slider(key="design_turn").set_value(10.0).run()
    want = design_gait(hexlab.default_robot(), direction_deg=90.0, turn_deg=10.0)
    sim = hexlab.simulate(hexlab.default_robot(), want.gait)
    assert metrics(app)["Direction, model"] == f"{float(sim.summary.direction_deg[0]):+.1f}°"
    assert metrics(app)["Grid foot error"] == f"{want.max_foot_error_mm:.1f} mm"
    (view,) = app.get("component_instance")  # the live 3-D walk, in the persistent viewer: this very gait's
    walk = hexlab.viz.trajectory_scene(hexlab.simulate(hexlab.default_robot(), want.gait, cycles=3).trajectory, fps=20)
    assert json.loads(view.proto.json_args)["walk"]["id"] == walk["id"]
    app.button(key="design_open").click().run()
    assert not app.exception and [t.value for t in app.title] == ["Gait"]  # the button switches pages
    assert app.session_state["gait"] == want.gait
    assert any(f"Opened the designed gait '{want.gait.name}'" in s.value for s in app.success)


def test_design_page_reports_an_unreachable_design(app):
    goto(app, "design")
    app.slider(key="design_stride").set_value(120.0).run()
    app.slider(key="design_lift").set_value(40.0).run()
    (error,) = app.error
    assert error.value.startswith("Cannot design this gait: position ") and "leg " in error.value
    # ... and which slider to move, how far: each suggestion, with the other sliders as they are, designs
    (hint,) = [i.value for i in app.info if i.value.startswith("A foot would have to go where its leg cannot")]
    suggested = dict(re.findall(r"\*\*(Stride|Turn per cycle|Lift|Direction of travel)\*\* to (-?[\d.]+)", hint))
    assert suggested.get("Stride") == "35", hint  # (lift, turn or direction alone do not do it here)
    field = {"Stride": "stride_mm", "Turn per cycle": "turn_deg", "Lift": "lift_mm", "Direction of travel": "direction_deg"}
    for label, value in suggested.items():
        design_gait(hexlab.default_robot(), **{"stride_mm": 120.0, "lift_mm": 40.0, field[label]: float(value)})


def test_robot_page_validates_with_the_librarys_message(app):
    goto(app, "robot")
    app.number_input(key="robot_tibia_mm").set_value(0.0).run()
    (error,) = app.error
    assert error.value == "Not a valid robot: the Robot page: tibia_mm must be > 0, got 0.0"
    app.button(key="robot_use").click().run()
    assert "robot" not in app.session_state  # nothing changed
    assert any("Not used:" in e.value for e in app.error)


def test_my_robot_is_used_on_every_page_and_downloads_as_toml(app):
    goto(app, "robot")
    app.number_input(key="robot_femur_mm").set_value(70.0).run()
    app.text_input(key="robot_name").set_value("longfemur").run()
    mine = app.session_state["robot"] if "robot" in app.session_state else None
    assert mine is None  # not used until asked
    neutral = float(metrics(app)["Neutral height"].split()[0])
    app.button(key="robot_use").click().run()
    robot = app.session_state["robot"]
    assert robot.femur_mm == 70.0 and robot.name == "longfemur"
    assert neutral == pytest.approx(float(hexlab.static_pose(robot, np.zeros((6, 3))).height_mm), abs=0.05)
    (download,) = [d for d in app.get("download_button") if d.proto.label == "Download robot TOML"]
    goto(app, "pose")
    assert metrics(app)["Height"] == f"{neutral:.1f} mm"
    goto(app, "gait")
    rho = hexlab.simulate(robot, hexlab.load_preset("tripod")).summary.rho_mm[0]
    assert metrics(app)["Distance per cycle ρ"] == f"{rho:.1f} mm"
    goto(app, "robot")
    app.button(key="robot_reset").click().run()
    assert "robot" not in app.session_state


def test_robot_page_edits_mounting_angles_and_the_servo_step(app):
    goto(app, "robot")
    app.number_input(key="robot_mount_FR").set_value(-20.0).run()
    app.number_input(key="robot_step_deg").set_value(4.0).run()
    app.button(key="robot_use").click().run()
    robot = app.session_state["robot"]
    assert robot.leg_mount_deg[0] == -20.0 and list(robot.leg_mount_deg[1:]) == list(
        hexlab.default_robot().leg_mount_deg[1:])
    assert robot.step_deg == 4.0 and robot.states == hexlab.default_robot().states
    app.number_input(key="robot_step_deg").set_value(90.0).run()  # outside hexlab.robot.BOUNDS
    assert any(e.value.startswith("Not a valid robot: the Robot page: ") and "step_deg" in e.value for e in app.error)


def test_robot_toml_download_reads_back():
    from hexlab.robot import robot_to_toml

    robot = hexlab.default_robot()
    assert robot_from_dict(tomllib.loads(robot_to_toml(robot))).to_dict() == robot.to_dict()
