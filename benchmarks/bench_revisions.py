"""The model's kernels of several git revisions, each in its own process, alternating rounds.

Run: ``.venv/bin/python benchmarks/bench_revisions.py REV [REV ...] [--rounds 3] [--threads 2] [--json out.json]``

Each revision's ``hexlab`` (and ``data``) is extracted from git into a temporary folder
under its own package name, with its own numba cache; then, round after round, a fresh
process per revision times, on one numba thread in CPU seconds, the batched static kernel
(100,000 grid poses) and the walk (2,000 random gaits, each motion rule), best of 6; and, in wall time
on ``--threads`` numba threads, the public ``evaluate_gaits`` on a population of 100 (30 calls). Separate
processes keep one version's memory and code placement from favouring another, which an
A/B inside one process was seen to do by a few per cent. The spread between rounds is the
machine's; compare ranges, not single figures.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_CHILD = r"""
import importlib, json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
name = sys.argv[2]
mod = importlib.import_module(name)
static, motion = importlib.import_module(name + ".static"), importlib.import_module(name + ".motion")
robot = mod.default_robot()
rad, _ = static.as_angle_batch(robot.states_to_angles(np.random.default_rng(0).integers(0, 20, (100_000, 18))))
n = rad.shape[0]
outs = (np.empty((n, 6, 4, 3)), np.empty((n, 6, 4, 3)), np.empty((n, 6), dtype=np.bool_),
        np.empty((n, 3), dtype=np.int64), np.empty((n, 4)), np.empty(n, dtype=np.bool_))
gaits = np.random.default_rng(0).integers(0, 20, (2000, 18, 9))
args = motion._kernel_args(robot)
out_f, out_i = np.empty((2000, 6)), np.empty((2000, 3), dtype=np.int64)
population = gaits[:100]
jobs = {
    "static_poses_per_s": (n, lambda: static._static_serial(rad, robot.kernel_params, static._TRIANGLES, *outs)),
    "walk_paper_per_s": (2000, lambda: motion._evaluate_serial(gaits, *args, 0, out_f, out_i)),
    "walk_rigid_per_s": (2000, lambda: motion._evaluate_serial(gaits, *args, 1, out_f, out_i)),
    "evaluate_gaits_pop100_per_s": (3000, lambda: [mod.evaluate_gaits(robot, population) for _ in range(30)]),
}
best = {}
for key, (count, job) in jobs.items():
    clock = time.perf_counter if key.startswith("evaluate_gaits") else time.process_time  # all threads: wall time
    job()
    times = []
    for _ in range(6):
        start = clock()
        job()
        times.append(clock() - start)
    best[key] = count / min(times)
print(json.dumps(best))
"""


def extract(rev: str, name: str) -> Path:
    """``hexlab`` and ``data`` of ``rev`` in a new folder, the package renamed ``name``."""
    folder = Path(tempfile.mkdtemp(prefix=f"hexlab_{rev}_"))
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "hexlab", "data"], check=True,
                             capture_output=True).stdout
    word = re.compile(r"\bhexlab(?=[.\s])")
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        for member in tar.getmembers():
            if not member.isfile():
                continue
            text = tar.extractfile(member).read()
            path = folder / (member.name.replace("hexlab", name, 1) if member.name.startswith("hexlab") else member.name)
            path.parent.mkdir(parents=True, exist_ok=True)
            if path.suffix == ".py":
                text = word.sub(name, text.decode()).encode()
            path.write_bytes(text)
    return folder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revs", nargs="+", metavar="REV")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="numba threads of evaluate_gaits (the rest is serial)")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    names = {rev: f"hexlab_rev{i}" for i, rev in enumerate(args.revs)}
    folders = {rev: extract(rev, names[rev]) for rev in args.revs}
    env = dict(os.environ, NUMBA_NUM_THREADS=str(args.threads))
    rows: dict[str, list[dict[str, float]]] = {rev: [] for rev in args.revs}
    for _ in range(args.rounds):
        for rev in args.revs:
            env["NUMBA_CACHE_DIR"] = str(folders[rev] / ".numba_cache")
            out = subprocess.run([sys.executable, "-c", _CHILD, str(folders[rev]), names[rev]], env=env,
                                 check=True, capture_output=True, text=True).stdout
            rows[rev].append(json.loads(out.strip().splitlines()[-1]))
            print(rev, {k: round(v) for k, v in rows[rev][-1].items()}, flush=True)
    if args.json:
        args.json.write_text(json.dumps({"rounds": rows, "threads": args.threads, "load_average": os.getloadavg()},
                                        indent=2) + "\n")


if __name__ == "__main__":
    main()
