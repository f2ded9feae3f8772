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
# # Lesson 5 — An ablation study
#
# *Does the paper's final fitness strategy really give straighter, more efficient gaits — and do
# mutation and crossover both matter?*
#
# One GA run proves little: the paper reports a single best gait (61.06 %) and notes that other
# runs "formed larger arcs". Here we run **several seeds per variant**, collect the outcome of each
# run in a pandas table, look at the distributions, and compare variants with non-parametric tests
# and effect sizes.
#
# | variant | fitness strategy | GA change |
# |---|---|---|
# | `paper` | paper (eqs. 16–20) | none (the paper's GA) |
# | `distance`, `target`, `bounded` | the paper's earlier strategies | none |
# | `paper, no mutation` | paper | `mutants = 0` |
# | `paper, no crossover` | paper | `crossover_rate = 0` |
#
# **Outcome metrics** are measured on each run's best gait, the same way for every variant (not
# the strategy's own fitness, which is on a different scale for each strategy): its `paper` score,
# its position after 100 cycles, the turn per cycle, the steps per cycle and the height wobble.

# %% tags=["parameters"]
SEEDS = 5           # runs per variant (seeds 0 .. SEEDS-1)
GENERATIONS = 200   # generations per run (the paper: 684 for its best gait)
POPULATION = 100

# %%
import time
import numpy as np
import pandas as pd
import plotly.express as px
import ipywidgets as widgets
from IPython.display import display
from scipy import stats

import hexlab
from hexlab import viz
from explore import explore  # notebooks/explore.py: interact that redraws in place
from hexlab.evolution import GAConfig, GeneticAlgorithm
from hexlab.fitness import get_strategy

robot = hexlab.default_robot()
base = GAConfig(population_size=POPULATION, generations=GENERATIONS)
VARIANTS = {                       # name -> (strategy, GA config)
    "paper": ("paper", base),
    "distance": ("distance", base),
    "target": ("target", base),
    "bounded": ("bounded", base),
    "paper, no mutation": ("paper", base.replace(mutants=0)),
    "paper, no crossover": ("paper", base.replace(crossover_rate=0.0)),
}
print(f"{len(VARIANTS)} variants x {SEEDS} seeds x {GENERATIONS} generations")


# %% [markdown]
# ## 1. Running the study
#
# Seeds are shared across variants. hexlab's GA draws its initial population and every operator's
# random numbers from streams that depend on the seed only, never on fitness values, so run
# `seed = 3` of `paper` and of `distance` start from the **same population** and differ only by the
# variant. That makes the runs *paired* by seed. (For long studies, save each run with
# `hexlab.runs` so that it can be inspected and resumed later.)

# %%
def outcome(lut):
    """Outcome metrics of one best gait, identical for every variant."""
    s = hexlab.evaluate_gaits(robot, lut)
    paper = get_strategy("paper")(s)
    end = hexlab.extrapolate_path(s, 100)[0, -1]
    return {
        "paper score": float(paper.total[0]),
        "target F (bounded)": float(paper.components["target_f"][0]),
        "x after 100 (mm)": float(end[0]),
        "y after 100 (mm)": float(end[1]),
        "|turn| (deg/cycle)": float(abs(s.heading_change_deg[0])),
        "steps": int(s.steps[0]),
        "height std (mm)": float(s.height_std_mm[0]),
    }

rows, curves, best_luts, best_paths = [], [], {}, {}
started = time.perf_counter()
for variant, (strategy_name, config) in VARIANTS.items():
    strategy = get_strategy(strategy_name)
    evaluate = lambda states, f=strategy: f(hexlab.evaluate_gaits(robot, states)).total
    for seed in range(SEEDS):
        ga = GeneticAlgorithm(config, evaluate, seed=seed)
        for state in ga.run():
            pass
        rows.append({"variant": variant, "seed": seed, "own fitness": state.best_fitness,
                     "best generation": state.best_generation, **outcome(state.best_lut)})
        best_luts[variant, seed] = state.best_lut
        best_paths[variant, seed] = hexlab.extrapolate_path(hexlab.evaluate_gaits(robot, state.best_lut), 100)[0]
        history = pd.DataFrame(state.history)[["generation", "best", "mean", "diversity"]]
        curves.append(history.assign(variant=variant, seed=seed))
    print(f"{variant:20s} done ({time.perf_counter() - started:.0f} s so far)")

results = pd.DataFrame(rows)
curves = pd.concat(curves, ignore_index=True)
results.round(2)

# %% [markdown]
# ## 2. The summary table: median and interquartile range per variant

# %%
METRICS = ["paper score", "target F (bounded)", "x after 100 (mm)", "|turn| (deg/cycle)", "steps", "height std (mm)"]
iqr = lambda v: v.quantile(0.75) - v.quantile(0.25)
iqr.__name__ = "IQR"
table = results.groupby("variant", sort=False)[METRICS].agg(["median", iqr])
table.round(2)


# %% [markdown]
# ## 3. Distributions — pick a metric

# %%
def show_metric(metric="paper score"):
    return px.box(results, x="variant", y=metric, points="all", hover_data=["seed"],
                  title=f"{metric}: one point per run")

explore(show_metric, metric=widgets.Dropdown(options=METRICS, value="paper score"))

# %% [markdown]
# The fitness curves of the three variants that share the `paper` strategy are directly comparable
# (the other strategies score on other scales): median best fitness over the seeds, per generation.

# %%
same_scale = curves[curves["variant"].str.startswith("paper")]
median_curves = same_scale.groupby(["variant", "generation"], sort=False)[["best", "diversity"]].median().reset_index()
px.line(median_curves, x="generation", y="best", color="variant",
        title="Median best paper fitness over the seeds").show()
px.line(median_curves, x="generation", y="diversity", color="variant", title="Median gene diversity").show()

# %% [markdown]
# And the 100-cycle paths of every run's best gait, per variant (boundaries at $x = \pm 300$ mm):

# %%
variant_w = widgets.Dropdown(options=list(VARIANTS), value="paper", description="variant")

def show_paths(variant):
    paths = {f"seed {seed}": best_paths[variant, seed] for seed in range(SEEDS)}
    return viz.path_figure(paths, title=f"{variant}: eq. 16 path of each run's best gait")

explore(show_paths, variant=variant_w)


# %% [markdown]
# ## 4. Statistical comparison
#
# With a handful of runs per variant and skewed, bounded metrics, use rank-based tests:
#
# * **Wilcoxon signed-rank** on the per-seed differences (the paired design of section 1);
# * **Mann–Whitney U** if you ignore the pairing (two independent samples);
# * the **Vargha–Delaney $A_{12}$** effect size: the probability that a run of variant A scores
#   higher than a run of variant B, ties counted half,
#   $$A_{12} = P(X_A > X_B) + \tfrac12 P(X_A = X_B) = \frac{U_A}{n_A n_B}.$$
#   $A_{12} = 0.5$ means no difference; Vargha & Delaney call $|A_{12} - 0.5| \ge 0.06, 0.14, 0.21$
#   small, medium and large.
#
# We compare `paper` against every other variant (five tests per metric), so the p-values are
# Holm-corrected. With $n$ seeds the smallest two-sided Wilcoxon p-value possible is $2/2^n$ —
# 0.0625 for 5 seeds: **a paired test cannot reach 0.05 with fewer than 6 seeds**, and after the
# Holm correction it needs more (Exercise 2). Look at the effect sizes, not only at the p-values.

# %%
def a12(x, y):
    """Vargha-Delaney A: probability that a value of x exceeds one of y (ties count 1/2)."""
    x, y = np.asarray(x, float)[:, None], np.asarray(y, float)[None, :]
    return float((x > y).mean() + 0.5 * (x == y).mean())

def magnitude(a):
    d = abs(a - 0.5)
    return "negligible" if d < 0.06 else "small" if d < 0.14 else "medium" if d < 0.21 else "large"

def holm(p):
    """Holm-Bonferroni adjusted p-values."""
    p = np.asarray(p, float)
    order = np.argsort(p)
    adjusted = np.maximum.accumulate((len(p) - np.arange(len(p))) * p[order])
    out = np.empty_like(p)
    out[order] = np.minimum(adjusted, 1.0)
    return out

def wilcoxon_p(diff):
    diff = np.asarray(diff, float)
    if np.allclose(diff, 0.0):
        return 1.0                  # no differences at all: nothing to test
    return float(stats.wilcoxon(diff).pvalue)

def compare(metric, data=None, group="variant", reference="paper"):
    """`reference` against every other group on `metric`, paired by seed."""
    data = results if data is None else data
    wide = data.pivot(index="seed", columns=group, values=metric)
    rows = []
    for other in [v for v in wide.columns if v != reference]:
        a, b = wide[reference], wide[other]
        rows.append({"comparison": f"{reference} vs {other}", "median A": a.median(), "median B": b.median(),
                     "A12": a12(a, b), "effect": magnitude(a12(a, b)),
                     "Wilcoxon p (paired)": wilcoxon_p(a - b),
                     "Mann-Whitney p": float(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)})
    out = pd.DataFrame(rows).set_index("comparison")
    out["Wilcoxon p (Holm)"] = holm(out["Wilcoxon p (paired)"])
    out["Mann-Whitney p (Holm)"] = holm(out["Mann-Whitney p"])
    return out.round(4)

compare("paper score")

# %% [markdown]
# Read each row as: "a run with the `paper` variant has probability $A_{12}$ of beating a run with
# the other variant on this metric". For metrics where *smaller is better* (turn, steps, wobble),
# an $A_{12}$ **below** 0.5 favours `paper`. Pick another metric:

# %%
explore(compare, metric=widgets.Dropdown(options=METRICS, value="steps"))

# %% [markdown]
# ## 5. What to conclude — and what not
#
# * A variant "wins" only on the metric you chose before running the study; decide it first.
# * Report medians, spreads and effect sizes with the tests, and the number of seeds.
# * A non-significant result with few seeds is *absence of evidence*, not evidence of absence.
# * The `paper score` of gaits evolved under `paper` is the quantity that variant optimised: of
#   course it wins there. The fairer questions are the other columns — turn, drift, steps.
#
# The best gait of the whole study, in 3-D:

# %%
best_row = results.loc[results["paper score"].idxmax()]
print(f"best paper score {best_row['paper score']:.2f} % from variant {best_row['variant']!r}, seed {best_row['seed']}")
best_lut = best_luts[best_row["variant"], best_row["seed"]]
walk = hexlab.simulate(robot, hexlab.Gait(best_lut), cycles=3).trajectory
viz.display_html(viz.trajectory_html(walk, fps=20))

# %% [markdown]
# ## 6. A bigger sample: the study committed with hexlab
#
# The repository ships a study run with `hexlab sweep` (module `hexlab.study`): the four
# strategies × 10 seeds × 700 generations, the paper's budget. `read_study` loads its tables; each
# row is one run, with the behaviour of its best gait and its score under every strategy. With 10
# paired seeds the Wilcoxon test can reach small p-values. (docs/study.md discusses these results.)

# %%
from pathlib import Path
from hexlab.study import read_study

STUDY_DIR = Path("..") / "docs" / "study"       # relative to notebooks/
if (STUDY_DIR / "runs.parquet").is_file():
    big, _ = read_study(STUDY_DIR)
    big["abs turn (deg/cycle)"] = big["heading_change_deg"].abs()
    big["abs drift (mm)"] = big["lateral_drift_mm"].abs()
    BIG = ["score_paper", "steps", "abs turn (deg/cycle)", "abs drift (mm)", "height_std_mm"]
    print(f"{len(big)} runs: {big.groupby('strategy').size().to_dict()}, "
          f"{int(big['generation'].median())} generations each")
    display(big.groupby("strategy", sort=False)[BIG].median().round(2))
    px.box(big, x="strategy", y="score_paper", points="all", hover_data=["seed"],
           title="Committed study: paper score of each run's best gait").show()
    display(compare("score_paper", data=big, group="strategy"))
    display(compare("steps", data=big, group="strategy"))
else:
    print(f"no committed study at {STUDY_DIR.resolve()} (run this notebook from notebooks/)")

# %% [markdown]
# ## 7. The paper as published, and as hexlab reads it
#
# The paper leaves eight choices open — the target distance (one metre or "1000 cm"?), the unit of
# β in eq. 19, how crossover lays out the LUT's genes, how the body moves when its feet push, ... —
# and hexlab makes each a named **reading** (`hexlab.readings`, docs/readings.md). Two named sets:
# `hexlab` (the defaults: the equations as written) and `paper-closest` (the combination whose
# evolved gaits came closest to the paper's own figures in the committed joint search). Here both
# run side by side, on the same seeds.

# %%
from hexlab.readings import PRESETS, READINGS, resolve, evaluate as evaluate_under
from hexlab.runs import apply_readings, make_evaluator

display(pd.DataFrame([{"reading": name, "kind": r.kind, "hexlab": r.default,
                       "paper-closest": PRESETS["paper-closest"].get(name, r.default), "where": r.where}
                      for name, r in READINGS.items()]))

reading_rows = []
for preset in ("hexlab", "paper-closest"):
    readings = resolve(preset=preset)
    _, _, config = apply_readings("paper", None, readings, base)   # gene_order goes into the GA config
    evaluate = make_evaluator(robot, "paper", readings=readings)  # the rest into the fitness and the model
    tripod = float(evaluate(hexlab.load_preset("tripod").states[None])[0])
    for seed in range(SEEDS):
        for state in GeneticAlgorithm(config, evaluate, seed=seed).run():
            pass
        s = evaluate_under(robot, state.best_lut, readings)   # the best gait under its own motion rule
        reached = [g.generation for g in state.history if g.best >= 61.06]
        reading_rows.append({"readings": preset, "seed": seed, "tripod preset's score": tripod,
                             "best fitness": state.best_fitness,
                             "first generation >= 61.06": reached[0] if reached else None,
                             "|turn| (deg/cycle)": abs(float(s.heading_change_deg[0])),
                             "mm per cycle": float(s.rho_mm[0]), "steps": int(s.steps[0])})
side_by_side = pd.DataFrame(reading_rows)
side_by_side.groupby("readings", sort=False).median(numeric_only=True).drop(columns="seed").round(2)

# %% [markdown]
# Under the 1 m target the hand-made tripod overshoots the target eight times over and scores far
# below zero; read as 10 m it scores well. docs/readings.md has the committed study behind the
# preset: every reading varied alone (4 strategies × 10 seeds × 700 generations) and the joint search,
# each judged against §4's claims by stated rules. With `GENERATIONS` this short the medians above are
# only a first look: raise it to 700 to compare with those tables.

# %% [markdown]
# ## Exercises

# %% [markdown]
# ### Exercise 1 — A12 and U
#
# For `x = [1, 2, 3, 4]` and `y = [2, 2, 5]` compute $A_{12}$ by hand (count the pairs), check it
# with `a12`, check that `a12(x, y) == 1 - a12(y, x)`, and that it equals
# `stats.mannwhitneyu(x, y).statistic / (len(x) * len(y))`.

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# x, y = [1, 2, 3, 4], [2, 2, 5]
# # pairs x > y: 3>2, 3>2, 4>2, 4>2 -> 4; ties: 2=2 twice -> 2 * 0.5 = 1; (4 + 1) / 12
# print(a12(x, y), 5 / 12, 1 - a12(y, x), stats.mannwhitneyu(x, y).statistic / (len(x) * len(y)))
# ```
#
# </details>

# %% [markdown]
# ### Exercise 2 — how many seeds do you need?
#
# The most extreme paired outcome is "variant A beats B on every seed". Compute the two-sided
# Wilcoxon signed-rank p-value of that outcome for n = 2, ..., 10 seeds (use differences
# `1, 2, ..., n`) and the Mann–Whitney p-value when all n runs of A beat all n runs of B. From how
# many seeds can each test reach p < 0.05 — and after a Holm correction over five comparisons?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# rows = []
# for n in range(2, 11):
#     w = stats.wilcoxon(np.arange(1, n + 1)).pvalue
#     u = stats.mannwhitneyu(np.arange(n) + n, np.arange(n), alternative="two-sided", method="exact").pvalue
#     rows.append({"seeds": n, "Wilcoxon p": w, "Mann-Whitney p": u, "Wilcoxon x5 (Holm worst case)": min(1, 5 * w)})
# pd.DataFrame(rows).set_index("seeds").round(4)
# ```
#
# </details>

# %% [markdown]
# ### Exercise 3 — a variant of your own
#
# Add a variant `"paper, population 50"` that halves the population and doubles the generations
# (the same number of fitness evaluations), run it for the same seeds, append it to `results`, and
# compare it with `paper` using `compare`. Is a smaller population better for a fixed budget?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# half = GAConfig(population_size=max(POPULATION // 2, 2), generations=2 * GENERATIONS)
# VARIANTS["paper, population 50"] = ("paper", half)
# paper_strategy = get_strategy("paper")
# extra = []
# for seed in range(SEEDS):
#     ga = GeneticAlgorithm(half, lambda s: paper_strategy(hexlab.evaluate_gaits(robot, s)).total, seed=seed)
#     for state in ga.run():
#         pass
#     extra.append({"variant": "paper, population 50", "seed": seed, "own fitness": state.best_fitness,
#                   "best generation": state.best_generation, **outcome(state.best_lut)})
# results = pd.concat([results, pd.DataFrame(extra)], ignore_index=True)
# compare("paper score").loc[["paper vs paper, population 50"]]
# ```
#
# </details>
