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
# # Lesson 7 — Designing a gait by hand
#
# *Can a person with a pencil beat the genetic algorithm?* The paper's introduction says evolved
# gaits "consistently outperformed hand-tuned gaits" on the Sony AIBO. In this lesson you tune by
# hand, with two tools hexlab gives you:
#
# 1. **inverse kinematics** (IK): say where each foot should be, get the 18 servo angles;
# 2. the **gait designer**: say which legs lift when, how far and which way to walk, get the
#    18 × 9 look-up table.
#
# Then we compare a hand-designed tripod with the best gaits evolved in hexlab's committed study,
# under every fitness strategy. Units: mm and degrees; body frame `x` right, `y` ahead, `z` up.

# %% tags=["parameters"]
N_DIRECTIONS = 8    # directions of travel tried in section 4
STRIDE_MM = 60.0    # the designed tripod's foot stroke

# %%
from pathlib import Path

import ipywidgets as widgets
import numpy as np
import pandas as pd
import plotly.express as px
from IPython.display import display

import hexlab
from hexlab import viz
from hexlab.fitness import get_strategy, strategy_names

robot = hexlab.default_robot()
STUDY = Path("..") / "docs" / "study" / "records"   # the committed study (4 strategies x 10 seeds)

# %% [markdown]
# ## 1. One leg, backwards
#
# Seen from above, a leg is a vertical plane through its pelvis axis; the pelvis angle turns that
# plane towards the foot. In the plane the femur $f$ and tibia $t$ form a two-link arm from the
# hip, and the foot's distance $D$ from the hip fixes the knee by the law of cosines:
#
# $$\cos\beta = \frac{D^2 - f^2 - t^2}{2 f t}, \qquad |f - t| \le D \le f + t .$$
#
# Two knee solutions ($\pm\beta$: knee up or down) times two pelvis solutions (the plane pointing
# at the foot or away from it) make **four branches**. hexlab keeps only those inside the robot
# file's joint range (−45° … +40.5°) and picks the one closest to the neutral pose.

# %%
neutral_feet = hexlab.leg_points(robot, np.zeros((6, 3)))[:, 3]       # (6, 3) mm
solution = hexlab.inverse_kinematics(robot, neutral_feet)
print("angles (deg):", np.round(solution.angles_deg, 6).tolist()[0], "... every leg at 0")
print("branches found per leg:", solution.valid.sum(axis=1), "of", solution.candidates_deg.shape[1])

# %% [markdown]
# A foot the leg cannot reach is never silently wrong: the solution says which leg, and why.

# %%
too_far = neutral_feet.copy()
too_far[1, 0] += 60.0          # middle-right foot 60 mm further out
too_far[3] = hexlab.leg_points(robot, np.tile([60.0, 0.0, 0.0], (6, 1)))[3, 3]   # front-left needs pelvis 60 deg
for line in hexlab.inverse_kinematics(robot, too_far).explain():
    print(line)

# %% [markdown]
# ## 2. The 4.5° grid
#
# A LUT can only hold multiples of 4.5°. Snapping is explicit and its cost is reported. Tilt the
# body by IK (feet planted, body rolled) and compare where the exact angles and the snapped ones
# come to rest in the static model. Move the sliders.

# %%
def body_pose_table(roll_deg=6.0, height_mm=110.4):
    feet = hexlab.body_pose_feet(robot, roll_deg=roll_deg, height_mm=height_mm)
    sol = hexlab.inverse_kinematics(robot, feet)
    if not sol.reachable.all():
        return "<b>out of reach:</b> " + "; ".join(sol.explain())
    grid = hexlab.nearest_grid_pose(robot, feet, sol.angles_deg)
    exact, snapped = hexlab.static_pose(robot, sol.angles_deg), hexlab.static_pose(robot, grid.angles_deg)
    table = pd.DataFrame({"asked": [height_mm, abs(roll_deg), 6],
                          "exact IK": [float(exact.height_mm), float(exact.tilt_deg), int(exact.support.sum())],
                          "snapped to 4.5°": [float(snapped.height_mm), float(snapped.tilt_deg),
                                              int(snapped.support.sum())]},
                         index=["height (mm)", "tilt (deg)", "feet down"]).round(2)
    return table.to_html() + f"<p>largest snapped foot error: {grid.foot_error_mm.max():.1f} mm</p>"


roll = widgets.FloatSlider(value=6.0, min=-12.0, max=12.0, step=0.5, description="roll (deg)")
height = widgets.FloatSlider(value=110.4, min=90.0, max=130.0, step=1.0, description="height (mm)")
out = widgets.HTML(body_pose_table())
for w in (roll, height):
    w.observe(lambda _: setattr(out, "value", body_pose_table(roll.value, height.value)), names="value")
display(widgets.VBox([roll, height, out]))

# %% [markdown]
# The snapped robot is where the real servos would put it: a foot moves by several millimetres
# (one knee state is about 11 mm at the foot), so fewer feet may touch and the tilt differs.

# %%
feet = hexlab.body_pose_feet(robot, roll_deg=6.0)
grid = hexlab.nearest_grid_pose(robot, feet, hexlab.inverse_kinematics(robot, feet).require())
rest = hexlab.static_pose(robot, grid.angles_deg)
viz.display_html(viz.pose_html(rest.points, rest.support, height_px=380), height_px=390)

# %% [markdown]
# ## 3. A gait from a few numbers
#
# The designer moves every supporting foot by the inverse of one small body motion per transition
# (a step of `stride / S` and a turn), so that no stance foot slips against another; each foot
# lifts straight up, moves forward in the air and comes straight down. With the tripod pattern and
# 4 of 9 transitions on the ground:

# %%
made = hexlab.design_gait(robot, pattern="tripod", duty_factor=4 / 9, stride_mm=STRIDE_MM)
sim = hexlab.simulate(robot, made.gait, cycles=3)
want = hexlab.intended_motion(made.design)
print(f"asked:  {want['rho_mm']:.1f} mm per cycle, direction {want['direction_deg']:+.1f} deg")
print(f"model:  {sim.summary.rho_mm[0]:.1f} mm per cycle, direction {sim.summary.direction_deg[0]:+.1f} deg, "
      f"turn {sim.summary.heading_change_deg[0]:+.2f} deg, {sim.summary.steps[0]} steps")
print(f"grid:   snapped feet up to {made.max_foot_error_mm:.1f} mm from the design")
tr = sim.trajectory
viz.display_html(viz.trajectory_html(tr, fps=20, height_px=380), height_px=390)

# %% [markdown]
# ## 4. Does it walk where it is told?
#
# Ask for every direction in turn and plot the direction the model actually walks.

# %%
rows = []
for direction in np.linspace(-180.0, 180.0, N_DIRECTIONS, endpoint=False):
    g = hexlab.design_gait(robot, stride_mm=STRIDE_MM, direction_deg=float(direction))
    s = hexlab.evaluate_gaits(robot, g.gait.states[None])
    rows.append({"asked (deg)": direction, "model (deg)": float(s.direction_deg[0]),
                 "mm per cycle": float(s.rho_mm[0])})
directions = pd.DataFrame(rows)
px.scatter(directions, x="asked (deg)", y="model (deg)", size="mm per cycle",
           title="Designed tripod: asked vs walked direction").show()

# %% [markdown]
# ## 5. Hand-designed against evolved
#
# Score the designed tripod, the presets, a preset stroke shrunk to one 4.5° state (a person who
# has read eq. 17 knows the target is only 1 m away in 100 cycles) and the best gaits of the
# committed study under every strategy.

# %%
gaits = {"designed tripod": made.gait, "preset tripod": hexlab.load_preset("tripod"),
         "ripple sweep 4.5°": hexlab.sweep_gait("ripple", stride_deg=4.5, front_deg=4.5)}
for strategy in ("distance", "target", "bounded", "paper"):
    gaits[f"evolved ({strategy}, seed 1)"] = hexlab.load_gait(STUDY / f"{strategy}-seed001" / "best_gait.json")
summary = hexlab.evaluate_gaits(robot, np.stack([g.states for g in gaits.values()]))
scores = pd.DataFrame({name: get_strategy(name)(summary).total for name in strategy_names()}, index=list(gaits))
scores.round(1)

# %%
long = scores.reset_index(names="gait").melt(id_vars="gait", var_name="strategy", value_name="fitness")
px.bar(long, x="strategy", y="fitness", color="gait", barmode="group", range_y=[-100, 105],
       title="Fitness of hand-designed and evolved gaits (clipped at -100)").show()
paths = {name: hexlab.extrapolate_path(summary[i:i + 1], 100)[0] for i, name in enumerate(gaits)}
viz.path_figure(paths, title="100 cycles").show()

# %% [markdown]
# The fast presets and the designed tripod run far past the target and score below zero under the
# target-based strategies. The slow ripple sweep walks straight, on target, in six steps, and beats
# the evolved median under `paper` (docs/designer.md has the table over all ten seeds) — but under
# `target` and `bounded` evolution's arcs and diagonals win.

# %% [markdown]
# ### Exercise 1
#
# Design a tripod that turns left by 15° per cycle while walking ahead. How close does the model
# come to the asked turn, and where does the chord of the cycle point (compare with
# `hexlab.intended_motion`)?
#
# <details><summary>Solution</summary>
#
# ```python
# turning = hexlab.design_gait(robot, turn_deg=15.0)
# s = hexlab.simulate(robot, turning.gait).summary
# asked = hexlab.intended_motion(turning.design)
# print(f"turn: asked {asked['heading_change_deg']:+.1f}, model {s.heading_change_deg[0]:+.2f} deg")
# print(f"chord: asked {asked['direction_deg']:+.1f}, model {s.direction_deg[0]:+.1f} deg")
# assert abs(s.heading_change_deg[0] - 15.0) < 4.0
# ```
#
# </details>

# %% [markdown]
# ### Exercise 2
#
# Shrink or grow the presets' pelvis stroke (`hexlab.sweep_gait(pattern, stride_deg=..., front_deg=...)`,
# multiples of 4.5°) for the three patterns. Which one scores best under `paper`? Does it beat the
# evolved gait of seed 1?
#
# <details><summary>Solution</summary>
#
# ```python
# trials = []
# for pattern in ("tripod", "ripple", "wave"):
#     for states in range(1, 8):
#         g = hexlab.sweep_gait(pattern, stride_deg=4.5 * states, front_deg=4.5 * ((states + 1) // 2))
#         s = hexlab.evaluate_gaits(robot, g.states[None])
#         trials.append((float(get_strategy("paper")(s).total[0]), pattern, states))
# best = max(trials)
# print("best by hand:", best, " evolved seed 1:", round(float(scores.loc["evolved (paper, seed 1)", "paper"]), 1))
# ```
#
# </details>

# %% [markdown]
# ### Exercise 3
#
# The designer refuses a 40 mm lift at the default stance: read the message. Which joint runs out?
# Does 30 mm fit with a body 10 mm higher, or a stance 10 mm wider?
#
# <details><summary>Solution</summary>
#
# ```python
# try:
#     hexlab.design_gait(robot, lift_mm=40.0)
# except hexlab.HexlabError as err:
#     print(err)
# for extra in ({"height_mm": 120.4}, {"stance_mm": 317.0}):
#     try:
#         g = hexlab.design_gait(robot, lift_mm=30.0, **extra)
#         print(extra, "reachable; grid error", round(g.max_foot_error_mm, 1), "mm")
#     except hexlab.HexlabError as err:
#         print(extra, "still out of reach:", str(err)[:100])
# ```
#
# </details>
