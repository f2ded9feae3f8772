"""Visualisation at the side of the model: meshcat 3-D scenes and plotly figures.

Works on plain arrays (mm, degrees, the leg order FR, MR, RR, FL, ML, RL), so it
depends on no model module. meshcat is imported only when a scene is built.
"""

from hexlab.viz.figures import fitness_figure, lut_figure, motion_figure, path_figure, physics_figure, support_figure
from hexlab.viz.maps import map_figure
from hexlab.viz.scene import display_html, iframe_html, pose_html, trajectory_html, walk_html
from hexlab.viz.viewer import pose_update, pose_updates, trajectory_scene, viewer_bundle_path, viewer_scene, walk_scene

__all__ = [
    "display_html",
    "fitness_figure",
    "iframe_html",
    "lut_figure",
    "map_figure",
    "motion_figure",
    "path_figure",
    "physics_figure",
    "pose_html",
    "pose_update",
    "pose_updates",
    "support_figure",
    "trajectory_html",
    "trajectory_scene",
    "viewer_bundle_path",
    "viewer_scene",
    "walk_html",
    "walk_scene",
]
