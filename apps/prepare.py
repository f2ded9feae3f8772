"""Get the app's model ready: import the libraries and load (or compile) every numba kernel, once per process.

* ``.ci/setup app`` runs ``python apps/prepare.py``: on a fresh clone numba compiles every kernel
  here (a minute or two) and caches it, so that the first ``hexlab app`` only loads the cache;
* ``hexlab app`` runs :func:`prepare` in a thread as the server starts, before anyone opens the page;
* the first page visit (``hexlab_app.py``) waits for it, with a progress bar naming the step.

Each step is reported as it ends (the terminal's lines, the page's bar); a kernel numba has to
compile, because its cache is missing or stale, is reported as it starts ("compiling ..."), so
nothing that takes seconds is silent. No Streamlit here: the module is plain Python.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field


def _libraries() -> None:
    import numpy  # noqa: F401
    import pandas  # noqa: F401
    import plotly.graph_objects  # noqa: F401

    import hexlab  # noqa: F401
    import hexlab.viz  # noqa: F401


def _static() -> None:
    import numpy as np

    import hexlab

    robot = hexlab.default_robot()
    hexlab.static_pose(robot, np.zeros((6, 3)))
    hexlab.static_pose(robot, np.zeros((2, 6, 3)))


def _walk() -> None:
    import hexlab

    hexlab.simulate(hexlab.default_robot(), hexlab.load_preset("tripod"), cycles=1)


def _batch() -> None:
    import numpy as np

    import hexlab

    robot = hexlab.default_robot()
    summary = hexlab.evaluate_gaits(robot, np.random.default_rng(0).integers(0, robot.states, size=(8, 18, 9)))
    for name in hexlab.fitness.strategy_names():
        hexlab.fitness.get_strategy(name)(summary)


def _ga() -> None:
    import hexlab

    robot = hexlab.default_robot()
    score = hexlab.get_strategy("paper")
    ga = hexlab.GeneticAlgorithm(hexlab.GAConfig(population_size=10, generations=1),
                                 lambda states: score(hexlab.evaluate_gaits(robot, states)).total, seed=0)
    ga.step(ga.init())


def _figures() -> None:
    import numpy as np

    from hexlab.viz import path_figure

    path_figure({"warm-up": np.zeros((2, 2))})


#: (what the step loads, function): in the order a first Pose page and a first Start need them.
STEPS: list[tuple[str, Callable[[], None]]] = [
    ("libraries (numpy, pandas, plotly, hexlab)", _libraries),
    ("the static model's kernels", _static),
    ("the walk's kernels", _walk),
    ("the batch evaluation and fitness kernels", _batch),
    ("the genetic algorithm", _ga),
    ("the figures", _figures),
]


@dataclass
class Progress:
    """Where :func:`prepare` is; read by the page (any thread) while it runs."""

    step: int = 0  # steps finished
    label: str = ""  # the step running (or the last one)
    compiling: str = ""  # the kernel numba is compiling now, if any
    compiled: list[str] = field(default_factory=list)  # kernels compiled (not found in numba's cache)
    started: float = 0.0  # time.monotonic() at the start
    seconds: float | None = None  # total, once done
    error: str | None = None

    @property
    def total(self) -> int:
        return len(STEPS)

    @property
    def done(self) -> bool:
        return self.seconds is not None


_LOCK = threading.Lock()
PROGRESS = Progress()


def _listener(progress: Progress, report: Callable[[str], None]):
    """A numba listener of "numba:compile" events (a cache miss): reports the outermost hexlab function compiled."""
    from numba.core import event

    class CompileListener(event.Listener):
        depth = 0  # compiles nest (a kernel compiles its callees); numba's compiler lock serialises them

        def on_start(self, ev) -> None:
            self.depth += 1
            dispatcher = ev.data["dispatcher"]
            name = f"{dispatcher.py_func.__module__}.{dispatcher.py_func.__qualname__}"
            if self.depth == 1 and name.startswith("hexlab."):
                progress.compiling = name
                progress.compiled.append(name)
                report(f"compiling {name} (not in numba's cache: once after an install or an edit)")

        def on_end(self, ev) -> None:
            self.depth -= 1
            if self.depth == 0:
                progress.compiling = ""

    return CompileListener()


def prepare(report: Callable[[str], None] | None = None) -> Progress:
    """Run every step once per process (later calls wait for the first and return at once).

    ``report(line)`` is called as each step ends and as a kernel starts compiling.
    """
    with _LOCK:
        if PROGRESS.done:
            return PROGRESS
        say = report or (lambda line: None)
        PROGRESS.started = time.monotonic()
        from numba.core import event

        # kept for the process's life: a kernel compiled later (a page's new argument types) is reported too
        event.register("numba:compile", _listener(PROGRESS, say))
        try:
            for i, (label, step) in enumerate(STEPS):
                PROGRESS.label = label
                begun = time.monotonic()
                step()
                PROGRESS.step = i + 1
                say(f"[{i + 1}/{len(STEPS)}] {label}: {time.monotonic() - begun:.1f} s")
        except Exception as err:  # noqa: BLE001 -- reported; the page shows it and the first use fails loudly
            PROGRESS.error = f"{type(err).__name__}: {err}"
            raise
        finally:
            PROGRESS.seconds = time.monotonic() - PROGRESS.started
        compiled = len(PROGRESS.compiled)
        say(f"ready in {PROGRESS.seconds:.1f} s " + (f"({compiled} kernel{'s' * (compiled != 1)} compiled and cached)"
                                                     if compiled else "(every kernel loaded from numba's cache)"))
        return PROGRESS


def main() -> None:
    """``python apps/prepare.py``: prepare with one line per step on stderr."""
    prepare(lambda line: print(f"prepare: {line}", file=sys.stderr, flush=True))


if __name__ == "__main__":
    main()
