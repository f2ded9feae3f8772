"""plotly figure builders shared by the app and the notebooks (paper Figures 4-8).

Every builder returns a :class:`plotly.graph_objects.Figure` and never shows it.
Units: millimetres and degrees throughout. Bad shapes raise
:class:`hexlab.errors.InvalidInputError` naming the argument.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import plotly.graph_objects as go
from plotly.colors import qualitative
from plotly.subplots import make_subplots

from hexlab.errors import InvalidInputError
from hexlab.viz.scene import LEG_NAMES, check_array

JOINT_NAMES = ("pelvis", "hip", "knee")
#: The paper's LUT: 20 servo states, state 10 is 0 deg, 4.5 deg per state.
N_STATES, ZERO_STATE, DEG_PER_STATE = 20, 10, 4.5
#: Body height the paper's best gait kept (~11 cm, Section 4), drawn as a reference.
PAPER_HEIGHT_MM = 110.0
_COLOURS = qualitative.Plotly


def motion_figure(increments, x_mm, y_mm, heading_deg, height_mm, *, cycle_starts=None, title=None,
                  height_ref_mm=PAPER_HEIGHT_MM) -> go.Figure:
    """The paper's Figures 4 and 8: position, heading and height over the increments.

    Args:
        increments: ``(N,)`` increment index (the x axis).
        x_mm, y_mm: ``(N,)`` mm, body position (x right, y ahead).
        heading_deg: ``(N,)`` deg, heading, counter-clockwise (left) positive.
        height_mm: ``(N,)`` mm, body height (eq. 12).
        cycle_starts: optional ``(C,)`` increments where a LUT cycle starts (dotted lines).
        title: figure title.
        height_ref_mm: a dotted reference level on the height axis (None for none).

    Returns:
        A figure with 3 stacked rows sharing the increment axis.
    """
    inc = check_array("increments", increments, (None,))
    n = (inc.shape[0],)
    x, y = check_array("x_mm", x_mm, n), check_array("y_mm", y_mm, n)
    heading, height = check_array("heading_deg", heading_deg, n), check_array("height_mm", height_mm, n)
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.05,
                        subplot_titles=("Position", "Heading", "Height"))
    fig.add_trace(go.Scatter(x=inc, y=x, name="x (right)", mode="lines"), row=1, col=1)
    fig.add_trace(go.Scatter(x=inc, y=y, name="y (ahead)", mode="lines"), row=1, col=1)
    fig.add_trace(go.Scatter(x=inc, y=heading, name="heading", mode="lines"), row=2, col=1)
    fig.add_trace(go.Scatter(x=inc, y=height, name="height", mode="lines"), row=3, col=1)
    if height_ref_mm is not None:
        fig.add_hline(y=float(height_ref_mm), line_dash="dot", line_color="grey", row=3, col=1,
                      annotation_text=f"paper ~{height_ref_mm:g} mm", annotation_position="bottom right")
    if cycle_starts is not None:
        for c in check_array("cycle_starts", cycle_starts, (None,)):
            fig.add_vline(x=float(c), line_dash="dot", line_color="lightgrey", line_width=1, row="all", col=1)
    fig.update_yaxes(title_text="mm", row=1, col=1)
    fig.update_yaxes(title_text="deg", row=2, col=1)
    fig.update_yaxes(title_text="mm", row=3, col=1)
    fig.update_xaxes(title_text="increment", row=3, col=1)
    fig.update_layout(title=title, height=650, legend=dict(orientation="h", y=1.06))
    return fig


def path_figure(paths, *, boundary_mm=300.0, target_mm=(0.0, 1000.0), title=None) -> go.Figure:
    """The paper's Figures 5 and 7: positions after each cycle, boundaries and target.

    Args:
        paths: name -> ``(N, 2)`` mm, (x, y) after each of N cycles; the origin is prepended.
        boundary_mm: the vertical boundaries ``x = +-boundary_mm`` (dashed); None for none.
        target_mm: ``(2,)`` mm, the target position (a star).
        title: figure title.

    Returns:
        A figure with one trace per path plus a target trace; axes at equal scale.
    """
    if not isinstance(paths, Mapping):
        raise InvalidInputError(f"paths: expected a mapping name -> (N, 2) array, got {type(paths).__name__}")
    target = check_array("target_mm", target_mm, (2,))
    fig = go.Figure()
    for k, (name, xy) in enumerate(paths.items()):
        xy = np.vstack([[0.0, 0.0], check_array(f"paths[{name!r}]", xy, (None, 2))])
        fig.add_trace(go.Scatter(x=xy[:, 0], y=xy[:, 1], name=str(name), mode="lines+markers",
                                 marker=dict(size=4), line=dict(color=_COLOURS[k % len(_COLOURS)])))
    fig.add_trace(go.Scatter(x=[target[0]], y=[target[1]], name="target", mode="markers",
                             marker=dict(symbol="star", size=14, color="black")))
    if boundary_mm is not None:
        for sign in (-1.0, 1.0):
            fig.add_vline(x=sign * float(boundary_mm), line_dash="dash", line_color="firebrick")
    fig.update_xaxes(title_text="x (mm, right)")
    fig.update_yaxes(title_text="y (mm, ahead)", scaleanchor="x", scaleratio=1)
    fig.update_layout(title=title, height=600)
    return fig


def fitness_figure(curves, *, title=None) -> go.Figure:
    """The paper's Figure 6: fitness over the generations of one or more GA runs.

    Args:
        curves: name -> mapping or DataFrame with ``generation``, ``best`` (``(G,)``, percent)
            and optionally ``mean`` and ``std`` (a band of +-1 std around the mean).
        title: figure title.

    Returns:
        A figure: per run a solid best line, a dashed mean line and a band of the mean +- 1 std (each in
        the legend), one colour per run.
        The y axis spans the best curves: the means of early generations, far below for random
        gaits (e.g. -400 %), run off the bottom (double-click the plot to see everything).
    """
    if not isinstance(curves, Mapping):
        raise InvalidInputError(f"curves: expected a mapping name -> table, got {type(curves).__name__}")
    fig = go.Figure()
    for k, (name, table) in enumerate(curves.items()):
        colour = _COLOURS[k % len(_COLOURS)]
        if "generation" not in table or "best" not in table:
            raise InvalidInputError(f"curves[{name!r}]: expected columns 'generation' and 'best', got {list(table)}")
        gen = check_array(f"curves[{name!r}]['generation']", table["generation"], (None,))
        col = {key: check_array(f"curves[{name!r}][{key!r}]", table[key], gen.shape)
               for key in ("best", "mean", "std") if key in table}
        if "mean" in col and "std" in col:
            band = np.r_[col["mean"] + col["std"], (col["mean"] - col["std"])[::-1]]
            fig.add_trace(go.Scatter(x=np.r_[gen, gen[::-1]], y=band, fill="toself", fillcolor=colour, opacity=0.15,
                                     line=dict(width=0), hoverinfo="skip", name=f"{name} mean ± 1 std"))
        fig.add_trace(go.Scatter(x=gen, y=col["best"], name=f"{name} best", mode="lines", line=dict(color=colour)))
        if "mean" in col:
            fig.add_trace(go.Scatter(x=gen, y=col["mean"], name=f"{name} mean", mode="lines",
                                     line=dict(color=colour, dash="dash")))
    bests = [check_array(f"curves[{n!r}]['best']", t["best"], (None,)) for n, t in curves.items()]
    bests = [b for b in bests if b.size]
    if bests:
        lo, hi = min(float(b.min()) for b in bests), max(float(b.max()) for b in bests)
        pad = max(0.08 * (hi - lo), 1.0)
        fig.update_yaxes(range=[lo - pad, hi + pad])
    fig.update_xaxes(title_text="generation")
    fig.update_yaxes(title_text="fitness (%)")
    fig.update_layout(title=title, height=450)
    return fig


def lut_row_labels():
    """The 18 LUT row labels in leg-major order: ``FR pelvis, FR hip, FR knee, MR pelvis, ...``."""
    return [f"{leg} {joint}" for leg in LEG_NAMES for joint in JOINT_NAMES]


def lut_figure(states, *, title=None) -> go.Figure:
    """A LUT as a heatmap: rows servos (leg-major), columns static positions 1..9.

    Args:
        states: ``(18, 9)`` int in 0..19; angle = (state - 10) * 4.5 deg.
        title: figure title.
    """
    arr = check_array("states", states, (18, 9))
    if not np.all(arr == np.round(arr)) or arr.min() < 0 or arr.max() > N_STATES - 1:
        raise InvalidInputError(f"states: expected integers in 0..{N_STATES - 1}, got values in [{arr.min()}, {arr.max()}]")
    arr = arr.astype(int)
    fig = go.Figure(go.Heatmap(
        z=arr, x=list(range(1, arr.shape[1] + 1)), y=lut_row_labels(), zmin=0, zmax=N_STATES - 1,
        colorscale="RdBu", text=arr, texttemplate="%{text}", customdata=(arr - ZERO_STATE) * DEG_PER_STATE,
        hovertemplate="%{y}, position %{x}: state %{z} = %{customdata:+.1f} deg<extra></extra>",
        colorbar=dict(title="state", tickvals=[0, 5, 10, 15, 19],
                      ticktext=[f"{s} ({(s - ZERO_STATE) * DEG_PER_STATE:+g} deg)" for s in (0, 5, 10, 15, 19)])))
    fig.update_xaxes(title_text="static position", dtick=1)
    fig.update_yaxes(autorange="reversed")
    fig.update_layout(title=title, height=560)
    return fig


def support_figure(support_t, *, increments=None, title=None) -> go.Figure:
    """A gait diagram: one row per leg, dark where the foot supports the robot.

    Args:
        support_t: ``(T, 6)`` bool, supporting feet per increment.
        increments: optional ``(T,)`` increment index (default ``0..T-1``).
        title: figure title.
    """
    sup = np.asarray(support_t)
    if sup.dtype != bool and not (sup.dtype.kind in "iu" and np.isin(sup, (0, 1)).all()):
        raise InvalidInputError(f"support_t: expected booleans (or 0/1), got dtype {sup.dtype}")
    sup = check_array("support_t", sup, (None, 6), dtype=bool)
    inc = np.arange(sup.shape[0]) if increments is None else check_array("increments", increments, (sup.shape[0],))
    fig = go.Figure(go.Heatmap(
        z=sup.T.astype(int), x=inc, y=list(LEG_NAMES), zmin=0, zmax=1, showscale=False, xgap=0, ygap=2,
        colorscale=[[0.0, "white"], [1.0, "#333333"]],
        hovertemplate="%{y}, increment %{x}: %{z}<extra>1 = on the ground</extra>"))
    fig.update_xaxes(title_text="increment")
    fig.update_yaxes(autorange="reversed")
    fig.update_layout(title=title, height=260, plot_bgcolor="white")
    return fig


#: Columns :func:`physics_figure` reads, as ``hexlab.physics.compare_physics(...)["paths"]`` names them.
PHYSICS_COLUMNS = tuple(f"{src}_{q}" for src in ("model", "physics")
                        for q in ("x_mm", "y_mm", "heading_deg", "height_mm"))
_PHYSICS_SOURCES = (("model", "kinematic model", _COLOURS[0]), ("physics", "MuJoCo", _COLOURS[1]))


def physics_figure(paths, *, cycle_starts=None, title=None) -> go.Figure:
    """The kinematic model and a physics engine on the same servo increments, overlaid.

    Args:
        paths: a DataFrame or mapping with ``(N,)`` columns ``model_x_mm, model_y_mm,
            model_heading_deg, model_height_mm`` and the same with ``physics_``
            (mm, deg; x right, y ahead, heading CCW +), and optionally ``increment``
            (default ``0..N-1``) -- the ``paths`` table of
            ``hexlab.physics.compare_physics``.
        cycle_starts: optional ``(C,)`` increments where a LUT cycle starts (dotted lines).
        title: figure title.

    Returns:
        A figure: the top-down path (left, equal scale; circles mark the start, squares the
        end) and heading and height over the increments (right), one colour per source.
    """
    if not isinstance(paths, Mapping) and not hasattr(paths, "columns"):
        raise InvalidInputError(f"paths: expected a DataFrame or mapping of columns, got {type(paths).__name__}")
    missing = [c for c in PHYSICS_COLUMNS if c not in paths]
    if missing:
        raise InvalidInputError(f"paths: expected columns {', '.join(PHYSICS_COLUMNS)}; missing {', '.join(missing)}")
    n = (check_array("paths['model_x_mm']", paths["model_x_mm"], (None,)).shape[0],)
    col = {c: check_array(f"paths[{c!r}]", paths[c], n) for c in PHYSICS_COLUMNS}
    inc = check_array("paths['increment']", paths["increment"], n) if "increment" in paths else np.arange(n[0])
    fig = make_subplots(rows=2, cols=2, column_widths=[0.45, 0.55], horizontal_spacing=0.1, vertical_spacing=0.1,
                        specs=[[{"rowspan": 2}, {}], [None, {}]],
                        subplot_titles=("Path (top view)", "Heading", "Height"))
    for src, label, colour in _PHYSICS_SOURCES:
        x, y = col[f"{src}_x_mm"], col[f"{src}_y_mm"]
        line = dict(color=colour)
        fig.add_trace(go.Scatter(x=x, y=y, name=label, legendgroup=src, mode="lines", line=line,
                                 customdata=inc, hovertemplate="increment %{customdata}: (%{x:.1f}, %{y:.1f}) mm"),
                      row=1, col=1)
        fig.add_trace(go.Scatter(x=x[[0, -1]], y=y[[0, -1]], legendgroup=src, showlegend=False, mode="markers",
                                 marker=dict(color=colour, symbol=["circle", "square"], size=9),
                                 name=f"{label} start/end", hoverinfo="skip"), row=1, col=1)
        fig.add_trace(go.Scatter(x=inc, y=col[f"{src}_heading_deg"], name=f"{label} heading", legendgroup=src,
                                 showlegend=False, mode="lines", line=line), row=1, col=2)
        fig.add_trace(go.Scatter(x=inc, y=col[f"{src}_height_mm"], name=f"{label} height", legendgroup=src,
                                 showlegend=False, mode="lines", line=line), row=2, col=2)
    if cycle_starts is not None:
        for c in check_array("cycle_starts", cycle_starts, (None,)):
            for row in (1, 2):
                fig.add_vline(x=float(c), line_dash="dot", line_color="lightgrey", line_width=1, row=row, col=2)
    fig.update_xaxes(title_text="x (mm, right)", row=1, col=1)
    fig.update_yaxes(title_text="y (mm, ahead)", scaleanchor="x", scaleratio=1, row=1, col=1)
    fig.update_yaxes(title_text="deg", row=1, col=2)
    fig.update_yaxes(title_text="mm", row=2, col=2)
    fig.update_xaxes(title_text="increment", row=2, col=2)
    fig.update_layout(title=title, height=520, legend=dict(orientation="h", y=-0.12))
    return fig
