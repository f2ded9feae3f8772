"""Where the time of ``hexlab evolve --generations 700`` goes: kernel, model wrapper, fitness, GA, records, CLI.

Run: ``.venv/bin/python benchmarks/bench_evolve.py [--generations 700] [--repeats 3] [--baseline REV] [--cpu]
[--no-split] [--json out.json]``

1. **Split.** In a fresh process, ``hexlab.cli.main(["evolve", ...])`` runs with
   the progress bar on (written to a file, as it would be to a terminal) and timers
   wrapped around the parts of generations 1..N:

   ==========  ================================================================
   kernel      the compiled walk (``motion._evaluate_parallel`` / ``_serial``)
   model       the rest of ``evaluate_gaits`` (state check, kernel arguments,
               the summary arrays)
   fitness     the strategy and the evaluator around it
               (``GeneticAlgorithm._fitness`` less the model)
   ga          ``GeneticAlgorithm.step`` less its evaluation: crossover,
               mutation, tournament, shuffle, statistics, random streams
   records     ``Run._observe`` (the log row, best gaits) and ``Run.save``
   cli         the progress-bar callback
   loop        the rest of the time between generation 0 and the CLI's return
   ==========  ================================================================

   What comes before (``Run.create``, generation 0 with numba's cache loads) is
   reported apart.
2. **End to end.** ``python -m hexlab evolve --generations N --seed 1 --out DIR``
   in a fresh process, wall time from start to exit.

With ``--baseline REV`` the package of git revision ``REV`` (``git archive`` into a
temporary folder) is measured too, each kind alternating with today's, and the two
versions' records must be byte-identical but for wall-clock fields: the
checkpoint's ``updated_at``, ``state.elapsed_s``, its own ``sha256`` and the log's size
and hash (``log.bytes``, ``log.sha256``: the log holds wall times), the log's
``wall_time_s``, the manifest's ``sessions`` (start time) and ``command``; and, as the
two packages live in different folders, the robot file's path (``robot.source``) and
the run hash that covers it (``run_sha256``, in both files). Two runs of one folder's
package differ in the wall-clock fields only.

Figures are in docs/benchmarks.md ("End to end").
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: --cpu: time.process_time with NUMBA_NUM_THREADS=1 (one core's work, which other load changes least)
CLOCK = time.perf_counter
PARTS = ("kernel", "model", "fitness", "ga", "records", "cli", "loop")


class Timers:
    """Seconds per part, accumulated by wrappers installed on the library's functions."""

    def __init__(self) -> None:
        self.s = dict.fromkeys(("kernel", "evaluate_gaits", "evaluate", "strategy", "ga", "records", "cli"), 0.0)
        self.at_init: dict[str, float] | None = None  # self.s and the clock when generation 0 was done

    def wrap(self, owner, name: str, part: str):
        real = getattr(owner, name)

        def timed(*args, **kwargs):
            start = CLOCK()
            try:
                return real(*args, **kwargs)
            finally:
                self.s[part] += CLOCK() - start

        setattr(owner, name, timed)
        return lambda: setattr(owner, name, real)


def split(generations: int, seed: int, folder: Path) -> dict[str, float]:  # runs in split_in's child
    """Seconds per part of the generations 1..N of one in-process ``hexlab evolve``, and of what came before."""
    from hexlab import cli, evolution, fitness, motion, runs

    timers = Timers()
    restore = [
        timers.wrap(motion, "_evaluate_parallel", "kernel"),
        timers.wrap(motion, "_evaluate_serial", "kernel"),
        timers.wrap(motion, "evaluate_gaits", "evaluate_gaits"),
        timers.wrap(fitness.Strategy, "_score" if hasattr(fitness.Strategy, "_score") else "__call__", "strategy"),
        timers.wrap(evolution.GeneticAlgorithm, "_fitness", "evaluate"),
        timers.wrap(evolution.GeneticAlgorithm, "step", "ga"),
        timers.wrap(runs.Run, "_observe", "records"),
        timers.wrap(runs.Run, "save", "records"),
    ]
    real_init, real_execute = evolution.GeneticAlgorithm.init, runs.Run.execute

    def init(self):
        state = real_init(self)
        timers.at_init = {**timers.s, "clock": CLOCK()}
        return state

    def execute(self, on_generation=None):
        def update(state):
            start = CLOCK()
            on_generation(state)
            timers.s["cli"] += CLOCK() - start

        return real_execute(self, update if on_generation is not None else None)

    evolution.GeneticAlgorithm.init, runs.Run.execute = init, execute
    restore += [lambda: setattr(evolution.GeneticAlgorithm, "init", real_init),
                lambda: setattr(runs.Run, "execute", real_execute)]
    bar = open(folder / "progress.txt", "w")
    try:
        start = CLOCK()
        with contextlib.redirect_stderr(bar), contextlib.redirect_stdout(io.StringIO()):
            code = cli.main(["evolve", "--generations", str(generations), "--seed", str(seed),
                             "--out", str(folder / "run"), "--force"])
        end = CLOCK()
    finally:
        bar.close()
        for undo in restore:
            undo()
    if code != 0:
        raise SystemExit(f"hexlab evolve exited with {code}")
    t = {k: v - timers.at_init[k] for k, v in timers.s.items()}  # generations 1..N only
    out = {
        "kernel": t["kernel"],
        "model": t["evaluate_gaits"] - t["kernel"],
        "fitness": t["evaluate"] - t["evaluate_gaits"],
        "ga": t["ga"] - t["evaluate"],
        "records": t["records"],
        "cli": t["cli"],
    }
    out["loop"] = end - timers.at_init["clock"] - sum(out.values())
    out["generations_s"] = end - timers.at_init["clock"]
    out["strategy"] = t["strategy"]
    out["before_generation_1_s"] = timers.at_init["clock"] - start  # Run.create, generation 0, numba cache loads
    return out


def _package(rev: str | None) -> Path:
    """A folder holding the ``hexlab`` package and ``data/`` of ``rev`` (``None``: this work tree, as it is).

    Kept between runs (under the temporary folder, named by the commit), so numba's cache of that copy
    stays valid and only the first run compiles it.
    """
    if rev is None:
        return ROOT
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", rev], check=True, capture_output=True,
                            text=True).stdout.strip()
    folder = Path(tempfile.gettempdir()) / f"hexlab_bench_evolve_{commit[:12]}"
    if not (folder / "complete").exists():
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        for part in ("hexlab", "data"):
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, part], check=True,
                                     capture_output=True).stdout
            with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
                tar.extractall(folder, filter="data")
        (folder / "complete").write_text(commit + "\n")
    return folder


def end_to_end(package: Path, generations: int, seed: int, out: Path, cpu: bool = False) -> float:
    """Wall seconds of ``python -m hexlab evolve`` in a fresh process, importing hexlab from ``package``
    (``cpu``: the process's CPU seconds, user + system, with one numba thread)."""
    env = {**os.environ, "PYTHONPATH": str(package), **({"NUMBA_NUM_THREADS": "1"} if cpu else {})}
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "hexlab", "evolve", "--generations", str(generations), "--seed",
                    str(seed), "--out", str(out), "--force"], check=True, env=env, cwd=package,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    now = resource.getrusage(resource.RUSAGE_CHILDREN)
    return now.ru_utime + now.ru_stime - used.ru_utime - used.ru_stime if cpu else wall


#: What differs between two identical runs' records: wall-clock times and the session.
WALL_CLOCK = {"checkpoint.json": ("updated_at", "sha256", "state.elapsed_s", "log.bytes", "log.sha256", "run_sha256"),
              "manifest.json": ("sessions", "command", "robot.source", "run_sha256"),
              "generations.jsonl": ("wall_time_s",)}


def _without_wall_clock(path: Path) -> object:
    name = path.name
    if name == "generations.jsonl":
        return [{k: v for k, v in json.loads(line).items() if k != "wall_time_s"}
                for line in path.read_text().splitlines()]
    if name not in WALL_CLOCK:
        return path.read_bytes()
    doc = json.loads(path.read_text())
    for key in WALL_CLOCK[name]:
        *head, last = key.split(".")
        target = doc
        for part in head:
            target = target[part]
        target.pop(last, None)
    return doc


def same_records(a: Path, b: Path) -> list[str]:
    """Files of two run folders that differ beyond their wall-clock fields (``[]``: none)."""
    names = sorted({p.relative_to(a).as_posix() for p in a.rglob("*") if p.is_file() and p.name != ".lock"}
                   | {p.relative_to(b).as_posix() for p in b.rglob("*") if p.is_file() and p.name != ".lock"})
    return [n for n in names if not ((a / n).is_file() and (b / n).is_file()
                                     and _without_wall_clock(a / n) == _without_wall_clock(b / n))]


def split_in(package: Path, generations: int, seed: int, folder: Path, cpu: bool) -> dict[str, float]:
    """:func:`split` in a fresh process importing hexlab from ``package``."""
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "split.json"
    env = {**os.environ, "PYTHONPATH": str(package), **({"NUMBA_NUM_THREADS": "1"} if cpu else {})}
    subprocess.run([sys.executable, __file__, "--split-into", str(out), "--generations", str(generations),
                    "--seed", str(seed)] + (["--cpu"] if cpu else []), check=True, env=env, cwd=package)
    return json.loads(out.read_text())


def _print_split(name: str, parts: dict[str, float], generations: int) -> None:
    total = parts["generations_s"]
    print(f"{name}, in process: CLI start to generation 0 done {parts['before_generation_1_s']:.2f} s "
          f"(numba cache loads inside); generations 1..{generations}: {total:.2f} s")
    for key in PARTS:
        print(f"  {key:<8} {parts[key]:7.3f} s  {1e3 * parts[key] / generations:6.3f} ms/generation  "
              f"{100 * parts[key] / total:5.1f} %")
    outside = total - parts["kernel"]
    print(f"  outside the kernel: {outside:.3f} s = {1e3 * outside / generations:.2f} ms/generation "
          f"({100 * outside / total:.1f} %); the strategy alone {parts['strategy']:.3f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--generations", type=int, default=700)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3, help="runs per version and kind (default 3)")
    parser.add_argument("--baseline", metavar="REV", help="also measure git revision REV, alternating")
    parser.add_argument("--no-split", action="store_true", help="only the end-to-end figures")
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--cpu", action="store_true", help="CPU seconds with one numba thread (NUMBA_NUM_THREADS=1): "
                        "time.process_time for the split, the child's user + system time end to end")
    parser.add_argument("--split-into", type=Path, help=argparse.SUPPRESS)  # the child process of split_in
    args = parser.parse_args()
    global CLOCK
    if args.cpu:
        CLOCK = time.process_time
    if args.split_into:
        with tempfile.TemporaryDirectory(prefix="bench_evolve_split_") as tmp:
            args.split_into.write_text(json.dumps(split(args.generations, args.seed, Path(tmp))))
        return
    results: dict = {"machine": platform.platform(), "cpus": os.cpu_count(), "generations": args.generations,
                     "split_clock": "cpu, 1 numba thread" if args.cpu else "wall", "load_average_start": os.getloadavg()}
    with tempfile.TemporaryDirectory(prefix="bench_evolve_") as tmp:
        tmp = Path(tmp)
        versions = {"today": _package(None)}
        if args.baseline:
            versions = {"baseline": _package(args.baseline), **versions}
        for name, package in versions.items():  # fill numba's cache for each copy of the package
            end_to_end(package, 2, args.seed, tmp / f"warm_{name}")
        walls: dict[str, list[float]] = {name: [] for name in versions}
        splits: dict[str, list[dict]] = {name: [] for name in versions}
        for i in range(args.repeats):
            order = list(versions) if i % 2 == 0 else list(versions)[::-1]
            for name in order:
                walls[name].append(end_to_end(versions[name], args.generations, args.seed, tmp / "run", args.cpu))
                shutil.rmtree(tmp / f"run_{name}", ignore_errors=True)
                (tmp / "run").rename(tmp / f"run_{name}")  # one path for both: it is in the records
                if not args.no_split:
                    splits[name].append(split_in(versions[name], args.generations, args.seed, tmp / "split",
                                                 args.cpu))
        results["end_to_end_s"] = walls
        results["end_to_end_clock"] = "cpu, 1 numba thread" if args.cpu else "wall"
        results["split_s"] = splits
        results["load_average_end"] = os.getloadavg()
        for name in versions:
            if splits[name]:  # the run with the median time of its generations
                ranked = sorted(splits[name], key=lambda parts: parts["generations_s"])
                _print_split(f"{name} (median of {len(ranked)})", ranked[len(ranked) // 2], args.generations)
        for name, times in walls.items():
            clock = "CPU s, 1 numba thread" if args.cpu else "s"
            print(f"end to end ({name}): " + ", ".join(f"{t:.2f}" for t in times) + f" {clock}; best {min(times):.2f}"
                  f", median {float(np.median(times)):.2f}")
        if args.baseline:
            differ = same_records(tmp / "run_baseline", tmp / "run_today")
            results["records_differ"] = differ
            print("records: " + ("identical but for wall-clock fields" if not differ else f"DIFFER in {differ}"))
    print(f"load average {results['load_average_start'][0]:.2f} at start, {results['load_average_end'][0]:.2f} at end")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
