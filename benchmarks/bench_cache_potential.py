"""How much of a GA run's model work a cache of evaluations could skip (counts, not times).

Run: ``.venv/bin/python benchmarks/bench_cache_potential.py [--generations 700] [--seeds 1 2 3] [--json out.json]``

A gait's summary is a pure function of its LUT (and the robot and motion rule),
and a cycle's transition from one LUT column to the next depends on those two
columns only. So an evaluation could be skipped when the same LUT was evaluated
before in the run, and a transition's increments when the same pair of columns
was walked before. This script runs the ``paper`` GA (defaults, population 100)
with an evaluator that counts, over the whole run (generation 0 included):

* ``repeated_gaits_share``: evaluated LUTs that had been evaluated before;
* ``repeated_transition_increments_share``: the cycle's increments (the lead-in
  left out) in transitions, a ``(column j, column j + 1)`` pair, walked before.

The counts are the same on every machine for the same seeds. Figures are in
docs/benchmarks.md (sixth round); ``tests/test_benchmarks_doc.py`` reads them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import hexlab  # noqa: E402
from hexlab.evolution import GAConfig, GeneticAlgorithm  # noqa: E402
from hexlab.fileio import atomic_write_text  # noqa: E402
from hexlab.runs import make_evaluator  # noqa: E402


def count(seed: int, generations: int) -> dict[str, int]:
    """The counts of one run of ``generations`` generations from ``seed``."""
    score = make_evaluator(hexlab.default_robot(), "paper")
    gaits: set[bytes] = set()
    moves: set[bytes] = set()
    n = dict.fromkeys(("gaits", "repeated_gaits", "increments", "repeated_increments"), 0)

    def evaluate(states: np.ndarray) -> np.ndarray:
        for lut in states.astype(np.int64):
            key = lut.tobytes()
            n["gaits"] += 1
            n["repeated_gaits"] += key in gaits
            gaits.add(key)
            for j in range(9):
                a, b = lut[:, j], lut[:, (j + 1) % 9]
                move, steps = a.tobytes() + b.tobytes(), int(np.abs(b - a).max())
                n["increments"] += steps
                n["repeated_increments"] += steps if move in moves else 0
                moves.add(move)
        return score(states)

    for _ in GeneticAlgorithm(GAConfig(generations=generations), evaluate, seed=seed).run():
        pass
    return n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--generations", type=int, default=700)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    runs = {str(seed): count(seed, args.generations) for seed in args.seeds}
    total = {key: sum(run[key] for run in runs.values()) for key in next(iter(runs.values()))}
    doc = {
        "generations": args.generations,
        "runs": runs,
        "repeated_gaits_share": total["repeated_gaits"] / total["gaits"],
        "repeated_transition_increments_share": total["repeated_increments"] / total["increments"],
    }
    text = json.dumps(doc, indent=2) + "\n"
    print(text, end="")
    if args.json:
        atomic_write_text(args.json, text)


if __name__ == "__main__":
    main()
