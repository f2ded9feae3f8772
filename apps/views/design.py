"""Design page: a gait from a few parameters (pattern, duty factor, stride, lift, direction, turn), via IK."""

import numpy as np
import pandas as pd
import streamlit as st

import hexlab
from hexlab.designer import DESIGN_DUTY, PATTERNS, GaitDesign, design_gait, intended_motion
from hexlab.gait import gait_to_csv
from hexlab.viz import path_figure, trajectory_html

import common

ss = st.session_state
robot = common.robot()
VIEW_PX = 440
CUSTOM = "custom phase offsets"
#: Duty factor choices: S of 9 transitions on the ground.
DUTIES = {f"{s}/9 ({s / 9:.2f})": s / 9 for s in range(1, 8)}


def design_from_widgets() -> GaitDesign:
    """The :class:`GaitDesign` the widgets describe (raises HexlabError on bad values)."""
    if ss["design_pattern"] == CUSTOM:
        pattern = tuple(int(ss[f"design_offset_{leg}"]) for leg in range(6))
    else:
        pattern = ss["design_pattern"]
    return GaitDesign(pattern=pattern, duty_factor=DUTIES[ss["design_duty"]], stride_mm=float(ss["design_stride"]),
                      lift_mm=float(ss["design_lift"]), direction_deg=float(ss["design_direction"]),
                      turn_deg=float(ss["design_turn"]), stance_mm=float(ss["design_stance"]),
                      height_mm=float(ss["design_height"]))


def open_in_gait_page() -> None:
    made = ss.get("designed")
    if made is not None:
        common.set_gait(made.gait, f"Opened the designed gait '{common.text(made.gait.name)}'.")


def neutral_stance() -> tuple[float, float]:
    pose = hexlab.static_pose(robot, np.zeros((6, 3)))
    feet = pose.body_points[:, 3]
    return float(np.hypot(feet[:, 0], feet[:, 1]).mean()), float(pose.height_mm)


def controls() -> None:
    stance, height = neutral_stance()
    ss.setdefault("design_stance", round(stance, 1))
    ss.setdefault("design_height", round(height, 1))
    st.selectbox("Pattern: when each leg lifts", [*PATTERNS, CUSTOM], key="design_pattern")
    if ss["design_pattern"] == CUSTOM:
        cols = st.columns(6)
        for leg, col in enumerate(cols):
            col.number_input(hexlab.LEG_NAMES[leg], min_value=0, max_value=8, step=1, key=f"design_offset_{leg}",
                             value=PATTERNS["tripod"][leg])
    st.select_slider("Duty factor: transitions on the ground", list(DUTIES), key="design_duty",
                     value=next(k for k, v in DUTIES.items() if abs(v - DESIGN_DUTY) < 1e-9),
                     help="4/9 lets a foot lift straight up, move in the air and come straight down; "
                          "7/9 is the presets' (lift and swing in one transition).")
    st.slider("Stride: foot stroke on the ground (mm)", 0.0, 120.0, 60.0, 5.0, key="design_stride")
    st.slider("Lift (mm)", 0.0, 40.0, 20.0, 1.0, key="design_lift")
    st.slider("Direction of travel (°, left +)", -180.0, 180.0, 0.0, 5.0, key="design_direction")
    st.slider("Turn per cycle (°, left +)", -40.0, 40.0, 0.0, 1.0, key="design_turn")
    st.number_input("Stance: foot distance from the centre (mm)", step=1.0, key="design_stance")
    st.number_input("Body height, eq. 12 (mm)", step=1.0, key="design_height")


st.title("Design")
st.caption("Hand-tune a gait the way the paper's question needs: choose when each leg lifts, how long it pushes, "
           "how far and which way. The designer moves every supporting foot by the inverse of one body motion per "
           "transition, solves the angles by inverse kinematics and snaps them to the 4.5° state grid; the model "
           "then shows what the look-up table really does.")

left, right = st.columns([1, 1.6], gap="medium")
with left:
    controls()
with right:
    try:
        made = design_gait(robot, design_from_widgets())
    except hexlab.HexlabError as err:
        ss.pop("designed", None)
        st.error(f"Cannot design this gait: {common.user_error(err)}")
        st.stop()
    ss["designed"] = made
    sim = hexlab.simulate(robot, made.gait, cycles=3)
    got = sim.summary
    want = intended_motion(made.design)
    table = pd.DataFrame({
        "asked": [want["rho_mm"], want["direction_deg"], want["heading_change_deg"]],
        "model": [float(got.rho_mm[0]), float(got.direction_deg[0]), float(got.heading_change_deg[0])],
    }, index=["distance per cycle (mm)", "direction (°, left +)", "turn per cycle (°, left +)"]).round(2)
    m = [*st.columns(2), *st.columns(2)]  # 2 x 2: no label or value cut off at 1280 px
    m[0].metric("Direction, model", f"{float(got.direction_deg[0]):+.1f}°",
                help=f"asked {want['direction_deg']:+.1f}° (the chord of the cycle's arc)")
    m[1].metric("Turn per cycle, model", f"{float(got.heading_change_deg[0]):+.1f}°")
    m[2].metric("Steps per cycle", f"{int(got.steps[0])}")
    m[3].metric("Grid foot error", f"{made.max_foot_error_mm:.1f} mm",
                help=f"largest distance of a snapped foot from its designed place (mean {made.mean_foot_error_mm:.1f} mm)")
    tr = sim.trajectory
    st.iframe(trajectory_html(tr, fps=20, height_px=VIEW_PX), height=VIEW_PX + 10)
    st.dataframe(table, key="design_table")
    row = st.columns(2)
    row[0].button("Open in the Gait page", key="design_open", on_click=open_in_gait_page)
    row[1].download_button("Download CSV", key="design_csv", data=gait_to_csv(made.gait),
                           file_name="designed_gait.csv", mime="text/csv", on_click="ignore")
    path = hexlab.extrapolate_path(got, 100)[0]
    st.plotly_chart(path_figure({made.gait.name: path}, title="Path over 100 cycles"), key="design_path")
