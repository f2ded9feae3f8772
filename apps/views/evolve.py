"""Evolve page: run the paper's GA under a chosen fitness strategy, live (Figure 6)."""

import numpy as np
import pandas as pd
import streamlit as st

import hexlab
from hexlab import extras
from hexlab.evolution import stop_text
from hexlab.fitness import strategy_names
from hexlab.viz import fitness_figure, path_figure

import common
from viewer_component import walk_viewer

ss = st.session_state
robot = common.robot()
PATH_CYCLES, BOUNDARY_MM, TARGET_MM = 100, 300.0, 1000.0  # the paper's arena (section 4)
MAX_GENERATIONS = 500
WALK_CYCLES, WALK_PX = 3, 420
#: The Evolve page's transfer choices: label -> hexlab.transfer method (docs/transfer.md).
TRANSFER = {"none (the model alone)": "none", "envelope of noise (Jakobi 1997)": "envelope",
            "transferability (Koos et al. 2013)": "transferability", "MuJoCo in the loop": "mujoco"}
NEEDS = {"transferability": ("physics", "illumination"), "mujoco": ("physics",)}


def transfer_settings() -> dict | None:
    """The chosen transfer method and its settings, as a TransferConfig dict (None: the model alone)."""
    method = TRANSFER[ss.get("evo_transfer", next(iter(TRANSFER)))]
    if method == "none":
        return None
    out = {"method": method}
    if method == "envelope":
        out.update(models=int(ss.get("evo_models", 8)), aggregate=ss.get("evo_aggregate", "mean"))
    else:
        out.update(budget=int(ss.get("evo_budget", 200)))
    return out


def start() -> None:
    old = ss.get("evolve_job")
    if old is not None:
        common.stop_job(old)
    try:
        ss["evolve_job"] = common.start_job(ss["evo_strategy"], int(ss["evo_seed"]), int(ss["evo_population"]),
                                            int(ss["evo_generations"]), transfer=transfer_settings())
    except (hexlab.HexlabError, OSError) as err:  # e.g. the runs folder is read-only or full
        ss["evo_error"] = f"Not started: {common.user_error(err)}"


def stop() -> None:
    job = ss.get("evolve_job")
    if job is not None:
        common.stop_job(job)


job = ss.get("evolve_job")
running = job is not None and not job.done
names = strategy_names()
common.readings_control()  # new runs use the sidebar's readings (recorded in their manifest)

st.title("Evolve")
st.caption("The paper's genetic algorithm (§3.2): a population of random look-up tables; every generation each "
           "one is crossed with another (two-point crossover), five are mutated in ten genes, and each slot keeps "
           "the fitter of parent and offspring. Pick a fitness strategy and watch the best and mean fitness climb.")

c = st.columns([1.4, 1, 1, 1])
c[0].selectbox("Fitness strategy", names, index=names.index("paper") if "paper" in names else 0, key="evo_strategy",
               help="; ".join(f"{n}: {common.strategy_text(n)}" for n in names), disabled=running)
c[1].number_input("Seed", min_value=0, value=1, step=1, key="evo_seed", disabled=running)
c[2].number_input("Population", min_value=common.MIN_POPULATION, max_value=400, value=100, step=10,
                  key="evo_population", disabled=running)
c[3].number_input("Generations", min_value=1, max_value=MAX_GENERATIONS, value=100, step=10,
                  key="evo_generations", disabled=running)
t = st.columns([1.4, 1, 1, 1])
missing = {label: [e for e in NEEDS.get(method, ()) if not extras.available(e)] for label, method in TRANSFER.items()}
t[0].selectbox("Transfer to physics", list(TRANSFER), key="evo_transfer", disabled=running,
               help="How the run makes its gaits walk in MuJoCo too (docs/transfer.md): envelope scores each gait "
                    "under perturbed models (servo offsets, missed increments, slip) and keeps the mean or worst; "
                    "transferability replays a few elites in MuJoCo and learns where the model is wrong; MuJoCo in "
                    "the loop walks every gait in MuJoCo (population x (generations + 1) within the budget)")
chosen = TRANSFER[ss.get("evo_transfer", next(iter(TRANSFER)))]
if chosen == "envelope":
    t[1].number_input("Perturbed models", min_value=1, max_value=64, value=8, key="evo_models", disabled=running)
    t[2].selectbox("Combined by", ["mean", "worst"], key="evo_aggregate", disabled=running)
elif chosen in ("transferability", "mujoco"):
    t[1].number_input("MuJoCo walks at most", min_value=1, max_value=2000, value=200, step=10, key="evo_budget",
                      disabled=running)
    t[2].caption("MuJoCo walks take about a second each: a run takes minutes"
                 if chosen == "transferability" else "Every evaluation is a MuJoCo walk: e.g. population 10, "
                                                      "19 generations for 200 walks")
gone = missing[ss.get("evo_transfer", next(iter(TRANSFER)))]
if gone:
    t[3].warning(" ".join(extras.requirement(e, f"Transfer '{chosen}'") for e in gone))
b = st.columns([1, 1, 4])
b[0].button("Start", key="evo_start", type="primary", on_click=start, disabled=running or bool(gone),
            width="stretch")
b[1].button("Stop", key="evo_stop", on_click=stop, disabled=not running, width="stretch")
if st.session_state.get("evo_strategy") and not running:
    b[2].caption(common.strategy_text(ss["evo_strategy"]))

if "evo_error" in ss:
    st.error(ss.pop("evo_error"))
progress_slot = st.empty()
chart_slot = st.empty()
draws = [0]


def draw() -> None:
    if job is None:
        return
    draws[0] += 1
    state = job.state
    if state is None:  # feedback at once: the first population is being scored
        progress_slot.progress(0.0, text=f"generation 0 / {job.budget} · scoring the first {job.population} "
                                         "random gaits…")
        return
    text = (f"generation {state.generation} / {job.budget} · best {state.best_fitness:.2f} % "
            f"(gen {state.best_generation}) · {stop_text(job.status)}")
    progress_slot.progress(min(1.0, state.generation / max(job.budget, 1)), text=text)
    fig = fitness_figure({job.label: common.fitness_history(job)},
                         title=f"Fitness per generation, strategy '{job.strategy}' (Figure 6)")
    chart_slot.plotly_chart(fig, key=f"evolve_curve_{draws[0]}")


if job is None:
    st.info("Choose the settings and press Start. 100 generations of 100 gaits take a few seconds.")
    st.stop()

draw()
if running:
    common.run_to_end([job], draw)
    st.rerun()  # redraw the controls (Stop off, Start on) and the results

if job.error:
    st.error(job.error)
state = job.state
if state is None:  # stopped before the first generation finished
    if not job.error:
        st.warning("Stopped before the first generation finished; nothing to show.")
    st.stop()

m = st.columns(5)
m[0].metric("Generations", f"{state.generation}")
m[1].metric("Best fitness", f"{state.best_fitness:.2f} %", help=f"Under the '{job.strategy}' strategy")
m[2].metric("Found in generation", f"{state.best_generation}")
wall = (job.finished_at or job.started_at) - job.started_at
m[3].metric("Wall time in the app", f"{wall:.1f} s", help="From Start to the end, including screen updates")
m[4].metric("Evaluations per second", f"{state.evaluations / max(state.elapsed_s, 1e-9):,.0f}")
st.caption(f"Status: {stop_text(job.status)}. Run record: `{job.folder}` · reproduce with `{job.reproduce}`")

best = common.job_gait(job)
summary = hexlab.evaluate_gaits(robot, np.asarray(best.states)[None])
turn = float(summary.heading_change_deg[0])
if abs(turn) * PATH_CYCLES >= 360:
    st.info(f"The best gait turns {turn:+.1f}° per cycle: a full circle every {360 / abs(turn):.0f} cycles, so it "
            f"walks in a loop. Fitness strategies that score where the path ends can reward such arcs "
            "(the paper's §4 and docs/study.md).")
left, right = st.columns([1, 1], gap="medium")
with left:
    st.plotly_chart(path_figure({best.name: hexlab.extrapolate_path(summary, PATH_CYCLES)[0]},
                                boundary_mm=BOUNDARY_MM, target_mm=(0.0, TARGET_MM),
                                title=f"Best gait over {PATH_CYCLES} cycles"), key="evolve_path")
with right:
    st.markdown("**Best gait per cycle**")
    numbers = {"direction of travel (° from ahead, left +)": f"{summary.direction_deg[0]:+.1f}",
               "turn per cycle (°, left +)": f"{summary.heading_change_deg[0]:+.2f}",
               "distance per cycle ρ (mm)": f"{summary.rho_mm[0]:.1f}",
               "feet lifted per cycle α": f"{int(summary.steps[0])}",
               "height std (mm)": f"{summary.height_std_mm[0]:.1f}",
               "stance-foot slide per cycle (mm)": f"{summary.slide_mm[0]:.0f}"}
    st.dataframe(pd.DataFrame({"value": numbers}), width="stretch", key="evo_numbers")
    if st.button("Open the best gait in the Gait page", key="evo_open", type="primary"):
        common.set_gait(best, f"Opened the best gait of run {job.folder.name}.")
        st.switch_page("views/gait.py")
    st.download_button("Download the run record (.zip)", key="evo_zip", data=common.zip_folder(job.folder),
                       file_name=f"{job.folder.name}.zip", mime="application/zip", on_click="ignore")
st.markdown(f"**The best gait walking** ({WALK_CYCLES} cycles, looping; supporting feet magenta)")
walk_viewer(common.walk(robot, best, WALK_CYCLES), height_px=WALK_PX, key="evolve_walk")
