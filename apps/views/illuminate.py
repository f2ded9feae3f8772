"""Illuminate page: MAP-Elites live; the map as a heatmap; click a cell to watch its gait walk."""

import numpy as np
import streamlit as st

import hexlab
from hexlab import extras
from hexlab.illumination import (DESCRIPTORS, Illumination, IlluminationConfig, quality_names, quality_title,
                                 quality_unit)
from hexlab.viz import map_figure

import common
from viewer_component import walk_viewer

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
quality, unit = ill.config.quality, quality_unit(ill.config.quality)
m = st.columns(4)
m[0].metric("Evaluations", f"{stats.evaluations:,}")
m[1].metric("Cells filled", f"{stats.filled} of {ill.cells}")
m[2].metric("QD-score", f"{stats.qd_score:,.0f}", help="How much good the map holds: the sum of every filled "
            f"cell's quality above zero ({unit})")
m[3].metric("Best quality", f"{stats.best:.2f} {unit}", help=quality_title(quality))
st.caption(f"Quality: {quality_title(quality)}. {ill.elapsed_s:.1f} s, "
           f"{stats.evaluations / max(ill.elapsed_s, 1e-9):,.0f} evaluations/s in the app. "
           "QD-score: the sum over filled cells of max(quality, 0).")

# Gaits are picked by their rank in the map (1 = the best), not by pyribs' internal row or cell number.
order = np.argsort(-elites.objective, kind="stable")  # rows, best first
rank_of = np.empty(len(order), dtype=int)
rank_of[order] = np.arange(1, len(order) + 1)
row = int(ss.get("ill_row", elites.best()))
row = row if 0 <= row < len(elites) else elites.best()
desc = ill.descriptor
fig = map_figure(elites.measures, elites.objective, desc.labels, desc.ranges, desc.cells, selected=row,
                 quality=quality_title(quality), titles=desc.titles,
                 title=f"The map ({desc.name}): click a cell to see its gait")
event = st.plotly_chart(fig, key="ill_figure", on_select="rerun", selection_mode="points")
points = (event or {}).get("selection", {}).get("points", []) if event else []
picked = [p.get("customdata") for p in points if p.get("curve_number", p.get("curveNumber", 0)) == 0]
if picked and picked[0] is not None and int(picked[0]) != row:
    ss["ill_row"] = int(picked[0])
    st.rerun()

left, right = st.columns([1, 1])
rank = int(rank_of[row])
with left:
    st.subheader(f"Gait ranked {rank} of {len(elites)}")
    st.markdown(f"Quality **{elites.objective[row]:.2f} {unit}** ({quality_title(quality)})")
    st.markdown("\n".join(f"* {t}: {v:.3g}" for t, v in zip(desc.titles or desc.labels, elites.measures[row])))

    def pick_rank() -> None:
        ss["ill_row"] = int(order[int(ss[f"ill_rank_{row}"]) - 1])

    st.number_input("Gait by rank (1 = the map's best), or click the map", min_value=1, max_value=len(elites),
                    value=rank, key=f"ill_rank_{row}", on_change=pick_rank)
    if st.button("Open in the Gait page", key="ill_open"):
        name = f"map gait ranked {rank} of {len(elites)}"
        common.set_gait(hexlab.Gait(elites.states[row], name=name), f"Opened the {name}.")
        st.switch_page("views/gait.py")
with right:
    walk_viewer(common.walk(robot, elites.states[row], 2), height_px=VIEW_PX, key="ill_walk")
