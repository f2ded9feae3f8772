"""MuJoCo walks per second, batched (today) against one at a time (before issue 23), and the settings check.

Run: ``.venv/bin/python benchmarks/bench_physics.py [--rounds 3] [--json out.json]``
     ``.venv/bin/python benchmarks/bench_physics.py --check [--json out.json]``

**Speed** (default). The gaits are the committed study's 40 best gaits
(docs/study/runs.parquet) and the tripod, ripple and wave presets. Each round walks
all of them ``cycles`` cycles with :func:`hexlab.physics.evaluate_physics` three
ways, in alternation so that the machine's load falls on all three alike:

* ``baseline``: hexlab as it was at ``--baseline`` (default 9db7ad3, before this
  issue), loaded beside today's by ``benchmarks/baseline.py``: one gait after
  another, each a Python loop of ``mj_step`` calls;
* ``threads_1``: today's batch on one thread (``mujoco.rollout``, one shared
  settle, contacts as explicit pairs);
* ``threads_2``: the same on two threads (the machine's two cores).

The figure is **gait-cycles per second**: gaits x cycles / wall seconds; the ratio is
of medians over the rounds. The load average is recorded at the start and end of
each round (the machine is shared). Every walk of today's code is checked to give
the baseline's summary bit for bit (``identical``).

**Settings check** (``--check``). Is the physics the same with a larger time step or
a shorter start? The presets and the two 10-seed best-gait sets (the committed study
and its ``target_mm=10000`` arm: 83 gaits) walk 10 cycles under today's settings
and under each variant; per gait: the distance from the first pose at position 1 to
the end, and whether it fell. A variant passes when every preset and at least 90 %
of the evolved gaits are within 2 % of today's distance, and no gait's fall differs;
the shares within 1 % and 3 % are kept beside it (the threshold's robustness). A
finer step (0.5 ms) is one of the variants: it says how far today's own distances are
from converged.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import hexlab  # noqa: E402
from hexlab.fileio import atomic_write_text  # noqa: E402
from hexlab.physics import PhysicsOptions, _path_summary, evaluate_physics, walk_physics  # noqa: E402

DEFAULT_BASELINE = "9db7ad3"
#: The settings check's variants: name -> PhysicsOptions overrides (today's settings: {}).
VARIANTS = {
    "timestep 0.5 ms": {"timestep_s": 0.0005},
    "timestep 2 ms": {"timestep_s": 0.002},
    "timestep 4 ms": {"timestep_s": 0.004},
    "initial settle 0.25 s": {"initial_settle_s": 0.25},
    "initial settle 0.1 s": {"initial_settle_s": 0.1},
}
TOLERANCE = 0.02
EVOLVED_SHARE = 0.9


def _study_gaits(folder: str) -> np.ndarray:
    import pandas as pd

    runs = pd.read_parquet(ROOT / folder / "runs.parquet").sort_values(["strategy", "seed"])
    return np.stack([np.asarray(json.loads(s), dtype=np.int64) for s in runs["best_states"]])


def _presets() -> np.ndarray:
    return np.stack([hexlab.load_preset(name).states for name in ("tripod", "ripple", "wave")])


def speed(args) -> dict:
    from baseline import load_baseline

    load_baseline(args.baseline)
    base = importlib.import_module("hexlab_base")
    base_physics = importlib.import_module("hexlab_base.physics")
    luts = np.concatenate([_presets(), _study_gaits("docs/study")])
    robot, base_robot = hexlab.default_robot(), base.default_robot()
    out: dict = {"baseline": args.baseline, "gaits": len(luts), "rounds": {}, "identical": {}}
    for cycles in args.cycles:
        walls: dict[str, list[float]] = {"baseline": [], "threads_1": [], "threads_2": []}
        loads = []
        for _ in range(args.rounds):
            loads.append(os.getloadavg()[0])
            t = time.perf_counter()
            before = base_physics.evaluate_physics(base_robot, luts, cycles)
            walls["baseline"].append(time.perf_counter() - t)
            for threads in (1, 2):
                t = time.perf_counter()
                today = evaluate_physics(robot, luts, cycles, threads=threads)
                walls[f"threads_{threads}"].append(time.perf_counter() - t)
                same = all(np.array_equal(getattr(today, k), getattr(before, k)) for k in vars(today))
                out["identical"][f"cycles_{cycles}_threads_{threads}"] = same
            loads.append(os.getloadavg()[0])
        rate = {k: len(luts) * cycles / statistics.median(v) for k, v in walls.items()}
        out["rounds"][f"cycles_{cycles}"] = {
            "wall_s": walls, "gait_cycles_per_s": rate,
            "ratio_threads_1": rate["threads_1"] / rate["baseline"],
            "ratio_threads_2": rate["threads_2"] / rate["baseline"],
            "load_average_1min": loads}
        print(f"{cycles} cycle(s): " + ", ".join(f"{k} {v:.2f} gait-cycles/s" for k, v in rate.items())
              + f"; x{rate['threads_2'] / rate['baseline']:.2f} on 2 threads; load {min(loads):.1f}-{max(loads):.1f}",
              flush=True)
    return out


def _walk(robot, luts, **overrides) -> tuple[np.ndarray, np.ndarray, float]:
    t = time.perf_counter()
    walks = walk_physics(robot, luts, 10, PhysicsOptions(**overrides))
    wall = time.perf_counter() - t
    distance = np.array([_path_summary(w.x_mm, w.y_mm, w.heading_deg, w.height_mm, w.cycle_start)["distance_mm"]
                         for w in walks])
    return distance, np.array([w.fell for w in walks]), wall


def check(args) -> dict:
    robot = hexlab.default_robot()
    presets = _presets()
    evolved = np.concatenate([_study_gaits("docs/study"), _study_gaits("docs/readings-study/target_mm=10000")])
    luts = np.concatenate([presets, evolved])
    is_preset = np.arange(len(luts)) < len(presets)
    ref, ref_fell, ref_wall = _walk(robot, luts)
    print(f"today's settings: {ref_wall:.0f} s, {int(ref_fell.sum())} of {len(luts)} fell", flush=True)
    out = {"gaits": len(luts), "presets": int(is_preset.sum()), "cycles": 10, "tolerance": TOLERANCE,
           "evolved_share": EVOLVED_SHARE, "reference": {"distance_mm": ref.tolist(), "fell": ref_fell.tolist(),
                                                         "wall_s": ref_wall}, "variants": {},
           "load_average_start": os.getloadavg()}
    for name, overrides in VARIANTS.items():
        d, fell, wall = _walk(robot, luts, **overrides)
        rel = np.abs(d - ref) / ref
        within = {f"{t:g}": float(np.mean(rel[~is_preset] <= t)) for t in (TOLERANCE / 2, TOLERANCE, 1.5 * TOLERANCE)}
        passed = bool((rel[is_preset] <= TOLERANCE).all() and within[f"{TOLERANCE:g}"] >= EVOLVED_SHARE
                      and (fell == ref_fell).all())
        out["variants"][name] = {
            "overrides": overrides, "distance_mm": d.tolist(), "fell": fell.tolist(), "wall_s": wall,
            "presets_relative_difference": rel[is_preset].tolist(),
            "evolved_median_relative_difference": float(np.median(rel[~is_preset])),
            "evolved_share_within": within, "falls_differ": int((fell != ref_fell).sum()), "passes": passed}
        print(f"{name}: presets {np.round(100 * rel[is_preset], 1)} %, evolved median "
              f"{100 * np.median(rel[~is_preset]):.1f} %, within 2 % {within[f'{TOLERANCE:g}']:.2f}, "
              f"falls differ {(fell != ref_fell).sum()}, {'passes' if passed else 'fails'} ({wall:.0f} s)", flush=True)
    out["load_average_end"] = os.getloadavg()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="the settings check instead of the speed runs")
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help="git revision of the one-at-a-time physics")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--cycles", type=int, nargs="+", default=[1, 3])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    started = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    result = check(args) if args.check else speed(args)
    result.update(started=started, cpus=os.cpu_count(), mujoco=importlib.import_module("mujoco").__version__)
    if args.json:
        atomic_write_text(args.json, json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
