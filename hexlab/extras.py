"""hexlab's optional extras: what each one installs, whether it is here, and the one line that adds it.

hexlab is used from a clone of its repository (``bash .ci/setup app|notebooks|dev``), so
the command that adds an extra is ``pip install -e '.[NAME]'``, run in the repository.
(``pip install 'hexlab[NAME]'`` would look for a package called hexlab on a registry.)

* ``app``: streamlit (``hexlab app``; the app extra brings ``illumination`` too, for its
  Illuminate and Adapt pages);
* ``notebooks``: jupytext, nbclient, nbconvert, ... (the lessons, ``hexlab lessons --html``);
* ``studies``: distributed, scipy (``hexlab sweep --scheduler``, the statistics);
* ``physics``: mujoco (``hexlab physics``, the MuJoCo cross-checks);
* ``illumination``: ribs, sklearn (MAP-Elites and Intelligent Trial and Error).

``pyproject.toml`` lists the distributions; ``tests/test_extras.py`` checks both lists agree.
Checking is done without importing the modules (``importlib.util.find_spec``).
"""

from __future__ import annotations

import importlib.util

from hexlab.errors import InvalidInputError

#: Extra -> the top-level modules it installs that hexlab imports.
EXTRAS: dict[str, tuple[str, ...]] = {
    "app": ("streamlit",),
    "notebooks": ("jupytext", "nbclient", "nbconvert", "mathjax", "ipywidgets", "anywidget", "ipykernel"),
    "studies": ("distributed", "scipy"),
    "physics": ("mujoco",),
    "illumination": ("ribs", "sklearn"),
}


def install_command(extra: str) -> str:
    """The command that adds ``extra`` to a clone's environment, e.g. ``pip install -e '.[physics]'``."""
    _known(extra)
    return f"pip install -e '.[{extra}]'"


def missing(extra: str) -> list[str]:
    """The modules of ``extra`` that cannot be imported here (empty: the extra is installed)."""
    gone = []
    for module in _known(extra):
        try:
            found = importlib.util.find_spec(module) is not None
        except ValueError:  # sys.modules[module] is None: its import is blocked
            found = False
        if not found:
            gone.append(module)
    return gone


def available(extra: str) -> bool:
    """True if every module of ``extra`` can be imported."""
    return not missing(extra)


def requirement(extra: str, what: str) -> str:
    """One line saying that ``what`` needs ``extra`` and how to add it (for a page, a lesson or an error)."""
    gone = missing(extra) or list(_known(extra))
    return (f"{what} needs the optional '{extra}' extra ({', '.join(gone)} not installed): "
            f"run `{install_command(extra)}` in the hexlab repository")


def require(extra: str, what: str) -> None:
    """Raise :class:`~hexlab.errors.InvalidInputError` with :func:`requirement`'s line if ``extra`` is missing."""
    if not available(extra):
        raise InvalidInputError(requirement(extra, what))


def _known(extra: str) -> tuple[str, ...]:
    try:
        return EXTRAS[extra]
    except KeyError:
        raise InvalidInputError(f"no extra {extra!r} (extras: {', '.join(EXTRAS)})") from None
