"""The model's numbers, bit for bit: a fingerprint of the kernels' outputs, for this model version, on any machine.

Every committed run, study and map is reproduced byte for byte from these
kernels, so a change in any bit of any output -- a summary, a trajectory, a
static pose, a GA run -- fails here and names which. Since model version 2 the
numbers do not depend on the CPU (hexlab.trig, docs/reproducibility.md): the
digests are the same on every x86-64 machine, which the slow test checks by
computing them again under each floating-point variant of
docs/reproducibility/measure.py. A deliberate change of the model bumps
``hexlab.numerics.MODEL_VERSION``, adds its digests here and regenerates the
committed records.
"""

import hashlib
from pathlib import Path

import numpy as np
import pytest

import hexlab
from hexlab.damage import COMPARED_DAMAGES, damaged
from hexlab.evolution import GAConfig, GeneticAlgorithm
from hexlab.numerics import MODEL_VERSION
from hexlab.runs import make_evaluator

ROBOT = hexlab.default_robot()


def digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        if isinstance(a, bytes):
            h.update(a)
            continue
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:24]


def summary_digest(s) -> str:
    return digest(*(getattr(s, f) for f in s.__dataclass_fields__))


def random_luts(seed: int, n: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 20, (n, 18, 9))


def near_presets(seed: int, n: int) -> np.ndarray:
    """Gaits a GA meets late in a run: presets with a few genes moved a little."""
    rng = np.random.default_rng(seed)
    base = np.stack([hexlab.load_preset(p).states for p in ("tripod", "ripple", "wave")])
    luts = base[rng.integers(0, 3, n)]
    mask = rng.random(luts.shape) < 0.1
    return np.clip(luts + mask * rng.integers(-2, 3, luts.shape), 0, 19)


#: model version -> output -> digest (the first 24 hex digits of a SHA-256 of the arrays' bytes).
EXPECTED = {
    2: {
        "summary_random_paper": "9f3e0772aabe9214c36c51e1",
        "summary_random_rigid": "6010be9a0ef26c2df4c74f5c",
        "summary_near_presets_paper": "888a3dcfaa8efce202eef998",
        "summary_damaged": "05c48a464b14a8061f8db382",
        "support_counts": "bf5c12439f9a2babe43ced4915f04228",
        "trajectories": "074e37f2020add893e8920f9",
        "static_poses": "f7abb0a2a81226839c6ba1af",
        "ga_paper_30": "8fa012b0762207fcdda47f01",
    },
}


def compute(name: str) -> str:
    if name == "summary_random_paper":
        return summary_digest(hexlab.evaluate_gaits(ROBOT, random_luts(1, 3000), "paper"))
    if name == "summary_random_rigid":
        return summary_digest(hexlab.evaluate_gaits(ROBOT, random_luts(2, 3000), "rigid"))
    if name == "summary_near_presets_paper":
        return summary_digest(hexlab.evaluate_gaits(ROBOT, near_presets(3, 3000), "paper"))
    if name == "summary_damaged":
        return digest(*(summary_digest(hexlab.evaluate_gaits(damaged(ROBOT, d), random_luts(8 + i, 500), rule)).encode()
                        for i, d in enumerate(COMPARED_DAMAGES) for rule in ("paper", "rigid")))
    if name == "support_counts":
        from hexlab.motion import evaluate_gaits_support
        s, counts = evaluate_gaits_support(ROBOT, random_luts(4, 1000))
        return digest(counts) + summary_digest(s)[:8]
    if name == "trajectories":
        parts = []
        luts = np.concatenate([random_luts(5, 20), near_presets(6, 20)])
        for i, lut in enumerate(luts):
            t = hexlab.simulate(ROBOT, lut, cycles=2, motion_rule=("paper", "rigid")[i % 2]).trajectory
            parts += [getattr(t, f) for f in t.__dataclass_fields__ if isinstance(getattr(t, f), np.ndarray)]
        return digest(*parts)
    if name == "static_poses":
        angles = np.random.default_rng(7).uniform(-45.0, 45.0, (40000, 18))
        p = hexlab.static_pose(ROBOT, angles)
        return digest(*(getattr(p, f) for f in ("body_points", "points", "support", "triangle", "normal", "tilt_deg",
                                                "tilt_direction_deg", "height_mm", "stable")))
    if name == "ga_paper_30":
        ga = GeneticAlgorithm(GAConfig(), make_evaluator(ROBOT, "paper"), seed=12)
        state = None
        for state in ga.run():
            if state.generation >= 30:
                break
        return digest(state.population, state.fitness, np.array([(h.best, h.mean, h.std, h.worst) for h in state.history]))
    raise KeyError(name)


@pytest.mark.parametrize("name", list(EXPECTED[MODEL_VERSION]))
def test_kernel_outputs_are_bit_for_bit_the_reference(name):
    assert compute(name) == EXPECTED[MODEL_VERSION][name], f"{name}: the kernels' output changed"


VARIANTS = {  # docs/reproducibility/measure.py's, as this test runs them
    "libm_no_fma": {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"},
    "numpy_baseline": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
    "numba_generic": {"NUMBA_CPU_NAME": "generic"},
}


@pytest.mark.slow
@pytest.mark.parametrize("variant", list(VARIANTS))
def test_the_digests_are_the_same_under_every_floating_point_variant(variant, tmp_path):
    import os
    import subprocess
    import sys

    env = {**os.environ, **VARIANTS[variant]}
    if variant == "numba_generic":
        env["NUMBA_CACHE_DIR"] = str(tmp_path)  # compiled afresh for the generic CPU
    names = ["summary_random_paper", "static_poses", "ga_paper_30"]
    code = ("import sys; sys.path.insert(0, 'tests'); import test_kernel_fingerprint as f; "
            f"print(' '.join(f.compute(n) for n in {names!r}))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                         timeout=900, cwd=Path(__file__).resolve().parents[1]).stdout.split()
    assert out == [EXPECTED[MODEL_VERSION][n] for n in names]


if __name__ == "__main__":  # print the digests (to add a model version's entry to EXPECTED)
    for name in EXPECTED[MODEL_VERSION]:
        print(f'        "{name}": "{compute(name)}",')
