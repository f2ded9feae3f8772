"""Compute the committed illumination comparisons (docs/illumination.md reads their tables).

    nice -n 10 .venv/bin/python docs/illumination/compute.py          # all, a few minutes on 2 cores
    .venv/bin/python docs/illumination/compute.py --only landing      # one part

Writes, beside this file:

* ``ga_vs_map_elites.csv``: per seed and method, the same evaluation budget (the GA's 100 +
  100 per generation), coverage, QD-score and best quality on the ``travel`` map; the GA's
  map is every gait it evaluated, offered to an archive of the same cells, and random
  search's (the control) as many random tables, offered the same way.
  ``ga_vs_map_elites_duty.csv``: the same on the ``duty`` map (1,000 CVT cells).
* ``adapt.csv``: per damage and seed, Intelligent Trial and Error on a ``duty`` map of the
  intact robot: trials, the intact best gait's quality on the damaged robot (trial 1), the
  recovered quality, and the evaluations the paper's GA, re-run on the damaged robot, needed
  to reach it (empty: not within its budget).
* ``adapt_physics.csv``: the same maps and damages, every trial a MuJoCo walk of the damaged
  robot (``AdaptConfig(trials="physics")``, ``PHYSICS_CYCLES`` cycles, the last scored): trials,
  the intact best gait in MuJoCo on the intact and on the damaged robot (trial 1), the recovered
  quality in MuJoCo and the kinematic model's score of that gait on the damaged robot.
* ``landing.csv``: where the committed study's best gaits (docs/study/records) land on the
  travel map.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

import hexlab
import hexlab.fileio
from hexlab.adapt import AdaptConfig, adapt
from hexlab.damage import COMPARED_DAMAGES, damaged
from hexlab.evolution import GAConfig, GeneticAlgorithm
from hexlab.illumination import Illumination, IlluminationConfig, evaluate_behaviour, qd_score
from hexlab.runs import make_evaluator

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
GENERATIONS = 50                      # GA budget: 100 + 100 x 50 = 5,100 evaluations
BUDGET = 100 * (GENERATIONS + 1)
COMPARE_SEEDS = range(1, 6)
ADAPT_SEEDS = range(1, 11)
QUALITY = "paper"
PHYSICS_CYCLES = 1                    # MuJoCo trials: the first cycle after the lead-in, scored


def _row(method, seed, ill):
    e = ill.elites()
    return {"method": method, "seed": seed, "evaluations": ill.evaluations, "filled": len(e),
            "coverage": len(e) / ill.cells, "qd_score": qd_score(e.objective), "best": float(e.objective.max())}


METHODS = {"map_elites": "MAP-Elites", "ga": "paper's GA", "random": "random search"}


def ga_vs_map_elites(descriptor: str = "travel") -> pd.DataFrame:
    rows = []
    for seed in COMPARE_SEEDS:
        config = IlluminationConfig(descriptor=descriptor, quality=QUALITY, evaluations=BUDGET, batch_size=100)
        me = Illumination(config, seed=seed)
        for _ in me.run():
            pass
        rows.append(_row("map_elites", seed, me))
        passive = Illumination(config, seed=seed)  # its archive records what the GA tried
        ga = GeneticAlgorithm(GAConfig(generations=GENERATIONS), passive.insert, seed)
        for state in ga.run():
            pass
        row = _row("ga", seed, passive)
        assert row["best"] == state.best_fitness and passive.evaluations == state.evaluations == BUDGET
        rows.append(row)
        rows.append(_row("random", seed, random_map(config, seed)))
        print(*rows[-3:], flush=True)
    return pd.DataFrame(rows)


def random_map(config: IlluminationConfig, seed: int) -> Illumination:
    """The random-search control: ``BUDGET`` random tables (``hexlab.randomsearch.draw``, ``default_rng(seed)``)
    offered to an archive of the same cells, 100 at a time."""
    from hexlab.randomsearch import draw

    ill = Illumination(config, seed=seed)
    rng = np.random.default_rng(seed)
    while ill.evaluations < BUDGET:
        ill.insert(draw(rng, min(100, BUDGET - ill.evaluations)))
    return ill


def _ga_evaluations_to_reach(robot, target: float, seed: int) -> tuple[float, float]:
    ga = GeneticAlgorithm(GAConfig(generations=GENERATIONS), make_evaluator(robot, QUALITY), seed)
    for state in ga.run():
        if state.best_fitness >= target:
            return float(state.evaluations), state.best_fitness
    return float("nan"), state.best_fitness


def duty_map(seed: int) -> Illumination:
    """The intact robot's ``duty`` map of the adaptation comparisons (``BUDGET`` evaluations)."""
    ill = Illumination(IlluminationConfig(descriptor="duty", quality=QUALITY, evaluations=BUDGET,
                                          batch_size=100), seed=seed)
    for _ in ill.run():
        pass
    return ill


def adaptation() -> pd.DataFrame:
    rows = []
    robot = hexlab.default_robot()
    for seed in ADAPT_SEEDS:
        ill = duty_map(seed)
        elites = ill.elites()
        for spec in COMPARED_DAMAGES:
            broken = damaged(robot, spec)
            result = adapt(elites, ill.descriptor.ranges, broken, QUALITY)
            ga_evals, ga_best = _ga_evaluations_to_reach(broken, result.best_observed, seed)
            rows.append({"damage": spec, "seed": seed, "map_cells": len(elites), "intact_best": float(elites.objective.max()),
                         "trials": len(result.trials), "stop": result.stop_reason,
                         "intact_best_on_damaged": result.first_observed, "recovered": result.best_observed,
                         "ga_evaluations_to_recovered": ga_evals, "ga_best_in_budget": ga_best})
            print(rows[-1], flush=True)
    return pd.DataFrame(rows)


def _paper(summary) -> float:
    return float(hexlab.get_strategy(QUALITY)(summary).total[0])


def adaptation_physics() -> pd.DataFrame:
    from hexlab.physics import evaluate_physics

    rows = []
    robot = hexlab.default_robot()
    config = AdaptConfig(trials="physics", physics_cycles=PHYSICS_CYCLES)
    for seed in ADAPT_SEEDS:
        ill = duty_map(seed)
        elites = ill.elites()
        best = elites.states[elites.best()][None]
        intact_physics = _paper(evaluate_physics(robot, best, PHYSICS_CYCLES))
        for spec in COMPARED_DAMAGES:
            broken = damaged(robot, spec)
            start = time.perf_counter()
            result = adapt(elites, ill.descriptor.ranges, broken, QUALITY, config=config)
            rows.append({"damage": spec, "seed": seed, "map_cells": len(elites),
                         "intact_best": float(elites.objective.max()), "intact_best_physics": intact_physics,
                         "trials": len(result.trials), "stop": result.stop_reason,
                         "intact_best_on_damaged": result.first_observed, "recovered": result.best_observed,
                         "recovered_model": _paper(hexlab.evaluate_gaits(broken, result.best_states[None])),
                         "wall_s": time.perf_counter() - start})
            print(rows[-1], flush=True)
    return pd.DataFrame(rows)


def landing() -> pd.DataFrame:
    import json

    rows = []
    for manifest in sorted((ROOT / "docs" / "study" / "records").glob("*/manifest.json")):
        doc = json.loads(manifest.read_text())
        gait = hexlab.load_gait(manifest.parent / "best_gait.json")
        objective, measures = evaluate_behaviour(hexlab.default_robot(), gait.states[None], "travel", QUALITY)
        rows.append({"run": manifest.parent.name, "strategy": doc["strategy"]["name"], "direction_deg": measures[0, 0],
                     "heading_change_deg": measures[0, 1], "paper_fitness": objective[0]})
    return pd.DataFrame(rows)


def _md(frame: pd.DataFrame) -> str:
    head = "| " + " | ".join(frame.columns) + " |"
    rule = "|" + "---|" * len(frame.columns)
    body = ["| " + " | ".join(str(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def markdown_tables() -> dict[str, str]:
    """The tables docs/illumination.md shows, from the committed CSVs (a test checks they match)."""
    parts = []
    for name, cells, csv in (("`travel`", 1080, "ga_vs_map_elites.csv"), ("`duty`", 1000, "ga_vs_map_elites_duty.csv")):
        g = pd.read_csv(HERE / csv)
        c = g.groupby("method", sort=False).agg(
            seeds=("seed", "size"), evaluations=("evaluations", "first"), filled=("filled", "median"),
            coverage=("coverage", "median"), qd=("qd_score", "median"), best=("best", "median"),
            best_min=("best", "min"), best_max=("best", "max")).reset_index()
        parts.append(pd.DataFrame({
            "map": name, "method": c["method"].map(METHODS),
            "seeds": c["seeds"], "evaluations": c["evaluations"],
            "cells filled": [f"{f:.0f} of {cells}" for f in c["filled"]],
            "coverage": c["coverage"].map("{:.1%}".format), "QD-score": c["qd"].map("{:,.0f}".format),
            "best quality": [f"{b:.2f} ({lo:.2f}-{hi:.2f})" for b, lo, hi in zip(c.best, c.best_min, c.best_max)]}))
    comp = pd.concat(parts, ignore_index=True)
    a = pd.read_csv(HERE / "adapt.csv")
    rows = []
    for damage, d in a.groupby("damage", sort=False):
        reached = d["ga_evaluations_to_recovered"]
        rows.append({"damage": f"`{damage}`", "seeds": len(d), "ITE trials": f"{d.trials.median():g} ({d.trials.min()}-{d.trials.max()})",
                     "intact best, intact": f"{d.intact_best.median():.1f}",
                     "intact best, damaged (a)": f"{d.intact_best_on_damaged.median():.1f}",
                     "recovered by ITE": f"{d.recovered.median():.1f}",
                     "recovered / intact": f"{(d.recovered / d.intact_best).median():.0%}",
                     "GA evaluations to the same (b)": f"{reached.median():g} ({reached.min():g}-{reached.max():g}), "
                                                       f"{reached.isna().sum()} never",
                     f"GA best in {BUDGET:,}": f"{d.ga_best_in_budget.median():.1f}"})
    adapt_table = pd.DataFrame(rows)
    rows = []
    for damage, d in pd.read_csv(HERE / "adapt_physics.csv").groupby("damage", sort=False):
        gain = d.recovered - d.intact_best_on_damaged
        rows.append({"damage": f"`{damage}`", "seeds": len(d),
                     "ITE trials in MuJoCo": f"{d.trials.median():g} ({d.trials.min()}-{d.trials.max()})",
                     "stopped at 90 %": f"{(d.stop == 'alpha').sum()} of {len(d)}",
                     "intact best: map (model)": f"{d.intact_best.median():.1f}",
                     "intact best in MuJoCo, intact": f"{d.intact_best_physics.median():.1f}",
                     "intact best in MuJoCo, damaged (a)": f"{d.intact_best_on_damaged.median():.1f}",
                     "recovered by ITE in MuJoCo": f"{d.recovered.median():.1f}",
                     "gain over (a)": f"{gain.median():.1f} ({gain.min():.1f}-{gain.max():.1f})",
                     "recovered gait, damaged, model": f"{d.recovered_model.median():.1f}"})
    physics_table = pd.DataFrame(rows)
    lnd = pd.read_csv(HERE / "landing.csv")
    land = lnd.groupby("strategy", sort=False).agg(
        runs=("run", "size"), direction=("direction_deg", lambda v: v.abs().median()),
        heading=("heading_change_deg", lambda v: v.abs().median()), fitness=("paper_fitness", "median")).reset_index()
    land = pd.DataFrame({"strategy": land["strategy"], "runs": land["runs"],
                         "\\|direction\\| (median)": land["direction"].map("{:.1f}°".format),
                         "\\|heading change\\| per cycle": land["heading"].map("{:.2f}°".format),
                         "cell (10° x 2°) of the median": [f"[{10 * (d // 10):.0f}°, {10 * (d // 10) + 10:.0f}°) x [{2 * (h // 2):.0f}°, {2 * (h // 2) + 2:.0f}°)"
                                                           for d, h in zip(land.direction, land.heading)],
                         "paper fitness (median)": land["fitness"].map("{:.1f}".format)})
    return {"comparison": _md(comp), "adapt": _md(adapt_table), "adapt_physics": _md(physics_table),
            "landing": _md(land)}


# ------------------------------------------------------------------ docs/illumination.md's generated blocks


def _csv(name: str) -> pd.DataFrame:
    return pd.read_csv(HERE / name)


def table(name: str):
    """A renderer of one of :func:`markdown_tables`' tables (the block names its CSVs)."""
    return lambda *csvs: markdown_tables()[name]


comparison_table, landing_table, adapt_table, adapt_physics_table = (
    table(n) for n in ("comparison", "landing", "adapt", "adapt_physics"))


def budget(script: Path) -> str:
    """The comparisons' budget and seeds, from this script's constants."""
    return (f"Quality: the paper's fitness (`{QUALITY}`). Budget: {BUDGET:,} evaluations, the GA's 100 + 100 per "
            f"generation × {GENERATIONS} generations — small, because the machine it ran on was shared. Seeds "
            f"{COMPARE_SEEDS.start}-{COMPARE_SEEDS.stop - 1} for the comparison of searches, "
            f"{ADAPT_SEEDS.start}-{ADAPT_SEEDS.stop - 1} for the damage recovery.")


def _wins(frame: pd.DataFrame, a: str, b: str, column: str) -> str:
    x, y = (frame[frame["method"] == m].set_index("seed")[column] for m in (a, b))
    both = x.index.intersection(y.index)
    return f"{int((x[both] > y[both]).sum())} of {len(both)}"


def comparison_text(travel: Path, duty: Path) -> str:
    """What the comparison of MAP-Elites, the GA and random search shows, map by map."""
    from hexlab.docblocks import figure

    parts = []
    for name, path, cells in (("`travel`", travel, 1080), ("`duty`", duty, 1000)):
        g = pd.read_csv(path)
        med = g.groupby("method").median(numeric_only=True)
        line = (f"On the {name} map ({cells:,} cells) MAP-Elites fills a median {med.loc['map_elites', 'coverage']:.0%} "
                f"of the cells against the GA's {med.loc['ga', 'coverage']:.0%} (more in "
                f"{_wins(g, 'map_elites', 'ga', 'filled')} seeds) and has the higher QD-score in "
                f"{_wins(g, 'map_elites', 'ga', 'qd_score')} seeds (median {med.loc['map_elites', 'qd_score']:,.0f} "
                f"against {med.loc['ga', 'qd_score']:,.0f}); its best gait beats the GA's in "
                f"{_wins(g, 'map_elites', 'ga', 'best')} seeds (median {figure(med.loc['map_elites', 'best'], 4)} "
                f"against {figure(med.loc['ga', 'best'], 4)}).")
        if "random" in med.index:
            line += (f" Random search on the same budget fills {med.loc['random', 'coverage']:.0%}, scores a QD-score "
                     f"of {med.loc['random', 'qd_score']:,.0f} and finds a best gait of median "
                     f"{figure(med.loc['random', 'best'], 4)}: above the GA's in {_wins(g, 'random', 'ga', 'best')} "
                     f"seeds and above MAP-Elites' in {_wins(g, 'random', 'map_elites', 'best')}.")
        parts.append(line)
    return " ".join(parts) + " These are small-budget findings; they are not claims about long runs."


def landing_text(landing: Path) -> str:
    """Where each strategy's best gaits land: the direction class and the turn of the median gait."""
    from hexlab.docblocks import figure
    from hexlab.verdicts import DIRECTIONS

    g = pd.read_csv(landing)
    words = []
    for strategy, h in g.groupby("strategy", sort=False):
        d, turn = h["direction_deg"].abs().median(), h["heading_change_deg"].abs().median()
        kind = next(k for k, (lo, hi) in DIRECTIONS.items() if lo <= d < hi)
        words.append(f"`{strategy}` {kind} ({d:.0f}°) turning {figure(turn, 2)}° per cycle")
    return "Where each strategy's best gaits land (medians): " + "; ".join(words) + "."


def adapt_text(adapt_csv: Path) -> str:
    """What damage recovery in the kinematic model shows."""
    from hexlab.docblocks import figure, span

    a = pd.read_csv(adapt_csv)
    by = a.groupby("damage", sort=False)
    share = by.apply(lambda d: (d.recovered / d.intact_best).median(), include_groups=False)
    reached = a["ga_evaluations_to_recovered"]
    return (f"The damages take the intact best gait to {span(by.intact_best_on_damaged.median())} from "
            f"{figure(a.intact_best.median(), 2)} (medians); in {span(by.trials.median())} trials ITE finds a map "
            f"gait that recovers {span(share * 100)} % of the intact best, {int((a.stop == 'alpha').sum())} of "
            f"{len(a)} runs stopping at the 90 % criterion. The GA re-run needs a median of {reached.median():,.0f} "
            f"evaluations to match that (up to {reached.max():,.0f}; {int(reached.isna().sum())} never); given its "
            f"full {BUDGET:,} it ends at {span(by.ga_best_in_budget.median())}"
            + (f". So on this model the map's value is the number of *trials* — about "
               f"{reached.median() / a.trials.median():.0f}× fewer walks of the damaged robot in the median — not a "
               f"better final gait; on a real robot the trials are what cost."
               if a.ga_best_in_budget.median() > a.recovered.median() else
               f", below ITE's recovery: on this model the map gives both fewer trials and a better gait."))


def adapt_physics_text(physics_csv: Path) -> str:
    """What damage recovery with trials in MuJoCo shows."""
    from hexlab.docblocks import figure, span

    m = pd.read_csv(physics_csv)
    by = m.groupby("damage", sort=False)
    alpha = int((m.stop == "alpha").sum())
    above_damaged = int((m.recovered > m.intact_best_on_damaged).sum())
    above_intact = int((m.recovered > m.intact_best_physics).sum())
    return (f"What was run: `nice -n 10 .venv/bin/python docs/illumination/compute.py --only adapt_physics`, "
            f"{m.seed.nunique()} seeds x {m.damage.nunique()} damages, {int(m.trials.sum())} MuJoCo trials plus "
            f"{m.seed.nunique()} intact walks, {m.wall_s.sum():,.0f} s of wall time on the shared machine.\n\n"
            f"The reality gap comes first: the map's best gait, {figure(m.intact_best.median(), 3)} in the kinematic "
            f"model, scores a median {figure(m.intact_best_physics.median(), 2)} in MuJoCo on the *intact* robot "
            f"({span(m.drop_duplicates('seed').intact_best_physics)} over the seeds), and "
            f"{', '.join(figure(v, 2) for v in by.intact_best_on_damaged.median())} on the damaged robots. With the "
            f"kinematic map as prior and MuJoCo as the robot, {alpha} of {len(m)} runs stop at the 90 % criterion "
            f"before the trial cap (after {span(by.trials.median())} trials in the median, at most {m.trials.max()}), "
            f"at {', '.join(figure(v, 3) for v in by.recovered.median())} in MuJoCo: above the intact best gait's "
            f"MuJoCo score on the damaged robot in {above_damaged} of {len(m)} runs and above its score on the intact "
            f"robot in {above_intact} of {len(m)}. The recovered gait's kinematic-model score on the damaged robot "
            f"(last column) differs from its MuJoCo score gait by gait ({span(m.recovered_model)}).")


PARTS = {"ga_vs_map_elites": ga_vs_map_elites, "ga_vs_map_elites_duty": lambda: ga_vs_map_elites("duty"),
         "adapt": adaptation, "adapt_physics": adaptation_physics,
         "landing": landing}

if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--only", choices=sorted(PARTS), action="append")
    parser.add_argument("--tables", action="store_true", help="print the docs' tables from the committed CSVs")
    args = parser.parse_args()
    if args.tables:
        for name, text in markdown_tables().items():
            print(f"<!-- {name} -->\n{text}\n")
        raise SystemExit(0)
    for name in args.only or PARTS:
        start = time.perf_counter()
        table = PARTS[name]()
        print(f"{name}: {time.perf_counter() - start:.0f} s wall", flush=True)
        hexlab.fileio.atomic_write_text(HERE / f"{name}.csv", table.to_csv(index=False, float_format="%.6g"))
        print(f"wrote {HERE / (name + '.csv')}", flush=True)
