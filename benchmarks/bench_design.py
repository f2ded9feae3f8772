"""Speed of inverse kinematics and the gait designer (numpy, batched), measured in one run.

Run: ``.venv/bin/python benchmarks/bench_design.py [--json out.json]``

* IK poses / s: :func:`hexlab.ik.inverse_kinematics` of a batch of random in-range poses'
  feet (every branch considered, joint ranges checked), and of one pose per call;
* the FK -> IK -> FK round trip's largest foot error on that batch (mm);
* one :func:`hexlab.designer.design_gait` per call (a tripod design: feet, IK per position,
  snapping to the 4.5 deg grid), the Design page's work per slider move.

Each figure is the best of ``--repeats``. Recorded in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

import hexlab
from hexlab.designer import design_gait
from hexlab.ik import inverse_kinematics, joint_range_deg

from bench_model import best_of  # noqa: E402  (benchmarks/ is the script's folder)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=100_000, help="poses in the batched IK call")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()

    robot = hexlab.default_robot()
    lo, hi = joint_range_deg(robot)
    rng = np.random.default_rng(0)
    angles = rng.uniform(lo, hi, (args.batch, 6, 3))
    feet = hexlab.leg_points(robot, angles)[..., -1, :]  # (B, 6, 3) mm, the feet in the body frame
    solved = inverse_kinematics(robot, feet, prefer=angles).require()
    error = float(np.abs(hexlab.leg_points(robot, solved)[..., -1, :] - feet).max())

    batched = best_of(lambda: inverse_kinematics(robot, feet, prefer=angles), args.repeats)
    one = best_of(lambda: [inverse_kinematics(robot, f) for f in feet[:200]], args.repeats) / 200
    design_gait(robot, pattern="tripod")
    designed = best_of(lambda: design_gait(robot, pattern="tripod", direction_deg=30.0, turn_deg=2.0),
                            args.repeats)
    figures = {
        "ik_poses_per_s_batched": args.batch / batched,
        "ik_one_pose_per_call_us": one * 1e6,
        "ik_round_trip_max_error_mm": error,
        "design_gait_per_call_ms": designed * 1e3,
        "load_average_1min": os.getloadavg()[0],
    }
    for key, value in figures.items():
        print(f"{key:32s} {value:,.6g}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
