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


def test_the_trajectory_carries_the_static_models_chosen_triangle():
    for gait in (hexlab.load_preset("tripod"), hexlab.load_preset("wave"), hexlab.Gait.random(np.random.default_rng(5))):
        t = hexlab.simulate(ROBOT, gait, cycles=2).trajectory
        pose = hexlab.static_pose(ROBOT, ROBOT.states_to_angles(t.states))
        assert t.triangle.shape == (len(t), 3)
        chosen = t.triangle[:, 0] >= 0
        np.testing.assert_array_equal(t.triangle[chosen], pose.triangle[chosen])
        assert np.all(np.take_along_axis(t.support, np.where(chosen[:, None], t.triangle, 0), 1)[chosen])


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
    few = hexlab.evaluate_gaits(ROBOT, states[:2])  # walked on the calling thread
    for key, value in batch.to_dict().items():
        assert value == again.to_dict()[key]
        assert value[:5] == one.to_dict()[key] and value[:2] == few.to_dict()[key]  # bit for bit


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
                        slide_mm=one(0), steps=one(6), increments=one(30), unstable_fraction=one(0))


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


# ---------------------------------------------------------------- motion rule and slide


def rotated_60(states: np.ndarray) -> np.ndarray:
    """The gait turned 60 deg counter-clockwise: each leg does what the leg 60 deg clockwise of it did.

    Counter-clockwise from straight ahead the legs are FL, ML, RL, RR, MR, FR
    (3, 4, 5, 2, 1, 0), 60 deg apart, so FL takes FR's row, ML takes FL's, ...
    """
    legs = states.reshape(6, 3, 9)
    out = np.empty_like(legs)
    ring = [0, 3, 4, 5, 2, 1]  # FR -> FL -> ML -> RL -> RR -> MR -> FR
    for i, leg in enumerate(ring):
        out[ring[(i + 1) % 6]] = legs[leg]
    return out.reshape(18, 9)


def test_motion_rule_is_validated_with_the_valid_names():
    for bad in ("Paper", "kabsch", 1, None):
        with pytest.raises(hexlab.InvalidInputError, match=r"motion_rule must be one of 'paper', 'rigid'"):
            hexlab.evaluate_gaits(ROBOT, hexlab.Gait.standing().states, motion_rule=bad)
        with pytest.raises(hexlab.InvalidInputError, match="motion_rule"):
            hexlab.simulate(ROBOT, hexlab.Gait.standing(), motion_rule=bad)


def test_the_paper_rule_is_the_default_and_unchanged():
    states = np.random.default_rng(31).integers(0, 20, size=(30, 18, 9))
    default = hexlab.evaluate_gaits(ROBOT, states)
    paper = hexlab.evaluate_gaits(ROBOT, states, motion_rule="paper")
    assert default.to_dict() == paper.to_dict()
    # golden: the tripod's numbers of docs/model.md, as before the rule became a parameter
    s = hexlab.simulate(ROBOT, hexlab.load_preset("tripod")).summary
    assert (round(float(s.rho_mm[0]), 1), round(float(s.direction_deg[0]), 1)) == (78.8, -0.9)


def test_rigid_fit_of_the_reference_is_the_least_squares_rigid_motion():
    rng = np.random.default_rng(4)
    for n in (2, 3, 4, 6):
        a = rng.normal(0, 200, size=(n, 2))
        b = a @ reference._rot(rng.uniform(-0.3, 0.3)).T + rng.normal(0, 20, size=2) + rng.normal(0, 5, size=(n, 2))
        angle, t = reference.rigid_fit(a, b)

        def cost(theta):
            r = reference._rot(theta)
            best_t = a.mean(axis=0) - r @ b.mean(axis=0)  # optimal for any rotation
            return float(np.sum((b @ r.T + best_t - a) ** 2))

        grid = np.linspace(-math.pi, math.pi, 200_001)
        brute = grid[np.argmin([cost(g) for g in grid[::100]]) * 100]
        fine = np.linspace(brute - 1e-2, brute + 1e-2, 20_001)
        brute = fine[np.argmin([cost(g) for g in fine])]
        assert angle == pytest.approx(brute, abs=2e-6)
        assert cost(angle) <= cost(brute) + 1e-9
        np.testing.assert_allclose(t, a.mean(axis=0) - reference._rot(angle) @ b.mean(axis=0), atol=1e-9)


@pytest.mark.parametrize("rule", ["paper", "rigid"])
def test_fast_path_matches_the_reference_for_each_motion_rule(rule):
    rng = np.random.default_rng(77)
    states = np.concatenate([rng.integers(0, 20, size=(10, 18, 9)),
                             np.stack([hexlab.load_preset(n).states for n in ("tripod", "wave")])])
    fast = hexlab.evaluate_gaits(ROBOT, states, motion_rule=rule)
    for i in range(len(states)):
        ref = reference.cycle_summary(ROBOT, states[i], motion_rule=rule)
        for key in ("dx_mm", "dy_mm", "heading_change_deg", "height_mean_mm", "height_std_mm", "slide_mm"):
            assert getattr(fast, key)[i] == pytest.approx(ref[key], abs=1e-6), (key, i)
        assert fast.steps[i] == ref["steps"] and fast.increments[i] == ref["increments"]


def test_the_rules_differ_on_random_gaits_and_agree_on_a_pure_translation():
    states = np.random.default_rng(5).integers(0, 20, size=(20, 18, 9))
    paper = hexlab.evaluate_gaits(ROBOT, states, motion_rule="paper")
    rigid = hexlab.evaluate_gaits(ROBOT, states, motion_rule="rigid")
    assert np.max(np.abs(paper.heading_change_deg - rigid.heading_change_deg)) > 0.1
    assert np.all(rigid.slide_mm >= 0.0) and np.all(np.isfinite(rigid.slide_mm))
    assert np.median(rigid.slide_mm / np.maximum(paper.slide_mm, 1e-9)) < 1.0
    # the same gaits, same steps and heights: the rule only moves the body
    np.testing.assert_array_equal(paper.steps, rigid.steps)
    np.testing.assert_array_equal(paper.height_mean_mm, rigid.height_mean_mm)


def test_slide_is_the_world_displacement_of_the_feet_supporting_in_both_poses():
    for rule in ("paper", "rigid"):
        sim = hexlab.simulate(ROBOT, hexlab.Gait.random(np.random.default_rng(9)), cycles=2, motion_rule=rule)
        t = sim.trajectory
        total = 0.0
        for k in range(t.cycle_start, t.cycle_start + t.increments_per_cycle):
            common = t.support[k] & t.support[k + 1]
            total += np.linalg.norm(t.points[k + 1, common, 3, :2] - t.points[k, common, 3, :2], axis=-1).sum()
        assert sim.summary.slide_mm[0] == pytest.approx(total, abs=1e-9)


def test_the_rigid_rule_minimises_each_increments_squared_slide():
    gait = hexlab.Gait.random(np.random.default_rng(12))
    walks = [hexlab.simulate(ROBOT, gait, motion_rule=rule).trajectory for rule in ("paper", "rigid")]
    np.testing.assert_array_equal(walks[0].support, walks[1].support)
    squares = []
    for t in walks:
        common = t.support[:-1] & t.support[1:]
        step = np.sum((t.points[1:, :, 3, :2] - t.points[:-1, :, 3, :2]) ** 2, axis=-1)
        squares.append(np.where(common, step, 0.0).sum(axis=1))
    assert np.all(squares[1] <= squares[0] + 1e-9)
    assert np.sum(squares[1]) < np.sum(squares[0])


@pytest.mark.parametrize("name,low,high", [("tripod", 380.0, 395.0), ("ripple", 375.0, 390.0), ("wave", 375.0, 390.0)])
def test_preset_slide_under_the_paper_rule_is_docs_measurement(name, low, high):
    paper = hexlab.simulate(ROBOT, hexlab.load_preset(name)).summary
    rigid = hexlab.simulate(ROBOT, hexlab.load_preset(name), motion_rule="rigid").summary
    assert low < paper.slide_mm[0] < high  # docs/model.md: 383-389 mm per cycle
    assert rigid.rho_mm[0] == pytest.approx(paper.rho_mm[0], rel=0.01)  # the presets agree (issue 10)


def test_standing_and_summaries_built_by_hand_report_slide():
    s = hexlab.simulate(ROBOT, hexlab.Gait.standing(), motion_rule="rigid").summary
    assert s.slide_mm[0] == 0.0
    assert "slide_mm" in s.to_dict() and len(CycleSummary.concatenate([s, s]).slide_mm) == 2


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["paper", "rigid"]))
def test_a_mirrored_gait_moves_mirrored_under_each_rule(seed, rule):
    # Random gaits from a drawn seed, not shrunk LUTs: a pose balanced on a knife edge
    # across the forward axis is genuinely ambiguous (docs/model.md).
    rng = np.random.default_rng(seed)
    gaits = [hexlab.Gait(rng.integers(1, 20, size=(18, 9))) for _ in range(8)]
    a = hexlab.evaluate_gaits(ROBOT, np.stack([g.states for g in gaits]), motion_rule=rule)
    b = hexlab.evaluate_gaits(ROBOT, np.stack([g.mirrored().states for g in gaits]), motion_rule=rule)
    np.testing.assert_allclose(b.dx_mm, -a.dx_mm, atol=1e-6)
    np.testing.assert_allclose(b.dy_mm, a.dy_mm, atol=1e-6)
    np.testing.assert_allclose(b.heading_change_deg, -a.heading_change_deg, atol=1e-6)
    np.testing.assert_allclose(b.slide_mm, a.slide_mm, atol=1e-6)
    np.testing.assert_array_equal(b.steps, a.steps)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["paper", "rigid"]))
def test_a_gait_turned_60_degrees_walks_turned_60_degrees(seed, rule):
    rng = np.random.default_rng(seed)
    states = rng.integers(0, 20, size=(8, 18, 9))
    a = hexlab.evaluate_gaits(ROBOT, states, motion_rule=rule)
    b = hexlab.evaluate_gaits(ROBOT, np.stack([rotated_60(s) for s in states]), motion_rule=rule)
    c, s = math.cos(math.pi / 3), math.sin(math.pi / 3)
    np.testing.assert_allclose(b.dx_mm, c * a.dx_mm - s * a.dy_mm, atol=1e-6)
    np.testing.assert_allclose(b.dy_mm, s * a.dx_mm + c * a.dy_mm, atol=1e-6)
    np.testing.assert_allclose(b.heading_change_deg, a.heading_change_deg, atol=1e-6)
    np.testing.assert_allclose(b.slide_mm, a.slide_mm, atol=1e-6)
    np.testing.assert_array_equal(b.steps, a.steps)
