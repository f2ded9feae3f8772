"""Damaged robots (hexlab.damage): the modifier, its parser, and what each damage does to the model."""

from __future__ import annotations

import numpy as np
import pytest

import hexlab
from hexlab.damage import COMPARED_DAMAGES, INTACT, Damage, DamagedRobot, damaged, parse_damage
from hexlab.errors import InvalidInputError
from hexlab.illumination import duty_factors

ROBOT = hexlab.default_robot()
GAITS = np.random.default_rng(3).integers(0, 20, (200, 18, 9))


def test_a_damage_of_factors_one_walks_exactly_like_the_intact_robot():
    # the kernel's damaged branch with nothing broken gives the same bits as the intact robot
    same = DamagedRobot(**{k: getattr(ROBOT, k) for k in ROBOT.__dataclass_fields__}, damage=Damage(spec="none"))
    assert same.kernel_params.shape == (55,)
    a, b = hexlab.evaluate_gaits(ROBOT, GAITS), hexlab.evaluate_gaits(same, GAITS)
    for name in ("dx_mm", "dy_mm", "heading_change_deg", "height_std_mm", "steps"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert damaged(ROBOT, "intact") is ROBOT and damaged(same, INTACT) == ROBOT


def test_a_removed_leg_leaves_a_stump():
    robot = damaged(ROBOT, "leg_removed:FR")
    presets = np.stack([hexlab.load_preset(n).states for n in ("tripod", "ripple", "wave", "stand")])
    assert np.all(duty_factors(robot, presets)[:, 0] == 0.0)  # level walking: the stump never touches
    # random gaits tilt the body a lot; then the stump at the body's rim may touch, but far less than a foot
    assert duty_factors(robot, GAITS)[:, 0].mean() < 0.5 * duty_factors(ROBOT, GAITS)[:, 0].mean()
    points = hexlab.leg_points(robot, np.zeros(18))
    np.testing.assert_allclose(points[0, 3], points[0, 1])  # the FR leg ends at its hip
    np.testing.assert_allclose(points[1:], hexlab.leg_points(ROBOT, np.zeros(18))[1:])  # others unchanged


def test_a_short_tibia_is_shorter():
    robot = damaged(ROBOT, "short_tibia:ML:0.5")
    angles = np.random.default_rng(0).uniform(-40, 40, (50, 18))
    pts, ref = hexlab.leg_points(robot, angles), hexlab.leg_points(ROBOT, angles)
    np.testing.assert_allclose(np.linalg.norm(pts[:, 4, 3] - pts[:, 4, 2], axis=-1), 0.5 * ROBOT.tibia_mm)
    np.testing.assert_allclose(np.delete(pts, 4, axis=1), np.delete(ref, 4, axis=1))


def test_a_stuck_servo_ignores_its_command():
    robot = damaged(ROBOT, "stuck:FL_hip:0")
    angles = np.random.default_rng(1).uniform(-40, 40, (50, 18))
    held = angles.copy()
    held[:, 3 * 3 + 1] = ROBOT.step_deg * (0 - ROBOT.zero_state)  # FL hip at state 0 = -45 deg
    np.testing.assert_allclose(hexlab.leg_points(robot, angles), hexlab.leg_points(ROBOT, held))
    # the timing is the commanded one: increments per cycle do not change
    np.testing.assert_array_equal(hexlab.evaluate_gaits(robot, GAITS).increments,
                                  hexlab.evaluate_gaits(ROBOT, GAITS).increments)


def test_damages_combine_and_are_recorded():
    d = parse_damage("leg_removed:FR + stuck:ML_knee:12")
    assert d.femur_scale[0] == 0.0 and d.stuck_state[3 * 4 + 2] == 12
    robot = damaged(ROBOT, d)
    assert robot.to_dict()["damage"]["spec"] == "leg_removed:FR + stuck:ML_knee:12"
    assert robot.intact == ROBOT
    for spec in COMPARED_DAMAGES:
        assert not parse_damage(spec).is_intact


def test_every_compared_damage_changes_the_walk():
    base = hexlab.evaluate_gaits(ROBOT, GAITS)
    for spec in COMPARED_DAMAGES:
        s = hexlab.evaluate_gaits(damaged(ROBOT, spec), GAITS)
        assert not np.allclose(s.dx_mm, base.dx_mm), spec


@pytest.mark.parametrize("spec, message", [
    ("broken:FR", "unknown kind 'broken'"),
    ("leg_removed:XX", "unknown leg 'XX'; legs are FR, MR, RR, FL, ML, RL"),
    ("leg_removed", "expected leg_removed:LEG"),
    ("short_tibia:FR:1.5", r"FRACTION must be a number in \(0, 1\), got '1.5'"),
    ("short_tibia:FR:x", "FRACTION must be a number"),
    ("stuck:FR_elbow:3", "unknown joint 'elbow'"),
    ("stuck:FR_hip:20", r"STATE must be an integer in 0..19, got '20'"),
    ("", "non-empty"),
])
def test_bad_specs_say_what_is_wrong(spec, message):
    with pytest.raises(InvalidInputError, match=message):
        parse_damage(spec)
