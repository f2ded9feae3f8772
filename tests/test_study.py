"""Studies: grid expansion, same seeds, resume-skip after an interruption, Dask == local, the CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from hexlab.errors import InvalidInputError, RunRecordError
from hexlab.evolution import GAConfig
from hexlab.runs import Run, read_generations, read_manifest, read_record
from hexlab.study import (
    GENERATIONS_TABLE,
    RUNS_TABLE,
    WALL_TIME_COLUMNS,
    StudySpec,
    parse_seeds,
    parse_setting,
    read_study,
    run_study,
)

TINY = {"population_size": 20}


def tiny_spec(**kw) -> StudySpec:
    kw.setdefault("generations", 5)
    kw.setdefault("settings", TINY)
    return StudySpec.build(["distance", "paper"], [1, 2], **kw)


def deterministic(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns=[c for c in WALL_TIME_COLUMNS if c in frame]).reset_index(drop=True)


def assert_same_tables(dir_a: Path, dir_b: Path, ignore=()) -> None:
    for name in (RUNS_TABLE, GENERATIONS_TABLE):
        a, b = pd.read_parquet(dir_a / name), pd.read_parquet(dir_b / name)
        a, b = a.drop(columns=[c for c in ignore if c in a]), b.drop(columns=[c for c in ignore if c in b])
        pd.testing.assert_frame_equal(deterministic(a), deterministic(b))
        assert deterministic(a).to_csv(index=False) == deterministic(b).to_csv(index=False)


# ------------------------------------------------------------------ the grid


def test_parse_seeds_and_settings():
    assert parse_seeds("1-3,7,5-6") == (1, 2, 3, 5, 6, 7)
    assert parse_seeds("4") == (4,)
    for bad in ("", "a", "3-1", "1-", "-2"):
        with pytest.raises(InvalidInputError, match="seeds"):
            parse_seeds(bad)
    assert parse_setting("population_size=50,100") == ("population_size", (50, 100))
    assert parse_setting("paper.target_weight=0.5") == ("paper.target_weight", (0.5,))
    for bad in ("population_size", "=3", "x="):
        with pytest.raises(InvalidInputError, match="KEY=VALUE"):
            parse_setting(bad)


def test_grid_expands_with_the_same_seeds_for_every_strategy():
    spec = StudySpec.build(["distance", "paper"], [3, 1, 2], generations=5,
                           settings=[("population_size", (20, 30)), ("paper.target_weight", (0.5, 0.75)),
                                     ("mutants", (2,))])
    runs = spec.runs()
    by = {}
    for r in runs:
        by.setdefault((r.strategy, json.dumps(dict(r.axes), sort_keys=True)), []).append(r.seed)
    # distance: 2 population sizes; paper: 2 population sizes x 2 target weights; 3 seeds each
    assert sum(r.strategy == "distance" for r in runs) == 2 * 3
    assert sum(r.strategy == "paper" for r in runs) == 2 * 2 * 3
    assert all(seeds == [3, 1, 2] for seeds in by.values())
    assert len({r.run_id for r in runs}) == len(runs)
    paper = [r for r in runs if r.strategy == "paper"]
    assert {r.params["target_weight"] for r in paper} == {0.5, 0.75}
    assert all(r.config["mutants"] == 2 and r.config["generations"] == 5 for r in runs)
    assert all("target_weight" not in r.params for r in runs if r.strategy == "distance")
    # only multi-valued axes name the folder
    assert paper[0].run_id == "paper-population_size=20-target_weight=0.5-seed003"
    # a parameter name shared by several strategies applies to each
    shared = StudySpec.build(["target", "bounded", "distance"], [1], settings={"boundary_mm": 200.0}).runs()
    assert [r.params for r in shared] == [{}, {"boundary_mm": 200.0}, {}]


@pytest.mark.parametrize("kwargs, match", [
    (dict(strategies=["nope"]), "unknown fitness strategy 'nope'"),
    (dict(strategies=[]), "at least one strategy"),
    (dict(seeds=[1, 1]), "distinct seeds"),
    (dict(settings={"flux": 3}), "unknown setting 'flux'"),
    (dict(settings={"distance.boundary_mm": 3.0}), "strategy 'distance' has no parameter 'boundary_mm'"),
    (dict(settings={"wave.x": 3.0}), "strategy 'wave' is not in this study"),
    (dict(settings={"population_size": 1}), "population_size"),
    (dict(settings={"paper.cycles": "many"}), "must be an integer"),
])
def test_bad_grids_raise_naming_the_problem(kwargs, match):
    args = dict(strategies=["distance", "paper"], seeds=[1, 2])
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        StudySpec.build(args.pop("strategies"), args.pop("seeds"), **args)


# ------------------------------------------------------------------ running, resume-skip


def test_study_tables_long_format(tmp_path):
    result = run_study(tmp_path / "s", tiny_spec(), workers=1)
    assert result.count("created") == 4 and not result.interrupted
    runs, gens = read_study(tmp_path / "s")
    assert len(runs) == 4 and len(gens) == 4 * 6
    assert list(gens.columns[:5]) == ["run_id", "strategy", "seed", "params", "population_size"]
    assert {"generation", "best", "mean", "std", "worst", "diversity", "wall_time_s"} <= set(gens.columns)
    assert sorted(runs.groupby("strategy")["seed"].apply(list).tolist()) == [[1, 2], [1, 2]]
    for _, row in runs.iterrows():  # the table agrees with the run record
        m = read_record(tmp_path / "s" / "runs" / row["run_id"])
        assert m["best_fitness"] == row["best_fitness"] and m["seed"] == row["seed"]
        assert row[f"score_{row['strategy']}"] == pytest.approx(row["best_fitness"])
    assert {"direction_deg", "heading_change_deg", "curvature_per_m", "steps", "height_std_mm",
            "lateral_drift_mm", "score_paper", "slide_mm"} <= set(runs.columns)
    assert (runs["slide_mm"] >= 0).all()


def test_interrupted_sweep_resumes_without_redoing_finished_runs(tmp_path):
    spec = tiny_spec()
    study = tmp_path / "s"

    def stop_after_two(outcome, done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(study, spec, workers=1, on_outcome=stop_after_two)
    finished = [r.run_id for r in spec.runs()[:2]]
    assert pd.read_parquet(study / RUNS_TABLE)["run_id"].tolist() == finished  # tables of what is done
    # the third run was interrupted half-way: generations 0..2 saved, then Ctrl-C
    third = spec.runs()[2]
    run = Run.create(study / "runs" / third.run_id, strategy=third.strategy, config=GAConfig(**third.config),
                     seed=third.seed, checkpoint_every=1)
    for state in run.generations():
        if state.generation == 2:
            break
    run.close("interrupted")
    mtimes = {r: (study / "runs" / r / "manifest.json").stat().st_mtime_ns for r in finished}

    result = run_study(study, spec, workers=1)
    assert [(o.run_id, o.action) for o in result.outcomes] == [
        (finished[0], "skipped"), (finished[1], "skipped"), (third.run_id, "resumed"),
        (spec.runs()[3].run_id, "created")]
    assert {r: (study / "runs" / r / "manifest.json").stat().st_mtime_ns for r in finished} == mtimes
    sessions = read_manifest(study / "runs" / third.run_id)["sessions"]
    assert [s["from_generation"] for s in sessions] == [0, 2]
    doc = json.loads((study / "study.json").read_text())
    assert [s["interrupted"] for s in doc["sessions"]] == [True, False]

    # nothing lost: identical to a sweep that was never interrupted
    run_study(tmp_path / "clean", spec, workers=1)
    assert_same_tables(study, tmp_path / "clean", ignore=["sessions"])  # sessions counts the resume
    # and a third pass does nothing
    assert run_study(study, spec, workers=1).count("skipped") == 4


def test_a_folder_holding_a_different_run_is_refused(tmp_path):
    run_study(tmp_path / "s", tiny_spec(), workers=1)
    other = tiny_spec(settings={"population_size": 24})
    with pytest.raises(RunRecordError, match="holds a different run"):
        run_study(tmp_path / "s", other, workers=1)


def test_larger_budget_extends_finished_runs(tmp_path):
    run_study(tmp_path / "s", tiny_spec(generations=3), workers=1)
    result = run_study(tmp_path / "s", tiny_spec(generations=5), workers=1)
    assert result.count("resumed") == 4
    run_study(tmp_path / "clean", tiny_spec(generations=5), workers=1)
    assert_same_tables(tmp_path / "s", tmp_path / "clean", ignore=["sessions"])


def test_dask_local_cluster_equals_local_processes(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = tiny_spec()
    run_study(tmp_path / "local", spec, workers=2)  # two spawned worker processes
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, host="127.0.0.1",
                                  protocol="tcp", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        result = run_study(tmp_path / "dask", spec, scheduler=cluster.scheduler_address)
    assert result.count("created") == 4
    assert_same_tables(tmp_path / "local", tmp_path / "dask")
    for r in spec.runs():  # per-run records agree too (all but wall time)
        a = read_generations(tmp_path / "local" / "runs" / r.run_id)
        b = read_generations(tmp_path / "dask" / "runs" / r.run_id)
        pd.testing.assert_frame_equal(a.drop(columns="wall_time_s"), b.drop(columns="wall_time_s"))


def test_unreachable_scheduler_is_a_user_error(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(InvalidInputError, match="cannot connect to the Dask scheduler"):
        run_study(tmp_path / "s", tiny_spec(), scheduler="tcp://127.0.0.1:9", connect_timeout_s=1.0)


# ------------------------------------------------------------------ the CLI, as a user runs it


def hexlab(*args, **kw):
    return subprocess.run([sys.executable, "-m", "hexlab", *args], capture_output=True, text=True, timeout=120, **kw)


def test_cli_sweep_then_report(tmp_path):
    out = tmp_path / "study"
    args = ["sweep", "--strategies", "target,paper", "--seeds", "1-2", "--generations", "4",
            "--set", "population_size=16", "--workers", "1", "--out", str(out)]
    first = hexlab(*args)
    assert first.returncode == 0, first.stderr
    assert "4 runs (4 new, 0 resumed, 0 already finished)" in first.stdout
    assert "[4/4] paper-seed002: finished" in first.stderr
    again = hexlab(*args, "--quiet")
    assert again.returncode == 0 and "(0 new, 0 resumed, 4 already finished)" in again.stdout
    assert again.stderr == ""
    report = hexlab("report", str(out), "--target", "50", "--markdown", str(tmp_path / "summary.md"))
    assert report.returncode == 0, report.stderr
    assert (out / "report.html").is_file() and str(out / "report.html") in report.stdout
    summary = (tmp_path / "summary.md").read_text()
    assert summary.startswith("| strategy | runs |") and "| paper | 2 |" in summary


@pytest.mark.parametrize("workers", [1, 2])
def test_cli_ctrl_c_then_rerun_loses_no_finished_run(tmp_path, workers):
    out = tmp_path / "study"
    args = ["sweep", "--strategies", "distance,paper", "--seeds", "1-2", "--generations", str(40 * workers),
            "--set", "population_size=20", "--workers", str(workers), "--checkpoint-every", "2", "--out", str(out)]
    # its own process group, which gets the SIGINT, as a terminal's Ctrl-C does (workers included)
    proc = subprocess.Popen([sys.executable, "-m", "hexlab", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 60
    first = out / "runs" / "distance-seed001" / "manifest.json"
    while time.monotonic() < deadline and proc.poll() is None:
        if first.is_file() and read_record(first.parent).get("status") == "finished":
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the sweep finished before it could be interrupted")
    assert proc.returncode == 130 and "Run the same command again to continue" in err
    done = [p.parent.name for p in (out / "runs").glob("*/manifest.json")
            if read_record(p.parent)["status"] == "finished"]
    mtimes = {d: (out / "runs" / d / "manifest.json").stat().st_mtime_ns for d in done}
    again = hexlab(*args)
    assert again.returncode == 0, again.stderr
    assert f"{len(done)} already finished" in again.stdout
    assert {d: (out / "runs" / d / "manifest.json").stat().st_mtime_ns for d in done} == mtimes
    assert len(pd.read_parquet(out / GENERATIONS_TABLE)) == 4 * (40 * workers + 1)


@pytest.mark.parametrize("args, message", [
    (["sweep", "--seeds", "x", "--out", "o"], "seeds: expected"),
    (["sweep", "--strategies", "distance,nope", "--out", "o"], "unknown fitness strategy 'nope'"),
    (["sweep", "--set", "flux=3", "--out", "o"], "unknown setting 'flux'"),
    (["sweep", "--set", "population_size", "--out", "o"], "KEY=VALUE"),
    (["sweep", "--workers", "0", "--out", "o"], "expected a positive integer"),
    (["sweep", "--seeds", "1"], "--out"),
    (["report", "no/such/study"], "not a hexlab study"),
])
def test_cli_bad_arguments_are_one_line_errors(tmp_path, args, message):
    result = hexlab(*args, cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    errors = [line for line in lines if line.startswith("hexlab: error:")]
    # one error line (a missing argument is preceded by the usage, docs: cli errors)
    assert len(errors) == 1 and errors[0] == lines[-1] and message in errors[0], result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "o").exists()


def test_the_docs_quote_the_committed_studys_best_fitness():
    """docs/evolution.md and docs/benchmarks.md give seeds 1-5 of the committed `paper` runs, and their median."""
    root = Path(__file__).resolve().parents[1]
    runs = pd.read_parquet(root / "docs" / "study" / "runs.parquet")
    best = runs[runs.strategy == "paper"].set_index("seed").best_fitness.loc[[1, 2, 3, 4, 5]]
    median = float(best.median())
    evolution = " ".join((root / "docs" / "evolution.md").read_text().split())
    assert (", ".join(f"{v:.2f}" for v in best) + f" (median **{median:.2f}**; paper 61.06 % at 684)") in evolution
    benchmarks = " ".join((root / "docs" / "benchmarks.md").read_text().split())
    assert ("| best fitness (%) | " + " | ".join(f"{v:.2f}" for v in best) + f" | **{median:.2f}** | 61.06 |") in benchmarks
