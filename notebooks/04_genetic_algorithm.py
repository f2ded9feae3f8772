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
# # Lesson 4 — The genetic algorithm
#
# *Currie, Beckerleg & Collins (2010), §3.2 and Figure 6*
#
# The chromosome is the gait LUT itself: 18 servos × 9 positions = 162 genes, each one of 20
# states. One generation of the paper's GA:
#
# 1. start from a population of 100 LUTs (random at first) with their fitness;
# 2. make 100 offspring, copies of the parents, each receiving a **two-point crossover** segment
#    from another parent;
# 3. **mutate** 5 offspring, 10 random genes each, a mutation rate of
#    $$\frac{5 \times 10}{100 \times 162} = 0.31\,\% \text{ of all offspring genes};$$
# 4. simulate the offspring and compute their fitness;
# 5. **pair-based tournament**: parent $i$ and offspring $i$ compete, the fitter keeps slot $i$;
# 6. shuffle the population, and repeat until the fitness is good enough.
#
# In this lesson you look at every operator on real LUTs, step an evolution by hand, and read
# fitness curves like the paper's Figure 6.

# %% tags=["parameters"]
GENERATIONS = 300   # per run in section 5
SEEDS = 4           # independent runs for the Figure 6 curves (the paper showed four)
SEED = 7            # the run stepped by hand

# %%
import numpy as np
import pandas as pd
import plotly.express as px
import plotly.graph_objects as go
import ipywidgets as widgets
from IPython.display import display

import hexlab
from hexlab import viz
from explore import Live, explore, to_html  # notebooks/explore.py: interact that redraws in place
from hexlab.evolution import (GAConfig, GeneticAlgorithm, gene_diversity, mutate, pair_tournament,
                              random_population, two_point_crossover)
from hexlab.fitness import get_strategy

robot = hexlab.default_robot()
ROWS = [f"{leg} {joint}" for leg in hexlab.LEG_NAMES for joint in hexlab.JOINT_NAMES]

def mask_figure(mask, title, colors=("white", "darkorange")):
    """An (18, 9) boolean mask as a heatmap with the LUT's row labels."""
    fig = go.Figure(go.Heatmap(z=mask.astype(int), x=list(range(1, 10)), y=ROWS, zmin=0, zmax=1, showscale=False,
                               colorscale=[[0, colors[0]], [1, colors[1]]], xgap=1, ygap=1))
    fig.update_yaxes(autorange="reversed")
    fig.update_layout(title=title, height=480, width=420, xaxis_title="static position")
    return fig

print(GAConfig())
print(f"mutation rate: {GAConfig().mutation_rate:.2%}")

# %% [markdown]
# ## 1. Chromosomes
#
# A random population: every gene uniform in $0 \ldots 19$. Randomness in hexlab is always an
# explicit `numpy.random.Generator`, so everything below is reproducible.

# %%
rng = np.random.default_rng(SEED)
parents = random_population(rng, 2)          # (2, 18, 9) int8
viz.lut_figure(parents[0], title="parent A").show()
viz.lut_figure(parents[1], title="parent B").show()


# %% [markdown]
# ## 2. Two-point crossover
#
# The 162 genes are read row by row (servo-major). Two cut points $0 \le a < b \le 162$ are drawn;
# the offspring is a copy of its parent with genes $[a, b)$ taken from a partner. A segment is
# therefore a run of consecutive positions of one servo that may spill over into the next servos.
# Move the slider to draw other cut points.

# %%
def show_crossover(draw=0):
    offspring, partner, a, b = two_point_crossover(parents, np.random.default_rng(draw))
    taken = np.zeros(162, bool)
    taken[a[0]:b[0]] = True
    taken = taken.reshape(18, 9)
    title = (f"genes [{a[0]}, {b[0]}) from parent {'AB'[partner[0]]}: {taken.sum()} genes, "
             f"servos {ROWS[a[0] // 9]} .. {ROWS[(b[0] - 1) // 9]}")
    return [mask_figure(taken, title), viz.lut_figure(offspring[0], title="offspring A").update_layout(width=560)]

explore(show_crossover, draw=widgets.IntSlider(value=0, min=0, max=50, continuous_update=False))

# %% [markdown]
# ## 3. Mutation
#
# A mutated gene gets a *different* state, uniform among the other 19. Here one of the two offspring
# gets 10 mutated genes (the paper: 5 of the 100 offspring, 10 genes each).

# %%
offspring, _, _, _ = two_point_crossover(parents, np.random.default_rng(0))
mutated, which, sites = mutate(offspring, np.random.default_rng(1), mutants=1, genes_per_mutant=10)
changed = mutated[which[0]] != offspring[which[0]]
print(f"LUT {which[0]} mutated at flat genes {sorted(sites[0].tolist())}")
print("before:", offspring[which[0]][changed].tolist())
print("after: ", mutated[which[0]][changed].tolist())
mask_figure(changed, "mutated genes", colors=("white", "crimson")).show()

# %% [markdown]
# ## 4. Pair tournament and diversity
#
# Slot $i$ keeps the fitter of parent $i$ and offspring $i$; a tie keeps the offspring, so neutral
# changes can drift. Because no slot ever gets worse, **the best gait is never lost** — the paper's
# "the best performing chromosome is always kept" comes for free.
#
# Diversity is the mean share of genes that differ between two LUTs of the population: about
# $1 - 1/20 = 0.95$ for a random population, 0 when all LUTs are identical.

# %%
parent_fitness = np.array([40.0, 55.0, 60.0])
child_fitness = np.array([42.0, 50.0, 60.0])
trio = random_population(np.random.default_rng(2), 3)
_, kept, won = pair_tournament(trio, parent_fitness, trio, child_fitness)
print(pd.DataFrame({"parent": parent_fitness, "offspring": child_fitness, "kept": kept, "offspring won": won}))

random_pop = random_population(np.random.default_rng(3), 100)
clones = np.repeat(random_pop[:1], 100, axis=0)
print(f"diversity of a random population: {gene_diversity(random_pop):.3f}, of 100 clones: {gene_diversity(clones):.3f}")

# %% [markdown]
# ## 5. An evolution, stepped by hand
#
# `GeneticAlgorithm` never owns the loop: `init()` gives generation 0, `step(state)` one more
# generation, each a frozen `GAState`. The fitness is the paper's final strategy (Lesson 3).

# %%
strategy = get_strategy("paper")

def evaluate(states):                # (B, 18, 9) LUTs -> (B,) fitness, higher is better
    return strategy(hexlab.evaluate_gaits(robot, states)).total

ga = GeneticAlgorithm(GAConfig(generations=GENERATIONS), evaluate, seed=SEED)
state = ga.init()
for _ in range(5):
    state = ga.step(state)
pd.DataFrame(state.history).round(3)

# %% [markdown]
# Press **Step** to run more generations and watch the curves grow (best solid, mean dashed):

# %%
curve = go.FigureWidget(layout=dict(title="Stepped by hand", xaxis_title="generation", yaxis_title="fitness (%)",
                                    height=380))
curve.add_scatter(name="best", mode="lines")
curve.add_scatter(name="mean", mode="lines", line=dict(dash="dash"))
n_steps = widgets.IntSlider(value=10, min=1, max=100, description="generations")
button = widgets.Button(description="Step", button_style="primary")
status = widgets.Label()

def on_step(_):
    global state
    for _ in range(n_steps.value):
        state = ga.step(state)
    table = pd.DataFrame(state.history)
    with curve.batch_update():
        curve.data[0].x, curve.data[0].y = table["generation"], table["best"]
        curve.data[1].x, curve.data[1].y = table["generation"], table["mean"]
    status.value = (f"generation {state.generation}: best {state.best_fitness:.2f} % "
                    f"(first reached in generation {state.best_generation}), diversity {table['diversity'].iloc[-1]:.3f}")

button.on_click(on_step)
on_step(None)
Live(widgets.VBox([widgets.HBox([n_steps, button, status]), curve]), to_html(go.Figure(curve)))

# %% [markdown]
# ## 6. Figure 6 — fitness across several GA runs
#
# `ga.run()` yields one state per generation until a stop criterion holds (here: the generation
# budget). Each seed gives an independent run.

# %%
runs = {}
for seed in range(SEEDS):
    run_ga = GeneticAlgorithm(GAConfig(generations=GENERATIONS), evaluate, seed=seed)
    for final in run_ga.run():
        pass
    runs[f"seed {seed}"] = final
    print(f"seed {seed}: best {final.best_fitness:.2f} % ({final.stop_reason}, {final.elapsed_s:.1f} s)")

histories = {name: pd.DataFrame(s.history) for name, s in runs.items()}
viz.fitness_figure(histories, title=f"Figure 6: fitness across {SEEDS} GA runs").show()
diversity = pd.concat({n: h.set_index("generation")["diversity"] for n, h in histories.items()}, axis=1)
px.line(diversity, labels={"value": "gene diversity", "variable": "run"}, title="Diversity over the generations").show()

# %% [markdown]
# The best gait of the best run, as a LUT and walking:

# %%
champion_name = max(runs, key=lambda n: runs[n].best_fitness)
champion = hexlab.Gait(runs[champion_name].best_lut, name=f"best of {champion_name}")
viz.lut_figure(champion.states, title=champion.name).show()
walk = hexlab.simulate(robot, champion, cycles=3).trajectory
viz.display_html(viz.trajectory_html(walk, fps=20))

# %% [markdown]
# ## Exercises

# %% [markdown]
# ### Exercise 1 — elitism for free
#
# Check for every run of section 6 that the best, the mean *and the worst* fitness never decrease
# from one generation to the next. Explain from the pair tournament why all three must hold, even
# though the population is shuffled.

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# for name, h in histories.items():
#     print(name, {col: bool((np.diff(h[col]) >= -1e-9).all()) for col in ("best", "mean", "worst")})
# # Slot i keeps max(parent i, offspring i) >= parent i: every individual's slot value is monotone, and
# # shuffling only reorders the slots, so any order statistic (best, worst) and the mean are monotone too.
# # Why the tolerance? The mean is a floating-point sum: after a shuffle the same values summed in another
# # order can come out 1e-14 smaller. Try `np.diff(h["mean"]).min()` with a strict `>= 0`.
# ```
#
# </details>

# %% [markdown]
# ### Exercise 2 — evolution without mutation
#
# Run the GA with `GAConfig(mutants=0)` and the same seed and budget as `seed 0`, and compare the
# best fitness and the diversity curves. What does crossover alone do to the population?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# no_mut = GeneticAlgorithm(GAConfig(generations=GENERATIONS, mutants=0), evaluate, seed=0)
# for final_nm in no_mut.run():
#     pass
# compare = {"paper GA": histories["seed 0"], "no mutation": pd.DataFrame(final_nm.history)}
# viz.fitness_figure(compare, title="With and without mutation").show()
# print({k: round(float(v["diversity"].iloc[-1]), 3) for k, v in compare.items()})
# # Crossover only recombines genes already present, and the tournament removes losers:
# # diversity falls faster and alleles, once lost, never come back.
# ```
#
# </details>

# %% [markdown]
# ### Exercise 3 — how long is a crossover segment?
#
# Draw crossovers for a population of 10 000 random LUTs and compute the mean segment length
# $b - a$. Compare with the theory for two distinct cut points uniform on $0 \ldots N$,
# $E|a - b| = (N + 2)/3$ with $N = 162$. What share of offspring receive more than half a LUT?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# big = random_population(np.random.default_rng(0), 10_000)
# _, _, a, b = two_point_crossover(big, np.random.default_rng(1))
# length = b - a
# print(f"mean segment {length.mean():.2f} genes, theory {(162 + 2) / 3:.2f}; "
#       f"share longer than 81 genes: {(length > 81).mean():.1%}")
# px.histogram(x=length, nbins=54, labels={"x": "segment length (genes)"}).show()
# ```
#
# </details>
