"""The committed readings sensitivity study: the docs' tables are the data's, the rules do what they say."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hexlab import sensitivity as S
from hexlab.readings import PRESETS

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def runs():
    return S.study_runs(root=ROOT)


def test_every_reading_folder_is_an_arm_and_the_arms_are_the_committed_ones():
    arms = S.study_arms(ROOT)
    assert arms[0] == S.DEFAULTS and len({a.name for a in arms}) == len(arms)
    folders = {p.name for p in (ROOT / S.ARMS_FOLDER).iterdir() if (p / "runs.parquet").is_file()}
    assert {a.name for a in arms[1:]} == folders - {"combinations"}
    assert S.arm_for("x/target_mm=10000").changes == {"target_mm": 10000.0}
    assert S.arm_for("x/combinations") is None and S.arm_for("x/beta_unit=inch") is None
    assert S.arm_for("x/nonsense=1") is None


def test_committed_arm_folders_are_compact_and_complete_where_they_say():
    for arm in S.study_arms(ROOT)[1:]:
        folder = ROOT / arm.folder
        if folder.is_dir():
            assert sorted(p.name for p in folder.iterdir()) == ["generations.parquet", "runs.parquet", "study.json"]
            table = pd.read_parquet(folder / "runs.parquet")
            for key, value in arm.changes.items():
                assert set(table[f"reading_{key}"]) == {value}, f"{arm.name}: every run used {key}={value}"


def test_shared_rows_are_the_defaults_runs(runs):
    beta = runs[runs["arm"] == "beta_unit=mm"]
    if not len(beta):
        pytest.skip("no beta arm committed")
    assert set(beta.loc[beta["shared"], "strategy"]) <= {"distance", "target", "bounded"}
    assert not beta.loc[beta["strategy"] == "paper", "shared"].any()
    base = runs[runs["arm"] == "defaults"].set_index("run_id")
    for _, row in beta[beta["shared"]].iterrows():
        assert row["best_states"] == base.loc[row["run_id"], "best_states"]


def _run(**values):
    base = dict(arm="a", strategy="paper", heading_change_deg=0.0, direction_deg=0.0, best_fitness=61.0,
                mm_per_lift=1.0, gen_to_paper_best=600.0, generations=700)
    base.update(values)
    return base


@pytest.fixture(scope="module")
def combos():
    found = S.combination_runs(ROOT)
    if found is None:
        pytest.skip("no joint search committed")
    return found


def test_paper_closest_preset_is_what_the_joint_search_measures(combos):
    assert PRESETS["paper-closest"] == S.closest_combination(combos)


def test_the_joint_search_covers_every_combination(combos):
    assert combos["arm"].nunique() == 2 ** len(S.JOINT)
    assert set(combos["strategy"]) == {"paper"} and (combos.groupby("arm").size() == 3).all()
    assert (combos["generations"] == 700).all()


def test_the_joint_search_repeats_the_one_reading_arms(runs, combos):
    """The same seed under the same readings is the same run, whichever sweep made it."""
    for name in ("defaults", "beta_unit=mm", "motion_rule=rigid"):
        arm = runs[(runs["arm"] == name) & (runs["strategy"] == "paper") & ~runs["shared"]].set_index("seed")
        joint = combos[combos["arm"] == name].set_index("seed")
        for seed in joint.index.intersection(arm.index):
            assert joint.loc[seed, "best_states"] == arm.loc[seed, "best_states"], (name, seed)
            assert joint.loc[seed, "best_fitness"] == arm.loc[seed, "best_fitness"], (name, seed)


def test_closest_combination_prefers_fewer_changes_on_a_tie():
    rows = [dict(_run(arm=arm), seed=1, **{f"reading_{k}": v for k, v in values.items()})
            for arm, values in [("target_mm=10000", {"target_mm": 10000.0, "beta_unit": "cm", "gene_order": "servo",
                                                      "motion_rule": "paper"}),
                                ("defaults", {"target_mm": 1000.0, "beta_unit": "cm", "gene_order": "servo",
                                              "motion_rule": "paper"})]]
    assert S.closest_combination(pd.DataFrame(rows)) == {}


def test_closeness_is_zero_for_the_paper_itself():
    lift = S.tripod_mm_per_lift()
    frame = pd.DataFrame([_run(best_fitness=S.PAPER_BEST, gen_to_paper_best=float(S.PAPER_GENERATIONS),
                               mm_per_lift=lift / 4, heading_change_deg=0.1)])
    assert S.closeness(frame)["distance to the paper"].iloc[0] == pytest.approx(0.0)


def test_a_committed_replay_row_is_reproduced_by_mujoco(runs):
    pytest.importorskip("mujoco")
    path = ROOT / "docs" / "readings-study" / "physics.parquet"
    if not path.is_file():
        pytest.skip("no replay committed")
    replay = pd.read_parquet(path)
    row = replay.iloc[0]
    one = runs[(runs["arm"] == row["arm"]) & (runs["run_id"] == row["run_id"])].head(1)
    again = S.physics_replay(one).iloc[0]
    assert bool(again["fell"]) == bool(row["fell"])
    np.testing.assert_allclose([again["model_mm"], again["physics_mm"]], [row["model_mm"], row["physics_mm"]],
                               rtol=1e-6, atol=1e-6)



def test_corridor_exits_are_where_the_paper_strategy_stops(runs):
    from hexlab.fitness import get_strategy
    from hexlab.readings import evaluate
    from hexlab.robot import default_robot

    paper = runs[(runs["arm"] == "target_mm=10000") & (runs["strategy"] == "paper")]
    states = np.stack([np.asarray(json.loads(s)) for s in paper["best_states"]])
    stop = get_strategy("paper")(evaluate(default_robot(), states), target_mm=10000.0).components["stop_cycle"]
    left = paper["corridor_cycle"].to_numpy()
    assert (left > 0).any() and (left == 0).any()
    np.testing.assert_array_equal(np.where(left > 0, left, 100), stop)
    cells = S.corridor_cells(pd.Series([0, 35, 96, 40, 0]))
    assert cells == {"leave corridor": "3/5", "cycle left": "40 (35-96)"}
    assert S.corridor_cells(pd.Series([0, 0])) == {"leave corridor": "0/2", "cycle left": "–"}


def test_the_random_control_draws_the_same_tables_for_every_arm_and_scores_each_under_its_readings(runs):
    from hexlab.fitness import get_strategy
    from hexlab.randomsearch import draw
    from hexlab.readings import evaluate
    from hexlab.robot import default_robot

    few = runs[(runs["seed"] == 2) & runs["arm"].isin(["defaults", "target_mm=10000", "motion_rule=rigid"])]
    few = few.assign(generations=4)  # a budget of 500 tables, as a GA of 4 generations evaluates
    control = S.random_control(few, batch_size=128)
    assert len(control) == len(few) and (control["evaluations"] == 500).all()
    luts = draw(np.random.default_rng(2), 500)
    robot = default_robot()
    for _, row in control.iterrows():
        target = {"target_mm": 10000.0} if row["arm"] == "target_mm=10000" else {}
        summary = evaluate(robot, luts, {"motion_rule": "rigid"} if row["arm"] == "motion_rule=rigid" else {})
        scores = get_strategy(row["strategy"])(summary, **target)
        assert row["best"] == scores.total.max() and row["best_index"] == int(np.argmax(scores.total))
        assert json.loads(row["best_states"]) == luts[row["best_index"]].tolist()
        hit = np.flatnonzero(scores.total >= S.PAPER_BEST)
        assert row["reached_index"] == (hit[0] if len(hit) else -1)
    table = S.control_table(few, control).set_index(["arm", "strategy"])
    assert table.loc[("defaults", "paper"), "GA median best"] > table.loc[("defaults", "paper"), "random median best"]
    assert table.loc[("defaults", "paper"), "evaluations"] == 500
