"""docs/benchmarks.md's latest figures are the committed measurements in benchmarks/results/."""

import json
import statistics
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
DOC = " ".join((ROOT / "docs" / "benchmarks.md").read_text().split())
LATEST = DOC[DOC.index("## Latest figures"):DOC.index("## Model")]


def load(name):
    return json.loads((RESULTS / name).read_text())


def test_the_third_round_table_quotes_the_idle_runs_before_and_after():
    before, after = load("idle_2eb106a.json")["results"], load("idle_c8c9d3b.json")["results"]
    assert before["ga_generations"] == after["ga_generations"] == 700
    for key in ("gait_evaluations_per_s_pop100", "gait_evaluations_per_s_pop100_rigid", "static_poses_per_s"):
        assert f"| {before[key]:,.0f}" in LATEST and f"{after[key]:,.0f}" in LATEST, key
    assert f"{after['gait_evaluations_per_s_pop100_near_presets']:,.0f}" in LATEST
    assert f"| {before['ga_run_seconds_median']:.2f} s | **{after['ga_run_seconds_median']:.2f} s** |" in LATEST


def test_the_end_to_end_and_same_run_figures_are_the_committed_ones():
    evolve = load("evolve_vs_2eb106a.json")
    base, today = evolve["end_to_end_s"]["baseline"], evolve["end_to_end_s"]["today"]
    assert f"| {statistics.median(base):.2f} s | **{statistics.median(today):.2f} s** (best {min(today):.2f}) |" in LATEST
    assert evolve["records_differ"] == []
    vs = load("vs_2eb106a.json")["results"]
    assert f"**{vs['ratio_evaluations_per_s_pop100']:.2f}x**" in LATEST and f"**{vs['ratio_ga700']:.2f}x**" in LATEST


def test_the_scaling_tables_are_the_committed_ones():
    for name in ("idle.json", "idle_c8c9d3b.json"):  # this round's and the third round's
        scaling = load(name)["scaling"]
        population = scaling["evaluations_per_s_by_population"]
        assert "| evaluations / s | " + " | ".join(f"{v:,.0f}" for v in population.values()) + " |" in LATEST
        assert "| ms | " + " | ".join(f"{v:.3g}" for v in scaling["simulate_ms_by_cycles"].values()) + " |" in LATEST


def test_the_fourth_round_table_is_the_committed_runs():
    vs = load("vs_265e3e9.json")["results"]
    for what in ("evaluations_per_s_pop100", "static_poses_per_s"):
        assert (f"| {vs['baseline_' + what]:,.0f} | **{vs['today_' + what]:,.0f}** "
                f"({vs['ratio_' + what]:.2f}x) |") in LATEST, what
    assert f"| {vs['baseline_one_static_pose_us_median']:.1f} µs | {vs['today_one_static_pose_us_median']:.1f} µs |" in LATEST
    assert vs["today_one_static_pose_us_median"] <= 100 and vs["today_one_gait_simulate_us_median"] <= 1000
    evolve = load("evolve_vs_265e3e9.json")
    base, today = evolve["end_to_end_s"]["baseline"], evolve["end_to_end_s"]["today"]
    assert len(base) == len(today) == 5 and evolve["records_differ"] == []
    assert f"| {statistics.median(base):.2f} s | **{statistics.median(today):.2f} s** (best {min(today):.2f}) |" in LATEST


def test_the_fourth_round_revisions_table_is_the_committed_one():
    rounds = load("revisions_round4.json")["rounds"]
    assert set(rounds) == {"265e3e9", "7a0d0dc"} and all(len(r) == 6 for r in rounds.values())
    keys = ("walk_paper_per_s", "walk_rigid_per_s", "static_poses_per_s", "evaluate_gaits_pop100_per_s")
    for rev, rows in rounds.items():
        cells = [f"{min(r[k] for r in rows):,.0f}-{max(r[k] for r in rows):,.0f}" for k in keys]
        assert f"| `{rev}`" in LATEST and " | ".join(cells) + " |" in LATEST, rev
    ratios = [statistics.median(r[k] for r in rounds["7a0d0dc"]) / statistics.median(r[k] for r in rounds["265e3e9"])
              for k in keys]
    assert "| ratio of the medians | " + " | ".join(f"**{x:.2f}x**" for x in ratios) + " |" in LATEST


def test_the_fourth_round_figures_of_todays_code_are_the_best_of_its_runs():
    idle = load("idle.json")
    r, runs = idle["results"], idle["runs"]
    assert len(runs) == 3
    for key in ("gait_evaluations_per_s_pop100", "static_poses_per_s", "leg_points_poses_per_s"):
        assert r[key] == max(run[key] for run in runs), key
        assert f"{r[key]:,.0f}" in LATEST, key
    assert r["ga_run_seconds_median"] == min(run["ga_run_seconds_median"] for run in runs)
    assert f"in {r['ga_run_seconds_median']:.2f} s (median of 3 seeds)" in LATEST
    assert f"hinted {r['support_search_walk_hinted_ns']:.0f} ns" in LATEST
    assert r["support_search_grid_all_at_once_ns"] < r["support_search_grid_lowest_key_first_ns"]  # why the static path
    assert r["support_search_walk_hinted_ns"] < r["support_search_walk_all_at_once_ns"]  # and the walk differ


def test_the_third_round_revisions_table_is_the_committed_one():
    rounds = load("revisions.json")["rounds"]
    assert set(rounds) == {"2eb106a", "1dbbad1", "7e37600", "c8c9d3b"} and all(len(r) == 3 for r in rounds.values())
    for rev, rows in rounds.items():
        cells = [f"{min(r[k] for r in rows):,.0f}-{max(r[k] for r in rows):,.0f}"
                 for k in ("walk_paper_per_s", "walk_rigid_per_s", "static_poses_per_s")]
        assert f"(`{rev}`" in LATEST or f"| `{rev}` |" in LATEST
        assert " | ".join(cells) + " |" in LATEST, rev


def test_the_mithi_comparison_is_the_committed_one():
    m = load("mithi.json")
    assert f"({m['hexlab_one_per_call_over_mithi_fast']:.1f}x the fast solver" in LATEST
    assert f"({m['hexlab_batched_over_mithi_fast']:,.0f}x and {m['hexlab_batched_over_mithi_general']:,.0f}x;" in LATEST
