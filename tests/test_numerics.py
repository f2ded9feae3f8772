"""What a record says about the machine's floating-point code, and the note when a run moves machines."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys

import numpy as np
import pytest

from hexlab.numerics import differences, libm_probe, numerics, probe_values, started_on

NO_FMA_LIBM = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}
NUMPY_BASELINE = {"NPY_DISABLE_CPU_FEATURES": "X86_V3"}
glibc_fma = pytest.mark.skipif(
    platform.machine() != "x86_64" or platform.libc_ver()[0] != "glibc"
    or "fma" not in open("/proc/cpuinfo").read().split(), reason="needs glibc on an x86-64 CPU with FMA")
numpy_v3 = pytest.mark.skipif("X86_V3" not in numerics()["numpy_simd"], reason="needs numpy's X86_V3 loops")


def child_numerics(env: dict[str, str]) -> dict:
    code = "import json; from hexlab.numerics import numerics; print(json.dumps(numerics()))"
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True, text=True,
                         check=True, timeout=60).stdout
    return json.loads(out)


def test_numerics_is_json_and_this_process_matches_itself():
    here = numerics()
    assert json.loads(json.dumps(here)) == here
    assert set(here) == {"machine", "numba", "llvmlite", "numba_cpu", "numpy", "numpy_simd", "libc", "libm_probe"}
    assert differences(here) == []
    assert differences({**here, "numba_cpu": "other"}) == ["numba_cpu"]
    assert differences(None) == [] and differences("x") == []  # older records hold none: nothing to say
    assert started_on({"sessions": [{"numerics": here}, {}]}) == here
    assert started_on({}) is None and started_on({"sessions": []}) is None and started_on({"sessions": [1]}) is None


@glibc_fma
def test_the_libm_probe_tells_the_c_librarys_fma_and_plain_builds_apart():
    other = child_numerics(NO_FMA_LIBM)
    assert other["libm_probe"] != libm_probe()
    code = "import json; from hexlab.numerics import probe_values; print(json.dumps(probe_values()))"
    plain = np.array(json.loads(subprocess.run([sys.executable, "-c", code], env={**os.environ, **NO_FMA_LIBM},
                                               capture_output=True, text=True, check=True, timeout=60).stdout))
    fma = np.array(probe_values())
    differ = (plain != fma).reshape(3, -1).sum(axis=1)
    assert differ.tolist() == [5, 5, 2]  # sines, cosines, arctangents: what hexlab.numerics.libm_probe says
    ulps = np.abs(plain - fma)[plain != fma] / np.spacing(np.abs(fma[plain != fma]))
    assert ulps.max() == 1.0
    assert {k for k in other if other[k] != numerics()[k]} == {"libm_probe"}
    assert child_numerics({})["libm_probe"] == libm_probe()  # the probe itself is the same from run to run


def hexlab(*args, env=None, check=True):
    proc = subprocess.run([sys.executable, "-m", "hexlab", *map(str, args)], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=120)
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}: {proc.stderr}")
    return proc


@numpy_v3
def test_a_run_resumed_on_other_numerics_says_so_and_one_resumed_here_does_not(tmp_path):
    run = tmp_path / "run"
    hexlab("evolve", "--generations", "2", "--population", "12", "--seed", "3", "--quiet", "--out", run)
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["sessions"][0]["numerics"] == numerics()
    same = hexlab("resume", run, "--generations", "3", "--quiet")
    assert "note" not in same.stderr and "numerics" not in hexlab("show", run).stdout
    moved = hexlab("resume", run, "--generations", "4", "--quiet", env=NUMPY_BASELINE)
    note = moved.stderr.strip().splitlines()
    assert len(note) == 1 and note[0].startswith("hexlab: note: ") and "(numpy_simd)" in note[0]
    assert "docs/reproducibility.md" in note[0] and "Traceback" not in moved.stderr
    sessions = json.loads((run / "manifest.json").read_text())["sessions"]
    here = numerics()["numpy_simd"]
    assert [s["numerics"]["numpy_simd"] == here for s in sessions] == [True, True, False]
    shown = hexlab("show", run, env=NUMPY_BASELINE).stdout
    assert "numerics: started on a machine that differs from this one in numpy_simd" in shown


@numpy_v3
def test_a_map_resumed_on_other_numerics_says_so(tmp_path):
    out = tmp_path / "map"
    hexlab("illuminate", "--evaluations", "40", "--batch-size", "20", "--seed", "1", "--quiet", "--out", out)
    moved = hexlab("illuminate", "--resume", out, "--evaluations", "60", "--quiet", env=NUMPY_BASELINE)
    assert moved.stderr.startswith("hexlab: note: ") and "(numpy_simd)" in moved.stderr
    sessions = json.loads((out / "manifest.json").read_text())["sessions"]
    assert [s["numerics"]["numpy_simd"] == numerics()["numpy_simd"] for s in sessions] == [True, False]
