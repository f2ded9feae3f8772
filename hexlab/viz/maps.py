"""The illuminated map as a figure: every filled cell, coloured by its elite's quality.

Plain arrays in, a plotly figure out (no model code). A 2-D descriptor is drawn as
a heatmap of square markers at the cell centres of a grid; a higher-dimensional one
(the 6-D duty factor) is projected onto two axes, the mean duty factor of each
tripod (FR, RR, ML and FL, RL, MR), with one marker per elite. Each marker carries
its row in the elites (``customdata``), so a click can select that gait.
"""

from __future__ import annotations

import numpy as np

#: The two tripods of a hexapod, as leg indices (FR, RR, ML) and (FL, RL, MR).
TRIPODS = ((0, 2, 4), (3, 5, 1))


def map_xy(measures, ranges, dims=None) -> np.ndarray:
    """``(N, 2)`` plot positions of ``measures (N, D)``: grid cell centres (2-D) or the tripods' mean duty (6-D)."""
    m = np.asarray(measures, dtype=np.float64)
    if m.shape[1] == 2:
        low = np.array([r[0] for r in ranges])
        high = np.array([r[1] for r in ranges])
        if dims is None:
            return np.clip(m, low, high)
        width = (high - low) / np.asarray(dims)
        index = np.clip(np.floor((m - low) / width), 0, np.asarray(dims) - 1)
        return low + (index + 0.5) * width
    return np.stack([m[:, list(TRIPODS[0])].mean(axis=1), m[:, list(TRIPODS[1])].mean(axis=1)], axis=1)


def map_figure(measures, objective, labels, ranges, dims=None, *, selected: int | None = None,
               marks: dict | None = None, title: str = "The map: best quality per cell", quality: str = "quality",
               titles=None):
    """The archive as a heatmap.

    Args:
        measures: ``(N, D)`` elite descriptors; objective: ``(N,)`` their quality.
        labels, ranges: the descriptor's ``D`` names and ranges; dims: grid cells per dimension (2-D only).
        selected: row to ring; marks: ``{name: (M, D) measures}`` extra points (e.g. GA bests) drawn as crosses.
        quality: the colour bar's title (e.g. ``hexlab.illumination.quality_title``).
        titles: the ``D`` axis titles in plain words (``Descriptor.titles``); default ``labels``.

    Colours span the qualities above zero (0 to the best): the gaits that score below zero, often
    hundreds of points below, share the darkest colour instead of squeezing the good ones into one.
    """
    import plotly.graph_objects as go

    xy = map_xy(measures, ranges, dims)
    objective = np.asarray(objective, dtype=np.float64)
    size = 9 if dims is None else max(4, int(520 / max(dims)))
    best = float(objective.max()) if len(objective) else 0.0
    span = dict(cmin=0.0, cmax=best) if best > 0 else {}
    names = list(titles) if titles else list(labels)
    axes = names if len(names) == 2 else ["mean duty factor, tripod FR RR ML", "mean duty factor, tripod FL RL MR"]
    fig = go.Figure(go.Scatter(
        x=xy[:, 0], y=xy[:, 1], mode="markers", customdata=np.arange(len(objective)),
        marker=dict(symbol="square", size=size, color=objective, colorscale="Viridis", **span,
                    colorbar=dict(title=dict(text=quality, side="right")), line=dict(width=0)),
        hovertemplate=(f"{axes[0]} %{{x:.2f}}<br>{axes[1]} %{{y:.2f}}<br>{quality} %{{marker.color:.2f}}"
                       "<extra></extra>"),
        name="elites"))
    if selected is not None and 0 <= selected < len(objective):
        fig.add_trace(go.Scatter(x=[xy[selected, 0]], y=[xy[selected, 1]], mode="markers", name="selected",
                                 marker=dict(symbol="square-open", size=size + 8, color="red", line=dict(width=3)),
                                 hoverinfo="skip"))
    for name, points in (marks or {}).items():
        p = map_xy(np.asarray(points, dtype=np.float64), ranges, None)
        fig.add_trace(go.Scatter(x=p[:, 0], y=p[:, 1], mode="markers", name=name,
                                 marker=dict(symbol="x", size=10, line=dict(width=1))))
    xlabel, ylabel = axes
    if xy.shape[1] == 2 and len(labels) == 2:
        fig.update_xaxes(range=list(ranges[0]))
        fig.update_yaxes(range=list(ranges[1]))
    else:
        fig.update_xaxes(range=[-0.02, 1.02])
        fig.update_yaxes(range=[-0.02, 1.02])
    fig.update_layout(title=title, xaxis_title=xlabel, yaxis_title=ylabel, height=520, clickmode="event+select",
                      legend=dict(orientation="h", y=-0.18), margin=dict(l=60, r=20, t=50, b=60))
    return fig
