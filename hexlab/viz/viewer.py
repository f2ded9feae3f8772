"""Data for a persistent 3-D viewer: the scene once, then only the transforms of each pose.

:func:`~hexlab.viz.scene.pose_html` makes a complete page per pose (meshcat's 0.85 MB
bundle inlined), which a browser must parse again for every pose. A viewer that
stays loaded (the app's Pose page, a notebook widget) instead needs two things,
both plain JSON-able data and independent of any front end:

* :func:`viewer_scene` -- the meshcat commands that build the scene once (the
  same objects, colours, grid and camera as ``pose_html``, with both foot spheres,
  supporting and free, so that a foot can switch by visibility), plus the paths of
  the objects a pose moves;
* :func:`pose_updates` / :func:`pose_update` -- per pose, one 4x4 transform per
  moving object and the six support flags; a few kB instead of 0.9 MB.

A front end applies an update with meshcat's own command handler, e.g. in JS::

    scene.paths.forEach((p, k) => viewer.handle_command(
        {type: "set_transform", path: scene.root + "/" + p, matrix: update.matrices[k]}));
    scene.feet.forEach(([on, off], i) => {
        viewer.handle_command({type: "set_property", path: scene.root + "/" + on,
                               property: "visible", value: update.support[i]});
        viewer.handle_command({type: "set_property", path: scene.root + "/" + off,
                               property: "visible", value: !update.support[i]}); });

Only object transforms change, so the camera stays where the user left it. The
ground grid and the scene's shift onto the orbit target come from the pose the
scene was built from (the *reference*); build it from a typical pose (e.g. the
neutral one) and keep it while the poses change.

Units: inputs in millimetres, everything sent to meshcat in metres.

=================  ==================  =========================================
key                shape / type        meaning
=================  ==================  =========================================
scene ``id``       str                 hash of the reference pose (same pose, same id)
scene ``root``     str                 meshcat path all object paths are under
scene ``commands`` list of str         msgpack + base64 meshcat commands, in order
scene ``camera``   list of str         the camera's commands: send on the first build only
scene ``paths``    list of 25 str      body, 18 links (leg-major), 6 feet
scene ``feet``     6 x [str, str]      supporting / free sphere of each foot
scene ``link_len`` (6, 3) m            link lengths the cylinders were built with
update ``scene``   str or None         id of the scene the matrices are scaled for
update ``matrices`` (25, 16) m         column-major 4x4 (three.js ``fromArray``)
update ``support`` (6,) bool           True: the foot supports the robot (magenta)
scene ``overlay``  list of 5 str       support triangle edges, centre-of-mass disc, plumb line
scene ``legend``   {"html", "css"}     the colour key to show over the viewer
update ``overlay`` (5, 16) m           their column-major 4x4 (an edge of length 0: no triangle)
=================  ==================  =========================================
"""

from __future__ import annotations

import hashlib
import os

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.viz.scene import (LEG_NAMES, LEGEND_CSS, LEGEND_HTML, LINK_NAMES, MAX_FRAMES, _build, _com_matrix,
                              _matrix_from_quat, _points, _Recorder, _scaled, _set_camera, _support, overlay_frames, pack,
                              rigid_frames, scene_commands, triangles_from_support, walk_frames)

#: meshcat path of the scene's root node (``/meshcat`` + the ``hexlab`` node of the scene).
SCENE_ROOT = "/meshcat/hexlab"
#: Paths (under SCENE_ROOT) of the objects a pose moves, in the order of ``matrices``.
OBJECT_PATHS = ("body", *(f"legs/{leg}/{link}" for leg in LEG_NAMES for link in LINK_NAMES),
                *(f"legs/{leg}/foot" for leg in LEG_NAMES))
#: Paths of the overlay objects (support triangle, centre of mass), in the order of ``overlay``.
OVERLAY_PATHS = ("overlay/edge0", "overlay/edge1", "overlay/edge2", "overlay/com", "overlay/drop")
FOOT_SPHERES = tuple((f"legs/{leg}/foot/support", f"legs/{leg}/foot/free") for leg in LEG_NAMES)
_DECIMALS = 6  # metres: 1 micrometre
_SCENE_VERSION = b"hexlab-viewer-3"  # bump when the scene's drawing changes (3: leg labels)


def viewer_scene(points, support) -> dict:
    """The commands that build a persistent viewer's scene, for the reference pose ``points``.

    Args:
        points: ``(6, 4, 3)`` mm, the reference pose (sets the grid, the scene's shift
            onto the orbit target, the camera and the cylinders' lengths).
        support: ``(6,)`` bool, supporting feet of the reference pose.

    Returns:
        dict with ``id``, ``root``, ``commands``, ``camera``, ``paths``, ``feet`` and ``link_len``
        (see the module's table). JSON-able.
    """
    import meshcat

    points = _points("points", points, batched=False)
    support = _support("support", support, (6,))
    recorder = _Recorder()
    vis = meshcat.Visualizer(window=recorder)
    frames = rigid_frames(points[None])
    overlay = overlay_frames(frames, triangles_from_support(support[None]))
    _build(vis, frames, support[None], animated=True, overlay=overlay)  # both foot spheres, switched by visibility
    n_objects = len(recorder.commands)
    _set_camera(vis, frames)
    packed = pack(recorder.commands)
    commands, camera = packed[:n_objects], packed[n_objects:]
    # Named by its input: the same reference, the same id.
    key = np.round(points, 3).astype("<f8").tobytes() + support.astype("u1").tobytes() + _SCENE_VERSION
    digest = hashlib.sha1(key).hexdigest()[:16]
    return {"id": digest, "root": SCENE_ROOT, "commands": commands, "camera": camera, "paths": list(OBJECT_PATHS),
            "feet": [list(f) for f in FOOT_SPHERES], "overlay": list(OVERLAY_PATHS),
            "legend": {"html": LEGEND_HTML, "css": LEGEND_CSS}, "link_len": frames["link_len"][0].round(_DECIMALS).tolist()}


def walk_scene(points_t, support_t, *, triangles_t=None, fps=30, max_frames=MAX_FRAMES) -> dict:
    """A walk for a persistent viewer: :func:`~hexlab.viz.scene.walk_html`'s scene and animation, without the page.

    The viewer loads meshcat's bundle once; a new walk then costs only its commands (about a
    sixth of a page for a few cycles), and the same walk gives the same dict (so it is not sent again).

    Args:
        points_t, support_t, triangles_t, fps, max_frames: as :func:`~hexlab.viz.scene.walk_html`'s.

    Returns:
        ``{"id", "root", "commands", "camera", "legend"}``: ``commands`` build the scene and start its
        animation (send them after deleting ``root``); ``camera`` places the camera (first build only);
        ``id`` is a hash of the commands. JSON-able.
    """
    points, support, triangles, timing = walk_frames(points_t, support_t, triangles_t, fps, max_frames)
    objects, camera, animation = scene_commands(points, support, timing, triangles)
    commands, camera = pack(objects + animation), pack(camera)
    digest = hashlib.sha1("".join(commands).encode("ascii") + _SCENE_VERSION).hexdigest()[:16]
    return {"id": digest, "root": SCENE_ROOT, "commands": commands, "camera": camera,
            "legend": {"html": LEGEND_HTML, "css": LEGEND_CSS}}


def trajectory_scene(trajectory, **options) -> dict:
    """:func:`walk_scene` of a :class:`hexlab.Trajectory` (its points, support and chosen triangles)."""
    return walk_scene(trajectory.points, trajectory.support, triangles_t=trajectory.triangle, **options)


def viewer_bundle_path() -> str:
    """Path of the installed meshcat's viewer bundle (``viewer/dist/main.min.js``, ~0.85 MB).

    A persistent viewer page loads it once (same origin, never from a URL) and creates
    ``new MeshCat.Viewer(element)``.
    """
    import meshcat

    return os.path.join(meshcat.viewer_assets_path(), "dist", "main.min.js")


def pose_updates(points_t, support_t, *, scene=None, triangles=None) -> list[dict]:
    """Per-pose updates for a viewer built by :func:`viewer_scene`, batched over poses.

    Args:
        points_t: ``(T, 6, 4, 3)`` mm, pelvis/hip/knee/foot of legs FR, MR, RR, FL, ML, RL.
        support_t: ``(T, 6)`` bool, supporting feet.
        scene: the :func:`viewer_scene` dict the updates are for; its link lengths scale
            each link cylinder along its axis when a pose's link is longer or shorter.
            ``None``: no scaling (the links keep the reference lengths, as for one robot).
        triangles: ``(T, 3)`` int, each pose's support triangle (``StaticPose.triangle``);
            default: the supporting feet where exactly three.

    Returns:
        ``T`` dicts ``{"scene": id or None, "matrices": (25, 16) list, "support": (6,) list,
        "overlay": (5, 16) list}``; matrices are column-major 4x4 in metres for the objects of
        ``OBJECT_PATHS`` and ``OVERLAY_PATHS``.
    """
    points_t = _points("points_t", points_t, batched=True)
    support_t = _support("support_t", support_t, (points_t.shape[0], 6))
    n = points_t.shape[0]
    if n == 0:
        return []
    frames = rigid_frames(points_t)
    scale = np.ones((n, 6, 3))
    if scene is not None:
        ref = np.asarray(scene.get("link_len") if isinstance(scene, dict) else None, dtype=float)
        if ref.shape != (6, 3):
            raise InvalidInputError(f"scene: expected a viewer_scene() dict with link_len of shape (6, 3), got {ref.shape}")
        scale = frames["link_len"] / np.maximum(ref, 1e-4)

    m = np.zeros((n, len(OBJECT_PATHS), 4, 4))
    m[..., 3, 3] = 1.0
    m[:, 0, :3, :3] = _matrix_from_quat(frames["body_quat"])
    m[:, 0, :3, 3] = frames["body_pos"]
    links = m[:, 1:19].reshape(n, 6, 3, 4, 4)
    links[..., :3, :3] = _matrix_from_quat(frames["link_quat"])
    links[..., :3, 1] *= scale[..., None]  # the cylinder's axis is its local +y
    links[..., :3, 3] = frames["link_pos"]
    m[:, 1:19] = links.reshape(n, 18, 4, 4)
    m[:, 19:, :3, :3] = np.eye(3)
    m[:, 19:, :3, 3] = frames["foot_pos"]
    flat = np.swapaxes(m, -1, -2).reshape(n, len(OBJECT_PATHS), 16).round(_DECIMALS) + 0.0  # column-major; no -0.0
    over = overlay_frames(frames, triangles_from_support(support_t, triangles))
    extra = np.stack([np.stack([*(_scaled(over["edge_pos"][t, k], over["edge_quat"][t, k], over["edge_len"][t, k])
                                  for k in range(3)), _com_matrix(over["com_pos"][t]),
                                _scaled(over["drop_pos"][t], over["drop_quat"][t], over["drop_len"][t])])
                      for t in range(n)])
    extra = np.swapaxes(extra, -1, -2).reshape(n, len(OVERLAY_PATHS), 16).round(_DECIMALS) + 0.0
    scene_id = scene["id"] if scene is not None else None
    return [{"scene": scene_id, "matrices": flat[t].tolist(), "support": support_t[t].tolist(),
             "overlay": extra[t].tolist()} for t in range(n)]


def pose_update(points, support, *, scene=None, triangle=None) -> dict:
    """One pose's update (the batch of one of :func:`pose_updates`).

    Args:
        points: ``(6, 4, 3)`` mm.
        support: ``(6,)`` bool.
        scene: as in :func:`pose_updates`.
        triangle: ``(3,)`` int, the support triangle (default as in :func:`pose_updates`).

    Returns:
        ``{"scene": id or None, "matrices": (25, 16) list, "support": (6,) list}``.
    """
    points = _points("points", points, batched=False)
    support = _support("support", support, (6,))
    tri = None if triangle is None else np.asarray(triangle)[None]
    return pose_updates(points[None], support[None], scene=scene, triangles=tri)[0]

