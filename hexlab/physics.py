"""A MuJoCo cross-check of the kinematic model (optional extra ``hexlab[physics]``).

The kinematic model (:mod:`hexlab.motion`) assumes that feet which support the
body in two consecutive poses do not slip when at least two of them move (paper
assumption 3), and that the body is static at every increment. This module builds
a rigid-body model of the *same* robot file and plays the *same* servo increments
(``simulate(...).trajectory.states``) through position-controlled joints, so the
two can be compared: displacement, heading change and height.

The generated MJCF (SI units inside MuJoCo: m, kg, s, rad)::

    floor (plane, friction mu)
    torso    free joint; disc of radius radius_mm from the pelvis plane up to
             base_height_mm; inertial: body_mass_kg at the body centre (assumption 2)
      leg_i  for FR, MR, RR, FL, ML, RL (mount polar angle delta_i):
        coxa   at R (cos d, sin d, 0), yawed by d + pelvis0;  hinge pelvis, axis +z
          femur  at (coxa, 0, 0), pitched up by hip0;         hinge hip,    axis -y
            tibia  at (femur, 0, 0), pitched by knee0;        hinge knee,   axis -y
              foot sphere of foot_radius_mm centred on the foot point

Each link is a capsule along its local ``+x``; the axes make positive angles
match hexlab's (pelvis counter-clockwise from above, hip and knee up), so MuJoCo
joint angles are hexlab servo angles in radians and the sites ``<leg>_pelvis``,
``_hip``, ``_knee``, ``_foot`` sit on :func:`hexlab.leg_points`. The robot's parts
collide with the floor but not with each other.

A damaged robot (:mod:`hexlab.damage`) gets a damaged model: a removed leg has no
bodies, geoms, joints or actuators (its coxa goes too, so its mass is gone; the
kinematic model keeps the coxa as a stump in the body plane, which never touches
the ground in level walking); a scaled femur or tibia is a shorter capsule with
proportionally less mass, the foot sphere and site at its new end; a stuck servo
keeps its actuator, whose target is the stuck angle whatever the gait commands.

Measurements: the torso's position and yaw after each increment's settle time,
in the frame of the settled neutral pose (x right, y ahead, mm; heading CCW +,
deg). Height is comparable to eq. 12: ``torso z - foot_radius + base_height``,
the foot sphere's centre being the kinematic foot point.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields, replace

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.gait import Gait
from hexlab.robot import JOINT_NAMES, LEG_NAMES
from hexlab.summary import CycleSummary

POINT_SITES: tuple[str, ...] = ("pelvis", "hip", "knee", "foot")
#: A walk whose torso tilts further than this (deg) has fallen.
FALL_TILT_DEG = 30.0


@dataclass(frozen=True)
class PhysicsOptions:
    """Physical parameters the robot file does not give (hexlab's choices).

    ==================  =======  ===============================================
    field               unit     meaning (default: reason)
    ==================  =======  ===============================================
    body_mass_kg        kg       torso incl. 6 pelvis servos, SSC-32, battery (1.0)
    coxa_mass_kg        kg       coxa link incl. the hip servo (0.06: one HS-645)
    femur_mass_kg       kg       femur link incl. the knee servo (0.06)
    tibia_mass_kg       kg       tibia link (0.03)
    link_radius_mm      mm       capsule radius of the links (6)
    foot_radius_mm      mm       foot sphere radius (8)
    friction            1        sliding friction of feet and floor (1.0: rubber)
    servo_kp            N m/rad  position gain (40)
    servo_kv            N m s/r  damping (1.0)
    servo_torque_nm     N m      torque limit (1.2: a digital HS-5645-class servo)
    armature            kg m^2   reflected gear inertia per joint (0.005)
    timestep_s          s        integration step (0.001)
    settle_s            s        simulated time per servo increment (0.1)
    initial_settle_s    s        time to settle in the neutral pose first (0.5)
    ==================  =======  ===============================================
    """

    body_mass_kg: float = 1.0
    coxa_mass_kg: float = 0.06
    femur_mass_kg: float = 0.06
    tibia_mass_kg: float = 0.03
    link_radius_mm: float = 6.0
    foot_radius_mm: float = 8.0
    friction: float = 1.0
    servo_kp: float = 40.0
    servo_kv: float = 1.0
    servo_torque_nm: float = 1.2
    armature: float = 0.005
    timestep_s: float = 0.001
    settle_s: float = 0.1
    initial_settle_s: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise InvalidInputError(f"PhysicsOptions.{f.name} must be a finite number > 0, got {value!r}")
        if self.settle_s < self.timestep_s:
            raise InvalidInputError(f"settle_s must be >= timestep_s ({self.timestep_s}), got {self.settle_s}")


def _options(options, overrides) -> PhysicsOptions:
    options = options or PhysicsOptions()
    if overrides:
        names = {f.name for f in fields(PhysicsOptions)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise InvalidInputError(f"unknown physics option {unknown[0]!r}; expected one of {', '.join(sorted(names))}")
        options = replace(options, **overrides)
    return options


def _capsule_inertial(mass: float, length: float, radius: float) -> str:
    """Inertial of a rod along +x of ``length`` (m), centre of mass at its middle."""
    ixx = 0.5 * mass * radius ** 2
    iyy = mass * (3 * radius ** 2 + length ** 2) / 12.0
    return f'<inertial pos="{length / 2:.6g} 0 0" mass="{mass:.6g}" diaginertia="{ixx:.6g} {iyy:.6g} {iyy:.6g}"/>'


def mjcf(robot, options: PhysicsOptions | None = None) -> str:
    """The MJCF (MuJoCo XML) text of ``robot``; see the module docstring for its layout."""
    from hexlab.damage import damage_of

    o = options or PhysicsOptions()
    damage = damage_of(robot)
    mm = 1e-3
    R, base = robot.radius_mm * mm, robot.base_height_mm * mm
    lengths = (robot.coxa_mm * mm, robot.femur_mm * mm, robot.tibia_mm * mm)
    masses = (o.coxa_mass_kg, o.femur_mass_kg, o.tibia_mass_kg)
    r_link, r_foot = o.link_radius_mm * mm, o.foot_radius_mm * mm
    hip0, knee0 = math.radians(robot.hip_zero_deg), math.radians(robot.knee_zero_deg)
    limit = math.radians(robot.step_deg * max(robot.zero_state, robot.states - 1 - robot.zero_state)) + 0.05
    m_body = o.body_mass_kg
    i_zz = 0.5 * m_body * R ** 2
    i_xx = m_body * (3 * R ** 2 + base ** 2) / 12.0
    legs = []
    actuators = []
    for leg, name in enumerate(LEG_NAMES):
        if damage.femur_scale[leg] == 0.0:
            continue  # leg removed: no bodies, geoms, joints or actuators
        d = float(robot.mount_polar_rad[leg])
        yaw = d + math.radians(robot.pelvis_zero_deg)
        fs, ts = damage.femur_scale[leg], damage.tibia_scale[leg]
        c, f, t = lengths[0], lengths[1] * fs, lengths[2] * ts
        m_femur, m_tibia = masses[1] * fs, masses[2] * ts
        legs.append(f'''
    <body name="{name}_coxa" pos="{R * math.cos(d):.6g} {R * math.sin(d):.6g} 0" euler="0 0 {yaw:.9g}">
      <joint name="{name}_pelvis" axis="0 0 1"/>
      {_capsule_inertial(masses[0], c, r_link)}
      <geom name="{name}_coxa" type="capsule" fromto="0 0 0 {c:.6g} 0 0" size="{r_link:.6g}"/>
      <site name="{name}_pelvis"/>
      <body name="{name}_femur" pos="{c:.6g} 0 0" euler="0 {-hip0:.9g} 0">
        <joint name="{name}_hip" axis="0 -1 0"/>
        {_capsule_inertial(m_femur, f, r_link)}
        <geom name="{name}_femur" type="capsule" fromto="0 0 0 {f:.6g} 0 0" size="{r_link:.6g}"/>
        <site name="{name}_hip"/>
        <body name="{name}_tibia" pos="{f:.6g} 0 0" euler="0 {-knee0:.9g} 0">
          <joint name="{name}_knee" axis="0 -1 0"/>
          {_capsule_inertial(m_tibia, t, r_link)}
          <geom name="{name}_tibia" type="capsule" fromto="0 0 0 {t:.6g} 0 0" size="{r_link:.6g}"/>
          <geom name="{name}_foot" type="sphere" pos="{t:.6g} 0 0" size="{r_foot:.6g}" mass="0"/>
          <site name="{name}_knee"/>
          <site name="{name}_foot" pos="{t:.6g} 0 0"/>
        </body>
      </body>
    </body>''')
        for joint in JOINT_NAMES:
            actuators.append(f'    <position name="{name}_{joint}" joint="{name}_{joint}" kp="{o.servo_kp:.6g}" '
                             f'kv="{o.servo_kv:.6g}" ctrlrange="{-limit:.6g} {limit:.6g}" '
                             f'forcerange="{-o.servo_torque_nm:.6g} {o.servo_torque_nm:.6g}"/>')
    return f'''<mujoco model="hexlab-{robot.name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{o.timestep_s:.6g}" integrator="implicitfast" cone="elliptic"/>
  <default>
    <joint type="hinge" armature="{o.armature:.6g}" damping="0.01"/>
    <geom contype="2" conaffinity="1" friction="{o.friction:.6g} 0.005 0.0001" condim="3"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1" contype="1" conaffinity="2"/>
    <body name="torso" pos="0 0 0">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="{m_body:.6g}" diaginertia="{i_xx:.6g} {i_xx:.6g} {i_zz:.6g}"/>
      <geom name="torso" type="cylinder" pos="0 0 {base / 2:.6g}" size="{R:.6g} {base / 2:.6g}" mass="0"/>
      <site name="centre"/>{"".join(legs)}
    </body>
  </worldbody>
  <actuator>
{chr(10).join(actuators)}
  </actuator>
</mujoco>
'''


def _mujoco():
    from hexlab.extras import require

    require("physics", "the physics cross-check (MuJoCo)")
    import mujoco

    return mujoco


def build_model(robot, options: PhysicsOptions | None = None):
    """Compile :func:`mjcf` into a ``mujoco.MjModel``."""
    return _mujoco().MjModel.from_xml_string(mjcf(robot, options))


def _site_ids(mujoco, model) -> np.ndarray:
    """``(6, 4)`` site ids of every leg point."""
    return np.array([[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_{p}") for p in POINT_SITES]
                     for leg in LEG_NAMES])


def _servos(mujoco, model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The servos the model has (a removed leg's are missing): gait indices, actuator ids, qpos addresses."""
    from hexlab.gait import SERVO_NAMES

    present, actuators, qpos = [], [], []
    for i, name in enumerate(SERVO_NAMES):
        act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        if act >= 0:
            present.append(i)
            actuators.append(act)
            qpos.append(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)])
    return np.array(present, dtype=np.intp), np.array(actuators, dtype=np.intp), np.array(qpos, dtype=np.intp)


def commanded_angles(robot, angles_deg) -> np.ndarray:
    """Servo targets (deg, ``(..., 18)``): ``angles_deg`` with every stuck servo at its stuck angle."""
    from hexlab.damage import damage_of

    out = np.array(angles_deg, dtype=np.float64, copy=True)
    stuck = np.array(damage_of(robot).stuck_state)
    held = stuck >= 0
    if held.any():
        out[..., held] = robot.states_to_angles(stuck[held])
    return out


def mujoco_leg_points(robot, angles, options: PhysicsOptions | None = None) -> np.ndarray:
    """Body-frame leg points of the generated MuJoCo model (forward kinematics only).

    Args:
        angles: servo angles, deg, ``(..., 18)`` or ``(..., 6, 3)``.

    Returns:
        ``(..., 6, 4, 3)`` mm, the layout of :func:`hexlab.leg_points`; a stuck
        servo is at its stuck angle, a removed leg's points are NaN.
    """
    from hexlab.kinematics import as_angle_batch

    mujoco = _mujoco()
    rad, batch = as_angle_batch(angles)
    rad = np.deg2rad(commanded_angles(robot, np.rad2deg(rad)))
    model = build_model(robot, options)
    data = mujoco.MjData(model)
    sites = _site_ids(mujoco, model)
    present, _, qpos = _servos(mujoco, model)
    legs = present[::3] // 3
    out = np.full((rad.shape[0], 6, 4, 3), np.nan)
    for b in range(rad.shape[0]):
        data.qpos[:] = 0.0
        data.qpos[3] = 1.0  # identity quaternion: torso frame = world frame
        data.qpos[qpos] = rad[b, present]
        mujoco.mj_kinematics(model, data)
        out[b, legs] = data.site_xpos[sites[legs]] * 1e3
    return out.reshape(*batch, 6, 4, 3)


@dataclass(frozen=True)
class PhysicsRun:
    """One MuJoCo walk, sampled at the end of every increment (``T`` samples, as in the trajectory).

    ==================  ============  ==========================================
    field               shape / unit  meaning
    ==================  ============  ==========================================
    x_mm, y_mm          (T,) mm       torso centre in the settled start frame
    heading_deg         (T,) deg      yaw from the start, CCW +, unwrapped
    height_mm           (T,) mm       torso z - foot radius + base height
    tilt_deg            (T,) deg      angle of the torso's z axis from vertical
    feet_down           (T, 6) bool   foot sphere touching the floor
    feet_xy_mm          (T, 6, 2) mm  foot centres on the floor, start frame (NaN: a removed leg)
    torso_down          (T,) bool     the torso touching the floor
    angles_deg          (T, 18) deg   joint angles (NaN: a removed leg's servos)
    cycle_start         int           index of the first pose at position 1
    increments_per_cycle int          samples per cycle
    fell                bool          tilt > FALL_TILT_DEG or the torso touched the floor
    sim_time_s          s             simulated time of the whole walk
    wall_time_s         s             wall-clock time of the simulation
    ==================  ============  ==========================================
    """

    x_mm: np.ndarray
    y_mm: np.ndarray
    heading_deg: np.ndarray
    height_mm: np.ndarray
    tilt_deg: np.ndarray
    feet_down: np.ndarray
    feet_xy_mm: np.ndarray
    torso_down: np.ndarray
    angles_deg: np.ndarray
    cycle_start: int
    increments_per_cycle: int
    fell: bool
    sim_time_s: float
    wall_time_s: float


def simulate_physics(robot, gait: Gait, cycles: int = 3, options: PhysicsOptions | None = None,
                     *, states: np.ndarray | None = None, **overrides) -> PhysicsRun:
    """Play the kinematic model's increment sequence of ``gait`` through MuJoCo.

    Args:
        robot: a :class:`hexlab.Robot`.
        gait: a :class:`hexlab.Gait`.
        cycles: closed cycles after the lead-in.
        options: :class:`PhysicsOptions`; keyword ``overrides`` replace fields.
        states: the ``(T, 18)`` sequence to play (default: ``simulate(robot, gait,
            cycles).trajectory.states``).
    """
    from hexlab.motion import simulate

    mujoco = _mujoco()
    o = _options(options, overrides)
    traj = simulate(robot, gait, cycles=cycles).trajectory
    seq = traj.states if states is None else np.asarray(states)
    angles = np.deg2rad(commanded_angles(robot, robot.states_to_angles(seq)))
    model = mujoco.MjModel.from_xml_string(mjcf(robot, o))
    data = mujoco.MjData(model)
    present, actuators, qpos = _servos(mujoco, model)
    legs = present[::3] // 3  # the legs the model has
    foot_geoms = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{LEG_NAMES[leg]}_foot"): leg for leg in legs}
    torso_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "torso")
    torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    from hexlab.kinematics import leg_points

    foot_z = leg_points(robot, robot.states_to_angles(seq[0]))[legs, 3, 2].min() * 1e-3
    data.qpos[2] = -foot_z + o.foot_radius_mm * 1e-3 + 0.002
    data.qpos[3] = 1.0
    data.qpos[qpos] = angles[0, present]
    data.ctrl[actuators] = angles[0, present]
    mujoco.mj_forward(model, data)
    n_settle = max(1, round(o.settle_s / o.timestep_s))
    t0 = time.perf_counter()
    mujoco.mj_step(model, data, nstep=max(1, round(o.initial_settle_s / o.timestep_s)))
    T = seq.shape[0]
    pos = np.empty((T, 3))
    yaw = np.empty(T)
    tilt = np.empty(T)
    feet = np.zeros((T, 6), dtype=bool)
    torso_down = np.zeros(T, dtype=bool)
    feet_xy = np.full((T, 6, 2), np.nan)
    joints = np.full((T, 18), np.nan)
    foot_sites = _site_ids(mujoco, model)[legs, 3]
    for k in range(T):
        if k > 0:
            data.ctrl[actuators] = angles[k, present]
            mujoco.mj_step(model, data, nstep=n_settle)
        rot = data.xmat[torso].reshape(3, 3)
        pos[k] = data.xpos[torso]
        feet_xy[k, legs] = data.site_xpos[foot_sites, :2]
        joints[k, present] = data.qpos[qpos]
        yaw[k] = math.atan2(rot[1, 0], rot[0, 0])
        tilt[k] = math.degrees(math.acos(max(-1.0, min(1.0, rot[2, 2]))))
        for c in data.contact[: data.ncon]:
            pair = (c.geom1, c.geom2)
            if floor in pair:
                other = pair[1] if pair[0] == floor else pair[0]
                if other == torso_geom:
                    torso_down[k] = True
                elif other in foot_geoms:
                    feet[k, foot_geoms[other]] = True
    wall = time.perf_counter() - t0
    yaw = np.unwrap(yaw)
    c, s = math.cos(yaw[0]), math.sin(yaw[0])
    ex, ey = (pos[:, 0] - pos[0, 0]) * 1e3, (pos[:, 1] - pos[0, 1]) * 1e3
    # The start frame: x right, y ahead of the settled neutral pose.
    x = c * ex + s * ey
    y = -s * ex + c * ey
    fx, fy = (feet_xy[..., 0] - pos[0, 0]) * 1e3, (feet_xy[..., 1] - pos[0, 1]) * 1e3
    feet_xy = np.stack([c * fx + s * fy, -s * fx + c * fy], axis=-1)
    return PhysicsRun(
        x_mm=x, y_mm=y, heading_deg=np.rad2deg(yaw - yaw[0]),
        height_mm=pos[:, 2] * 1e3 - o.foot_radius_mm + robot.base_height_mm,
        tilt_deg=tilt, feet_down=feet, feet_xy_mm=feet_xy, torso_down=torso_down,
        angles_deg=np.rad2deg(joints), cycle_start=int(traj.cycle_start),
        increments_per_cycle=int(traj.increments_per_cycle),
        fell=bool(torso_down.any() or tilt.max() > FALL_TILT_DEG), sim_time_s=float(data.time), wall_time_s=wall,
    )


def foot_slip_mm(feet_xy, down, start: int = 0) -> float:
    """Sliding of supporting feet: ``sum |foot_k+1 - foot_k|`` over feet down in both poses, from ``start``.

    Args:
        feet_xy: ``(T, 6, 2)`` mm foot positions on the ground (world or start frame).
        down: ``(T, 6)`` bool feet on the ground.
    """
    common = down[start + 1:] & down[start:-1]
    step = np.linalg.norm(np.diff(feet_xy[start:], axis=0), axis=-1)
    return float(np.where(common, step, 0.0).sum())  # a removed leg's NaN is never down


def _path_summary(x, y, heading, height, start: int) -> dict:
    """Motion from pose ``start`` to the end, in the frame of pose ``start``."""
    h0 = math.radians(heading[start])
    c, s = math.cos(h0), math.sin(h0)
    ex, ey = x[-1] - x[start], y[-1] - y[start]
    dx, dy = c * ex + s * ey, -s * ex + c * ey
    seg = height[start + 1:] if len(height) > start + 1 else height[start:]
    return {"dx_mm": float(dx), "dy_mm": float(dy), "distance_mm": float(math.hypot(dx, dy)),
            "heading_change_deg": float(heading[-1] - heading[start]),
            "height_mean_mm": float(np.mean(seg)), "height_range_mm": float(np.ptp(seg))}


def compare_physics(robot, gait: Gait, cycles: int = 3, options: PhysicsOptions | None = None, **overrides) -> dict:
    """The kinematic model and MuJoCo on the same increments, side by side.

    Returns:
        A dict: ``gait``, ``robot``, ``cycles``, ``increments`` (poses played),
        ``model`` and ``physics`` (each ``dx_mm, dy_mm, distance_mm,
        heading_change_deg, height_mean_mm, height_range_mm`` over the cycles,
        measured from the first pose at position 1 in its own frame, and
        ``foot_slip_mm``: how far supporting feet slid, summed over feet -- in
        the model the residual its mean-displacement rule leaves, in MuJoCo the
        measured sliding; ``physics`` also ``fell``), ``options``, ``wall_time_s``, ``wall_time_per_cycle_s`` and
        ``paths``: a :class:`pandas.DataFrame` with one row per increment
        (``increment, target_position, model_x_mm, model_y_mm, model_heading_deg,
        model_height_mm, physics_x_mm, physics_y_mm, physics_heading_deg,
        physics_height_mm, physics_tilt_deg``) for plotting both paths overlaid.
    """
    import pandas as pd

    from hexlab.motion import simulate

    o = _options(options, overrides)
    traj = simulate(robot, gait, cycles=cycles).trajectory
    run = simulate_physics(robot, gait, cycles, o, states=traj.states)
    start = traj.cycle_start
    model = _path_summary(traj.x_mm, traj.y_mm, traj.heading_deg, traj.height_mm, start)
    physics = _path_summary(run.x_mm, run.y_mm, run.heading_deg, run.height_mm, start)
    model["foot_slip_mm"] = foot_slip_mm(traj.points[:, :, 3, :2], traj.support, start)
    physics["foot_slip_mm"] = foot_slip_mm(run.feet_xy_mm, run.feet_down, start)
    physics["fell"] = run.fell
    paths = pd.DataFrame({
        "increment": np.arange(len(traj)), "target_position": traj.target_position,
        "model_x_mm": traj.x_mm, "model_y_mm": traj.y_mm, "model_heading_deg": traj.heading_deg,
        "model_height_mm": traj.height_mm, "physics_x_mm": run.x_mm, "physics_y_mm": run.y_mm,
        "physics_heading_deg": run.heading_deg, "physics_height_mm": run.height_mm,
        "physics_tilt_deg": run.tilt_deg,
    })
    return {
        "gait": gait.name or "gait", "robot": robot.name, "cycles": int(cycles), "increments": int(len(traj)),
        "model": model, "physics": physics,
        "options": {f.name: getattr(o, f.name) for f in fields(o)},
        "wall_time_s": run.wall_time_s, "wall_time_per_cycle_s": run.wall_time_s / cycles,
        "paths": paths,
    }


def cycle_summary(run: PhysicsRun, cycle: int | None = None) -> CycleSummary:
    """One cycle of a MuJoCo walk as a :class:`~hexlab.summary.CycleSummary` (a batch of one).

    The cycle is the ``cycle``-th (from 0) after the lead-in, default the last one walked;
    the earlier ones let the body settle into the gait. Every field is measured in
    MuJoCo, over the cycle's poses as the kinematic summary (the increments from its
    first pose at position 1 to the next, that pose counted once, at the end):

    * ``dx_mm, dy_mm``: the torso's displacement in the frame of the cycle's start;
      ``rho_mm``, ``direction_deg`` from them; ``heading_change_deg`` its yaw change,
      wrapped to (-180, 180];
    * ``height_mean_mm, height_std_mm``: of the torso height (eq. 12's reference);
    * ``slide_mm``: :func:`foot_slip_mm` over the cycle;
    * ``steps``: feet in contact at one sample and not at the next (lift-offs);
    * ``increments``: the cycle's increments;
    * ``unstable_fraction``: the share of its poses with the torso on the floor or
      tilted beyond :data:`FALL_TILT_DEG` (in MuJoCo a robot does not tip in theory: it falls).
    """
    n = run.increments_per_cycle
    # a gait holding one pose has a cycle of no increments: that pose, at the end of the walk
    cycles = (len(run.x_mm) - 1 - run.cycle_start) // n if n else 1
    cycle = cycles - 1 if cycle is None else cycle
    if not 0 <= cycle < cycles:
        raise InvalidInputError(f"cycle must be in 0..{cycles - 1} (the walk has {cycles} cycles), got {cycle!r}")
    a = run.cycle_start + cycle * n if n else len(run.x_mm) - 1
    b = a + n
    poses = slice(a + 1, b + 1) if n else slice(a, a + 1)
    path = _path_summary(run.x_mm[: b + 1], run.y_mm[: b + 1], run.heading_deg[: b + 1], run.height_mm[: b + 1], a)
    height = run.height_mm[poses]
    down = run.feet_down[a: b + 1]
    fallen = run.torso_down[poses] | (run.tilt_deg[poses] > FALL_TILT_DEG)
    dx, dy = path["dx_mm"], path["dy_mm"]
    rho = math.hypot(dx, dy)
    turn = (path["heading_change_deg"] + 180.0) % 360.0 - 180.0
    one = lambda v: np.array([float(v)])  # noqa: E731
    return CycleSummary(
        dx_mm=one(dx), dy_mm=one(dy), rho_mm=one(rho),
        direction_deg=one(math.degrees(math.atan2(-dx, dy)) if rho > 0 else 0.0),
        heading_change_deg=one(180.0 if turn == -180.0 else turn),
        height_mean_mm=one(height.mean()), height_std_mm=one(height.std()),
        slide_mm=one(foot_slip_mm(run.feet_xy_mm[a: b + 1], down)),
        steps=one((down[:-1] & ~down[1:]).sum()), increments=one(n), unstable_fraction=one(fallen.mean()))


def evaluate_physics(robot, states, cycles: int = 1, options: PhysicsOptions | None = None,
                     **overrides) -> CycleSummary:
    """The MuJoCo counterpart of :func:`hexlab.evaluate_gaits`: walk each LUT ``cycles`` cycles.

    Args:
        states: ``(B, 18, 9)`` int LUTs (or one ``(18, 9)``).
        cycles: cycles walked after the lead-in; the last is summarised (:func:`cycle_summary`).

    Returns:
        :class:`~hexlab.summary.CycleSummary` of ``B`` gaits (any fitness strategy scores it).
    """
    from hexlab.gait import check_states

    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or cycles < 1:
        raise InvalidInputError(f"cycles must be an integer >= 1, got {cycles!r}")
    o = _options(options, overrides)
    arr = check_states(states, n_states=robot.states).reshape(-1, 18, 9)
    return CycleSummary.concatenate([cycle_summary(simulate_physics(robot, Gait(lut), int(cycles), o))
                                     for lut in arr])
