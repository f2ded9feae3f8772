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
# # Lesson 6 — Many good gaits, and a broken leg
#
# *Beyond the paper: Mouret & Clune (2015), "Illuminating search spaces by mapping elites";
# Cully, Clune, Tarapore & Mouret (2015), "Robots that can adapt like animals"*
#
# The paper's §4 tells how one objective was gamed four times: the robot walked diagonally,
# in arcs, inefficiently. A genetic algorithm returns *one* gait — the best for its objective.
# **MAP-Elites** asks a different question: *what is the best gait for every kind of
# behaviour?* It cuts the behaviour space into cells and keeps one elite per cell:
#
# 1. draw gaits from the map (random gaits at first);
# 2. mutate them (the GA's mutation operator);
# 3. walk each child for one cycle and measure its behaviour and its quality;
# 4. the child takes the cell of its behaviour if the cell is empty or it beats the elite there.
#
# Formally, with behaviour descriptor $b(g)$ and quality $f(g)$ of a gait $g$, and the cells $C_j$
# of the behaviour space, MAP-Elites looks for
# $$g_j^\star = \arg\max_{g \,:\, b(g) \in C_j} f(g) \quad \text{for every cell } j.$$
#
# The map pays off when the robot breaks. Cully et al. let a damaged hexapod find a working gait
# in a handful of trials: **Intelligent Trial and Error** treats the map as a *prior* and learns,
# trial by trial, how wrong it is for the damaged body.
#
# In this lesson: the GA and MAP-Elites on the same budget, the map, a damage and its recovery.

# %% tags=["parameters"]
EVALUATIONS = 3000   # budget of each method (the GA: 100 + 100 per generation)
SEED = 1
DAMAGE = "leg_removed:FR"   # or "short_tibia:ML:0.5", "stuck:FL_hip:0"

# %%
import numpy as np
import pandas as pd

import ipywidgets as widgets

import hexlab
from hexlab import extras, viz
from hexlab.evolution import GAConfig, GeneticAlgorithm
from hexlab.viz import map_figure, trajectory_html

extras.require("illumination", "Lesson 6")  # without pyribs: one line saying how to add it
robot = hexlab.default_robot()

# %% [markdown]
# ## 1. One budget, two searches
#
# The behaviour space `travel` has two axes: the **direction of travel** (degrees from straight
# ahead) and the **heading change per cycle** — exactly the axes along which §4's strategies were
# gamed. A 36 × 30 grid: 10° by 2° cells. Quality is the paper's final fitness (eqs. 16–20).
#
# To compare fairly, we also give the GA a map: every gait the GA evaluates is offered to an
# archive with the same cells (`Illumination.insert` as the GA's evaluation function).

# %%
config = hexlab.IlluminationConfig(descriptor="travel", quality="paper", evaluations=EVALUATIONS)
me = hexlab.Illumination(config, robot, seed=SEED)
for stats in me.run():
    pass

ga_map = hexlab.Illumination(config, robot, seed=SEED)       # only its archive is used
generations = max(EVALUATIONS // 100 - 1, 0)
ga = GeneticAlgorithm(GAConfig(generations=generations), ga_map.insert, seed=SEED)
for state in ga.run():
    pass

rows = []
for name, ill in (("MAP-Elites", me), ("paper's GA", ga_map)):
    s = ill.stats()
    rows.append({"method": name, "evaluations": ill.evaluations, "cells filled": s.filled,
                 "coverage %": round(100 * s.coverage, 1), "QD-score": round(s.qd_score), "best": round(s.best, 2)})
pd.DataFrame(rows)

# %% [markdown]
# *QD-score* is the sum over filled cells of max(quality, 0): it grows with both how many kinds of
# gait were found and how good each is. Which method finds the single best gait? Which one finds
# good gaits of more kinds? (docs/illumination.md holds the same comparison over five seeds.)
#
# How the map filled up, iteration by iteration:

# %%
import plotly.express as px

history = pd.DataFrame([vars(h) for h in me.history])
px.line(history, x="evaluations", y=["coverage"], title="MAP-Elites: share of the 1,080 cells filled")

# %% [markdown]
# ## 2. The map
#
# Each square is one cell; its colour is the quality of its elite. The crosses are the best gaits
# of the committed study's GA runs under the four §4 strategies: where did each strategy end up?

# %%
import json
from pathlib import Path

study = Path("..") / "docs" / "study" / "records"
marks = {}
for manifest in sorted(study.glob("*/manifest.json")):
    name = json.loads(manifest.read_text())["strategy"]["name"]
    gait = hexlab.load_gait(manifest.parent / "best_gait.json")
    s = hexlab.evaluate_gaits(robot, gait.states)
    marks.setdefault(f"GA best, {name}", []).append([s.direction_deg[0], s.heading_change_deg[0]])
elites = me.elites()
d = me.descriptor
map_figure(elites.measures, elites.objective, d.labels, d.ranges, d.cells, selected=elites.best(),
           marks={k: np.array(v) for k, v in marks.items()}, title="MAP-Elites map (travel), GA bests as crosses",
           titles=d.titles, quality="fitness, 'paper' strategy (%)")

# %% [markdown]
# The best elite walks like this (two cycles):

# %%
best = hexlab.Gait(elites.states[elites.best()], name="best elite")
tr = hexlab.simulate(robot, best, cycles=2).trajectory
viz.display_html(trajectory_html(tr, fps=20, height_px=380), height_px=390)

# %% [markdown]
# Browse the map: pick a row (elites are sorted by cell) and read its behaviour and quality.

# %%
from explore import explore  # notebooks/explore.py: interact that redraws in place


def describe(row=0):
    values = {k: round(float(v), 2) for k, v in zip(d.labels, elites.measures[row])}
    return pd.DataFrame([{"cell": int(elites.cell[row]), "quality": round(float(elites.objective[row]), 2), **values}])


explore(describe, row=widgets.IntSlider(value=int(elites.best()), min=0, max=len(elites) - 1,
                                        continuous_update=False))

# %% [markdown]
# ## 3. A broken leg
#
# For damage recovery the map's behaviour is Cully's **duty factor**: for each leg, the share of
# the cycle its foot is on the ground (6-D, a CVT archive of cells). A damage is a modifier on the
# robot: `hexlab.damaged(robot, "leg_removed:FR")`. Every hexlab function then walks the damaged
# robot.

# %%
duty_map = hexlab.Illumination(hexlab.IlluminationConfig(descriptor="duty", quality="paper",
                                                         evaluations=EVALUATIONS, cvt_cells=300), robot, seed=SEED)
for _ in duty_map.run():
    pass
duty = duty_map.elites()
broken = hexlab.damaged(robot, DAMAGE)
fitness = hexlab.get_strategy("paper")
intact_best = duty.states[duty.best()]
print(f"the map's best gait: {duty.objective.max():.2f} on the intact robot, "
      f"{fitness(hexlab.evaluate_gaits(broken, intact_best)).total[0]:.2f} with damage {DAMAGE}")

# %% [markdown]
# ## 4. Intelligent Trial and Error
#
# A Gaussian process over the behaviour space has the map as its prior mean. Each trial walks one
# gait on the damaged robot; the GP learns the difference between the map and reality, and the
# next trial is the gait with the highest *mean + κ · uncertainty* (UCB),
# $$x_{t+1} = \arg\max_i \; \mu_t(x_i) + \kappa\, \sigma_t(x_i), \qquad \mu_0(x_i) = P(x_i),$$
# where $P$ is the map's quality. It stops once a trial reaches 90 % of the best prediction
# $\max_i \mu_t(x_i)$.

# %%
result = hexlab.adapt(duty, duty_map.descriptor.ranges, broken, "paper")
pd.DataFrame([vars(t) for t in result.trials]).round(2)

# %%
print(f"{len(result.trials)} trials: from {result.first_observed:.2f} (the intact best, damaged) "
      f"to {result.best_observed:.2f}")
tr = hexlab.simulate(broken, hexlab.Gait(result.best_states), cycles=2).trajectory
viz.display_html(trajectory_html(tr, fps=20, height_px=380), height_px=390)

# %% [markdown]
# ## Exercises

# %% [markdown]
# ### Exercise 1 — how many evaluations would the GA need?
#
# Re-run the paper's GA on the damaged robot (same seed, 30 generations) and find the number of
# evaluations after which its best gait first reaches the recovered quality. Compare with the
# number of trials Intelligent Trial and Error needed.

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# from hexlab.runs import make_evaluator
# ga_damaged = GeneticAlgorithm(GAConfig(generations=30), make_evaluator(broken, "paper"), seed=SEED)
# reached = None
# for st in ga_damaged.run():
#     if reached is None and st.best_fitness >= result.best_observed:
#         reached = st.evaluations
# print("GA evaluations to reach", round(result.best_observed, 2), ":", reached,
#       "| ITE trials:", len(result.trials), "| GA best after 30 generations:", round(st.best_fitness, 2))
# # A trial is a walk on the real (damaged) robot: trials are what is expensive. The map was built
# # before the damage, on the intact robot (in simulation), once.
# ```
#
# </details>

# %% [markdown]
# ### Exercise 2 — other damages
#
# Try the three damages of docs/illumination.md (`leg_removed:FR`, `short_tibia:ML:0.5`,
# `stuck:FL_hip:0`) on the same map: which damage costs the intact best gait most, and which
# needs the most trials?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# rows = []
# for spec in ("leg_removed:FR", "short_tibia:ML:0.5", "stuck:FL_hip:0"):
#     r = hexlab.adapt(duty, duty_map.descriptor.ranges, hexlab.damaged(robot, spec), "paper")
#     rows.append({"damage": spec, "trials": len(r.trials), "intact best, damaged": round(r.first_observed, 2),
#                  "recovered": round(r.best_observed, 2)})
# print(pd.DataFrame(rows))
# # The stuck hip pins one foot low: the body tilts onto it and the intact best gait drops the most.
# ```
#
# </details>

# %% [markdown]
# ### Exercise 3 — exploration
#
# `AdaptConfig(kappa=...)` weighs the uncertainty in the choice of the next trial. Run the
# recovery with `kappa=0` (pure exploitation of the prediction) and `kappa=1`: what changes?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# for kappa in (0.0, 0.05, 1.0):
#     r = hexlab.adapt(duty, duty_map.descriptor.ranges, broken, "paper", config=hexlab.AdaptConfig(kappa=kappa))
#     print(f"kappa {kappa}: {len(r.trials)} trials, recovered {r.best_observed:.2f}")
# # With a large kappa the trials wander to cells the GP knows little about; with kappa 0 each trial
# # is the best prediction, which can get stuck re-predicting near gaits already tried.
# ```
#
# </details>
