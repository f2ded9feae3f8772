"""The reality-gap study: which way of evolving gives gaits that walk in MuJoCo as in the model (docs/reality-gap.md).

    nice -n 15 .venv/bin/python docs/reality-gap/make.py --run [--methods M ...] [--strategies S ...] [--seeds 1-10]
    .venv/bin/python -m hexlab.docblocks docs/reality-gap.md README.md      # re-render the pages' tables

Each cell is one run of the paper's GA (``hexlab.runs.Run``, recorded under ``--runs``, not
committed) of a strategy and a seed under one :data:`METHODS` entry, then its best gait walks
:data:`CYCLES` cycles in the model (the run's own motion rule) and in MuJoCo on the same servo
increments (``hexlab.transfer.walk_check``). One row per cell in ``cells.parquet`` (computed
cells are kept: ``--run`` adds only the missing ones, so an interrupted study continues), and
the tripod preset's MuJoCo walk in ``tripod.json`` (the goal's speed reference). The functions
below render the tables (``hexlab.docblocks``).

The goal (issue 23, part 5): a method whose best gaits, in at least :data:`GOAL_SEEDS` of 10
seeds, walk 10 MuJoCo cycles without falling, at 0.8-1.25x the model's distance and within 10
deg of its direction, going at least half as far per cycle in MuJoCo as the tripod preset does
there, with at most 200 MuJoCo evaluations per run.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CELLS = HERE / "cells.parquet"
TRIPOD = HERE / "tripod.json"
CYCLES = 10
STRATEGIES = ("paper", "bounded")
SEEDS = tuple(range(1, 11))
GOAL_SEEDS = 8
#: The goal's thresholds: distance ratio band, direction error (deg), share of the tripod's MuJoCo
#: mm per cycle, MuJoCo evaluations per run.
RATIO_BAND = (0.8, 1.25)
DIRECTION_DEG = 10.0
SPEED_SHARE = 0.5
BUDGET = 200
#: name -> (what it is, readings, hexlab.transfer settings or None, GA settings beyond the paper's)
METHODS: dict[str, tuple[str, dict, dict | None, dict]] = {
    "paper rule": ("the model as the paper writes it (eqs. 13-15)", {}, None, {}),
    "rigid": ("the model with the least-squares rigid turn", {"motion_rule": "rigid"}, None, {}),
    "anchored": ("the model whose stance feet cannot slide (motion_rule=anchored)", {"motion_rule": "anchored"},
                 None, {}),
    "envelope": ("envelope of noise: 8 perturbed models, the mean", {}, {"method": "envelope"}, {}),
    "transferability": ("transferability: 2 elites every 8 generations in MuJoCo, a GP, a constraint", {},
                        {"method": "transferability"}, {}),
    "MuJoCo in the loop": ("every evaluation in MuJoCo: population 10, 19 generations", {}, {"method": "mujoco"},
                           {"population_size": 10, "generations": 19}),
}


def _cell_name(method: str, strategy: str, seed: int) -> str:
    return f"{method.replace(' ', '_')}-{strategy}-s{seed:03d}"


def run_cell(method: str, strategy: str, seed: int, runs: Path, ga_overrides: dict | None = None) -> dict:
    """Evolve one cell and measure its best gait in the model and in MuJoCo (``ga_overrides``: a test's short run)."""
    import hexlab
    from hexlab.evolution import GAConfig
    from hexlab.physics import evaluate_physics
    from hexlab.runs import Run, read_record
    from hexlab.transfer import walk_check

    _, readings, transfer, ga = METHODS[method]
    folder = runs / _cell_name(method, strategy, seed)
    run = Run.create(folder, strategy=strategy, config=GAConfig(**{**ga, **(ga_overrides or {})}), seed=seed,
                     readings=readings,
                     transfer=transfer, overwrite=True, command=["docs/reality-gap/make.py", "--run"])
    start = time.perf_counter()
    run.execute()
    wall = time.perf_counter() - start
    record = read_record(folder)
    robot = hexlab.default_robot()
    best = np.asarray(record["best_states"], dtype=np.int64)
    rule = record["readings"]["motion_rule"]
    strat = hexlab.get_strategy(strategy)
    params = record["strategy"]["params"]
    model_fitness = float(strat(hexlab.evaluate_gaits(robot, best[None], rule), **params).total[0])
    mujoco_fitness = float(strat(evaluate_physics(robot, best[None], CYCLES), **params).total[0])
    check = walk_check(robot, best[None], CYCLES, rule).iloc[0]
    spent = getattr(getattr(run.ga, "transfer", None), "mujoco_walks", 0)
    return {"method": method, "strategy": strategy, "seed": seed, "motion_rule": rule,
            "run_fitness": float(record["best_fitness"]), "model_fitness": model_fitness,
            "mujoco_fitness": mujoco_fitness, **{k: check[k] for k in check.index},
            "mujoco_evaluations": int(spent), "generations": int(record["generation"]),
            "evaluations": int(record["timings"]["evaluations"]), "wall_s": wall,
            "best_states": json.dumps(best.tolist()), "reproduce": record["reproduce"]}


def tripod(cycles: int = CYCLES) -> dict:
    """The tripod preset's walk in the model and MuJoCo (the goal's speed reference)."""
    import hexlab
    from hexlab.transfer import walk_check

    row = walk_check(hexlab.default_robot(), hexlab.load_preset("tripod").states[None], cycles).iloc[0]
    return {k: (bool(v) if k == "fell" else float(v)) for k, v in row.items()} | {"cycles": cycles}


def main() -> None:
    from hexlab.fileio import atomic_write_text

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="compute the cells that are missing")
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS), metavar="METHOD")
    parser.add_argument("--strategies", nargs="+", default=list(STRATEGIES))
    parser.add_argument("--seeds", default="1-10", help="e.g. 1-10 or 1,3,5")
    parser.add_argument("--runs", type=Path, default=ROOT / "runs" / "reality-gap", help="where the runs are recorded")
    args = parser.parse_args()
    if not args.run:
        parser.error("nothing to do: give --run (the tables are rendered by python -m hexlab.docblocks)")
    seeds = _seeds(args.seeds)
    if not TRIPOD.is_file():
        atomic_write_text(TRIPOD, json.dumps(tripod(), indent=2) + "\n")
    done = pd.read_parquet(CELLS) if CELLS.is_file() else None
    have = set() if done is None else set(zip(done["method"], done["strategy"], done["seed"]))
    for method in args.methods:
        for strategy in args.strategies:
            for seed in seeds:
                if (method, strategy, seed) in have:
                    continue
                row = pd.DataFrame([run_cell(method, strategy, seed, args.runs)])
                done = row if done is None else pd.concat([done, row], ignore_index=True)
                done.to_parquet(CELLS, index=False)  # after every cell: an interrupted study keeps its work
                r = row.iloc[0]
                print(f"{method} {strategy} seed {seed}: ratio {r['ratio']:.2f}, direction {r['direction_error_deg']:.1f}"
                      f" deg, fell {bool(r['fell'])}, MuJoCo {r['physics_mm_per_cycle']:.1f} mm/cycle, "
                      f"{r['mujoco_evaluations']} walks, {r['wall_s']:.0f} s", flush=True)


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        out += list(range(int(low), int(high or low) + 1))
    return out


# ------------------------------------------------------------------ the goal and the tables


def meets(cells: pd.DataFrame, tripod_mm_per_cycle: float, scale: float = 1.0) -> pd.DataFrame:
    """Per cell, each part of the goal (booleans) at the thresholds scaled by ``scale`` (1: the goal's)."""
    low, high = RATIO_BAND
    width = math.log(high) * scale, math.log(1.0 / low) * scale  # the band scaled in log ratio
    ratio = cells["ratio"]
    out = pd.DataFrame({
        "no fall": ~cells["fell"].astype(bool),
        "distance ratio": (np.log(ratio) <= width[0]) & (np.log(ratio) >= -width[1]),
        "direction": cells["direction_error_deg"] <= DIRECTION_DEG * scale,
        "speed": cells["physics_mm_per_cycle"] >= SPEED_SHARE * scale * tripod_mm_per_cycle,
        "budget": cells["mujoco_evaluations"] <= BUDGET,
    })
    out["goal"] = out.all(axis=1)
    return out


@lru_cache(maxsize=4)
def _load(folder: str) -> tuple[pd.DataFrame, dict]:
    here = Path(folder)
    return pd.read_parquet(here / "cells.parquet"), json.loads((here / "tripod.json").read_text(encoding="utf-8"))


def summary(cells: pd.DataFrame, tripod_mm: float) -> pd.DataFrame:
    """One row per (method, strategy): seeds meeting the goal and each of its parts, and the medians."""
    parts = meets(cells, tripod_mm)
    rows = []
    for (method, strategy), g in cells.groupby(["method", "strategy"], sort=False):
        p = parts.loc[g.index]
        rows.append({"method": method, "strategy": strategy, "seeds": len(g), **{k: int(p[k].sum()) for k in p},
                     "median ratio": g["ratio"].median(), "median direction error": g["direction_error_deg"].median(),
                     "median MuJoCo mm/cycle": g["physics_mm_per_cycle"].median(),
                     "median model fitness": g["model_fitness"].median(),
                     "median MuJoCo fitness": g["mujoco_fitness"].median(),
                     "MuJoCo evaluations": g["mujoco_evaluations"].median(), "median wall s": g["wall_s"].median()})
    return pd.DataFrame(rows)


def _fmt(value) -> str:
    from hexlab.docblocks import figure

    return figure(float(value)) if isinstance(value, (float, np.floating)) else str(value)


def table(cells_path: Path, tripod_path: Path) -> str:
    """docs/reality-gap.md's main table: each method and strategy, the goal and its parts (seeds of 10)."""
    cells, trip = _load(str(cells_path.parent))
    frame = summary(cells, trip["physics_mm_per_cycle"])
    order = {m: i for i, m in enumerate(METHODS)}
    frame = frame.sort_values(["strategy", "method"], key=lambda c: c.map(order) if c.name == "method" else c,
                              kind="stable")
    head = ["method", "strategy", "goal (seeds)", "no fall", "ratio 0.8-1.25", "direction <= 10 deg",
            "speed >= half tripod", "median ratio", "median direction error (deg)", "median MuJoCo mm/cycle",
            "median model fitness", "median MuJoCo fitness", "MuJoCo evaluations", "median wall time (s)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in frame.iterrows():
        n = r["seeds"]
        lines.append("| " + " | ".join([
            r["method"], r["strategy"], f"**{r['goal']}/{n}**" if r["goal"] >= GOAL_SEEDS else f"{r['goal']}/{n}",
            f"{r['no fall']}/{n}", f"{r['distance ratio']}/{n}", f"{r['direction']}/{n}", f"{r['speed']}/{n}",
            *(_fmt(r[k]) for k in ("median ratio", "median direction error", "median MuJoCo mm/cycle",
                                   "median model fitness", "median MuJoCo fitness", "MuJoCo evaluations",
                                   "median wall s"))]) + " |")
    return "\n".join(lines)


def robustness(cells_path: Path, tripod_path: Path) -> str:
    """The goal's verdict per method with every threshold at x0.5, x1 and x1.5 (seeds of 10 meeting it)."""
    cells, trip = _load(str(cells_path.parent))
    head = ["method", "strategy", "thresholds x0.5", "x1 (the goal)", "x1.5"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    verdicts = {s: meets(cells, trip["physics_mm_per_cycle"], s)["goal"] for s in (0.5, 1.0, 1.5)}
    for (method, strategy), g in cells.groupby(["method", "strategy"], sort=False):
        lines.append(f"| {method} | {strategy} | " + " | ".join(
            f"{int(verdicts[s].loc[g.index].sum())}/{len(g)}" for s in (0.5, 1.0, 1.5)) + " |")
    return "\n".join(lines)


def verdict(cells_path: Path, tripod_path: Path) -> str:
    """One paragraph: which method meets the goal (in how many seeds, at what cost), or how close each comes."""
    cells, trip = _load(str(cells_path.parent))
    frame = summary(cells, trip["physics_mm_per_cycle"])
    winners = frame[frame["goal"] >= GOAL_SEEDS]
    if len(winners):
        parts = [f"{r['method']} under {r['strategy']} ({r['goal']} of {r['seeds']} seeds, a median "
                 f"{_fmt(r['MuJoCo evaluations'])} MuJoCo evaluations and {_fmt(r['median wall s'])} s a run)"
                 for _, r in winners.iterrows()]
        return "The goal is met by " + "; ".join(parts) + "."
    best = frame.sort_values("goal", ascending=False, kind="stable")
    parts = []
    for _, r in best.iterrows():
        n = r["seeds"]
        misses = ", ".join(f"{k} {r[k]}/{n}" for k in ("no fall", "distance ratio", "direction", "speed")
                           if r[k] < GOAL_SEEDS)
        parts.append(f"{r['method']} under {r['strategy']} {r['goal']}/{n} (short on {misses or 'the budget'})")
    return (f"No method meets the goal in {GOAL_SEEDS} of 10 seeds. Seeds meeting every part: "
            + "; ".join(parts) + ".")


if __name__ == "__main__":
    main()
