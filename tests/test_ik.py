"""Inverse kinematics: round trips against forward kinematics, every branch, the joint range,
clear reasons for unreachable targets, explicit snapping to the state grid, body poses."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import hexlab
from hexlab.errors import InvalidInputError
from hexlab.ik import (BRANCHES, JOINT_RANGE, OK, TOO_CLOSE, TOO_FAR, UnreachableError, body_pose_feet,
                       inverse_kinematics, joint_range_deg, snap_to_grid)

ROBOT = hexlab.default_robot()
LO, HI = joint_range_deg(ROBOT)
#: A robot whose straight leg (knee 0 deg = tibia in line with the femur) lies inside the joint range:
#: the two-link workspace boundary |foot - hip| = femur + tibia is then reachable.
STRAIGHT = replace(ROBOT, name="straight", knee_zero_deg=0.0)


def feet(robot, angles):
    return hexlab.leg_points(robot, angles)[..., 3, :]


def test_joint_range_is_the_robot_files_state_grid():
    assert (LO, HI) == (-45.0, 40.5)


def test_neutral_feet_give_zero_angles_on_the_knee_up_branch():
    sol = inverse_kinematics(ROBOT, feet(ROBOT, np.zeros((6, 3))))
    assert sol.reachable.all() and (sol.reason == OK).all()
    np.testing.assert_allclose(sol.angles_deg, 0.0, atol=1e-9)
    assert {BRANCHES[b] for b in sol.branch} == {"toward/knee-up"}
    np.testing.assert_allclose(sol.distance_mm, np.hypot(57.0, 141.0), rtol=1e-12)  # 90 deg at the knee


angles_in_range = arrays(np.float64, (6, 3), elements=st.floats(LO, HI, allow_nan=False))


@settings(max_examples=300, deadline=None)
@given(angles_in_range)
def test_round_trip_recovers_a_pose_inside_the_joint_range(angles):
    target = feet(ROBOT, angles)
    sol = inverse_kinematics(ROBOT, target, prefer=angles)
    assert sol.reachable.all()
    np.testing.assert_allclose(feet(ROBOT, sol.require()), target, atol=1e-7)
    assert np.all((sol.angles_deg >= LO) & (sol.angles_deg <= HI))
    # The original angles are one of the candidates, and with prefer= they are the one chosen.
    np.testing.assert_allclose(sol.angles_deg, angles, atol=1e-6)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (6, 3), elements=st.sampled_from([LO, HI, 0.0])))
def test_round_trip_at_the_joint_range_limits(angles):
    target = feet(ROBOT, angles)
    sol = inverse_kinematics(ROBOT, target)
    assert sol.reachable.all(), sol.explain()
    np.testing.assert_allclose(feet(ROBOT, sol.angles_deg), target, atol=1e-7)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (6, 2), elements=st.floats(LO, HI, allow_nan=False)))
def test_round_trip_on_the_workspace_boundary_straight_leg(pelvis_hip):
    angles = np.concatenate([pelvis_hip, np.zeros((6, 1))], axis=1)  # knee 0: leg fully stretched
    target = feet(STRAIGHT, angles)
    sol = inverse_kinematics(STRAIGHT, target)
    assert sol.reachable.all(), sol.explain()
    np.testing.assert_allclose(sol.distance_mm, 57.0 + 141.0, atol=1e-9)
    np.testing.assert_allclose(feet(STRAIGHT, sol.angles_deg), target, atol=1e-6)
    np.testing.assert_allclose(sol.angles_deg, angles, atol=1e-5)


def test_every_branch_solves_the_same_foot():
    # A foot 10 mm outside each pelvis axis and 150 mm down: reachable pointing the leg either way.
    delta = STRAIGHT.mount_polar_rad
    radial = np.stack([np.cos(delta), np.sin(delta), np.zeros(6)], axis=-1)
    target = (STRAIGHT.radius_mm + 10.0) * radial + [0.0, 0.0, -150.0]
    sol = inverse_kinematics(STRAIGHT, target)
    cands = sol.candidates_deg  # (6, 4, 3): all four geometric solutions exist here
    assert np.isfinite(cands).all()
    for b in range(len(BRANCHES)):
        np.testing.assert_allclose(feet(STRAIGHT, cands[:, b]), target, atol=1e-7)
    # knee-up and knee-down bend the knee opposite ways; the "away" branches turn the pelvis 180 deg
    assert np.all(np.sign(cands[:, 0, 2]) != np.sign(cands[:, 1, 2]))
    np.testing.assert_allclose(np.abs(((cands[:, 2, 0] - cands[:, 0, 0]) + 180) % 360 - 180), 180, atol=1e-9)
    assert not sol.valid[:, 2:].any()  # a 180 deg pelvis is outside -45..40.5


def test_a_batch_keeps_its_shape():
    rng = np.random.default_rng(0)
    angles = rng.uniform(LO, HI, size=(2, 5, 6, 3))
    sol = inverse_kinematics(ROBOT, feet(ROBOT, angles))
    assert sol.angles_deg.shape == (2, 5, 6, 3) and sol.reachable.shape == (2, 5, 6)
    assert sol.candidates_deg.shape == (2, 5, 6, 4, 3)


def test_too_far_names_the_leg_and_the_reach():
    target = feet(ROBOT, np.zeros((6, 3)))
    target[1, 0] += 200.0  # MR foot 200 mm further out
    sol = inverse_kinematics(ROBOT, target)
    assert sol.reachable.tolist() == [True, False, True, True, True, True]
    assert sol.reason[1] == TOO_FAR and np.isnan(sol.angles_deg[1]).all()
    (line,) = sol.explain()
    assert line.startswith("leg MR: foot (507.0, 0.0, -59.4) mm") and "beyond femur + tibia = 198.0 mm" in line
    with pytest.raises(UnreachableError, match="leg MR"):
        sol.require()


def test_too_close_and_joint_range_reasons():
    target = feet(ROBOT, np.zeros((6, 3)))
    hip = hexlab.leg_points(ROBOT, np.zeros((6, 3)))[0, 1]
    target[0] = hip + [0.0, 0.0, -20.0]  # FR foot 20 mm under its own hip: inside |femur - tibia| = 84
    target[3] = feet(ROBOT, np.tile([80.0, 0.0, 0.0], (6, 1)))[3]  # FL needs pelvis +80 deg
    sol = inverse_kinematics(ROBOT, target)
    assert sol.reason[0] == TOO_CLOSE and sol.reason[3] == JOINT_RANGE
    text = "\n".join(sol.explain())
    assert "leg FR" in text and "inside |femur - tibia| = 84.0 mm" in text
    assert "leg FL" in text and "needs pelvis 80.0 deg" in text and "-45.0..40.5" in text


def test_a_batch_error_names_the_pose():
    target = np.stack([feet(ROBOT, np.zeros((6, 3)))] * 3)
    target[2, 4, 2] -= 500.0
    with pytest.raises(UnreachableError, match=r"pose \(2,\) leg ML"):
        inverse_kinematics(ROBOT, target).require()


@pytest.mark.parametrize("bad", [np.zeros((6, 2)), np.zeros(18), np.full((6, 3), np.nan)])
def test_bad_targets_are_rejected(bad):
    with pytest.raises(InvalidInputError, match="feet_mm"):
        inverse_kinematics(ROBOT, bad)


@settings(max_examples=200, deadline=None)
@given(angles_in_range)
def test_snapping_is_explicit_and_reports_its_error(angles):
    grid = snap_to_grid(ROBOT, angles)
    assert grid.states.dtype == np.int64 and grid.states.min() >= 0 and grid.states.max() <= 19
    assert np.all(np.abs(grid.angle_error_deg) <= ROBOT.step_deg / 2 + 1e-9)
    np.testing.assert_allclose(grid.angles_deg, ROBOT.states_to_angles(grid.states))
    np.testing.assert_allclose(grid.foot_error_mm,
                               np.linalg.norm(feet(ROBOT, grid.angles_deg) - feet(ROBOT, angles), axis=-1), atol=1e-9)


def test_snapping_a_grid_pose_costs_nothing():
    angles = ROBOT.states_to_angles(np.random.default_rng(1).integers(0, 20, (6, 3)))
    grid = snap_to_grid(ROBOT, angles)
    assert np.all(grid.angle_error_deg == 0.0) and np.all(grid.foot_error_mm < 1e-9)


def test_snapping_refuses_unreachable_legs():
    with pytest.raises(InvalidInputError, match="unreachable leg"):
        snap_to_grid(ROBOT, np.full((6, 3), np.nan))
    with pytest.raises(InvalidInputError, match="joint range"):
        snap_to_grid(ROBOT, np.full((6, 3), 50.0))


def test_the_default_body_pose_is_the_neutral_stance():
    np.testing.assert_allclose(body_pose_feet(ROBOT), feet(ROBOT, np.zeros((6, 3))), atol=1e-9)


@pytest.mark.parametrize("pose", [dict(height_mm=125.0), dict(roll_deg=6.0), dict(pitch_deg=-5.0),
                                  dict(yaw_deg=10.0, shift_x_mm=15.0, shift_y_mm=-10.0),
                                  dict(roll_deg=3.0, pitch_deg=4.0, stance_mm=290.0, height_mm=100.0)])
def test_the_static_model_rests_an_exact_body_pose_where_it_was_asked(pose):
    angles = inverse_kinematics(ROBOT, body_pose_feet(ROBOT, **pose)).require()
    rest = hexlab.static_pose(ROBOT, angles)
    assert int(rest.support.sum()) == 6 and bool(rest.stable)
    height = pose.get("height_mm", 110.40)
    np.testing.assert_allclose(float(rest.height_mm), height, atol=0.01)
    tilt = np.rad2deg(np.arccos(np.cos(np.deg2rad(pose.get("roll_deg", 0.0))) *
                                np.cos(np.deg2rad(pose.get("pitch_deg", 0.0)))))
    np.testing.assert_allclose(float(rest.tilt_deg), tilt, atol=1e-6)


def test_roll_raises_the_left_side_and_pitch_the_nose():
    for kw, direction in ((dict(roll_deg=5.0), 90.0), (dict(pitch_deg=5.0), 0.0)):
        angles = inverse_kinematics(ROBOT, body_pose_feet(ROBOT, **kw)).require()
        rest = hexlab.static_pose(ROBOT, angles)
        np.testing.assert_allclose(float(rest.tilt_direction_deg), direction, atol=1e-6)
