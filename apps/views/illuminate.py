"""Illuminate page: MAP-Elites live; the map as a heatmap; click a cell to watch its gait walk."""

import numpy as np
import streamlit as st

import hexlab
from hexlab import extras
from hexlab.illumination import DESCRIPTORS, Illumination, IlluminationConfig, quality_names
from hexlab.viz import map_figure, trajectory_html

import common

ss = st.session_state
robot = common.robot()
VIEW_PX = 420
MAX_EVALUATIONS = 50_000


def run_map() -> None:
    config = IlluminationConfig(descriptor=ss["ill_descriptor"], quality=ss["ill_quality"],
                                evaluations=int(ss["ill_evaluations"]), batch_size=100, cvt_cells=300)
    ss["ill_map"] = Illumination(config, robot, seed=int(ss["ill_seed"]))
    ss.pop("ill_row", None)


st.title("Illuminate")
st.caption("MAP-Elites (Mouret & Clune 2015) keeps the best gait found for every kind of behaviour. The "
           "behaviour space is cut into cells; each iteration mutates gaits drawn from the map and every child "
           "takes the cell of its behaviour if it beats the gait there. The paper's GA returns one gait; the map "
           "shows all the ways there are to walk, and how well each does.")
if not extras.available("illumination"):
    st.info(extras.requirement("illumination", "The Illuminate page"))
    st.stop()
c = st.columns([1, 1, 1, 1])
c[0].selectbox("Behaviour", list(DESCRIPTORS), key="ill_descriptor",
               help="; ".join(f"{d.name}: {d.description}" for d in DESCRIPTORS.values()))
names = quality_names()
c[1].selectbox("Quality", names, index=names.index("paper"), key="ill_quality",
               help="a fitness strategy, or rho: distance per cycle (mm)")
c[2].number_input("Evaluations", min_value=200, max_value=MAX_EVALUATIONS, value=3000, step=500, key="ill_evaluations")
c[3].number_input("Seed", min_value=0, value=1, step=1, key="ill_seed")
st.button("Illuminate", type="primary", on_click=run_map, key="ill_run")

ill = ss.get("ill_map")
if ill is None:
    st.info("Choose a behaviour space and press Illuminate. 3,000 evaluations take a few seconds.")
    st.stop()

if not ill.done():
    bar = st.progress(0.0, text="illuminating")
    for stats in ill.run():
        bar.progress(stats.evaluations / ill.config.evaluations,
                     text=f"{stats.evaluations} evaluations · {stats.filled} cells · best {stats.best:.2f}")
    bar.empty()

stats = ill.stats()
elites = ill.elites()
m = st.columns(4)
m[0].metric("Evaluations", f"{stats.evaluations:,}")
m[1].metric("Cells filled", f"{stats.filled} of {ill.cells}")
m[2].metric("QD-score", f"{stats.qd_score:,.0f}")
m[3].metric("Best quality", f"{stats.best:.2f}")
st.caption(f"{ill.elapsed_s:.1f} s, {stats.evaluations / max(ill.elapsed_s, 1e-9):,.0f} evaluations/s in the app. "
           "QD-score: the sum over filled cells of max(quality, 0).")

row = int(ss.get("ill_row", elites.best()))
row = row if 0 <= row < len(elites) else elites.best()
desc = ill.descriptor
fig = map_figure(elites.measures, elites.objective, desc.labels, desc.ranges, desc.cells, selected=row,
                 quality=ill.config.quality, title=f"The map ({desc.name}): click a cell to see its gait")
event = st.plotly_chart(fig, key="ill_figure", on_select="rerun", selection_mode="points")
points = (event or {}).get("selection", {}).get("points", []) if event else []
picked = [p.get("customdata") for p in points if p.get("curve_number", p.get("curveNumber", 0)) == 0]
if picked and picked[0] is not None and int(picked[0]) != row:
    ss["ill_row"] = int(picked[0])
    st.rerun()

left, right = st.columns([1, 1])
with left:
    values = ", ".join(f"{k} {v:.3g}" for k, v in zip(desc.labels, elites.measures[row]))
    st.subheader(f"Cell {int(elites.cell[row])}")
    st.write(f"quality **{elites.objective[row]:.2f}** · {values}")
    st.number_input("Row in the map (or click the map)", min_value=0, max_value=len(elites) - 1, value=row,
                    key=f"ill_row_input_{row}", on_change=lambda: ss.update(ill_row=int(ss[f"ill_row_input_{row}"])))
    if st.button("Open in the Gait page", key="ill_open"):
        common.set_gait(hexlab.Gait(elites.states[row], name=f"map cell {int(elites.cell[row])}"),
                        f"Opened the gait of map cell {int(elites.cell[row])}.")
        st.switch_page("views/gait.py")
with right:
    tr = hexlab.simulate(robot, hexlab.Gait(elites.states[row]), cycles=2).trajectory
    st.iframe(trajectory_html(tr, fps=20, height_px=VIEW_PX), height=VIEW_PX + 10)
