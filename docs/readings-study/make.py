"""Rebuild the committed readings sensitivity study: tables, MuJoCo replay, and the docs block.

    python docs/readings-study/make.py --tables-from STUDIES   # copy each arm's tables (after the sweeps)
    python docs/readings-study/make.py --add ARM SWEEP          # SWEEP re-ran some strategies of ARM: use its runs
    python docs/readings-study/make.py --physics               # replay every best gait in MuJoCo (slow)
    python docs/readings-study/make.py --random                # the random-search control of every run (minutes)
    python docs/readings-study/make.py                          # re-render the README's and docs' blocks

STUDIES holds one sweep folder per arm, named ``reading=value`` (every such folder becomes an
arm, hexlab.sensitivity.study_arms), and the joint search's folder ``combinations``, made by
the `hexlab sweep` commands in docs/readings.md. Only study.json, runs.parquet and
generations.parquet are committed (compact); the run folders are not.

The functions below the command line render the generated blocks of README.md and
docs/readings.md (hexlab.docblocks): each takes the committed folders its block names.
"""

from __future__ import annotations

import argparse
import shutil
from functools import lru_cache
from pathlib import Path

from hexlab.docblocks import figure as _n
from hexlab.docblocks import span as _span

ROOT = Path(__file__).resolve().parents[2]
HERE = ROOT / "docs" / "readings-study"
PHYSICS = HERE / "physics.parquet"
RANDOM = HERE / "random.parquet"


def main() -> None:
    from hexlab import sensitivity as S
    from hexlab.study import build_tables

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tables-from", metavar="STUDIES", help="copy each arm's tables from STUDIES/<arm>/")
    parser.add_argument("--add", metavar=("ARM", "SWEEP"), nargs=2, action="append", default=[],
                        help="a sweep of some of ARM's strategies (the same seeds and readings): its runs replace "
                             "those strategies' rows in ARM's committed tables")
    parser.add_argument("--physics", action="store_true", help="replay every best gait in MuJoCo")
    parser.add_argument("--random", action="store_true",
                        help="the random-search control: per run, the best of as many random tables as its GA evaluated")
    args = parser.parse_args()
    for name, sweep in args.add:
        arms = {a.name: a for a in S.study_arms(ROOT)[1:]}
        if name not in arms:
            parser.error(f"--add: unknown arm {name!r}; arms: {', '.join(arms)}")
        _add(arms[name], Path(sweep))
    if args.tables_from:
        found = sorted(p for p in Path(args.tables_from).iterdir() if (p / "study.json").is_file())
        folders = [(p.name, f"{S.ARMS_FOLDER}/{p.name}") for p in found if S.arm_for(p) is not None]
        for name, folder in folders + [("combinations", S.COMBINATIONS)]:
            src = Path(args.tables_from) / name
            if not (src / "study.json").is_file():
                continue
            build_tables(src)
            dst = ROOT / folder
            dst.mkdir(parents=True, exist_ok=True)
            for name in ("study.json", "runs.parquet", "generations.parquet"):
                shutil.copyfile(src / name, dst / name)
    runs = S.study_runs(root=ROOT)
    if args.physics:  # only the gaits not replayed yet, so a longer study adds to the table
        import pandas as pd

        own = runs[~runs["shared"]].drop_duplicates(["best_states", "reading_motion_rule"])
        priority = {"paper": 0, "bounded": 1, "target": 2, "distance": 3}  # the paper's own strategy first
        own = own.sort_values(["strategy", "seed"], key=lambda c: c.map(priority) if c.name == "strategy" else c,
                              kind="stable")
        done = pd.read_parquet(PHYSICS) if PHYSICS.is_file() else None
        if done is not None:
            known = set(zip(done["arm"], done["run_id"]))
            own = own[[(a, r) not in known for a, r in zip(own["arm"], own["run_id"])]]
        for start in range(0, len(own), 10):  # saved every 10 gaits: an interrupted replay keeps its work
            new = S.physics_replay(own.iloc[start:start + 10])
            done = new if done is None else pd.concat([done, new], ignore_index=True)
            done.to_parquet(PHYSICS, index=False)
            print(f"replayed {start + len(new)}/{len(own)}", flush=True)
    if args.random:
        _random(runs)
    from hexlab.docblocks import write_pages

    for path in write_pages([ROOT / "README.md", ROOT / "docs" / "readings.md"], ROOT):
        print(f"updated {path.relative_to(ROOT)}")


def _add(arm, sweep: Path) -> None:
    """Replace the rows of ``sweep``'s strategies in ``arm``'s committed tables by ``sweep``'s runs."""
    import json

    import pandas as pd

    from hexlab.study import build_tables

    build_tables(sweep)
    dst = ROOT / arm.folder
    new = json.loads((sweep / "study.json").read_text(encoding="utf-8"))
    study = json.loads((dst / "study.json").read_text(encoding="utf-8"))
    if new["axes"] != study["axes"] or new["config"] != study["config"] or not set(new["seeds"]) <= set(study["seeds"]):
        raise SystemExit(f"{sweep} is not a sweep of {arm.name} (other readings, GA settings or seeds)")
    for name in ("runs.parquet", "generations.parquet"):
        old, add = pd.read_parquet(dst / name), pd.read_parquet(sweep / name)
        keep = old[~old["run_id"].isin(set(add["run_id"]))]
        pd.concat([keep, add], ignore_index=True).to_parquet(dst / name, index=False)
    study["sessions"] = study["sessions"] + new["sessions"]
    (dst / "study.json").write_text(json.dumps(study, indent=2, sort_keys=True) + "\n", encoding="utf-8")


def _random(runs) -> None:
    """The random-search control of every arm's and the joint search's runs (shared runs are computed once)."""
    import io
    import time

    import pandas as pd

    from hexlab import sensitivity as S
    from hexlab.fileio import atomic_write_bytes

    combos = S.combination_runs(ROOT)
    every = pd.concat([runs.assign(study="arms"), combos.assign(study="joint")], ignore_index=True)
    start = time.perf_counter()
    control = S.random_control(every)
    control.insert(0, "study", every["study"].to_numpy())
    buffer = io.BytesIO()
    control.to_parquet(buffer, index=False)
    atomic_write_bytes(RANDOM, buffer.getvalue())
    print(f"random control: {len(control)} runs, {time.perf_counter() - start:.0f} s", flush=True)


def _replay(runs, path: Path = PHYSICS):
    """The committed replay, one row per run of every arm (shared runs take their source's row)."""
    import pandas as pd

    if not path.is_file():
        return None
    replay = pd.read_parquet(path)
    key = runs[["arm", "run_id", "strategy", "best_states", "reading_motion_rule"]]
    source = runs.loc[~runs["shared"], ["arm", "run_id", "best_states", "reading_motion_rule"]]
    found = replay.merge(source, on=["arm", "run_id"])[["best_states", "reading_motion_rule", "fell", "model_mm",
                                                         "physics_mm", "ratio", "direction_error_deg"]]
    found = found.drop_duplicates(["best_states", "reading_motion_rule"])
    return key.merge(found, on=["best_states", "reading_motion_rule"]).drop(columns=["best_states"])


# ------------------------------------------------------------------ the generated blocks


@lru_cache(maxsize=None)
def _study(defaults: Path, arms: Path):
    """(runs of every arm, their MuJoCo replay, the joint search) from the committed folders."""
    from hexlab import sensitivity as S

    found = [S.Arm(S.DEFAULTS.name, str(defaults), {})]
    found += [S.Arm(a.name, str(arms / a.name), a.changes) for a in S.study_arms(arms.parent.parent)[1:]]
    runs = S.study_runs(found, root="/")
    return runs, _replay(runs, arms / "physics.parquet"), S.combination_runs(arms.parent.parent)


def tables(defaults: Path, arms: Path) -> str:
    """docs/readings.md: every arm's tables, verdicts, the joint search and the reality gap."""
    from hexlab import sensitivity as S

    runs, replay, combos = _study(defaults, arms)
    return S.render(runs, replay, combos=combos)


def findings(defaults: Path, arms: Path) -> str:
    """README.md: the verdicts per reading, the `paper` strategy's figures, the closest combination."""
    from hexlab import sensitivity as S

    runs, _, combos = _study(defaults, arms)
    return S.render_readme(runs, combos=combos)


def reading_count(readings: Path) -> str:
    """How many open readings the registry holds, in words (inline)."""
    from hexlab.readings import READINGS

    words = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven", "twelve")
    return words[len(READINGS)] if len(READINGS) < len(words) else str(len(READINGS))


def guide(defaults: Path, arms: Path) -> str:
    """The README's "How to read it": the design, what "robust" means, where the paper's final claim stands."""
    from hexlab import sensitivity as S

    runs, _, combos = _study(defaults, arms)
    own = runs[~runs["shared"]]
    seeds = sorted(set(own["seed"]))
    generations = int(own["generations"].max())
    close = S.closeness(runs).set_index("arm")
    late = close["median generation to 61.06"].idxmax()
    verdicts = S.claim_verdicts(runs)
    final = verdicts[verdicts["claim"] == "approximately straight, inefficient, 61 %"]
    holds = final[final["verdict"] != "disagrees"]["arm"].tolist()
    if combos is not None:
        v = S.claim_verdicts(combos)
        v = v[v["claim"] == "approximately straight, inefficient, 61 %"]
        held = v[v["verdict"] != "disagrees"]["arm"].tolist()
        joint = (f", and in {', '.join(f'`{a}`' for a in held)} of the joint search" if held
                 else ", nor in any combination of the joint search")
    else:
        joint = ""
    return (f"How to read it: every arm has {len(seeds)} seeds x {generations} generations per strategy, and every "
            f"verdict above follows from the committed tables by the rules in docs/readings.md; \"robust\" means "
            f"that no threshold of its rule moved to half or one and a half times its value, and no paper-word "
            f"alternative, changes it, and \"rests on\" names those that do. The final claim (an approximately "
            f"straight, inefficient gait reaching 61.06 % after about 684 generations) "
            + (f"holds under {', '.join(f'`{a}`' for a in holds)}" if holds else "holds under no reading")
            + f"{joint}: with the equations as written the best `paper` gaits pass 61.06 % at a median generation "
            f"{_n(close.loc['defaults', 'median generation to 61.06'])} and score a median "
            f"{_n(close.loc['defaults', 'median best'])}; `{late}` is the reading that brings the generation furthest "
            f"(median {_n(close.loc[late, 'median generation to 61.06'])}, best {_n(close.loc[late, 'median best'])}). "
            f"Nothing was tuned to look like the paper; `--readings paper-closest` (measured by the joint search, a "
            f"test recomputes it) runs beside the defaults (`--readings hexlab`), and lesson 5 runs both side by side.")


@lru_cache(maxsize=None)
def _control(defaults: Path, arms: Path):
    """(arms' control table, the joint search's) from the committed random.parquet and the runs."""
    import pandas as pd

    from hexlab import sensitivity as S

    runs, _, combos = _study(defaults, arms)
    control = pd.read_parquet(arms / "random.parquet")
    table = S.control_table(runs, control[control["study"] == "arms"].drop(columns="study"))
    joint = None
    if combos is not None:
        joint = S.control_table(combos, control[control["study"] == "joint"].drop(columns="study"))
    return table, joint


def control(defaults: Path, arms: Path) -> str:
    """docs/readings.md: the GA beside random search on the same budget, every arm and strategy, and the joint search."""
    from hexlab import sensitivity as S

    table, joint = _control(defaults, arms)
    parts = [S.markdown(table)]
    if joint is not None and len(joint):
        parts += ["", f"The joint search's `paper` runs beside the same control ({len(joint)} combinations):", "",
                  S.markdown(joint.rename(columns={"arm": "combination"}).drop(columns=["strategy"]))]
    return "\n".join(parts)


def control_summary(defaults: Path, arms: Path) -> str:
    """Does the GA beat random search, and by how much? One paragraph (README, docs/readings.md, docs/study.md)."""
    import pandas as pd

    table, joint = _control(defaults, arms)
    every = pd.concat([table, joint], ignore_index=True) if joint is not None else table
    base = table[table["arm"] == "defaults"].set_index("strategy")
    paper = base.loc["paper"]
    seeds = [tuple(int(x) for x in c.split("/")) for c in every["GA above random"]]
    reached = [tuple(int(x) for x in c.split("/")) for c in every.loc[every["strategy"] == "paper",
                                                                      "random reached 61.06"]]
    per = "; ".join(f"`{k}` {r['GA median best'] - r['random median best']:+.2g} ({r['GA above random']} seeds)"
                    for k, r in base.iterrows())
    return (f"**Against random search on the same budget** (the best of as many random tables as each run's GA "
            f"evaluated, {int(paper['evaluations']):,} for {int(paper['evaluations']) // 100 - 1} generations of 100, "
            f"with the run's seed; `docs/readings-study/random.parquet`). At the defaults, the GA's median best minus "
            f"random search's, and the seeds where the GA's best is higher: {per}. Under `paper` the GA's median best "
            f"is {_n(paper['GA median best'])} against {_n(paper['random median best'])}, and it passes 61.06 % at a "
            f"median generation {_n(paper['GA generation to 61.06'])} where random search needs the draws of "
            f"generation {_n(paper['random generation to 61.06'])} (it gets there in {paper['random reached 61.06']} "
            f"seeds). Over every arm, strategy and joint-search combination the difference of the medians runs from "
            f"{_span(every['GA - random'], 2)} points (the GA ahead in {int((every['GA - random'] > 0).sum())} of "
            f"{len(every)}), the GA's best is higher in {sum(a for a, _ in seeds)} of {sum(n for _, n in seeds)} "
            f"seed-by-seed pairings, and random search reaches 61.06 % under `paper` in {sum(a for a, _ in reached)} "
            f"of {sum(n for _, n in reached)} runs' budgets.")


def rules(verdicts: Path, tripod: Path) -> str:
    """docs/readings.md: the verdict rules, from hexlab/verdicts.py, with the tripod's mm per foot lift."""
    from hexlab import sensitivity as S
    from hexlab.verdicts import rules_markdown

    return rules_markdown(S.tripod_mm_per_lift())


def registry_table(readings: Path) -> str:
    """docs/readings.md's table of the readings: default, allowed values, where each goes, the paper's place."""
    import dataclasses

    from hexlab.evolution import GAConfig
    from hexlab.fitness import get_strategy
    from hexlab.readings import READINGS

    builtins = ("distance", "target", "bounded", "paper")
    lines = ["| reading | default | values | kind (where it goes) | paper |", "|---|---|---|---|---|"]
    for r in READINGS.values():
        if r.choices:
            values = ", ".join(f"`{c}`" for c in r.choices)
        elif isinstance(r.default, bool):
            values = "true, false"
        else:
            values = f"{'>' if r.exclusive else '>='} {r.minimum:g} {r.unit}".strip()
        if r.kind == "fitness":
            where = "fitness: " + ", ".join(f"`{n}`" for n in builtins if r.name in get_strategy(n).defaults)
        elif r.kind == "ga":
            assert r.name in {f.name for f in dataclasses.fields(GAConfig)}
            where = f"GA: `GAConfig.{r.name}`"
        else:
            where = f"model: `evaluate_gaits(..., {r.name}=)`"
        default = f"`{r.default}`" if isinstance(r.default, str) else str(r.default).lower() if isinstance(
            r.default, bool) else f"{r.default:g}"
        lines.append(f"| `{r.name}` | {default} | {values} | {where} | {r.where} |")
    return "\n".join(lines)


def target_default(gaits: Path) -> str:
    """The `target_mm` bullet of "Why the defaults": what the presets score under either target."""
    import numpy as np

    from hexlab.fitness import get_strategy
    from hexlab.gait import load_preset
    from hexlab.motion import evaluate_gaits
    from hexlab.robot import default_robot

    names = sorted(p.stem for p in gaits.glob("*.csv") if p.stem != "stand")
    s = evaluate_gaits(default_robot(), np.stack([load_preset(n).states for n in names]))
    walked = s.rho_mm * 100 / 1000
    one, ten = (get_strategy("paper")(s, target_mm=t).total for t in (1000.0, 10000.0))
    return (f"* `target_mm = 1000`: eq. 17 divides the distance in mm by 10 and calls the result a percentage; "
            f"that is a percentage of one metre only, and §3.1 says one metre. §4's \"1000 cm\" and §3.1's \"as yet "
            f"unattained with hand tuning\" point the other way: the hand-made presets ({', '.join(names)}) walk "
            f"{_span(walked)} m in 100 cycles and end {_span(walked - 1)} m past a 1 m target (they score "
            f"{_span(one, 3)} under `paper`, and {_span(ten, 3)} at 10 m; `hexlab score preset:tripod --param "
            f"target_mm=10000`). The study shows what the 10 m reading does to every §4 claim.")


def joint(defaults: Path, arms: Path) -> str:
    """The joint search's paragraph: the closest combination against the defaults, and its 10-seed arm."""
    from hexlab import sensitivity as S

    runs, _, combos = _study(defaults, arms)
    table = S.combination_table(combos).set_index("combination")
    preset = S.closest_combination(combos)
    name = ", ".join(f"{k}={S._value(v)}" for k, v in preset.items()) or "defaults"
    words = " and ".join(f"`{k} = {S._value(v)}`" for k, v in preset.items()) or "the defaults"
    seeds = sorted(set(combos["seed"]))
    arm = runs[runs["arm"] == name]
    parts = [f"`paper-closest` is the closest combination (`hexlab.sensitivity.closest_combination`; "
             f"`test_paper_closest_preset_is_what_the_joint_search_measures` recomputes it from the committed data): "
             f"**{words}{' alone' if len(preset) == 1 else ''}**, at distance "
             f"{_n(table.loc[name, 'distance to the paper'])} against {_n(table.loc['defaults', 'distance to the paper'])} "
             f"for the defaults on the same {len(seeds)} seeds."]
    if len(arm):
        close = S.closeness(arm).iloc[0]
        verdict = S.claim_verdicts(arm)
        final = verdict[verdict["claim"] == "approximately straight, inefficient, 61 %"].iloc[0]
        g = arm[arm["strategy"] == "paper"]
        lift = S.tripod_mm_per_lift()
        straight = int((g["heading_change_deg"].abs() < 0.45).sum())
        inefficient = int((g["mm_per_lift"] < lift / 2).sum())
        arms_close = S.closeness(runs).set_index("arm")["distance to the paper"]
        closest = arms_close.idxmin() == name
        parts.append(f"Its {len(g)}-seed arm above: median best {_n(close['median best'])} (the paper: 61.06), 61.06 "
                     f"first reached at a median generation {_n(close['median generation to 61.06'])} (the paper: "
                     f"684), approximately straight in {straight} and inefficient in {inefficient} of {len(g)} runs; "
                     f"of the one-reading arms it is {'the closest' if closest else 'not the closest'} to the paper "
                     f"(distance {_n(arms_close[name])}), and its verdict on the final §4 claim is "
                     f"\"{final['verdict']}\" ({final['meet']} of {final['runs']} runs meet every part at once).")
    ten = combos[combos["reading_target_mm"] == 10000.0]
    if len(ten):
        lift = S.tripod_mm_per_lift()
        ineff = int((ten["mm_per_lift"] < lift / 2).sum())
        parts.append(f"Of the combinations that read the target as 10 m, {ineff} of {len(ten)} runs are inefficient"
                     + (": every one walks efficiently, away from §4's \"inefficient\"." if ineff == 0 else "."))
    return " ".join(parts)


def reality_gap(defaults: Path, arms: Path) -> str:
    """What the MuJoCo replay shows, in figures from the replay table."""
    from hexlab import sensitivity as S

    runs, replay, _ = _study(defaults, arms)
    if replay is None:
        return "No replay is committed yet."
    table = S.physics_table(replay)
    own = runs[["arm", "strategy", "rho_mm"]].groupby(["arm", "strategy"], sort=False)["rho_mm"].median()
    table = table.join(own, on=["arm", "strategy"])
    from hexlab.physics import PhysicsOptions

    options = PhysicsOptions(**S.PHYSICS_SETTING)
    head = (f"`hexlab.sensitivity.physics_replay` walks each best gait for {S.PHYSICS_CYCLES} cycles in MuJoCo "
            f"(`hexlab.physics` defaults: friction {options.friction:g}, servo kp {options.servo_kp:g} N m/rad, "
            f"{options.servo_torque_nm:g} N m) beside the model under the run's own motion rule: the share that walk "
            f"without falling, the distance ratio (MuJoCo / model) and the angle between the two displacements. "
            f"Every best gait of every arm is replayed ({len(replay)} runs; shared rows take their source's replay; "
            f"`docs/readings-study/physics.parquet`, `python docs/readings-study/make.py --physics`).")
    target = runs.groupby("arm", sort=False)["reading_target_mm"].first()
    far = table["arm"].map(target) > 1000.0
    creep = table[(table["rho_mm"] < 20) & ~far]
    walk = table[far]
    fine = [int(x.split("/")[0]) for x in table["walk without falling"]]
    out = head + (f" What the table shows: the gaits that creep in the model (median {_span(creep['rho_mm'])} mm per cycle: "
           f"{', '.join(sorted(set(creep['strategy'])))} under a 1 m target) go {_span(creep['distance ratio'])}x as "
           f"far in MuJoCo, {_span(creep['direction error (deg)'])} deg off the model's direction (medians per arm)"
           + (", so their \"inefficiency\" is a property of the kinematic model, not of the gait in physics"
              if len(creep) and (creep["distance ratio"] > 1.5).all() else "") + f"; every "
           f"strategy's gaits under the 10 m target walk {_span(walk['rho_mm'])} mm per cycle and go "
           f"{_span(walk['distance ratio'])}x as far, "
           f"{_span(walk['direction error (deg)'])} deg off. Between {min(fine)} and {max(fine)} of each "
           f"{int(table['gaits'].max())} walk without falling.")
    return out


def paper_words(defaults: Path, arms: Path, designer: Path) -> str:
    """What the paper says that hexlab does not show, each against the committed figure that says so."""
    import numpy as np
    import pandas as pd

    from hexlab import sensitivity as S
    from hexlab.fitness import get_strategy
    from hexlab.gait import load_preset
    from hexlab.motion import evaluate_gaits
    from hexlab.robot import default_robot
    from hexlab.static import static_pose

    runs, _, combos = _study(defaults, arms)
    robot = default_robot()
    neutral = float(np.asarray(static_pose(robot, [0.0] * 18).height_mm).ravel()[0])
    paper = runs[(runs["strategy"] == "paper") & ~runs["shared"]]
    base = paper[paper["arm"] == "defaults"]
    own = runs[~runs["shared"]]
    every = pd.concat([own, combos], ignore_index=True) if combos is not None else own
    tripod = evaluate_gaits(robot, load_preset("tripod").states)
    rows = []
    for target in (1000.0, 10000.0):
        c = get_strategy("paper")(tripod, target_mm=target).components
        total = get_strategy("paper")(tripod, target_mm=target).total[0]
        rows.append(f"{target / 1000:g} m: Target F {c['target_f'][0]:.1f}, Efficiency {c['efficiency'][0]:g}, "
                    f"Stability {c['stability'][0]:.1f}, total {total:.1f}")
    table = pd.read_csv(designer)
    designed = table[table["kind"] == "designed"].sort_values("fitness_paper", ascending=False).iloc[0]
    evolved = base["best_fitness"].median()
    late = every[every["strategy"] == "paper"]
    reached = late["gen_to_paper_best"].dropna()
    per_arm = paper.groupby("arm", sort=False)["gen_to_paper_best"].median()
    bullets = [
        f"* **\"approximately level at 11 cm\"** (§4, Figure 8). hexlab's robot stands {neutral:.1f} mm high in its "
        f"neutral pose, the paper's 11 cm, but "
        + ("no evolved `paper` gait walks there" if (paper["height_mean_mm"] - neutral).abs().min() > 10 else
           "few evolved `paper` gaits walk there") + ": the defaults arm's best gaits "
        f"stand {_span(base['height_mean_mm'], 3)} mm high on average over their cycle "
        f"({_span(paper['height_mean_mm'], 3)} mm over every arm), with a height deviation of "
        f"{_span(paper['height_std_mm'])} mm.",
        f"* **\"the fall happened at sequence iteration 100 and 9. The plot then shows the robot standing back up to "
        f"level\"** (§4). hexlab's dynamic model walks one cycle and eq. 16 repeats it, so every cycle of a gait is "
        f"the same and a gait cannot fall once and stand back up; the share of poses that would tip is 0 in "
        f"{int((every['unstable_fraction'] == 0).sum())} of {len(every)} committed best gaits (every arm and the joint "
        f"search).",
        f"* **\"A perfect fitness of 100% would result in the robot stopping at exactly (0, 1,000), with a six step "
        f"tripod gait being evolved that maintains ultimate stability\"** (§3.1). A gait in hexlab does not stop: "
        f"it walks its 100 cycles. The tripod preset, six steps and level, scores under the two target readings: "
        + "; ".join(rows) + f". A tripod's Efficiency and Stability are at most "
        f"{get_strategy('paper').defaults['efficiency_base'] - 6 * get_strategy('paper').defaults['efficiency_per_step']:g} "
        f"and {get_strategy('paper').defaults['stability_base']:g}, so only a tripod that ends its 100 cycles exactly "
        f"on the target would score 100, and the hand-made one walks {tripod.rho_mm[0] * 100 / 1000:.1f} m.",
        f"* **\"as yet unattained with hand tuning of the gaits\"** (§3.1, of the 1 m target). In hexlab the best "
        f"hand-designed gait of docs/designer.md ({designed['gait']}, `{designed['how']}`) scores "
        f"{designed['fitness_paper']:.1f} under `paper`, "
        f"{'above' if designed['fitness_paper'] > evolved else 'below'} the evolved median of {evolved:.1f} "
        f"(defaults arm).",
        f"* **\"Evolution of this gait occurred after 684 generations\"** (§4). hexlab's `paper` GA first reaches "
        f"61.06 % at a median generation of {_span(per_arm, 3)} across the arms "
        f"({', '.join(f'{a} {_n(v)}' for a, v in per_arm.items())}); of {len(late)} `paper` runs (every arm and the "
        f"joint search) {int((reached >= 342).sum())} reach it at generation 342 or later, and "
        f"{int((reached >= 684).sum())} at 684 or later.",
    ]
    return "\n".join(bullets)


if __name__ == "__main__":
    main()
