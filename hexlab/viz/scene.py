"""3-D scenes of the hexapod as self-contained meshcat HTML pages, without a server.

meshcat's ``Visualizer()`` starts a zmq/web server listening on all interfaces.
hexlab never starts it: a :class:`_Recorder` window collects the commands that
``meshcat.Visualizer`` would send, and :func:`_page` packs them (msgpack, base64)
into one HTML document that inlines meshcat's own ``main.min.js`` from the
installed package, the way meshcat's server answers ``get_scene``. The page
fetches nothing: it works offline, in an ``<iframe srcdoc>``, in Streamlit and
in Jupyter.

Scene layout (world frame: ``x`` right, ``y`` ahead, ``z`` up, ground ``z = 0``)::

    /meshcat/hexlab               shifted so the scene's centre sits on the orbit target
      ground                      grid lines every GRID_STEP_MM on z = 0
      origin                      x/y/z triad at the world origin (red/green/blue)
      body                        rigid body frame: centre of the pelvis points
        disc, nose                the body disc and a marker at its front
        labels/<FR|...|RL>        each leg's name on the disc, beside its pelvis (black strokes)
      legs/<FR|MR|RR|FL|ML|RL>/
        pelvis, femur, tibia      one cylinder per link, each a rigid object
                                  (green, red, blue as in the paper's Figure 2)
        foot/support, foot/free   magenta sphere when the foot supports the robot
                                  (paper Figure 3), grey when it does not
      overlay/edge0..2            the support triangle's edges on the ground (magenta; shrunk
                                  to nothing when no triangle is known)
      overlay/com, overlay/drop   the centre of mass's projection on the ground (black disc)
                                  and the plumb line from the body centre down to it
    body/arrow                    a forward arrow on the body (its +y, "ahead")

A legend in a strip below the view names the colours (it covers none of the view).

The commands name meshcat's objects by uuids, fresh random ones each time; :func:`pack`
renames them in order of appearance, so the same scene gives the same bytes (a browser
or Streamlit's message cache can then tell that it has it already).

The scene is drawn in metres (meshcat's camera clips at 10 mm .. 100 m and its
controls are sized for metres); inputs are millimetres.

Animations move the rigid objects (position + quaternion tracks, plus a scale
track only if a link's length changes) instead of re-sending geometry, store the
tracks as float32 arrays, and drop keys inside runs of constant value. Feet
switch between the two spheres with boolean ``visible`` tracks.
"""

from __future__ import annotations

import base64
import functools
import html as _html
import os
import re

import numpy as np

from hexlab.errors import InvalidInputError

LEG_NAMES = ("FR", "MR", "RR", "FL", "ML", "RL")
LINK_NAMES = ("pelvis", "femur", "tibia")
LINK_COLORS = (0x22AA22, 0xDD2222, 0x2255DD)  # pelvis stick green, femur red, tibia blue
LINK_RADIUS_MM = (5.0, 6.0, 4.5)
JOINT_RADIUS_MM = 7.5
SUPPORT_COLOR = 0xFF00FF  # magenta: a supporting foot
FREE_COLOR = 0x555555
FOOT_RADIUS_MM = 12.0
BODY_COLOR = 0xB8B8B8
BODY_THICKNESS_MM = 10.0
OVERLAY_COLOR = 0xCC00CC
OVERLAY_RADIUS_MM = 2.5
COM_RADIUS_MM = 9.0
ARROW_COLOR = 0xFF8800
GRID_STEP_MM = 50.0
GRID_MARGIN_MM = 150.0
#: walk_html keeps at most this many frames by default (every k-th increment).
MAX_FRAMES = 1000

LABEL_COLOR = 0x111111
_M = 1e-3  # metres per millimetre
_ALLOWED_URLS = ("http://www.w3.org/1999/xhtml",)  # a DOM namespace in three.js, never fetched


# ----------------------------------------------------------------------------- checks
def check_array(name, value, shape, *, dtype=float):
    """``value`` as an array of ``shape`` (``None`` = any size), else InvalidInputError.

    Shared by the scene and figure builders; finite values are required for floats.
    """
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected an array of shape {_fmt(shape)}, got {type(value).__name__} ({exc})") from None
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        raise InvalidInputError(f"{name}: expected shape {_fmt(shape)}, got {arr.shape}")
    if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name}: expected finite values, got NaN or inf")
    return arr


def _fmt(shape):
    return "(" + ", ".join("N" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


# ----------------------------------------------------------------------------- kernel
def _quat_y_to(d):
    """Shortest rotation taking +y to unit vectors ``d (..., 3)``; quaternions ``(..., 4)`` as x, y, z, w."""
    w = 1.0 + d[..., 1]
    q = np.stack([d[..., 2], np.zeros_like(w), -d[..., 0], w], axis=-1)
    flip = w < 1e-9  # d = -y: half turn about x
    q[flip] = (1.0, 0.0, 0.0, 0.0)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _quat_from_matrix(r):
    """Rotation matrices ``(..., 3, 3)`` -> quaternions ``(..., 4)`` (x, y, z, w), Shepperd's method."""
    r = r.reshape(-1, 3, 3)
    diag = np.stack([r[:, 0, 0], r[:, 1, 1], r[:, 2, 2], np.trace(r, axis1=1, axis2=2)], axis=1)
    k = diag.argmax(axis=1)
    q = np.empty((len(r), 4))
    for case in range(4):
        m = r[k == case]
        if case == 3:
            s = 2.0 * np.sqrt(1.0 + diag[k == case, 3])
            q[k == case] = np.stack([(m[:, 2, 1] - m[:, 1, 2]) / s, (m[:, 0, 2] - m[:, 2, 0]) / s, (m[:, 1, 0] - m[:, 0, 1]) / s, s / 4], 1)
            continue
        i, j, l = case, (case + 1) % 3, (case + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[:, i, i] - m[:, j, j] - m[:, l, l])
        out = np.empty((len(m), 4))
        out[:, i], out[:, 3] = s / 4, (m[:, l, j] - m[:, j, l]) / s
        out[:, j], out[:, l] = (m[:, j, i] + m[:, i, j]) / s, (m[:, l, i] + m[:, i, l]) / s
        q[k == case] = out
    return q


def _matrix_from_quat(q):
    """Quaternions ``(..., 4)`` (x, y, z, w) -> rotation matrices ``(..., 3, 3)``."""
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def rigid_frames(points_t):
    """Poses of the scene's rigid objects, batched over frames.

    Args:
        points_t: ``(T, 6, 4, 3)`` mm, pelvis/hip/knee/foot of each leg.

    Returns:
        dict of arrays in metres: ``body_pos (T, 3)``, ``body_quat (T, 4)`` (x, y, z, w;
        body frame: x right, y towards the front legs, z the disc's upward normal),
        ``body_radius`` (float, frame 0), ``link_pos (T, 6, 3, 3)`` link midpoints,
        ``link_quat (T, 6, 3, 4)`` (+y along the link), ``link_len (T, 6, 3)``,
        ``foot_pos (T, 6, 3)``, ``mount_xy (6, 2)`` (frame 0: each pelvis's unit direction
        from the centre in the body frame's x, y).
    """
    p = points_t * _M
    pelvis = p[:, :, 0]
    centre = pelvis.mean(axis=1)
    rim = pelvis - centre[:, None]
    normal = np.linalg.svd(rim)[2][:, 2]  # least-squares normal of the six pelvis points
    normal *= np.where(normal[:, 2] < 0, -1.0, 1.0)[:, None]
    ahead = (rim[:, 0] + rim[:, 3]) / 2  # towards the two front pelvis points
    ahead -= np.sum(ahead * normal, axis=1, keepdims=True) * normal
    ahead /= np.maximum(np.linalg.norm(ahead, axis=1, keepdims=True), 1e-12)
    right = np.cross(ahead, normal)
    body_rot = np.stack([right, ahead, normal], axis=-1)

    start, end = p[:, :, :3], p[:, :, 1:]
    vec = end - start
    length = np.linalg.norm(vec, axis=-1)
    unit = np.where(length[..., None] > 1e-12, vec / np.maximum(length, 1e-12)[..., None], (0.0, 1.0, 0.0))
    local = rim[0] @ body_rot[0]  # (6, 3): the pelvis points in the body frame of frame 0
    mount = local[:, :2] / np.maximum(np.linalg.norm(local[:, :2], axis=1, keepdims=True), 1e-12)
    return {
        "body_pos": centre, "body_quat": _quat_from_matrix(body_rot),
        "body_radius": float(np.linalg.norm(rim[0], axis=1).mean()), "mount_xy": mount,
        "link_pos": (start + end) / 2, "link_quat": _quat_y_to(unit), "link_len": length,
        "foot_pos": p[:, :, 3],
    }


def triangles_from_support(support_t, triangles=None):
    """``(T, 3)`` int foot triples to draw: ``triangles`` where given, else the three feet when exactly
    three support the robot; ``-1`` rows where no triangle is known (more or fewer feet down)."""
    support_t = np.asarray(support_t, dtype=bool)
    if triangles is not None:
        return check_array("triangles", triangles, (support_t.shape[0], 3), dtype=int)
    out = np.full((support_t.shape[0], 3), -1, dtype=int)
    three = support_t.sum(axis=1) == 3
    out[three] = np.nonzero(support_t[three])[1].reshape(-1, 3)
    return out


def overlay_frames(frames, triangles):
    """Poses of the overlay objects (support triangle edges, centre-of-mass projection), batched.

    Args:
        frames: :func:`rigid_frames` of ``T`` frames.
        triangles: ``(T, 3)`` int foot indices, ``-1`` rows for none (:func:`triangles_from_support`).

    Returns:
        dict in metres: ``edge_pos (T, 3, 3)``, ``edge_quat (T, 3, 4)``, ``edge_len (T, 3)`` (0 for no
        triangle), ``com_pos (T, 3)`` on the ground, ``drop_pos (T, 3)``, ``drop_quat (T, 4)``, ``drop_len (T,)``.
    """
    feet = frames["foot_pos"]
    n = feet.shape[0]
    known = triangles[:, 0] >= 0
    idx = np.where(known[:, None], triangles, 0)
    a = np.take_along_axis(feet, idx[:, :, None], axis=1)  # (T, 3, 3) triangle corners
    b = np.roll(a, -1, axis=1)
    vec = b - a
    length = np.where(known[:, None], np.linalg.norm(vec, axis=-1), 0.0)
    unit = np.where(length[..., None] > 1e-12, vec / np.maximum(length, 1e-12)[..., None], (0.0, 1.0, 0.0))
    centre = frames["body_pos"]
    com = np.c_[centre[:, :2], np.zeros(n)]
    down = np.tile((0.0, 0.0, -1.0), (n, 1))
    return {"edge_pos": (a + b) / 2, "edge_quat": _quat_y_to(unit), "edge_len": length,
            "com_pos": com, "drop_pos": (centre + com) / 2, "drop_quat": _quat_y_to(down),
            "drop_len": np.maximum(centre[:, 2], 0.0)}


def _scaled(pos, quat, length_y):
    """A 4x4 transform: rotation ``quat``, the local y axis scaled to ``length_y``, at ``pos``."""
    m = _matrix(pos, quat)
    m[:3, 1] *= max(float(length_y), 1e-6)
    return m


# ----------------------------------------------------------------------------- meshcat
@functools.lru_cache(maxsize=1)
def _meshcat_js() -> str:
    import meshcat

    with open(os.path.join(meshcat.viewer_assets_path(), "dist", "main.min.js"), encoding="utf-8") as f:
        return f.read()


class _Recorder:
    """A meshcat window that keeps the lowered commands instead of sending them to a server."""

    def __init__(self):
        self.commands = []

    def send(self, command):
        self.commands.append(command.lower())


def _matrix(pos, quat=None):
    m = np.eye(4)
    if quat is not None:
        m[:3, :3] = _matrix_from_quat(np.asarray(quat))
    m[:3, 3] = pos
    return m


def _build(vis, frames, support, animated, overlay=None):
    """Send the objects of one scene (frame 0 of ``frames``, ``overlay``) to ``vis``; returns the hexlab view."""
    import meshcat.geometry as g

    lo = frames["foot_pos"][..., :2].min(axis=(0, 1)) / _M - GRID_MARGIN_MM
    hi = frames["foot_pos"][..., :2].max(axis=(0, 1)) / _M + GRID_MARGIN_MM
    lo, hi = np.floor(lo / GRID_STEP_MM) * GRID_STEP_MM, np.ceil(hi / GRID_STEP_MM) * GRID_STEP_MM
    centre = (lo + hi) / 2 * _M
    root = vis["hexlab"]
    root.set_transform(_matrix([-centre[0], -centre[1], 0.0]))

    xs, ys = np.arange(lo[0], hi[0] + 1e-6, GRID_STEP_MM) * _M, np.arange(lo[1], hi[1] + 1e-6, GRID_STEP_MM) * _M
    seg = [((x, lo[1] * _M), (x, hi[1] * _M)) for x in xs] + [((lo[0] * _M, y), (hi[0] * _M, y)) for y in ys]
    pts = np.array([(a[0], a[1], 0.0, b[0], b[1], 0.0) for a, b in seg], dtype=np.float32).reshape(-1, 3).T
    root["ground"].set_object(g.LineSegments(g.PointsGeometry(pts), g.LineBasicMaterial(color=0x999999)))
    root["origin"].set_object(g.triad(0.1))
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)

    radius = frames["body_radius"]
    body = root["body"]
    body["disc"].set_object(g.Cylinder(BODY_THICKNESS_MM * _M, radius), g.MeshLambertMaterial(color=BODY_COLOR))
    body["disc"].set_transform(np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]))
    body["nose"].set_object(g.Box([0.03, 0.03, 0.012]), g.MeshLambertMaterial(color=0x222222))
    body["nose"].set_transform(_matrix([0.0, 0.75 * radius, BODY_THICKNESS_MM * _M / 2]))
    body["arrow"]["shaft"].set_object(g.Cylinder(0.6 * radius, 0.004), g.MeshLambertMaterial(color=ARROW_COLOR))
    body["arrow"]["shaft"].set_transform(_matrix([0.0, 0.3 * radius, BODY_THICKNESS_MM * _M]))
    body["arrow"]["head"].set_object(g.Cylinder(0.25 * radius, radiusTop=0.0, radiusBottom=0.014),
                                     g.MeshLambertMaterial(color=ARROW_COLOR))
    body["arrow"]["head"].set_transform(_matrix([0.0, 0.725 * radius, BODY_THICKNESS_MM * _M]))
    for i, leg in enumerate(LEG_NAMES):  # the leg's name on the disc, beside its pelvis, read from behind
        vertices, faces = label_mesh(leg, 0.2 * radius)
        centre_xy = 0.68 * radius * frames["mount_xy"][i]
        vertices = vertices + [centre_xy[0], centre_xy[1], BODY_THICKNESS_MM * _M / 2 + 0.001]
        body["labels"][leg].set_object(g.TriangularMeshGeometry(vertices, faces), g.MeshBasicMaterial(color=LABEL_COLOR))
    body.set_transform(_matrix(frames["body_pos"][0], frames["body_quat"][0]))

    if overlay is not None:
        layer = root["overlay"]
        for k in range(3):
            edge = layer[f"edge{k}"]
            edge.set_object(g.Cylinder(1.0, OVERLAY_RADIUS_MM * _M), g.MeshLambertMaterial(color=OVERLAY_COLOR))
            edge.set_transform(_scaled(overlay["edge_pos"][0, k], overlay["edge_quat"][0, k], overlay["edge_len"][0, k]))
        layer["com"].set_object(g.Cylinder(0.002, COM_RADIUS_MM * _M), g.MeshLambertMaterial(color=0x111111))
        layer["com"].set_transform(_com_matrix(overlay["com_pos"][0]))
        layer["drop"].set_object(g.Cylinder(1.0, 0.0015), g.MeshLambertMaterial(color=0x111111))
        layer["drop"].set_transform(_scaled(overlay["drop_pos"][0], overlay["drop_quat"][0], overlay["drop_len"][0]))

    for i, leg in enumerate(LEG_NAMES):
        for j, link in enumerate(LINK_NAMES):
            node = root["legs"][leg][link]
            length = max(float(frames["link_len"][0, i, j]), 1e-4)
            node.set_object(g.Cylinder(length, LINK_RADIUS_MM[j] * _M), g.MeshLambertMaterial(color=LINK_COLORS[j]))
            node["joint"].set_object(g.Sphere(JOINT_RADIUS_MM * _M), g.MeshLambertMaterial(color=0x333333))
            node["joint"].set_transform(_matrix([0.0, -length / 2, 0.0]))
            node.set_transform(_matrix(frames["link_pos"][0, i, j], frames["link_quat"][0, i, j]))
        foot = root["legs"][leg]["foot"]
        foot.set_transform(_matrix(frames["foot_pos"][0, i]))
        states = (True, False) if animated else (bool(support[0, i]),)
        for state in states:
            sphere = foot["support" if state else "free"]
            sphere.set_object(g.Sphere(FOOT_RADIUS_MM * _M), g.MeshLambertMaterial(color=SUPPORT_COLOR if state else FREE_COLOR))
            if animated:  # as at frame 0 until the animation takes over
                sphere.set_property("visible", bool(support[0, i]) == state)
    return root


#: Strokes of the letters in the legs' names, in a unit box (x right, y up): a plain stroke font.
_STROKES = {
    "F": [((0, 0), (0, 1)), ((0, 1), (0.7, 1)), ((0, 0.52), (0.55, 0.52))],
    "M": [((0, 0), (0, 1)), ((0, 1), (0.45, 0.4)), ((0.45, 0.4), (0.9, 1)), ((0.9, 1), (0.9, 0))],
    "R": [((0, 0), (0, 1)), ((0, 1), (0.55, 1)), ((0.55, 1), (0.72, 0.87)), ((0.72, 0.87), (0.72, 0.64)),
          ((0.72, 0.64), (0.55, 0.52)), ((0.55, 0.52), (0, 0.52)), ((0.3, 0.52), (0.75, 0))],
    "L": [((0, 1), (0, 0)), ((0, 0), (0.65, 0))],
}


def label_mesh(text, height):
    """``text`` (letters of :data:`_STROKES`) as flat strokes: ``(vertices (N, 3), faces (M, 3))``, centred on
    the origin in the x-y plane, ``height`` tall (metres), reading along +x."""
    width, gap, thick = height, 0.25 * height, 0.14 * height
    vertices, faces, x = [], [], 0.0
    for ch in text:
        strokes = _STROKES[ch]
        for (x0, y0), (x1, y1) in strokes:
            a, b = np.array([x + x0 * width, y0 * height]), np.array([x + x1 * width, y1 * height])
            d = (b - a) / max(np.linalg.norm(b - a), 1e-12)
            n = np.array([-d[1], d[0]]) * thick / 2
            a, b = a - d * thick / 2, b + d * thick / 2  # square ends that meet at the corners
            k = len(vertices)
            vertices += [a + n, b + n, b - n, a - n]
            faces += [(k, k + 1, k + 2), (k, k + 2, k + 3)]
        x += max(p[0] for s in strokes for p in s) * width + gap
    v = np.array(vertices)
    v -= (v.min(axis=0) + v.max(axis=0)) / 2
    return np.c_[v, np.zeros(len(v))], np.array(faces)


_UUID = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


def pack(commands):
    """meshcat commands as msgpack + base64 strings, their random uuids renamed in order of appearance.

    The same scene gives the same strings (meshcat's uuids only link an object to its geometry and
    material within a command), so a page or a viewer message can be recognised as unchanged.
    """
    import umsgpack

    names = {}

    def renamed(value):
        if isinstance(value, str) and _UUID.fullmatch(value):
            return names.setdefault(value, f"{len(names):08x}-0000-4000-8000-000000000000")
        if isinstance(value, dict):
            return {k: renamed(v) for k, v in value.items()}
        if isinstance(value, list):
            return [renamed(v) for v in value]
        return value

    return [base64.b64encode(umsgpack.packb(renamed(c))).decode("ascii") for c in commands]


def _com_matrix(pos):
    """The centre-of-mass disc (a cylinder along y) laid flat on the ground at ``pos``."""
    m = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
    m[:3, 3] = pos
    return m


def _set_camera(vis, frames):
    """Behind-right and above the robot, far enough to see the whole scene."""
    xy = frames["foot_pos"][..., :2].reshape(-1, 2)
    extent = float(np.linalg.norm(xy.max(axis=0) - xy.min(axis=0))) / 2
    direction = np.array([0.55, -1.0, 0.8]) / np.linalg.norm([0.55, -1.0, 0.8])
    eye = direction * max(0.7, 1.3 * extent)
    # /Cameras/default/rotated is turned +90 deg about x: world (x, y, z) is (x, z, -y) there.
    vis["/Cameras/default/rotated/<object>"].set_property("position", [eye[0], eye[2], -eye[1]])


def _page(commands, height_px):
    payload = ",\n".join(f'"{c}"' for c in pack(commands))
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>hexlab scene</title>
<style>html, body {{ margin: 0; height: {int(height_px)}px; display: flex; flex-direction: column; overflow: hidden; }}
#meshcat-pane {{ width: 100%; flex: 1 1 auto; min-height: 0; position: relative; overflow: hidden; }}
{LEGEND_CSS}</style>
</head>
<body>
<div id="meshcat-pane"></div>
{LEGEND_HTML}
<script>
{_meshcat_js()}
</script>
<script>
var pane = document.getElementById("meshcat-pane"), viewer = new MeshCat.Viewer(pane);
// meshcat sizes its canvas to the window's height; the pane is the window less the colour key below it
var fit = function () {{ viewer.set_3d_pane_size(pane.clientWidth, pane.clientHeight); }};
fit();
requestAnimationFrame(fit);
window.addEventListener("resize", fit);
var hexlabCommands = [
{payload}
];
// Decoded synchronously, in order (meshcat's server uses fetch() of data: URLs, which is asynchronous).
hexlabCommands.forEach(function (b64) {{
  var s = atob(b64), bytes = new Uint8Array(s.length);
  for (var i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}});
</script>
</body>
</html>
"""


#: The colour key shown in a corner of every 3-D page (and the app's persistent viewer).
LEGEND_ITEMS = (("#22aa22", "pelvis link"), ("#dd2222", "femur"), ("#2255dd", "tibia"),
                ("#ff00ff", "supporting foot"), ("#555555", "lifted foot"), ("#cc00cc", "support triangle"),
                ("#111111", "centre of mass, on the ground"), ("#ff8800", "ahead (body front)"))
#: A strip below the view (never over it): the items in a row, wrapped where the page is narrow.
LEGEND_CSS = ("#hexlab-legend { flex: 0 0 auto; display: flex; flex-wrap: wrap; gap: 1px 12px; background: #fff; "
              "font: 11px sans-serif; color: #222; padding: 3px 6px; } "
              "#hexlab-legend span { display: inline-block; width: 10px; height: 10px; margin-right: 4px; "
              "border-radius: 5px; vertical-align: middle; }")
LEGEND_HTML = '<div id="hexlab-legend">' + "".join(
    f'<div><span style="background: {colour}"></span>{label}</div>' for colour, label in LEGEND_ITEMS) + "</div>"


def _points(name, value, batched):
    shape = (None, 6, 4, 3) if batched else (6, 4, 3)
    return check_array(name, value, shape)


def _support(name, value, shape):
    arr = np.asarray(value)
    if arr.dtype != bool and not (arr.dtype.kind in "iu" and np.isin(arr, (0, 1)).all()):
        raise InvalidInputError(f"{name}: expected booleans (or 0/1), got dtype {arr.dtype}")
    return check_array(name, arr, shape, dtype=bool)


# ----------------------------------------------------------------------------- public
def pose_html(points, support, *, triangle=None, height_px=480) -> str:
    """One pose as a self-contained interactive 3-D page.

    Args:
        points: ``(6, 4, 3)`` mm, pelvis/hip/knee/foot of legs FR, MR, RR, FL, ML, RL.
        support: ``(6,)`` bool, True for the feet supporting the robot (drawn magenta).
        triangle: ``(3,)`` int, the support triangle's feet (``StaticPose.triangle``), drawn on
            the ground with the centre of mass's projection; default: the supporting feet if
            exactly three.
        height_px: height of the viewer pane in CSS pixels.

    Returns:
        A complete HTML document (meshcat's viewer inlined; no external URL).
    """
    points = _points("points", points, batched=False)
    support = _support("support", support, (6,))
    tri = None if triangle is None else np.asarray(triangle)[None]
    return _scene_html(points[None], support[None], None, height_px, triangles_from_support(support[None], tri))


def walk_html(points_t, support_t, *, triangles_t=None, fps=30, height_px=480, max_frames=MAX_FRAMES) -> str:
    """A trajectory as a self-contained 3-D page that plays in a loop, offline.

    Args:
        points_t: ``(T, 6, 4, 3)`` mm, one pose per increment.
        support_t: ``(T, 6)`` bool, supporting feet per increment.
        triangles_t: ``(T, 3)`` int, the support triangle the model chose per increment
            (``Trajectory.triangle``; ``-1`` rows for none), drawn on the ground with the
            centre of mass's projection; default: the supporting feet where exactly three are down.
        fps: increments shown per second.
        height_px: height of the viewer pane in CSS pixels.
        max_frames: if ``T`` exceeds it, only every ``ceil(T / max_frames)``-th increment
            (and the last) is keyed; playback keeps its speed of ``fps`` increments per
            second, and the scene interpolates between kept keys.

    Returns:
        A complete HTML document; meshcat's Animations panel has play/pause and a scrubber.
    """
    points, support, triangles, timing = walk_frames(points_t, support_t, triangles_t, fps, max_frames)
    return _scene_html(points, support, timing, height_px, triangles)


def trajectory_html(trajectory, **options) -> str:
    """:func:`walk_html` of a :class:`hexlab.Trajectory`: its points, support and chosen triangles.

    ``options`` are :func:`walk_html`'s (``fps``, ``height_px``, ``max_frames``).
    """
    return walk_html(trajectory.points, trajectory.support, triangles_t=trajectory.triangle, **options)


def _scene_html(points_t, support_t, timing, height_px, triangles):
    objects, camera, animation = scene_commands(points_t, support_t, timing, triangles)
    return _page(objects + camera + animation, height_px)


def scene_commands(points_t, support_t, timing, triangles):
    """The meshcat commands of a scene: ``(objects, camera, animation)`` lists of command dicts.

    ``timing``: ``(keys, fps)`` for an animation (its ``set_animation`` command is ``animation``),
    or ``None`` for a still scene (``animation`` is empty).
    """
    import meshcat

    recorder = _Recorder()
    vis = meshcat.Visualizer(window=recorder)
    frames = rigid_frames(points_t)
    overlay = overlay_frames(frames, triangles)
    root = _build(vis, frames, support_t, animated=timing is not None, overlay=overlay)
    n_objects = len(recorder.commands)
    _set_camera(vis, frames)
    n_camera = len(recorder.commands)
    if timing is not None:
        vis.set_animation(_animation(root, frames, support_t, *timing, overlay=overlay), play=True,
                          repetitions=float("inf"))
    commands = recorder.commands
    return commands[:n_objects], commands[n_objects:n_camera], commands[n_camera:]


def walk_frames(points_t, support_t, triangles_t=None, fps=30, max_frames=MAX_FRAMES):
    """:func:`walk_html`'s inputs checked and kept to at most ``max_frames`` keys:
    ``(points, support, triangles, (keys, fps))`` for :func:`scene_commands`."""
    points_t = _points("points_t", points_t, batched=True)
    support_t = _support("support_t", support_t, (points_t.shape[0], 6))
    if points_t.shape[0] < 1:
        raise InvalidInputError("points_t: expected at least one frame, got T = 0")
    if not (np.isfinite(fps) and fps > 0):
        raise InvalidInputError(f"fps: expected a positive number, got {fps!r}")
    triangles_t = triangles_from_support(support_t, triangles_t)
    step = -(-points_t.shape[0] // max(int(max_frames), 2))
    keep = np.unique(np.r_[np.arange(0, points_t.shape[0], step), points_t.shape[0] - 1])
    return points_t[keep], support_t[keep], triangles_t[keep], (keep, float(fps))


def _animation(root, frames, support_t, keys, fps, overlay):
    import umsgpack
    from meshcat.animation import Animation, AnimationClip, AnimationTrack

    def f32(a):  # msgpack ext 0x17: meshcat's viewer decodes it to a Float32Array
        return umsgpack.Ext(0x17, np.ascontiguousarray(a, dtype="<f4").tobytes())

    class ArrayTrack(AnimationTrack):
        """A track lowered as three.js ``times``/``values`` float32 arrays instead of a list of keys."""

        def lower(self):
            values = np.asarray(self.values)
            out = [bool(v) for v in values] if self.jstype == "bool" else f32(values.ravel())
            return {"name": "." + self.name, "type": self.jstype, "times": f32(self.frames), "values": out}

    def track(name, jstype, values):
        values = np.asarray(values)
        if jstype == "bool":
            mask = np.r_[True, values[1:] != values[:-1]]  # discrete: keep the changes
        else:
            v = values.astype(np.float32).reshape(len(values), -1)
            same = np.all(v[1:] == v[:-1], axis=1)
            mask = np.r_[True, ~(same[1:] & same[:-1]), True] if len(v) > 1 else np.array([True])
        return ArrayTrack(name, jstype, keys[mask], values[mask])

    anim = Animation(default_framerate=fps)

    def clip(node, tracks):
        anim.clips[node.path] = AnimationClip(tracks={t.name: t for t in tracks}, fps=fps)

    clip(root["body"], [track("position", "vector3", frames["body_pos"]), track("quaternion", "quaternion", frames["body_quat"])])
    for i, leg in enumerate(LEG_NAMES):
        for j, link in enumerate(LINK_NAMES):
            tracks = [track("position", "vector3", frames["link_pos"][:, i, j]),
                      track("quaternion", "quaternion", frames["link_quat"][:, i, j])]
            length = frames["link_len"][:, i, j]
            scale = length / max(float(length[0]), 1e-4)
            if np.ptp(scale) > 1e-6:
                tracks.append(track("scale", "vector3", np.stack([np.ones_like(scale), scale, np.ones_like(scale)], 1)))
            clip(root["legs"][leg][link], tracks)
        foot = root["legs"][leg]["foot"]
        clip(foot, [track("position", "vector3", frames["foot_pos"][:, i])])
        clip(foot["support"], [track("visible", "bool", support_t[:, i])])
        clip(foot["free"], [track("visible", "bool", ~support_t[:, i])])

    def scaled_clip(node, pos, quat, length):
        ones = np.ones_like(length)
        clip(node, [track("position", "vector3", pos), track("quaternion", "quaternion", quat),
                    track("scale", "vector3", np.stack([ones, np.maximum(length, 1e-6), ones], 1))])

    layer = root["overlay"]
    for k in range(3):
        scaled_clip(layer[f"edge{k}"], overlay["edge_pos"][:, k], overlay["edge_quat"][:, k], overlay["edge_len"][:, k])
    clip(layer["com"], [track("position", "vector3", overlay["com_pos"])])
    scaled_clip(layer["drop"], overlay["drop_pos"], overlay["drop_quat"], overlay["drop_len"])
    return anim


def iframe_html(html, *, height_px=480) -> str:
    """``html`` in an ``<iframe srcdoc=...>`` inside a ``<div>`` (for notebooks and HTML reports)."""
    return (f'<div style="width: 100%"><iframe srcdoc="{_html.escape(html, quote=True)}" '
            f'style="width: 100%; height: {int(height_px) + 4}px; border: none"></iframe></div>')


def display_html(html, *, height_px=480):
    """``html`` as an ``IPython.display.HTML`` object; make it the last value of a Jupyter cell."""
    from IPython.display import HTML

    return HTML(iframe_html(html, height_px=height_px))
