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


def rules(verdicts: Path, tripod: Path) -> str:
    """docs/readings.md: the verdict rules, from hexlab/verdicts.py, with the tripod's mm per foot lift."""
    from hexlab import sensitivity as S
    from hexlab.verdicts import rules_markdown

    return rules_markdown(S.tripod_mm_per_lift())


if __name__ == "__main__":
    main()
