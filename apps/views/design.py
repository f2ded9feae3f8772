"""Design page: a gait from a few parameters (pattern, duty factor, stride, lift, direction, turn), via IK."""

import numpy as np
import pandas as pd
import streamlit as st

import hexlab
from hexlab.designer import (DESIGN_DUTY, PATTERNS, GaitDesign, design_gait, intended_motion, pushing_transitions,
                             stance_transitions)
from hexlab.gait import gait_to_csv
from hexlab.viz import path_figure

import common
from viewer_component import walk_viewer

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


#: The sliders a failed design can be eased with: (widget key, label, the value to ease it towards).
EASE = (("design_stride", "Stride", 0.0), ("design_turn", "Turn per cycle", 0.0), ("design_lift", "Lift", 0.0),
        ("design_direction", "Direction of travel", 0.0))


def easing(failed: GaitDesign) -> list[str]:
    """For each slider of :data:`EASE`, the nearest setting (the others kept) at which the design can be made,
    as "Stride to 65 mm": what to move, and how far, instead of only the leg and angle that failed."""
    steps = {"design_stride": 5.0, "design_turn": 1.0, "design_lift": 1.0, "design_direction": 5.0}
    field = {"design_stride": "stride_mm", "design_turn": "turn_deg", "design_lift": "lift_mm",
             "design_direction": "direction_deg"}
    units = {"design_stride": " mm", "design_turn": "°", "design_lift": " mm", "design_direction": "°"}
    found = []
    for key, label, towards in EASE:
        start = float(getattr(failed, field[key]))
        gap = start - towards
        for k in range(1, int(abs(gap) / steps[key] + 1e-9) + 1):
            value = start - np.sign(gap) * k * steps[key]
            try:
                design_gait(robot, GaitDesign(**{**vars(failed), field[key]: value}))
            except hexlab.HexlabError:
                continue
            found.append(f"**{label}** to {value:g}{units[key]}")
            break
    return found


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
        design = design_from_widgets()
    except hexlab.HexlabError as err:
        ss.pop("designed", None)
        st.error(f"Cannot design this gait: {common.user_error(err)}")
        st.stop()
    try:
        made = design_gait(robot, design)
    except hexlab.HexlabError as err:
        ss.pop("designed", None)
        hints = easing(design)
        st.error(f"Cannot design this gait: {common.user_error(err)}")
        st.info(("A foot would have to go where its leg cannot reach. Move one slider: "
                 + ", or ".join(hints) + " (each with the others as they are).") if hints else
                "A foot would have to go where its leg cannot reach: make the stride, the turn or the lift smaller.")
        st.stop()
    ss["designed"] = made
    sim = common.simulation(robot, made.gait, 3)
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
    walk_viewer(common.walk(robot, made.gait, 3), height_px=VIEW_PX, key="design_walk")
    st.dataframe(table, key="design_table")
    pushing, on_ground = int(pushing_transitions(design.pattern, design.duty_factor).sum()), stance_transitions(
        design.duty_factor)
    st.caption(f"Asked distance: a foot pushes the body by the stride over its {on_ground} transitions on the "
               f"ground, {design.stride_mm:g} / {on_ground} = {design.stride_mm / on_ground:.1f} mm a transition, and "
               f"some foot pushes in {pushing} of the 9 transitions: about {pushing} × "
               f"{design.stride_mm / on_ground:.1f} = {want['rho_mm']:.0f} mm per cycle (less when it turns).")
    row = st.columns(2)
    if row[0].button("Open in the Gait page", key="design_open"):
        common.set_gait(made.gait, f"Opened the designed gait '{common.text(made.gait.name)}'.")
        st.switch_page("views/gait.py")
    row[1].download_button("Download CSV", key="design_csv", data=gait_to_csv(made.gait),
                           file_name="designed_gait.csv", mime="text/csv", on_click="ignore")
    path = hexlab.extrapolate_path(got, 100)[0]
    st.plotly_chart(path_figure({made.gait.name: path}, title="Path over 100 cycles"), key="design_path")
