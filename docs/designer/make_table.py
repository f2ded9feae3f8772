"""Designed vs evolved gaits under every fitness strategy: ``python docs/designer/make_table.py [OUT_CSV]``.

Designed gaits: the presets (the designer's joint-space stroke, ``hexlab.designer.sweep_gait``)
and Cartesian designs (``hexlab.designer.design_gait``), each with its parameters. Evolved
gaits: the best gait of every run of the committed study (``docs/study/records/*/best_gait.json``,
4 strategies x 10 seeds x 700 generations), summarised per strategy by the median over seeds.
Every gait is scored under every registered strategy with its default parameters, on the
default robot. Beside it, ``accuracy.csv``: how closely Cartesian designs walk the direction and
turn they were asked for. ``tests/test_design_table.py`` re-runs this and compares byte for byte.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

import hexlab
from hexlab.designer import design_gait, sweep_gait
from hexlab.fitness import get_strategy, strategy_names

HERE = Path(__file__).resolve().parent
RECORDS = HERE.parent / "study" / "records"
#: (label, how it was designed); the Cartesian ones as design_gait keyword arguments.
DESIGNS = [
    ("preset tripod", dict(stroke="sweep", pattern="tripod")),
    ("preset ripple", dict(stroke="sweep", pattern="ripple")),
    ("preset wave", dict(stroke="sweep", pattern="wave")),
    # the presets' stroke shrunk to one 4.5 deg state: aimed at the paper's 1 m in 100 cycles
    ("tripod sweep 4.5°", dict(stroke="sweep", pattern="tripod", stride_deg=4.5, front_deg=4.5)),
    ("ripple sweep 4.5°", dict(stroke="sweep", pattern="ripple", stride_deg=4.5, front_deg=4.5)),
    ("designed tripod 60 mm", dict(pattern="tripod", duty_factor=4 / 9, stride_mm=60.0)),
    ("designed tripod 20 mm", dict(pattern="tripod", duty_factor=4 / 9, stride_mm=20.0)),
    ("designed tripod 5 mm", dict(pattern="tripod", duty_factor=4 / 9, stride_mm=5.0)),
    ("designed ripple 60 mm", dict(pattern="ripple", duty_factor=6 / 9, stride_mm=60.0)),
    ("designed wave 60 mm", dict(pattern="wave", duty_factor=6 / 9, stride_mm=60.0)),
]
MOTION = ["rho_mm", "direction_deg", "heading_change_deg", "steps"]


def designed_gaits(robot) -> dict[str, tuple[hexlab.Gait, str]]:
    out = {}
    for label, params in DESIGNS:
        params = dict(params)
        sweep = params.pop("stroke", None) == "sweep"
        args = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in params.items())
        if sweep:
            out[label] = (sweep_gait(robot=robot, **params), f"sweep_gait({args})")
        else:
            out[label] = (design_gait(robot, **params).gait, f"design_gait({args})")
    return out


def evolved_gaits() -> dict[str, list[hexlab.Gait]]:
    by_strategy: dict[str, list[hexlab.Gait]] = {}
    for folder in sorted(RECORDS.iterdir()):
        strategy = folder.name.rsplit("-seed", 1)[0]
        by_strategy.setdefault(strategy, []).append(hexlab.load_gait(folder / "best_gait.json"))
    return by_strategy


def score(robot, states: np.ndarray, readings=None) -> pd.DataFrame:
    """``(B, 18, 9)`` LUTs -> one row per gait: motion and fitness under every strategy (and these readings)."""
    from hexlab.readings import evaluate, reading_names, resolve

    full = resolve(readings)
    summary = evaluate(robot, states, full)
    table = pd.DataFrame({k: np.asarray(getattr(summary, k), dtype=float) for k in MOTION})
    for k in ("direction_deg", "heading_change_deg"):  # medians over seeds of unsigned values, as in the README
        table[k] = table[k].abs()
    for name in strategy_names():
        strategy = get_strategy(name)
        params = {k: full[k] for k in reading_names("fitness") if k in strategy.defaults}
        table[f"fitness_{name}"] = np.asarray(strategy(summary, **params).total, dtype=float)
    return table


def reading_alternatives() -> list[tuple[str, object]]:
    """Every categorical reading's other choices and every flag flipped (numbers stay at their defaults)."""
    from hexlab.readings import READINGS

    out = []
    for name, r in READINGS.items():
        if r.kind == "ga":
            continue  # gene order changes how the GA searches, not how a gait scores
        if r.choices:
            out += [(name, v) for v in r.choices if v != r.default]
        elif isinstance(r.default, bool):
            out.append((name, not r.default))
    return out


def readings_table(robot=None) -> pd.DataFrame:
    """Under the default readings and each alternative: the best designed gait's score and the
    evolved median under every strategy (evolved gaits as found by the committed study)."""
    robot = robot or hexlab.default_robot()
    designed = designed_gaits(robot)
    d_states = np.stack([g.states for g, _ in designed.values()])
    evolved = evolved_gaits()
    rows = []
    for name, value in [("(defaults)", ""), *reading_alternatives()]:
        readings = None if name == "(defaults)" else {name: value}
        d = score(robot, d_states, readings)
        row = {"reading": name, "value": str(value)}
        for strategy in strategy_names():
            col = f"fitness_{strategy}"
            best = int(np.argmax(d[col].to_numpy()))
            row[f"{strategy}_best_designed"] = float(d[col].iloc[best])
            row[f"{strategy}_best_designed_gait"] = list(designed)[best]
            if strategy in evolved:
                e = score(robot, np.stack([g.states for g in evolved[strategy]]), readings)
                row[f"{strategy}_evolved_median"] = float(e[col].median())
        rows.append(row)
    return pd.DataFrame(rows).round(2)


def readings_markdown(table: pd.DataFrame) -> str:
    names = [c.removesuffix("_best_designed") for c in table.columns if c.endswith("_best_designed")]
    head = ["reading", *[f"{n}: best designed / evolved" for n in names]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in table.iterrows():
        label = r["reading"] if r["reading"] == "(defaults)" else f"{r['reading']} = {r['value']}"
        cells = [f"{r[n + '_best_designed']:.1f} ({r[n + '_best_designed_gait']}) / {r[n + '_evolved_median']:.1f}"
                 for n in names]
        lines.append("| " + " | ".join([label, *cells]) + " |")
    return "\n".join(lines) + "\n"


def build_table(robot=None) -> pd.DataFrame:
    robot = robot or hexlab.default_robot()
    rows = []
    for label, (gait, how) in designed_gaits(robot).items():
        row = score(robot, gait.states[None]).iloc[0].to_dict()
        rows.append({"gait": label, "kind": "designed", "how": how, "n": 1, **row})
    for strategy, gaits in evolved_gaits().items():
        table = score(robot, np.stack([g.states for g in gaits]))
        rows.append({"gait": f"evolved under {strategy}", "kind": "evolved",
                     "how": f"median of {len(gaits)} seeds' best (docs/study)", "n": len(gaits),
                     **table.median().to_dict()})
    out = pd.DataFrame(rows)
    out["steps"] = out["steps"].round(1)
    return out.round(2)


#: Requests the accuracy table asks of each pattern: directions x turns per cycle (deg).
DIRECTIONS = (0.0, 30.0, 90.0, 135.0, 180.0, -45.0, -90.0)
TURNS = (0.0, 10.0, -20.0)
SETTINGS = [("tripod", 4 / 9), ("ripple", 6 / 9), ("wave", 6 / 9), ("tripod", 7 / 9)]


def accuracy_table(robot=None) -> pd.DataFrame:
    """How well Cartesian designs walk as asked under the model, per (pattern, duty factor).

    For every direction x turn request: the model's direction minus the intended chord
    direction (:func:`hexlab.designer.intended_motion`), its heading change minus the asked
    turn, and the ratio of distances; summarised by median and worst over the requests.
    """
    from hexlab.designer import intended_motion

    robot = robot or hexlab.default_robot()
    rows = []
    for pattern, duty in SETTINGS:
        made = [design_gait(robot, pattern=pattern, duty_factor=duty, direction_deg=d, turn_deg=t)
                for d in DIRECTIONS for t in TURNS]
        got = hexlab.evaluate_gaits(robot, np.stack([m.gait.states for m in made]))
        want = [intended_motion(m.design) for m in made]
        miss = np.abs((got.direction_deg - np.array([w["direction_deg"] for w in want]) + 180.0) % 360.0 - 180.0)
        turn = np.abs(got.heading_change_deg - np.array([w["heading_change_deg"] for w in want]))
        ratio = got.rho_mm / np.array([w["rho_mm"] for w in want])
        rows.append({"pattern": pattern, "duty_factor": f"{round(duty * 9)}/9", "requests": len(made),
                     "direction_error_median_deg": np.median(miss), "direction_error_max_deg": miss.max(),
                     "turn_error_median_deg": np.median(turn), "turn_error_max_deg": turn.max(),
                     "distance_ratio_min": ratio.min(), "distance_ratio_median": np.median(ratio),
                     "steps_median": np.median(got.steps), "grid_foot_error_max_mm": max(m.max_foot_error_mm for m in made)})
    return pd.DataFrame(rows).round(2)


def accuracy_markdown(table: pd.DataFrame) -> str:
    head = ["pattern", "duty", "\\|direction error\\| ° median / max", "\\|turn error\\| ° median / max",
            "distance ratio min / median", "steps (median)", "grid foot error max mm"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in table.iterrows():
        lines.append(f"| {r['pattern']} | {r['duty_factor']} | {r['direction_error_median_deg']:.1f} / "
                     f"{r['direction_error_max_deg']:.1f} | {r['turn_error_median_deg']:.1f} / {r['turn_error_max_deg']:.1f} | "
                     f"{r['distance_ratio_min']:.2f} / {r['distance_ratio_median']:.2f} | {r['steps_median']:g} | "
                     f"{r['grid_foot_error_max_mm']:.1f} |")
    return "\n".join(lines) + "\n"


def markdown(table: pd.DataFrame) -> str:
    names = [c for c in table.columns if c.startswith("fitness_")]
    head = ["gait", "mm per cycle", "\\|direction\\| °", "\\|turn\\| °/cycle", "steps", *[n.removeprefix("fitness_") for n in names]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in table.iterrows():
        cells = [r["gait"], f"{r['rho_mm']:.1f}", f"{r['direction_deg']:.1f}", f"{r['heading_change_deg']:.2f}",
                 f"{r['steps']:g}", *[f"{r[n]:.1f}" for n in names]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ docs/designer.md's generated blocks


def table_block(csv: Path) -> str:
    """The designed-vs-evolved table, from ``table.csv``."""
    return markdown(pd.read_csv(csv))


def accuracy_block(csv: Path) -> str:
    """The accuracy table, from ``accuracy.csv``."""
    return accuracy_markdown(pd.read_csv(csv))


def readings_block(csv: Path) -> str:
    """The table under each reading, from ``readings.csv``."""
    return readings_markdown(pd.read_csv(csv, keep_default_na=False))


def accuracy_setup(script: Path) -> str:
    """What the accuracy table asks of every pattern, from this script's constants and the designer's defaults."""
    from hexlab.designer import GaitDesign

    defaults = {"stride_mm": GaitDesign.stride_mm, "lift_mm": GaitDesign.lift_mm}
    directions = ", ".join(f"{d:g}" for d in DIRECTIONS)
    turns = ", ".join(f"{t:+g}" if t else "0" for t in TURNS)
    return (f"Measured over {len(DIRECTIONS)} directions ({directions}°) × {len(TURNS)} turns ({turns}° per cycle) at "
            f"the default stride {defaults['stride_mm']:g} mm and lift {defaults['lift_mm']:g} mm "
            f"(`docs/designer/accuracy.csv`):")


def accuracy_text(csv: Path) -> str:
    """What the accuracy table shows."""
    a = pd.read_csv(csv).set_index(["pattern", "duty_factor"])
    best, swing = a.loc[("tripod", "4/9")], a.loc[("tripod", "7/9")]
    return (f"The 4/9 tripod walks within {best['direction_error_max_deg']:.1f}° of the asked direction and "
            f"{best['turn_error_max_deg']:.1f}° of the asked turn, on {best['steps_median']:g} steps a cycle "
            f"(`tests/test_designer.py` holds every request to its measured tolerance). At the presets' duty factor "
            f"7/9 the foot must lift and swing in a single transition; with all servos moving at one state per "
            f"increment the swinging foot scrapes through the ground"
            + (" and the designs fall apart" if swing["direction_error_median_deg"] > 4 * best["direction_error_median_deg"]
               else "") +
            f" (median direction error {swing['direction_error_median_deg']:.0f}° against "
            f"{best['direction_error_median_deg']:.1f}° at 4/9, distance ratio down to {swing['distance_ratio_min']:.2f}) "
            f"— which is why the presets swing the pelvis only, and why the designer's default is 4/9. A snapped foot is "
            f"at most {a['grid_foot_error_max_mm'].max():.1f} mm from its target.")


def shows_text(csv: Path) -> str:
    """What the designed-vs-evolved table shows."""
    from hexlab.docblocks import span

    t = pd.read_csv(csv).set_index("gait")
    presets = t.loc[[g for g in t.index if g.startswith("preset")]]
    ripple, tripod = t.loc["ripple sweep 4.5°"], t.loc["tripod sweep 4.5°"]
    ev = {s: t.loc[f"evolved under {s}"] for s in ("distance", "target", "bounded", "paper")}
    small = t.loc["designed tripod 5 mm"]
    many = t.loc[["designed ripple 60 mm", "designed wave 60 mm"]]
    negative = all((presets[f"fitness_{s}"] < 0).all() for s in ("target", "bounded", "paper"))
    top = presets["fitness_distance"].min() >= t["fitness_distance"].max()
    better = ripple["fitness_paper"] > ev["paper"]["fitness_paper"]
    tripods = t.loc[[g for g in t.index if "tripod" in g and g.startswith("designed")], "fitness_paper"].max()
    return "\n".join([
        f"* The presets (hand-made for straight, fast walking) walk straight at {span(presets['rho_mm'], 3)} mm per "
        f"cycle — {span(presets['rho_mm'] / 10, 2)} m in 100 cycles, far past the paper's 1 m target — and score "
        f"{span(presets['fitness_paper'], 3)} under `paper`"
        + (" (below zero under `target`, `bounded` and `paper` alike)" if negative else "") + "."
        + (" They top `distance`, like the gaits evolved under it." if top else ""),
        f"* A hand-tuner who reads the fitness {'can do better' if better else 'gets close'}: the presets' stroke "
        f"shrunk to a single 4.5° state "
        f"(\"ripple sweep 4.5°\") walks straight at {ripple['rho_mm']:.1f} mm per cycle, close to 1 m in 100 cycles, "
        f"and scores **{ripple['fitness_paper']:.1f} under `paper`, "
        f"{'above' if ripple['fitness_paper'] > ev['paper']['fitness_paper'] else 'below'} the evolved median of "
        f"{ev['paper']['fitness_paper']:.1f}** — straight, {ripple['steps']:g} steps, on target. Against evolution "
        f"under `target` it scores {ripple['fitness_target']:.1f} against {ev['target']['fitness_target']:.1f}, and "
        f"under `bounded` {ripple['fitness_bounded']:.1f} against {ev['bounded']['fitness_bounded']:.1f}, where arcs "
        f"and diagonals that reach the target are worth more than walking straight. The same shrink on the tripod "
        f"pattern walks {tripod['rho_mm']:.1f} mm a cycle and scores {tripod['fitness_paper']:.1f}: on the grid, the "
        f"pattern decides how much of the one-state stroke becomes motion.",
        f"* Cartesian designs can be aimed anywhere, but the 4.5° grid limits how small a stride can be: asked for a "
        f"5 mm stroke, the designed tripod moves {small['rho_mm']:.1f} mm per cycle {small['direction_deg']:.0f}° off "
        f"course, because the snapped feet no longer follow the stroke.",
        f"* Only `paper` rewards few steps: the designed ripple and wave ({' and '.join(f'{x:g}' for x in many['steps'])} "
        f"steps) score {' and '.join(f'{x:.1f}' for x in many['fitness_paper'])} there, "
        f"{'below' if (many['fitness_paper'] < tripods).all() else 'not all below'} the best designed tripod "
        f"({tripods:.1f}).",
    ])


def readings_text(csv: Path) -> str:
    """What the table under each reading shows."""
    from hexlab.docblocks import span

    r = pd.read_csv(csv, keep_default_na=False)
    r["label"] = [x if x == "(defaults)" else f"{x} = {v}" for x, v in zip(r["reading"], r["value"])]
    r = r.set_index("label")
    kept = r["paper_best_designed"].nunique() == 1 and r["paper_best_designed_gait"].nunique() == 1
    worst = r["paper_evolved_median"].idxmin()
    medians = [c for c in r.columns if c.endswith("_evolved_median")]
    rigid = next((k for k in r.index if k.startswith("motion_rule")), None)
    text = (f"The best hand design under `paper` is {'the same' if kept else 'not the same'} in every reading shown "
            f"({r['paper_best_designed_gait'].iloc[0]}: {span(r['paper_best_designed'], 3)}), while the evolved "
            f"`paper` gaits lose most under `{worst}` ({r.loc[worst, 'paper_evolved_median']:.1f})")
    if rigid is not None:
        drop = (r.loc[rigid, medians] < 0.5 * r.loc["(defaults)", medians]).sum()
        text += (f"; under `{rigid}` the evolved gaits, found under the default model, keep "
                 f"{span(r.loc[rigid, medians], 2)} over the strategies (below half their default median in "
                 f"{int(drop)} of {len(medians)})")
    return text + "."


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "table.csv"
    table = build_table()
    from hexlab.fileio import atomic_write_text

    atomic_write_text(out, table.to_csv(index=False, lineterminator="\n"))
    atomic_write_text(out.with_suffix(".md"), markdown(table))
    accuracy = accuracy_table()
    atomic_write_text(out.with_name("accuracy.csv"), accuracy.to_csv(index=False, lineterminator="\n"))
    atomic_write_text(out.with_name("accuracy.md"), accuracy_markdown(accuracy))
    readings = readings_table()
    atomic_write_text(out.with_name("readings.csv"), readings.to_csv(index=False, lineterminator="\n"))
    atomic_write_text(out.with_name("readings.md"), readings_markdown(readings))
    print(readings_markdown(readings))
    print(markdown(table))
    print(accuracy_markdown(accuracy))
