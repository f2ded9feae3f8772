"""Illumination throughput: MAP-Elites evaluations per second, archive insertion included.

Run: ``.venv/bin/python benchmarks/bench_illumination.py [--evaluations 100000] [--json out.json]``

Measured in the same run, so the ratios hold on a loaded machine: the bare batched
evaluation (``evaluate_gaits`` of random gaits, batches of the same size) and full
MAP-Elites runs (ask, mutate, evaluate, descriptors, quality, pyribs insertion) on
the ``travel`` grid and the ``duty`` CVT. Recorded in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

import hexlab
from hexlab.illumination import Illumination, IlluminationConfig


def bare_rate(batch: int, evaluations: int) -> float:
    robot = hexlab.default_robot()
    rng = np.random.default_rng(0)
    hexlab.evaluate_gaits(robot, rng.integers(0, 20, (batch, 18, 9)))  # compile / warm
    start = time.perf_counter()
    done = 0
    while done < evaluations:
        hexlab.evaluate_gaits(robot, rng.integers(0, 20, (batch, 18, 9)))
        done += batch
    return done / (time.perf_counter() - start)


def illumination_seconds(descriptor: str, batch: int, evaluations: int) -> tuple[float, float]:
    warm = Illumination(IlluminationConfig(descriptor=descriptor, evaluations=2 * batch, batch_size=batch), seed=0)
    for _ in warm.run():  # compile the kernels (and, for duty, build the CVT) outside the timing
        pass
    ill = Illumination(IlluminationConfig(descriptor=descriptor, evaluations=evaluations, batch_size=batch), seed=1,
                       centroids=warm.centroids)
    start = time.perf_counter()
    for stats in ill.run():
        pass
    return time.perf_counter() - start, stats.coverage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--evaluations", type=int, default=100_000)
    parser.add_argument("--batch-size", type=int, default=1000)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    load = os.getloadavg()[0]
    bare = bare_rate(args.batch_size, min(args.evaluations, 20_000))
    out = {"evaluations": args.evaluations, "batch_size": args.batch_size, "cpus": os.cpu_count(),
           "load_average_1min_at_start": load, "platform": platform.platform(),
           "bare_evaluations_per_s": bare}
    for descriptor in ("travel", "duty"):
        seconds, coverage = illumination_seconds(descriptor, args.batch_size, args.evaluations)
        out[descriptor] = {"seconds": seconds, "evaluations_per_s": args.evaluations / seconds,
                           "share_of_bare_rate": args.evaluations / seconds / bare, "coverage": coverage}
    out["bare_evaluations_per_s_after"] = bare_rate(args.batch_size, min(args.evaluations, 20_000))
    out["load_average_1min_at_end"] = os.getloadavg()[0]
    print(json.dumps(out, indent=2))
    if args.json:
        from hexlab.fileio import atomic_write_json

        atomic_write_json(args.json, out)


if __name__ == "__main__":
    main()
