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
collide with the floor but not with each other: one explicit ``<pair>`` per part
and the floor (friction mu, condim 3), and no other collision, so MuJoCo skips its
broad phase (about a sixth of a step's time; the contacts, and so every walk, are
the same bit for bit as with the geoms' contype/conaffinity filter).

A damaged robot (:mod:`hexlab.damage`) gets a damaged model: a removed leg has no
bodies, geoms, joints or actuators (its coxa goes too, so its mass is gone; the
kinematic model keeps the coxa as a stump in the body plane, which never touches
the ground in level walking); a scaled femur or tibia is a shorter capsule with
proportionally less mass, the foot sphere and site at its new end; a stuck servo
keeps its actuator, whose target is the stuck angle whatever the gait commands.

Measurements: the torso's position and yaw after each increment's settle time,
in the frame of the settled neutral pose (x right, y ahead, mm; heading CCW +,
deg). Height is comparable to eq. 12: ``torso z - foot_radius + base_height``,
the foot sphere's centre being the kinematic foot point. Every reading comes from
the model's ``<sensor>`` block (torso frame, feet, joint angles, and the contacts
found between the floor and each foot and the torso), so all of them are taken at
one instant: the start of the increment's last physics step.

Walks are batched (:func:`walk_physics`): ``mujoco.rollout`` steps many walks in C on
several threads (it releases the GIL), from one shared settled start; a walk's
result is the same bit for bit whether it is walked alone or in a batch, on one
thread or several.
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
    mu = f"{o.friction:.6g}"
    i_zz = 0.5 * m_body * R ** 2
    i_xx = m_body * (3 * R ** 2 + base ** 2) / 12.0
    legs = []
    actuators = []
    sensors = []  # read by every walk (_Layout); they measure, they do not change the dynamics
    pairs = ["torso"]  # the geoms that touch the floor: every one of the robot's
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
        pairs.extend(f"{name}_{part}" for part in ("coxa", "femur", "tibia", "foot"))
        sensors.append(f'    <framepos name="{name}_foot_pos" objtype="site" objname="{name}_foot"/>')
        sensors.append(f'    <contact name="{name}_foot_floor" geom1="floor" geom2="{name}_foot" data="found"/>')
        sensors.extend(f'    <jointpos name="{name}_{joint}_angle" joint="{name}_{joint}"/>' for joint in JOINT_NAMES)
        for joint in JOINT_NAMES:
            actuators.append(f'    <position name="{name}_{joint}" joint="{name}_{joint}" kp="{o.servo_kp:.6g}" '
                             f'kv="{o.servo_kv:.6g}" ctrlrange="{-limit:.6g} {limit:.6g}" '
                             f'forcerange="{-o.servo_torque_nm:.6g} {o.servo_torque_nm:.6g}"/>')
    return f'''<mujoco model="hexlab-{robot.name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{o.timestep_s:.6g}" integrator="implicitfast" cone="elliptic"/>
  <default>
    <joint type="hinge" armature="{o.armature:.6g}" damping="0.01"/>
    <geom contype="0" conaffinity="0" friction="{o.friction:.6g} 0.005 0.0001" condim="3"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="torso" pos="0 0 0">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="{m_body:.6g}" diaginertia="{i_xx:.6g} {i_xx:.6g} {i_zz:.6g}"/>
      <geom name="torso" type="cylinder" pos="0 0 {base / 2:.6g}" size="{R:.6g} {base / 2:.6g}" mass="0"/>
      <site name="centre"/>{"".join(legs)}
    </body>
  </worldbody>
  <contact>
{chr(10).join(f'    <pair geom1="floor" geom2="{g}" condim="3" friction="{mu} {mu} 0.005 0.0001 0.0001"/>' for g in pairs)}
  </contact>
  <actuator>
{chr(10).join(actuators)}
  </actuator>
  <sensor>
    <framepos name="torso_pos" objtype="body" objname="torso"/>
    <framexaxis name="torso_x" objtype="body" objname="torso"/>
    <framezaxis name="torso_z" objtype="body" objname="torso"/>
    <contact name="torso_floor" geom1="floor" geom2="torso" data="found"/>
{chr(10).join(sensors)}
  </sensor>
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
    from hexlab.kinematics import as_angle_batch, check_finite

    mujoco = _mujoco()
    deg, batch = as_angle_batch(angles)
    check_finite(int((~np.isfinite(deg)).sum()))
    rad = np.deg2rad(commanded_angles(robot, deg))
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
    rotation            (T, 3, 3)     torso orientation in the start frame (columns: its x, y, z axes)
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
    rotation: np.ndarray | None = None

    def points(self, robot) -> np.ndarray:
        """``(T, 6, 4, 3)`` mm: every leg point of the walk, start frame, floor at ``z = 0`` under the feet.

        The robot's own forward kinematics (:func:`hexlab.leg_points`) of the measured joint angles,
        turned by the torso's orientation and placed at its position (the foot spheres' centres,
        the kinematic foot points, drawn on the floor). For the 3-D views (:func:`hexlab.viz.walk_html`).
        """
        from hexlab.kinematics import leg_points

        body = leg_points(robot, np.nan_to_num(self.angles_deg))  # a removed leg's servos at 0: its stump
        centre = np.stack([self.x_mm, self.y_mm, self.height_mm - robot.base_height_mm], axis=-1)
        return np.einsum("tij,tlpj->tlpi", self.rotation, body) + centre[:, None, None, :]


#: Memory (bytes) one rollout call may fill with per-step sensor readings and controls.
ROLLOUT_BYTES = 256 * 2 ** 20


def physics_threads() -> int:
    """Threads a batch of MuJoCo walks uses by default: the cores this process may run on."""
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@dataclass(frozen=True)
class _Layout:
    """Where each reading sits in the model's sensor vector (the ``<sensor>`` block of :func:`mjcf`)."""

    legs: np.ndarray      # (L,) the legs the model has
    present: np.ndarray   # (3L,) their servos' indices in the gait's order
    ctrl: np.ndarray      # (3L,) the actuator of each of those servos
    qpos: np.ndarray      # (3L,) the qpos address of each
    pos: slice            # torso origin, world, m
    xaxis: slice          # torso x axis, world
    zaxis: slice          # torso z axis, world
    torso: int            # contacts found between torso and floor
    feet: np.ndarray      # (L, 3) foot site, world, m
    feet_down: np.ndarray  # (L,) contacts found between each foot and the floor
    angles: np.ndarray    # (3L,) joint angles, rad

    @classmethod
    def of(cls, mujoco, model) -> "_Layout":
        present, ctrl, qpos = _servos(mujoco, model)
        legs = present[::3] // 3

        def adr(name: str) -> int:
            return int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)])

        from hexlab.gait import SERVO_NAMES

        three = lambda name: slice(adr(name), adr(name) + 3)  # noqa: E731
        return cls(legs=legs, present=present, ctrl=ctrl, qpos=qpos, pos=three("torso_pos"),
                   xaxis=three("torso_x"), zaxis=three("torso_z"), torso=adr("torso_floor"),
                   feet=np.array([[adr(f"{LEG_NAMES[leg]}_foot_pos") + i for i in range(3)] for leg in legs],
                                 dtype=np.intp).reshape(-1, 3),
                   feet_down=np.array([adr(f"{LEG_NAMES[leg]}_foot_floor") for leg in legs], dtype=np.intp),
                   angles=np.array([adr(f"{SERVO_NAMES[i]}_angle") for i in present], dtype=np.intp))


def _settle(mujoco, model, robot, o: PhysicsOptions, layout: _Layout, first_states, first_angles, steps: int):
    """Stand in the first pose for ``steps`` steps: ``(state, warmstart, readings)`` to walk on from.

    The robot is placed with its lowest foot 2 mm above the floor and its servos at
    (and commanded to) the first pose; ``readings`` are the sensors of the last step.
    """
    from hexlab.kinematics import leg_points

    data = mujoco.MjData(model)
    foot_z = leg_points(robot, robot.states_to_angles(first_states))[layout.legs, 3, 2].min() * 1e-3
    data.qpos[2] = -foot_z + o.foot_radius_mm * 1e-3 + 0.002
    data.qpos[3] = 1.0
    data.qpos[layout.qpos] = first_angles
    data.ctrl[layout.ctrl] = first_angles
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, nstep=steps)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, full))
    mujoco.mj_getState(model, data, state, full)
    return state, data.qacc_warmstart.copy(), data.sensordata.copy()


def _play(robot, sequences, o: PhysicsOptions, threads: int | None = None):
    """Play each ``(T_b, 18)`` state sequence through MuJoCo, a batch with ``mujoco.rollout``.

    Every walk settles in its first pose for ``initial_settle_s`` (walks with the same
    first pose share one settle: the same state, warm start included, so the result is
    the one each walk would reach alone, bit for bit), then holds each later pose's
    servo targets for ``settle_s``. The walks are rolled out together in C on
    ``threads`` threads (``mujoco.rollout`` releases the GIL), grouped by length so
    that little is padded, in calls of at most :data:`ROLLOUT_BYTES`.

    Returns:
        the model's :class:`_Layout`, and per walk ``(samples (T_b, S), fell_step)``:
        the sensor vector at the end of the settle and of every increment, and whether
        at any physics step of the walk after the settle the torso touched the floor or
        tilted beyond :data:`FALL_TILT_DEG`; and the wall-clock time of the batch (s).
    """
    mujoco = _mujoco()
    from mujoco import rollout

    model = mujoco.MjModel.from_xml_string(mjcf(robot, o))
    layout = _Layout.of(mujoco, model)
    n_settle = max(1, round(o.settle_s / o.timestep_s))
    n_first = max(1, round(o.initial_settle_s / o.timestep_s))
    sequences = [np.asarray(seq) for seq in sequences]
    controls = []  # (T_b, nu) servo targets, rad, in actuator order
    for seq in sequences:
        ctrl = np.zeros((len(seq), model.nu))
        ctrl[:, layout.ctrl] = np.deg2rad(commanded_angles(robot, robot.states_to_angles(seq)))[:, layout.present]
        controls.append(ctrl)
    t0 = time.perf_counter()
    keys = [seq[0].tobytes() for seq in sequences]
    starts: dict[bytes, tuple] = {}
    for key, seq, ctrl in zip(keys, sequences, controls):
        if key not in starts:
            starts[key] = _settle(mujoco, model, robot, o, layout, seq[0], ctrl[0, layout.ctrl], n_first)
    out: list = [None] * len(sequences)
    lengths = np.array([len(c) for c in controls])
    order = np.argsort(lengths, kind="stable")
    nu, nsens = model.nu, model.nsensordata
    threads = physics_threads() if threads is None else int(threads)
    threads = max(0, min(threads, len(sequences))) if threads > 1 else 0
    cos_fall = math.cos(math.radians(FALL_TILT_DEG))
    with rollout.Rollout(nthread=threads) as pool:
        datas = [mujoco.MjData(model) for _ in range(max(1, threads))]
        i = 0
        while i < len(order):
            j = i + 1  # the group: as many of the next (longer) walks as fit in ROLLOUT_BYTES
            while j < len(order) and (j + 1 - i) * (lengths[order[j]] - 1) * n_settle * (nu + nsens) * 8 <= ROLLOUT_BYTES:
                j += 1
            group = order[i:j]
            i = j
            nstep = int(lengths[group[-1]] - 1) * n_settle
            if nstep == 0:
                for b in group:
                    out[b] = (starts[keys[b]][2][None].copy(), False)
                continue
            ctrl = np.empty((len(group), nstep, nu))
            state = np.empty((len(group), len(starts[keys[group[0]]][0])))
            warm = np.empty((len(group), model.nv))
            for g, b in enumerate(group):
                held = (len(controls[b]) - 1) * n_settle
                ctrl[g, :held] = np.repeat(controls[b][1:], n_settle, axis=0)
                ctrl[g, held:] = controls[b][-1]  # a shorter walk holds its last pose
                state[g], warm[g], _ = starts[keys[b]]
            readings = np.empty((len(group), nstep, nsens))
            pool.rollout([model] * len(group), datas, state, ctrl, skip_checks=True, nstep=nstep,
                         initial_warmstart=warm, state=None, sensordata=readings, chunk_size=None)
            for g, b in enumerate(group):
                steps = (lengths[b] - 1) * n_settle
                first = starts[keys[b]][2]
                ends = n_settle * np.arange(1, lengths[b]) - 1
                walk = readings[g, :steps]
                fell = bool((walk[:, layout.torso] > 0).any() or (walk[:, layout.zaxis.start + 2] < cos_fall).any())
                out[b] = (np.concatenate([first[None], readings[g, ends]]), fell)
    return layout, out, time.perf_counter() - t0


def _run(robot, o: PhysicsOptions, layout: _Layout, samples: np.ndarray, traj_meta: tuple[int, int],
         wall: float) -> "PhysicsRun":
    """A :class:`PhysicsRun` from one walk's ``(T, S)`` sensor samples (see :func:`_play`)."""
    T = samples.shape[0]
    pos = samples[:, layout.pos]
    xaxis, zaxis = samples[:, layout.xaxis], samples[:, layout.zaxis]
    # per sample with the C library's atan2 and acos, as hexlab always has: numpy's SIMD loops round differently
    yaw = np.unwrap([math.atan2(a, b) for a, b in zip(xaxis[:, 1].tolist(), xaxis[:, 0].tolist())])
    tilt = np.array([math.degrees(math.acos(max(-1.0, min(1.0, z)))) for z in zaxis[:, 2].tolist()])
    legs = layout.legs
    feet = np.zeros((T, 6), dtype=bool)
    feet[:, legs] = samples[:, layout.feet_down] > 0
    torso_down = samples[:, layout.torso] > 0
    feet_xy = np.full((T, 6, 2), np.nan)
    feet_xy[:, legs] = samples[:, layout.feet[:, :2]]
    joints = np.full((T, 18), np.nan)
    joints[:, layout.present] = samples[:, layout.angles]
    c, s = math.cos(yaw[0]), math.sin(yaw[0])
    ex, ey = (pos[:, 0] - pos[0, 0]) * 1e3, (pos[:, 1] - pos[0, 1]) * 1e3
    # The start frame: x right, y ahead of the settled neutral pose.
    x = c * ex + s * ey
    y = -s * ex + c * ey
    fx, fy = (feet_xy[..., 0] - pos[0, 0]) * 1e3, (feet_xy[..., 1] - pos[0, 1]) * 1e3
    feet_xy = np.stack([c * fx + s * fy, -s * fx + c * fy], axis=-1)
    turn = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # world -> start frame
    rotation = turn @ np.stack([xaxis, np.cross(zaxis, xaxis), zaxis], axis=-1)
    n_settle = max(1, round(o.settle_s / o.timestep_s))
    n_first = max(1, round(o.initial_settle_s / o.timestep_s))
    return PhysicsRun(
        x_mm=x, y_mm=y, heading_deg=np.rad2deg(yaw - yaw[0]),
        height_mm=pos[:, 2] * 1e3 - o.foot_radius_mm + robot.base_height_mm,
        tilt_deg=tilt, feet_down=feet, feet_xy_mm=feet_xy, torso_down=torso_down,
        angles_deg=np.rad2deg(joints), cycle_start=int(traj_meta[0]), increments_per_cycle=int(traj_meta[1]),
        fell=bool(torso_down.any() or tilt.max() > FALL_TILT_DEG),
        sim_time_s=(n_first + (T - 1) * n_settle) * o.timestep_s, wall_time_s=wall, rotation=rotation,
    )


def walk_physics(robot, states, cycles: int = 3, options: PhysicsOptions | None = None, *,
                 sequences=None, threads: int | None = None, **overrides) -> tuple["PhysicsRun", ...]:
    """Walk a batch of gaits in MuJoCo, each on the kinematic model's increment sequence.

    Args:
        robot: a :class:`hexlab.Robot` (every walk uses the same one).
        states: ``(B, 18, 9)`` int LUTs (or one ``(18, 9)``).
        cycles: closed cycles after the lead-in, ``>= 1``.
        options: :class:`PhysicsOptions`; keyword ``overrides`` replace fields.
        sequences: ``B`` state sequences ``(T_b, 18)`` to play instead of each LUT's
            ``simulate(robot, lut, cycles).trajectory.states`` (the LUTs still give the
            cycle bookkeeping).
        threads: rollout threads (default :func:`physics_threads`; 0 or 1: the calling thread).

    Returns:
        ``B`` :class:`PhysicsRun`, in order; each one's ``wall_time_s`` is its share of
        the batch's wall-clock time. The result does not depend on ``threads`` or on the
        batch a gait is walked in.
    """
    from hexlab.gait import check_states
    from hexlab.motion import simulate

    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or not 1 <= cycles <= 10_000:
        raise InvalidInputError(f"cycles must be an integer in 1..10000, got {cycles!r}")
    o = _options(options, overrides)
    arr = check_states(states, n_states=robot.states).reshape(-1, 18, 9)
    trajs = [simulate(robot, Gait(lut), cycles=int(cycles)).trajectory for lut in arr]
    if sequences is None:
        sequences = [t.states for t in trajs]
    elif len(sequences) != len(arr):
        raise InvalidInputError(f"sequences must give one state sequence per gait ({len(arr)}), got {len(sequences)}")
    layout, walks, wall = _play(robot, list(sequences), o, threads)
    share = wall / max(1, len(arr))
    return tuple(_run(robot, o, layout, samples, (t.cycle_start, t.increments_per_cycle), share)
                 for (samples, _), t in zip(walks, trajs))


def simulate_physics(robot, gait: Gait, cycles: int = 3, options: PhysicsOptions | None = None,
                     *, states: np.ndarray | None = None, **overrides) -> PhysicsRun:
    """Play the kinematic model's increment sequence of ``gait`` through MuJoCo (a batch of one).

    Args:
        robot: a :class:`hexlab.Robot`.
        gait: a :class:`hexlab.Gait`.
        cycles: closed cycles after the lead-in.
        options: :class:`PhysicsOptions`; keyword ``overrides`` replace fields.
        states: the ``(T, 18)`` sequence to play (default: ``simulate(robot, gait,
            cycles).trajectory.states``).
    """
    return walk_physics(robot, gait.states, cycles, options, threads=0,
                        sequences=None if states is None else [np.asarray(states)], **overrides)[0]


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
        measured sliding; ``physics`` also ``fell``), ``distance_ratio`` (MuJoCo / model distance) and
        ``direction_error_deg`` (angle between the two displacements, 0..180; both ``None`` when the
        model moves under 1 mm), ``options``, ``wall_time_s``, ``wall_time_per_cycle_s``, ``walk`` (the
        :class:`PhysicsRun`, for a 3-D replay: :meth:`PhysicsRun.points`) and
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
    moved = model["distance_mm"] > 1.0
    turn = math.degrees(math.atan2(physics["dy_mm"], physics["dx_mm"]) - math.atan2(model["dy_mm"], model["dx_mm"]))
    return {
        "gait": gait.name or "gait", "robot": robot.name, "cycles": int(cycles), "increments": int(len(traj)),
        "model": model, "physics": physics,
        "distance_ratio": physics["distance_mm"] / model["distance_mm"] if moved else None,
        "direction_error_deg": abs((turn + 180.0) % 360.0 - 180.0) if moved else None, "walk": run,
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


def evaluate_physics(robot, states, cycles: int = 1, options: PhysicsOptions | None = None, *,
                     threads: int | None = None, **overrides) -> CycleSummary:
    """The MuJoCo counterpart of :func:`hexlab.evaluate_gaits`: walk each LUT ``cycles`` cycles.

    Args:
        states: ``(B, 18, 9)`` int LUTs (or one ``(18, 9)``).
        cycles: cycles walked after the lead-in; the last is summarised (:func:`cycle_summary`).
        threads: rollout threads (:func:`walk_physics`).

    Returns:
        :class:`~hexlab.summary.CycleSummary` of ``B`` gaits (any fitness strategy scores it).
    """
    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or cycles < 1:
        raise InvalidInputError(f"cycles must be an integer >= 1, got {cycles!r}")
    runs = walk_physics(robot, states, int(cycles), options, threads=threads, **overrides)
    return CycleSummary.concatenate([cycle_summary(run) for run in runs])
