"""The model's numbers, bit for bit: a fingerprint of the kernels' outputs that speed work must keep.

The speed work (issue 12) rewrites the walk and support kernels for speed, and
every committed run, study and map is reproduced byte for byte from them. These
digests were taken from the kernels before that rewrite; a change in any bit of
any output -- a summary, a trajectory, a static pose, a GA run -- fails here and
names which. A deliberate change of the model has to update them (and
regenerate the committed records).
"""

import hashlib

import numpy as np
import pytest

import hexlab
from hexlab.damage import COMPARED_DAMAGES, damaged
from hexlab.evolution import GAConfig, GeneticAlgorithm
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


EXPECTED = {
    "summary_random_paper": "234fad962246a4904401c830",
    "summary_random_rigid": "9dcc13f34066886125ceb6e7",
    "summary_near_presets_paper": "e24b97d7b8500ded1fa04d4d",
    "summary_damaged": "0dc146cef8c95ac8b8d1a3ed",
    "support_counts": "bf5c12439f9a2babe43ced49ad338305",
    "trajectories": "f7e1e45b740c62f14eaadcd7",
    "static_poses": "87c569a484057aba5106e862",
    "ga_paper_30": "fd95c9a68da1f8f79dc731fe",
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
        return digest(*(getattr(p, f) for f in p.__dataclass_fields__))
    if name == "ga_paper_30":
        ga = GeneticAlgorithm(GAConfig(), make_evaluator(ROBOT, "paper"), seed=12)
        state = None
        for state in ga.run():
            if state.generation >= 30:
                break
        return digest(state.population, state.fitness, np.array([(h.best, h.mean, h.std, h.worst) for h in state.history]))
    raise KeyError(name)


@pytest.mark.parametrize("name", list(EXPECTED))
def test_kernel_outputs_are_bit_for_bit_the_reference(name):
    assert compute(name) == EXPECTED[name], f"{name}: the kernels' output changed"


if __name__ == "__main__":  # print the digests (to update EXPECTED after a deliberate model change)
    for name in EXPECTED:
        print(f'    "{name}": "{compute(name)}",')
