"""hexlab's static model beside mithi's hexapod-robot-simulator, per pose and batched, in one run.

Run (mithi's code is not part of hexlab; clone it anywhere first)::

    git clone https://github.com/mithi/hexapod-robot-simulator /tmp/mithi
    .venv/bin/python benchmarks/bench_mithi.py --mithi /tmp/mithi [--json out.json]

Both solve the same problem for one pose: given 18 joint angles, which feet touch the
ground, how the body tilts onto them, and at what height. mithi's ``VirtualHexapod.update``
runs it one pose per call in pure Python (a new ``VirtualHexapod`` per pose, as its
own pages do), with two ground-contact solvers:
``assume_ground_targets=True`` (its fast path: one contact point per leg, as hexlab) and
``False`` (its general solver: any joint may touch the ground). hexlab's
:func:`hexlab.static_pose` is timed one pose per call (the app's Pose page) and in one
batch (what the GA does). Rounds alternate between the two libraries so both see the same
load; each figure is the best round. Only mithi's modules are imported from ``--mithi``
(its app is not started). Recorded in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

import hexlab


def _mithi(path: Path):
    if not (path / "hexapod" / "models.py").is_file():
        sys.exit(f"bench_mithi: {path} is not a checkout of mithi/hexapod-robot-simulator (no hexapod/models.py)")
    sys.path.insert(0, str(path))  # its modules import `settings` from the checkout's root
    from hexapod.models import VirtualHexapod
    from hexapod.templates.pose_template import HEXAPOD_POSE

    return VirtualHexapod, HEXAPOD_POSE


def _mithi_poses(template, n: int, rng: np.random.Generator) -> list[dict]:
    """Random poses inside mithi's joint limits that keep the feet below the body (most are stable)."""
    out = []
    for coxia, femur, tibia in zip(rng.uniform(-30, 30, (n, 6)), rng.uniform(-20, 40, (n, 6)),
                                   rng.uniform(-40, 20, (n, 6))):
        pose = {i: dict(template[i]) for i in range(6)}
        for i in range(6):
            pose[i].update(coxia=float(coxia[i]), femur=float(femur[i]), tibia=float(tibia[i]))
        out.append(pose)
    return out


def _rate(fn, items) -> tuple[float, int]:
    failed = 0
    start = time.perf_counter()
    for item in items:
        try:
            fn(item)
        except Exception:  # mithi raises a bare Exception for an unstable pose: timed all the same
            failed += 1
    return len(items) / (time.perf_counter() - start), failed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mithi", type=Path, required=True, help="a checkout of mithi/hexapod-robot-simulator")
    parser.add_argument("--poses", type=int, default=2000, help="poses per round, one at a time (default 2000)")
    parser.add_argument("--batch", type=int, default=200_000, help="poses in hexlab's batched call")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    VirtualHexapod, template = _mithi(args.mithi)

    rng = np.random.default_rng(0)
    dims = {"front": 75, "side": 100, "middle": 125, "coxia": 50, "femur": 130, "tibia": 200}  # mithi's test case 1
    poses = _mithi_poses(template, args.poses, rng)
    robot = hexlab.default_robot()
    grid = robot.states_to_angles(rng.integers(0, robot.states, (args.batch, 6, 3)))
    hexlab.static_pose(robot, grid[:1000])  # compile / warm the kernels
    hexlab.static_pose(robot, grid[0])

    best: dict[str, float] = {}
    unstable = {}
    for _ in range(args.rounds):
        for name, flag in (("mithi_fast", True), ("mithi_general", False)):
            # a new model per pose, as mithi's own pages do (an update after an unstable pose is not reliable)
            rate, failed = _rate(lambda p, f=flag: VirtualHexapod(dims).update(p, assume_ground_targets=f), poses)
            best[name] = max(best.get(name, 0.0), rate)
            unstable[name] = failed
        rate, _ = _rate(lambda a: hexlab.static_pose(robot, a), grid[: args.poses])
        best["hexlab_one_per_call"] = max(best.get("hexlab_one_per_call", 0.0), rate)
        start = time.perf_counter()
        hexlab.static_pose(robot, grid)
        best["hexlab_batched"] = max(best.get("hexlab_batched", 0.0), args.batch / (time.perf_counter() - start))

    figures = {f"{k}_poses_per_s": v for k, v in best.items()}
    for mithi in ("mithi_fast", "mithi_general"):
        for ours in ("hexlab_one_per_call", "hexlab_batched"):
            figures[f"{ours}_over_{mithi}"] = best[ours] / best[mithi]
    figures.update({f"{k}_unstable_of_{args.poses}": v for k, v in unstable.items()})
    figures["load_average_1min"] = os.getloadavg()[0]
    for key, value in figures.items():
        print(f"{key:45s} {value:,.1f}" if isinstance(value, float) else f"{key:45s} {value}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
