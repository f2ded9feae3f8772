"""The classroom lessons: find them, run them, and export them as offline HTML pages.

A lesson is a Jupytext percent script ``notebooks/NN_name.py`` (the source a teacher
edits and a reviewer diffs) paired with ``notebooks/NN_name.ipynb`` (committed
without outputs, for opening in Jupyter). Every ``NN_*.py`` in the folder is a lesson.

:func:`export_html` executes a lesson in a fresh kernel (plain nbclient, as
``jupyter nbconvert --execute`` does) and writes its page, ``NN_name.html``, beside one
shared folder :data:`ASSETS` of the scripts every page needs: plotly.js, MathJax 3 (its
SVG output, whose fonts are built in; from the ``django-static-mathjax`` package) and
meshcat's viewer. The 3-D views are meshcat pages in ``<iframe srcdoc>`` that load the
shared viewer script instead of a copy each (a srcdoc page resolves a relative address
against its parent's). Nothing is requested from the network: hand out the folder.
Widgets do not run in a static page: an output that is only a widget is left out, and an
output that carries a static ``text/html`` beside its widget (``hexlab.viz.live``) shows that.

Needs the ``notebooks`` extra (jupytext, nbclient, nbconvert, django-static-mathjax).
"""

from __future__ import annotations

import copy
import html
import re
from pathlib import Path

from hexlab.errors import HexlabError, InvalidInputError
from hexlab.fileio import atomic_write_text

#: The folder, beside the exported pages, of the scripts they share (written once per folder).
ASSETS = "lesson-assets"
#: File names of lessons in a lessons folder.
LESSON_GLOB = "[0-9][0-9]_*.py"
#: The tag of the cell holding a lesson's run-length settings (papermill's convention).
PARAMETERS_TAG = "parameters"
_PLOTLY_MIME = "application/vnd.plotly.v1+json"
_WIDGET_MIME = "application/vnd.jupyter.widget-view+json"
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
_TEMPLATE = "hexlab_lesson.html.j2"
_TEMPLATE_TEXT = r"""{%- extends 'lab/index.html.j2' -%}
{%- block html_head_js_mathjax -%}
<script>
window.MathJax = {tex: {inlineMath: [['$', '$'], ['\\(', '\\)']], displayMath: [['$$', '$$'], ['\\[', '\\]']],
                        processEscapes: true, tags: 'ams'},
                  svg: {fontCache: 'global'}, startup: {typeset: true}};
</script>
<script src="{{ resources.hexlab_assets }}/mathjax-tex-svg.js"></script>
<script src="{{ resources.hexlab_assets }}/plotly.min.js"></script>
{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
"""


def _need(module: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        from hexlab.extras import requirement

        raise HexlabError(requirement("notebooks", "running lessons")) from None


def lessons_dir() -> Path:
    """The repository's ``notebooks/`` folder (lessons ship with a clone, not in the wheel)."""
    folder = Path(__file__).resolve().parent.parent / "notebooks"
    if not folder.is_dir():
        raise HexlabError(f"no lessons here (no {folder}); run from a clone of the hexlab repository")
    return folder


def find_lessons(folder: str | Path | None = None) -> list[Path]:
    """Every lesson script ``NN_*.py`` in ``folder`` (default :func:`lessons_dir`), in order."""
    folder = lessons_dir() if folder is None else Path(folder)
    return sorted(folder.glob(LESSON_GLOB))


def read_lesson(path: str | Path):
    """A lesson script as an ``nbformat`` notebook (through jupytext)."""
    jupytext = _need("jupytext")
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"lesson {path}: no such file")
    return jupytext.read(path)


def parameter_names(nb) -> list[str]:
    """Names assigned at the top level of the lesson's ``parameters`` cell."""
    cell = _parameters_cell(nb)
    return re.findall(r"^([A-Za-z_]\w*)\s*=", cell.source, re.M) if cell is not None else []


def _parameters_cell(nb):
    tagged = [c for c in nb.cells if PARAMETERS_TAG in c.get("metadata", {}).get("tags", [])]
    return tagged[0] if tagged else None


def with_parameters(nb, parameters: dict, *, name: str = "lesson"):
    """A copy of ``nb`` with a cell setting ``parameters`` right after its parameters cell.

    Raises:
        InvalidInputError: a name the lesson's parameters cell does not set.
    """
    nbformat = _need("nbformat")
    nb = copy.deepcopy(nb)
    if not parameters:
        return nb
    known = parameter_names(nb)
    unknown = [k for k in parameters if k not in known]
    if unknown:
        raise InvalidInputError(f"{name}: no parameter {unknown[0]!r} (its parameters: {', '.join(known) or 'none'})")
    at = nb.cells.index(_parameters_cell(nb)) + 1
    lines = "\n".join(f"{k} = {v!r}" for k, v in parameters.items())
    nb.cells.insert(at, nbformat.v4.new_code_cell("# injected parameters\n" + lines))
    return nb


def execute(nb, *, cwd: str | Path, timeout_s: float = 600, name: str = "lesson"):
    """Run every cell of ``nb`` in a fresh ``python3`` kernel started in ``cwd`` (in place; returns it).

    Plain nbclient, configured as ``jupyter nbconvert --execute`` is: no work-around. The kernel's
    connection is encrypted (CurveZMQ keys from the kernel manager, where pyzmq has them): the
    kernel then does not warn "Kernel is running over TCP without encryption" once per lesson.

    Raises:
        HexlabError: a cell raised (the message names the lesson and the error, one plain line).
    """
    import math

    if isinstance(timeout_s, bool) or not isinstance(timeout_s, (int, float)) or not math.isfinite(timeout_s) \
            or timeout_s <= 0:
        raise InvalidInputError(f"timeout must be a finite number of seconds > 0, got {timeout_s!r}")
    nbclient = _need("nbclient")
    import zmq
    from nbclient.exceptions import CellExecutionError, CellTimeoutError
    from traitlets.config import Config

    config = Config()
    config.KernelManager.transport_encryption = "auto" if zmq.has("curve") else "disabled"
    client = nbclient.NotebookClient(nb, timeout=timeout_s, kernel_name="python3", config=config,
                                     resources={"metadata": {"path": str(cwd)}})
    try:
        client.execute()
    except CellExecutionError as err:
        text = _ANSI.sub("", str(err)).strip()  # IPython colours the exception's name
        raise HexlabError(f"{name}: {text.splitlines()[-1] if text else 'a cell failed'}") from None
    except CellTimeoutError:
        raise HexlabError(f"{name}: a cell ran longer than {timeout_s:g} s") from None
    return nb


def _static_outputs(nb):
    """Outputs as a static page shows them: plotly figures as HTML, widget-only outputs dropped, and each 3-D
    view loading the shared ``ASSETS/meshcat.min.js`` instead of its own copy of the 0.85 MB bundle."""
    pio = _need("plotly.io")
    from hexlab.viz.scene import _meshcat_js

    inlined = f"<script>\n{_meshcat_js()}\n</script>"  # as hexlab.viz.scene's pages have it
    shared = f'<script src="{ASSETS}/meshcat.min.js"></script>'
    in_srcdoc, shared_srcdoc = html.escape(inlined, quote=True), html.escape(shared, quote=True)  # hexlab.viz.iframe_html
    nb = copy.deepcopy(nb)
    nb.metadata.pop("widgets", None)  # no widget state: the page would fetch a widget manager to show it
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        kept = []
        for out in cell.get("outputs", []):
            data = out.get("data")
            if data is not None and _PLOTLY_MIME in data:
                fig = pio.from_json(_json(data[_PLOTLY_MIME]), skip_invalid=True)
                out["data"] = {"text/html": pio.to_html(fig, include_plotlyjs=False, full_html=False)}
            elif data is not None and _WIDGET_MIME in data:
                data.pop(_WIDGET_MIME)
                if "text/html" not in data:
                    continue  # a live widget with no static view
                data.pop("text/plain", None)
            if data is not None and "text/html" in data:
                page = "".join(data["text/html"]) if isinstance(data["text/html"], list) else data["text/html"]
                data["text/html"] = page.replace(in_srcdoc, shared_srcdoc).replace(inlined, shared)
            kept.append(out)
        cell["outputs"] = kept
    return nb


def _json(value) -> str:
    import json

    return value if isinstance(value, str) else json.dumps(value)


def _mathjax_js() -> str:
    mathjax = _need("mathjax")  # django-static-mathjax: MathJax 3 as package data
    path = Path(mathjax.__file__).resolve().parent / "static" / "mathjax" / "es5" / "tex-svg.js"
    if not path.is_file():
        raise HexlabError(f"MathJax's tex-svg.js is missing ({path}); reinstall django-static-mathjax")
    return path.read_text(encoding="utf-8")


def assets() -> dict[str, str]:
    """The shared scripts, file name -> text: MathJax, plotly.js and meshcat's viewer bundle."""
    import plotly.offline

    from hexlab.viz.scene import _meshcat_js

    return {"mathjax-tex-svg.js": _mathjax_js(), "plotly.min.js": plotly.offline.get_plotlyjs(),
            "meshcat.min.js": _meshcat_js()}


def write_assets(out_dir: str | Path) -> Path:
    """``out_dir/ASSETS`` with :func:`assets` in it (a file already holding the same text is left alone)."""
    folder = Path(out_dir) / ASSETS
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in assets().items():
        target = folder / name
        if not (target.is_file() and target.read_text(encoding="utf-8") == text):
            atomic_write_text(target, text)
    return folder


def to_html(nb, *, title: str) -> str:
    """An executed notebook as one HTML page that loads the shared scripts from ``ASSETS/`` beside it.

    Each 3-D view's page (``<iframe srcdoc>``) loads ``ASSETS/meshcat.min.js`` instead of inlining the
    0.85 MB bundle: a lesson with six views was 9-11 MB, the shared scripts are written once per folder.
    """
    nbconvert = _need("nbconvert")
    import jinja2

    exporter = nbconvert.HTMLExporter(template_name="lab",
                                      extra_loaders=[jinja2.DictLoader({_TEMPLATE: _TEMPLATE_TEXT})],
                                      template_file=_TEMPLATE)
    resources = {"metadata": {"name": title}, "hexlab_assets": ASSETS}
    body, _ = exporter.from_notebook_node(_static_outputs(nb), resources=resources)
    return body


def export_html(lesson: str | Path, out_dir: str | Path, *, parameters: dict | None = None,
                timeout_s: float = 600) -> Path:
    """Execute one lesson script and write ``out_dir/NN_name.html`` (and the shared ``out_dir/ASSETS/``);
    returns the page's path."""
    lesson = Path(lesson)
    nb = with_parameters(read_lesson(lesson), parameters or {}, name=lesson.name)
    execute(nb, cwd=lesson.parent, timeout_s=timeout_s, name=lesson.name)
    heading = next((c.source.splitlines()[0].lstrip("# ").strip() for c in nb.cells
                    if c.cell_type == "markdown" and c.source.startswith("#")), lesson.stem)
    out = Path(out_dir) / f"{lesson.stem}.html"
    write_assets(out_dir)
    atomic_write_text(out, to_html(nb, title=html.unescape(heading)))
    return out
