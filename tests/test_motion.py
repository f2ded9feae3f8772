"""The dynamic model (paper §2.2): increments, movement, heading, height, cycles and eq. 16."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import hexlab
from hexlab.summary import CycleSummary

import reference

ROBOT = hexlab.default_robot()
LUTS = arrays(np.int64, (18, 9), elements=st.integers(0, 19))


def cycle_frame_positions(sim):
    """Positions at the end of each cycle, in the frame of the first cycle's start."""
    t = sim.trajectory
    c0 = t.cycle_start
    ends = t.cycle_ends()
    h = math.radians(t.heading_deg[c0])
    ex, ey = t.x_mm[ends] - t.x_mm[c0], t.y_mm[ends] - t.y_mm[c0]
    return np.stack([math.cos(h) * ex + math.sin(h) * ey, -math.sin(h) * ex + math.cos(h) * ey], axis=-1)


@pytest.mark.parametrize("name", ["tripod", "ripple", "wave"])
def test_preset_gaits_walk_forward_on_six_steps(name):
    s = hexlab.simulate(ROBOT, hexlab.load_preset(name)).summary
    assert s.dy_mm[0] > 50.0
    assert abs(s.direction_deg[0]) < 2.0
    assert abs(s.heading_change_deg[0]) < 0.01
    assert s.steps[0] == 6  # each foot lifts once per cycle: the alpha of eq. 18
    assert s.height_std_mm[0] == pytest.approx(0.0, abs=1e-6)
    assert s.rho_mm[0] < 130.0  # the mean of the feet's vectors, not their sum (docs/model.md)


def test_standing_gait_does_not_move():
    sim = hexlab.simulate(ROBOT, hexlab.Gait.standing(), cycles=3)
    s = sim.summary
    assert (s.rho_mm[0], s.heading_change_deg[0], s.steps[0], s.increments[0]) == (0.0, 0.0, 0, 0)
    assert s.height_mean_mm[0] == pytest.approx(110.397, abs=1e-3)
    assert len(sim.trajectory) == 1


def test_increment_routine_moves_every_servo_at_most_one_state():
    rng = np.random.default_rng(11)
    gait = hexlab.Gait.random(rng)
    sim = hexlab.simulate(ROBOT, gait, cycles=2)
    t = sim.trajectory
    steps = np.abs(np.diff(t.states, axis=0))
    assert steps.max() == 1 and np.all(steps.sum(axis=1) >= 1)
    np.testing.assert_array_equal(t.states[0], 10)  # starts at neutral: all servos 0 deg
    start = np.full(18, 10)
    lead = np.abs(gait.states[:, 0] - start).max()
    per_cycle = sum(np.abs(gait.states[:, (j + 1) % 9] - gait.states[:, j]).max() for j in range(9))
    assert (t.cycle_start, t.increments_per_cycle, len(t)) == (lead, per_cycle, 1 + lead + 2 * per_cycle)
    np.testing.assert_array_equal(t.states[t.cycle_start], gait.states[:, 0])
    np.testing.assert_array_equal(t.states[t.cycle_ends()], np.stack([gait.states[:, 0]] * 2))
    # every LUT position is visited in order
    visited = [i for i in range(len(t)) if any(np.array_equal(t.states[i], gait.states[:, j]) for j in range(9))]
    assert len(visited) >= 9


def test_heights_and_support_are_the_static_model_of_each_increment():
    sim = hexlab.simulate(ROBOT, hexlab.Gait.random(np.random.default_rng(5)))
    t = sim.trajectory
    pose = hexlab.static_pose(ROBOT, ROBOT.states_to_angles(t.states))
    np.testing.assert_allclose(t.height_mm, pose.height_mm)  # eq. 12
    np.testing.assert_array_equal(t.support, pose.support)
    np.testing.assert_allclose(t.tilt_deg, pose.tilt_deg, atol=1e-9)
    np.testing.assert_allclose(t.points[:, :, :, 2], pose.points[:, :, :, 2], atol=1e-9)


def test_supporting_feet_stay_planted_on_average_in_the_world():
    t = hexlab.simulate(ROBOT, hexlab.load_preset("tripod"), cycles=2).trajectory
    moved = 0
    for k in range(len(t) - 1):
        common = t.support[k] & t.support[k + 1]
        step = np.hypot(t.x_mm[k + 1] - t.x_mm[k], t.y_mm[k + 1] - t.y_mm[k])
        if step > 0:
            moved += 1
            feet = t.points[k + 1, common, 3, :2] - t.points[k, common, 3, :2]
            np.testing.assert_allclose(feet.mean(axis=0), 0.0, atol=1e-9)  # step 6: fed back
    assert moved > 10


def test_one_moving_foot_slips_and_the_body_stays_put():
    states = np.full((18, 9), 10)
    states[0, :] = [10, 12, 14, 12, 10, 8, 6, 8, 10]  # only the FR pelvis sweeps, foot on the ground
    s = hexlab.evaluate_gaits(ROBOT, states)
    assert s.rho_mm[0] == 0.0 and s.heading_change_deg[0] == 0.0  # assumption 3
    states[3, :] = [10, 12, 14, 12, 10, 8, 6, 8, 10]  # a second foot moves: the body follows
    moved = hexlab.simulate(ROBOT, hexlab.Gait(states)).trajectory
    assert np.ptp(moved.x_mm) + np.ptp(moved.y_mm) > 1.0


def test_fast_path_matches_the_reference_on_random_gaits():
    rng = np.random.default_rng(2024)
    states = rng.integers(0, 20, size=(12, 18, 9))
    fast = hexlab.evaluate_gaits(ROBOT, states)
    for i in range(len(states)):
        ref = reference.cycle_summary(ROBOT, states[i])
        for key in ("dx_mm", "dy_mm", "heading_change_deg", "height_mean_mm", "height_std_mm"):
            assert getattr(fast, key)[i] == pytest.approx(ref[key], abs=1e-6), key
        assert fast.steps[i] == ref["steps"] and fast.increments[i] == ref["increments"]


def test_batch_equals_one_at_a_time_and_is_deterministic():
    states = np.random.default_rng(8).integers(0, 20, size=(40, 18, 9))
    batch = hexlab.evaluate_gaits(ROBOT, states)
    again = hexlab.evaluate_gaits(ROBOT, states)
    one = CycleSummary.concatenate([hexlab.simulate(ROBOT, hexlab.Gait(s)).summary for s in states[:5]])
    for key, value in batch.to_dict().items():
        assert value == again.to_dict()[key]
        np.testing.assert_allclose(value[:5], one.to_dict()[key], atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(LUTS, st.integers(2, 6))
def test_eq16_extrapolation_equals_walking_the_cycles(states, cycles):
    sim = hexlab.simulate(ROBOT, hexlab.Gait(states), cycles=cycles)
    explicit = cycle_frame_positions(sim)
    predicted = hexlab.extrapolate_path(sim.summary, cycles)[0]
    np.testing.assert_allclose(explicit, predicted, atol=1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_a_mirrored_gait_moves_mirrored(seed):
    # Random (not shrunk) gaits: a pose balanced on a knife edge across the forward
    # axis is genuinely ambiguous and resolved by leg order (docs/model.md).
    rng = np.random.default_rng(seed)
    gaits = [hexlab.Gait(rng.integers(1, 20, size=(18, 9))) for _ in range(50)]
    gaits += [hexlab.load_preset(name) for name in ("tripod", "ripple", "wave")]
    a = hexlab.evaluate_gaits(ROBOT, np.stack([g.states for g in gaits]))
    b = hexlab.evaluate_gaits(ROBOT, np.stack([g.mirrored().states for g in gaits]))
    np.testing.assert_allclose(b.dx_mm, -a.dx_mm, atol=1e-6)
    np.testing.assert_allclose(b.dy_mm, a.dy_mm, atol=1e-6)
    np.testing.assert_allclose(b.heading_change_deg, -a.heading_change_deg, atol=1e-6)
    np.testing.assert_allclose(b.height_std_mm, a.height_std_mm, atol=1e-6)
    np.testing.assert_array_equal(b.steps, a.steps)


def test_cycles_repeat_exactly():
    sim = hexlab.simulate(ROBOT, hexlab.Gait.random(np.random.default_rng(1)), cycles=4)
    t = sim.trajectory
    n = t.increments_per_cycle
    c0 = t.cycle_start
    for c in range(1, 4):
        np.testing.assert_array_equal(t.support[c0 + c * n:c0 + (c + 1) * n], t.support[c0:c0 + n])
        np.testing.assert_allclose(t.height_mm[c0 + c * n:c0 + (c + 1) * n], t.height_mm[c0:c0 + n])
        turn = t.heading_deg[c0 + (c + 1) * n] - t.heading_deg[c0 + c * n]
        assert turn == pytest.approx(sim.summary.heading_change_deg[0], abs=1e-9)


def _summary(dx, dy, heading):
    one = lambda v: np.array([float(v)])
    return CycleSummary(dx_mm=one(dx), dy_mm=one(dy), rho_mm=one(math.hypot(dx, dy)), direction_deg=one(0),
                        heading_change_deg=one(heading), height_mean_mm=one(110), height_std_mm=one(0),
                        steps=one(6), increments=one(30), unstable_fraction=one(0))


def test_eq16_by_hand_and_its_straight_limit():
    straight = hexlab.extrapolate_path(_summary(0.0, 10.0, 0.0), 100)[0]
    np.testing.assert_allclose(straight[-1], [0.0, 1000.0])
    np.testing.assert_allclose(straight[:, 1], 10.0 * np.arange(1, 101))
    # turning 90 deg left per cycle walks a square: back at the start after 4 cycles
    square = hexlab.extrapolate_path(_summary(0.0, 10.0, 90.0), 4)[0]
    np.testing.assert_allclose(square, [[0, 10], [-10, 10], [-10, 0], [0, 0]], atol=1e-12)
    # the limit is continuous: a tiny turn is almost straight
    tiny = hexlab.extrapolate_path(_summary(0.0, 10.0, 1e-7), 100)[0]
    np.testing.assert_allclose(tiny, straight, atol=1e-4)
    with pytest.raises(hexlab.InvalidInputError, match="cycles"):
        hexlab.extrapolate_path(_summary(0.0, 10.0, 0.0), 0)


def test_simulate_rejects_bad_arguments():
    with pytest.raises(hexlab.InvalidInputError, match="cycles"):
        hexlab.simulate(ROBOT, hexlab.Gait.standing(), cycles=0)
    with pytest.raises(hexlab.InvalidInputError, match=r"\(18, 9\)"):
        hexlab.evaluate_gaits(ROBOT, np.zeros((3, 9, 18), dtype=int))
    with pytest.raises(hexlab.InvalidInputError, match="0..19"):
        hexlab.evaluate_gaits(ROBOT, np.full((2, 18, 9), 25))


def test_a_gait_that_holds_one_pose_stands_in_it_after_the_lead_in():
    states = np.full((18, 9), 12)  # every servo at +9 deg in every position
    sim = hexlab.simulate(ROBOT, hexlab.Gait(states), cycles=3)
    s, t = sim.summary, sim.trajectory
    assert (t.cycle_start, t.increments_per_cycle, len(t)) == (2, 0, 3)
    np.testing.assert_array_equal(t.cycle_ends(), [2, 2, 2])
    assert (s.rho_mm[0], s.steps[0], s.increments[0], s.height_std_mm[0]) == (0.0, 0, 0, 0.0)
    held = hexlab.static_pose(ROBOT, ROBOT.states_to_angles(states[:, 0]))
    assert s.height_mean_mm[0] == pytest.approx(float(held.height_mm))
