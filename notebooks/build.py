"""Build the classroom notebooks from the Python source below (run: python notebooks/build.py).

The notebooks are written without outputs. Edit the cells here, rebuild, and commit
both this file and the .ipynb files; tests/test_notebooks.py checks that they match.
Solutions sit in collapsed ``<details>`` cells; the tests run their code too.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import nbformat

HERE = Path(__file__).resolve().parent
KERNEL = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}


def md(text: str) -> nbformat.NotebookNode:
    return nbformat.v4.new_markdown_cell(textwrap.dedent(text).strip())


def code(text: str, *tags: str) -> nbformat.NotebookNode:
    cell = nbformat.v4.new_code_cell(textwrap.dedent(text).strip())
    if tags:
        cell.metadata["tags"] = list(tags)
    return cell


def solution(text: str) -> nbformat.NotebookNode:
    """A collapsed solution: a markdown cell whose ```python block the tests execute."""
    body = textwrap.dedent(text).strip()
    return nbformat.v4.new_markdown_cell(
        "<details><summary><b>Solution</b> (click to open)</summary>\n\n```python\n" + body + "\n```\n\n</details>"
    )


def exercise(title: str, text: str) -> list[nbformat.NotebookNode]:
    return [md(f"### {title}\n\n" + textwrap.dedent(text).strip()), code("# your code here")]


def notebook(cells) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    nb.cells = cells
    nb.metadata["kernelspec"] = KERNEL
    nb.metadata["language_info"] = {"name": "python"}
    for i, cell in enumerate(nb.cells):  # stable ids keep rebuilds byte-identical
        cell["id"] = f"c{i:03d}"
    return nb


NOTEBOOKS: dict[str, list] = {}

# ============================================================================ 01
NOTEBOOKS["01_static_model.ipynb"] = [
    md(r"""
    # Lesson 1 — The static model

    *Currie, Beckerleg & Collins (2010), Software evolution of a hexapod robot walking gait, §2.1*

    Given the angles of all 18 servos, where is every part of the robot, which feet carry it,
    and how is the body tilted? By the end of this lesson you can

    1. compute the leg points by forward kinematics (eqs. 1–2),
    2. find the support triangle with the barycentric point-in-triangle test (eq. 3),
    3. explain the tilt $\varphi$, its direction $\theta$ and the rotation onto the ground (eqs. 4–11),
    4. read the height of the body (eq. 12).

    Units everywhere: millimetres and degrees. Run the cells from the top (*Run → Run All Cells*).
    """),
    md("The next cell holds this lesson's run-length setting (tests shrink it)."),
    code("""
    N_RANDOM_POSES = 5000   # random poses for the survey at the end
    SEED = 2010
    """, "parameters"),
    code("""
    import numpy as np
    import pandas as pd
    import plotly.graph_objects as go
    import ipywidgets as widgets
    from IPython.display import display

    import hexlab
    from hexlab import viz

    robot = hexlab.default_robot()
    robot
    """),
    md(r"""
    ## 1. The robot and its legs

    A circular body with six legs 60° apart. Leg order everywhere in hexlab:
    0 front-right **FR**, 1 middle-right **MR**, 2 rear-right **RR**, 3 front-left **FL**,
    4 middle-left **ML**, 5 rear-left **RL**. The body frame has $x$ to the right, $y$ straight
    ahead and $z$ up, with its origin at the body centre — the centre of mass (assumption 2).

    ```
                 +y (ahead)
          FL  \   |   /  FR
                \ | /
     ML ---------(O)--------- MR  -> +x
                /   \
          RL  /       \  RR
    ```

    Each leg has three servos — pelvis $\gamma$ (swings the leg around a vertical axis), hip
    (raises the femur) and knee (raises the tibia) — and four points: pelvis, hip, knee, foot.
    """),
    code("""
    pd.DataFrame({
        "leg": hexlab.LEG_NAMES,
        "mount (deg from ahead, CCW +)": robot.leg_mount_deg,
        "delta (deg from +x)": np.rad2deg(robot.mount_polar_rad),
    })
    """),
    md(r"""
    ## 2. Forward kinematics (eqs. 1–2)

    The paper gives the $X$ coordinates of the pelvis and hip:

    $$X(\text{Pelvis}) = \text{Origin}\,X + \text{Radius}\cos\delta \qquad (1)$$
    $$X(\text{Hip}) = X(\text{Pelvis}) + \text{Pelvis}\cos(\gamma + \delta) \qquad (2)$$

    "The equations for the knee and foot follow the same conventions." With $a = \delta + \gamma$,
    femur elevation $e_1$ (hip angle + its zero offset) and tibia elevation $e_2 = e_1 + $ knee angle
    + its offset:

    $$\text{knee} = \text{hip} + L_\text{femur}(\cos e_1 \cos a,\; \cos e_1 \sin a,\; \sin e_1)$$
    $$\text{foot} = \text{knee} + L_\text{tibia}(\cos e_2 \cos a,\; \cos e_2 \sin a,\; \sin e_2)$$

    `hexlab.leg_points(robot, angles)` evaluates these for a pose (or a batch of poses).
    Let us check eqs. 1–2 by hand for the front-right leg with its pelvis turned by 9°.
    """),
    code("""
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
    """),
    md(r"""
    The body is still "sitting" with its centre at $z = 0$: the feet can be at any height, even
    above the body. The static model now decides which feet the robot stands on.

    ## 3. The support triangle and the barycentric test (eq. 3)

    The robot cannot balance on two legs (assumption 1), so three feet carry it. The three lowest
    feet are tried first; they are accepted if the triangle they form contains the centre of mass.
    For a point $P$ and a triangle $A, B, C$, write $P - A = u\,(B - A) + v\,(C - A)$; then $P$ is
    inside when

    $$u \ge 0,\quad v \ge 0,\quad u + v \le 1. \qquad (3)$$

    If the lowest three feet do not contain the centre (e.g. all on one side) another foot is
    substituted. hexlab solves this in closed form: it tries all 20 triples and keeps the lowest
    triangle that contains the centre and has no foot below its plane (the paper's "iterate until
    all feet are at $Z \ge 0$").
    """),
    code("""
    def barycentric(p, a, b, c):
        \"\"\"(u, v) of point p in triangle a, b, c (2-D arrays), eq. 3.\"\"\"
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
    """),
    md(r"""
    ## 4. Tilt and rotation onto the ground (eqs. 4–12)

    The plane through the support triangle has a normal vector; its spherical coordinates give the
    tilt $\varphi$ (angle from vertical) and the tilt direction $\theta$. The paper then defines a
    new axis system

    $$N = \frac{\text{normal}}{\rho} \quad (4) \qquad R = \frac{(0,0,1)\times\text{normal}}{\cos\varphi} \quad (5) \qquad S = N \times R \quad (6)$$

    and re-expresses every point $q$ in it: $r = q\cdot R,\ s = q\cdot S,\ t = q\cdot N$ (eqs. 7–10),
    which turns the support plane flat. hexlab uses the equivalent smallest rotation taking the normal
    to $+z$ (Rodrigues' formula) and lifts the pose so the support feet sit at $z = 0$. The height of
    the body centre is

    $$\text{Height} = \text{BaseHeight} + |(X, Y, Z)\cdot N| \qquad (12)$$

    for any supporting foot $(X, Y, Z)$ in the body frame; BaseHeight $= 51$ mm.

    `hexlab.static_pose` does all of this. Lower the three right legs (hip $-40.5°$): the three lowest
    feet are then FR, MR, RR — all on the right, not containing the centre — so a left foot is
    substituted and the robot leans.
    """),
    code("""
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
    """),
    md("""
    The 3-D view below is interactive (drag to orbit, scroll to zoom). Supporting feet are magenta,
    as in the paper's Figure 3; the pelvis stick is green, femur red, tibia blue (Figure 2).
    """),
    code("viz.display_html(viz.pose_html(pose.points, pose.support))"),
    md("""
    ## 5. Try it: servo sliders

    Pick a leg (or all legs) and move its three servos. The 3-D view, the top view of the feet and
    the support triangle, and the numbers update. Angles are on the LUT grid of 4.5°.
    """),
    code("""
    def top_view(pose):
        \"\"\"Ground-frame feet seen from above, with the support triangle and the centre of mass.\"\"\"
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
        print(f"support: {[n for n, s in zip(hexlab.LEG_NAMES, pose.support) if s]}   "
              f"tilt {float(pose.tilt_deg):.1f} deg towards {float(pose.tilt_direction_deg):.0f} deg   "
              f"height {float(pose.height_mm):.1f} mm   stable: {bool(pose.stable)}")
        display(widgets.HBox([widgets.HTML(viz.iframe_html(viz.pose_html(pose.points, pose.support, height_px=400),
                                                           height_px=400), layout=widgets.Layout(width="55%")),
                              go.FigureWidget(top_view(pose))]))


    out = widgets.interactive_output(show_pose, dict(leg=leg, pelvis=pelvis, hip=hip, knee=knee))
    display(widgets.VBox([widgets.HBox([leg, pelvis, hip, knee]), out]))
    """),
    md(r"""
    ## 6. A survey of random poses

    `static_pose` is batched: a `(B, 6, 3)` array of angles is solved in one call. How often is a
    random pose on the LUT grid statically stable, how many feet touch the ground, and how much does
    the body tilt?
    """),
    code("""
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
    """),
    code("""
    import plotly.express as px
    px.histogram(survey, x="tilt deg", color="stable", nbins=60, barmode="overlay",
                 title="Tilt of random LUT poses").show()
    """),
    md("""
    Surprised by the stable share? The static model tilts the body as far as it must to rest on
    three feet (look at the largest tilts above), and with the feet spread widely around the body
    some triangle nearly always contains the centre. A real robot would slide, or touch the ground
    with its body, long before that: a limitation of the paper's static model worth discussing.
    """),
    md("## Exercises"),
    *exercise("Exercise 1 — lifting a foot", """
    Raise the hip of FR alone in steps of 4.5° from 0°. At which angle does FR stop supporting the
    robot? Why does a tiny raise already lift it (hint: how many feet touch at the neutral pose, and
    what does the model do when more than three feet are coplanar)?
    """),
    solution("""
    for hip_deg in np.arange(0.0, 45.0, robot.step_deg):
        a = np.zeros((6, 3)); a[0, 1] = hip_deg
        p = hexlab.static_pose(robot, a)
        if not p.support[0]:
            print(f"FR leaves the ground at hip = {hip_deg} deg; support: {p.support.astype(int)}")
            break
    # At 0 deg all six feet are coplanar and all count as supporting. Any raise lifts FR off
    # that plane, and five feet remain in it, so the body does not tilt.
    """),
    *exercise("Exercise 2 — eq. 12 by hand", r"""
    For the lowered-right-legs `pose` of section 4, compute the height with eq. 12 from a supporting
    foot in the **body frame** (`pose.body_points`) and the unit normal `pose.normal`, and compare with
    `pose.height_mm`.
    """),
    solution("""
    foot = pose.body_points[pose.triangle[0], 3]          # a supporting foot, body frame (mm)
    by_hand = robot.base_height_mm + abs(foot @ pose.normal)
    print(f"eq. 12 by hand: {by_hand:.3f} mm, hexlab: {float(pose.height_mm):.3f} mm")
    """),
    *exercise("Exercise 3 — standing tall", r"""
    Put all six legs at the same hip angle $h$ and knee angle $k$. Compute the body height for every
    $(h, k)$ on the 4.5° grid **in one batched call** of `static_pose` (a `(B, 6, 3)` array) and draw
    it as a heatmap. Which stance is tallest? Show it in the 3-D view.
    """),
    solution("""
    grid_deg = robot.state_angles_deg                         # (20,) the LUT grid
    H, K = np.meshgrid(grid_deg, grid_deg, indexing="ij")     # (20, 20)
    batch = np.zeros((H.size, 6, 3))
    batch[:, :, 1] = H.reshape(-1, 1)
    batch[:, :, 2] = K.reshape(-1, 1)
    stances = hexlab.static_pose(robot, batch)
    heights = stances.height_mm.reshape(H.shape)
    go.Figure(go.Heatmap(z=heights, x=grid_deg, y=grid_deg, colorbar=dict(title="mm")),
              layout=dict(xaxis_title="knee deg", yaxis_title="hip deg", title="Body height")).show()
    best = int(np.argmax(stances.height_mm))
    print(f"tallest: hip {batch[best, 0, 1]} deg, knee {batch[best, 0, 2]} deg, {stances.height_mm[best]:.1f} mm")
    viz.display_html(viz.pose_html(stances.points[best], stances.support[best]))
    """),
]


# ============================================================================ 02
NOTEBOOKS["02_dynamic_model.ipynb"] = [
    md(r"""
    # Lesson 2 — The dynamic model

    *Currie, Beckerleg & Collins (2010), §2.2 and Figures 4, 5, 8*

    A gait is a look-up table (LUT) of 18 servos × 9 static positions. The dynamic model plays it
    increment by increment through the static model of Lesson 1 and predicts how the body moves:
    lateral position $(x, y)$, heading, and height. By the end of this lesson you can

    1. count the servo increments of a LUT,
    2. explain how supporting feet push the body (assumption 3, eqs. 13–15),
    3. extrapolate one cycle to 100 (eq. 16),
    4. reproduce the paper's Figures 4, 5 and 8 for a preset gait and a GA-evolved gait.
    """),
    md("Run-length settings (tests shrink them):"),
    code("""
    GENERATIONS = 300   # GA generations for the evolved gait (the paper needed 684)
    CYCLES = 3          # LUT cycles to simulate increment by increment
    SEED = 1
    """, "parameters"),
    code("""
    import numpy as np
    import pandas as pd
    import plotly.graph_objects as go
    import ipywidgets as widgets
    from IPython.display import display

    import hexlab
    from hexlab import viz
    from hexlab.evolution import GAConfig, GeneticAlgorithm
    from hexlab.fitness import get_strategy

    robot = hexlab.default_robot()
    print("preset gaits:", hexlab.preset_names())
    """),
    md(r"""
    ## 1. A gait is a LUT

    Each entry is one of 20 servo states; state $s$ is the angle $4.5° \times (s - 10)$. Rows are
    servos (FR pelvis, FR hip, FR knee, MR pelvis, …), columns the 9 static positions. Here is the
    tripod gait: legs FR, RR, ML move together, then FL, MR, RL.
    """),
    code("""
    tripod = hexlab.load_preset("tripod")
    viz.lut_figure(tripod.states, title="Tripod gait LUT").show()
    """),
    md(r"""
    ## 2. Servo increments

    The robot's controller moves every servo by at most one state (4.5°) per increment until all
    servos reach the next static position. So moving from column $j$ to column $j+1$ takes

    $$n_j = \max_{s} \left|\text{LUT}_{s, j+1} - \text{LUT}_{s, j}\right|$$

    increments, and one cycle (positions 1 → 2 → … → 9 → 1) takes $\sum_j n_j$. The walk starts from
    the neutral pose (all servos at 0°, the paper's step 1), so there is a *lead-in* to position 1.
    """),
    code("""
    def count_increments(states):
        \"\"\"(lead-in, per cycle) increments of a (18, 9) LUT, starting from neutral (state 10).\"\"\"
        lead = int(np.abs(states[:, 0] - 10).max())
        cycle = sum(int(np.abs(states[:, (j + 1) % 9] - states[:, j]).max()) for j in range(9))
        return lead, cycle

    sim = hexlab.simulate(robot, tripod, cycles=CYCLES)
    traj = sim.trajectory
    print("by hand        :", count_increments(tripod.states))
    print("hexlab simulate:", (traj.cycle_start, traj.increments_per_cycle), f"-> {len(traj)} poses in all")
    """),
    md(r"""
    ## 3. How the body moves

    Between two consecutive increments, look at the feet that support the robot in both poses.

    * **Assumption 3**: if fewer than two of them moved, they slip and the body stays put.
    * **Heading** (eqs. 13–15): each such foot's angle about the centre changes,
      $$\text{Vec}A_1 = \tan^{-1}\frac{F_1(Y) - C(Y)}{F_1(X) - C(X)}, \quad \text{Vec}A_2 = \tan^{-1}\frac{F_2(Y) - C(Y)}{F_2(X) - C(X)}, \quad d\theta = \text{Vec}A_1 - \text{Vec}A_2,$$
      and the body turns by the mean $d\theta$ over the supporting feet (step 5).
    * **Lateral movement** (step 3): the feet stay on the ground, so the body moves opposite to the
      feet's displacement in the body frame. (The paper *adds* the displacement vectors; hexlab
      takes their mean, otherwise three pushing feet would move the body three times as far as
      each foot moves — see docs/model.md.)
    * **Height** (eq. 12): $\text{BaseHeight} + |(X, Y, Z)\cdot N|$ of the new pose.

    The gait diagram shows which feet carry the robot at each increment (dark = on the ground):
    """),
    code("""
    viz.support_figure(traj.support, title="Tripod: supporting feet per increment").show()
    """),
    md(r"""
    ## 4. The preset gaits, one cycle each

    `hexlab.evaluate_gaits` simulates a whole batch of LUTs at once and returns a per-cycle summary:
    distance $\rho$, direction of travel, heading change, height statistics and the number of steps
    (feet leaving the ground).
    """),
    code("""
    names = [n for n in hexlab.preset_names()]
    presets = {n: hexlab.load_preset(n) for n in names}
    summary = hexlab.evaluate_gaits(robot, np.stack([g.states for g in presets.values()]))
    pd.DataFrame(summary.to_dict(), index=names).round(2)
    """),
    md(r"""
    ## 5. Figure 4 — the three movement parameters over the increments

    The paper's Figure 4 plots position, heading and height over the increments of a gait.
    Dotted vertical lines mark the start of each LUT cycle; the dotted horizontal line is the ~110 mm
    height the paper reports for its robot.
    """),
    code("""
    def figure4(sim, title):
        t = sim.trajectory
        starts = np.r_[t.cycle_start, t.cycle_ends()[:-1]]
        return viz.motion_figure(np.arange(len(t)), t.x_mm, t.y_mm, t.heading_deg, t.height_mm,
                                 cycle_starts=starts, title=title)

    figure4(sim, f"Figure 4 (tripod preset, {CYCLES} cycles)").show()
    """),
    md("And the walk in 3-D — it loops; *Open Controls → Animations* has play/pause and a scrubber:"),
    code("viz.display_html(viz.walk_html(traj.points, traj.support, fps=20))"),
    md(r"""
    ## 6. Eq. 16 — from one cycle to a hundred

    A closed cycle moves the robot by the same displacement, in the robot's own frame, every time.
    Writing positions as complex numbers, cycle $k$ is the first cycle's displacement
    $\rho e^{i\theta_1}$ turned $k$ times by the heading change $\theta_2$, so after $n + 1$ cycles
    (a geometric series)

    $$x + iy = \frac{\rho e^{i\theta_1}\left(1 - e^{(n+1) i \theta_2}\right)}{1 - e^{i\theta_2}}. \qquad (16)$$

    (The paper writes $\theta$ for both angles; $\theta_1$ is the direction of travel and $\theta_2$
    the heading change.) `hexlab.extrapolate_path(summary, 100)` returns all 100 positions.
    """),
    md(r"""
    ## 7. A GA-evolved gait

    The paper's figures show gaits evolved by the genetic algorithm (Lesson 4). Let us evolve one
    with the paper's final fitness strategy (Lesson 3): `GENERATIONS` generations of a population of
    100, a few seconds per hundred generations.
    """),
    code("""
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
    """),
    code("""
    figure4(evolved_sim, "Figure 4 (GA-evolved gait)").show()
    """),
    md(r"""
    ## 8. Figure 5 — the position over 100 iterations of the LUT

    The paper's fitness (Lesson 3) wants the robot at the target $(0, 1000)$ mm after 100 cycles,
    between the boundaries $x = \pm 300$ mm. The tripod covers ~79 mm per cycle and walks straight
    past the target; the evolved gait was selected to stop near it.
    """),
    code("""
    paths = {"tripod": hexlab.extrapolate_path(sim.summary, 100)[0],
             "evolved": hexlab.extrapolate_path(evolved_sim.summary, 100)[0]}
    viz.path_figure({"evolved": paths["evolved"]}, title="Figure 5: evolved gait over 100 cycles").show()
    viz.path_figure(paths, title="Tripod and evolved gait over 100 cycles").show()
    """),
    md(r"""
    ## 9. Figure 8 — the evolved gait, increment by increment

    The paper's Figure 8 shows its best gait "dwelling around the centre point, walking forward, then
    appearing to fall backwards", visible in both the position and height plots. Look for the same
    kind of inefficiency in your evolved gait: back-and-forth in $x$ and $y$ within a cycle and jumps
    in height.
    """),
    code("""
    t = evolved_sim.trajectory
    one = slice(t.cycle_start, t.cycle_start + t.increments_per_cycle + 1)
    inc = np.arange(len(t))[one]
    viz.motion_figure(inc, t.x_mm[one], t.y_mm[one], t.heading_deg[one], t.height_mm[one],
                      title="Figure 8: one cycle of the evolved gait").show()
    go.Figure(go.Scatter(x=t.x_mm[one], y=t.y_mm[one], mode="lines+markers",
                         marker=dict(color=inc, colorscale="Viridis", showscale=True, colorbar=dict(title="increment"))),
              layout=dict(title="Body position within the cycle", xaxis_title="x mm", yaxis_title="y mm",
                          yaxis_scaleanchor="x", height=450)).show()
    viz.display_html(viz.walk_html(t.points, t.support, fps=20))
    """),
    md("""
    ## 10. Try it: scrub through a gait

    Choose a gait and an increment; the 3-D view shows that pose and the text its state.
    """),
    code("""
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
        print(f"{gait}, increment {k}/{len(t) - 1}: {target}, "
              f"x {t.x_mm[k]:.1f} mm, y {t.y_mm[k]:.1f} mm, heading {t.heading_deg[k]:.1f} deg, "
              f"height {t.height_mm[k]:.1f} mm, feet down {[n for n, s in zip(hexlab.LEG_NAMES, t.support[k]) if s]}")
        display(viz.display_html(viz.pose_html(t.points[k], t.support[k], height_px=420), height_px=420))


    display(widgets.VBox([widgets.HBox([gait_w, k_w]),
                          widgets.interactive_output(show_increment, dict(gait=gait_w, k=k_w))]))
    """),
    md(r"""
    ## 11. Does the kinematic model hold? A physics cross-check

    The model assumes that supporting feet stay put and that the body moves by the *mean* of their
    displacements. A physics engine makes no such assumption: `physics.compare_physics` plays the same
    servo increments through position-controlled joints with foot friction in MuJoCo and returns both
    paths, increment by increment. (MuJoCo is an optional extra: `pip install -e ".[physics]"`.)
    """),
    code("""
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
    """),
    md(r"""
    For the tripod, MuJoCo walks the same way but only about three quarters as far (0.74× over three
    cycles at friction μ = 1, docs/robot.md). The pelvis servos swing each stance foot along its own arc,
    the arcs of three feet fit no single rigid motion of the body, so even the model's own feet slide
    under its mean rule, and in MuJoCo the distance depends on friction and servo compliance. Evolved
    gaits exploit the model's rules (a single slipping foot, narrow support triangles, poses near
    tipping), so MuJoCo may disagree with them in distance, direction and heading, or fall: read the
    model's distance as an upper bound, and check an evolved gait in physics before it goes on a robot.
    """),
    md("## Exercises"),
    *exercise("Exercise 1 — check eq. 16 against the increments", """
    Simulate the ripple gait for 5 cycles. From the trajectory, take the body position at the end of
    each cycle (`trajectory.cycle_ends()`), expressed relative to the start of the first cycle and
    in the robot's frame at that moment (rotate by minus the heading). Compare with
    `hexlab.extrapolate_path(summary, 5)`.
    """),
    solution("""
    ripple = hexlab.simulate(robot, hexlab.load_preset("ripple"), cycles=5)
    t = ripple.trajectory
    s, ends = t.cycle_start, t.cycle_ends()
    h = np.deg2rad(t.heading_deg[s])
    dx, dy = t.x_mm[ends] - t.x_mm[s], t.y_mm[ends] - t.y_mm[s]
    measured = np.stack([np.cos(h) * dx + np.sin(h) * dy, -np.sin(h) * dx + np.cos(h) * dy], axis=1)
    predicted = hexlab.extrapolate_path(ripple.summary, 5)[0]
    print(np.c_[measured, predicted].round(2))
    print("largest difference (mm):", float(np.abs(measured - predicted).max()))
    """),
    *exercise("Exercise 2 — assumption 3", """
    Build a LUT (`hexlab.Gait`) in which only FR swings its pelvis back and forth while all feet stay
    down, and one in which FR and MR swing together. Simulate both: does the body move? Why is
    the per-cycle summary not enough to see it (look at the trajectory)?
    """),
    solution("""
    def swinging(legs):
        states = np.full((18, 9), 10)
        for leg in legs:
            states[3 * leg] = [10, 12, 14, 12, 10, 8, 6, 8, 10]     # pelvis row of that leg
        return hexlab.Gait(states, name=f"swing {legs}")

    for legs in ([0], [0, 1]):
        t = hexlab.simulate(robot, swinging(legs), cycles=1).trajectory
        print(f"legs {legs}: body x range {np.ptp(t.x_mm):.1f} mm, y range {np.ptp(t.y_mm):.1f} mm, "
              f"heading range {np.ptp(t.heading_deg):.2f} deg")
    # One moving foot slips (assumption 3): the body stays put. Two moving feet push the body, but the
    # swing goes out and back, so after a full cycle the body is where it started: the summary is 0.
    """),
    *exercise("Exercise 3 — mirror image", """
    `Gait.mirrored()` swaps left and right legs and negates the pelvis angles. Predict how the
    direction of travel and the heading change of the evolved gait change when it is mirrored,
    then check it, and draw both 100-cycle paths with `viz.path_figure`.
    """),
    solution("""
    try:
        mirror = evolved.mirrored()
    except hexlab.InvalidInputError as err:   # a pelvis state 0 has no mirror image on the grid
        print("cannot mirror this gait:", err)
        mirror = hexlab.load_preset("wave").mirrored()
        evolved_for_mirror = hexlab.load_preset("wave")
    else:
        evolved_for_mirror = evolved
    both = hexlab.evaluate_gaits(robot, np.stack([evolved_for_mirror.states, mirror.states]))
    print(pd.DataFrame(both.to_dict(), index=["original", "mirrored"])[["direction_deg", "heading_change_deg", "rho_mm"]])
    viz.path_figure({"original": hexlab.extrapolate_path(both, 100)[0],
                     "mirrored": hexlab.extrapolate_path(both, 100)[1]}).show()
    """),
]

# ============================================================================ 03
NOTEBOOKS["03_fitness_strategies.ipynb"] = [
    md(r"""
    # Lesson 3 — Fitness strategies, and how evolution games them

    *Currie, Beckerleg & Collins (2010), §3.1 and §4*

    A GA optimises exactly what the fitness function measures — not what you meant. The paper tried
    four strategies before the robot walked straight:

    | # | strategy (hexlab name) | what it rewarded | what evolution found |
    |---|---|---|---|
    | 1 | `distance` | walk far with a constant heading | walking **diagonally** |
    | 2 | `target` | end near a target 1 m ahead after 100 cycles | walking in an **arc** |
    | 3 | `bounded` | as 2, but stop when leaving $\|x\| \le 300$ mm | straighter, but very **inefficient** |
    | 4 | `paper` | 75 % bounded target + 25 % efficiency and stability | an approximately straight walk |

    In this lesson you score the strategies on preset and random gaits, build summaries that expose
    each loophole, and evolve a gait under each strategy to watch the loophole being used.
    """),
    code("""
    GENERATIONS = 300   # per strategy, for the evolved gaits of section 5
    SEED = 1
    N_RANDOM = 1000     # random LUTs scored in section 3
    """, "parameters"),
    code("""
    import numpy as np
    import pandas as pd
    import plotly.express as px
    import ipywidgets as widgets
    from IPython.display import display

    import hexlab
    from hexlab import viz
    from hexlab.evolution import GAConfig, GeneticAlgorithm
    from hexlab.fitness import FitnessResult, get_strategy, register_strategy, strategy_names

    robot = hexlab.default_robot()
    pd.DataFrame({n: {"description": get_strategy(n).description, "parameters": dict(get_strategy(n).defaults)}
                  for n in strategy_names()}).T
    """),
    md(r"""
    ## 1. The paper's final strategy (eqs. 16–20)

    From one simulated cycle, eq. 16 extrapolates the position after $n + 1 = 1 \ldots 100$ cycles.
    The walk is stopped at the first cycle whose $|x| > 300$ mm (the "vertical boundaries"), else
    after 100 cycles, and the distance to the target $(0, 1000)$ mm becomes a percentage:

    $$\text{Target } F = 100 - \frac{\sqrt{(0 - x)^2 + (1000 - y)^2}}{10} \qquad (17)$$

    Efficiency counts the steps $\alpha$ (feet lifted) in one cycle, at least six; stability uses the
    standard deviation $\beta$ of the body height in cm:

    $$\text{Efficiency} = 80 - 5\alpha \quad (18) \qquad \text{Stability} = 50 - 8\beta \quad (19)$$
    $$\text{Final Fitness} = 0.25\,(\text{Efficiency} + \text{Stability}) + 0.75\,\text{Target } F \qquad (20)$$

    A six-step gait with a perfectly level body that stops exactly at the target scores 100 %.
    Every strategy is a function of the per-cycle `CycleSummary` only (see docs/fitness.md for the
    unit decisions, e.g. $\beta$ in cm).

    ## 2. The presets
    """),
    code("""
    preset_names = [n for n in hexlab.preset_names()]
    presets = hexlab.evaluate_gaits(robot, np.stack([hexlab.load_preset(n).states for n in preset_names]))

    def score_table(summary, index):
        \"\"\"Every strategy's total for a batch of summaries, plus the motion that explains it.\"\"\"
        table = pd.DataFrame({n: get_strategy(n)(summary).total for n in strategy_names()}, index=index)
        table["mm/cycle"] = summary.rho_mm
        table["direction deg"] = summary.direction_deg
        table["turn deg/cycle"] = summary.heading_change_deg
        table["steps"] = summary.steps
        table["height std mm"] = summary.height_std_mm
        return table.round(2)

    score_table(presets, preset_names)
    """),
    md(r"""
    Notice: the hand-made gaits walk straight, ~79 mm per cycle, with six steps — yet `target`,
    `bounded` and `paper` score them **below zero**. After 100 cycles they are almost 8 m ahead, 7 m
    past a target 1 m away. Eq. 17 rewards stopping at the target, so the ideal stride is
    1000 mm / 100 cycles = 10 mm per cycle. `distance` caps at 100 % once the robot covers 1 m, so it
    cannot tell a fast gait from a barely-fast-enough one. This is a property of the paper's
    formulas, faithfully reproduced — not a bug in the gaits.

    ## 3. Random gaits

    What does the fitness landscape look like from a random population (the GA's generation 0)?
    """),
    code("""
    rng = np.random.default_rng(SEED)
    random_luts = rng.integers(0, robot.states, size=(N_RANDOM, 18, 9))
    random_summary = hexlab.evaluate_gaits(robot, random_luts)
    random_scores = score_table(random_summary, range(N_RANDOM))
    long = random_scores[list(strategy_names())].melt(var_name="strategy", value_name="fitness")
    px.histogram(long, x="fitness", color="strategy", facet_row="strategy", nbins=80, height=700,
                 title=f"Fitness of {N_RANDOM} random LUTs").update_yaxes(matches=None).show()
    print("Spearman rank correlation between strategies on random gaits:")
    random_scores[list(strategy_names())].corr(method="spearman").round(2)
    """),
    md(r"""
    ## 4. The loopholes, constructed

    Because a strategy sees only the summary, we can hand it summaries that isolate each loophole:

    * **diagonal** and **sideways**: 10 mm per cycle at 45° and 90°, no turning;
    * **arc**: a constant turn of 2° per cycle, with the stride solved from eq. 16 so that the
      robot lands exactly on the target after 100 cycles;
    * **inefficient**: the straight 10 mm stride, but 30 steps per cycle;
    * **wobbly**: the straight stride with a 20 mm height standard deviation.
    """),
    code("""
    def summary_of(rows):
        \"\"\"A CycleSummary from dicts with dx, dy (mm), turn (deg/cycle), steps, height_std (mm).\"\"\"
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
    """),
    md(r"""
    Read the table column by column:

    * `distance` gives the straight, diagonal and sideways walkers the same score: it never asks
      *which way* — the loophole the paper's first GA found.
    * `target` gives the arc the same score as the straight walk: only the end point counts.
    * `bounded` stops the arc where it leaves $|x| \le 300$ mm, but still cannot see the inefficient
      or wobbly gait.
    * `paper` finally ranks the straight, efficient, level gait first — though the wobble costs
      little: eq. 19 takes 8 points per cm of height deviation, and eq. 20 keeps a quarter of that.

    ## 5. The loopholes, evolved

    Now let the GA find them. One run of `GENERATIONS` generations per strategy, same seed (so the
    same initial population and the same operator draws — only the fitness differs). The table's
    *diagnosis* column flags an **arc** (a turn beyond 1° per cycle), a **diagonal** walk (no such
    turn, but a direction of travel beyond 10° from ahead) and an **inefficient** gait (more than 12
    steps per cycle, twice the tripod's six). None of the first three strategies measures steps, so
    expect all of them to be inefficient — the paper noticed it only once the path was straight. Evolution is random: another seed or a shorter run may show a
    loophole less clearly, or not at all — try it.
    """),
    code("""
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
    """),
    md("""
    Do not be surprised if the `paper` row is flagged too: the paper's own conclusion reports that
    other runs "formed larger arcs rather than the desired straight line". The final strategy makes
    the loopholes less rewarding; it does not close them. Lesson 5 measures how often over many seeds.

    Each row is one evolved gait scored by *every* strategy: the diagonal of the first four columns
    is what each GA optimised; the off-diagonal entries show how the gait fares under the other
    rules. The paths and the 3-D walks make the loopholes visible:
    """),
    code("""
    evolved_paths = hexlab.extrapolate_path(evolved_summary, 100)
    viz.path_figure({n: p for n, p in zip(evolved, evolved_paths)}, title="Evolved gaits over 100 cycles").show()

    which = widgets.ToggleButtons(options=list(evolved), description="evolved under")

    def show_walk(name):
        t = hexlab.simulate(robot, evolved[name], cycles=3).trajectory
        display(viz.display_html(viz.walk_html(t.points, t.support, fps=20), height_px=420))

    widgets.interact(show_walk, name=which);
    """),
    md("""
    ## 6. Try it: tune the paper's strategy

    The paper's weights and limits are choices. Move the sliders to re-score the presets and the
    evolved gaits under `paper` with other parameters (the path figure shows the boundaries).
    """),
    code("""
    every = hexlab.CycleSummary.concatenate([presets, evolved_summary])
    labels = preset_names + [f"evolved under {n}" for n in evolved]

    def rescore(boundary_mm=300.0, target_weight=0.75, efficiency_per_step=5.0, cycles=100):
        result = get_strategy("paper")(every, boundary_mm=boundary_mm, target_weight=target_weight,
                                       secondary_weight=1 - target_weight,
                                       efficiency_per_step=efficiency_per_step, cycles=cycles)
        display(pd.DataFrame({"paper": result.total, **{k: result.components[k] for k in
                                                        ("target_f", "efficiency", "stability", "stop_cycle")}},
                             index=labels).round(2))
        paths = hexlab.extrapolate_path(every, cycles)
        viz.path_figure({n: p for n, p in zip(labels, paths) if "evolved" in n}, boundary_mm=boundary_mm).show()

    widgets.interact(rescore, boundary_mm=widgets.FloatSlider(value=300, min=50, max=1000, step=50, continuous_update=False),
                     target_weight=widgets.FloatSlider(value=0.75, min=0, max=1, step=0.05, continuous_update=False),
                     efficiency_per_step=widgets.FloatSlider(value=5, min=0, max=10, step=0.5, continuous_update=False),
                     cycles=widgets.IntSlider(value=100, min=10, max=200, step=10, continuous_update=False));
    """),
    md("## Exercises"),
    *exercise("Exercise 1 — eq. 20 by hand", """
    For the gait evolved under `paper`, take `target_f`, `efficiency` and `stability` from
    `get_strategy("paper")(summary).components` and recompute the total with eq. 20. Then check
    eq. 18 from `summary.steps` and eq. 19 from `summary.height_std_mm` (mind the units).
    """),
    solution("""
    s = hexlab.evaluate_gaits(robot, evolved["paper"].states)
    r = get_strategy("paper")(s)
    c = r.components
    print("eq. 20:", float(0.25 * (c["efficiency"][0] + c["stability"][0]) + 0.75 * c["target_f"][0]), "hexlab:", float(r.total[0]))
    print("eq. 18:", 80 - 5 * max(int(s.steps[0]), 6), "hexlab:", float(c["efficiency"][0]))
    print("eq. 19:", 50 - 8 * float(s.height_std_mm[0]) / 10, "hexlab:", float(c["stability"][0]))   # beta in cm
    """),
    *exercise("Exercise 2 — the ideal stride", """
    Using `summary_of`, score straight six-step level gaits with strides of 0, 1, ..., 100 mm per
    cycle under every strategy and plot fitness against stride. Which stride does each strategy
    prefer, and why does `distance` have a plateau?
    """),
    solution("""
    strides = np.arange(0, 101)
    scan = summary_of([dict(dy=d) for d in strides])
    curves = pd.DataFrame({n: get_strategy(n)(scan).total for n in strategy_names()}, index=strides)
    px.line(curves, labels={"index": "stride (mm per cycle)", "value": "fitness (%)"}).show()
    print(curves.idxmax())   # target/bounded/paper peak at 10 mm (100 cycles x 10 mm = the 1 m target);
    # distance reaches its cap of 100 at 10 mm and stays there: any faster stride is just as good.
    """),
    *exercise("Exercise 3 — close a loophole yourself", """
    Register a strategy of your own with `register_strategy` (use `replace=True` so the cell can be
    re-run) that rewards forward progress after 100 cycles but penalises sideways drift, turning and
    extra steps. Score the constructed cases and the evolved gaits with it. Which loophole does it
    still leave open?
    """),
    solution("""
    @register_strategy("forward_straight", replace=True)
    def forward_straight(summary, *, cycles: int = 100, drift_weight: float = 1.0, step_weight: float = 2.0):
        \"\"\"Forward distance after `cycles` cycles minus sideways drift and extra steps (percent of 1 m).\"\"\"
        end = hexlab.extrapolate_path(summary, cycles)[:, -1]
        forward = np.minimum(end[:, 1], 1000.0) / 10.0
        drift = drift_weight * np.abs(end[:, 0]) / 10.0
        extra = step_weight * np.maximum(summary.steps - 6, 0)
        return FitnessResult(total=forward - drift - extra, components={"forward": forward, "drift": drift, "extra": extra})

    mine = get_strategy("forward_straight")
    print(pd.DataFrame({"constructed": mine(constructed).total}, index=list(cases)).round(1))
    print(pd.DataFrame({"evolved": mine(evolved_summary).total}, index=list(evolved)).round(1))
    # Still open: wobbly (height is ignored), and anything fast enough earns the same capped reward.
    """),
]

# ============================================================================ 04
NOTEBOOKS["04_genetic_algorithm.ipynb"] = [
    md(r"""
    # Lesson 4 — The genetic algorithm

    *Currie, Beckerleg & Collins (2010), §3.2 and Figure 6*

    The chromosome is the gait LUT itself: 18 servos × 9 positions = 162 genes, each one of 20
    states. One generation of the paper's GA:

    1. start from a population of 100 LUTs (random at first) with their fitness;
    2. make 100 offspring, copies of the parents, each receiving a **two-point crossover** segment
       from another parent;
    3. **mutate** 5 offspring, 10 random genes each, a mutation rate of
       $$\frac{5 \times 10}{100 \times 162} = 0.31\,\% \text{ of all offspring genes};$$
    4. simulate the offspring and compute their fitness;
    5. **pair-based tournament**: parent $i$ and offspring $i$ compete, the fitter keeps slot $i$;
    6. shuffle the population, and repeat until the fitness is good enough.

    In this lesson you look at every operator on real LUTs, step an evolution by hand, and read
    fitness curves like the paper's Figure 6.
    """),
    code("""
    GENERATIONS = 300   # per run in section 5
    SEEDS = 4           # independent runs for the Figure 6 curves (the paper showed four)
    SEED = 7            # the run stepped by hand
    """, "parameters"),
    code("""
    import numpy as np
    import pandas as pd
    import plotly.express as px
    import plotly.graph_objects as go
    import ipywidgets as widgets
    from IPython.display import display

    import hexlab
    from hexlab import viz
    from hexlab.evolution import (GAConfig, GeneticAlgorithm, gene_diversity, mutate, pair_tournament,
                                  random_population, two_point_crossover)
    from hexlab.fitness import get_strategy

    robot = hexlab.default_robot()
    ROWS = [f"{leg} {joint}" for leg in hexlab.LEG_NAMES for joint in hexlab.JOINT_NAMES]

    def mask_figure(mask, title, colors=("white", "darkorange")):
        \"\"\"An (18, 9) boolean mask as a heatmap with the LUT's row labels.\"\"\"
        fig = go.Figure(go.Heatmap(z=mask.astype(int), x=list(range(1, 10)), y=ROWS, zmin=0, zmax=1, showscale=False,
                                   colorscale=[[0, colors[0]], [1, colors[1]]], xgap=1, ygap=1))
        fig.update_yaxes(autorange="reversed")
        fig.update_layout(title=title, height=480, width=420, xaxis_title="static position")
        return fig

    print(GAConfig())
    print(f"mutation rate: {GAConfig().mutation_rate:.2%}")
    """),
    md(r"""
    ## 1. Chromosomes

    A random population: every gene uniform in $0 \ldots 19$. Randomness in hexlab is always an
    explicit `numpy.random.Generator`, so everything below is reproducible.
    """),
    code("""
    rng = np.random.default_rng(SEED)
    parents = random_population(rng, 2)          # (2, 18, 9) int8
    viz.lut_figure(parents[0], title="parent A").show()
    viz.lut_figure(parents[1], title="parent B").show()
    """),
    md(r"""
    ## 2. Two-point crossover

    The 162 genes are read row by row (servo-major). Two cut points $0 \le a < b \le 162$ are drawn;
    the offspring is a copy of its parent with genes $[a, b)$ taken from a partner. A segment is
    therefore a run of consecutive positions of one servo that may spill over into the next servos.
    Move the slider to draw other cut points.
    """),
    code("""
    def show_crossover(draw=0):
        offspring, partner, a, b = two_point_crossover(parents, np.random.default_rng(draw))
        taken = np.zeros(162, bool)
        taken[a[0]:b[0]] = True
        taken = taken.reshape(18, 9)
        print(f"offspring A takes genes [{a[0]}, {b[0]}) from parent {'AB'[partner[0]]}: "
              f"{taken.sum()} genes, servos {ROWS[a[0] // 9]} .. {ROWS[(b[0] - 1) // 9]}")
        display(widgets.HBox([go.FigureWidget(mask_figure(taken, "genes from parent B")),
                              go.FigureWidget(viz.lut_figure(offspring[0], title="offspring A").update_layout(width=560))]))

    widgets.interact(show_crossover, draw=widgets.IntSlider(value=0, min=0, max=50, continuous_update=False));
    """),
    md(r"""
    ## 3. Mutation

    A mutated gene gets a *different* state, uniform among the other 19. Here one of the two offspring
    gets 10 mutated genes (the paper: 5 of the 100 offspring, 10 genes each).
    """),
    code("""
    offspring, _, _, _ = two_point_crossover(parents, np.random.default_rng(0))
    mutated, which, sites = mutate(offspring, np.random.default_rng(1), mutants=1, genes_per_mutant=10)
    changed = mutated[which[0]] != offspring[which[0]]
    print(f"LUT {which[0]} mutated at flat genes {sorted(sites[0].tolist())}")
    print("before:", offspring[which[0]][changed].tolist())
    print("after: ", mutated[which[0]][changed].tolist())
    mask_figure(changed, "mutated genes", colors=("white", "crimson")).show()
    """),
    md(r"""
    ## 4. Pair tournament and diversity

    Slot $i$ keeps the fitter of parent $i$ and offspring $i$; a tie keeps the offspring, so neutral
    changes can drift. Because no slot ever gets worse, **the best gait is never lost** — the paper's
    "the best performing chromosome is always kept" comes for free.

    Diversity is the mean share of genes that differ between two LUTs of the population: about
    $1 - 1/20 = 0.95$ for a random population, 0 when all LUTs are identical.
    """),
    code("""
    parent_fitness = np.array([40.0, 55.0, 60.0])
    child_fitness = np.array([42.0, 50.0, 60.0])
    trio = random_population(np.random.default_rng(2), 3)
    _, kept, won = pair_tournament(trio, parent_fitness, trio, child_fitness)
    print(pd.DataFrame({"parent": parent_fitness, "offspring": child_fitness, "kept": kept, "offspring won": won}))

    random_pop = random_population(np.random.default_rng(3), 100)
    clones = np.repeat(random_pop[:1], 100, axis=0)
    print(f"diversity of a random population: {gene_diversity(random_pop):.3f}, of 100 clones: {gene_diversity(clones):.3f}")
    """),
    md(r"""
    ## 5. An evolution, stepped by hand

    `GeneticAlgorithm` never owns the loop: `init()` gives generation 0, `step(state)` one more
    generation, each a frozen `GAState`. The fitness is the paper's final strategy (Lesson 3).
    """),
    code("""
    strategy = get_strategy("paper")

    def evaluate(states):                # (B, 18, 9) LUTs -> (B,) fitness, higher is better
        return strategy(hexlab.evaluate_gaits(robot, states)).total

    ga = GeneticAlgorithm(GAConfig(generations=GENERATIONS), evaluate, seed=SEED)
    state = ga.init()
    for _ in range(5):
        state = ga.step(state)
    pd.DataFrame(state.history).round(3)
    """),
    md("Press **Step** to run more generations and watch the curves grow (best solid, mean dashed):"),
    code("""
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
    display(widgets.VBox([widgets.HBox([n_steps, button, status]), curve]))
    """),
    md(r"""
    ## 6. Figure 6 — fitness across several GA runs

    `ga.run()` yields one state per generation until a stop criterion holds (here: the generation
    budget). Each seed gives an independent run.
    """),
    code("""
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
    """),
    md("The best gait of the best run, as a LUT and walking:"),
    code("""
    champion_name = max(runs, key=lambda n: runs[n].best_fitness)
    champion = hexlab.Gait(runs[champion_name].best_lut, name=f"best of {champion_name}")
    viz.lut_figure(champion.states, title=champion.name).show()
    walk = hexlab.simulate(robot, champion, cycles=3).trajectory
    viz.display_html(viz.walk_html(walk.points, walk.support, fps=20))
    """),
    md("## Exercises"),
    *exercise("Exercise 1 — elitism for free", """
    Check for every run of section 6 that the best, the mean *and the worst* fitness never decrease
    from one generation to the next. Explain from the pair tournament why all three must hold, even
    though the population is shuffled.
    """),
    solution("""
    for name, h in histories.items():
        print(name, {col: bool((np.diff(h[col]) >= -1e-9).all()) for col in ("best", "mean", "worst")})
    # Slot i keeps max(parent i, offspring i) >= parent i: every individual's slot value is monotone, and
    # shuffling only reorders the slots, so any order statistic (best, worst) and the mean are monotone too.
    # Why the tolerance? The mean is a floating-point sum: after a shuffle the same values summed in another
    # order can come out 1e-14 smaller. Try `np.diff(h["mean"]).min()` with a strict `>= 0`.
    """),
    *exercise("Exercise 2 — evolution without mutation", """
    Run the GA with `GAConfig(mutants=0)` and the same seed and budget as `seed 0`, and compare the
    best fitness and the diversity curves. What does crossover alone do to the population?
    """),
    solution("""
    no_mut = GeneticAlgorithm(GAConfig(generations=GENERATIONS, mutants=0), evaluate, seed=0)
    for final_nm in no_mut.run():
        pass
    compare = {"paper GA": histories["seed 0"], "no mutation": pd.DataFrame(final_nm.history)}
    viz.fitness_figure(compare, title="With and without mutation").show()
    print({k: round(float(v["diversity"].iloc[-1]), 3) for k, v in compare.items()})
    # Crossover only recombines genes already present, and the tournament removes losers:
    # diversity falls faster and alleles, once lost, never come back.
    """),
    *exercise("Exercise 3 — how long is a crossover segment?", r"""
    Draw crossovers for a population of 10 000 random LUTs and compute the mean segment length
    $b - a$. Compare with the theory for two distinct cut points uniform on $0 \ldots N$,
    $E|a - b| = (N + 2)/3$ with $N = 162$. What share of offspring receive more than half a LUT?
    """),
    solution("""
    big = random_population(np.random.default_rng(0), 10_000)
    _, _, a, b = two_point_crossover(big, np.random.default_rng(1))
    length = b - a
    print(f"mean segment {length.mean():.2f} genes, theory {(162 + 2) / 3:.2f}; "
          f"share longer than 81 genes: {(length > 81).mean():.1%}")
    px.histogram(x=length, nbins=54, labels={"x": "segment length (genes)"}).show()
    """),
]

# ============================================================================ 05
NOTEBOOKS["05_ablation_study.ipynb"] = [
    md(r"""
    # Lesson 5 — An ablation study

    *Does the paper's final fitness strategy really give straighter, more efficient gaits — and do
    mutation and crossover both matter?*

    One GA run proves little: the paper reports a single best gait (61.06 %) and notes that other
    runs "formed larger arcs". Here we run **several seeds per variant**, collect the outcome of each
    run in a pandas table, look at the distributions, and compare variants with non-parametric tests
    and effect sizes.

    | variant | fitness strategy | GA change |
    |---|---|---|
    | `paper` | paper (eqs. 16–20) | none (the paper's GA) |
    | `distance`, `target`, `bounded` | the paper's earlier strategies | none |
    | `paper, no mutation` | paper | `mutants = 0` |
    | `paper, no crossover` | paper | `crossover_rate = 0` |

    **Outcome metrics** are measured on each run's best gait, the same way for every variant (not
    the strategy's own fitness, which is on a different scale for each strategy): its `paper` score,
    its position after 100 cycles, the turn per cycle, the steps per cycle and the height wobble.
    """),
    code("""
    SEEDS = 5           # runs per variant (seeds 0 .. SEEDS-1)
    GENERATIONS = 200   # generations per run (the paper: 684 for its best gait)
    POPULATION = 100
    """, "parameters"),
    code("""
    import time
    import numpy as np
    import pandas as pd
    import plotly.express as px
    import ipywidgets as widgets
    from IPython.display import display
    from scipy import stats

    import hexlab
    from hexlab import viz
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
    """),
    md(r"""
    ## 1. Running the study

    Seeds are shared across variants. hexlab's GA draws its initial population and every operator's
    random numbers from streams that depend on the seed only, never on fitness values, so run
    `seed = 3` of `paper` and of `distance` start from the **same population** and differ only by the
    variant. That makes the runs *paired* by seed. (For long studies, save each run with
    `hexlab.runs` so that it can be inspected and resumed later.)
    """),
    code("""
    def outcome(lut):
        \"\"\"Outcome metrics of one best gait, identical for every variant.\"\"\"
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
    """),
    md("## 2. The summary table: median and interquartile range per variant"),
    code("""
    METRICS = ["paper score", "target F (bounded)", "x after 100 (mm)", "|turn| (deg/cycle)", "steps", "height std (mm)"]
    iqr = lambda v: v.quantile(0.75) - v.quantile(0.25)
    iqr.__name__ = "IQR"
    table = results.groupby("variant", sort=False)[METRICS].agg(["median", iqr])
    table.round(2)
    """),
    md("## 3. Distributions — pick a metric"),
    code("""
    def show_metric(metric="paper score"):
        px.box(results, x="variant", y=metric, points="all", hover_data=["seed"],
               title=f"{metric}: one point per run").show()

    widgets.interact(show_metric, metric=widgets.Dropdown(options=METRICS, value="paper score"));
    """),
    md(r"""
    The fitness curves of the three variants that share the `paper` strategy are directly comparable
    (the other strategies score on other scales): median best fitness over the seeds, per generation.
    """),
    code("""
    same_scale = curves[curves["variant"].str.startswith("paper")]
    median_curves = same_scale.groupby(["variant", "generation"], sort=False)[["best", "diversity"]].median().reset_index()
    px.line(median_curves, x="generation", y="best", color="variant",
            title="Median best paper fitness over the seeds").show()
    px.line(median_curves, x="generation", y="diversity", color="variant", title="Median gene diversity").show()
    """),
    md(r"""
    And the 100-cycle paths of every run's best gait, per variant (boundaries at $x = \pm 300$ mm):
    """),
    code("""
    variant_w = widgets.Dropdown(options=list(VARIANTS), value="paper", description="variant")

    def show_paths(variant):
        paths = {f"seed {seed}": best_paths[variant, seed] for seed in range(SEEDS)}
        viz.path_figure(paths, title=f"{variant}: eq. 16 path of each run's best gait").show()

    widgets.interact(show_paths, variant=variant_w);
    """),
    md(r"""
    ## 4. Statistical comparison

    With a handful of runs per variant and skewed, bounded metrics, use rank-based tests:

    * **Wilcoxon signed-rank** on the per-seed differences (the paired design of section 1);
    * **Mann–Whitney U** if you ignore the pairing (two independent samples);
    * the **Vargha–Delaney $A_{12}$** effect size: the probability that a run of variant A scores
      higher than a run of variant B, ties counted half,
      $$A_{12} = P(X_A > X_B) + \tfrac12 P(X_A = X_B) = \frac{U_A}{n_A n_B}.$$
      $A_{12} = 0.5$ means no difference; Vargha & Delaney call $|A_{12} - 0.5| \ge 0.06, 0.14, 0.21$
      small, medium and large.

    We compare `paper` against every other variant (five tests per metric), so the p-values are
    Holm-corrected. With $n$ seeds the smallest two-sided Wilcoxon p-value possible is $2/2^n$ —
    0.0625 for 5 seeds: **a paired test cannot reach 0.05 with fewer than 6 seeds**, and after the
    Holm correction it needs more (Exercise 2). Look at the effect sizes, not only at the p-values.
    """),
    code("""
    def a12(x, y):
        \"\"\"Vargha-Delaney A: probability that a value of x exceeds one of y (ties count 1/2).\"\"\"
        x, y = np.asarray(x, float)[:, None], np.asarray(y, float)[None, :]
        return float((x > y).mean() + 0.5 * (x == y).mean())

    def magnitude(a):
        d = abs(a - 0.5)
        return "negligible" if d < 0.06 else "small" if d < 0.14 else "medium" if d < 0.21 else "large"

    def holm(p):
        \"\"\"Holm-Bonferroni adjusted p-values.\"\"\"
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
        \"\"\"`reference` against every other group on `metric`, paired by seed.\"\"\"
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
    """),
    md(r"""
    Read each row as: "a run with the `paper` variant has probability $A_{12}$ of beating a run with
    the other variant on this metric". For metrics where *smaller is better* (turn, steps, wobble),
    an $A_{12}$ **below** 0.5 favours `paper`. Pick another metric:
    """),
    code("""
    widgets.interact(lambda metric: display(compare(metric)),
                     metric=widgets.Dropdown(options=METRICS, value="steps"));
    """),
    md("""
    ## 5. What to conclude — and what not

    * A variant "wins" only on the metric you chose before running the study; decide it first.
    * Report medians, spreads and effect sizes with the tests, and the number of seeds.
    * A non-significant result with few seeds is *absence of evidence*, not evidence of absence.
    * The `paper score` of gaits evolved under `paper` is the quantity that variant optimised: of
      course it wins there. The fairer questions are the other columns — turn, drift, steps.

    The best gait of the whole study, in 3-D:
    """),
    code("""
    best_row = results.loc[results["paper score"].idxmax()]
    print(f"best paper score {best_row['paper score']:.2f} % from variant {best_row['variant']!r}, seed {best_row['seed']}")
    best_lut = best_luts[best_row["variant"], best_row["seed"]]
    walk = hexlab.simulate(robot, hexlab.Gait(best_lut), cycles=3).trajectory
    viz.display_html(viz.walk_html(walk.points, walk.support, fps=20))
    """),
    md(r"""
    ## 6. A bigger sample: the study committed with hexlab

    The repository ships a study run with `hexlab sweep` (module `hexlab.study`): the four
    strategies × 10 seeds × 700 generations, the paper's budget. `read_study` loads its tables; each
    row is one run, with the behaviour of its best gait and its score under every strategy. With 10
    paired seeds the Wilcoxon test can reach small p-values. (docs/study.md discusses these results.)
    """),
    code("""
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
    """),
    md("## Exercises"),
    *exercise("Exercise 1 — A12 and U", """
    For `x = [1, 2, 3, 4]` and `y = [2, 2, 5]` compute $A_{12}$ by hand (count the pairs), check it
    with `a12`, check that `a12(x, y) == 1 - a12(y, x)`, and that it equals
    `stats.mannwhitneyu(x, y).statistic / (len(x) * len(y))`.
    """),
    solution("""
    x, y = [1, 2, 3, 4], [2, 2, 5]
    # pairs x > y: 3>2, 3>2, 4>2, 4>2 -> 4; ties: 2=2 twice -> 2 * 0.5 = 1; (4 + 1) / 12
    print(a12(x, y), 5 / 12, 1 - a12(y, x), stats.mannwhitneyu(x, y).statistic / (len(x) * len(y)))
    """),
    *exercise("Exercise 2 — how many seeds do you need?", """
    The most extreme paired outcome is "variant A beats B on every seed". Compute the two-sided
    Wilcoxon signed-rank p-value of that outcome for n = 2, ..., 10 seeds (use differences
    `1, 2, ..., n`) and the Mann–Whitney p-value when all n runs of A beat all n runs of B. From how
    many seeds can each test reach p < 0.05 — and after a Holm correction over five comparisons?
    """),
    solution("""
    rows = []
    for n in range(2, 11):
        w = stats.wilcoxon(np.arange(1, n + 1)).pvalue
        u = stats.mannwhitneyu(np.arange(n) + n, np.arange(n), alternative="two-sided", method="exact").pvalue
        rows.append({"seeds": n, "Wilcoxon p": w, "Mann-Whitney p": u, "Wilcoxon x5 (Holm worst case)": min(1, 5 * w)})
    pd.DataFrame(rows).set_index("seeds").round(4)
    """),
    *exercise("Exercise 3 — a variant of your own", """
    Add a variant `"paper, population 50"` that halves the population and doubles the generations
    (the same number of fitness evaluations), run it for the same seeds, append it to `results`, and
    compare it with `paper` using `compare`. Is a smaller population better for a fixed budget?
    """),
    solution("""
    half = GAConfig(population_size=max(POPULATION // 2, 2), generations=2 * GENERATIONS)
    VARIANTS["paper, population 50"] = ("paper", half)
    paper_strategy = get_strategy("paper")
    extra = []
    for seed in range(SEEDS):
        ga = GeneticAlgorithm(half, lambda s: paper_strategy(hexlab.evaluate_gaits(robot, s)).total, seed=seed)
        for state in ga.run():
            pass
        extra.append({"variant": "paper, population 50", "seed": seed, "own fitness": state.best_fitness,
                      "best generation": state.best_generation, **outcome(state.best_lut)})
    results = pd.concat([results, pd.DataFrame(extra)], ignore_index=True)
    compare("paper score").loc[["paper vs paper, population 50"]]
    """),
]



def build(out_dir: Path = HERE) -> dict[str, str]:
    """Write every notebook into ``out_dir``; return name -> JSON text."""
    texts = render()
    for name, text in texts.items():
        (out_dir / name).write_text(text, encoding="utf-8")
    return texts


def render() -> dict[str, str]:
    """name -> the JSON text :func:`build` would write (for the drift test)."""
    texts = {}
    for name, cells in NOTEBOOKS.items():
        nb = notebook(cells)
        nbformat.validate(nb)
        texts[name] = nbformat.writes(nb) + "\n"
    return texts


if __name__ == "__main__":
    for name in build(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE):
        print("wrote", name)
