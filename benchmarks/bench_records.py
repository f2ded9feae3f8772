"""Cost of run-record keeping: today's records (v2) beside the version-1 records they replaced.

Run: ``.venv/bin/python benchmarks/bench_records.py [--json results.json] [--quick]``

1. A 700-generation ``paper`` run (population 100, checkpoint every 10), the real
   model: the wall time of the whole run and the time spent keeping its record
   (``Run.save`` and the per-generation log append, timed inside the run), and the
   number of fsyncs. Version 1's save is kept below (``legacy_save``: the whole
   history re-encoded with ``json.dumps(indent=2)``, the CSV rebuilt, 4 fsyncs) and
   timed on the same states in the same run.
2. Constancy: a 7,000-generation run with a cheap stand-in evaluator (so the model
   does not dominate), record time per generation in the first and the last 700
   generations, for both formats.

Records go to a temporary folder on the same disk as this repository (fsync costs
are the disk's). Figures are in docs/benchmarks.md ("Run records").
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import fields
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import hexlab  # noqa: E402
from hexlab import runs  # noqa: E402
from hexlab.evolution import GAConfig, GenerationStats  # noqa: E402

COLUMNS = tuple(f.name for f in fields(GenerationStats))


# ------------------------------------------------------------------ version 1's save, kept for the comparison


def _write(path: Path, text: str) -> None:
    """Version 1's atomic write: temporary file, fsync, rename (no folder fsync)."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as handle:
        handle.write(text.encode())
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    _write(path, text)


def atomic_write_json(path: Path, obj) -> None:
    _write(path, json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n")


def legacy_save(run_dir: Path, state, manifest: dict) -> None:
    """What ``Run.save`` did in record version 1 (hexlab commit 33768eb), minus the best-gait files."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in state.history:
        writer.writerow([repr(v) if isinstance(v, float) else v for v in (getattr(row, c) for c in COLUMNS)])
    atomic_write_text(run_dir / "generations.csv", out.getvalue())
    atomic_write_json(run_dir / "population.json", {"generation": state.generation,
                                                    "population": np.asarray(state.population).tolist(),
                                                    "fitness": [float(v) for v in state.fitness]})
    doc = {"format": "hexlab-checkpoint", "version": 1, "state": {
        "generation": state.generation, "evaluations": state.evaluations,
        "population": np.asarray(state.population).tolist(), "fitness": [float(v) for v in state.fitness],
        "rng_states": {k: dict(v) for k, v in state.rng_states.items()},
        "best_lut": np.asarray(state.best_lut).tolist(), "best_fitness": state.best_fitness,
        "best_generation": state.best_generation,
        "history": {c: [getattr(h, c) for h in state.history] for c in COLUMNS},
        "elapsed_s": state.elapsed_s, "stop_reason": state.stop_reason}}
    atomic_write_json(run_dir / "checkpoint.json", doc)
    atomic_write_json(run_dir / "manifest.json", {**manifest, "generation": state.generation})


# ------------------------------------------------------------------ instrumentation


class Meter:
    """Accumulates the time spent in Run.save / Run._observe and counts fsyncs."""

    def __init__(self) -> None:
        self.record_s = 0.0
        self.fsyncs = 0
        self.per_generation: list[float] = []  # record time attributed to each generation

    def install(self):
        real_save, real_observe, real_fsync = runs.Run.save, runs.Run._observe, os.fsync
        meter = self

        def save(self, *a, **k):
            t = time.perf_counter()
            try:
                return real_save(self, *a, **k)
            finally:
                dt = time.perf_counter() - t
                meter.record_s += dt
                meter.per_generation[-1] += dt

        def observe(self, state):
            t = time.perf_counter()
            # the GA's own bookkeeping (history tuple) is not the record's: time only what Run adds
            real_observe(self, state)
            dt = time.perf_counter() - t
            meter.record_s += dt
            meter.per_generation.append(dt)

        def fsync(fd):
            meter.fsyncs += 1
            return real_fsync(fd)

        runs.Run.save, runs.Run._observe, os.fsync = save, observe, fsync
        return lambda: setattr(runs.Run, "save", real_save) or setattr(runs.Run, "_observe", real_observe) \
            or setattr(os, "fsync", real_fsync)


def timed_run(folder: Path, generations: int, evaluate=None, checkpoint_every: int = 10):
    meter = Meter()
    restore = meter.install()
    try:
        start = time.perf_counter()
        run = runs.Run.create(folder, config=GAConfig(generations=generations), seed=1,
                              checkpoint_every=checkpoint_every)
        if evaluate is not None:
            run.ga.evaluate = evaluate
        states = []
        for state in run.generations():
            if state.generation % checkpoint_every == 0:
                states.append(state)
        wall = time.perf_counter() - start
    finally:
        restore()
    return wall, meter, states


def legacy_costs(folder: Path, states, manifest) -> list[float]:
    """Seconds of version 1's save at each checkpointed state."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for state in states:
        t = time.perf_counter()
        legacy_save(folder, state, manifest)
        out.append(time.perf_counter() - t)
    return out


def cheap_evaluate(population: np.ndarray) -> np.ndarray:
    """A stand-in fitness (no model): the GA and the records, nothing else."""
    return population.reshape(len(population), -1).astype(np.float64).mean(axis=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--quick", action="store_true", help="100 + 1,000 generations instead of 700 + 7,000")
    args = parser.parse_args()
    n_real, n_long = (100, 1000) if args.quick else (700, 7000)
    results = {"machine": platform.platform(), "cpus": os.cpu_count(), "load_average": os.getloadavg()}
    hexlab.evaluate_gaits(hexlab.default_robot(), np.zeros((100, 18, 9), dtype=np.int64))  # compile/cache
    with tempfile.TemporaryDirectory(dir=ROOT) as tmp:
        tmp = Path(tmp)
        wall, meter, states = timed_run(tmp / "real", n_real)
        manifest = runs.read_manifest(tmp / "real")
        legacy = legacy_costs(tmp / "legacy_real", states, manifest)
        results["real"] = {
            "generations": n_real, "wall_s": wall, "record_s": meter.record_s,
            "record_share": meter.record_s / wall, "fsyncs": meter.fsyncs, "saves": len(states) + 1,
            "legacy_record_s": sum(legacy), "legacy_share_of_v2_run": sum(legacy) / (wall - meter.record_s + sum(legacy)),
            "checkpoint_bytes": (tmp / "real" / runs.CHECKPOINT).stat().st_size,
            "log_bytes": (tmp / "real" / runs.LOG).stat().st_size,
            "legacy_checkpoint_bytes": (tmp / "legacy_real" / "checkpoint.json").stat().st_size,
        }
        wall, meter, states = timed_run(tmp / "long", n_long, evaluate=cheap_evaluate)
        legacy = legacy_costs(tmp / "legacy_long", states, manifest)
        window = n_real
        per_gen = np.asarray(meter.per_generation)
        per_save_legacy = np.asarray(legacy)
        saves_per_window = window // 10
        results["long"] = {
            "generations": n_long, "wall_s": wall, "record_s": meter.record_s,
            "v2_ms_per_generation_first": 1e3 * per_gen[1:window + 1].mean(),
            "v2_ms_per_generation_last": 1e3 * per_gen[-window:].mean(),
            "legacy_ms_per_generation_first": 1e3 * per_save_legacy[:saves_per_window].sum() / window,
            "legacy_ms_per_generation_last": 1e3 * per_save_legacy[-saves_per_window:].sum() / window,
            "fsyncs": meter.fsyncs,
        }
    real, long = results["real"], results["long"]
    print(f"load average {results['load_average'][0]:.1f} on {results['cpus']} cpus")
    print(f"{real['generations']} generations, paper, population 100, checkpoint every 10:")
    print(f"  run {real['wall_s']:.2f} s; record keeping {1e3 * real['record_s']:.0f} ms = "
          f"{100 * real['record_share']:.1f} % of the run; {real['fsyncs']} fsyncs in {real['saves']} saves")
    print(f"  version-1 saves of the same states: {1e3 * real['legacy_record_s']:.0f} ms = "
          f"{100 * real['legacy_share_of_v2_run']:.1f} % of such a run "
          f"({real['legacy_record_s'] / max(real['record_s'], 1e-9):.1f}x today's)")
    print(f"  checkpoint {real['checkpoint_bytes']:,} B (v1 {real['legacy_checkpoint_bytes']:,} B), "
          f"log {real['log_bytes']:,} B")
    print(f"{long['generations']} generations, stand-in evaluator: record ms per generation, "
          f"first vs last {n_real}:")
    print(f"  today's   {long['v2_ms_per_generation_first']:.3f} -> {long['v2_ms_per_generation_last']:.3f}")
    print(f"  version 1 {long['legacy_ms_per_generation_first']:.3f} -> {long['legacy_ms_per_generation_last']:.3f}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
