"""Adapt page: a damaged robot finds a working gait in the map by Intelligent Trial and Error."""

import numpy as np
import pandas as pd
import streamlit as st

import hexlab
from hexlab import extras
from hexlab.adapt import AdaptConfig, adapt_steps
from hexlab.damage import COMPARED_DAMAGES, damaged
from hexlab.errors import HexlabError
from hexlab.illumination import quality_title, quality_unit
from hexlab.viz import map_figure

import common
from viewer_component import walk_viewer

ss = st.session_state
robot = common.robot()
VIEW_PX = 360
CUSTOM = "custom…"
HAS_MUJOCO = extras.available("physics")
WHERE = {"kinematic model": "model", "MuJoCo (one cycle each)": "physics"}

#: The trials' columns: (header, what it means); every one is a quality in the map's unit.
QUALITIES = {"prior": ("map", "the map's quality of the gait (on the intact robot)"),
             "predicted": ("predicted", "predicted for the damaged robot before the trial"),
             "sigma": ("± σ", "uncertainty of that prediction: one standard deviation of the Gaussian process"),
             "observed": ("observed", "quality on the damaged robot, walked in the trial"),
             "best": ("best so far", "best observed so far"),
             "max_predicted": ("best predicted", "best prediction after the trial (it stops at 90 % of it)")}


def show_trials(slot, trials, unit, **options):
    """The trials as a table, qualities to 2 decimals as in the metrics (the full meaning in each header's tooltip)."""
    slot.dataframe(pd.DataFrame([vars(t) for t in trials]).drop(columns=["row"]), hide_index=True, **options,
                   column_config={c: st.column_config.NumberColumn(f"{head} ({unit})", help=why, format="%.2f")
                                  for c, (head, why) in QUALITIES.items()})


st.title("Adapt")
st.caption("Intelligent Trial and Error (Cully et al. 2015): after damage, the map's predictions are wrong, but "
           "gaits with similar behaviour fail together. A Gaussian process over the behaviour space starts from "
           "the map as its prior and learns from each trial on the damaged robot which gait to try next; it "
           "stops once a trial reaches 90 % of the best prediction.")
if not extras.available("illumination"):
    st.info(extras.requirement("illumination", "The Adapt page"))
    st.stop()
ill = ss.get("ill_map")
if ill is None or not ill.done():
    st.info("Illuminate a map first (Illuminate page); the Adapt page uses it.")
    st.stop()

c = st.columns([1.4, 1.4, 1])
choice = c[0].selectbox("Damage", [*COMPARED_DAMAGES, CUSTOM], key="adapt_choice")
spec = c[1].text_input("Damage spec", value="stuck:MR_knee:0", key="adapt_spec",
                       help="leg_removed:LEG, short_tibia:LEG:FRACTION, stuck:LEG_JOINT:STATE; join with +") \
    if choice == CUSTOM else choice
c[2].number_input("Max trials", min_value=1, max_value=50, value=20, key="adapt_max")
where = st.radio("Each trial walks in", list(WHERE), horizontal=True, key="adapt_where", disabled=not HAS_MUJOCO,
                 help="the kinematic model (instant), or MuJoCo: the damaged robot in physics, about a second "
                      "a trial" if HAS_MUJOCO else extras.requirement("physics", "Trials in MuJoCo"))
go_clicked = st.button("Run the trials", type="primary", key="adapt_run")

elites = ill.elites()
if go_clicked:
    try:
        broken = damaged(robot, spec)
    except HexlabError as err:
        st.error(common.user_error(err))
        st.stop()
    table = st.empty()
    trials = []
    for trial in adapt_steps(elites, ill.descriptor.ranges, broken, ill.config.quality, ill.config.quality_params,
                             AdaptConfig(max_trials=int(ss["adapt_max"]), trials=WHERE[where])):
        trials.append(trial)
        show_trials(table, trials, quality_unit(ill.config.quality))
    table.empty()  # the table below shows them (not twice)
    ss["adapt_result"] = {"spec": spec, "trials": trials, "where": where}

result = ss.get("adapt_result")
if result is None:
    st.stop()
trials = result["trials"]
best = max(trials, key=lambda t: (t.observed, -t.trial))
broken = damaged(robot, result["spec"])
unit = quality_unit(ill.config.quality)
m = st.columns(3)
m[0].metric("Trials", len(trials))
m[1].metric("Intact best, on the damaged robot", f"{trials[0].observed:.2f} {unit}",
            help=f"{quality_title(ill.config.quality)}; trials walked in the {result.get('where', 'kinematic model')}")
m[2].metric("Recovered", f"{best.observed:.2f} {unit}", delta=f"{best.observed - trials[0].observed:+.2f} {unit}",
            help=quality_title(ill.config.quality))
show_trials(st, trials, unit, key="adapt_table")
desc = ill.descriptor
tried = elites.measures[[t.row for t in trials]]
st.plotly_chart(map_figure(elites.measures, elites.objective, desc.labels, desc.ranges, desc.cells,
                           selected=best.row, marks={"trials": tried}, quality=quality_title(ill.config.quality),
                           titles=desc.titles, title=f"Trials on the map (damage {result['spec']})"), key="adapt_map")
left, right = st.columns(2)
for col, row, label, key in ((left, trials[0].row, "The intact robot's best gait", "adapt_intact_walk"),
                             (right, best.row, "The recovered gait", "adapt_recovered_walk")):
    with col:
        st.subheader(label)
        st.caption(f"on the damaged robot ({common.text(result['spec'])})")
        walk_viewer(common.walk(broken, elites.states[row], 2), height_px=VIEW_PX, key=key)
if st.button("Open the recovered gait in the Gait page", key="adapt_open"):
    common.set_gait(hexlab.Gait(elites.states[best.row], name=f"adapted to {result['spec']}"),
                    f"Opened the gait adapted to {result['spec']} (the Gait page walks the intact robot).")
    st.switch_page("views/gait.py")
