"""What a record says about its numbers: the model version (refused on resume when it differs) and the machine's
floating-point code (provenance only: since model version 2 a run resumed on other code continues exactly)."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys

import numpy as np
import pytest

from hexlab.numerics import MODEL_VERSION, libm_probe, model_version, numerics, probe_values

NO_FMA_LIBM = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}
NUMPY_BASELINE = {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"}
OTHER_MACHINE = {**NO_FMA_LIBM, **NUMPY_BASELINE}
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
    assert model_version({}) == 1 and model_version({"model_version": MODEL_VERSION}) == MODEL_VERSION
    assert model_version({"model_version": "2"}) == -1 and model_version({"model_version": True}) == -1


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


def deterministic(path) -> list:
    """The log rows of a run without their wall-clock fields."""
    rows = [json.loads(line) for line in (path / "generations.jsonl").read_text().splitlines()]
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


@numpy_v3
@glibc_fma
def test_a_run_resumed_on_other_floating_point_code_continues_exactly(tmp_path):
    run, straight = tmp_path / "run", tmp_path / "straight"
    hexlab("evolve", "--generations", "30", "--population", "20", "--seed", "3", "--quiet", "--out", straight)
    hexlab("evolve", "--generations", "12", "--population", "20", "--seed", "3", "--quiet", "--out", run)
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["sessions"][0]["numerics"] == numerics() and manifest["model_version"] == MODEL_VERSION
    moved = hexlab("resume", run, "--generations", "30", "--quiet", env=OTHER_MACHINE)
    assert moved.stderr == ""  # nothing to warn about
    sessions = json.loads((run / "manifest.json").read_text())["sessions"]
    assert sessions[1]["numerics"]["libm_probe"] != sessions[0]["numerics"]["libm_probe"]
    assert deterministic(run) == deterministic(straight)
    state = [{k: v for k, v in json.loads((folder / "checkpoint.json").read_text())["state"].items() if k != "elapsed_s"}
             for folder in (run, straight)]
    assert state[0] == state[1]  # population, fitness and the RNG streams, bit for bit (as JSON's exact floats)


@numpy_v3
@glibc_fma
def test_a_map_resumed_on_other_floating_point_code_continues_exactly(tmp_path):
    out, straight = tmp_path / "map", tmp_path / "straight"
    hexlab("illuminate", "--evaluations", "80", "--batch-size", "20", "--seed", "1", "--quiet", "--out", straight)
    hexlab("illuminate", "--evaluations", "40", "--batch-size", "20", "--seed", "1", "--quiet", "--out", out)
    moved = hexlab("illuminate", "--resume", out, "--evaluations", "80", "--quiet", env=OTHER_MACHINE)
    assert moved.stderr == ""
    assert (out / "archive.npz").read_bytes() == (straight / "archive.npz").read_bytes()


#: ``hexlab`` as a model-version-1 hexlab would run it: every record it writes says model version 1.
AS_MODEL_1 = "import sys, hexlab.numerics as n; n.MODEL_VERSION = 1; sys.argv[0] = 'hexlab'; from hexlab.cli import run; run()"


@pytest.mark.parametrize("kind", ["run", "map"])
def test_a_record_of_another_model_version_is_refused_on_resume_in_one_line(tmp_path, kind):
    out = tmp_path / kind
    make = ["evolve", "--generations", "2", "--population", "8", "--seed", "3"] if kind == "run" else \
        ["illuminate", "--evaluations", "40", "--batch-size", "20", "--seed", "1"]
    subprocess.run([sys.executable, "-c", AS_MODEL_1, *make, "--quiet", "--out", str(out)], check=True, timeout=120)
    assert json.loads((out / "manifest.json").read_text())["model_version"] == 1
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    proc = hexlab(*(["resume", out] if kind == "run" else ["illuminate", "--resume", out]), check=False)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert f"model version 1 and this hexlab computes model version {MODEL_VERSION}" in proc.stderr
    assert f"--out {out}-model{MODEL_VERSION}" in proc.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    assert "model version 1 (this hexlab computes model version" in hexlab("show", out).stdout
