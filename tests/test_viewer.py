"""hexlab.viz.viewer: the persistent viewer's scene and per-pose update payloads."""

from __future__ import annotations

import base64
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hexlab
from hexlab.errors import InvalidInputError
from hexlab.viz import pose_update, pose_updates, viewer_bundle_path, viewer_scene
from hexlab.viz.viewer import OBJECT_PATHS, SCENE_ROOT

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def poses():
    robot = hexlab.default_robot()
    neutral = hexlab.static_pose(robot, np.zeros((6, 3)))
    bent = np.zeros((6, 3))
    bent[0, 1], bent[4, 2] = -27.0, 18.0  # FR hip, ML knee
    return neutral, hexlab.static_pose(robot, bent)


def scene_transforms(scene):
    """path -> column-major 4x4 of the scene's last set_transform for it (its reference pose)."""
    import umsgpack

    out = {}
    for b64 in scene["commands"]:
        cmd = umsgpack.unpackb(base64.b64decode(b64))
        if cmd["type"] == "set_transform":
            out[cmd["path"]] = np.asarray(cmd["matrix"], dtype=float)
    return out


def test_update_payload_shape_units_and_size(poses):
    neutral, bent = poses
    scene = viewer_scene(neutral.points, neutral.support)
    update = pose_update(bent.points, bent.support, scene=scene)
    assert set(update) == {"scene", "matrices", "support", "overlay"} and update["scene"] == scene["id"]
    m = np.asarray(update["matrices"])
    assert m.shape == (len(OBJECT_PATHS), 16) == (25, 16)
    assert update["support"] == np.asarray(bent.support).tolist() and all(type(s) is bool for s in update["support"])
    mats = m.reshape(25, 4, 4).transpose(0, 2, 1)  # column-major -> row-major
    np.testing.assert_allclose(mats[:, 3], np.tile([0, 0, 0, 1], (25, 1)))
    for k in range(25):  # rigid: rotations (links keep their reference length: scale 1)
        np.testing.assert_allclose(mats[k, :3, :3] @ mats[k, :3, :3].T, np.eye(3), atol=1e-5)
    # metres: the feet sit where the model puts them, in mm / 1000
    np.testing.assert_allclose(mats[19:, :3, 3], np.asarray(bent.points)[:, 3] / 1000, atol=1e-6)
    assert len(json.dumps(update)) < 6_000  # a few kB per pose, not a 0.9 MB page


def test_reference_update_equals_the_scene_built_transforms(poses):
    neutral, _ = poses
    scene = viewer_scene(neutral.points, neutral.support)
    built = scene_transforms(scene)
    update = pose_update(neutral.points, neutral.support, scene=scene)
    for path, matrix in zip(scene["paths"], update["matrices"]):
        np.testing.assert_allclose(matrix, built[f"{SCENE_ROOT}/{path}"], atol=2e-6, err_msg=path)
    assert scene["paths"] == list(OBJECT_PATHS) and len(scene["feet"]) == 6
    assert np.asarray(scene["link_len"]).shape == (6, 3)
    assert scene["camera"] and all(b64 not in scene["commands"] for b64 in scene["camera"])
    json.dumps(scene)


def test_scene_id_names_the_reference(poses):
    neutral, bent = poses
    a, b = viewer_scene(neutral.points, neutral.support), viewer_scene(neutral.points, neutral.support)
    assert a["id"] == b["id"]
    assert viewer_scene(bent.points, bent.support)["id"] != a["id"]


def test_batch_equals_singles_and_scaling(poses):
    neutral, bent = poses
    points = np.stack([neutral.points, bent.points])
    support = np.stack([neutral.support, bent.support])
    batch = pose_updates(points, support)
    assert batch == [pose_update(p, s) for p, s in zip(points, support)]
    assert batch[0]["scene"] is None and pose_updates(points[:0], support[:0]) == []

    scene = viewer_scene(neutral.points, neutral.support)
    longer = dict(scene, link_len=(np.asarray(scene["link_len"]) / 2).tolist())  # cylinders built half as long
    m = np.asarray(pose_update(neutral.points, neutral.support, scene=longer)["matrices"]).reshape(25, 4, 4)
    np.testing.assert_allclose(np.linalg.norm(m[1:19, 1, :3], axis=1), 2.0, atol=1e-4)  # local +y scaled 2x


@pytest.mark.parametrize("points, support, match", [
    (np.zeros((6, 3)), np.ones(6, bool), r"points: expected shape \(6, 4, 3\)"),
    (np.zeros((6, 4, 3)), np.ones(5, bool), r"support: expected shape \(6,\)"),
    (np.full((6, 4, 3), np.nan), np.ones(6, bool), "finite"),
])
def test_bad_input_names_the_argument(points, support, match):
    with pytest.raises(InvalidInputError, match=match):
        pose_update(points, support)


def test_bad_scene_is_refused(poses):
    neutral, _ = poses
    with pytest.raises(InvalidInputError, match="scene: expected a viewer_scene"):
        pose_update(neutral.points, neutral.support, scene={"id": "x"})


def test_bundle_path_is_meshcats_viewer():
    path = Path(viewer_bundle_path())
    assert path.name == "main.min.js" and path.stat().st_size > 100_000


def test_library_never_imports_streamlit():
    code = ("import sys, numpy as np, hexlab; from hexlab.viz import viewer_scene, pose_update; "
            "p = hexlab.static_pose(hexlab.default_robot(), np.zeros((6, 3))); "
            "s = viewer_scene(p.points, p.support); pose_update(p.points, p.support, scene=s); "
            "print('streamlit' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "False"
    for path in (ROOT / "hexlab").rglob("*.py"):
        assert not re.search(r"^\s*(import|from)\s+streamlit", path.read_text(encoding="utf-8"), re.M), path
