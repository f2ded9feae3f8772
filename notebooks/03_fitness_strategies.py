# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Lesson 3 — Fitness strategies, and how evolution games them
#
# *Currie, Beckerleg & Collins (2010), §3.1 and §4*
#
# A GA optimises exactly what the fitness function measures — not what you meant. The paper tried
# four strategies before the robot walked straight:
#
# | # | strategy (hexlab name) | what it rewarded | what evolution found |
# |---|---|---|---|
# | 1 | `distance` | walk far with a constant heading | walking **diagonally** |
# | 2 | `target` | end near a target 1 m ahead after 100 cycles | walking in an **arc** |
# | 3 | `bounded` | as 2, but stop when leaving $\|x\| \le 300$ mm | straighter, but very **inefficient** |
# | 4 | `paper` | 75 % bounded target + 25 % efficiency and stability | an approximately straight walk |
#
# In this lesson you score the strategies on preset and random gaits, build summaries that expose
# each loophole, and evolve a gait under each strategy to watch the loophole being used.

# %% tags=["parameters"]
GENERATIONS = 300   # per strategy, for the evolved gaits of section 5
SEED = 1
N_RANDOM = 1000     # random LUTs scored in section 3

# %%
import numpy as np
import pandas as pd
import plotly.express as px
import ipywidgets as widgets
from IPython.display import display

import hexlab
from hexlab import viz
from explore import explore  # notebooks/explore.py: interact that redraws in place
from hexlab.evolution import GAConfig, GeneticAlgorithm
from hexlab.fitness import FitnessResult, get_strategy, register_strategy, strategy_names

robot = hexlab.default_robot()
pd.DataFrame({n: {"description": get_strategy(n).description, "parameters": dict(get_strategy(n).defaults)}
              for n in strategy_names()}).T

# %% [markdown]
# ## 1. The paper's final strategy (eqs. 16–20)
#
# From one simulated cycle, eq. 16 extrapolates the position after $n + 1 = 1 \ldots 100$ cycles.
# The walk is stopped at the first cycle whose $|x| > 300$ mm (the "vertical boundaries"), else
# after 100 cycles, and the distance to the target $(0, 1000)$ mm becomes a percentage:
#
# $$\text{Target } F = 100 - \frac{\sqrt{(0 - x)^2 + (1000 - y)^2}}{10} \qquad (17)$$
#
# Efficiency counts the steps $\alpha$ (feet lifted) in one cycle, at least six; stability uses the
# standard deviation $\beta$ of the body height in cm:
#
# $$\text{Efficiency} = 80 - 5\alpha \quad (18) \qquad \text{Stability} = 50 - 8\beta \quad (19)$$
# $$\text{Final Fitness} = 0.25\,(\text{Efficiency} + \text{Stability}) + 0.75\,\text{Target } F \qquad (20)$$
#
# A six-step gait with a perfectly level body that stops exactly at the target scores 100 %.
# Every strategy is a function of the per-cycle `CycleSummary` only (see docs/fitness.md for the
# unit decisions, e.g. $\beta$ in cm).
#
# ## 2. The presets

# %%
preset_names = [n for n in hexlab.preset_names()]
presets = hexlab.evaluate_gaits(robot, np.stack([hexlab.load_preset(n).states for n in preset_names]))

def score_table(summary, index):
    """Every strategy's total for a batch of summaries, plus the motion that explains it."""
    table = pd.DataFrame({n: get_strategy(n)(summary).total for n in strategy_names()}, index=index)
    table["mm/cycle"] = summary.rho_mm
    table["direction deg"] = summary.direction_deg
    table["turn deg/cycle"] = summary.heading_change_deg
    table["steps"] = summary.steps
    table["height std mm"] = summary.height_std_mm
    return table.round(2)

score_table(presets, preset_names)

# %% [markdown]
# Notice: the hand-made gaits walk straight, ~79 mm per cycle, with six steps — yet `target`,
# `bounded` and `paper` score them **below zero**. After 100 cycles they are almost 8 m ahead, 7 m
# past a target 1 m away. Eq. 17 rewards stopping at the target, so the ideal stride is
# 1000 mm / 100 cycles = 10 mm per cycle. `distance` caps at 100 % once the robot covers 1 m, so it
# cannot tell a fast gait from a barely-fast-enough one. This is a property of the paper's
# formulas, faithfully reproduced — not a bug in the gaits.
#
# ## 3. Random gaits
#
# What does the fitness landscape look like from a random population (the GA's generation 0)?

# %%
rng = np.random.default_rng(SEED)
random_luts = rng.integers(0, robot.states, size=(N_RANDOM, 18, 9))
random_summary = hexlab.evaluate_gaits(robot, random_luts)
random_scores = score_table(random_summary, range(N_RANDOM))
long = random_scores[list(strategy_names())].melt(var_name="strategy", value_name="fitness")
px.histogram(long, x="fitness", color="strategy", facet_row="strategy", nbins=80, height=700,
             title=f"Fitness of {N_RANDOM} random LUTs").update_yaxes(matches=None).show()
print("Spearman rank correlation between strategies on random gaits:")
random_scores[list(strategy_names())].corr(method="spearman").round(2)


# %% [markdown]
# ## 4. The loopholes, constructed
#
# Because a strategy sees only the summary, we can hand it summaries that isolate each loophole:
#
# * **diagonal** and **sideways**: 10 mm per cycle at 45° and 90°, no turning;
# * **arc**: a constant turn of 2° per cycle, with the stride solved from eq. 16 so that the
#   robot lands exactly on the target after 100 cycles;
# * **inefficient**: the straight 10 mm stride, but 30 steps per cycle;
# * **wobbly**: the straight stride with a 20 mm height standard deviation.

# %%
def summary_of(rows):
    """A CycleSummary from dicts with dx, dy (mm), turn (deg/cycle), steps, height_std (mm)."""
    col = lambda key, default=0.0: np.array([float(r.get(key, default)) for r in rows])
    dx, dy = col("dx"), col("dy")
    return hexlab.CycleSummary(
        dx_mm=dx, dy_mm=dy, rho_mm=np.hypot(dx, dy), direction_deg=np.degrees(np.arctan2(-dx, dy)),
        heading_change_deg=col("turn"), height_mean_mm=col("height", 110.0), height_std_mm=col("height_std"),
        slide_mm=col("slide"), steps=col("steps", 6), increments=col("increments", 36), unstable_fraction=col("unstable"))

turn = np.radians(2.0)                                    # arc: solve eq. 16 for the stride
step = 1000j * (1 - np.exp(1j * turn)) / (1 - np.exp(100j * turn))
cases = {
    "straight":    dict(dy=10),
    "diagonal":    dict(dx=-7.071, dy=7.071),
    "sideways":    dict(dx=-10),
    "arc":         dict(dx=step.real, dy=step.imag, turn=2.0),
    "inefficient": dict(dy=10, steps=30),
    "wobbly":      dict(dy=10, height_std=20),
}
constructed = summary_of(list(cases.values()))
display(score_table(constructed, list(cases)))
viz.path_figure({n: p for n, p in zip(cases, hexlab.extrapolate_path(constructed, 100))},
                title="Constructed summaries over 100 cycles").show()

# %% [markdown]
# Read the table column by column:
#
# * `distance` gives the straight, diagonal and sideways walkers the same score: it never asks
#   *which way* — the loophole the paper's first GA found.
# * `target` gives the arc the same score as the straight walk: only the end point counts.
# * `bounded` stops the arc where it leaves $|x| \le 300$ mm, but still cannot see the inefficient
#   or wobbly gait.
# * `paper` finally ranks the straight, efficient, level gait first — though the wobble costs
#   little: eq. 19 takes 8 points per cm of height deviation, and eq. 20 keeps a quarter of that.
#
# ## 5. The loopholes, evolved
#
# Now let the GA find them. One run of `GENERATIONS` generations per strategy, same seed (so the
# same initial population and the same operator draws — only the fitness differs). The table's
# *diagnosis* column flags an **arc** (a turn beyond 1° per cycle), a **diagonal** walk (no such
# turn, but a direction of travel beyond 10° from ahead) and an **inefficient** gait (more than 12
# steps per cycle, twice the tripod's six). None of the first three strategies measures steps, so
# expect all of them to be inefficient — the paper noticed it only once the path was straight. Evolution is random: another seed or a shorter run may show a
# loophole less clearly, or not at all — try it.

# %%
evolved = {}
for name in strategy_names():
    strategy = get_strategy(name)
    ga = GeneticAlgorithm(GAConfig(generations=GENERATIONS), lambda s, f=strategy: f(hexlab.evaluate_gaits(robot, s)).total,
                          seed=SEED)
    for state in ga.run():
        pass
    evolved[name] = hexlab.Gait(state.best_lut, name=f"evolved under {name}")
    print(f"{name:9s} best {state.best_fitness:7.2f} % after {state.generation} generations ({state.elapsed_s:.1f} s)")

evolved_summary = hexlab.evaluate_gaits(robot, np.stack([g.states for g in evolved.values()]))
table = score_table(evolved_summary, [f"evolved under {n}" for n in evolved])

def diagnose(row):
    found = []
    if abs(row["turn deg/cycle"]) > 1: found.append("arc")
    elif abs(row["direction deg"]) > 10: found.append("diagonal")   # straight, but not ahead
    if row["steps"] > 12: found.append("inefficient")
    return ", ".join(found) or "-"

table["diagnosis"] = table.apply(diagnose, axis=1)
table

# %% [markdown]
# Do not be surprised if the `paper` row is flagged too: the paper's own conclusion reports that
# other runs "formed larger arcs rather than the desired straight line". The final strategy makes
# the loopholes less rewarding; it does not close them. Lesson 5 measures how often over many seeds.
#
# Each row is one evolved gait scored by *every* strategy: the diagonal of the first four columns
# is what each GA optimised; the off-diagonal entries show how the gait fares under the other
# rules. The paths and the 3-D walks make the loopholes visible:

# %%
evolved_paths = hexlab.extrapolate_path(evolved_summary, 100)
viz.path_figure({n: p for n, p in zip(evolved, evolved_paths)}, title="Evolved gaits over 100 cycles").show()

which = widgets.ToggleButtons(options=list(evolved), description="evolved under")

def show_walk(name):
    t = hexlab.simulate(robot, evolved[name], cycles=3).trajectory
    return viz.iframe_html(viz.trajectory_html(t, fps=20, height_px=420), height_px=420)

explore(show_walk, name=which)

# %% [markdown]
# ## 6. Try it: tune the paper's strategy
#
# The paper's weights and limits are choices. Move the sliders to re-score the presets and the
# evolved gaits under `paper` with other parameters (the path figure shows the boundaries).

# %%
every = hexlab.CycleSummary.concatenate([presets, evolved_summary])
labels = preset_names + [f"evolved under {n}" for n in evolved]

def rescore(boundary_mm=300.0, target_weight=0.75, efficiency_per_step=5.0, cycles=100):
    result = get_strategy("paper")(every, boundary_mm=boundary_mm, target_weight=target_weight,
                                   secondary_weight=1 - target_weight,
                                   efficiency_per_step=efficiency_per_step, cycles=cycles)
    table = pd.DataFrame({"paper": result.total, **{k: result.components[k] for k in
                                                    ("target_f", "efficiency", "stability", "stop_cycle")}},
                         index=labels).round(2)
    paths = hexlab.extrapolate_path(every, cycles)
    return [table, viz.path_figure({n: p for n, p in zip(labels, paths) if "evolved" in n}, boundary_mm=boundary_mm)]

explore(rescore, row=False,
        boundary_mm=widgets.FloatSlider(value=300, min=50, max=1000, step=50, continuous_update=False),
        target_weight=widgets.FloatSlider(value=0.75, min=0, max=1, step=0.05, continuous_update=False),
        efficiency_per_step=widgets.FloatSlider(value=5, min=0, max=10, step=0.5, continuous_update=False),
        cycles=widgets.IntSlider(value=100, min=10, max=200, step=10, continuous_update=False))

# %% [markdown]
# ## Exercises

# %% [markdown]
# ### Exercise 1 — eq. 20 by hand
#
# For the gait evolved under `paper`, take `target_f`, `efficiency` and `stability` from
# `get_strategy("paper")(summary).components` and recompute the total with eq. 20. Then check
# eq. 18 from `summary.steps` and eq. 19 from `summary.height_std_mm` (mind the units).

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# s = hexlab.evaluate_gaits(robot, evolved["paper"].states)
# r = get_strategy("paper")(s)
# c = r.components
# print("eq. 20:", float(0.25 * (c["efficiency"][0] + c["stability"][0]) + 0.75 * c["target_f"][0]), "hexlab:", float(r.total[0]))
# print("eq. 18:", 80 - 5 * max(int(s.steps[0]), 6), "hexlab:", float(c["efficiency"][0]))
# print("eq. 19:", 50 - 8 * float(s.height_std_mm[0]) / 10, "hexlab:", float(c["stability"][0]))   # beta in cm
# ```
#
# </details>

# %% [markdown]
# ### Exercise 2 — the ideal stride
#
# Using `summary_of`, score straight six-step level gaits with strides of 0, 1, ..., 100 mm per
# cycle under every strategy and plot fitness against stride. Which stride does each strategy
# prefer, and why does `distance` have a plateau?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# strides = np.arange(0, 101)
# scan = summary_of([dict(dy=d) for d in strides])
# curves = pd.DataFrame({n: get_strategy(n)(scan).total for n in strategy_names()}, index=strides)
# px.line(curves, labels={"index": "stride (mm per cycle)", "value": "fitness (%)"}).show()
# print(curves.idxmax())   # target/bounded/paper peak at 10 mm (100 cycles x 10 mm = the 1 m target);
# # distance reaches its cap of 100 at 10 mm and stays there: any faster stride is just as good.
# ```
#
# </details>

# %% [markdown]
# ### Exercise 3 — close a loophole yourself
#
# Register a strategy of your own with `register_strategy` (use `replace=True` so the cell can be
# re-run) that rewards forward progress after 100 cycles but penalises sideways drift, turning and
# extra steps. Score the constructed cases and the evolved gaits with it. Which loophole does it
# still leave open?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# @register_strategy("forward_straight", replace=True)
# def forward_straight(summary, *, cycles: int = 100, drift_weight: float = 1.0, step_weight: float = 2.0):
#     """Forward distance after `cycles` cycles minus sideways drift and extra steps (percent of 1 m)."""
#     end = hexlab.extrapolate_path(summary, cycles)[:, -1]
#     forward = np.minimum(end[:, 1], 1000.0) / 10.0
#     drift = drift_weight * np.abs(end[:, 0]) / 10.0
#     extra = step_weight * np.maximum(summary.steps - 6, 0)
#     return FitnessResult(total=forward - drift - extra, components={"forward": forward, "drift": drift, "extra": extra})
#
# mine = get_strategy("forward_straight")
# print(pd.DataFrame({"constructed": mine(constructed).total}, index=list(cases)).round(1))
# print(pd.DataFrame({"evolved": mine(evolved_summary).total}, index=list(evolved)).round(1))
# # Still open: wobbly (height is ignored), and anything fast enough earns the same capped reward.
# ```
#
# </details>
