"""numba's machine-code cache never outlives an edit of a kernel that another module's kernels call (hexlab.jit)."""

from __future__ import annotations

import importlib
import os
import pkgutil
import shutil
import subprocess
import sys
from pathlib import Path

import numba
import pytest

import hexlab
from hexlab import jit

ROOT = Path(__file__).resolve().parent.parent


def test_every_cached_function_of_hexlab_is_checked_against_all_kernel_modules():
    assert jit.LOCATOR_INSTALLED
    functions = []
    for info in pkgutil.iter_modules(hexlab.__path__):
        if info.name == "__main__":  # the command itself
            continue
        module = importlib.import_module(f"hexlab.{info.name}")
        functions += [(module.__name__, name, obj) for name, obj in vars(module).items()
                      if isinstance(obj, numba.core.registry.CPUDispatcher) and obj.__module__ == module.__name__]
    assert len(functions) > 30
    for module, name, dispatcher in functions:
        locator = getattr(getattr(dispatcher._cache, "_impl", None), "_locator", None)
        assert isinstance(locator, jit.KernelCacheLocator), f"{module}.{name} is cached by {type(locator).__name__}"


def test_the_stamp_covers_the_modules_that_compile_code_and_only_them(tmp_path):
    kernels = tmp_path / "kernels.py"
    kernels.write_text("from hexlab.jit import kernel\n")
    other = tmp_path / "other.py"
    other.write_text("x = 1\n")

    def stamp():  # as a new process works it out
        jit.kernel_sources_stamp.cache_clear()
        return jit.kernel_sources_stamp(tmp_path)

    first = stamp()
    other.write_text("x = 2  # a longer line\n")
    assert stamp() == first
    kernels.write_text("from hexlab.jit import kernel  # edited\n")
    edited = stamp()
    assert edited != first
    (tmp_path / "more.py").write_text("from numba import njit\n")
    assert stamp() not in (first, edited)


@pytest.mark.slow
def test_an_edit_of_a_called_kernel_is_compiled_into_its_callers(tmp_path):
    """The walk (hexlab.motion) is compiled with kinematics' leg points inside it: after an edit of
    kinematics.py, a process must not load the walk's machine code built from the old source."""
    shutil.copytree(ROOT / "hexlab", tmp_path / "hexlab", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "data").symlink_to(ROOT / "data")
    probe = ("import hexlab\n"
             f"assert hexlab.__file__.startswith({str(tmp_path)!r})\n"
             "sim = hexlab.simulate(hexlab.default_robot(), hexlab.load_preset('tripod'))\n"
             "print(repr(float(sim.trajectory.points[-1, 0, 2, 2])))\n")  # a knee's height, from leg_points_kernel
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def knee_z() -> float:
        done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=tmp_path, env=env,
                              timeout=300)
        assert done.returncode == 0, done.stderr
        return float(done.stdout)

    before = knee_z()
    source = tmp_path / "hexlab" / "kinematics.py"
    line = "    kx, ky, kz = hx + femur * c1 * ca, hy + femur * c1 * sa, femur * s1\n"
    assert line in source.read_text()
    source.write_text(source.read_text().replace(line, line.rstrip("\n") + " + 1000.0\n"))
    assert knee_z() == pytest.approx(before + 1000.0, abs=1e-9)  # the old machine code kept it at `before`
