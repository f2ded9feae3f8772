"""The classroom notebooks: committed clean, built from notebooks/build.py, and runnable headless.

Each notebook is executed in a fresh ``python3`` kernel with its ``parameters`` cell
overridden by :data:`SHRINK` (a papermill-style injected cell right after it) and with
every collapsed solution's code inserted as a code cell, so solutions are tested too.

nbclient's Output-widget emulation can stall ``interact`` cells (jupyter/nbclient#312,
see /work/shared/ECOSYSTEM.md); an empty ``widget_registry`` avoids it, and a short
per-cell timeout makes any other stall fail fast.
"""

from __future__ import annotations

import importlib.util
import re
import time
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
NB_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(p.name for p in NB_DIR.glob("[0-9][0-9]_*.ipynb"))
EXPECTED = [
    "01_static_model.ipynb",
    "02_dynamic_model.ipynb",
    "03_fitness_strategies.ipynb",
    "04_genetic_algorithm.ipynb",
    "05_ablation_study.ipynb",
    "07_design_by_hand.ipynb",
]
#: Run lengths for the tests (the notebooks' own defaults are for class).
SHRINK = {
    "01_static_model.ipynb": {"N_RANDOM_POSES": 300},
    "02_dynamic_model.ipynb": {"GENERATIONS": 5, "CYCLES": 2},
    "03_fitness_strategies.ipynb": {"GENERATIONS": 5, "N_RANDOM": 100},
    "04_genetic_algorithm.ipynb": {"GENERATIONS": 5, "SEEDS": 2},
    "05_ablation_study.ipynb": {"GENERATIONS": 3, "SEEDS": 3},
    "07_design_by_hand.ipynb": {"N_DIRECTIONS": 4},
}
CELL_TIMEOUT_S = 90
SOLUTION = re.compile(r"<details>.*?```python\n(.*?)\n```.*?</details>", re.S)
#: hexlab modules a notebook may import (their public names only).
PUBLIC_MODULES = {"hexlab", "hexlab.viz", "hexlab.fitness", "hexlab.evolution", "hexlab.runs", "hexlab.study"}


def _read(name: str) -> nbformat.NotebookNode:
    return nbformat.read(NB_DIR / name, as_version=4)


def _code(nb) -> list[str]:
    return [c.source for c in nb.cells if c.cell_type == "code"] + [
        m for c in nb.cells if c.cell_type == "markdown" for m in SOLUTION.findall(c.source)
    ]


def test_all_lessons_present():
    assert NOTEBOOKS == EXPECTED
    assert set(SHRINK) == set(EXPECTED)


@pytest.mark.parametrize("name", EXPECTED)
def test_committed_without_outputs(name):
    nb = _read(name)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{name} cell {i} has outputs; clear them before committing"
            assert cell.execution_count is None, f"{name} cell {i} has an execution count"
    assert "widgets" not in nb.metadata, f"{name} stores widget state"


def test_notebooks_match_build_script():
    spec = importlib.util.spec_from_file_location("nb_build", NB_DIR / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for name, text in module.render().items():
        assert (NB_DIR / name).read_text(encoding="utf-8") == text, (
            f"{name} differs from notebooks/build.py; run `python notebooks/build.py` (edit build.py, not the .ipynb)"
        )


@pytest.mark.parametrize("name", EXPECTED)
def test_lesson_structure(name):
    """A parameters cell with the shrinkable names, widgets, plotly, the 3-D view, 2+ solved exercises."""
    nb = _read(name)
    params = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    assert len(params) == 1, f"{name}: expected one cell tagged 'parameters'"
    for key in SHRINK[name]:
        assert re.search(rf"^{key}\s*=", params[0].source, re.M), f"{name}: parameters cell lacks {key}"
    source = "\n".join(_code(nb))
    for needle in ("ipywidgets", "viz.display_html(", "plotly"):
        assert needle in source, f"{name}: no {needle}"
    exercises = [c for c in nb.cells if c.cell_type == "markdown" and c.source.startswith("### Exercise")]
    solutions = [c for c in nb.cells if c.cell_type == "markdown" and SOLUTION.search(c.source)]
    assert len(exercises) >= 2 and len(solutions) == len(exercises), f"{name}: exercises need solutions"
    assert "$$" in "\n".join(c.source for c in nb.cells if c.cell_type == "markdown"), f"{name}: no equations"


@pytest.mark.parametrize("name", EXPECTED)
def test_only_public_hexlab_names(name):
    source = "\n".join(_code(_read(name)))
    imported = set(re.findall(r"^\s*(?:from|import)\s+(hexlab[\w.]*)", source, re.M))
    assert imported <= PUBLIC_MODULES, f"{name} imports {sorted(imported - PUBLIC_MODULES)}"
    private = re.findall(r"\b(?:hexlab|viz|fitness|evolution)\.(_\w+)", source)
    private += re.findall(r"^\s*from\s+hexlab[\w.]*\s+import\s+.*\b(_\w+)", source, re.M)
    assert not private, f"{name} uses private names {private}"


def _prepared(name: str) -> nbformat.NotebookNode:
    """The notebook with shrunk parameters injected and solutions turned into code cells."""
    nb = _read(name)
    cells = []
    for cell in nb.cells:
        cells.append(cell)
        if "parameters" in cell.metadata.get("tags", []):
            lines = [f"{k} = {v!r}" for k, v in SHRINK[name].items()]
            cells.append(nbformat.v4.new_code_cell("# injected by tests\n" + "\n".join(lines)))
        elif cell.cell_type == "markdown":
            cells += [nbformat.v4.new_code_cell(src) for src in SOLUTION.findall(cell.source)]
    nb.cells = cells
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"t{i:03d}"
    return nb


@pytest.mark.notebooks
@pytest.mark.slow
@pytest.mark.parametrize("name", EXPECTED)
def test_notebook_executes(name):
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError

    nb = _prepared(name)
    client = NotebookClient(nb, timeout=CELL_TIMEOUT_S, kernel_name="python3", allow_errors=False,
                            resources={"metadata": {"path": str(NB_DIR)}})
    client.widget_registry = {}  # jupyter/nbclient#312: no Output-widget emulation, no stall
    start = time.perf_counter()
    try:
        client.execute()
    except (CellExecutionError, CellTimeoutError) as err:
        pytest.fail(f"{name}: {err}")
    elapsed = time.perf_counter() - start
    print(f"{name}: executed {len(nb.cells)} cells in {elapsed:.1f} s")
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
