"""The Pose page's body-pose controls: height, roll, pitch, yaw, shift and stance -> IK -> the 4.5 deg grid.

Only Streamlit wiring; the model work is :func:`hexlab.ik.body_pose_feet`,
:func:`hexlab.inverse_kinematics` and :func:`hexlab.ik.nearest_grid_pose`.
Session keys: ``body_<field>`` (the sliders) and ``body_pose_result`` (the last solve).
"""

from __future__ import annotations

import numpy as np
import streamlit as st

import hexlab
from hexlab.ik import body_pose_feet, nearest_grid_pose

#: (field, label, offset range from the neutral value, step); heights and stance are relative to neutral.
CONTROLS = [
    ("height_mm", "Body height (mm)", (-30.0, 30.0), 1.0),
    ("roll_deg", "Roll: right side down + (°)", (-15.0, 15.0), 0.5),
    ("pitch_deg", "Pitch: nose up + (°)", (-15.0, 15.0), 0.5),
    ("yaw_deg", "Yaw: to the left + (°)", (-20.0, 20.0), 0.5),
    ("shift_x_mm", "Shift right + (mm)", (-40.0, 40.0), 1.0),
    ("shift_y_mm", "Shift ahead + (mm)", (-40.0, 40.0), 1.0),
    ("stance_mm", "Stance: foot distance from the centre (mm)", (-60.0, 40.0), 1.0),
]


def neutral_values(robot) -> dict[str, float]:
    pose = hexlab.static_pose(robot, np.zeros((6, 3)))
    feet = pose.body_points[:, 3]
    return {"height_mm": round(float(pose.height_mm), 1), "stance_mm": round(float(np.hypot(*feet[:, :2].T).mean()), 1)}


def solve(robot) -> dict:
    """Solve the sliders' body pose; returns what to show (and the snapped angles if reachable)."""
    ss = st.session_state
    asked = {field: float(ss[f"body_{field}"]) for field, *_ in CONTROLS}
    feet = body_pose_feet(robot, **asked)
    sol = hexlab.inverse_kinematics(robot, feet)
    if not sol.reachable.all():
        return {"asked": asked, "error": sol.explain()}
    grid = nearest_grid_pose(robot, feet, sol.angles_deg)
    exact = hexlab.static_pose(robot, sol.angles_deg)
    return {"asked": asked, "angles": grid.angles_deg, "foot_error_mm": float(grid.foot_error_mm.max()),
            "exact_height_mm": float(exact.height_mm), "exact_tilt_deg": float(exact.tilt_deg)}


def body_pose_panel(robot, set_pose) -> None:
    """Sliders for a body pose; each change solves it and hands the snapped angles to ``set_pose``."""
    ss = st.session_state
    neutral = neutral_values(robot)

    def on_change() -> None:
        result = solve(robot)
        ss["body_pose_result"] = result
        if "angles" in result:
            set_pose(result["angles"])

    def reset() -> None:
        for field, *_ in CONTROLS:
            ss[f"body_{field}"] = neutral.get(field, 0.0)
        on_change()

    cols = st.columns(2)  # (in the Pose page's left column: two sliders a row, no label cut off at 1280 px)
    for i, (field, label, (lo, hi), step) in enumerate(CONTROLS):
        base = neutral.get(field, 0.0)
        ss.setdefault(f"body_{field}", base)
        cols[i % 2].slider(label, base + lo, base + hi, step=step, key=f"body_{field}", on_change=on_change)
    cols[1].button("Neutral body pose", key="body_reset", on_click=reset)
    result = ss.get("body_pose_result")
    if not result:
        st.caption("Move a slider: the feet stay planted and inverse kinematics finds the 18 angles, "
                   "snapped to the 4.5° grid.")
    elif "error" in result:
        st.error("Out of reach, the pose is unchanged: " + "; ".join(result["error"]))
    else:
        st.caption(f"Solved exactly by IK: height {result['exact_height_mm']:.1f} mm, tilt "
                   f"{result['exact_tilt_deg']:.1f}°. Snapped to the 4.5° grid, a foot moves by up to "
                   f"{result['foot_error_mm']:.1f} mm — the readouts above show where the snapped robot "
                   "really comes to rest.")
