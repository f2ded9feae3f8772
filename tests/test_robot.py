"""Robot geometry files: the default stand-in, a user's own robot, and bad geometry."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import hexlab
from hexlab.robot import data_dir

DEFAULT = (data_dir() / "robots" / "ch3r.toml").read_text()


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def test_default_robot_is_the_documented_ch3r_stand_in():
    robot = hexlab.default_robot()
    assert (robot.coxa_mm, robot.femur_mm, robot.tibia_mm, robot.radius_mm) == (29.0, 57.0, 141.0, 138.0)
    assert robot.base_height_mm == 51.0  # eq. 12: BaseHeight = 5.1 cm
    assert robot.leg_mount_deg == (-30.0, -90.0, -150.0, 30.0, 90.0, 150.0)
    assert robot.step_deg == 4.5 and robot.states == 20 and robot.zero_state == 10
    np.testing.assert_allclose(robot.state_angles_deg[[0, 10, 19]], [-45.0, 0.0, 40.5])


def test_robot_is_frozen():
    with pytest.raises(AttributeError):
        hexlab.default_robot().femur_mm = 10.0


def test_a_users_own_robot_loads_and_changes_the_model(tmp_path):
    path = write(tmp_path, DEFAULT.replace('name = "ch3r"', 'name = "mine"').replace("tibia_mm = 141.0", "tibia_mm = 120.0"))
    mine = hexlab.load_robot(path)
    assert mine.name == "mine" and mine.tibia_mm == 120.0 and mine.source == str(path)
    default_height = hexlab.static_pose(hexlab.default_robot(), np.zeros(18)).height_mm
    mine_height = hexlab.static_pose(mine, np.zeros(18)).height_mm
    # the tibia points 45 deg down at neutral: 21 mm shorter lowers the body by 21 sin 45
    assert mine_height == pytest.approx(default_height - 21.0 * np.sin(np.pi / 4))


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("femur_mm = 57.0", "femur_mm = -57.0", "femur_mm must be > 0"),
        ("femur_mm = 57.0", "femur_mm = 0", "femur_mm must be > 0"),
        ("coxa_mm = 29.0", "coxa_mm = nan", "coxa_mm must be finite"),
        ("tibia_mm = 141.0", 'tibia_mm = "long"', "tibia_mm must be a number"),
        ("radius_mm = 138.0", "radius_mm = inf", "radius_mm must be finite"),
        ("leg_mount_deg = [-30.0, -90.0, -150.0, 30.0, 90.0, 150.0]", "leg_mount_deg = [-30.0, 30.0]", "must list 6 legs"),
        ("zero_state = 10", "zero_state = 20", "zero_state must be in 0..19"),
        ("states = 20", "states = 30", r"states must be in 2..20 \(the LUT holds states 0..19\)"),
        ("states = 20", "states = 2.5", "states must be an integer"),
        ("step_deg = 4.5", "step_deg = 4.5\nstep_rad = 0.1", "unknown key 'step_rad' in [servo]"),
        ("base_height_mm = 51.0", "", "missing key 'base_height_mm' in [body]"),
        ('name = "ch3r"', 'name = "ch3r"\ncolour = "red"', "unknown key 'colour'"),
    ],
)
def test_bad_geometry_names_the_field(tmp_path, old, new, message):
    assert old in DEFAULT
    path = write(tmp_path, DEFAULT.replace(old, new, 1))
    with pytest.raises(hexlab.RobotFileError, match=message.replace("[", r"\[").replace("]", r"\]")):
        hexlab.load_robot(path)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(hexlab.RobotFileError, match="not found"):
        hexlab.load_robot(tmp_path / "nope.toml")
    with pytest.raises(hexlab.RobotFileError, match="not valid TOML"):
        hexlab.load_robot(write(tmp_path, "name = [unclosed"))


def test_robot_to_toml_round_trips(tmp_path):
    from dataclasses import replace

    from hexlab.robot import robot_to_toml

    robot = replace(hexlab.default_robot(), femur_mm=61.5, hip_zero_deg=40.0, description='say "hi"')
    path = tmp_path / "mine.toml"
    path.write_text(robot_to_toml(robot))
    back = hexlab.load_robot(path)
    assert back.to_dict() == robot.to_dict() and back.ssc32 == robot.ssc32
    bare = replace(robot, ssc32=None)
    path.write_text(robot_to_toml(bare))
    assert hexlab.load_robot(path).ssc32 is None


def test_kernel_params_are_worked_out_once_and_handed_out_as_copies():
    robot = hexlab.default_robot()
    params = robot.kernel_params
    params[:] = 0.0  # a caller's copy: the robot's own vector is untouched
    again = robot.kernel_params
    assert again is not robot.kernel_params and again[0] == robot.radius_mm and again[2] == robot.femur_mm
    assert again.tolist() == dataclasses.replace(robot).kernel_params.tolist()  # the same as a fresh robot's
    assert set(vars(robot)) == {f.name for f in dataclasses.fields(robot)}  # nothing kept on the robot,
    assert hexlab.Robot(**vars(robot)) == robot  # so a copy from its fields still works
    signed, unsigned = (dataclasses.replace(robot, pelvis_zero_deg=zero).kernel_params[4] for zero in (-0.0, 0.0))
    assert np.signbit(signed) and not np.signbit(unsigned)  # geometries are told apart by their bits
