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


def test_the_latest_table_quotes_the_idle_runs_before_and_after():
    before, after = load("idle_2eb106a.json")["results"], load("idle.json")["results"]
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
    scaling = load("idle.json")["scaling"]
    population = scaling["evaluations_per_s_by_population"]
    assert "| evaluations / s | " + " | ".join(f"{v:,.0f}" for v in population.values()) + " |" in LATEST
    assert "| ms | " + " | ".join(f"{v:.3g}" for v in scaling["simulate_ms_by_cycles"].values()) + " |" in LATEST


def test_the_revisions_table_is_the_committed_one():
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
