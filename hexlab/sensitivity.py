"""The readings sensitivity study: each reading varied alone from the defaults, its tables and §4 verdicts.

An **arm** is a study folder (``runs.parquet``, ``generations.parquet``) whose runs
share one set of readings: the defaults (hexlab's committed ``docs/study``), or the
defaults with one reading changed. :func:`arm_runs` re-evaluates every best gait
under its own run's readings (so columns such as ``slide_mm`` are measured by the
current model even for tables written before they existed), :func:`reading_table`
gives the per-reading table of docs/readings.md, :func:`claim_verdicts` the
verdict per reading for each claim of the paper's section 4, by the rules of
:mod:`hexlab.verdicts`, and :func:`robustness` every verdict with each of its
thresholds moved.

Typical use::

    runs = study_runs(root=".")                 # every committed arm's runs, one row per run
    table = reading_table(runs)                 # (arm, strategy) -> medians
    verdicts = claim_verdicts(runs)             # (arm, claim) -> share of runs, verdict
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from hexlab import verdicts as V
from hexlab.errors import InvalidInputError
from hexlab.readings import READINGS, from_manifest
from hexlab.trig import atan2_array
from hexlab.verdicts import PAPER_BEST, PAPER_GENERATIONS

__all__ = [
    "Arm",
    "DEFAULTS",
    "study_arms",
    "PAPER_BEST",
    "PAPER_GENERATIONS",
    "arm_runs",
    "study_runs",
    "reading_table",
    "claim_verdicts",
    "robustness",
    "tripod_mm_per_lift",
    "COMBINATIONS",
    "JOINT",
    "combination_runs",
    "random_control",
    "control_table",
    "closest_combination",
]

STRATEGY_ORDER = ("distance", "target", "bounded", "paper")
#: The horizon over which a best gait's path is checked against the corridor (eq. 16, §3.1).
CORRIDOR_CYCLES = 100


@dataclass(frozen=True)
class Arm:
    """One arm of the study: ``folder`` (relative to the repository root) under ``changes`` from the defaults."""

    name: str
    folder: str
    changes: Mapping[str, Any]


#: The baseline arm: the committed study of docs/study.md, every reading at its default.
DEFAULTS = Arm("defaults", "docs/study", {})
#: Where the one-reading arms live: one folder per arm, named ``reading=value``.
ARMS_FOLDER = "docs/readings-study"


def arm_for(folder: str | Path, name: str | None = None) -> Arm | None:
    """The arm a folder named ``reading=value`` holds (``None`` if the name is not one reading)."""
    name = name or Path(folder).name
    key, sep, text = name.partition("=")
    if not sep or key not in READINGS:
        return None
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        value = text
    try:
        value = READINGS[key].check(value)
    except InvalidInputError:  # a folder whose value the reading does not allow is not an arm
        return None
    return Arm(name, str(folder), {key: value})


def study_arms(root: str | Path = ".", folder: str = ARMS_FOLDER) -> tuple[Arm, ...]:
    """The defaults, then every one-reading arm committed under ``root/folder`` (registry order, then name).

    An arm is any subfolder named ``reading=value`` that holds a ``runs.parquet``, so a new
    arm joins every table (verdicts, robustness, corridor, controls) by committing its folder.
    """
    order = {name: i for i, name in enumerate(READINGS)}
    found = []
    base = Path(root) / folder
    for sub in sorted(base.iterdir()) if base.is_dir() else ():
        arm = arm_for(f"{folder}/{sub.name}") if (sub / "runs.parquet").is_file() else None
        if arm is not None:
            found.append(arm)
    found.sort(key=lambda a: (order[next(iter(a.changes))], a.name))
    return (DEFAULTS, *found)


#: The joint search: the ``paper`` strategy under every combination of the :data:`JOINT`
#: readings (2 values each, 16 combinations x 3 seeds x 700 generations), one sweep folder.
COMBINATIONS = "docs/readings-study/combinations"
JOINT: tuple[str, ...] = ("target_mm", "beta_unit", "gene_order", "motion_rule")


def tripod_mm_per_lift(robot=None) -> float:
    """Forward mm per foot lift of the tripod preset (the efficiency yardstick of the verdicts)."""
    from hexlab.gait import load_preset
    from hexlab.motion import evaluate_gaits
    from hexlab.robot import default_robot

    s = evaluate_gaits(robot or default_robot(), load_preset("tripod").states)
    return float(s.rho_mm[0] / s.steps[0])


def _first_reaching(generations, target: float) -> dict[str, float]:
    """run_id -> first generation whose best is >= ``target`` (NaN: never)."""
    out = {}
    for run_id, g in generations.groupby("run_id", sort=False):
        hit = g.loc[g["best"] >= target, "generation"]
        out[run_id] = float(hit.iloc[0]) if len(hit) else float("nan")
    return out


def arm_runs(folder: str | Path, arm: str, robot=None):
    """One row per run of a study folder, its best gait re-measured under the run's own readings.

    Columns: ``arm, run_id, strategy, seed, best_fitness, best_generation, population``,
    ``generations`` (the run's budget so far), ``gen_to_paper_best`` (first generation whose best own
    fitness reached 61.06; NaN if never), ``paper_score`` (eq. 20 under the run's
    readings), ``direction_deg``, ``heading_change_deg`` (per cycle), ``rho_mm`` (per
    cycle), ``steps``, ``height_std_mm``, ``height_mean_mm``, ``unstable_fraction`` (share
    of the cycle's poses that would tip), ``slide_mm`` (stance-foot slide per cycle),
    ``mm_per_lift`` (``rho / steps``), ``corridor_cycle`` (the first of the 100 eq. 16
    cycles whose ``|x|`` exceeds the run's ``boundary_mm``; 0: the path stays inside),
    ``best_states`` (JSON) and one ``reading_<name>`` column per reading. Only finished
    runs are included.
    """
    import pandas as pd

    from hexlab.fitness import corridor_exit, get_strategy
    from hexlab.readings import evaluate
    from hexlab.robot import default_robot
    from hexlab.runs import apply_readings
    from hexlab.summary import extrapolate_path

    folder = Path(folder)
    runs = pd.read_parquet(folder / "runs.parquet")
    generations = pd.read_parquet(folder / "generations.parquet", columns=["run_id", "generation", "best"])
    reach = _first_reaching(generations, PAPER_BEST)
    budget = generations.groupby("run_id")["generation"].max()
    robot = robot or default_robot()
    rows = []
    for _, r in runs[runs["status"] == "finished"].iterrows():  # an unfinished run is missing, not shorter
        if "readings" in r and isinstance(r["readings"], str):
            readings = from_manifest({"readings": json.loads(r["readings"])})
        else:  # tables written before readings were recorded
            readings = from_manifest({"strategy": {"params": json.loads(r["strategy_params"])},
                                      "config": json.loads(r["ga"])})
        rows.append((r, readings))
    out = []
    for key in dict.fromkeys(json.dumps(rd, sort_keys=True) for _, rd in rows):
        group = [(r, rd) for r, rd in rows if json.dumps(rd, sort_keys=True) == key]
        readings = json.loads(key)
        states = np.stack([np.asarray(json.loads(r["best_states"]), dtype=np.int64) for r, _ in group])
        s = evaluate(robot, states, readings)
        paper = get_strategy("paper")(s, **apply_readings("paper", None, readings)[1]).total
        left = corridor_exit(extrapolate_path(s, CORRIDOR_CYCLES), readings["boundary_mm"])
        for j, (r, _) in enumerate(group):
            out.append({
                "arm": arm, "run_id": r["run_id"], "strategy": r["strategy"], "seed": int(r["seed"]),
                "best_fitness": float(r["best_fitness"]), "best_generation": int(r["best_generation"]),
                "population": int(r["population_size"]),
                "generations": int(budget.get(r["run_id"], r["generation"])),
                "gen_to_paper_best": reach.get(r["run_id"], float("nan")),
                "paper_score": float(paper[j]),
                "direction_deg": float(s.direction_deg[j]), "heading_change_deg": float(s.heading_change_deg[j]),
                "rho_mm": float(s.rho_mm[j]), "steps": float(s.steps[j]), "height_std_mm": float(s.height_std_mm[j]),
                "height_mean_mm": float(s.height_mean_mm[j]), "unstable_fraction": float(s.unstable_fraction[j]),
                "slide_mm": float(s.slide_mm[j]), "mm_per_lift": float(s.rho_mm[j] / max(s.steps[j], 1.0)),
                "corridor_cycle": int(left[j]),
                "best_states": r["best_states"],
                **{f"reading_{k}": v for k, v in readings.items()},
            })
    frame = pd.DataFrame(out)
    if not len(frame):
        return frame
    order = {n: i for i, n in enumerate(STRATEGY_ORDER)}
    return frame.sort_values(["strategy", "seed"], key=lambda c: c.map(order) if c.name == "strategy" else c,
                             ignore_index=True)


def affected(arm: Arm) -> tuple[str, ...]:
    """The built-in strategies whose runs an arm's changes can alter (a fitness reading: those having it)."""
    from hexlab.fitness import get_strategy

    out = []
    for strategy in STRATEGY_ORDER:
        if any(READINGS[k].kind != "fitness" or k in get_strategy(strategy).defaults for k in arm.changes):
            out.append(strategy)
    return tuple(out) if arm.changes else STRATEGY_ORDER


def study_runs(arms: Sequence[Arm] | None = None, root: str | Path = ".", robot=None):
    """:func:`arm_runs` of every arm whose folder exists under ``root``, concatenated.

    A strategy an arm's reading cannot alter (``beta_unit`` and ``distance``, say)
    is not re-run: its rows are the first arm's (the defaults') runs, which are
    identical by construction; ``shared`` marks them.
    """
    import pandas as pd

    arms = study_arms(root) if arms is None else tuple(arms)
    frames = {a.name: arm_runs(Path(root) / a.folder, a.name, robot) for a in arms
              if (Path(root) / a.folder / "runs.parquet").is_file()}
    frames = {k: v for k, v in frames.items() if len(v)}  # an arm with no finished run yet
    base = frames.get(arms[0].name)
    out = []
    for a in arms:
        if a.name not in frames:
            continue
        own = frames[a.name].assign(shared=False)
        own = own[own["strategy"].isin(affected(a))]
        if base is not None and a is not arms[0]:
            same = base[~base["strategy"].isin(affected(a))].assign(arm=a.name, shared=True)
            own = pd.concat([same, own], ignore_index=True)
        out.append(own)
    frame = pd.concat(out, ignore_index=True)
    order = {n: i for i, n in enumerate(STRATEGY_ORDER)}
    arm_order = {a.name: i for i, a in enumerate(arms)}
    return frame.sort_values(["arm", "strategy", "seed"], ignore_index=True,
                             key=lambda c: c.map(arm_order) if c.name == "arm" else
                             c.map(order) if c.name == "strategy" else c)


def reading_table(runs):
    """Medians per (arm, strategy): the table of docs/readings.md.

    Columns: ``runs``, ``best fitness`` (own strategy), ``abs direction`` (deg from
    straight ahead), ``abs heading change`` (deg/cycle), ``mm/cycle``, ``steps``,
    ``slide`` (mm/cycle), ``reached 61.06`` (runs whose own best reached it, of all),
    ``generation to 61.06`` (median over the runs that reached it), ``leave corridor``
    (runs whose best gait's 100-cycle path leaves ``|x| <= boundary_mm``, of all) and
    ``cycle left`` (median (first-last) of the cycles at which those leave).
    """
    import pandas as pd

    rows = []
    for (arm, strategy), g in runs.groupby(["arm", "strategy"], sort=False):
        reached = g["gen_to_paper_best"].dropna()
        rows.append({
            "arm": arm, "strategy": strategy, "runs": len(g),
            "best fitness": g["best_fitness"].median(),
            "abs direction (deg)": g["direction_deg"].abs().median(),
            "abs heading change (deg/cycle)": g["heading_change_deg"].abs().median(),
            "mm/cycle": g["rho_mm"].median(), "steps": g["steps"].median(), "slide (mm/cycle)": g["slide_mm"].median(),
            "reached 61.06": f"{len(reached)}/{len(g)}",
            "generation to 61.06": reached.median() if len(reached) else float("nan"),
            **corridor_cells(g["corridor_cycle"]),
        })
    return pd.DataFrame(rows)


def corridor_cells(cycles) -> dict[str, str]:
    """``leave corridor`` (``n/N``) and ``cycle left`` (``median (first-last)``) of a group's exit cycles."""
    left = cycles[cycles > 0]
    span = f"{left.median():g} ({left.min()}-{left.max()})" if len(left) else "–"
    return {"leave corridor": f"{len(left)}/{len(cycles)}", "cycle left": span}


def claim_verdicts(runs, lift: float | None = None):
    """Per (arm, claim): the runs meeting the claim's rule and the verdict (:func:`hexlab.verdicts.claim_verdicts`)."""
    return V.claim_verdicts(runs, tripod_mm_per_lift() if lift is None else lift)


def robustness(runs, lift: float | None = None):
    """Every verdict under every variation of its rule (:func:`hexlab.verdicts.robustness`)."""
    return V.robustness(runs, tripod_mm_per_lift() if lift is None else lift)


def changed_reading(arm: Arm) -> str:
    """``name: default -> value`` for an arm (``defaults`` for the baseline)."""
    if not arm.changes:
        return "defaults"
    return ", ".join(f"{k}: {READINGS[k].default} -> {v}" for k, v in arm.changes.items())


#: The random-search control (:func:`random_control`): tables simulated per call.
RANDOM_BATCH = 10_000


def _readings_of(row) -> dict[str, Any]:
    return {k: row[f"reading_{k}"] for k in READINGS}


def random_control(runs, robot=None, batch_size: int = RANDOM_BATCH):
    """The random-search control of every run: the best of as many random tables as the run's GA evaluated.

    For each (arm, strategy, seed) of ``runs`` (:func:`arm_runs` rows), random tables drawn
    with ``numpy.random.default_rng(seed)`` (:func:`hexlab.randomsearch.random_search`; the
    same tables for every arm and strategy of a seed), simulated under the run's motion
    rule and scored by the run's strategy under its readings, as many as the GA evaluated
    (``population x (generations + 1)``). One row per run:
    ``arm, strategy, seed, evaluations, best, best_index, reached_index`` (the first table
    scoring at least 61.06; -1: none did), ``generation_reached`` (its GA-generation
    equivalent, ``index // population``) and ``best_states`` (JSON).
    """
    import pandas as pd

    from hexlab.fitness import get_strategy
    from hexlab.randomsearch import random_search
    from hexlab.readings import evaluate
    from hexlab.robot import default_robot
    from hexlab.runs import apply_readings

    robot = robot or default_robot()
    keys = {}  # (seed, budget, population, motion rule) -> {score key: (strategy, readings)}
    rows = []
    for _, r in runs.iterrows():
        readings = _readings_of(r)
        population = int(r["population"]) if "population" in r else 100
        budget = population * (int(r["generations"]) + 1)
        score_key = json.dumps([r["strategy"], readings], sort_keys=True, default=str)
        keys.setdefault((int(r["seed"]), budget, population, readings["motion_rule"]), {})[score_key] = (
            r["strategy"], readings)
        rows.append((r["arm"], r["strategy"], int(r["seed"]), budget, population, readings["motion_rule"], score_key))
    found = {}
    for (seed, budget, population, rule), wanted in keys.items():
        scores = {k: (lambda name, rd: lambda summary: get_strategy(name)(
            summary, **apply_readings(name, None, rd)[1]).total)(name, rd) for k, (name, rd) in wanted.items()}
        result = random_search(budget, seed, lambda luts, rule=rule: evaluate(robot, luts, {"motion_rule": rule}),
                               scores, batch_size=batch_size, reach=PAPER_BEST, population=population)
        for k, v in result.items():
            found[(seed, budget, population, rule, k)] = v
    out = []
    for arm, strategy, seed, budget, population, rule, k in rows:
        v = found[(seed, budget, population, rule, k)]
        out.append({"arm": arm, "strategy": strategy, "seed": seed, "evaluations": v.evaluations, "best": v.best,
                    "best_index": v.best_index, "reached_index": v.reached_index,
                    "generation_reached": v.generation_reached,
                    "best_states": json.dumps(v.best_states.astype(int).tolist())})
    return pd.DataFrame(out)


def control_table(runs, control):
    """Per (arm, strategy): the GA's median best beside random search's on the same budget and seeds.

    Columns: ``runs``, ``evaluations`` (per run), ``GA median best``, ``random median best``,
    ``GA - random`` (the difference of the medians), ``GA above random`` (seeds, of all, where
    the GA's best is higher), ``GA generation to 61.06`` and ``random generation to 61.06``
    (medians over the seeds that reached it; random search's is the GA generation by which as
    many tables were drawn), ``random reached 61.06`` (seeds, of all).
    """
    import pandas as pd

    both = runs.merge(control, on=["arm", "strategy", "seed"], suffixes=("", "_random"))
    rows = []
    for (arm, strategy), g in both.groupby(["arm", "strategy"], sort=False):
        ga_gen, rnd_gen = g["gen_to_paper_best"].dropna(), g["generation_reached"].dropna()
        rows.append({"arm": arm, "strategy": strategy, "runs": len(g), "evaluations": int(g["evaluations"].max()),
                     "GA median best": g["best_fitness"].median(), "random median best": g["best"].median(),
                     "GA - random": g["best_fitness"].median() - g["best"].median(),
                     "GA above random": f"{int((g['best_fitness'] > g['best']).sum())}/{len(g)}",
                     "GA generation to 61.06": ga_gen.median() if len(ga_gen) else float("nan"),
                     "random generation to 61.06": rnd_gen.median() if len(rnd_gen) else float("nan"),
                     "random reached 61.06": f"{len(rnd_gen)}/{len(g)}"})
    return pd.DataFrame(rows)


#: The one MuJoCo setting of the reality-gap table: hexlab.physics' defaults (rubber feet,
#: position servos of kp 40 N m/rad), 2 cycles after the lead-in.
PHYSICS_SETTING: dict[str, float] = {"friction": 1.0, "servo_kp": 40.0}
PHYSICS_CYCLES = 2


def physics_replay(runs, robot=None, cycles: int = PHYSICS_CYCLES, setting: Mapping[str, float] | None = None):
    """Every run's best gait walked in MuJoCo beside the model (under the run's motion rule).

    One row per run: ``arm, run_id, strategy, fell``, ``model_mm`` and ``physics_mm``
    (distance over ``cycles`` cycles from the first pose of the first cycle, each in
    its own start frame), ``ratio`` (physics / model; NaN when the model does not
    move) and ``direction_error_deg`` (angle between the two displacements, 0..180).
    """
    import pandas as pd

    from hexlab.gait import Gait
    from hexlab.motion import simulate
    from hexlab.physics import PhysicsOptions, _path_summary, simulate_physics
    from hexlab.robot import default_robot

    robot = robot or default_robot()
    options = PhysicsOptions(**{**PHYSICS_SETTING, **(setting or {})})
    rows = []
    for _, r in runs.iterrows():
        gait = Gait(np.asarray(json.loads(r["best_states"]), dtype=np.int64))
        traj = simulate(robot, gait, cycles=cycles, motion_rule=r["reading_motion_rule"]).trajectory
        walk = simulate_physics(robot, gait, cycles, options, states=traj.states)
        start = traj.cycle_start
        model = _path_summary(traj.x_mm, traj.y_mm, traj.heading_deg, traj.height_mm, start)
        physics = _path_summary(walk.x_mm, walk.y_mm, walk.heading_deg, walk.height_mm, start)
        a = atan2_array(model["dx_mm"], model["dy_mm"])
        b = atan2_array(physics["dx_mm"], physics["dy_mm"])
        error = abs((np.degrees(b - a) + 180.0) % 360.0 - 180.0)
        rows.append({"arm": r["arm"], "run_id": r["run_id"], "strategy": r["strategy"], "fell": bool(walk.fell),
                     "model_mm": model["distance_mm"], "physics_mm": physics["distance_mm"],
                     "ratio": physics["distance_mm"] / model["distance_mm"] if model["distance_mm"] > 1.0 else np.nan,
                     "direction_error_deg": float(error) if model["distance_mm"] > 1.0 else np.nan})
    return pd.DataFrame(rows)


def physics_table(replay):
    """Per (arm, strategy): share walking without falling, median distance ratio, median direction error."""
    import pandas as pd

    rows = []
    for (arm, strategy), g in replay.groupby(["arm", "strategy"], sort=False):
        rows.append({"arm": arm, "strategy": strategy, "gaits": len(g),
                     "walk without falling": f"{int((~g['fell']).sum())}/{len(g)}",
                     "distance ratio": g["ratio"].median(), "direction error (deg)": g["direction_error_deg"].median()})
    return pd.DataFrame(rows)


def _cell(value) -> str:
    if isinstance(value, (float, np.floating)):
        if np.isnan(value):
            return "–"
        return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"
    return str(value)


def markdown(frame, columns: Sequence[str] | None = None) -> str:
    """A pipe table of ``frame`` (3 significant digits; NaN as –)."""
    columns = list(columns or frame.columns)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(_cell(row[c]) for c in columns) + " |")
    return "\n".join(lines)


def verdict_matrix(verdicts, standing: Mapping[tuple[str, str], str] | None = None) -> str:
    """Claims as rows, arms as columns: ``verdict (meet/runs)``, with each verdict's :func:`hexlab.verdicts.standing`."""
    arms = list(dict.fromkeys(verdicts["arm"]))
    lines = ["| §4 claim (strategy) | " + " | ".join(arms) + " |", "|" + "---|" * (len(arms) + 1)]
    for claim in V.CLAIMS.values():
        cells = []
        for arm in arms:
            v = verdicts[(verdicts["arm"] == arm) & (verdicts["claim"] == claim.name)].iloc[0]
            cell = v["verdict"] if v["runs"] == 0 else f"{v['verdict']} ({v['meet']}/{v['runs']})"
            if standing is not None and v["runs"]:
                cell += f", {standing[(arm, claim.name)]}"
            cells.append(cell)
        lines.append(f"| {claim.name} ({claim.strategy}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def robustness_matrix(table) -> str:
    """docs/readings.md's robustness table: every variation as a row, arms as columns, a flipped verdict in bold."""
    arms = list(dict.fromkeys(table["arm"]))
    lines = ["| §4 claim | the rule read with | " + " | ".join(arms) + " |", "|" + "---|" * (len(arms) + 2)]
    for (claim, variation, factor), g in table.groupby(["claim", "variation", "factor"], sort=False):
        cells = []
        for arm in arms:
            v = g[g["arm"] == arm]
            if not len(v) or v["runs"].iloc[0] == 0:
                cells.append("not run")
                continue
            v = v.iloc[0]
            cell = f"{v['verdict']} ({v['meet']}/{v['runs']})"
            cells.append(f"**{cell}**" if v["flipped"] else cell)
        lines.append(f"| {claim} | {variation} ({factor}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _arms_of(runs) -> list[Arm]:
    """The arms of a runs table, by their names."""
    return [DEFAULTS if name == DEFAULTS.name else arm_for(name, name) for name in dict.fromkeys(runs["arm"])]


def coverage(runs, seeds: int = 10):
    """Per arm and affected strategy: finished runs of the designed ``seeds``, and which are missing."""
    import pandas as pd

    rows = []
    for a in _arms_of(runs):
        for strategy in affected(a):
            own = ~runs["shared"] if "shared" in runs else True
            have = runs[(runs["arm"] == a.name) & (runs["strategy"] == strategy) & own]
            done = sorted(int(x) for x in have["seed"])
            missing = [x for x in range(1, seeds + 1) if x not in done]
            rows.append({"arm": a.name, "strategy": strategy, "finished": f"{len(done)}/{seeds}",
                         "missing seeds": ",".join(map(str, missing)) or "none"})
    return pd.DataFrame(rows)


def preset_rules_table(robot=None):
    """The hand-made presets under both motion rules: mm/cycle, heading change, slide, and the rigid/paper ratio."""
    import pandas as pd

    from hexlab.gait import load_preset
    from hexlab.readings import evaluate
    from hexlab.robot import default_robot

    robot = robot or default_robot()
    rows = []
    for name in ("tripod", "ripple", "wave"):
        states = load_preset(name).states
        paper, rigid = evaluate(robot, states), evaluate(robot, states, {"motion_rule": "rigid"})
        rows.append({"preset": name, "paper mm/cycle": paper.rho_mm[0], "rigid mm/cycle": rigid.rho_mm[0],
                     "rigid / paper": rigid.rho_mm[0] / paper.rho_mm[0],
                     "paper heading (deg/cycle)": paper.heading_change_deg[0],
                     "rigid heading (deg/cycle)": rigid.heading_change_deg[0],
                     "paper slide (mm/cycle)": paper.slide_mm[0], "rigid slide (mm/cycle)": rigid.slide_mm[0]})
    return pd.DataFrame(rows)


def combination_runs(root: str | Path = ".", robot=None):
    """:func:`arm_runs` of the joint-search folder, each run's ``arm`` named by its combination.

    The name lists the :data:`JOINT` readings that differ from the defaults
    (``defaults`` when none does), e.g. ``target_mm=10000, beta_unit=mm``.
    """
    folder = Path(root) / COMBINATIONS
    if not (folder / "runs.parquet").is_file():
        return None
    runs = arm_runs(folder, "joint", robot)
    if not len(runs):
        return None

    def name(row) -> str:
        changed = [f"{k}={_value(row[f'reading_{k}'])}" for k in JOINT if row[f"reading_{k}"] != READINGS[k].default]
        return ", ".join(changed) or "defaults"

    return runs.assign(arm=runs.apply(name, axis=1))


def _value(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def closest_combination(combos) -> dict[str, Any]:
    """The combination of the joint search closest to the paper's figures (:func:`closeness`), as a preset.

    Ties (equal distance) go to the combination that changes fewer readings, then to the
    first in table order. Returns the changes from the defaults.
    """
    table = closeness(combos)
    table = table.assign(changes=[0 if a == "defaults" else a.count(",") + 1 for a in table["arm"]])
    best = table.sort_values(["distance to the paper", "changes"], kind="stable").iloc[0]["arm"]
    row = combos[combos["arm"] == best].iloc[0]
    return {k: row[f"reading_{k}"] for k in JOINT if row[f"reading_{k}"] != READINGS[k].default}


def combination_table(combos):
    """The joint search's :func:`closeness` per combination, closest to the paper first, with its corridor exits."""
    import pandas as pd

    exits = pd.DataFrame([{"arm": arm, **corridor_cells(g["corridor_cycle"])}
                          for arm, g in combos.groupby("arm", sort=False)])
    return closeness(combos).merge(exits, on="arm").rename(columns={"arm": "combination"}).sort_values(
        "distance to the paper", kind="stable", ignore_index=True)


def render(runs, replay=None, lift: float | None = None, combos=None) -> str:
    """docs/readings.md's tables: per-reading tables, verdicts, the joint search and the reality gap."""
    table = reading_table(runs)
    lift = tripod_mm_per_lift() if lift is None else lift
    firm = robustness(runs, lift)
    parts = ["#### Per reading (median over seeds of each run's best gait)", "",
             markdown(table), "", "#### Direction of travel of the best gaits (|direction| from straight ahead: "
             + ", ".join(f"{k} {lo:g}-{min(hi, 180):g} deg" for k, (lo, hi) in V.DIRECTIONS.items()) + ")", "",
             markdown(V.direction_shares(runs)), "", "#### Verdicts per reading for each §4 claim", "",
             verdict_matrix(claim_verdicts(runs, lift), V.standing(firm)), "",
             "#### How firm each verdict is: every threshold of its rule at x0.5 and x1.5, and the paper-word "
             "alternatives (a verdict that changes is in bold)", "", robustness_matrix(firm)]
    parts += ["", "#### Missing runs (the design is 10 seeds x 700 generations per strategy and arm)", "",
              markdown(coverage(runs))]
    parts += ["", "#### How close each arm's `paper` runs come to the paper's figures (0 = exactly)", "",
              markdown(closeness(runs))]
    if combos is not None and len(combos):
        seeds = ",".join(str(s) for s in sorted(set(combos["seed"])))
        parts += ["", f"#### The joint search: `paper` under every combination of {', '.join(JOINT)} "
                  f"(seeds {seeds}, 700 generations), closest first", "", markdown(combination_table(combos))]
    parts += ["", "#### The presets under both motion rules", "", markdown(preset_rules_table())]
    if replay is not None and len(replay):
        parts += ["", "#### The reality gap: best gaits in MuJoCo (friction 1.0, servo kp 40 N m/rad, "
                  f"{PHYSICS_CYCLES} cycles)", "", markdown(physics_table(replay))]
    return "\n".join(parts)


def closeness(runs):
    """Per arm: how far its ``paper`` runs are from the paper's own figures (0 = the paper exactly).

    ``|median best - 61.06| / 61.06 + |log(median generation to 61.06 / 684)|`` (a run
    that never reached 61.06 counts as reaching it at its last generation + 1) ``+ (1 -
    share approximately straight) + (1 - share inefficient)``, with the thresholds of the
    final claim (:data:`hexlab.verdicts.CLAIMS`).
    """
    import pandas as pd

    lift = tripod_mm_per_lift()
    final = V.CLAIMS["approximately straight, inefficient, 61 %"].thresholds
    rows = []
    for arm, a in runs.groupby("arm", sort=False):
        g = a[a["strategy"] == "paper"]
        if not len(g):
            continue
        reach = g["gen_to_paper_best"].fillna(g["generations"] + 1).clip(lower=1)
        straight = (g["heading_change_deg"].abs() < final["max_turn"]).mean()
        inefficient = (g["mm_per_lift"] < final["lift_share"] * lift).mean()
        score = (abs(g["best_fitness"].median() - PAPER_BEST) / PAPER_BEST
                 + abs(np.log(reach.median() / PAPER_GENERATIONS)) + (1 - straight) + (1 - inefficient))
        rows.append({"arm": arm, "paper runs": len(g), "median best": g["best_fitness"].median(),
                     "median generation to 61.06": reach.median(), "approximately straight": straight,
                     "inefficient": inefficient, "distance to the paper": score})
    return pd.DataFrame(rows)


def claim_summary(verdicts, standing: Mapping[tuple[str, str], str] | None = None) -> list[str]:
    """One line per §4 claim: the arms under which it agrees, partly holds, disagrees (or is not run),
    and with ``standing`` (:func:`hexlab.verdicts.standing`) what each group of verdicts rests on."""
    lines = []
    for c in V.CLAIMS.values():
        claim, strategy, paper_says = c.name, c.strategy, c.paper
        v = verdicts[verdicts["claim"] == claim]
        parts = []
        for verdict in ("agrees", "partly", "disagrees", "not run"):
            arms = list(v.loc[v["verdict"] == verdict, "arm"])
            if not arms:
                continue
            part = f"{verdict} under {', '.join(f'`{a}`' for a in arms)}"
            if standing is not None and verdict != "not run":
                firm = {}
                for a in arms:
                    firm.setdefault(standing[(a, claim)], []).append(a)
                if len(firm) == 1:
                    part += f" ({next(iter(firm))}{' in each' if len(arms) > 1 else ''})"
                else:
                    part += " (" + "; ".join(f"{', '.join(f'`{a}`' for a in g)}: {k}" for k, g in firm.items()) + ")"
            parts.append(part)
        lines.append(f"* **{claim}** (`{strategy}`; the paper: {paper_says}): {'; '.join(parts)}.")
    return lines


def render_readme(runs, lift: float | None = None, combos=None) -> str:
    """The README's findings block: verdicts per reading, one line per claim, the paper strategy's figures
    per arm, and the joint search's closest combination."""
    lift = tripod_mm_per_lift() if lift is None else lift
    verdicts = claim_verdicts(runs, lift)
    standing = V.standing(robustness(runs, lift))
    paper = closeness(runs)[["arm", "paper runs", "median best", "median generation to 61.06",
                             "approximately straight", "inefficient"]]
    directions = V.direction_shares(runs[runs["strategy"] == "distance"]).drop(columns=["strategy"])
    parts = [verdict_matrix(verdicts), "", *claim_summary(verdicts, standing), "",
             "Where the `distance` gaits walk (\"diagonally\" in §4; |direction| from straight ahead: "
             + ", ".join(f"{k} {lo:g}-{min(hi, 180):g} deg" for k, (lo, hi) in V.DIRECTIONS.items()) + "):", "",
             markdown(directions), "",
             "The `paper` strategy against the paper's 61.06 % after 684 generations (medians; shares of runs):", "",
             markdown(paper)]
    if combos is not None and len(combos):
        best = combination_table(combos).iloc[0]
        parts += ["", f"Of the {combos['arm'].nunique()} combinations of {', '.join(JOINT)} (`paper`, seeds "
                  f"{','.join(str(s) for s in sorted(set(combos['seed'])))}), the closest to the paper's figures is "
                  f"**{best['combination']}** (`--readings paper-closest`): median best {_cell(best['median best'])} "
                  f"(the paper: 61.06), 61.06 first reached at a median generation "
                  f"{_cell(best['median generation to 61.06'])} (the paper: 684), approximately straight in "
                  f"{_cell(best['approximately straight'])} and inefficient in {_cell(best['inefficient'])} of its "
                  f"runs; distance to the paper {_cell(best['distance to the paper'])} (0 = the paper exactly)."]
    return "\n".join(parts)
