"""A persistent meshcat 3-D viewer as a Streamlit custom component (components v1, no npm build).

``st.iframe(pose_html(...))`` sends a new 0.9 MB page per pose, and the browser parses
meshcat's bundle again each time (~0.6-1 s under software WebGL). This component's
iframe loads the bundle once and, on every rerun, applies only the pose's transforms
(``hexlab.viz.pose_update``, ~3 kB), keeping the camera where the user left it.
The walks of the other pages use it too (:func:`walk_viewer`): a new walk sends only its
scene and animation (``hexlab.viz.walk_scene``, ~180 kB for 3 cycles), not a 1 MB page.

The component's folder is made at run time in a cache directory: ``viewer_frontend/``'s
``index.html`` and ``viewer.html`` plus a copy of the installed meshcat's ``main.min.js`` (Streamlit serves a
component's files from its own origin and refuses symlinks that point outside the
folder, and the bundle is not ours to commit). The folder's name holds a hash of the
files, so an edit or a meshcat upgrade gets a fresh folder.
Cache: ``$HEXLAB_CACHE_DIR``, else ``$XDG_CACHE_HOME/hexlab``, else ``~/.cache/hexlab``;
if that cannot be written, a new temporary folder.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import streamlit.components.v1 as components

from hexlab.fileio import atomic_write_bytes
from hexlab.viz import viewer_bundle_path

FRONTEND = Path(__file__).resolve().with_name("viewer_frontend")  # index.html (protocol) + viewer.html (meshcat)


def _cache_root() -> Path:
    if os.environ.get("HEXLAB_CACHE_DIR"):
        return Path(os.environ["HEXLAB_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hexlab"


def _fill(folder: Path, files: dict[str, bytes]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        target = folder / name
        if not (target.is_file() and target.read_bytes() == data):
            atomic_write_bytes(target, data, sync=False)  # another server process may write it too
    return folder


def component_dir() -> Path:
    """The served folder (index.html + main.min.js), made if missing."""
    files = {name: (FRONTEND / name).read_bytes() for name in ("index.html", "viewer.html")}
    files["main.min.js"] = Path(viewer_bundle_path()).read_bytes()
    digest = hashlib.sha1(b"".join(hashlib.sha1(data).digest() for data in files.values())).hexdigest()[:12]
    try:
        return _fill(_cache_root() / f"viewer-{digest}", files)
    except OSError:  # read-only home: a private temporary folder instead
        return _fill(Path(tempfile.mkdtemp(prefix="hexlab-viewer-")), files)


_component = components.declare_component("hexlab_viewer", path=str(component_dir()))


def pose_viewer(scene: dict, pose: dict, *, height_px: int = 480, key: str = "hexlab_viewer") -> None:
    """Show the persistent viewer: build ``scene`` once, then draw ``pose``.

    Args:
        scene: ``hexlab.viz.viewer_scene(...)``; rebuilt in the browser only when its ``id`` changes.
        pose: ``hexlab.viz.pose_update(..., scene=scene)``.
        height_px: the viewer's height in CSS pixels.
        key: the element's identity; keep it fixed so that the iframe (and the camera) survive reruns.
    """
    _component(scene=scene, pose=pose, height_px=int(height_px), key=key, default=None)


def walk_viewer(walk: dict, *, height_px: int = 460, key: str) -> None:
    """Show a walk (``hexlab.viz.walk_scene``) in the persistent viewer: meshcat's bundle is loaded once,
    a new walk sends only its commands, and the same walk again is not drawn again."""
    _component(walk=walk, height_px=int(height_px), key=key, default=None)
