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
# # Lesson 1 — The static model
#
# *Currie, Beckerleg & Collins (2010), Software evolution of a hexapod robot walking gait, §2.1*
#
# Given the angles of all 18 servos, where is every part of the robot, which feet carry it,
# and how is the body tilted? By the end of this lesson you can
#
# 1. compute the leg points by forward kinematics (eqs. 1–2),
# 2. find the support triangle with the barycentric point-in-triangle test (eq. 3),
# 3. explain the tilt $\varphi$, its direction $\theta$ and the rotation onto the ground (eqs. 4–11),
# 4. read the height of the body (eq. 12).
#
# Units everywhere: millimetres and degrees. Run the cells from the top (*Run → Run All Cells*).

# %% [markdown]
# The next cell holds this lesson's run-length setting (tests shrink it).

# %% tags=["parameters"]
N_RANDOM_POSES = 5000   # random poses for the survey at the end
SEED = 2010

# %%
import numpy as np
import pandas as pd
import plotly.graph_objects as go
import ipywidgets as widgets
from IPython.display import display

import hexlab
from hexlab import viz
from explore import explore  # notebooks/explore.py: interact that redraws in place

robot = hexlab.default_robot()
robot

# %% [markdown]
# ## 1. The robot and its legs
#
# A circular body with six legs 60° apart. Leg order everywhere in hexlab:
# 0 front-right **FR**, 1 middle-right **MR**, 2 rear-right **RR**, 3 front-left **FL**,
# 4 middle-left **ML**, 5 rear-left **RL**. The body frame has $x$ to the right, $y$ straight
# ahead and $z$ up, with its origin at the body centre — the centre of mass (assumption 2).
#
# ```
#              +y (ahead)
#       FL  \   |   /  FR
#             \ | /
#  ML ---------(O)--------- MR  -> +x
#             /   \
#       RL  /       \  RR
# ```
#
# Each leg has three servos — pelvis $\gamma$ (swings the leg around a vertical axis), hip
# (raises the femur) and knee (raises the tibia) — and four points: pelvis, hip, knee, foot.

# %%
pd.DataFrame({
    "leg": hexlab.LEG_NAMES,
    "mount (deg from ahead, CCW +)": robot.leg_mount_deg,
    "delta (deg from +x)": np.rad2deg(robot.mount_polar_rad),
})

# %% [markdown]
# ## 2. Forward kinematics (eqs. 1–2)
#
# The paper gives the $X$ coordinates of the pelvis and hip:
#
# $$X(\text{Pelvis}) = \text{Origin}\,X + \text{Radius}\cos\delta \qquad (1)$$
# $$X(\text{Hip}) = X(\text{Pelvis}) + \text{Pelvis}\cos(\gamma + \delta) \qquad (2)$$
#
# "The equations for the knee and foot follow the same conventions." With $a = \delta + \gamma$,
# femur elevation $e_1$ (the hip angle plus its zero offset) and tibia elevation $e_2 = e_1 + $ the
# knee angle plus its zero offset:
#
# $$\text{knee} = \text{hip} + L_\text{femur}(\cos e_1 \cos a,\; \cos e_1 \sin a,\; \sin e_1)$$
# $$\text{foot} = \text{knee} + L_\text{tibia}(\cos e_2 \cos a,\; \cos e_2 \sin a,\; \sin e_2)$$
#
# `hexlab.leg_points(robot, angles)` evaluates these for a pose (or a batch of poses).
# Let us check eqs. 1–2 by hand for the front-right leg with its pelvis turned by 9°.

# %%
angles = np.zeros((6, 3))          # (leg, joint) in degrees: pelvis, hip, knee
angles[0, 0] = 9.0                 # FR pelvis
pts = hexlab.leg_points(robot, angles)    # (6, 4, 3) mm: leg, point, xyz

delta = robot.mount_polar_rad[0]
gamma = np.deg2rad(angles[0, 0] + robot.pelvis_zero_deg)
x_pelvis = 0.0 + robot.radius_mm * np.cos(delta)                  # eq. 1
x_hip = x_pelvis + robot.coxa_mm * np.cos(gamma + delta)          # eq. 2
print(f"eq. 1: {x_pelvis:8.3f} mm   hexlab: {pts[0, 0, 0]:8.3f} mm")
print(f"eq. 2: {x_hip:8.3f} mm   hexlab: {pts[0, 1, 0]:8.3f} mm")
pd.DataFrame(pts[0], index=["pelvis", "hip", "knee", "foot"], columns=["x mm", "y mm", "z mm"]).round(1)


# %% [markdown]
# The body is still "sitting" with its centre at $z = 0$: the feet can be at any height, even
# above the body. The static model now decides which feet the robot stands on.
#
# ## 3. The support triangle and the barycentric test (eq. 3)
#
# The robot cannot balance on two legs (assumption 1), so three feet carry it. The three lowest
# feet are tried first; they are accepted if the triangle they form contains the centre of mass.
# For a point $P$ and a triangle $A, B, C$, write $P - A = u\,(B - A) + v\,(C - A)$; then $P$ is
# inside when
#
# $$u \ge 0,\quad v \ge 0,\quad u + v \le 1. \qquad (3)$$
#
# If the lowest three feet do not contain the centre (e.g. all on one side) another foot is
# substituted. hexlab solves this in closed form: it tries all 20 triples and keeps the lowest
# triangle that contains the centre and has no foot below its plane (the paper's "iterate until
# all feet are at $Z \ge 0$").

# %%
def barycentric(p, a, b, c):
    """(u, v) of point p in triangle a, b, c (2-D arrays), eq. 3."""
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = v0 @ v0, v0 @ v1, v1 @ v1
    d20, d21 = v2 @ v0, v2 @ v1
    den = d00 * d11 - d01 * d01
    return (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den

feet = hexlab.leg_points(robot, np.zeros((6, 3)))[:, 3, :2]    # (6, 2) top view
for tri in [(0, 2, 4), (0, 1, 2)]:
    u, v = barycentric(np.zeros(2), *feet[list(tri)])
    inside = u >= 0 and v >= 0 and u + v <= 1
    print([hexlab.LEG_NAMES[i] for i in tri], f"u={u:+.3f} v={v:+.3f} u+v={u + v:.3f}  contains centre: {inside}")

# %% [markdown]
# ## 4. Tilt and rotation onto the ground (eqs. 4–12)
#
# The plane through the support triangle has a normal vector; its spherical coordinates give the
# tilt $\varphi$ (angle from vertical) and the tilt direction $\theta$. The paper then defines a
# new axis system
#
# $$N = \frac{\text{normal}}{\rho} \quad (4) \qquad R = \frac{(0,0,1)\times\text{normal}}{\cos\varphi} \quad (5) \qquad S = N \times R \quad (6)$$
#
# and re-expresses every point $q$ in it: $r = q\cdot R,\ s = q\cdot S,\ t = q\cdot N$ (eqs. 7–10),
# which turns the support plane flat. hexlab uses the equivalent smallest rotation taking the normal
# to $+z$ (Rodrigues' formula) and lifts the pose so the support feet sit at $z = 0$. The height of
# the body centre is
#
# $$\text{Height} = \text{BaseHeight} + |(X, Y, Z)\cdot N| \qquad (12)$$
#
# for any supporting foot $(X, Y, Z)$ in the body frame; BaseHeight $= 51$ mm.
#
# `hexlab.static_pose` does all of this. Lower the three right legs (hip $-40.5°$): the three lowest
# feet are then FR, MR, RR — all on the right, not containing the centre — so a left foot is
# substituted and the robot leans.

# %%
angles = np.zeros((6, 3))
angles[0:3, 1] = -40.5                          # right hips down: right feet lower
pose = hexlab.static_pose(robot, angles)

lowest = np.argsort(pose.body_points[:, 3, 2])[:3]
print("three lowest feet:", [hexlab.LEG_NAMES[i] for i in lowest])
print("support triangle :", [hexlab.LEG_NAMES[i] for i in pose.triangle])
print(f"tilt phi = {float(pose.tilt_deg):.2f} deg, direction theta = {float(pose.tilt_direction_deg):.1f} deg, "
      f"height = {float(pose.height_mm):.1f} mm, stable = {bool(pose.stable)}")

n = pose.normal                                  # unit normal, body frame (eq. 4)
phi = np.degrees(np.arccos(n[2]))
print(f"phi from the normal by hand: {phi:.2f} deg")

# %% [markdown]
# The 3-D view below is interactive (drag to orbit, scroll to zoom). Supporting feet are magenta,
# as in the paper's Figure 3; the pelvis stick is green, femur red, tibia blue (Figure 2).

# %%
viz.display_html(viz.pose_html(pose.points, pose.support))


# %% [markdown]
# ## 5. Try it: servo sliders
#
# Pick a leg (or all legs) and move its three servos. The 3-D view, the top view of the feet and
# the support triangle, and the numbers update. Angles are on the LUT grid of 4.5°.

# %%
def top_view(pose):
    """Ground-frame feet seen from above, with the support triangle and the centre of mass."""
    feet = pose.points[:, 3]
    centre = pose.points[:, 0].mean(axis=0)
    tri = list(pose.triangle) + [pose.triangle[0]]
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=feet[tri, 0], y=feet[tri, 1], mode="lines", fill="toself",
                             name="support triangle", line=dict(color="magenta")))
    fig.add_trace(go.Scatter(x=feet[:, 0], y=feet[:, 1], mode="markers+text", text=list(hexlab.LEG_NAMES),
                             textposition="top center", name="feet",
                             marker=dict(size=10, color=np.where(pose.support, "magenta", "grey"))))
    fig.add_trace(go.Scatter(x=[centre[0]], y=[centre[1]], mode="markers", name="centre of mass",
                             marker=dict(symbol="x", size=12, color="black")))
    fig.update_yaxes(scaleanchor="x", scaleratio=1, title="y mm (ahead)")
    fig.update_xaxes(title="x mm (right)")
    fig.update_layout(height=420, width=480, margin=dict(t=30))
    return fig


leg = widgets.Dropdown(options=["all legs", *hexlab.LEG_NAMES], value="FR", description="leg")
grid = dict(min=-45.0, max=40.5, step=robot.step_deg, continuous_update=False)
pelvis = widgets.FloatSlider(value=0.0, description="pelvis deg", **grid)
hip = widgets.FloatSlider(value=0.0, description="hip deg", **grid)
knee = widgets.FloatSlider(value=0.0, description="knee deg", **grid)


def show_pose(leg, pelvis, hip, knee):
    angles = np.zeros((6, 3))
    rows = slice(None) if leg == "all legs" else hexlab.LEG_NAMES.index(leg)
    angles[rows] = (pelvis, hip, knee)
    pose = hexlab.static_pose(robot, angles)
    summary = (f"tilt {float(pose.tilt_deg):.1f}° towards {float(pose.tilt_direction_deg):.0f}°, "
               f"height {float(pose.height_mm):.1f} mm, {'stable' if bool(pose.stable) else 'tips over'}")
    view = viz.iframe_html(viz.pose_html(pose.points, pose.support, height_px=400), height_px=400)
    return [f'<div style="width: 520px">{view}</div>', top_view(pose).update_layout(title=summary)]


explore(show_pose, leg=leg, pelvis=pelvis, hip=hip, knee=knee)

# %% [markdown]
# ## 6. A survey of random poses
#
# `static_pose` is batched: a `(B, 6, 3)` array of angles is solved in one call. How often is a
# random pose on the LUT grid statically stable, how many feet touch the ground, and how much does
# the body tilt?

# %%
rng = np.random.default_rng(SEED)
states = rng.integers(0, robot.states, size=(N_RANDOM_POSES, 6, 3))
poses = hexlab.static_pose(robot, robot.states_to_angles(states))
survey = pd.DataFrame({
    "feet on ground": poses.support.sum(axis=1),
    "tilt deg": poses.tilt_deg,
    "height mm": poses.height_mm,
    "stable": poses.stable,
})
print(f"stable share: {survey['stable'].mean():.1%} of {len(survey)} random poses")
survey.describe().round(2)

# %%
import plotly.express as px
px.histogram(survey, x="tilt deg", color="stable", nbins=60, barmode="overlay",
             title="Tilt of random LUT poses").show()

# %% [markdown]
# Surprised by the stable share? The static model tilts the body as far as it must to rest on
# three feet (look at the largest tilts above), and with the feet spread widely around the body
# some triangle nearly always contains the centre. A real robot would slide, or touch the ground
# with its body, long before that: a limitation of the paper's static model worth discussing.

# %% [markdown]
# ## Exercises

# %% [markdown]
# ### Exercise 1 — lifting a foot
#
# Raise the hip of FR alone in steps of 4.5° from 0°. At which angle does FR stop supporting the
# robot? Why does a tiny raise already lift it (hint: how many feet touch at the neutral pose, and
# what does the model do when more than three feet are coplanar)?

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# for hip_deg in np.arange(0.0, 45.0, robot.step_deg):
#     a = np.zeros((6, 3)); a[0, 1] = hip_deg
#     p = hexlab.static_pose(robot, a)
#     if not p.support[0]:
#         print(f"FR leaves the ground at hip = {hip_deg} deg; support: {p.support.astype(int)}")
#         break
# # At 0 deg all six feet are coplanar and all count as supporting. Any raise lifts FR off
# # that plane, and five feet remain in it, so the body does not tilt.
# ```
#
# </details>

# %% [markdown]
# ### Exercise 2 — eq. 12 by hand
#
# For the lowered-right-legs `pose` of section 4, compute the height with eq. 12 from a supporting
# foot in the **body frame** (`pose.body_points`) and the unit normal `pose.normal`, and compare with
# `pose.height_mm`.

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# foot = pose.body_points[pose.triangle[0], 3]          # a supporting foot, body frame (mm)
# by_hand = robot.base_height_mm + abs(foot @ pose.normal)
# print(f"eq. 12 by hand: {by_hand:.3f} mm, hexlab: {float(pose.height_mm):.3f} mm")
# ```
#
# </details>

# %% [markdown]
# ### Exercise 3 — standing tall
#
# Put all six legs at the same hip angle $h$ and knee angle $k$. Compute the body height for every
# $(h, k)$ on the 4.5° grid **in one batched call** of `static_pose` (a `(B, 6, 3)` array) and draw
# it as a heatmap. Which stance is tallest? Show it in the 3-D view.

# %%
# your code here

# %% [markdown]
# <details><summary><b>Solution</b> (click to open)</summary>
#
# ```python
# grid_deg = robot.state_angles_deg                         # (20,) the LUT grid
# H, K = np.meshgrid(grid_deg, grid_deg, indexing="ij")     # (20, 20)
# batch = np.zeros((H.size, 6, 3))
# batch[:, :, 1] = H.reshape(-1, 1)
# batch[:, :, 2] = K.reshape(-1, 1)
# stances = hexlab.static_pose(robot, batch)
# heights = stances.height_mm.reshape(H.shape)
# go.Figure(go.Heatmap(z=heights, x=grid_deg, y=grid_deg, colorbar=dict(title="mm")),
#           layout=dict(xaxis_title="knee deg", yaxis_title="hip deg", title="Body height")).show()
# best = int(np.argmax(stances.height_mm))
# print(f"tallest: hip {batch[best, 0, 1]} deg, knee {batch[best, 0, 2]} deg, {stances.height_mm[best]:.1f} mm")
# viz.display_html(viz.pose_html(stances.points[best], stances.support[best]))
# ```
#
# </details>
