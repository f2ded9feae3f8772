"""Pose page: 18 servo sliders and the static model's answer (the paper's Figure 3)."""

import numpy as np
import streamlit as st

import hexlab
from hexlab.viz import pose_update, viewer_scene

import common
from body_pose import body_pose_panel
from viewer_component import pose_viewer

ss = st.session_state
robot = common.robot()
grid = robot.state_angles_deg  # (states,) deg, the LUT grid (4.5 deg steps)
LEG_TITLES = {"FR": "front right", "MR": "middle right", "RR": "rear right",
              "FL": "front left", "ML": "middle left", "RL": "rear left"}
VIEW_PX = 480


def slider_key(leg: int, joint: int) -> str:
    return f"pose_{hexlab.LEG_NAMES[leg]}_{hexlab.JOINT_NAMES[joint]}"


@st.cache_data(show_spinner=False)
def neutral_scene(robot_key: str) -> dict:
    """The 3-D viewer's scene, built once per robot from its neutral pose (grid, camera, link cylinders)."""
    neutral = hexlab.static_pose(robot, np.zeros((6, 3)))
    return viewer_scene(neutral.points, neutral.support)


def pose_presets() -> dict[str, np.ndarray]:
    """Name -> (6, 3) deg: neutral, then every static position of every preset gait."""
    out = {"neutral (all servos 0°)": np.zeros((6, 3))}
    for name in hexlab.preset_names():
        angles = robot.states_to_angles(hexlab.load_preset(name).states)  # (18, 9) deg
        for col in range(angles.shape[1]):
            out[f"{name} gait, position {col + 1}"] = angles[:, col].reshape(6, 3)
    return out


def set_pose(angles) -> None:
    angles = np.asarray(angles, dtype=float).reshape(6, 3)
    ss["pose_deg"] = angles.tolist()
    for leg in range(6):
        for joint in range(3):
            ss[slider_key(leg, joint)] = float(angles[leg, joint])


def on_slide(leg: int, joint: int) -> None:
    ss["pose_deg"][leg][joint] = float(ss[slider_key(leg, joint)])
    ss["pose_preset"] = None  # no longer that preset


def reset() -> None:
    set_pose(np.zeros((6, 3)))
    ss["pose_preset"] = None


def apply_preset() -> None:
    """Choosing a preset applies it (one click)."""
    if ss.get("pose_preset") is not None:
        set_pose(pose_presets()[ss["pose_preset"]])


if "pose_deg" not in ss:
    ss["pose_deg"] = np.zeros((6, 3)).tolist()
for leg in range(6):  # widget state is dropped while another page is shown: restore it
    for joint in range(3):
        ss.setdefault(slider_key(leg, joint), float(ss["pose_deg"][leg][joint]))

st.title("Pose")
st.caption("Set the 18 servo angles and see where the robot comes to rest: the static model finds the "
           "support triangle, tilts the body onto it and measures height and stability (paper §2.1, Figure 3). "
           "Drag in the 3-D view to orbit, scroll to zoom.")

angles = np.asarray(ss["pose_deg"], dtype=float)
pose = hexlab.static_pose(robot, angles)

left, right = st.columns([1, 1.35], gap="medium")
with right:  # the 3-D view first: in sight at 1280 x 800 without scrolling
    scene = neutral_scene(common.robot_key(robot))  # the browser keeps the viewer loaded and gets only the pose's transforms
    pose_viewer(scene, pose_update(pose.points, pose.support, scene=scene, triangle=pose.triangle), height_px=VIEW_PX,
                key="pose_view")
    feet = [hexlab.LEG_NAMES[i] for i in np.flatnonzero(pose.support)]
    tri = [hexlab.LEG_NAMES[i] for i in np.asarray(pose.triangle)]
    st.caption(f"Feet on the ground (magenta): {', '.join(feet) or 'none'} · support triangle: {', '.join(tri)} · "
               "each leg's name is on the body beside it · θ is measured from straight ahead, counter-clockwise "
               "(the raised side).")
    m = [*st.columns(2), *st.columns(2)]  # 2 x 2: no value cut off at 1280 px
    m[0].metric("Tilt φ", f"{float(pose.tilt_deg):.1f}°")
    m[1].metric("Tilt direction θ", f"{float(pose.tilt_direction_deg):.1f}°")
    m[2].metric("Height", f"{float(pose.height_mm):.1f} mm")
    m[3].metric("Stable", "yes" if bool(pose.stable) else "no — tips over")
with left:
    top = st.columns([1.5, 1], vertical_alignment="bottom")
    top[0].selectbox("Preset pose (applied when chosen)", list(pose_presets()), key="pose_preset", index=None,
                     placeholder="neutral, or a position of a preset gait", on_change=apply_preset)
    top[1].button("Reset to neutral", key="pose_reset", on_click=reset, width="stretch")
    with st.expander("Body pose by inverse kinematics: height, roll, pitch, yaw, shift, stance"):
        body_pose_panel(robot, set_pose)
    sides = st.columns(2)
    for side, legs in zip(sides, ((0, 1, 2), (3, 4, 5))):
        with side:
            for leg in legs:
                name = hexlab.LEG_NAMES[leg]
                st.markdown(f"**{name}** · {LEG_TITLES.get(name, '')}")
                for joint, jname in enumerate(hexlab.JOINT_NAMES):
                    st.slider(f"{name} {jname}", min_value=float(grid[0]), max_value=float(grid[-1]),
                              step=float(robot.step_deg), format="%.1f°", key=slider_key(leg, joint),
                              on_change=on_slide, args=(leg, joint))
