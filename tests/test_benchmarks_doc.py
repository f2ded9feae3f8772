"""docs/benchmarks.md's latest figures are the committed measurements in benchmarks/results/."""

import json
import statistics
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
DOC = " ".join((ROOT / "docs" / "benchmarks.md").read_text().split())
LATEST = DOC[DOC.index("## Model version 1: issue 12, sixth round"):DOC.index("## Model ", DOC.index("## Fifth round"))]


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


def assert_revisions_table(name: str, before: str, after: str) -> None:
    """The table of a ``bench_revisions.py --rounds 6`` file: each revision's ranges, and the ratio of the medians."""
    rounds = load(name)["rounds"]
    assert set(rounds) == {before, after} and all(len(r) == 6 for r in rounds.values())
    keys = ("walk_paper_per_s", "walk_rigid_per_s", "static_poses_per_s", "evaluate_gaits_pop100_per_s")
    for rev, rows in rounds.items():
        cells = [f"{min(r[k] for r in rows):,.0f}-{max(r[k] for r in rows):,.0f}" for k in keys]
        assert f"| `{rev}` (" in LATEST and " | ".join(cells) + " |" in LATEST, rev
    ratios = [statistics.median(r[k] for r in rounds[after]) / statistics.median(r[k] for r in rounds[before])
              for k in keys]
    assert "| ratio of the medians | " + " | ".join(f"**{x:.2f}x**" for x in ratios) + " |" in LATEST


def test_the_fourth_round_revisions_table_is_the_committed_one():
    assert_revisions_table("revisions_round4.json", "265e3e9", "7a0d0dc")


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


def test_the_fifth_round_revisions_and_end_to_end_are_the_committed_runs():
    assert_revisions_table("revisions_round5.json", "9d6eb43", "1b6cae1")
    evolve = load("evolve_vs_9d6eb43.json")
    base, today = evolve["end_to_end_s"]["baseline"], evolve["end_to_end_s"]["today"]
    assert len(base) == len(today) == 5 and evolve["records_differ"] == []
    assert (f"takes **{statistics.median(today):.2f} s** (median of 5, best {min(today):.2f} s) against "
            f"{statistics.median(base):.2f} s") in LATEST


def _generation_ms(evolve):
    """A ``bench_evolve.py`` file's ms per generation in the compiled walk and outside it (today's medians)."""
    gens, split = evolve["generations"], evolve["split_s"]["today"]
    kernel = statistics.median(s["kernel"] for s in split) / gens * 1e3
    outside = statistics.median(sum(s[p] for p in ("model", "fitness", "ga", "records", "cli", "loop"))
                                for s in split) / gens * 1e3
    return kernel, outside


def _fifth_round_floors():
    """floors.json and the arithmetic docs/benchmarks.md does on it ("What the goals need")."""
    floors = load("floors.json")
    k, start = floors["kernels"], floors["start_up"]
    evolve = load("evolve_vs_9d6eb43.json")
    gens = evolve["generations"]
    kernel_ms, outside_ms = _generation_ms(evolve)
    per_generation_ms = (3.0 - start["evolve_1_generation_s"]) / (gens - 1) * 1e3
    return {
        "k": k, "start": start, "scaling": floors["scaling"], "kernel_ms": kernel_ms, "outside_ms": outside_ms,
        "trig_ns": 18 * k["sin_cos_pair_ns"],
        "atan2_per_increment_ns": k["supporting_feet_per_increment"] * k["atan2_ns"],
        "increment_budget_ns": 1e9 / (20_000 * k["increments_per_evaluation"]),  # 40,000/s on 2 threads at best
        "per_generation_ms": per_generation_ms,
    }


def test_the_floors_table_is_the_committed_measurement():
    f = _fifth_round_floors()
    k, start = f["k"], f["start"]
    rows = [
        f"| {k['sin_cos_pair_ns']:.1f} ns | a pose takes 18 pairs: {f['trig_ns']:.0f} ns |",
        f"| {k['atan2_ns']:.1f} ns | the walk takes one per supporting foot, {k['supporting_feet_per_increment']:.2f} "
        f"per increment: {f['atan2_per_increment_ns']:.0f} ns |",
        f"| {k['leg_points_ns']:.0f} ns | the 18 pairs are {f['trig_ns'] / k['leg_points_ns']:.0%} of it |",
        f"| the all-at-once support search, one pose | {k['support_all_ns']:.0f} ns |",
        f"| a static pose (the serial batch kernel) | {k['static_pose_ns']:.0f} ns |",
        f"{k['increments_per_evaluation']:.0f} increments per evaluation) | {k['walk_increment_ns']:.0f} ns | "
        f"the `atan2` calls are {f['atan2_per_increment_ns'] / k['walk_increment_ns']:.0%} of it |",
        f"| {start['evolve_1_generation_s']:.2f} s | `import numba` alone {start['import_numba_s']:.2f} s, "
        f"`import hexlab` {start['import_hexlab_s']:.2f} s |",
        f"made the static kernel {f['scaling']['static_2_threads_over_1']:.2f}x and the walk "
        f"{f['scaling']['walk_2_threads_over_1']:.2f}x faster",
    ]
    for row in rows:
        assert row in LATEST, row


def test_what_the_goals_need_is_the_arithmetic_of_the_floors():
    f = _fifth_round_floors()
    k = f["k"]
    support_left = 500 - f["trig_ns"]  # 4 M/s on 2 threads at twice one thread's speed: 500 ns per pose
    assert support_left > 0 and k["support_all_ns"] > support_left  # why the goal is out of reach
    assert (f"take {f['trig_ns']:.0f} ns of it. The other {support_left:.0f} ns would have to hold the support "
            f"search, which takes {k['support_all_ns']:.0f} ns today ({k['support_all_ns'] / support_left:.1f}x too long)"
            ) in LATEST
    assert k["relaxed_poses_with_another_triangle"] == k["relaxed_poses_with_other_support"] == 0
    assert k["relaxed_max_point_difference_mm"] < 1e-9  # the tolerance, had bit for bit been given up
    assert (f"is at most {k['relaxed_sin_cos_max_difference']:.1e} from the C library's and puts the points within "
            f"{k['relaxed_max_point_difference_mm']:.1e} mm of the model's") in LATEST
    assert (f"It takes `leg_points` to {k['relaxed_leg_points_ns']:.0f} ns, but a pose only to "
            f"{k['relaxed_static_pose_ns']:.0f} ns ({k['static_pose_ns'] / k['relaxed_static_pose_ns']:.2f}x)") in LATEST
    budget = f["increment_budget_ns"]
    assert (f"10^9 / (20,000 x {k['increments_per_evaluation']:.0f}) = {budget:.0f} ns per increment, against "
            f"{k['walk_increment_ns']:.0f} ns ({k['walk_increment_ns'] / budget:.2f}x)") in LATEST
    per, today = f["per_generation_ms"], f["kernel_ms"] + f["outside_ms"]
    assert f"A generation takes {f['kernel_ms']:.2f} ms in the compiled walk and {f['outside_ms']:.2f} ms outside it" in LATEST
    assert (f"{per:.2f} ms each. A generation takes {today:.2f} ms today ({today / per:.2f}x too long). Even with "
            f"nothing outside the walk, the walk would have to be {f['kernel_ms'] / per:.2f}x faster") in LATEST


def _sixth_round():
    """floors_round6.json, evolve_vs_8fe5165.json and the arithmetic the sixth round does on them."""
    floors = load("floors_round6.json")
    k, start, scaling = floors["kernels"], floors["start_up"], floors["scaling"]
    evolve = load("evolve_vs_8fe5165.json")
    gens = evolve["generations"]
    kernel_ms, outside_ms = _generation_ms(evolve)
    atan2_ns = k["supporting_feet_per_increment"] * k["atan2_ns"]
    return {
        "k": k, "start": start, "scaling": scaling, "evolve": evolve, "kernel_ms": kernel_ms,
        "outside_ms": outside_ms, "trig_ns": 18 * k["sin_cos_pair_ns"], "atan2_per_increment_ns": atan2_ns,
        # 40,000/s: one thread does 40,000 / (the walk's 2-thread speed-up) evaluations/s
        "increment_budget_ns": 1e9 * scaling["walk_2_threads_over_1"] / (40_000 * k["increments_per_evaluation"]),
        "pose_budget_ns": 1e9 * scaling["static_2_threads_over_1"] / 4e6,
        "relaxed_increment_ns": (k["walk_increment_ns"] - atan2_ns) * (1 - k["lead_in_share"]),
        "per_generation_ms": (3.0 - start["evolve_1_generation_s"]) / (gens - 1) * 1e3,
    }


def test_the_sixth_round_start_up_and_end_to_end_are_the_committed_runs():
    f = _sixth_round()
    start, evolve = f["start"], f["evolve"]
    assert (f"`hexlab evolve --generations 1` takes **{start['evolve_1_generation_s']:.2f} s**, against "
            f"{start['evolve_1_generation_normal_exit_s']:.2f} s when the same command is run with a normal exit") in LATEST
    assert start["evolve_1_generation_s"] < start["evolve_1_generation_normal_exit_s"]
    assert (f"`import hexlab` takes {start['import_hexlab_s']:.2f} s with the bytecode, against "
            f"{start['import_hexlab_without_its_bytecode_s']:.2f} s from a copy of the sources without it") in LATEST
    base, today = evolve["end_to_end_s"]["baseline"], evolve["end_to_end_s"]["today"]
    assert len(base) == len(today) == 5 and evolve["records_differ"] == []
    assert (f"takes **{statistics.median(today):.2f} s** (median of 5, best {min(today):.2f} s) against "
            f"{statistics.median(base):.2f} s") in LATEST
    assert (f"A generation takes {f['kernel_ms']:.2f} ms in the compiled walk and {f['outside_ms']:.2f} ms outside "
            f"it (median of the 5 runs)") in LATEST


def test_the_sixth_round_floors_and_what_the_goals_need_are_the_committed_measurement():
    f = _sixth_round()
    k, scaling = f["k"], f["scaling"]
    rows = [
        f"| {k['sin_cos_pair_ns']:.1f} ns | a pose takes 18 pairs: {f['trig_ns']:.0f} ns |",
        f"| {k['atan2_ns']:.1f} ns | {k['supporting_feet_per_increment']:.2f} per walk increment: "
        f"{f['atan2_per_increment_ns']:.0f} ns |",
        f"| `leg_points`, one pose | {k['leg_points_ns']:.0f} ns |",
        f"| the all-at-once support search, one pose | {k['support_all_ns']:.0f} ns |",
        f"| a static pose (the serial batch kernel) | {k['static_pose_ns']:.0f} ns |",
        f"(random gaits, {k['increments_per_evaluation']:.0f} increments per evaluation) | "
        f"{k['walk_increment_ns']:.0f} ns |",
        f"| {k['walk_support_ns']:.0f} ns | {k['walk_support_ns'] / k['walk_increment_ns']:.0%} of an increment |",
        f"| the lead-in | {k['lead_in_share']:.1%} of the walk's increments |",
        f"| a second thread | static kernel {scaling['static_2_threads_over_1']:.2f}x, walk "
        f"{scaling['walk_2_threads_over_1']:.2f}x |",
        f"| {f['start']['evolve_1_generation_s']:.2f} s |",
    ]
    for row in rows:
        assert row in LATEST, row
    assert f"The load average was {load('floors_round6.json')['load_average'][0]:.2f} when the run ended" in LATEST
    start = f["start"]
    assert (f"that took about {start['evolve_1_generation_normal_exit_s'] - start['evolve_1_generation_s']:.2f} s. "
            "Once the command is over") in LATEST
    budget = f["increment_budget_ns"]
    assert k["walk_increment_ns"] > budget and f["relaxed_increment_ns"] > budget  # why the goal stays out of reach
    assert (f"at {scaling['walk_2_threads_over_1']:.2f}x, one thread must do 20,000 evaluations/s, which leaves "
            f"{budget:.0f} ns per increment. An increment takes {k['walk_increment_ns']:.0f} ns, so it would have to "
            f"be {k['walk_increment_ns'] / budget:.2f}x faster") in LATEST
    assert (f"({k['walk_increment_ns']:.0f} - {f['atan2_per_increment_ns']:.0f}) x (1 - {k['lead_in_share']:.3f}) = "
            f"{f['relaxed_increment_ns']:.0f} ns") in LATEST
    pose = f["pose_budget_ns"]
    floor = f["trig_ns"] + k["support_all_ns"]
    assert floor > pose and k["relaxed_static_pose_ns"] > pose
    assert (f"at {scaling['static_2_threads_over_1']:.2f}x, a pose may take {pose:.0f} ns on each thread, against "
            f"{k['static_pose_ns']:.0f} ns ({k['static_pose_ns'] / pose:.2f}x). The 18 sine-cosine pairs and the "
            f"support search alone take {f['trig_ns']:.0f} + {k['support_all_ns']:.0f} = {floor:.0f} ns") in LATEST
    assert f"a pose takes {k['relaxed_static_pose_ns']:.0f} ns" in LATEST
    per, today = f["per_generation_ms"], f["kernel_ms"] + f["outside_ms"]
    assert (f"{3.0 - f['start']['evolve_1_generation_s']:.2f} s are left for the other 699 generations, which is "
            f"{per:.2f} ms each. A generation takes {today:.2f} ms ({today / per:.2f}x too long). The walk alone would "
            f"fit, at {f['kernel_ms']:.2f} ms, but only with {per - f['kernel_ms']:.2f} ms left for the GA, the "
            f"fitness and the records, which take {f['outside_ms']:.2f} ms today") in LATEST


def test_the_sixth_round_cache_potential_is_the_committed_count():
    cache = load("cache_potential.json")
    assert cache["generations"] == 700 and len(cache["runs"]) == 3
    runs = cache["runs"].values()
    assert all(run["gaits"] == 100 * 701 for run in runs)
    gaits = sum(run["repeated_gaits"] for run in runs) / sum(run["gaits"] for run in runs)
    increments = sum(run["repeated_increments"] for run in runs) / sum(run["increments"] for run in runs)
    assert gaits == cache["repeated_gaits_share"] and increments == cache["repeated_transition_increments_share"]
    assert (f"Of the gaits a run evaluates, {gaits:.1%} had been evaluated before in that run. Of a cycle's "
            f"increments, {increments:.1%} are in a transition") in LATEST


def test_the_sixth_round_latencies_are_the_committed_runs():
    idle, busy = load("vs_8fe5165_idle.json")["results"], load("vs_8fe5165_busy.json")["results"]
    assert idle["busy_processes"] == 0 and busy["busy_processes"] == 2
    assert (f"one `static_pose` takes **{idle['today_one_static_pose_us_median']:.1f} µs** against "
            f"{idle['baseline_one_static_pose_us_median']:.1f} µs") in LATEST
    assert (f"one random gait's `simulate` {idle['today_one_gait_simulate_us_median']:.0f} µs against "
            f"{idle['baseline_one_gait_simulate_us_median']:.0f} µs") in LATEST
    assert (f"`static_pose` takes {busy['today_one_static_pose_us_median']:.1f} µs against "
            f"{busy['baseline_one_static_pose_us_median']:.1f} µs, and `simulate` "
            f"{busy['today_one_gait_simulate_us_median']:.0f} µs against "
            f"{busy['baseline_one_gait_simulate_us_median']:.0f} µs") in LATEST
    assert busy["today_one_static_pose_us_median"] <= 100 and busy["today_one_gait_simulate_us_median"] <= 1000
