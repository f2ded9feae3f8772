"""The static model (paper §2.1): golden poses, invariants, and the slow reference."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import hexlab
from hexlab.static import CONTACT_TOL_MM

import reference

ROBOT = hexlab.default_robot()
GRID_ANGLES = arrays(np.int64, (18,), elements=st.integers(0, 19)).map(ROBOT.states_to_angles)
ANY_ANGLES = arrays(np.float64, (18,), elements=st.floats(-180, 180, allow_nan=False))


def test_neutral_pose_stands_level_on_six_feet_at_11_cm():
    pose = hexlab.static_pose(ROBOT, np.zeros((6, 3)))
    # femur up 45 deg, tibia 45 deg down: feet 57 sin45 - 141 sin45 = -59.397 mm below the joints
    assert pose.height_mm == pytest.approx(51.0 + (141.0 - 57.0) * math.sin(math.pi / 4))
    assert pose.height_mm == pytest.approx(110.4, abs=0.01)
    assert pose.tilt_deg == 0.0 and pose.stable
    assert pose.support.all()
    feet = pose.points[:, 3]
    np.testing.assert_allclose(feet[:, 2], 0.0, atol=1e-9)
    np.testing.assert_allclose(np.hypot(feet[:, 0], feet[:, 1]), 138 + 29 + (57 + 141) * math.cos(math.pi / 4))
    # leg order FR, MR, RR, FL, ML, RL: the MR foot points along +x, the ML foot along -x
    np.testing.assert_allclose(feet[1, :2], [307.0071, 0.0], atol=1e-3)
    np.testing.assert_allclose(feet[4, :2], [-307.0071, 0.0], atol=1e-3)


def test_lifting_one_leg_keeps_the_body_level_on_five_feet():
    angles = np.zeros((6, 3))
    angles[0, 1] = 18.0  # FR hip up 4 states
    pose = hexlab.static_pose(ROBOT, angles)
    assert pose.support.tolist() == [False, True, True, True, True, True]
    assert pose.tilt_deg == pytest.approx(0.0, abs=1e-9)
    assert pose.points[0, 3, 2] > 40.0  # the foot is in the air


def test_lowering_the_right_legs_tilts_the_robot_onto_a_tripod_by_hand():
    angles = np.zeros((6, 3))
    angles[:3, 1] = -18.0  # FR, MR, RR hips down 4 states: femur at 27 deg
    pose = hexlab.static_pose(ROBOT, angles)
    e1, e2 = math.radians(27), math.radians(27 - 90)
    r_low = 138 + 29 + 57 * math.cos(e1) + 141 * math.cos(e2)  # 281.80 mm
    z_low = 57 * math.sin(e1) + 141 * math.sin(e2)  # -99.75 mm
    r0, z0 = 167 + 198 * math.cos(math.pi / 4), (57 - 141) * math.sin(math.pi / 4)  # neutral foot
    # FR and RR (x = r_low/2) and ML (x = -r0) carry the robot; MR, FL and RL are lifted off
    assert pose.support.tolist() == [True, False, True, False, True, False]
    assert sorted(pose.triangle.tolist()) == [0, 2, 4]
    assert pose.tilt_deg == pytest.approx(math.degrees(math.atan2(z0 - z_low, r0 + r_low / 2)), abs=1e-9)
    assert pose.tilt_deg == pytest.approx(5.149, abs=1e-3)
    assert pose.tilt_direction_deg == pytest.approx(-90.0)  # the right side, on longer legs, is raised
    assert pose.stable


def test_single_pose_and_batch_shapes():
    one = hexlab.static_pose(ROBOT, np.zeros(18))
    assert one.points.shape == (6, 4, 3) and one.support.shape == (6,) and one.height_mm.shape == ()
    batch = hexlab.static_pose(ROBOT, np.zeros((4, 5, 6, 3)))
    assert batch.points.shape == (4, 5, 6, 4, 3) and batch.tilt_deg.shape == (4, 5)
    with pytest.raises(hexlab.InvalidInputError, match=r"shape \(\.\.\., 6, 3\) or \(\.\.\., 18\)"):
        hexlab.static_pose(ROBOT, np.zeros((6, 4)))
    with pytest.raises(hexlab.InvalidInputError, match="finite"):
        hexlab.static_pose(ROBOT, np.full(18, np.nan))


def _check_invariants(pose, angles):
    feet = pose.points[:, 3]
    assert np.all(np.isfinite(pose.points)) and np.isfinite(pose.height_mm)
    # every foot at or above the ground, at least three on it
    assert feet[:, 2].min() >= -CONTACT_TOL_MM
    assert pose.support.sum() >= 3
    assert np.all(pose.support[list(pose.triangle)])
    np.testing.assert_array_equal(pose.support, np.abs(feet[:, 2]) <= CONTACT_TOL_MM)
    # a rigid motion of the body-frame pose: all pairwise distances kept
    flat_b = pose.body_points.reshape(-1, 3)
    flat_g = pose.points.reshape(-1, 3)
    db = np.linalg.norm(flat_b[:, None] - flat_b[None], axis=-1)
    dg = np.linalg.norm(flat_g[:, None] - flat_g[None], axis=-1)
    np.testing.assert_allclose(dg, db, atol=1e-8)
    # the centre of mass (body origin) sits above the ground origin at height - base
    assert pose.height_mm - ROBOT.base_height_mm == pytest.approx(float(np.linalg.norm(pose.normal) * -(pose.body_points[pose.triangle[0], 3] @ pose.normal)), abs=1e-9)
    if pose.stable:
        a, b, c = feet[list(pose.triangle), :2]
        u, v, w = reference._barycentric(np.zeros(2), a, b, c)
        assert min(u, v, w) >= -1e-7  # eq. 3 in the ground frame


@settings(max_examples=300, deadline=None)
@given(GRID_ANGLES)
def test_invariants_on_the_lut_grid(angles):
    _check_invariants(hexlab.static_pose(ROBOT, angles), angles)


@settings(max_examples=200, deadline=None)
@given(ANY_ANGLES)
def test_any_angles_never_raise_or_give_nan(angles):
    pose = hexlab.static_pose(ROBOT, angles)
    assert np.all(np.isfinite(pose.points)) and pose.support.sum() >= 1
    assert np.isfinite(pose.tilt_deg) and np.isfinite(pose.height_mm)


def test_a_pose_that_would_tip_over_is_flagged_and_finite():
    # found by searching 400,000 random grid poses (4 had no triangle holding the centre)
    tipping = np.array([[5, 19, 9], [14, 17, 12], [17, 10, 18], [9, 19, 15], [10, 14, 13], [5, 18, 7]])
    batch = hexlab.static_pose(ROBOT, ROBOT.states_to_angles(np.stack([tipping, np.full((6, 3), 10)])))
    assert batch.stable.tolist() == [False, True]
    assert np.all(np.isfinite(batch.points)) and batch.support[0].sum() >= 3
    assert batch.points[0, :, 3, 2].min() >= -CONTACT_TOL_MM  # the fallback plane is still under every foot
    ref = reference.static_pose(ROBOT, ROBOT.states_to_angles(tipping))
    assert not ref["stable"]
    np.testing.assert_allclose(batch.points[0], ref["points"], atol=1e-7)


def test_fast_path_matches_the_reference_on_random_poses():
    rng = np.random.default_rng(7)
    angles = ROBOT.states_to_angles(rng.integers(0, 20, size=(300, 18)))
    fast = hexlab.static_pose(ROBOT, angles)
    for i in range(len(angles)):
        ref = reference.static_pose(ROBOT, angles[i])
        np.testing.assert_allclose(fast.body_points[i], ref["body"], atol=1e-9)
        np.testing.assert_allclose(fast.points[i], ref["points"], atol=1e-7)
        np.testing.assert_array_equal(fast.support[i], ref["support"])
        assert fast.stable[i] == ref["stable"]
        assert fast.tilt_deg[i] == pytest.approx(ref["tilt_deg"], abs=1e-9)
        assert fast.height_mm[i] == pytest.approx(ref["height_mm"], abs=1e-9)


def test_the_mirror_pose_is_the_mirror_image():
    rng = np.random.default_rng(3)
    states = rng.integers(1, 20, size=(100, 6, 3))
    mirror = states[:, [3, 4, 5, 0, 1, 2]].copy()
    mirror[:, :, 0] = 20 - mirror[:, :, 0]
    a = hexlab.static_pose(ROBOT, ROBOT.states_to_angles(states))
    b = hexlab.static_pose(ROBOT, ROBOT.states_to_angles(mirror))
    flip = np.array([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(b.points, a.points[:, [3, 4, 5, 0, 1, 2]] * flip, atol=1e-7)
    np.testing.assert_allclose(b.tilt_deg, a.tilt_deg, atol=1e-9)
    np.testing.assert_allclose(b.height_mm, a.height_mm, atol=1e-9)


def test_leg_points_follow_eq_1_and_2():
    angles = np.zeros((6, 3))
    angles[1, 0] = 45.0  # MR pelvis 45 deg counter-clockwise
    points = hexlab.leg_points(ROBOT, angles)
    pelvis, hip = points[1, 0], points[1, 1]
    np.testing.assert_allclose(pelvis, [138.0, 0.0, 0.0], atol=1e-12)  # eq. 1: delta = 0 for MR
    np.testing.assert_allclose(hip, [138 + 29 * math.cos(math.pi / 4), 29 * math.sin(math.pi / 4), 0.0])  # eq. 2
    lengths = [np.linalg.norm(points[:, i + 1] - points[:, i], axis=-1) for i in range(3)]
    for length, expected in zip(lengths, (29.0, 57.0, 141.0)):
        np.testing.assert_allclose(length, expected)


@pytest.mark.parametrize("damage", ["intact", "short_tibia:ML:0.5", "stuck:FL_hip:0", "leg_removed:FR"])
def test_the_per_leg_tables_give_the_forward_kinematics_feet_bit_for_bit(damage):
    from numba import njit

    from hexlab.damage import damaged
    from hexlab.kinematics import leg_points_kernel, leg_tables, table_foot

    @njit
    def looked_up(tables, states, out):
        for b in range(states.shape[0]):
            for leg in range(6):
                table_foot(tables, states[b], leg, out[b])

    @njit
    def computed(rad, geom, out):
        for b in range(rad.shape[0]):
            leg_points_kernel(rad[b], geom, out[b])

    robot = damaged(ROBOT, damage)
    tables = leg_tables(robot)
    assert [t.shape for t in tables] == [(6, 20, 4), (6, 20, 2), (6, 20, 20, 2)]
    assert leg_tables(robot) is tables  # built once per robot
    grid = np.array(np.meshgrid(*[np.arange(20)] * 3, indexing="ij")).reshape(3, -1).T  # every state triple
    states = np.ascontiguousarray(np.tile(grid, (1, 6)))  # (8000, 18): each leg at every triple
    rad = math.radians(robot.step_deg) * (states - robot.zero_state)  # the walk's angles
    body = np.empty((states.shape[0], 6, 4, 3))
    computed(np.ascontiguousarray(rad, dtype=np.float64), robot.kernel_params, body)
    feet = np.empty((states.shape[0], 6, 3))
    looked_up(tables, states, feet)
    np.testing.assert_array_equal(feet, body[:, :, 3])


def test_small_batches_on_the_calling_thread_equal_the_parallel_batch():
    from hexlab.static import SERIAL_BELOW_POSES

    angles = ROBOT.states_to_angles(np.random.default_rng(2).integers(0, 20, size=(SERIAL_BELOW_POSES + 5, 18)))
    batch = hexlab.static_pose(ROBOT, angles)
    for k in (1, 7):
        small = hexlab.static_pose(ROBOT, angles[:k])
        np.testing.assert_array_equal(small.points, batch.points[:k])
        np.testing.assert_array_equal(small.height_mm, batch.height_mm[:k])


def _choose_support_in_order(feet):
    """The oracle for both support searches: rule 4 over all 20 candidates in list order, one at a time."""
    from hexlab.static import _KEY_TOL, _TIE_TOL, _TRIANGLES, BARY_TOL, _candidate

    best, best_key, best_depth, best_ahead, chosen = -1, 0.0, 0.0, 0.0, None
    fall, fall_depth, fallback = -1, -1e300, None
    for t, (i, j, k) in enumerate(_TRIANGLES):
        ok, nx, ny, nz, c, depth = _candidate(feet, i, j, k)
        if not ok:
            continue
        if depth >= -BARY_TOL:
            key, ahead = feet[i, 2] + feet[j, 2] + feet[k, 2], feet[i, 1] + feet[j, 1] + feet[k, 1]
            better = best < 0 or key < best_key - _KEY_TOL
            if not better and key <= best_key + _KEY_TOL:
                better = depth > best_depth + _TIE_TOL or (depth >= best_depth - _TIE_TOL
                                                           and ahead > best_ahead + _KEY_TOL)
            if better:
                best, best_key, best_depth, best_ahead, chosen = t, key, depth, ahead, (nx, ny, nz, c)
        elif depth > fall_depth:
            fall, fall_depth, fallback = t, depth, (nx, ny, nz, c)
    if best >= 0:
        return (best, *chosen, True)
    if fall >= 0:
        return (fall, *fallback, False)
    return (-1, 0.0, 0.0, 1.0, feet[int(np.argmin(feet[:, 2])), 2], False)


def _hard_feet(rng):
    """Feet that stress rule 4: the walk's grid poses, any angles, and many (near-)ties of the key."""
    grid = hexlab.static_pose(ROBOT, ROBOT.states_to_angles(rng.integers(0, 20, size=(400, 18)))).body_points[:, :, 3]
    few = hexlab.static_pose(ROBOT, ROBOT.states_to_angles(rng.choice([8, 10, 12], size=(400, 18)))).body_points[:, :, 3]
    wild = hexlab.static_pose(ROBOT, rng.uniform(-180, 180, size=(400, 18))).body_points[:, :, 3]
    steps = rng.normal(size=(400, 6, 3)) * 100.0
    steps[:, :, 2] = np.round(steps[:, :, 2] / 50.0) * 50.0  # keys tie exactly
    near = steps.copy()
    near[:, :, 2] += rng.choice([0.0, 0.5e-6, 1e-6, 1.5e-6, 2e-6, 3e-6], size=(400, 6))  # ties near the tolerance
    flat = np.zeros((20, 6, 3))
    flat[10:, :, 0] = rng.normal(size=(10, 6))  # no admissible plane at all
    return np.concatenate([grid, few, wild, steps, near, flat])


def test_both_support_searches_are_the_in_order_rule_bit_for_bit_whatever_the_hint():
    from hexlab.static import choose_support, choose_support_all, support_work

    rng = np.random.default_rng(11)
    feet_batch = _hard_feet(rng)
    hints = rng.integers(-1, 20, size=len(feet_batch))
    work = support_work()
    kinds = set()
    for feet, hint in zip(feet_batch, hints):
        feet = np.ascontiguousarray(feet)
        want = _choose_support_in_order(feet)
        for got in [choose_support(feet, h) for h in (-1, int(hint), want[0])] + [choose_support_all(feet, work)]:
            assert got[0] == want[0] and got[5] == want[5]
            assert np.array_equal(np.array(got[1:5]).view(np.int64), np.array(want[1:5]).view(np.int64))
        kinds.add("level" if want[0] < 0 else "stable" if want[5] else "tipping")
    assert kinds == {"level", "stable", "tipping"}  # every branch of rules 4-5 was exercised


def test_the_candidates_keys_are_in_the_triangles_order_bit_for_bit():
    from numba import njit

    from hexlab.static import _TRIANGLES, _keys

    keys = njit(lambda feet: _keys(feet))
    for feet in np.random.default_rng(14).normal(size=(50, 6, 3)) * 100.0:
        want = [feet[i, 2] + feet[j, 2] + feet[k, 2] for i, j, k in _TRIANGLES]
        assert np.array_equal(np.array(keys(feet)).view(np.int64), np.array(want).view(np.int64))
