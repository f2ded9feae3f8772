"""Interactive views for the lessons, without Output widgets.

``explore(render, **controls)`` does what ``ipywidgets.interact`` does, but redraws
its views in place instead of capturing printed or displayed output:
``render(**values)`` *returns* the views to show -- plotly figures, HTML strings
(e.g. a ``hexlab.viz.iframe_html`` 3-D page), pandas DataFrames, or a list of them --
and every change of a control re-renders and updates them (a plotly figure in a
``FigureWidget``, the rest in an ``HTML`` widget).

Why: an ``Output`` widget's capture is emulated by nbclient when a notebook runs
headless (``jupyter nbconvert --execute``, ``pytest --nbmake``), and that emulation
can stall the kernel's replies (jupyter/nbclient#312). Nothing here goes through it.
And the first views are also given as static HTML beside the widget, so a page
exported without a kernel (``hexlab lessons --html``) still shows them.
"""

from __future__ import annotations

import html as _html

import ipywidgets as widgets
import pandas as pd
import plotly.graph_objects as go

STATIC_NOTE = "<p><em>Interactive in Jupyter: the controls above redraw this view there.</em></p>"


def _as_list(views) -> list:
    return list(views) if isinstance(views, (list, tuple)) else [views]


def to_html(view) -> str:
    """A view as an HTML fragment (plotly figures without plotly.js: the page provides it)."""
    if isinstance(view, go.Figure):
        return view.to_html(include_plotlyjs=False, full_html=False)
    if isinstance(view, pd.DataFrame):
        return view.to_html()
    if hasattr(view, "_repr_html_"):
        return view._repr_html_()
    if isinstance(view, str):
        return view
    return f"<pre>{_html.escape(str(view))}</pre>"


def _widget(view):
    return go.FigureWidget(view) if isinstance(view, go.Figure) else widgets.HTML(to_html(view))


def redraw(widget, view) -> None:
    """Show ``view`` in the ``widget`` made for an earlier view of the same kind."""
    if isinstance(widget, go.FigureWidget):
        with widget.batch_update():
            widget.data = ()
            widget.add_traces(list(view.data))
            widget.layout = view.layout
    else:
        widget.value = to_html(view)


class Live:
    """``widget`` in Jupyter; ``static`` HTML (the same view, frozen) where widgets do not run."""

    def __init__(self, widget, static: str):
        self.widget, self.static = widget, static

    def _repr_mimebundle_(self, **kwargs):
        bundle = self.widget._repr_mimebundle_(**kwargs)
        bundle = bundle[0] if isinstance(bundle, tuple) else bundle
        return {**bundle, "text/html": self.static + STATIC_NOTE}


def explore(render, *, row: bool = True, **controls) -> Live:
    """Controls above the views ``render(**values)`` returns, redrawn whenever a control changes.

    Args:
        render: a function of the controls' values (by keyword) returning one view or a list.
        row: lay several views out side by side (else stacked).
        controls: name -> an ipywidgets control with a ``value``.

    Returns:
        An object to make the last value of a cell (or to ``display``).
    """
    values = lambda: {name: control.value for name, control in controls.items()}  # noqa: E731
    first = _as_list(render(**values()))
    views = [_widget(v) for v in first]

    def refresh(_change=None):
        for widget, view in zip(views, _as_list(render(**values()))):
            redraw(widget, view)

    for control in controls.values():
        control.observe(refresh, names="value")
    layout = widgets.HBox if row else widgets.VBox
    box = widgets.VBox([widgets.HBox(list(controls.values())), layout(views)])
    static = '<div style="display: flex; flex-wrap: wrap; gap: 8px">' + "".join(
        f"<div>{to_html(v)}</div>" for v in first) + "</div>"
    return Live(box, static)
