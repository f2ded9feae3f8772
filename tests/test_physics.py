"""MuJoCo cross-check: the generated model is the robot file's geometry, it stands, and the tripod walks.

Headless (no rendering). Run on the default CH3-R stand-in and on a modified robot
(longer femur and tibia, smaller body) so that nothing is tied to the default numbers.
"""

import json
import math
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import hexlab
from hexlab.robot import data_dir, robot_from_dict

mujoco = pytest.importorskip("mujoco")

from hexlab.physics import (  # noqa: E402
    PhysicsOptions,
    build_model,
    compare_physics,
    cycle_summary,
    evaluate_physics,
    foot_slip_mm,
    mjcf,
    mujoco_leg_points,
    simulate_physics,
)


def _modified():
    data = tomllib.loads((data_dir() / "robots" / "ch3r.toml").read_text())
    data["leg"].update(femur_mm=70.0, tibia_mm=170.0)
    data["body"]["radius_mm"] = 120.0
    return robot_from_dict(data, source="long-legs")


ROBOTS = {"default": hexlab.default_robot(), "long_legs": _modified()}


@pytest.fixture(params=sorted(ROBOTS))
def robot(request):
    return ROBOTS[request.param]


def test_generated_model_compiles_with_18_position_servos(robot):
    model = build_model(robot)
    assert model.nu == 18 and model.njnt == 19  # free joint + 18 hinges
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu)]
    assert names == list(hexlab.gait.SERVO_NAMES)  # leg-major, the gait's servo order


def test_link_lengths_are_the_robot_files(robot):
    model = build_model(robot)
    for leg in hexlab.LEG_NAMES:
        for link, length in (("coxa", robot.coxa_mm), ("femur", robot.femur_mm), ("tibia", robot.tibia_mm)):
            gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_{link}")
            assert 2e3 * model.geom_size[gid, 1] == pytest.approx(length, abs=1e-6)  # capsule half-length


def test_forward_kinematics_agree_at_neutral(robot):
    zero = np.zeros(18)
    np.testing.assert_allclose(mujoco_leg_points(robot, zero), hexlab.leg_points(robot, zero), atol=1e-3)


def test_forward_kinematics_agree_at_random_poses(robot):
    rng = np.random.default_rng(2010)
    angles = robot.states_to_angles(rng.integers(0, robot.states, size=(8, 18)))
    err = np.abs(mujoco_leg_points(robot, angles) - hexlab.leg_points(robot, angles)).max()
    assert err < 1e-2  # mm; the brief asks for < 1 mm
    continuous = rng.uniform(-60, 60, size=(3, 6, 3))  # off the state grid, in (6, 3) layout
    assert np.abs(mujoco_leg_points(robot, continuous) - hexlab.leg_points(robot, continuous)).max() < 1e-2


def test_standing_is_stable_near_the_kinematic_height(robot):
    neutral = np.full((11, 18), robot.zero_state)  # hold neutral for 10 x 0.1 s after settling
    run = simulate_physics(robot, hexlab.Gait.standing(), 1, states=neutral)
    model_height = float(hexlab.static_pose(robot, np.zeros(18)).height_mm)
    assert not run.fell and run.feet_down.all()
    assert abs(run.height_mm.mean() - model_height) < 6.0  # servo sag under the body's weight
    assert np.ptp(run.height_mm) < 0.5 and run.tilt_deg.max() < 0.5
    assert np.hypot(run.x_mm, run.y_mm).max() < 0.5 and np.abs(run.heading_deg).max() < 0.1


def test_tripod_walks_forward_like_the_model(robot):
    result = compare_physics(robot, hexlab.load_preset("tripod"), cycles=2)
    model, physics = result["model"], result["physics"]
    assert not physics["fell"]
    assert physics["dy_mm"] > 0.5 * model["dy_mm"] > 0  # forward, at least half as far
    assert physics["dy_mm"] < 1.1 * model["dy_mm"]
    assert abs(physics["dx_mm"]) < 0.15 * physics["dy_mm"] and abs(physics["heading_change_deg"]) < 5.0
    assert abs(physics["height_mean_mm"] - model["height_mean_mm"]) < 12.0


def test_compare_physics_gives_both_paths_per_increment():
    robot, gait = hexlab.default_robot(), hexlab.load_preset("ripple")
    result = compare_physics(robot, gait, cycles=1, settle_s=0.05)
    sim = hexlab.simulate(robot, gait, cycles=1)
    paths = result["paths"]
    assert len(paths) == len(sim.trajectory) == result["increments"]
    np.testing.assert_array_equal(paths["model_y_mm"], sim.trajectory.y_mm)
    for col in ("physics_x_mm", "physics_y_mm", "physics_heading_deg", "physics_height_mm", "physics_tilt_deg"):
        assert np.all(np.isfinite(paths[col]))
    assert paths["physics_x_mm"].iloc[0] == 0.0 and paths["physics_y_mm"].iloc[0] == 0.0
    # the model's summary over one cycle is the core's per-cycle summary
    assert result["model"]["dy_mm"] == pytest.approx(sim.summary.dy_mm[0], abs=1e-9)
    assert result["options"]["settle_s"] == 0.05
    json.dumps({k: v for k, v in result.items() if k not in ("paths", "walk")})  # the CLI's --json
    assert result["distance_ratio"] == pytest.approx(result["physics"]["distance_mm"] / result["model"]["distance_mm"])
    assert 0 <= result["direction_error_deg"] < 20


def test_physics_is_deterministic():
    robot, gait = hexlab.default_robot(), hexlab.load_preset("wave")
    a = simulate_physics(robot, gait, 1, settle_s=0.03)
    b = simulate_physics(robot, gait, 1, settle_s=0.03)
    np.testing.assert_array_equal(a.x_mm, b.x_mm)
    np.testing.assert_array_equal(a.height_mm, b.height_mm)


def test_foot_slip_counts_only_feet_down_in_both_poses():
    xy = np.zeros((3, 6, 2))
    xy[1, 0] = (3.0, 4.0)  # foot 0 slides 5 mm, then back
    down = np.ones((3, 6), dtype=bool)
    assert foot_slip_mm(xy, down) == pytest.approx(10.0)
    down[2, 0] = False  # lifted before sliding back
    assert foot_slip_mm(xy, down) == pytest.approx(5.0)


def test_options_are_validated_and_reach_the_xml():
    with pytest.raises(hexlab.InvalidInputError, match="PhysicsOptions.friction must be a finite number > 0"):
        PhysicsOptions(friction=0.0)
    with pytest.raises(hexlab.InvalidInputError, match="unknown physics option 'mu'"):
        simulate_physics(hexlab.default_robot(), hexlab.Gait.standing(), 1, mu=0.5)
    xml = mjcf(hexlab.default_robot(), PhysicsOptions(friction=0.7, servo_torque_nm=2.5))
    assert 'friction="0.7 ' in xml and 'forcerange="-2.5 2.5"' in xml


def test_cli_physics_prints_model_beside_mujoco():
    res = subprocess.run([sys.executable, "-m", "hexlab", "physics", "preset:tripod", "--cycles", "1"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "model" in res.stdout and "MuJoCo" in res.stdout and "forward dy (mm)" in res.stdout
    res = subprocess.run([sys.executable, "-m", "hexlab", "physics", "preset:stand", "--json", "--cycles", "1"],
                         capture_output=True, text=True, timeout=120)
    report = json.loads(res.stdout)
    assert report["physics"]["fell"] is False and report["model"]["distance_mm"] == 0.0
    res = subprocess.run([sys.executable, "-m", "hexlab", "physics", "preset:tripod", "--json", "--cycles", "1",
                          "--damage", "leg_removed:FR"], capture_output=True, text=True, timeout=120)
    damaged = json.loads(res.stdout)
    assert damaged["physics"]["distance_mm"] != json.loads(subprocess.run(
        [sys.executable, "-m", "hexlab", "physics", "preset:tripod", "--json", "--cycles", "1"],
        capture_output=True, text=True, timeout=120).stdout)["physics"]["distance_mm"]


@pytest.mark.parametrize("args, match", [
    (["physics", "missing.csv"], "gait file not found"),
    (["physics", "preset:tripod", "--robot", "nope.toml"], "robot file not found"),
    (["physics", "preset:tripod", "--settle", "0"], "settle_s must be"),
    (["physics", "preset:tripod", "--damage", "leg_removed:XX"], "unknown leg 'XX'"),
])
def test_cli_physics_bad_input_is_one_line_and_exit_2(args, match):
    res = subprocess.run([sys.executable, "-m", "hexlab", *args], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and match in res.stderr


# ---------------------------------------------------------------- damaged robots (hexlab.damage)

def _names(model, kind, count):
    return [mujoco.mj_id2name(model, kind, i) or "" for i in range(count)]


def test_a_removed_leg_has_no_bodies_geoms_joints_or_actuators_and_never_touches():
    robot = hexlab.damaged(hexlab.default_robot(), "leg_removed:FR")
    model = build_model(robot)
    assert model.nu == 15 and model.njnt == 16
    t = mujoco.mjtObj
    for kind, count in ((t.mjOBJ_BODY, model.nbody), (t.mjOBJ_GEOM, model.ngeom), (t.mjOBJ_JOINT, model.njnt),
                        (t.mjOBJ_ACTUATOR, model.nu), (t.mjOBJ_SITE, model.nsite)):
        names = _names(model, kind, count)
        assert not [n for n in names if n.startswith("FR_")]
        assert [n for n in names if n.startswith("MR_")]  # the other legs are all there
    run = simulate_physics(robot, hexlab.load_preset("tripod"), 1)
    assert not run.feet_down[:, 0].any() and run.feet_down[:, 1:].any()
    assert np.isnan(run.feet_xy_mm[:, 0]).all() and np.isnan(run.angles_deg[:, :3]).all()
    points = mujoco_leg_points(robot, np.zeros(18))
    assert np.isnan(points[0]).all()
    np.testing.assert_allclose(points[1:], hexlab.leg_points(robot, np.zeros(18))[1:], atol=1e-3)


def test_a_short_tibia_puts_the_foot_where_the_kinematic_model_does():
    intact = hexlab.default_robot()
    robot = hexlab.damaged(intact, "short_tibia:ML:0.5")
    model = build_model(robot)
    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ML_tibia")
    assert 2e3 * model.geom_size[gid, 1] == pytest.approx(0.5 * robot.tibia_mm, abs=1e-6)
    zero = np.zeros(18)
    points, kinematic = mujoco_leg_points(robot, zero), hexlab.leg_points(robot, zero)
    np.testing.assert_allclose(points, kinematic, atol=1e-3)  # every leg, the ML foot included
    assert np.linalg.norm(kinematic[4, 3] - hexlab.leg_points(intact, zero)[4, 3]) > 0.4 * intact.tibia_mm


def test_a_stuck_servo_holds_its_angle_whatever_the_gait():
    robot = hexlab.damaged(hexlab.default_robot(), "stuck:FL_hip:0")
    stuck = float(robot.states_to_angles(0))
    run = simulate_physics(robot, hexlab.load_preset("tripod"), 1)
    servo = list(hexlab.gait.SERVO_NAMES).index("FL_hip")
    assert np.abs(run.angles_deg[:, servo] - stuck).max() < 2.0  # deg, servo sag under load
    commanded = robot.states_to_angles(hexlab.simulate(robot, hexlab.load_preset("tripod"), 1).trajectory.states)
    assert np.ptp(commanded[:, servo]) > 15.0  # the gait does move that servo (0 to 18 deg)
    free = list(hexlab.gait.SERVO_NAMES).index("FL_knee")
    assert np.abs(run.angles_deg[:, free] - commanded[:, free]).max() < 5.0  # the others follow the gait
    np.testing.assert_allclose(mujoco_leg_points(robot, np.zeros(18)), hexlab.leg_points(robot, np.zeros(18)),
                               atol=1e-3)


def test_evaluate_physics_summarises_the_last_cycle_for_any_strategy():
    robot, tripod = hexlab.default_robot(), hexlab.load_preset("tripod")
    summary = evaluate_physics(robot, np.stack([tripod.states, hexlab.Gait.standing().states]), cycles=2)
    run = simulate_physics(robot, tripod, 2)
    assert len(summary) == 2
    assert summary.dy_mm[0] == pytest.approx(cycle_summary(run, 1).dy_mm[0])
    assert cycle_summary(run, 0).dy_mm[0] != summary.dy_mm[0]  # the first cycle is another sample
    kinematic = hexlab.evaluate_gaits(robot, tripod.states[None])
    assert 0.5 * kinematic.dy_mm[0] < summary.dy_mm[0] < 1.1 * kinematic.dy_mm[0]
    assert summary.increments[0] == kinematic.increments[0] and summary.steps[0] == 6  # each foot lifts once
    assert summary.rho_mm[1] < 0.5 and summary.steps[1] == 0 and summary.unstable_fraction.tolist() == [0, 0]
    assert np.isfinite(hexlab.get_strategy("paper")(summary).total).all()
    with pytest.raises(hexlab.InvalidInputError, match="cycle must be in 0..1"):
        cycle_summary(run, 2)


# ---------------------------------------------------------------- batched walks (mujoco.rollout)

def _loop_walk(robot, states):
    """The oracle: one walk as a plain loop of ``mj_step`` calls, contacts found by MuJoCo's geom filter.

    The model is :func:`mjcf`'s with its explicit floor pairs replaced by the contype/conaffinity
    filter hexlab used before; readings are taken from ``mjData`` after each increment.
    """
    import re

    o = PhysicsOptions()
    xml = re.sub(r"<contact>.*?</contact>", "", mjcf(robot, o), flags=re.S)
    xml = xml.replace('<geom contype="0" conaffinity="0"', '<geom contype="2" conaffinity="1"')
    xml = xml.replace('<geom name="floor" type="plane" size="10 10 0.1"/>',
                      '<geom name="floor" type="plane" size="10 10 0.1" contype="1" conaffinity="2"/>')
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    names = hexlab.gait.SERVO_NAMES
    act = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names]
    present = [i for i, a in enumerate(act) if a >= 0]
    act = [act[i] for i in present]
    qadr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, names[i])] for i in present]
    angles = np.deg2rad(robot.states_to_angles(states))
    legs = sorted({i // 3 for i in present})
    data.qpos[2] = -hexlab.leg_points(robot, angles[0] * 180 / np.pi)[legs, 3, 2].min() * 1e-3 + 0.008 + 0.002
    data.qpos[3] = 1.0
    data.qpos[qadr] = angles[0, present]
    data.ctrl[act] = angles[0, present]
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, nstep=500)
    torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    feet = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{hexlab.LEG_NAMES[leg]}_foot"): leg for leg in legs}
    pos, yaw, down = [], [], []
    for k in range(len(states)):
        if k:
            data.ctrl[act] = angles[k, present]
            mujoco.mj_step(model, data, nstep=100)
        pos.append(data.xpos[torso].copy())
        rot = data.xmat[torso].reshape(3, 3)
        yaw.append(math.atan2(rot[1, 0], rot[0, 0]))
        d = np.zeros(6, dtype=bool)
        for c in data.contact[: data.ncon]:
            for g in (c.geom1, c.geom2):
                if g in feet:
                    d[feet[g]] = True
        down.append(d)
    pos = np.array(pos)
    c, s = math.cos(yaw[0]), math.sin(yaw[0])  # the start frame: x right, y ahead of the settled pose
    ex, ey = (pos[:, 0] - pos[0, 0]) * 1e3, (pos[:, 1] - pos[0, 1]) * 1e3
    return c * ex + s * ey, -s * ex + c * ey, np.array(down)


@pytest.mark.parametrize("damage", [None, "leg_removed:ML"])
def test_a_batched_walk_is_the_plain_step_loop_bit_for_bit(damage):
    robot = hexlab.default_robot() if damage is None else hexlab.damaged(hexlab.default_robot(), damage)
    rng = np.random.default_rng(23)
    luts = np.stack([hexlab.load_preset("tripod").states, rng.integers(0, 20, size=(18, 9))])
    for lut, run in zip(luts, hexlab.physics.walk_physics(robot, luts, 1, threads=2)):
        x, y, down = _loop_walk(robot, hexlab.simulate(robot, hexlab.Gait(lut), 1).trajectory.states)
        np.testing.assert_array_equal(run.x_mm, x)
        np.testing.assert_array_equal(run.y_mm, y)
        np.testing.assert_array_equal(run.feet_down, down)
        assert np.abs(y).max() > 1.0  # it walked


def test_a_walk_does_not_depend_on_its_batch_or_the_threads():
    robot = hexlab.default_robot()
    rng = np.random.default_rng(7)
    luts = np.concatenate([hexlab.load_preset("wave").states[None], rng.integers(0, 20, size=(4, 18, 9))])
    fields_ = ("x_mm", "y_mm", "heading_deg", "height_mm", "tilt_deg", "feet_down", "feet_xy_mm", "torso_down",
               "angles_deg")
    together = hexlab.physics.walk_physics(robot, luts, 1, threads=2)
    serial = hexlab.physics.walk_physics(robot, luts[::-1], 1, threads=1)[::-1]
    for i, lut in enumerate(luts):
        alone = simulate_physics(robot, hexlab.Gait(lut), 1)
        for run in (together[i], serial[i]):
            for f in fields_:
                np.testing.assert_array_equal(getattr(run, f), getattr(alone, f), err_msg=f)
            assert run.fell == alone.fell
    summary = evaluate_physics(robot, luts, 1, threads=2)
    assert summary.dy_mm.tolist() == [cycle_summary(r).dy_mm[0] for r in together]


def test_walk_physics_checks_its_input():
    robot = hexlab.default_robot()
    with pytest.raises(hexlab.InvalidInputError, match="cycles must be an integer in 1..10000"):
        hexlab.physics.walk_physics(robot, hexlab.load_preset("tripod").states, 0)
    with pytest.raises(hexlab.InvalidInputError, match="one state sequence per gait"):
        hexlab.physics.walk_physics(robot, hexlab.load_preset("tripod").states, 1, sequences=[])


def test_a_walk_s_points_are_its_measured_feet_on_the_floor():
    robot = hexlab.damaged(hexlab.default_robot(), "leg_removed:RL")
    run = simulate_physics(robot, hexlab.load_preset("ripple"), 1)
    points = run.points(robot)
    assert points.shape == (len(run.x_mm), 6, 4, 3) and np.isfinite(points).all()
    legs = [0, 1, 2, 3, 4]
    np.testing.assert_allclose(points[:, legs, 3, :2], run.feet_xy_mm[:, legs], atol=0.01)  # mm
    down = run.feet_down
    assert np.abs(points[:, :, 3, 2][down]).max() < 3.0  # a foot on the floor is drawn on it (sphere sag)
    r = run.rotation
    np.testing.assert_allclose(np.einsum("tji,tjk->tik", r, r), np.broadcast_to(np.eye(3), r.shape), atol=1e-9)
    assert not run.feet_down[:, 5].any()
