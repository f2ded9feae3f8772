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
# # Lesson 2 — The dynamic model
#
# *Currie, Beckerleg & Collins (2010), §2.2 and Figures 4, 5, 8*
#
# A gait is a look-up table (LUT) of 18 servos × 9 static positions. The dynamic model plays it
# increment by increment through the static model of Lesson 1 and predicts how the body moves:
# lateral position $(x, y)$, heading, and height. By the end of this lesson you can
#
# 1. count the servo increments of a LUT,
# 2. explain how supporting feet push the body (assumption 3, eqs. 13–15),
# 3. extrapolate one cycle to 100 (eq. 16),
# 4. reproduce the paper's Figures 4, 5 and 8 for a preset gait and a GA-evolved gait.

# %% [markdown]
# Run-length settings (tests shrink them):

# %% tags=["parameters"]
GENERATIONS = 300   # GA generations for the evolved gait (the paper needed 684)
CYCLES = 3          # LUT cycles to simulate increment by increment
SEED = 1

# %%
import numpy as np
import pandas as pd
import plotly.graph_objects as go
import ipywidgets as widgets
from IPython.display import display

import hexlab
from hexlab import viz
from explore import explore  # notebooks/explore.py: interact that redraws in place
from hexlab.evolution import GAConfig, GeneticAlgorithm
from hexlab.fitness import get_strategy

robot = hexlab.default_robot()
print("preset gaits:", hexlab.preset_names())

# %% [markdown]
# ## 1. A gait is a LUT
#
# Each entry is one of 20 servo states; state $s$ is the angle $4.5° \times (s - 10)$. Rows are
# servos (FR pelvis, FR hip, FR knee, MR pelvis, …), columns the 9 static positions. Here is the
# tripod gait: legs FR, RR, ML move together, then FL, MR, RL.

# %%
tripod = hexlab.load_preset("tripod")
viz.lut_figure(tripod.states, title="Tripod gait LUT").show()


# %% [markdown]
# ## 2. Servo increments
#
# The robot's controller moves every servo by at most one state (4.5°) per increment until all
# servos reach the next static position. So moving from column $j$ to column $j+1$ takes
#
# $$n_j = \max_{s} \left|\text{LUT}_{s, j+1} - \text{LUT}_{s, j}\right|$$
#
# increments, and one cycle (positions 1 → 2 → … → 9 → 1) takes $\sum_j n_j$. The walk starts from
# the neutral pose (all servos at 0°, the paper's step 1), so there is a *lead-in* to position 1.

# %%
def count_increments(states):
    """(lead-in, per cycle) increments of a (18, 9) LUT, starting from neutral (state 10)."""
    lead = int(np.abs(states[:, 0] - 10).max())
    cycle = sum(int(np.abs(states[:, (j + 1) % 9] - states[:, j]).max()) for j in range(9))
    return lead, cycle

sim = hexlab.simulate(robot, tripod, cycles=CYCLES)
traj = sim.trajectory
print("by hand        :", count_increments(tripod.states))
print("hexlab simulate:", (traj.cycle_start, traj.increments_per_cycle), f"-> {len(traj)} poses in all")

# %% [markdown]
# ## 3. How the body moves
#
# Between two consecutive increments, look at the feet that support the robot in both poses.
#
# * **Assumption 3**: if fewer than two of them moved, they slip and the body stays put.
# * **Heading** (eqs. 13–15): each such foot's angle about the centre changes,
#   $$\text{Vec}A_1 = \tan^{-1}\frac{F_1(Y) - C(Y)}{F_1(X) - C(X)}, \quad \text{Vec}A_2 = \tan^{-1}\frac{F_2(Y) - C(Y)}{F_2(X) - C(X)}, \quad d\theta = \text{Vec}A_1 - \text{Vec}A_2,$$
#   and the body turns by the mean $d\theta$ over the supporting feet (step 5).
# * **Lateral movement** (step 3): the feet stay on the ground, so the body moves opposite to the
#   feet's displacement in the body frame. (The paper *adds* the displacement vectors; hexlab
#   takes their mean, otherwise three pushing feet would move the body three times as far as
#   each foot moves — see docs/model.md.)
# * **Height** (eq. 12): $\text{BaseHeight} + |(X, Y, Z)\cdot N|$ of the new pose.
#
# The gait diagram shows which feet carry the robot at each increment (dark = on the ground):

# %%
viz.support_figure(traj.support, title="Tripod: supporting feet per increment").show()

# %% [markdown]
# ## 4. The preset gaits, one cycle each
#
# `hexlab.evaluate_gaits` simulates a whole batch of LUTs at once and returns a per-cycle summary:
# distance $\rho$, direction of travel, heading change, height statistics and the number of steps
# (feet leaving the ground).

# %%
names = [n for n in hexlab.preset_names()]
presets = {n: hexlab.load_preset(n) for n in names}
summary = hexlab.evaluate_gaits(robot, np.stack([g.states for g in presets.values()]))
pd.DataFrame(summary.to_dict(), index=names).round(2)


# %% [markdown]
# ## 5. Figure 4 — the three movement parameters over the increments
#
# The paper's Figure 4 plots position, heading and height over the increments of a gait.
# Dotted vertical lines mark the start of each LUT cycle; the dotted horizontal line is the ~110 mm
# height the paper reports for its robot.

# %%
def figure4(sim, title):
    t = sim.trajectory
    starts = np.r_[t.cycle_start, t.cycle_ends()[:-1]]
    return viz.motion_figure(np.arange(len(t)), t.x_mm, t.y_mm, t.heading_deg, t.height_mm,
                             cycle_starts=starts, title=title)

figure4(sim, f"Figure 4 (tripod preset, {CYCLES} cycles)").show()

# %% [markdown]
# And the walk in 3-D — it loops; *Open Controls → Animations* has play/pause and a scrubber:

# %%
viz.display_html(viz.trajectory_html(traj, fps=20))

# %% [markdown]
# ## 6. Eq. 16 — from one cycle to a hundred
#
# A closed cycle moves the robot by the same displacement, in the robot's own frame, every time.
# Writing positions as complex numbers, cycle $k$ is the first cycle's displacement
# $\rho e^{i\theta_1}$ turned $k$ times by the heading change $\theta_2$, so after $n + 1$ cycles
# (a geometric series)
#
# $$x + iy = \frac{\rho e^{i\theta_1}\left(1 - e^{(n+1) i \theta_2}\right)}{1 - e^{i\theta_2}}. \qquad (16)$$
#
# (The paper writes $\theta$ for both angles; $\theta_1$ is the direction of travel and $\theta_2$
# the heading change.) `hexlab.extrapolate_path(summary, 100)` returns all 100 positions.

# %% [markdown]
# ## 7. A GA-evolved gait
#
# The paper's figures show gaits evolved by the genetic algorithm (Lesson 4). Let us evolve one
# with the paper's final fitness strategy (Lesson 3): `GENERATIONS` generations of a population of
# 100, a few seconds per hundred generations.

# %%
strategy = get_strategy("paper")

def evaluate(states):                # (B, 18, 9) LUTs -> (B,) fitness
    return strategy(hexlab.evaluate_gaits(robot, states)).total

ga = GeneticAlgorithm(GAConfig(generations=GENERATIONS), evaluate, seed=SEED)
for state in ga.run():
    pass
evolved = hexlab.Gait(state.best_lut, name="evolved")
print(f"best fitness {state.best_fitness:.2f} % after {state.generation} generations")
evolved_sim = hexlab.simulate(robot, evolved, cycles=CYCLES)
pd.DataFrame(evolved_sim.summary.to_dict(), index=["evolved"]).round(2)

# %%
figure4(evolved_sim, "Figure 4 (GA-evolved gait)").show()

# %% [markdown]
# ## 8. Figure 5 — the position over 100 iterations of the LUT
#
# The paper's fitness (Lesson 3) wants the robot at the target $(0, 1000)$ mm after 100 cycles,
# between the boundaries $x = \pm 300$ mm. The tripod covers ~79 mm per cycle and walks straight
# past the target; the evolved gait was selected to stop near it.

# %%
paths = {"tripod": hexlab.extrapolate_path(sim.summary, 100)[0],
         "evolved": hexlab.extrapolate_path(evolved_sim.summary, 100)[0]}
viz.path_figure({"evolved": paths["evolved"]}, title="Figure 5: evolved gait over 100 cycles").show()
viz.path_figure(paths, title="Tripod and evolved gait over 100 cycles").show()

# %% [markdown]
# ## 9. Figure 8 — the evolved gait, increment by increment
#
# The paper's Figure 8 shows its best gait "dwelling around the centre point, walking forward, then
# appearing to fall backwards", visible in both the position and height plots. Look for the same
# kind of inefficiency in your evolved gait: back-and-forth in $x$ and $y$ within a cycle and jumps
# in height.

# %%
t = evolved_sim.trajectory
one = slice(t.cycle_start, t.cycle_start + t.increments_per_cycle + 1)
inc = np.arange(len(t))[one]
viz.motion_figure(inc, t.x_mm[one], t.y_mm[one], t.heading_deg[one], t.height_mm[one],
                  title="Figure 8: one cycle of the evolved gait").show()
go.Figure(go.Scatter(x=t.x_mm[one], y=t.y_mm[one], mode="lines+markers",
                     marker=dict(color=inc, colorscale="Viridis", showscale=True, colorbar=dict(title="increment"))),
          layout=dict(title="Body position within the cycle", xaxis_title="x mm", yaxis_title="y mm",
                      yaxis_scaleanchor="x", height=450)).show()
viz.display_html(viz.trajectory_html(t, fps=20))

# %% [markdown]
# ## 10. Try it: scrub through a gait
#
# Choose a gait and an increment; the 3-D view shows that pose and the text its state.

# %%
sims = {n: hexlab.simulate(robot, g, cycles=CYCLES) for n, g in presets.items()}
sims["evolved"] = evolved_sim
gait_w = widgets.Dropdown(options=list(sims), value="tripod", description="gait")
k_w = widgets.IntSlider(value=0, min=0, max=len(sims["tripod"].trajectory) - 1, description="increment",
                        continuous_update=False)
gait_w.observe(lambda change: setattr(k_w, "max", len(sims[change["new"]].trajectory) - 1), names="value")


def show_increment(gait, k):
    t = sims[gait].trajectory
    k = min(k, len(t) - 1)
    target = "start" if t.target_position[k] < 0 else f"moving to position {t.target_position[k] + 1}"
    feet = ", ".join(n for n, s in zip(hexlab.LEG_NAMES, t.support[k]) if s)
    text = (f"<p><b>{gait}</b>, increment {k} of {len(t) - 1}: {target}; x {t.x_mm[k]:.1f} mm, "
            f"y {t.y_mm[k]:.1f} mm, heading {t.heading_deg[k]:.1f}°, height {t.height_mm[k]:.1f} mm; "
            f"feet down: {feet}</p>")
    return text + viz.iframe_html(viz.pose_html(t.points[k], t.support[k], height_px=420), height_px=420)


explore(show_increment, gait=gait_w, k=k_w)

# %% [markdown]
# ## 11. Does the kinematic model hold? A physics cross-check
#
# The model assumes that supporting feet stay put and that the body moves by the *mean* of their
# displacements. A physics engine makes no such assumption: `physics.compare_physics` plays the same
# servo increments through position-controlled joints with foot friction in MuJoCo and returns both
# paths, increment by increment. (MuJoCo is an optional extra: `pip install -e ".[physics]"`.)

# %%
from hexlab import physics

try:
    checks = {"tripod": physics.compare_physics(robot, tripod, cycles=CYCLES),
              "evolved": physics.compare_physics(robot, evolved, cycles=CYCLES)}
except hexlab.InvalidInputError as err:   # MuJoCo is not installed
    print(err)
    checks = {}
for name, check in checks.items():
    viz.physics_figure(check["paths"], title=f"{name}: kinematic model and MuJoCo, {CYCLES} cycles").show()
pd.DataFrame({name: {"model dy (mm)": c["model"]["dy_mm"], "MuJoCo dy (mm)": c["physics"]["dy_mm"],
                     "model heading change (deg)": c["model"]["heading_change_deg"],
                     "MuJoCo heading change (deg)": c["physics"]["heading_change_deg"],
                     "model mean height (mm)": c["model"]["height_mean_mm"],
                     "MuJoCo mean height (mm)": c["physics"]["height_mean_mm"],
                     "feet slid, model / MuJoCo (mm)": f'{c["model"]["foot_slip_mm"]:.0f} / {c["physics"]["foot_slip_mm"]:.0f}',
                     "fell in MuJoCo": c["physics"]["fell"], "MuJoCo time (s)": c["wall_time_s"]}
              for name, c in checks.items()}).round(2)

# %% [markdown]
# For the tripod, MuJoCo walks the same way but only about three quarters as far (0.74× over three
# cycles at friction μ = 1, docs/robot.md). The pelvis servos swing each stance foot along its own arc,
# the arcs of three feet fit no single rigid motion of the body, so even the model's own feet slide
# under its mean rule, and in MuJoCo the distance depends on friction and servo compliance. Evolved
# gaits exploit the model's rules (a single slipping foot, narrow support triangles, poses near
# tipping), so MuJoCo may disagree with them in distance, direction and heading, or fall: read the
# model's distance as an upper bound, and check an evolved gait in physics before it goes on a robot.

# %% [markdown]
# ## Exercises

# %% [markdown]
# ### Exercise 1 — check eq. 16 against the increments
#
# Simulate the ripple gait for 5 cycles. From the trajectory, take the body position at the end of
# each cycle (`trajectory.cycle_ends()`), expressed relative to the start of the first cycle and
# in the robot's frame at that moment (rotate by minus the heading). Compare with
# `hexlab.extrapolate_path(summary, 5)`.

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# ripple = hexlab.simulate(robot, hexlab.load_preset("ripple"), cycles=5)
# t = ripple.trajectory
# s, ends = t.cycle_start, t.cycle_ends()
# h = np.deg2rad(t.heading_deg[s])
# dx, dy = t.x_mm[ends] - t.x_mm[s], t.y_mm[ends] - t.y_mm[s]
# measured = np.stack([np.cos(h) * dx + np.sin(h) * dy, -np.sin(h) * dx + np.cos(h) * dy], axis=1)
# predicted = hexlab.extrapolate_path(ripple.summary, 5)[0]
# print(np.c_[measured, predicted].round(2))
# print("largest difference (mm):", float(np.abs(measured - predicted).max()))
# ```
#
# </details>

# %% [markdown]
# ### Exercise 2 — assumption 3
#
# Build a LUT (`hexlab.Gait`) in which only FR swings its pelvis back and forth while all feet stay
# down, and one in which FR and MR swing together. Simulate both: does the body move? Why is
# the per-cycle summary not enough to see it (look at the trajectory)?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# def swinging(legs):
#     states = np.full((18, 9), 10)
#     for leg in legs:
#         states[3 * leg] = [10, 12, 14, 12, 10, 8, 6, 8, 10]     # pelvis row of that leg
#     return hexlab.Gait(states, name=f"swing {legs}")
#
# for legs in ([0], [0, 1]):
#     t = hexlab.simulate(robot, swinging(legs), cycles=1).trajectory
#     print(f"legs {legs}: body x range {np.ptp(t.x_mm):.1f} mm, y range {np.ptp(t.y_mm):.1f} mm, "
#           f"heading range {np.ptp(t.heading_deg):.2f} deg")
# # One moving foot slips (assumption 3): the body stays put. Two moving feet push the body, but the
# # swing goes out and back, so after a full cycle the body is where it started: the summary is 0.
# ```
#
# </details>

# %% [markdown]
# ### Exercise 3 — mirror image
#
# `Gait.mirrored()` swaps left and right legs and negates the pelvis angles. Predict how the
# direction of travel and the heading change of the evolved gait change when it is mirrored,
# then check it, and draw both 100-cycle paths with `viz.path_figure`.

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# try:
#     mirror = evolved.mirrored()
# except hexlab.InvalidInputError as err:   # a pelvis state 0 has no mirror image on the grid
#     print("cannot mirror this gait:", err)
#     mirror = hexlab.load_preset("wave").mirrored()
#     evolved_for_mirror = hexlab.load_preset("wave")
# else:
#     evolved_for_mirror = evolved
# both = hexlab.evaluate_gaits(robot, np.stack([evolved_for_mirror.states, mirror.states]))
# print(pd.DataFrame(both.to_dict(), index=["original", "mirrored"])[["direction_deg", "heading_change_deg", "rho_mm"]])
# viz.path_figure({"original": hexlab.extrapolate_path(both, 100)[0],
#                  "mirrored": hexlab.extrapolate_path(both, 100)[1]}).show()
# ```
#
# </details>
