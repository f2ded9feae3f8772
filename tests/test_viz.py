"""Tests of hexlab.viz: the server-less meshcat pages and the plotly figure builders.

No browser here: the scene tests decode the command payload embedded in the page
(msgpack, as meshcat's viewer will) and check what it would draw.
"""

from __future__ import annotations

import base64
import re

import numpy as np
import pandas as pd
import pytest
import umsgpack

from hexlab.errors import InvalidInputError
from hexlab.viz import (display_html, fitness_figure, lut_figure, motion_figure, path_figure, pose_html,
                        support_figure, walk_html)
from hexlab.viz import scene

LEGS = scene.LEG_NAMES
LINKS = scene.LINK_NAMES


def synthetic_pose(t=0.0, tilt_deg=0.0):
    """A readable hexapod pose: legs radial at 60 deg spacing, body 100 mm up, feet on z = 0.

    ``t`` walks the body 2 mm ahead per increment and lifts one tripod; ``tilt_deg`` rolls
    the whole robot about the y axis (to exercise the rotations).
    """
    ang = np.radians([60, 0, -60, 120, 180, 240])  # FR, MR, RR, FL, ML, RL, CCW from +x
    u = np.stack([np.cos(ang), np.sin(ang), np.zeros(6)], 1)
    pelvis = np.array([0.0, 2.0 * t, 100.0]) + 138 * u
    hip = pelvis + 30 * u
    knee = hip + 60 * u + [0, 0, 20]
    foot = knee + 20 * u - [0, 0, 120]
    lift = np.where(np.arange(6) % 2 == (int(t) // 10) % 2, 15 * np.sin(np.pi * (t % 10) / 10), 0.0)
    pts = np.stack([pelvis, hip, knee, foot + lift[:, None] * [0, 0, 1]], 1)
    c, s = np.cos(np.radians(tilt_deg)), np.sin(np.radians(tilt_deg))
    return pts @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]).T


def synthetic_walk(n):
    points = np.stack([synthetic_pose(t) for t in range(n)])
    support = np.stack([np.arange(6) % 2 != (t // 10) % 2 for t in range(n)])
    return points, support


def decode(html):
    """The meshcat commands embedded in a page, as dicts."""
    block = re.search(r"var hexlabCommands = \[(.*?)\];", html, re.S).group(1)
    return [umsgpack.unpackb(base64.b64decode(s)) for s in re.findall(r'"([A-Za-z0-9+/=]+)"', block)]


def objects(cmds):
    return {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}


def transforms(cmds):
    return {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}


def colour(obj):
    return obj["materials"][0]["color"]


def f32(ext):
    return np.frombuffer(ext.data, dtype="<f4")


# ----------------------------------------------------------------------------- scene
def test_pose_page_is_self_contained():
    html = pose_html(synthetic_pose(), np.ones(6, bool))
    assert html.lstrip().startswith("<!DOCTYPE html>") and html.rstrip().endswith("</html>")
    assert scene._meshcat_js() in html  # meshcat's bundle, inlined
    assert not re.search(r"<script[^>]*\bsrc=|<link\b|<iframe\b|@import", html, re.I)
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", html))
    assert urls <= set(scene._ALLOWED_URLS), urls


@pytest.mark.parametrize("support", [[1, 0, 1, 0, 1, 0], [1, 1, 1, 1, 1, 1], [0, 1, 1, 0, 0, 1], [0] * 6])
def test_pose_scene_has_the_robot_and_magenta_supporting_feet(support):
    support = np.array(support, bool)
    cmds = decode(pose_html(synthetic_pose(), support))
    objs = objects(cmds)
    links = [p for p in objs if re.fullmatch(r"/meshcat/hexlab/legs/\w\w/(pelvis|femur|tibia)", p)]
    assert len(links) == 18
    for leg in LEGS:
        for link, want in zip(LINKS, scene.LINK_COLORS):
            assert colour(objs[f"/meshcat/hexlab/legs/{leg}/{link}"]) == want
    feet = {p: o for p, o in objs.items() if "/foot/" in p}
    assert len(feet) == 6
    magenta = sorted(p.split("/")[4] for p, o in feet.items() if colour(o) == scene.SUPPORT_COLOR)
    assert magenta == sorted(np.array(LEGS)[support])
    assert objs["/meshcat/hexlab/body/disc"]["geometries"][0]["type"] == "CylinderGeometry"
    props = {(c["path"], c["property"]): c["value"] for c in cmds if c["type"] == "set_property"}
    assert props[("/Grid", "visible")] is False
    eye = np.array(props[("/Cameras/default/rotated/<object>", "position")])
    assert eye[1] > 0.3 and np.linalg.norm(eye) < 5  # above the ground, metres not millimetres


@pytest.mark.parametrize("tilt", [0.0, 17.0, 180.0])
def test_link_transforms_reproduce_the_points(tilt):
    points = synthetic_pose(3.0, tilt_deg=tilt)
    points[4, 3] = points[4, 2] - [0, 50.0, 0]  # a link pointing along -y (the degenerate rotation)
    cmds = decode(pose_html(points, np.zeros(6, bool)))
    objs, mats = objects(cmds), transforms(cmds)
    shift = mats["/meshcat/hexlab"]
    for i, leg in enumerate(LEGS):
        for j, link in enumerate(LINKS):
            path = f"/meshcat/hexlab/legs/{leg}/{link}"
            half = objs[path]["geometries"][0]["height"] / 2
            ends = shift @ mats[path] @ np.array([[0, -half, 0, 1], [0, half, 0, 1]]).T
            want = points[i, j:j + 2] * 1e-3 + np.r_[shift[:2, 3], 0]
            np.testing.assert_allclose(ends[:3].T, want, atol=1e-9)
    body = mats["/meshcat/hexlab/body"]
    np.testing.assert_allclose(body[:3, :3] @ body[:3, :3].T, np.eye(3), atol=1e-9)
    assert body[:3, 2] @ [0, 0, 1] >= 0  # the disc's normal points up
    np.testing.assert_allclose(body[:3, 3], points[:, 0].mean(0) * 1e-3, atol=1e-12)


def test_quaternion_round_trip_includes_half_turns():
    rng = np.random.default_rng(7)
    q = rng.normal(size=(500, 4))
    q = np.r_[q, [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [1, 1, 0, 0]]]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    r = scene._matrix_from_quat(q)
    np.testing.assert_allclose(scene._matrix_from_quat(scene._quat_from_matrix(r)), r, atol=1e-12)


def test_walk_page_animates_every_rigid_object_and_the_support():
    points, support = synthetic_walk(120)
    html = walk_html(points, support, fps=25)
    assert not re.search(r"<script[^>]*\bsrc=", html, re.I)
    cmds = decode(html)
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    assert anim["options"] == {"play": True, "repetitions": float("inf")}
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert len(clips) == 1 + 18 + 6 + 12 + 5  # body, links, feet, foot spheres, overlay (triangle, centre of mass)
    assert all(c["fps"] == 25 for c in clips.values())
    objs = objects(cmds)
    assert sum(colour(o) == scene.SUPPORT_COLOR for p, o in objs.items() if "/foot/" in p) == 6
    frames = np.arange(120)
    for i, leg in enumerate(LEGS):
        (vis,) = clips[f"/meshcat/hexlab/legs/{leg}/foot/support"]["tracks"]
        times, values = f32(vis["times"]), np.array(vis["values"])
        held = values[np.searchsorted(times, frames, side="right") - 1]  # discrete track: hold the last key
        np.testing.assert_array_equal(held, support[:, i])
        (pos,) = clips[f"/meshcat/hexlab/legs/{leg}/foot"]["tracks"]
        assert pos["name"] == ".position" and pos["type"] == "vector3"
        t, v = f32(pos["times"]), f32(pos["values"]).reshape(-1, 3)
        rebuilt = np.stack([np.interp(frames, t, v[:, k]) for k in range(3)], 1)
        np.testing.assert_allclose(rebuilt, points[:, i, 3] * 1e-3, atol=1e-6)
    pelvis = clips["/meshcat/hexlab/legs/FR/pelvis"]["tracks"]
    assert [tr["name"] for tr in pelvis] == [".position", ".quaternion"]  # rigid links: no scale track


def test_walk_draws_the_given_support_triangle_also_with_four_feet_down():
    points, _ = synthetic_walk(40)
    support = np.zeros((40, 6), bool)
    support[:, :4] = True  # four feet down: no triangle can be read off the support alone
    triangles = np.tile([0, 1, 3], (40, 1))

    def edge_lengths(html):
        (anim,) = [c for c in decode(html) if c["type"] == "set_animation"]
        clips = {a["path"]: a["clip"] for a in anim["animations"]}
        (scale,) = [t for t in clips["/meshcat/hexlab/overlay/edge0"]["tracks"] if t["name"] == ".scale"]
        return f32(scale["values"]).reshape(-1, 3)[:, 1]

    assert np.all(edge_lengths(walk_html(points, support)) < 1e-5)  # none drawn
    drawn = edge_lengths(walk_html(points, support, triangles_t=triangles))
    expected = np.linalg.norm(points[:, 1, 3] - points[:, 0, 3], axis=-1) * 1e-3  # edge FR -> MR, metres
    np.testing.assert_allclose(drawn[:len(expected)], expected, rtol=1e-5)
    with pytest.raises(InvalidInputError, match="triangles"):
        walk_html(points, support, triangles_t=triangles[:5])


def test_walk_prunes_keys_inside_constant_runs_only():
    points, support = synthetic_walk(120)
    points[:60] = points[0]  # stands still, then walks
    (anim,) = [c for c in decode(walk_html(points, support)) if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    (pos, _) = clips["/meshcat/hexlab/body"]["tracks"]
    t, v = f32(pos["times"]), f32(pos["values"]).reshape(-1, 3)
    assert len(t) == 120 - 58  # frames 1..58 dropped: 0 and 59 bound the still run
    rebuilt = np.stack([np.interp(np.arange(120), t, v[:, k]) for k in range(3)], 1)
    np.testing.assert_allclose(rebuilt, points[:, :, 0].mean(1) * 1e-3, atol=1e-6)


def test_walk_subsamples_long_trajectories_and_keeps_the_clock():
    points, support = synthetic_walk(2500)
    html = walk_html(points, support, max_frames=500)
    (anim,) = [c for c in decode(html) if c["type"] == "set_animation"]
    times = f32({a["path"]: a["clip"] for a in anim["animations"]}["/meshcat/hexlab/body"]["tracks"][0]["times"])
    assert times[0] == 0 and times[-1] == 2499 and len(times) <= 501
    assert len(html) < 2_000_000


def test_walk_page_size_for_200_increments():
    html = walk_html(*synthetic_walk(200))
    assert len(html) - len(scene._meshcat_js()) < 400_000


def test_display_html_wraps_in_an_escaped_iframe():
    html = pose_html(synthetic_pose(), np.ones(6, bool))
    shown = display_html(html, height_px=300)._repr_html_()
    assert shown.startswith("<div") and "<iframe srcdoc=" in shown and "height: 304px" in shown
    assert '"' not in shown.split('srcdoc="', 1)[1].split('" style=')[0]


@pytest.mark.parametrize("call, name", [
    (lambda: pose_html(np.zeros((6, 3, 3)), np.ones(6, bool)), "points"),
    (lambda: pose_html(np.full((6, 4, 3), np.nan), np.ones(6, bool)), "points"),
    (lambda: pose_html(synthetic_pose(), np.ones(5, bool)), "support"),
    (lambda: pose_html(synthetic_pose(), np.full(6, 0.5)), "support"),
    (lambda: walk_html(synthetic_pose()[None], np.ones((2, 6), bool)), "support_t"),
    (lambda: walk_html(synthetic_pose(), np.ones(6, bool)), "points_t"),
    (lambda: walk_html(synthetic_pose()[None], np.ones((1, 6), bool), fps=0), "fps"),
])
def test_scene_rejects_bad_input_naming_the_argument(call, name):
    with pytest.raises(InvalidInputError, match=rf"^{name}: expected"):
        call()


def test_shape_message_gives_expected_and_actual():
    with pytest.raises(InvalidInputError, match=r"expected shape \(6, 4, 3\), got \(6, 3, 3\)"):
        pose_html(np.zeros((6, 3, 3)), np.ones(6, bool))


# ----------------------------------------------------------------------------- figures
def test_motion_figure_rows_and_cycle_lines():
    n = 50
    inc = np.arange(n)
    fig = motion_figure(inc, np.zeros(n), inc * 2.0, np.zeros(n), np.full(n, 110.0), cycle_starts=[0, 20, 40])
    assert [t.name for t in fig.data] == ["x (right)", "y (ahead)", "heading", "height"]
    assert {t.yaxis for t in fig.data} == {"y", "y2", "y3"}
    vlines = [s for s in fig.layout.shapes if s.x0 == s.x1]
    assert len(vlines) == 3 * 3  # one per cycle start on each of the 3 rows
    assert fig.layout.yaxis3.title.text == "mm" and fig.layout.yaxis2.title.text == "deg"


def test_path_figure_boundaries_target_and_origin():
    paths = {"best": np.c_[np.zeros(5), np.arange(1, 6) * 100.0], "arc": np.c_[np.arange(5.0), np.arange(5.0)]}
    fig = path_figure(paths, boundary_mm=300.0)
    assert [t.name for t in fig.data] == ["best", "arc", "target"]
    assert (fig.data[0].x[0], fig.data[0].y[0]) == (0.0, 0.0) and len(fig.data[0].x) == 6
    assert (fig.data[2].x[0], fig.data[2].y[0]) == (0.0, 1000.0)
    bounds = sorted(s.x0 for s in fig.layout.shapes if s.line.dash == "dash")
    assert bounds == [-300.0, 300.0]
    assert fig.layout.yaxis.scaleanchor == "x" and fig.layout.yaxis.scaleratio == 1


def test_fitness_figure_styles_per_run():
    g = np.arange(10)
    curves = {"run 1": pd.DataFrame({"generation": g, "best": g * 2.0, "mean": g * 1.0, "std": np.ones(10)}),
              "run 2": {"generation": g, "best": g * 3.0}}
    fig = fitness_figure(curves)
    names = [t.name for t in fig.data]
    assert names == ["run 1 mean ± 1 std", "run 1 best", "run 1 mean", "run 2 best"]
    assert fig.data[0].showlegend is not False  # the band is named in the legend
    assert fig.data[1].line.dash is None and fig.data[2].line.dash == "dash"
    assert fig.data[1].line.color == fig.data[2].line.color != fig.data[3].line.color
    with pytest.raises(InvalidInputError, match="run 3"):
        fitness_figure({"run 3": {"generation": g}})


def test_lut_figure_labels_and_values():
    states = np.arange(18 * 9).reshape(18, 9) % 20
    fig = lut_figure(states)
    (hm,) = fig.data
    assert hm.y[0] == "FR pelvis" and hm.y[2] == "FR knee" and hm.y[3] == "MR pelvis" and hm.y[17] == "RL knee"
    assert list(hm.x) == list(range(1, 10))
    np.testing.assert_array_equal(np.array(hm.z), states)
    assert np.array(hm.customdata)[0, 0] == -45.0  # state 0 is -45 deg
    with pytest.raises(InvalidInputError, match="states"):
        lut_figure(np.full((18, 9), 20))


def test_support_figure_is_a_gait_diagram():
    _, support = synthetic_walk(40)
    (hm,) = support_figure(support).data
    assert list(hm.y) == list(LEGS)
    np.testing.assert_array_equal(np.array(hm.z), support.T.astype(int))


@pytest.mark.parametrize("call, name", [
    (lambda: motion_figure(np.arange(5), np.zeros(4), np.zeros(5), np.zeros(5), np.zeros(5)), "x_mm"),
    (lambda: motion_figure(np.arange(5), np.zeros(5), np.zeros(5), np.zeros((5, 1)), np.zeros(5)), "heading_deg"),
    (lambda: path_figure({"a": np.zeros((4, 3))}), "paths['a']"),
    (lambda: path_figure(np.zeros((4, 2))), "paths"),
    (lambda: fitness_figure({"a": {"generation": np.arange(3), "best": np.zeros(4)}}), "curves['a']['best']"),
    (lambda: lut_figure(np.zeros((9, 18), int)), "states"),
    (lambda: support_figure(np.ones((10, 5), bool)), "support_t"),
])
def test_figures_reject_bad_shapes_naming_the_argument(call, name):
    with pytest.raises(InvalidInputError, match="^" + re.escape(name) + ": expected"):
        call()


from hexlab.viz import physics_figure  # noqa: E402  (added with the physics cross-check)


def _physics_paths(n=30):
    inc = np.arange(n, dtype=float)
    return pd.DataFrame({"increment": inc, "target_position": np.arange(n) % 9,
                         "model_x_mm": np.zeros(n), "model_y_mm": inc * 3.0, "model_heading_deg": np.zeros(n),
                         "model_height_mm": np.full(n, 110.4), "physics_x_mm": inc * 0.1, "physics_y_mm": inc * 2.2,
                         "physics_heading_deg": -inc * 0.05, "physics_height_mm": np.full(n, 106.0),
                         "physics_tilt_deg": np.zeros(n)})


def test_physics_figure_overlays_model_and_physics():
    paths = _physics_paths()
    fig = physics_figure(paths, cycle_starts=[0, 10, 20], title="tripod")
    shown = [t for t in fig.data if t.showlegend is not False]
    assert [t.name for t in shown] == ["kinematic model", "MuJoCo"]
    model, physics = shown
    np.testing.assert_array_equal(model.y, paths["model_y_mm"])
    np.testing.assert_array_equal(physics.x, paths["physics_x_mm"])
    assert model.line.color != physics.line.color
    by_name = {t.name: t for t in fig.data}
    np.testing.assert_array_equal(by_name["MuJoCo heading"].y, paths["physics_heading_deg"])
    np.testing.assert_array_equal(by_name["kinematic model height"].x, paths["increment"])
    assert by_name["MuJoCo height"].line.color == physics.line.color  # one colour per source
    np.testing.assert_array_equal(by_name["MuJoCo start/end"].y, paths["physics_y_mm"].to_numpy()[[0, -1]])
    assert fig.layout.yaxis.scaleanchor == "x" and fig.layout.title.text == "tripod"
    assert len([s for s in fig.layout.shapes if s.x0 == s.x1]) == 3 * 2  # cycle lines on heading and height
    # A plain mapping of arrays works too, and without ``increment`` the x axis counts from 0.
    plain = {k: v.to_numpy() for k, v in paths.items() if k != "increment"}
    assert list(physics_figure(plain).data[2].x) == list(range(30))


def test_physics_figure_names_what_is_wrong():
    with pytest.raises(InvalidInputError, match="^paths: expected columns .*missing physics_y_mm"):
        physics_figure(_physics_paths().drop(columns="physics_y_mm"))
    bad = {k: v.to_numpy() for k, v in _physics_paths().items()}
    bad["physics_height_mm"] = bad["physics_height_mm"][:-1]
    with pytest.raises(InvalidInputError, match=r"^paths\['physics_height_mm'\]: expected shape \(30,\)"):
        physics_figure(bad)
    with pytest.raises(InvalidInputError, match="^paths: expected a DataFrame"):
        physics_figure(np.zeros((30, 8)))


def test_physics_figure_draws_compare_physics_output():
    pytest.importorskip("mujoco")
    import hexlab
    from hexlab.physics import compare_physics

    result = compare_physics(hexlab.default_robot(), hexlab.load_preset("tripod"), cycles=1)
    fig = physics_figure(result["paths"])
    assert len(fig.data[0].x) == result["increments"]
