"""Robot page: edit the robot's dimensions and joint zeros, see its neutral pose, use it on every page."""

import numpy as np
import streamlit as st

import hexlab
from hexlab.robot import parse_robot, robot_from_dict, robot_to_toml
from hexlab.viz import pose_update, viewer_scene

import common
from viewer_component import pose_viewer

ss = st.session_state
VIEW_PX = 420
#: Editable fields: (table, key, label, step). Bounds are the library's (hexlab.robot), not the widgets'.
FIELDS = [
    ("body", "radius_mm", "Body radius: centre to pelvis axis (mm)", 1.0),
    ("body", "base_height_mm", "Base height, eq. 12 (mm)", 1.0),
    ("leg", "coxa_mm", "Coxa: pelvis to hip (mm)", 1.0),
    ("leg", "femur_mm", "Femur: hip to knee (mm)", 1.0),
    ("leg", "tibia_mm", "Tibia: knee to foot (mm)", 1.0),
    ("servo", "pelvis_zero_deg", "Pelvis at 0°: from radial, CCW + (°)", 0.5),
    ("servo", "hip_zero_deg", "Hip at 0°: femur elevation, up + (°)", 0.5),
    ("servo", "knee_zero_deg", "Knee at 0°: tibia from femur, up + (°)", 0.5),
]


#: The leg mounting angles, in the robot file's leg order (deg, CCW from the body's x axis).
LEGS = ("FR", "MR", "RR", "FL", "ML", "RL")


def field_key(key: str) -> str:
    return f"robot_{key}"


def load_into_widgets(robot: hexlab.Robot) -> None:
    doc = robot.to_dict()
    ss["robot_name"] = robot.name
    for table, key, _, _ in FIELDS:
        ss[field_key(key)] = float(doc[table][key])
    for leg, angle in zip(LEGS, doc["body"]["leg_mount_deg"]):
        ss[field_key(f"mount_{leg}")] = float(angle)
    ss[field_key("step_deg")] = float(doc["servo"]["step_deg"])


def draft_doc() -> dict:
    """The robot file the widgets describe (the current robot's other fields kept)."""
    base = common.robot()
    doc = base.to_dict()
    doc["name"] = ss.get("robot_name", base.name)
    for table, key, _, _ in FIELDS:
        doc[table][key] = float(ss[field_key(key)])
    doc["body"]["leg_mount_deg"] = [float(ss[field_key(f"mount_{leg}")]) for leg in LEGS]
    doc["servo"]["step_deg"] = float(ss[field_key("step_deg")])
    if doc["name"] != base.name or doc != {**base.to_dict(), "name": doc["name"]}:
        doc["description"] = f"{doc['name']} (edited in the hexlab app from {base.name})"
    if base.ssc32 is not None:
        doc["ssc32"] = base.ssc32.to_dict()
    return doc


def use_draft() -> None:
    try:
        robot = robot_from_dict(draft_doc(), source="the Robot page")
    except hexlab.HexlabError as err:
        ss["robot_notice"] = ("error", f"Not used: {common.user_error(err)}")
        return
    common.set_robot(robot)
    ss["robot_notice"] = ("success", f"Every page now uses robot '{common.text(robot.name)}'.")


def reset_default() -> None:
    common.set_robot(None)
    load_into_widgets(hexlab.default_robot())
    ss["robot_notice"] = ("success", "Every page uses the default CH3-R stand-in again.")


def on_upload() -> None:
    upload = ss.get("robot_upload")
    if upload is None:
        return
    try:  # the file loader's checks: size, UTF-8 with or without a BOM, nesting, physical bounds
        robot = parse_robot(upload.getvalue(), source=upload.name)
    except hexlab.HexlabError as err:
        ss["robot_notice"] = ("error", f"Not loaded: {common.user_error(err)}")
        return
    common.set_robot(robot)
    load_into_widgets(robot)
    ss["robot_notice"] = ("success", f"Loaded {common.text(upload.name)}: every page now uses robot "
                                     f"'{common.text(robot.name)}'.")


if field_key("femur_mm") not in ss or field_key("step_deg") not in ss:
    load_into_widgets(common.robot())

st.title("Robot")
current = common.robot()
current_states = current.states
st.caption(f"Every page uses robot **{common.text(current.name)}** ({common.text(current.description)}). "
           "Edit its dimensions and joint zeros, check the neutral pose (every servo at 0°), then use it everywhere "
           "or download its TOML file (`hexlab ... --robot FILE`). Values are checked by hexlab's robot loader.")
try:
    draft, problem = robot_from_dict(draft_doc(), source="the Robot page"), None
except hexlab.HexlabError as err:
    draft, problem = None, f"Not a valid robot: {common.user_error(err)}"

edit, view = st.columns([1, 1.3], gap="medium")
with edit:
    st.text_input("Name", key="robot_name")
    for table, key, label, step in FIELDS:
        st.number_input(label, key=field_key(key), step=step, format="%.1f")
    with st.expander("Leg mounting angles and servo step"):
        st.caption("Where each pelvis sits on the body circle (°, counter-clockwise from the body's x axis, "
                   "the paper's 60° spacing by default), and the servo step per LUT state (the paper: 4.5°; "
                   f"{current_states} states).")
        cols = st.columns(3)
        for i, leg in enumerate(LEGS):
            cols[i % 3].number_input(f"{leg} mount (°)", key=field_key(f"mount_{leg}"), step=1.0, format="%.1f")
        st.number_input("Servo step per state (°)", key=field_key("step_deg"), step=0.5, format="%.2f")
    if problem:  # next to the fields, where the student just typed
        st.error(problem)
    st.button("Use this robot on every page", key="robot_use", on_click=use_draft, type="primary")
    st.button("Back to the default robot", key="robot_reset", on_click=reset_default)
    st.file_uploader("Or load a robot file (.toml)", type=["toml"], key="robot_upload", on_change=on_upload)
    notice = ss.pop("robot_notice", None)
    if notice:  # under the buttons that caused it
        getattr(st, notice[0])(notice[1])

with view:
    shown = draft if draft is not None else current  # an invalid edit keeps the robot in use on view
    pose = hexlab.static_pose(shown, np.zeros((6, 3)))
    m = [*st.columns(2), *st.columns(2)]  # 2 x 2: no value cut off at 1280 px
    m[0].metric("Neutral height", f"{float(pose.height_mm):.1f} mm")
    m[1].metric("Tilt", f"{float(pose.tilt_deg):.1f}°")
    m[2].metric("Feet down", f"{int(pose.support.sum())}")
    m[3].metric("Stable", "yes" if bool(pose.stable) else "no")
    feet = pose.body_points[:, 3]
    state = ("the robot in use: the edit on the left is not valid" if draft is None else
             "" if draft.to_dict() == current.to_dict() else "**not in use yet**")
    st.caption(f"Neutral feet {np.hypot(feet[:, 0], feet[:, 1]).mean():.1f} mm from the centre and "
               f"{-feet[:, 2].mean():.1f} mm below the joint plane; joint range "
               f"{shown.state_angles_deg[0]:g}..{shown.state_angles_deg[-1]:g}°" + (f" · {state}" if state else ""))
    scene = viewer_scene(pose.points, pose.support)  # a new geometry rebuilds it; the camera stays
    pose_viewer(scene, pose_update(pose.points, pose.support, scene=scene, triangle=pose.triangle),
                height_px=VIEW_PX, key="robot_view")
    if draft is not None:
        st.download_button("Download robot TOML", key="robot_toml", data=robot_to_toml(draft),
                           file_name=f"{draft.name}.toml", mime="application/toml", on_click="ignore")
