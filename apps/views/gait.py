"""Gait page: edit the 18 x 9 look-up table, load/save it, and watch it walk (Figures 4, 5, 7, 8)."""

import time
from pathlib import Path

import numpy as np
import pandas as pd
import streamlit as st

import hexlab
from hexlab import extras
from hexlab.fitness import component_label, explain_score
from hexlab.runs import score_report
from hexlab.gait import SERVO_NAMES, gait_to_csv, gait_to_json
from hexlab.physics import compare_physics
from hexlab.runs import best_gait
from hexlab.ssc32 import commands_text, export_ssc32
from hexlab.viz import lut_figure, motion_figure, path_figure, physics_figure, support_figure, walk_html

import common
from viewer_component import walk_viewer

ss = st.session_state
robot = common.robot()
COLUMNS = [f"p{i}" for i in range(1, 10)]
#: The paper's arena (section 4): 100 cycles, boundaries at x = +-30 cm, target 1 m ahead.
PATH_CYCLES, BOUNDARY_MM, TARGET_MM = 100, 300.0, 1000.0
VIEW_PX = 460
SSC32_MODES = {"static position": "position", "increment": "increment"}


# ------------------------------------------------------------------ callbacks (run before the page)


def load_preset() -> None:
    name = ss["gait_preset"]
    common.set_gait(hexlab.load_preset(name), f"Loaded preset gait '{name}'.", where="load")


def load_run_best() -> None:
    label = ss.get("gait_run")
    runs = common.saved_runs()
    if label not in runs:
        common.notify("error", "That run record is no longer there.", where="load")
        return
    try:
        gait = best_gait(runs[label])
    except hexlab.HexlabError as err:
        common.notify("error", f"Not loaded: {common.user_error(err)}. The current gait is unchanged.", where="load")
        return
    common.set_gait(gait, f"Loaded the best gait of run {common.text(runs[label].name)}.", where="load")


def on_upload(key: str) -> None:
    upload = ss.get(key)
    if upload is None:
        return
    # A fresh uploader next time: the file shown would otherwise outlive the gait it loaded,
    # and a second file dropped on a used uploader is not always reported.
    ss["upload_version"] = ss.get("upload_version", 0) + 1
    fmt = Path(upload.name).suffix.lower().lstrip(".")
    try:
        gait = hexlab.parse_gait(upload.getvalue(), fmt=fmt, name=Path(upload.name).stem, source=upload.name)
    except hexlab.GaitFileError as err:
        common.notify("error", f"Not loaded: {common.user_error(err)}. The current gait is unchanged.", where="load")
        return
    common.set_gait(gait, f"Loaded {common.text(upload.name)}.", where="load")


def set_entry() -> None:
    states = np.array(common.current_gait().states)
    servo, col = SERVO_NAMES.index(ss["entry_servo"]), int(ss["entry_position"]) - 1
    states[servo, col] = int(ss["entry_state"])
    common.set_gait(hexlab.Gait(states, name=common.current_gait().name), None)


def editor_key() -> str:
    return f"lut_editor_{ss.get('gait_version', 0)}"


def lut_base(gait: hexlab.Gait) -> pd.DataFrame:
    """The grid editor's data for this gait version: made once, then the same frame on every rerun."""
    version = ss.get("gait_version", 0)
    if ss.get("lut_base", (None,))[0] != version:
        table = pd.DataFrame(np.asarray(gait.states).astype(str), index=list(SERVO_NAMES), columns=COLUMNS)
        ss["lut_base"] = (version, table)
    return ss["lut_base"][1]


def parse_state(text) -> int:
    """A grid cell's text as a servo state, else ValueError saying why."""
    cell = str(text if text is not None else "").strip()
    if not cell:
        raise ValueError("empty")
    try:
        value = float(cell)
    except ValueError:
        raise ValueError(f"{cell!r} is not a number") from None
    if value != round(value):
        raise ValueError(f"{cell} is not a whole number")
    if not 0 <= value <= robot.states - 1:
        raise ValueError(f"{cell} is outside 0…{robot.states - 1}")
    return int(value)


def on_grid_edit(key: str) -> None:
    """Apply the grid's edits (all of them, relative to its data) to the gait; refuse invalid cells."""
    base = ss["lut_base"][1]
    states = base.to_numpy(dtype=int)
    problems = []
    for row, cells in ss[key]["edited_rows"].items():
        for col, value in cells.items():
            try:
                states[int(row), COLUMNS.index(col)] = parse_state(value)
            except ValueError as err:
                problems.append(f"{SERVO_NAMES[int(row)]} {col}: {err}")
    old = common.current_gait()
    gait = hexlab.Gait(states, name=old.name)
    if problems:  # show the table as applied: a fresh editor from the valid values
        common.set_gait(gait)  # (no Undo entry if nothing valid changed)
        ss["grid_notice"] = ("error", f"Not applied — {'; '.join(problems)}. A state is a whole number "
                                      f"0…{robot.states - 1} (10 = 0°, {robot.step_deg:g}° per step); "
                                      "the other cells are kept.")
    elif gait != old:
        common.remember(old)
        ss["gait"] = gait  # same version: the editor keeps its data and its edits


def undo() -> None:
    if not common.undo_gait():
        common.notify("info", "Nothing to undo.", where="edit")


def mirror() -> None:
    try:
        common.set_gait(common.current_gait().mirrored(), "Mirrored left and right.", where="edit")
    except hexlab.HexlabError as err:
        common.notify("error", common.user_error(err), where="edit")


def random_gait() -> None:
    seed = int(ss["random_seed"])
    common.set_gait(hexlab.Gait.random(np.random.default_rng(seed), name=f"random s{seed}"),
                    f"Drew a random gait with seed {seed}.", where="edit")


def _number(value: float, unit: str) -> str:
    if unit in ("", "steps") and float(value) == round(float(value)):
        return f"{int(round(value))}"
    if unit == "mm":
        return f"{value:,.0f} mm"
    return f"{value:.1f}" + (f" {unit}" if unit else "")


def score_table(scores: dict) -> pd.DataFrame:
    """Rows: the total and every component, with labels and units (``hexlab.fitness.component_label``);
    columns: strategies; "—" where a strategy has no such component."""
    rows = {"fitness": {name: f"{item['total']:.1f} %" for name, item in scores.items()}}
    for name, item in scores.items():
        for key, value in item["components"].items():
            label, unit = component_label(key, item["params"])
            rows.setdefault(label + (f" ({unit})" if unit and unit not in ("%", "points", "mm") else ""), {})[name] = (
                _number(value, unit))
    return pd.DataFrame(rows).T.reindex(columns=list(scores)).fillna("—")


def physics_table(result: dict) -> pd.DataFrame:
    rows = {"forward dy (mm)": "dy_mm", "sideways dx (mm, right +)": "dx_mm", "distance (mm)": "distance_mm",
            "heading change (°, left +)": "heading_change_deg", "mean height (mm)": "height_mean_mm",
            "height range (mm)": "height_range_mm", "supporting feet slid (mm)": "foot_slip_mm"}
    return pd.DataFrame({"kinematic model": [result["model"][k] for k in rows.values()],
                         "MuJoCo": [result["physics"][k] for k in rows.values()]}, index=list(rows)).round(1)


# ------------------------------------------------------------------ page


def drawn_key(gait: hexlab.Gait) -> tuple:
    """What the page below the editor is drawn from: the gait's states and name."""
    return common.gait_bytes(gait), gait.name


@st.fragment
def edit_panel() -> None:
    """Loading and editing. Their widgets rerun only this panel (choosing a servo or a state, a seed);
    when an action changes the gait, the whole page runs again, so the walk and scores below follow."""
    gait = common.current_gait()
    if drawn_key(gait) != ss.get("gait_drawn"):  # a callback of this panel changed it: the whole page, at once
        st.rerun()  # (before anything is drawn here: its notice is shown by that run, next to its button)
    load = st.columns([1, 1.3, 1.4], gap="medium")
    with load[0]:
        st.selectbox("Preset gait", hexlab.preset_names(), key="gait_preset",
                     index=hexlab.preset_names().index("tripod") if "tripod" in hexlab.preset_names() else 0)
        st.button("Load preset", key="gait_load_preset", on_click=load_preset)
    with load[1]:
        runs = common.saved_runs()
        common.skipped_runs_notice()
        st.selectbox("Best gait of a saved run", list(runs), key="gait_run", placeholder="no saved runs yet",
                     index=0 if runs else None)
        st.button("Load from run", key="gait_load_run", on_click=load_run_best, disabled=not runs)
    with load[2]:
        upload_key = f"gait_upload_{ss.get('upload_version', 0)}"
        st.file_uploader("Upload a gait (.csv or .json)", type=["csv", "json"], key=upload_key, on_change=on_upload,
                         args=(upload_key,))
    common.show_notice("load")  # right under the controls that caused it

    st.subheader(f"Look-up table — {common.text(gait.name) if gait.name else 'unnamed'}")
    edit_col, side_col = st.columns([1.6, 1], gap="medium")
    with edit_col:
        notice = ss.pop("grid_notice", None)
        if notice:
            getattr(st, notice[0])(notice[1])
        # The editor's data stays the same object while the gait's version holds: its edits are kept as
        # edited_rows relative to that data, and applied to the gait by on_grid_edit (never rebuilt from the gait).
        key = editor_key()  # 44 px columns headed 1..9 (with the edit icon): the grid fits at 1280 px
        st.data_editor(lut_base(gait), key=key, on_change=on_grid_edit, args=(key,), height=35 * 19 + 3,
                       width="content", column_config={c: st.column_config.TextColumn(c[1:], width=44,
                                                                                      alignment="right",
                                                                                      help=f"position {c[1:]}")
                                                       for c in COLUMNS})
        st.caption(f"Columns: the positions 1…9 of a cycle. "
                   f"Double-click a cell and type a state 0…{robot.states - 1} (10 = 0°, each step "
                   f"{robot.step_deg:g}°); Enter applies it. Anything else is refused with a message.")
    with side_col:
        with st.container(border=True):
            st.markdown("**Set one entry**")
            st.selectbox("Servo", SERVO_NAMES, key="entry_servo")
            st.number_input("Position", min_value=1, max_value=9, step=1, key="entry_position")
            st.slider("State", 0, robot.states - 1, robot.zero_state, key="entry_state")
            st.button("Set entry", key="entry_set", on_click=set_entry)
        row = st.columns(2)  # two per row: no label cut off at 1280 px
        row[0].button("Undo", key="gait_undo_button", on_click=undo, disabled=not ss.get("gait_undo"),
                      help="Back to the gait before the last change (edit, preset, upload, mirror, random)")
        row[1].button("Mirror L/R", key="gait_mirror", on_click=mirror)
        st.number_input("Random seed", min_value=0, value=0, step=1, key="random_seed")
        st.button("Random gait", key="gait_random", on_click=random_gait)
        common.show_notice("edit")  # right under the buttons that caused it
        stem = (gait.name or "gait").replace(" ", "_").replace("/", "_")
        dl = st.columns(2)
        dl[0].download_button("Download CSV", key="gait_csv", data=gait_to_csv(gait), file_name=f"{stem}.csv",
                              mime="text/csv", on_click="ignore")
        dl[1].download_button("Download JSON", key="gait_json", data=gait_to_json(gait), file_name=f"{stem}.json",
                              mime="application/json", on_click="ignore")


gait = common.current_gait()
st.title("Gait")
st.caption("A gait is a look-up table: 18 servos (rows) × 9 static positions (columns) of servo states; "
           f"state s is {robot.step_deg:g}° × (s − {robot.zero_state}). One cycle runs positions 1…9 and back to 1; "
           "between positions every servo moves one state per increment (paper §2.2, §3.1).")
common.show_notice("top")
ss["gait_drawn"] = drawn_key(gait)
edit_panel()
stem = (gait.name or "gait").replace(" ", "_").replace("/", "_")

st.subheader("Simulate")
cycles = st.number_input("Cycles to animate and plot", key="sim_cycles", min_value=1, max_value=20, value=3, step=1)
sim = common.simulation(robot, gait, int(cycles))  # walked once per gait, robot and cycles (not at every rerun)
tr, summary = sim.trajectory, sim.summary

# Two rows, so that no label or value is cut at 1280 px (the e2e tests check).
m = [*st.columns(4), *st.columns(4)]
m[0].metric("Distance per cycle ρ", f"{summary.rho_mm[0]:.1f} mm", help="Length of one cycle's displacement (eq. 16)")
m[1].metric("Direction of travel", f"{summary.direction_deg[0]:+.1f}°", help="From straight ahead, left +")
m[2].metric("Turn per cycle", f"{summary.heading_change_deg[0]:+.2f}°", help="Heading change per cycle, left +")
m[3].metric("Feet lifted per cycle α", f"{int(summary.steps[0])}", help="The paper's steps (efficiency)")
m[4].metric("Height std", f"{summary.height_std_mm[0]:.1f} mm", help="How much the body bobs (stability)")
m[5].metric("Unstable poses", f"{100 * summary.unstable_fraction[0]:.0f} %",
            help="Increments whose centre of mass is outside the support triangle")
m[6].metric("Stance-foot slide", f"{summary.slide_mm[0]:.0f} mm",
            help="Per cycle: how far the feet on the ground move in the world, summed (docs/model.md)")
turn = float(summary.heading_change_deg[0])
if abs(turn) * PATH_CYCLES >= 360:
    st.info(f"This gait turns {turn:+.1f}° per cycle: a full circle every {360 / abs(turn):.0f} cycles, so its "
            f"{PATH_CYCLES}-cycle path below is a loop, not a line.")

walk_col, path_col = st.columns([1, 1], gap="medium")
with walk_col:
    st.markdown(f"**Walking {len(tr)} increments** (lead-in + {int(cycles)} cycles; loops; "
                "Open Controls › Animations to pause or scrub)")
    walk_viewer(common.walk(robot, gait, int(cycles)), height_px=VIEW_PX, key="gait_walk")
with path_col:
    path = hexlab.extrapolate_path(summary, PATH_CYCLES)[0]
    st.plotly_chart(path_figure({gait.name or "gait": path}, boundary_mm=BOUNDARY_MM, target_mm=(0.0, TARGET_MM),
                                title=f"Path over {PATH_CYCLES} cycles (Figures 5, 7)"), key="path_fig")

ends = np.r_[tr.cycle_start, tr.cycle_ends()]
st.plotly_chart(motion_figure(np.arange(len(tr)), tr.x_mm, tr.y_mm, tr.heading_deg, tr.height_mm,
                              cycle_starts=ends, title="Motion over the increments (Figures 4, 8)"), key="motion_fig")

st.subheader("Score under every fitness strategy")
scores = score_report(robot, gait.states, readings=common.readings_control())
st.dataframe(score_table(scores), width="stretch", key="scores",
             height=35 * (len(score_table(scores)) + 1) + 3)
for name, item in scores.items():
    why = explain_score(item["total"], item["components"], item["params"])
    line = f"**{name}** ({item['total']:.1f} %): {common.strategy_text(name)}"
    st.markdown(line + (f"  \n*Why below zero:* {why}" if why else ""))

with st.expander("LUT heatmap and gait diagram"):
    st.plotly_chart(lut_figure(gait.states, title="LUT states"), key="lut_fig")
    st.plotly_chart(support_figure(tr.support, title="Feet on the ground (dark)"), key="support_fig")

st.subheader("To the robot, and a physics cross-check")
st.caption("The model is kinematic (docs/robot.md): export the gait for a Lynxmotion SSC-32 servo controller, "
           "or play the same servo increments in the MuJoCo physics engine and compare.")


# Fragments: changing these widgets or running MuJoCo reruns only the panel, not the walk view and plots.
@st.fragment
def ssc32_panel(gait: hexlab.Gait, stem: str) -> None:
    ssc_col, ssc_note = st.columns([1, 1.4], gap="medium")
    with ssc_col:
        per = st.radio("One SSC-32 group move per", list(SSC32_MODES), key="ssc_per", horizontal=True,
                       help="Per increment reproduces the model's exact servo sequence; a group move per position "
                            "moves all servos so that they arrive together.")
        if SSC32_MODES[per] == "position":
            ms = st.number_input("ms per position", key="ssc_ms_position", min_value=1, max_value=65535, value=500,
                                 step=50)
        else:
            ms = st.number_input("ms per increment", key="ssc_ms_increment", min_value=1, max_value=65535, value=100,
                                 step=10)
        ssc_cycles = st.number_input("Cycles to export", key="ssc_cycles", min_value=1, max_value=1000, value=1,
                                     step=1)
    with ssc_note:
        try:
            commands = export_ssc32(robot, gait, time_ms=int(ms), cycles=int(ssc_cycles), per=SSC32_MODES[per])
        except hexlab.HexlabError as err:
            st.info(f"No SSC-32 export: {common.user_error(err)}")
        else:
            text = commands_text(commands)
            st.download_button("Download SSC-32 commands", key="gait_ssc32", data=text,
                               file_name=f"{stem}_ssc32.txt", mime="text/plain", on_click="ignore")
            st.caption(f"{len(commands)} group moves ({len(text.encode('ascii'))} bytes): neutral first, then "
                       f"position 1 and {int(ssc_cycles)} cycle(s). Send with "
                       "`hexlab export ssc32 GAIT --port PORT --send`; "
                       "channels, directions and trims come from the robot file's `[ssc32]` table.")
            st.code(text.splitlines()[1][:120] + " …", language=None)


@st.fragment
def physics_panel(gait: hexlab.Gait) -> None:
    if not extras.available("physics"):
        st.info(extras.requirement("physics", "The physics cross-check") + ", then reload this page.")
    else:
        phys_cycles = st.number_input("Cycles", key="phys_cycles", min_value=1, max_value=10, value=3, step=1,
                                      help="Evolved gaits take about 1 s per cycle, presets about 0.1-0.2 s.")
        wanted = (np.asarray(gait.states).tobytes(), int(phys_cycles))
        if st.button("Run the cross-check", key="phys_run"):
            start = time.perf_counter()
            with st.spinner("Simulating in MuJoCo…"):
                try:
                    result = compare_physics(robot, gait, cycles=int(phys_cycles))
                except hexlab.HexlabError as err:
                    st.info(f"No cross-check: {common.user_error(err)}")
                    result = None
            if result is not None:
                ss["physics_result"] = {"key": wanted, "result": result, "wall_s": time.perf_counter() - start}
        done = ss.get("physics_result")
        if done and done["key"] == wanted:
            result = done["result"]
            model, phys = result["model"], result["physics"]
            ratio, apart = result["distance_ratio"], result["direction_error_deg"]
            k = st.columns(5)
            k[0].metric("MuJoCo / model distance", "–" if ratio is None else f"{ratio:.2f}",
                        help="It walks as the model says when this is 0.8-1.25 (docs/transfer.md)")
            k[1].metric("Directions apart", "–" if apart is None else f"{apart:.1f}°",
                        help="Angle between the model's and MuJoCo's displacement over the cycles")
            k[2].metric("Heading change, model / MuJoCo",
                        f"{model['heading_change_deg']:+.1f}° / {phys['heading_change_deg']:+.1f}°")
            k[3].metric("Mean height, model / MuJoCo",
                        f"{model['height_mean_mm']:.0f} / {phys['height_mean_mm']:.0f} mm")
            k[4].metric("Fell in MuJoCo", "yes" if phys["fell"] else "no")
            fig_col, table_col = st.columns([1.7, 1], gap="medium")
            with fig_col:
                played = hexlab.simulate(robot, gait, cycles=result["cycles"]).trajectory  # ms: for the cycle lines
                starts = np.r_[played.cycle_start, played.cycle_ends()[:-1]]
                title = f"{result['gait']}: model and MuJoCo, {result['cycles']} cycle(s)"
                st.plotly_chart(physics_figure(result["paths"], cycle_starts=starts, title=title), key="physics_fig")
            st.markdown("**The walk in MuJoCo** (the same servo increments; feet on the floor magenta)")
            walk = result["walk"]
            st.iframe(walk_html(walk.points(robot), walk.feet_down, fps=20, height_px=VIEW_PX),
                      height=VIEW_PX + 10)
            with table_col:
                st.dataframe(physics_table(result), width="stretch", key="physics_numbers")
                st.caption(f"Over the cycles, from the first pose at position 1. MuJoCo took "
                           f"{result['wall_time_s']:.2f} s ({done['wall_s']:.2f} s with the model run). "
                           f"Friction μ {result['options']['friction']:g}; "
                           "docs/robot.md explains where the two disagree.")
        else:
            st.caption("Plays this gait's servo increments through position-controlled joints with foot friction "
                       "and compares the body's path with the model's.")


ssc32_panel(gait, stem)
with st.expander("Cross-check in MuJoCo"):
    physics_panel(gait)
