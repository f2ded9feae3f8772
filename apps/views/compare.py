"""Compare page: short evolutions under several strategies and seeds, side by side (paper §4)."""

import numpy as np
import pandas as pd
import streamlit as st

import hexlab
from hexlab.fitness import get_strategy, strategy_names
from hexlab.runs import apply_readings
from hexlab.viz import fitness_figure, path_figure

import common

ss = st.session_state
robot = common.robot()
PATH_CYCLES, BOUNDARY_MM, TARGET_MM = 100, 300.0, 1000.0  # the paper's arena (section 4)


def parse_seeds(text: str) -> list[int]:
    seeds = []
    for part in text.replace(";", ",").split(","):
        part = part.strip()
        if part:
            if not part.isdigit():
                raise ValueError(f"seeds must be non-negative integers separated by commas, got {part!r}")
            seeds.append(int(part))
    if not seeds:
        raise ValueError("give at least one seed")
    return list(dict.fromkeys(seeds))


def start() -> None:
    try:
        seeds = parse_seeds(ss["cmp_seeds"])
    except ValueError as err:
        ss["cmp_error"] = str(err)
        return
    if not ss["cmp_strategies"]:
        ss["cmp_error"] = "choose at least one strategy"
        return
    if len(seeds) * len(ss["cmp_strategies"]) > common.MAX_COMPARE_RUNS:
        ss["cmp_error"] = (f"at most {common.MAX_COMPARE_RUNS} runs per comparison (strategies x seeds), "
                           f"got {len(seeds) * len(ss['cmp_strategies'])}")
        return
    for job in ss.get("compare_jobs", []):
        common.stop_job(job)
    jobs, failed = [], []
    for name in ss["cmp_strategies"]:
        for seed in seeds:
            try:  # the same run as before reuses its folder (common.compare_folder)
                jobs.append(common.start_job(name, seed, int(ss["cmp_population"]), int(ss["cmp_generations"]),
                                             reuse=True))
            except (hexlab.HexlabError, OSError) as err:
                failed.append(common.user_error(err))
    ss["compare_jobs"] = jobs
    common.prune_compare_runs(keep={job.folder for job in jobs})
    if failed:
        ss["cmp_error"] = f"{len(failed)} run(s) not started: {failed[0]}"


def stop() -> None:
    for job in ss.get("compare_jobs", []):
        common.stop_job(job)


def clear() -> None:
    stop()
    ss["compare_jobs"] = []
    ss["cmp_loaded"] = []


jobs = ss.get("compare_jobs", [])
running = any(not j.done for j in jobs)
readings = common.readings_control()  # new runs use them; the table scores under them
names = list(strategy_names())

st.title("Compare")
st.caption("Evolve under several fitness strategies (and seeds) and put the winners side by side. The paper's "
           "story (§4): scoring distance alone gave diagonal walkers; scoring the end point gave arcs; adding the "
           "±30 cm boundaries kept gaits in the corridor but wasteful; adding efficiency and stability (the "
           "'paper' strategy) gave an approximately straight walker. Check each claim here: in hexlab's "
           "10-seed study the first three hold and the 'paper' gaits still walk shallow arcs (docs/study.md).")

c = st.columns([2.4, 1, 1, 1])
c[0].multiselect("Strategies", names, default=names, key="cmp_strategies", disabled=running)
c[1].text_input("Seeds (comma-separated)", value="1", key="cmp_seeds", disabled=running)
c[2].number_input("Population", min_value=common.MIN_POPULATION, max_value=200, value=40, step=10,
                  key="cmp_population", disabled=running)
c[3].number_input("Generations", min_value=1, max_value=300, value=60, step=10, key="cmp_generations",
                  disabled=running)
runs = common.saved_runs()
common.skipped_runs_notice()
st.multiselect("Add saved runs", list(runs), key="cmp_loaded", disabled=running,
               placeholder="run records from the Evolve page or `hexlab evolve`" if runs else "no saved runs yet")
b = st.columns([1, 1, 1, 3])
b[0].button("Run comparison", key="cmp_run", type="primary", on_click=start, disabled=running, width="stretch")
b[1].button("Stop", key="cmp_stop", on_click=stop, disabled=not running, width="stretch")
b[2].button("Clear", key="cmp_clear", on_click=clear, disabled=running, width="stretch")
if "cmp_error" in ss:
    st.error(ss.pop("cmp_error"))

progress_slot = st.empty()
chart_slot = st.empty()
draws = [0]


def curves() -> dict:
    return {j.label: common.fitness_history(j) for j in jobs if j.state is not None}


def draw() -> None:
    draws[0] += 1
    total = sum(j.budget for j in jobs)
    done = sum(max(j.generation, 0) if not j.done else j.budget for j in jobs)
    current = next((j for j in jobs if not j.done), None)
    text = f"{sum(j.done for j in jobs)} / {len(jobs)} runs finished" + (
        f" · now {current.label}, generation {max(current.generation, 0)} / {current.budget}" if current else "")
    progress_slot.progress(min(1.0, done / max(total, 1)), text=text)
    if curves():
        chart_slot.plotly_chart(fitness_figure(curves(), title="Fitness per generation"), key=f"cmp_live_{draws[0]}")


if running:
    draw()
    common.run_to_end(jobs, draw)
    st.rerun()

# Entries: finished (or stopped) jobs of this session plus the chosen saved runs.
entries = []  # (label, strategy, curve, gait)
for job in jobs:
    if job.error:
        st.error(f"{job.label}: {job.error}")
    if job.state is not None:
        entries.append((job.label, job.strategy, common.fitness_history(job), common.job_gait(job)))
for label in ss.get("cmp_loaded", []):
    if label in runs:
        try:
            loaded = common.load_run(runs[label])
        except hexlab.HexlabError as err:
            st.error(f"Cannot load {common.text(label)}: {common.user_error(err)}")
            continue
        entries.append((loaded.label, loaded.strategy, loaded.curve, loaded.gait))

if not entries:
    st.info("Press Run comparison (every strategy, seed 1, 60 generations of 40 gaits: a few seconds), "
            "or add saved runs.")
    st.stop()

states = np.stack([np.asarray(g.states) for *_, g in entries])  # (B, 18, 9)
summary = hexlab.readings.evaluate(robot, states, readings)
paths = hexlab.extrapolate_path(summary, PATH_CYCLES)  # (B, 100, 2) mm

left, right = st.columns([1, 1], gap="medium")
with left:
    st.plotly_chart(fitness_figure({label: curve for label, _, curve, _ in entries},
                                   title="Fitness per generation (Figure 6)"), key="cmp_fitness")
with right:
    st.plotly_chart(path_figure({label: paths[i] for i, (label, *_) in enumerate(entries)},
                                boundary_mm=BOUNDARY_MM, target_mm=(0.0, TARGET_MM),
                                title=f"Best gaits over {PATH_CYCLES} cycles (Figures 5, 7)"), key="cmp_paths")

rows = []
for i, (label, strategy, curve, _) in enumerate(entries):
    own = (get_strategy(strategy)(summary[i], **apply_readings(strategy, None, readings)[1]).total[0]
           if strategy in names else float("nan"))
    rows.append({
        "run": label,
        "strategy": strategy,
        "fitness (own strategy)": own,
        "direction of travel vs ahead (°)": summary.direction_deg[i],
        "heading change (°/cycle)": summary.heading_change_deg[i],
        "lateral drift after 100 cycles (mm)": paths[i, -1, 0],
        "ahead after 100 cycles (mm)": paths[i, -1, 1],
        "distance ρ (mm/cycle)": summary.rho_mm[i],
        "feet lifted per cycle α": int(summary.steps[i]),
        "height std (mm)": summary.height_std_mm[i],
        "stance-foot slide (mm/cycle)": summary.slide_mm[i],
    })
st.markdown("**Each run's best gait**")
# Short headers (the full name is each column's tooltip; "per cycle" is said once, in the caption), so the
# table fits at 1280 px without scrolling (tests/e2e/test_layout_browser.py).
SHORT = {"fitness (own strategy)": ("fitness (%)", "%.1f"), "direction of travel vs ahead (°)": ("direction (°)", "%+.1f"),
         "heading change (°/cycle)": ("turn (°)", "%+.2f"),
         "lateral drift after 100 cycles (mm)": ("x₁₀₀ (mm)", "%+.0f"),
         "ahead after 100 cycles (mm)": ("y₁₀₀ (mm)", "%+.0f"), "distance ρ (mm/cycle)": ("ρ (mm)", "%.1f"),
         "feet lifted per cycle α": ("α", "%d"), "height std (mm)": ("height std (mm)", "%.1f"),
         "stance-foot slide (mm/cycle)": ("slide (mm)", "%.0f")}
st.dataframe(pd.DataFrame(rows).set_index("run"), width="stretch", key="cmp_table",
             column_config={c: st.column_config.NumberColumn(label, help=c, format=fmt)
                            for c, (label, fmt) in SHORT.items() if c in rows[0]})
st.caption("Per cycle unless the header says otherwise; hover a header for its full name. "
           "Direction of travel: the angle of one cycle's displacement from straight ahead (left +). Turn: "
           "how far the robot turns per cycle; a non-zero value bends the path into an arc. x₁₀₀: lateral drift "
           "after 100 cycles (the boundaries are at ±300 mm); y₁₀₀: how far ahead. ρ: distance per cycle. "
           "α: feet lifted per cycle (the paper's efficiency). Height std: how much the body bobs (the paper's "
           "stability). Slide: how far the stance feet slip.")
