"""Speed of hexlab's model and GA, with the reference measured in the same run.

Run: ``.venv/bin/python benchmarks/bench_model.py [--json results.json]``

Every figure is the best of several repeats (machines here are noisy); ratios
compare figures measured in this run only. Results are recorded in
docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import hexlab  # noqa: E402
import reference  # noqa: E402  (the slow, obviously-correct oracle in tests/)
from test_kernel_fingerprint import near_presets  # noqa: E402
from hexlab.evolution import GAConfig, GeneticAlgorithm  # noqa: E402
from hexlab.runs import make_evaluator  # noqa: E402


CLOCK = time.perf_counter  # --cpu: time.process_time (with NUMBA_NUM_THREADS=1: one core's work, less the load)


def best_of(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = CLOCK()
        fn()
        times.append(CLOCK() - start)
    return min(times)


def first_call_seconds() -> float:
    """A fresh process: import hexlab and evaluate 100 gaits once (numba cache warm)."""
    code = (
        "import time; t = time.perf_counter(); import numpy as np, hexlab; "
        "hexlab.evaluate_gaits(hexlab.default_robot(), np.random.default_rng(0).integers(0, 20, (100, 18, 9))); "
        "print(time.perf_counter() - t)"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)  # fill the cache
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return float(out.stdout.strip())


def _median_us(fn, n: int) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times)) * 1e6


def _burners(n: int) -> list[subprocess.Popen]:
    """``n`` processes that keep a core busy each (the loaded-server case)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def _ga_versus(versions: dict, generations: int) -> dict[str, float]:
    """Seconds of a ``generations``-generation ``paper`` GA, seeds 1-3, each version in turn; results must agree."""
    import importlib

    times: dict[str, list[float]] = {name: [] for name in versions}
    ends: dict[str, list] = {name: [] for name in versions}
    for seed in (1, 2, 3):
        for name in (list(versions) if seed % 2 else list(versions)[::-1]):
            mod = versions[name]
            evolution = importlib.import_module(f"{mod.__name__}.evolution")
            evaluate = importlib.import_module(f"{mod.__name__}.runs").make_evaluator(mod.default_robot(), "paper")
            start = CLOCK()
            for state in evolution.GeneticAlgorithm(evolution.GAConfig(generations=generations), evaluate,
                                                    seed=seed).run():
                pass
            times[name].append(CLOCK() - start)
            ends[name].append((state.best_fitness, state.population.tobytes(), [h.best for h in state.history]))
    versions_of = {name: getattr(importlib.import_module(f"{mod.__name__}.numerics"), "MODEL_VERSION", 1)
                   for name, mod in versions.items()}
    if versions_of["baseline"] == versions_of["today"] and ends["baseline"] != ends["today"]:
        raise SystemExit("the GA runs of the two versions differ")  # one model version: the same numbers
    out = {f"{name}_ga{generations}_seconds_median": float(np.median(t)) for name, t in times.items()}
    out[f"ratio_ga{generations}"] = out[f"baseline_ga{generations}_seconds_median"] / out[f"today_ga{generations}_seconds_median"]
    return out


def scaling(robot, repeats: int) -> dict[str, dict[str, float]]:
    """Evaluations/s against the population size (a call per population), and `simulate` against cycles."""
    rng = np.random.default_rng(2)
    out: dict[str, dict[str, float]] = {"evaluations_per_s_by_population": {}, "simulate_ms_by_cycles": {}}
    for size in (1, 3, 4, 10, 30, 100, 300, 1000, 10_000):
        gaits = rng.integers(0, 20, size=(size, 18, 9))
        calls = max(1, 3000 // size)
        hexlab.evaluate_gaits(robot, gaits)
        t = best_of(lambda: [hexlab.evaluate_gaits(robot, gaits) for _ in range(calls)], repeats)
        out["evaluations_per_s_by_population"][str(size)] = calls * size / t
    gait = hexlab.Gait(rng.integers(0, 20, size=(18, 9)))
    for cycles in (1, 2, 5, 10, 100, 1000):
        hexlab.simulate(robot, gait, cycles=cycles)
        out["simulate_ms_by_cycles"][str(cycles)] = best_of(lambda: hexlab.simulate(robot, gait, cycles=cycles),
                                                            repeats) * 1e3
    return out


def support_search(robot, repeats: int) -> dict[str, float]:
    """ns per call of the two support searches: on the walk's poses (hinted by the pose before) and on grid poses."""
    from numba import njit

    from hexlab.static import choose_support, choose_support_all, support_work

    @njit(cache=False)
    def hinted(feet, hint_from_previous):
        hint, total = -1, 0.0
        for n in range(feet.shape[0]):
            t, nx, ny, nz, c, ok = choose_support(feet[n], hint)
            hint = t if hint_from_previous else -1
            total += c
        return total

    @njit(cache=False)
    def all_at_once(feet, work):
        total = 0.0
        for n in range(feet.shape[0]):
            total += choose_support_all(feet[n], work)[4]
        return total

    rng = np.random.default_rng(3)
    walk = []
    for _ in range(100):
        states = hexlab.simulate(robot, rng.integers(0, 20, size=(18, 9))).trajectory.states
        walk.append(hexlab.leg_points(robot, robot.states_to_angles(states))[:, :, 3])
    poses = {"walk": np.ascontiguousarray(np.concatenate(walk)),
             "grid": np.ascontiguousarray(hexlab.leg_points(
                 robot, robot.states_to_angles(rng.integers(0, 20, size=(50_000, 18))))[:, :, 3])}
    work = support_work()
    out = {}
    for name, feet in poses.items():
        jobs = {"hinted": lambda: hinted(feet, True), "lowest_key_first": lambda: hinted(feet, False),
                "all_at_once": lambda: all_at_once(feet, work)}
        for job_name, job in jobs.items():
            if name == "grid" and job_name == "hinted":
                continue  # a grid pose says nothing about the next
            job()
            out[f"{name}_{job_name}_ns"] = best_of(job, repeats) / len(feet) * 1e9
    return out


def versus_baseline(rev: str, repeats: int, busy: int, ga_generations: int = 0) -> dict[str, float]:
    """Today's kernels against those of git revision ``rev``, alternating in one process."""
    from baseline import load_baseline

    base = load_baseline(rev)
    rng = np.random.default_rng(1)
    population = rng.integers(0, 20, size=(100, 18, 9))
    angles = hexlab.default_robot().states_to_angles(rng.integers(0, 20, size=(200_000, 18)))
    versions = {"baseline": base, "today": hexlab}
    robots = {name: mod.default_robot() for name, mod in versions.items()}
    best: dict[str, float] = {}
    for name, mod in versions.items():  # compile / load caches, and touch the full batch's memory once
        mod.evaluate_gaits(robots[name], population)
        mod.static_pose(robots[name], angles)
        mod.simulate(robots[name], mod.Gait(population[0]))
    for _ in range(repeats):
        for name, mod in versions.items():
            robot = robots[name]
            t = best_of(lambda: [mod.evaluate_gaits(robot, population) for _ in range(10)], 1)
            best[f"{name}_evaluations_per_s_pop100"] = max(best.get(f"{name}_evaluations_per_s_pop100", 0), 1000 / t)
            t = best_of(lambda: mod.static_pose(robot, angles), 1)
            best[f"{name}_static_poses_per_s"] = max(best.get(f"{name}_static_poses_per_s", 0), len(angles) / t)
    burners = _burners(busy)
    try:
        for name, mod in versions.items():
            robot, gait = robots[name], mod.Gait(population[0])
            mod.evaluate_gaits(robot, population)  # as in an app: a population was just evaluated
            best[f"{name}_one_static_pose_us_median"] = _median_us(lambda: mod.static_pose(robot, angles[0]), 300)
            best[f"{name}_one_gait_simulate_us_median"] = _median_us(lambda: mod.simulate(robot, gait), 100)
    finally:
        for proc in burners:
            proc.kill()
            proc.wait()
    for key in ("evaluations_per_s_pop100", "static_poses_per_s"):
        best[f"ratio_{key}"] = best[f"today_{key}"] / best[f"baseline_{key}"]
    if ga_generations:
        best.update(_ga_versus(versions, ga_generations))
    best["busy_processes"] = busy
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--quick", action="store_true", help="fewer repeats and a 100-generation GA")
    parser.add_argument("--baseline", metavar="REV", help="only compare today's kernels with git revision REV "
                        "(e.g. 33768eb, before the issue-12 work), alternating in one process")
    parser.add_argument("--busy", type=int, default=2, help="CPU-burning processes during the latency figures")
    parser.add_argument("--cpu", action="store_true", help="time in CPU seconds of this process (time.process_time); "
                        "with NUMBA_NUM_THREADS=1 the work of one core, which other load changes least")
    parser.add_argument("--scaling", action="store_true",
                        help="also evaluations/s against the population size and simulate's time against cycles")
    parser.add_argument("--ga", type=int, default=0, metavar="GENERATIONS",
                        help="with --baseline: also time a GA of this many generations, seeds 1-3, both versions")
    args = parser.parse_args()
    global CLOCK
    if args.cpu:
        CLOCK = time.process_time
    if args.baseline:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        results = versus_baseline(args.baseline, 3 if args.quick else 7, args.busy, args.ga)
        for key, value in results.items():
            print(f"{key:<40}  {value:,.2f}")
        if args.json:
            args.json.write_text(json.dumps({"results": results, "uptime": os.getloadavg()}, indent=2) + "\n")
        return
    repeats = 3 if args.quick else 5
    robot = hexlab.default_robot()
    rng = np.random.default_rng(0)
    results: dict[str, float] = {}

    # -- static model
    angles = robot.states_to_angles(rng.integers(0, 20, size=(200_000, 18)))
    hexlab.static_pose(robot, angles[:10])  # compile / load cache
    t = best_of(lambda: hexlab.static_pose(robot, angles), repeats)
    results["static_poses_per_s"] = len(angles) / t
    hexlab.leg_points(robot, angles[:10])
    results["leg_points_poses_per_s"] = len(angles) / best_of(lambda: hexlab.leg_points(robot, angles), repeats)
    few = angles[:300]
    t_ref = best_of(lambda: [reference.static_pose(robot, a) for a in few], 1)
    results["static_reference_poses_per_s"] = len(few) / t_ref
    results["static_speedup"] = results["static_poses_per_s"] / results["static_reference_poses_per_s"]

    # -- dynamic model: full gait evaluations (lead-in + closed cycle + summary)
    population = rng.integers(0, 20, size=(100, 18, 9))
    hexlab.evaluate_gaits(robot, population)
    calls = 30
    t = best_of(lambda: [hexlab.evaluate_gaits(robot, population) for _ in range(calls)], repeats)
    results["gait_evaluations_per_s_pop100"] = calls * len(population) / t
    hexlab.evaluate_gaits(robot, population, motion_rule="rigid")
    t = best_of(lambda: [hexlab.evaluate_gaits(robot, population, motion_rule="rigid") for _ in range(calls)], repeats)
    results["gait_evaluations_per_s_pop100_rigid"] = calls * len(population) / t
    results["rigid_over_paper_rule"] = (results["gait_evaluations_per_s_pop100_rigid"]
                                        / results["gait_evaluations_per_s_pop100"])
    big = rng.integers(0, 20, size=(10_000, 18, 9))
    t = best_of(lambda: hexlab.evaluate_gaits(robot, big), repeats)
    results["gait_evaluations_per_s_batch10000"] = len(big) / t
    summary = hexlab.evaluate_gaits(robot, big)
    results["increments_per_random_cycle_mean"] = float(summary.increments.mean())
    ref_gaits = population[:5]
    t_ref = best_of(lambda: [reference.cycle_summary(robot, g) for g in ref_gaits], 1)
    results["gait_reference_evaluations_per_s"] = len(ref_gaits) / t_ref
    results["gait_speedup"] = results["gait_evaluations_per_s_pop100"] / results["gait_reference_evaluations_per_s"]
    late = near_presets(3, 100)  # what a GA evaluates late in a run: presets with a few genes moved
    hexlab.evaluate_gaits(robot, late)
    t = best_of(lambda: [hexlab.evaluate_gaits(robot, late) for _ in range(calls)], repeats)
    results["gait_evaluations_per_s_pop100_near_presets"] = calls * len(late) / t
    results["increments_per_near_preset_cycle_mean"] = float(hexlab.evaluate_gaits(robot, late).increments.mean())
    results.update({f"support_search_{k}": v for k, v in support_search(robot, repeats).items()})

    # -- the paper's GA: 700 generations of the `paper` strategy, default preset
    generations = 100 if args.quick else 700
    config = GAConfig(generations=generations)
    evaluate = make_evaluator(robot, "paper")
    ga_times, ga_best = [], []
    for seed in (1, 2, 3):
        start = time.perf_counter()
        for state in GeneticAlgorithm(config, evaluate, seed=seed).run():
            pass
        ga_times.append(time.perf_counter() - start)
        ga_best.append(state.best_fitness)
    results["ga_generations"] = generations
    results["ga_run_seconds_best"] = min(ga_times)
    results["ga_run_seconds_median"] = float(np.median(ga_times))
    results["paper_run_seconds"] = 39 * 3600.0
    results["ga_speedup_vs_paper"] = results["paper_run_seconds"] * (generations / 684) / results["ga_run_seconds_median"]
    results["first_call_seconds"] = first_call_seconds()

    info = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "cpus": os.cpu_count(),
        "numba_threads": __import__("numba").get_num_threads(),
        "hexlab": hexlab.__version__,
    }
    width = max(map(len, results))
    for key, value in results.items():
        print(f"{key:<{width}}  {value:,.3f}" if value < 100 else f"{key:<{width}}  {value:,.0f}")
    doc = {"results": results, "machine": info}
    if args.scaling:
        doc["scaling"] = scaling(robot, repeats)
        for table, rows in doc["scaling"].items():
            print(table, {k: round(v, 3) if v < 100 else round(v) for k, v in rows.items()})
    print("   ", info)
    if args.json:
        args.json.write_text(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
