"""hexlab.extras: every optional extra is known, and what lacks one says so in one line with the clone's command."""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

import pytest

from hexlab import extras
from hexlab.errors import InvalidInputError

ROOT = Path(__file__).resolve().parent.parent
#: Distribution (pyproject.toml) -> the module it installs, where the two names differ.
MODULE_OF = {"scikit-learn": "sklearn", "django-static-mathjax": "mathjax", "dask": "distributed"}
#: Distributions of an extra that hexlab needs for other tools (JupyterLab itself), not imported by hexlab.
NOT_IMPORTED = {"jupyterlab"}


def test_the_extras_are_pyprojects_and_name_its_modules():
    optional = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert set(extras.EXTRAS) == set(optional) - {"dev"}
    for extra, requirements in optional.items():
        if extra == "dev":
            continue
        names = [re.match(r"[A-Za-z0-9_.-]+", r).group(0) for r in requirements]
        modules = {MODULE_OF.get(n, n.replace("-", "_")) for n in names if n != "hexlab" and n not in NOT_IMPORTED}
        assert modules == set(extras.EXTRAS[extra]), extra
    # the app extra brings what its Illuminate and Adapt pages need
    assert "hexlab[illumination]" in optional["app"]


def test_a_missing_module_is_named_with_the_command_that_adds_it_in_a_clone(monkeypatch):
    monkeypatch.setitem(sys.modules, "ribs", None)  # `import ribs` now fails
    assert extras.missing("illumination") == ["ribs"] and not extras.available("illumination")
    line = extras.requirement("illumination", "The Illuminate page")
    assert line == ("The Illuminate page needs the optional 'illumination' extra (ribs not installed): "
                    "run `pip install -e '.[illumination]'` in the hexlab repository")
    with pytest.raises(InvalidInputError, match=re.escape(line.replace("The Illuminate page", "X"))):
        extras.require("illumination", "X")
    with pytest.raises(InvalidInputError, match="no extra 'ilumination' \\(extras: app, notebooks"):
        extras.install_command("ilumination")


def test_the_library_says_the_same_line(monkeypatch):
    import hexlab

    monkeypatch.setitem(sys.modules, "ribs", None)
    with pytest.raises(InvalidInputError, match=re.escape("run `pip install -e '.[illumination]'` in the hexlab")):
        hexlab.Illumination(hexlab.IlluminationConfig(), seed=1)
