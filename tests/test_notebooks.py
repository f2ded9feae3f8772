"""The classroom lessons: Jupytext percent scripts paired with clean .ipynb files, run headless.

Every ``notebooks/NN_*.py`` is a lesson (:func:`hexlab.lessons.find_lessons`). Each is
executed with plain nbclient -- configured as ``jupyter nbconvert --execute`` is, with no
work-around -- in a fresh ``python3`` kernel, with its ``parameters`` cell followed by
:data:`SHRINK`'s values and with every collapsed solution's code run as a cell.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import nbformat
import pytest

from hexlab.lessons import execute, find_lessons, parameter_names, read_lesson, with_parameters

jupytext = pytest.importorskip("jupytext")

ROOT = Path(__file__).resolve().parent.parent
NB_DIR = ROOT / "notebooks"
LESSONS = [p.name for p in find_lessons(NB_DIR)]
#: The first five lessons (others, e.g. 06 and 07, are picked up from the folder as they arrive).
CORE = ["01_static_model.py", "02_dynamic_model.py", "03_fitness_strategies.py", "04_genetic_algorithm.py",
        "05_ablation_study.py"]
#: Run lengths for the tests (the lessons' own defaults are for class); a lesson not listed runs as written.
SHRINK = {
    "01_static_model.py": {"N_RANDOM_POSES": 300},
    "02_dynamic_model.py": {"GENERATIONS": 5, "CYCLES": 2},
    "03_fitness_strategies.py": {"GENERATIONS": 5, "N_RANDOM": 100},
    "04_genetic_algorithm.py": {"GENERATIONS": 5, "SEEDS": 2},
    "05_ablation_study.py": {"GENERATIONS": 3, "SEEDS": 3},
    "06_illumination.py": {"EVALUATIONS": 600},
}
CELL_TIMEOUT_S = 300
SOLUTION = re.compile(r"<details>.*?```python\n(.*?)\n```.*?</details>", re.S)
#: hexlab modules a lesson may import (their public names only).
PUBLIC_MODULES = {"hexlab", "hexlab.extras", "hexlab.viz", "hexlab.fitness", "hexlab.evolution", "hexlab.readings", "hexlab.runs",
                  "hexlab.study"}


def _code(nb) -> list[str]:
    return [c.source for c in nb.cells if c.cell_type == "code"] + [
        m for c in nb.cells if c.cell_type == "markdown" for m in SOLUTION.findall(c.source)
    ]


def test_every_lesson_is_found():
    assert set(CORE) <= set(LESSONS), LESSONS
    assert set(SHRINK) <= set(LESSONS)
    stray = sorted(p.name for p in NB_DIR.glob("[0-9][0-9]_*.ipynb") if p.with_suffix(".py").name not in LESSONS)
    assert not stray, f"notebooks without a percent script: {stray} (jupytext --set-formats ipynb,py:percent)"


@pytest.mark.parametrize("name", LESSONS)
def test_script_and_notebook_are_paired(name):
    """The .py is a percent script whose paired .ipynb holds the same cells, without outputs."""
    script = NB_DIR / name
    assert script.read_text(encoding="utf-8").count("\n# %%") >= 5, f"{name} is not a Jupytext percent script"
    paired = script.with_suffix(".ipynb")
    assert paired.is_file(), f"{name} has no paired {paired.name}: run `jupytext --sync {name}`"
    from_py, from_ipynb = read_lesson(script), nbformat.read(paired, as_version=4)
    assert from_ipynb.metadata.get("jupytext", {}).get("formats") == "ipynb,py:percent", f"{paired.name} is not paired"
    assert [(c.cell_type, c.source) for c in from_py.cells] == [(c.cell_type, c.source) for c in from_ipynb.cells], (
        f"{name} and {paired.name} differ: run `jupytext --sync notebooks/{name}`")
    for i, cell in enumerate(from_ipynb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{paired.name} cell {i} has outputs; clear them before committing"
            assert cell.execution_count is None, f"{paired.name} cell {i} has an execution count"
    assert "widgets" not in from_ipynb.metadata, f"{paired.name} stores widget state"


@pytest.mark.parametrize("name", LESSONS)
def test_lesson_structure(name):
    """A parameters cell, plotly and a 3-D view; the five core lessons also widgets and 2+ solved exercises."""
    nb = read_lesson(NB_DIR / name)
    assert set(SHRINK.get(name, {})) <= set(parameter_names(nb)), f"{name}: parameters cell lacks {SHRINK[name]}"
    source = "\n".join(_code(nb))
    markdown = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    assert "plotly" in source or "viz." in source, f"{name}: no figures"
    assert not re.search(r"\binteract(ive_output)?\(|widgets\.Output\(", source), (
        f"{name}: uses interact / Output widgets, whose capture stalls headless runs (use notebooks/explore.py)")
    if name in CORE:
        for needle in ("ipywidgets", "plotly"):
            assert needle in source, f"{name}: no {needle}"
        assert re.search(r"viz\.(display|iframe)_html\(", source), f"{name}: no 3-D view"
        exercises = [c for c in nb.cells if c.cell_type == "markdown" and c.source.startswith("### Exercise")]
        solutions = [c for c in nb.cells if c.cell_type == "markdown" and SOLUTION.search(c.source)]
        assert len(exercises) >= 2 and len(solutions) == len(exercises), f"{name}: exercises need solutions"
        assert "$$" in markdown, f"{name}: no equations"


@pytest.mark.parametrize("name", LESSONS)
def test_only_public_hexlab_names(name):
    source = "\n".join(_code(read_lesson(NB_DIR / name)))
    imported = set(re.findall(r"^\s*(?:from|import)\s+(hexlab[\w.]*)", source, re.M))
    assert imported <= PUBLIC_MODULES, f"{name} imports {sorted(imported - PUBLIC_MODULES)}"
    private = re.findall(r"\b(?:hexlab|viz|fitness|evolution)\.(_\w+)", source)
    private += re.findall(r"^\s*from\s+hexlab[\w.]*\s+import\s+.*\b(_\w+)", source, re.M)
    assert not private, f"{name} uses private names {private}"


def prepared(name: str) -> nbformat.NotebookNode:
    """The lesson with shrunk parameters injected and its solutions turned into code cells."""
    nb = with_parameters(read_lesson(NB_DIR / name), SHRINK.get(name, {}), name=name)
    cells = []
    for cell in nb.cells:
        cells.append(cell)
        if cell.cell_type == "markdown":
            cells += [nbformat.v4.new_code_cell(src) for src in SOLUTION.findall(cell.source)]
    nb.cells = cells
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"t{i:03d}"
    return nb


@pytest.mark.notebooks
@pytest.mark.slow
@pytest.mark.parametrize("name", LESSONS)
def test_lesson_executes(name):
    nb = prepared(name)
    start = time.perf_counter()
    execute(nb, cwd=NB_DIR, timeout_s=CELL_TIMEOUT_S, name=name)  # raises HexlabError naming the failing cell
    print(f"{name}: executed {len(nb.cells)} cells in {time.perf_counter() - start:.1f} s")
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors


@pytest.mark.notebooks
def test_lesson_without_its_optional_extra_says_how_to_add_it():
    """Lesson 6 in an environment without pyribs: one line naming the extra and the clone's command."""
    from hexlab.errors import HexlabError

    nb = read_lesson(NB_DIR / "06_illumination.py")
    upto = next(i for i, c in enumerate(nb.cells) if "extras.require" in c.source)
    nb.cells = [nbformat.v4.new_code_cell("import sys\nsys.modules['ribs'] = None  # as if pyribs were not installed"),
                *nb.cells[:upto + 1]]
    with pytest.raises(HexlabError) as err:
        execute(nb, cwd=NB_DIR, timeout_s=CELL_TIMEOUT_S, name="06_illumination.py")
    assert str(err.value) == ("06_illumination.py: InvalidInputError: Lesson 6 needs the optional 'illumination' "
                              "extra (ribs not installed): run `pip install -e '.[illumination]'` in the hexlab "
                              "repository")


def test_exported_pages_share_one_copy_of_the_big_scripts(tmp_path):
    """A page's 3-D views load lesson-assets/meshcat.min.js (written once per folder) instead of a copy each."""
    import numpy as np

    import hexlab
    from hexlab import lessons, viz

    pose = hexlab.static_pose(hexlab.default_robot(), np.zeros((6, 3)))
    view = viz.iframe_html(viz.pose_html(pose.points, pose.support))
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# A page\n\n$$x^2$$"),
                                         nbformat.v4.new_code_cell("view")])
    nb.cells[1].outputs = [nbformat.v4.new_output("display_data", data={"text/html": view})] * 3  # three views
    page = lessons.to_html(nb, title="A page")
    assert len(view) > 900_000 and len(page) < 800_000, len(page)  # (three copies inlined: over 2.7 MB)
    assert page.count("lesson-assets/meshcat.min.js") == 3
    assert '<script src="lesson-assets/plotly.min.js"></script>' in page
    assert '<script src="lesson-assets/mathjax-tex-svg.js"></script>' in page
    folder = lessons.write_assets(tmp_path)
    assert sorted(p.name for p in folder.iterdir()) == ["mathjax-tex-svg.js", "meshcat.min.js", "plotly.min.js"]
    assert (folder / "meshcat.min.js").read_text(encoding="utf-8") == viz.scene._meshcat_js()
