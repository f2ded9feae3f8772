"""The gait designer: the presets are its joint-space stroke, and its Cartesian gaits walk as asked."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hexlab
from hexlab.designer import (PATTERNS, GaitDesign, design_gait, intended_motion, leg_schedule, pushing_transitions,
                             stance_transitions, sweep_gait)
from hexlab.errors import InvalidInputError
from hexlab.ik import UnreachableError

ROBOT = hexlab.default_robot()
ROOT = Path(__file__).resolve().parent.parent
DIRECTIONS = (0.0, 30.0, 90.0, 135.0, 180.0, -45.0, -90.0)
TURNS = (0.0, 10.0, -20.0)
#: Measured tolerances under the model (docs/designer.md): |direction error| deg, |turn error| deg,
#: lowest distance ratio to the intended chord, for each pattern at its default duty factor.
TOLERANCE = {("tripod", 4 / 9): (8.0, 4.0, 0.75), ("ripple", 6 / 9): (15.0, 7.0, 0.55),
             ("wave", 6 / 9): (15.0, 8.0, 0.55)}


@pytest.mark.parametrize("name", sorted(PATTERNS))
def test_the_presets_are_the_designers_joint_space_stroke(name):
    assert sweep_gait(name) == hexlab.load_preset(name)


def test_generate_py_reproduces_the_committed_presets_byte_for_byte(tmp_path):
    subprocess.run([sys.executable, str(ROOT / "data" / "gaits" / "generate.py"), str(tmp_path)], check=True)
    made = sorted(p.name for p in tmp_path.glob("*.csv"))
    assert made == ["ripple.csv", "stand.csv", "tripod.csv", "wave.csv"]
    for name in made:
        assert (tmp_path / name).read_bytes() == (ROOT / "data" / "gaits" / name).read_bytes(), name


def test_schedule_lifts_each_leg_once_and_tripod_halves_alternate():
    sched = leg_schedule("tripod", 4 / 9)  # (6, 9): 0..4 stance, 5..8 airborne
    s = stance_transitions(4 / 9)
    assert s == 4
    for leg in range(6):
        assert sorted(sched[leg]) == list(range(9))  # every keyframe once a cycle
    air = sched > s
    assert not np.any(air[[0, 2, 4]].any(axis=0) & air[[1, 3, 5]].any(axis=0))
    assert pushing_transitions("tripod", 4 / 9).sum() == 8  # one transition swaps the halves


@pytest.mark.parametrize("duty", [0.0, 0.9, float("nan"), True])
def test_bad_duty_factor_is_named(duty):
    with pytest.raises(InvalidInputError, match="duty_factor"):
        stance_transitions(duty)


@pytest.mark.parametrize("pattern", ["gallop", (0, 1, 2), (0, 1, 2, 3, 4, 9), (0, 1, 2, 3, 4, 0.5)])
def test_bad_patterns_are_named(pattern):
    with pytest.raises(InvalidInputError, match="pattern"):
        GaitDesign(pattern=pattern)


@pytest.mark.parametrize("pattern,duty", sorted(TOLERANCE))
def test_a_designed_gait_walks_the_way_it_was_asked(pattern, duty):
    max_dir, max_turn, min_ratio = TOLERANCE[(pattern, duty)]
    for direction in DIRECTIONS:
        for turn in TURNS:
            made = design_gait(ROBOT, pattern=pattern, duty_factor=duty, direction_deg=direction, turn_deg=turn)
            got = hexlab.simulate(ROBOT, made.gait).summary
            want = intended_motion(made.design)
            miss = (got.direction_deg[0] - want["direction_deg"] + 180.0) % 360.0 - 180.0
            label = f"{pattern} direction {direction} turn {turn}"
            assert abs(miss) <= max_dir, label
            assert abs(got.heading_change_deg[0] - turn) <= max_turn, label
            assert got.rho_mm[0] >= min_ratio * want["rho_mm"], label
            assert got.unstable_fraction[0] == 0.0, label


def test_the_designed_tripod_takes_six_steps_straight_ahead():
    made = design_gait(ROBOT)
    got = hexlab.simulate(ROBOT, made.gait).summary
    assert int(got.steps[0]) == 6
    assert abs(got.direction_deg[0]) < 2.0 and abs(got.heading_change_deg[0]) < 1.0
    # the grid's cost is reported: every snapped foot within 10 mm of its designed place
    assert 0.0 < made.max_foot_error_mm < 10.0
    assert made.grid.states.shape == (9, 6, 3) and made.gait.states.shape == (18, 9)


def test_intended_motion_is_an_arcs_chord():
    want = intended_motion(GaitDesign(turn_deg=0.0))
    assert want["direction_deg"] == 0.0 and want["rho_mm"] == pytest.approx(8 * 60.0 / 4)
    turning = intended_motion(GaitDesign(turn_deg=-20.0))
    assert turning["direction_deg"] == pytest.approx(-20.0 * 7 / 16)
    assert turning["rho_mm"] < 8 * 60.0 / 4


def test_mirrored_requests_give_mirrored_gaits():
    # a pattern whose mirror pairs (FR+FL, ...) share a phase, so the mirror image is the same pattern
    same = dict(pattern=(0, 3, 6, 0, 3, 6), duty_factor=6 / 9)
    left = design_gait(ROBOT, direction_deg=30.0, turn_deg=10.0, **same).gait
    right = design_gait(ROBOT, direction_deg=-30.0, turn_deg=-10.0, **same).gait
    assert left.mirrored() == right


def test_an_unreachable_design_names_the_position_and_leg():
    with pytest.raises(UnreachableError, match=r"position \d: leg (FR|MR|RR|FL|ML|RL): .*outside the joint range"):
        design_gait(ROBOT, stride_mm=200.0)
    with pytest.raises(UnreachableError, match="beyond femur"):
        design_gait(ROBOT, stance_mm=420.0)


def test_the_same_design_gives_the_same_gait():
    a = design_gait(ROBOT, pattern="ripple", duty_factor=6 / 9, stride_mm=50.0, direction_deg=20.0)
    b = design_gait(ROBOT, GaitDesign(pattern="ripple", duty_factor=6 / 9, stride_mm=50.0, direction_deg=20.0))
    assert a.gait == b.gait and np.array_equal(a.feet_mm, b.feet_mm)
