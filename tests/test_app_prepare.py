"""apps/prepare.py: the model made ready once per process, every step and every compiled kernel said out loud."""

from __future__ import annotations

import subprocess
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "apps"))
prepare = pytest.importorskip("prepare")


def test_the_setup_step_prints_each_step_and_the_total():
    """`.ci/setup` runs it: one line per step on stderr, then the total and whether anything was compiled."""
    result = subprocess.run([sys.executable, str(ROOT / "apps" / "prepare.py")], capture_output=True, text=True,
                            timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    lines = result.stderr.splitlines()
    steps = [line for line in lines if line.startswith("prepare: [")]
    assert [line.split(":")[1].strip() for line in steps] == [
        f"[{i}/{len(prepare.STEPS)}] {label}" for i, (label, _) in enumerate(prepare.STEPS, 1)]
    assert lines[-1].startswith("prepare: ready in ") and lines[-1].endswith(
        ("(every kernel loaded from numba's cache)", "compiled and cached)")), lines[-1]
    assert not result.stdout


def test_a_kernel_numba_compiles_is_named_as_it_starts():
    from numba import njit
    from numba.core import event

    module = types.ModuleType("hexlab._prepare_test")
    exec("def twice(x):\n    return 2 * x\n", module.__dict__)
    kernel = njit(module.twice)  # no cache: compiled at the first call
    seen, progress = [], prepare.Progress()
    listener = prepare._listener(progress, seen.append)
    event.register("numba:compile", listener)
    try:
        assert kernel(21) == 42
    finally:
        event.unregister("numba:compile", listener)
    assert seen == ["compiling hexlab._prepare_test.twice (not in numba's cache: once after an install or an edit)"]
    assert progress.compiled == ["hexlab._prepare_test.twice"] and progress.compiling == ""
