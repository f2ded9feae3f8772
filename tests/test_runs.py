"""Run records: files, exact resume, interrupts, atomic checkpoints."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexlab import fitness
from hexlab.errors import InvalidInputError, RunRecordError
from hexlab.evolution import GAConfig
from hexlab.fitness import FitnessResult, register_strategy
from hexlab.gait import load_gait
from hexlab.runs import (
    CHECKPOINT,
    LOG,
    Run,
    best_gait,
    read_generations,
    read_manifest,
    read_record,
    read_state,
    score_report,
)


def cfg(generations: int, **kw) -> GAConfig:
    return GAConfig(population_size=16, generations=generations, **kw)


def read_table(run_dir):
    """The generation log's rows as dicts."""
    return [json.loads(line) for line in (run_dir / LOG).read_text().splitlines()]


def without_wall_time(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_run_folder_contents(tmp_path):
    out = tmp_path / "run"
    run = Run.create(out, strategy="paper", config=cfg(12), seed=7, checkpoint_every=5, command=["hexlab", "evolve"])
    state = run.execute()
    assert state.generation == 12 and state.stop_reason == "generations"

    m = read_record(out)
    assert m["seed"] == 7 and m["status"] == "finished" and m["stop_reason"] == "generations"
    assert m["config"]["population_size"] == 16 and m["strategy"]["name"] == "paper"
    assert m["strategy"]["params"]["target_mm"] == 1000.0
    assert m["robot"]["name"] and m["robot"]["geometry"]["leg"]
    assert {"hexlab_version", "numpy_version", "python_version", "timings", "reproduce", "command"} <= set(m)
    assert "--seed 7" in m["reproduce"] and "--population 16" in m["reproduce"]
    assert m["best_fitness"] == state.best_fitness

    table = read_generations(out)
    assert list(table.columns) == ["generation", "best", "mean", "std", "worst", "evaluations",
                                   "offspring_won", "diversity", "wall_time_s"]
    assert table["generation"].tolist() == list(range(13))
    assert np.all(np.diff(table["best"]) >= 0)
    assert table["best"].iloc[-1] == state.best_fitness

    best_files = sorted((out / "best").glob("gen_*.json"))
    assert best_files[0].name == "gen_0000.json"
    improved = [0] + [g for g in range(1, 13) if table["best"][g] > table["best"][g - 1]]
    assert [int(f.stem[4:]) for f in best_files] == improved
    np.testing.assert_array_equal(best_gait(out).states, state.best_lut)
    for f in best_files:
        assert load_gait(f).states.shape == (18, 9)

    saved = read_state(out)
    np.testing.assert_array_equal(saved.population, state.population)
    assert saved.fitness.tolist() == state.fitness.tolist() and saved.history == state.history
    assert saved.rng_states == state.rng_states
    assert not list(out.rglob("*.tmp"))
    # compact: one line, the population as one string per LUT
    assert len((out / CHECKPOINT).read_text().splitlines()) == 1


def test_resume_30_then_60_equals_60_straight(tmp_path):
    straight = Run.create(tmp_path / "a" / "run", config=cfg(60), seed=11, checkpoint_every=7)
    s60 = straight.execute()

    first = Run.create(tmp_path / "b" / "run", config=cfg(30), seed=11, checkpoint_every=7)
    assert first.execute().generation == 30
    resumed = Run.open(tmp_path / "b" / "run", generations=60)
    r60 = resumed.execute()

    np.testing.assert_array_equal(r60.population, s60.population)
    np.testing.assert_array_equal(r60.fitness, s60.fitness)
    a = read_table(tmp_path / "a" / "run")
    b = read_table(tmp_path / "b" / "run")
    assert len(a) == 61 and without_wall_time(a) == without_wall_time(b)
    best_a = sorted(p.name for p in (tmp_path / "a" / "run" / "best").iterdir())
    best_b = sorted(p.name for p in (tmp_path / "b" / "run" / "best").iterdir())
    assert best_a == best_b
    for name in best_a:
        assert (tmp_path / "a" / "run" / "best" / name).read_bytes() == (tmp_path / "b" / "run" / "best" / name).read_bytes()
    m = read_manifest(tmp_path / "b" / "run")
    assert m["config"]["generations"] == 60 and [s["from_generation"] for s in m["sessions"]] == [0, 30]


def _interrupting_summarize(after_calls: int):
    from hexlab.motion import evaluate_gaits

    calls = {"n": 0}

    def summarize(robot, states):
        calls["n"] += 1
        if calls["n"] > after_calls:
            raise KeyboardInterrupt
        return evaluate_gaits(robot, states)

    return summarize


def test_ctrl_c_keeps_finished_generations_and_resumes_exactly(tmp_path):
    out = tmp_path / "run"
    # the init evaluation is call 1, generation g is call g + 1: interrupted during generation 18
    run = Run.create(out, config=cfg(40), seed=5, checkpoint_every=10, summarize=_interrupting_summarize(18))
    with pytest.raises(KeyboardInterrupt):
        run.execute()
    state = read_state(out)
    assert state.generation == 17
    m = read_record(out)
    assert m["status"] == "interrupted" and m["generation"] == 17
    assert len(read_generations(out)) == 18

    done = Run.open(out).execute()
    straight = Run.create(tmp_path / "straight", config=cfg(40), seed=5).execute()
    np.testing.assert_array_equal(done.population, straight.population)
    assert without_wall_time(read_table(out)) == without_wall_time(read_table(tmp_path / "straight"))


def test_crash_mid_checkpoint_write_keeps_previous(tmp_path, monkeypatch):
    out = tmp_path / "run"
    run = Run.create(out, config=cfg(5), seed=3)
    run.execute()
    before = (out / CHECKPOINT).read_bytes()
    good = read_state(out)

    import hexlab.fileio as fileio

    real_replace = fileio.os.replace
    hits = []

    def crash(src, dst):  # half the new checkpoint reached the disk, then the process died
        if str(dst).endswith(CHECKPOINT):
            hits.append(dst)
            data = open(src, "rb").read()
            open(src, "wb").write(data[: len(data) // 2])
            raise OSError("simulated crash during write")
        return real_replace(src, dst)

    monkeypatch.setattr(fileio.os, "replace", crash)
    later = Run.open(out, generations=8)
    with pytest.raises(OSError, match="simulated crash"):
        later.execute()
    monkeypatch.setattr(fileio.os, "replace", real_replace)
    assert hits

    assert (out / CHECKPOINT).read_bytes() == before
    state = read_state(out)
    np.testing.assert_array_equal(state.population, good.population)
    assert not list(out.glob(".*.tmp"))
    # a torn temp file left by a killed process does not affect loading either
    (out / ".checkpoint.json.abc.tmp").write_text('{"format": "hexlab-checkpoint", "state": {"gen')
    assert read_state(out).generation == 5
    assert Run.open(out, generations=8).execute().generation == 8


def test_checkpoint_round_trip_is_exact(tmp_path):
    run = Run.create(tmp_path / "run", config=cfg(3), seed=1)
    state = run.execute()
    back = read_state(tmp_path / "run")
    np.testing.assert_array_equal(back.population, state.population)
    np.testing.assert_array_equal(back.best_lut, state.best_lut)
    assert back.fitness.tolist() == state.fitness.tolist()
    assert back.rng_states == state.rng_states and back.history == state.history


def test_errors(tmp_path):
    with pytest.raises(RunRecordError, match="not found"):
        Run.open(tmp_path / "missing")
    Run.create(tmp_path / "run", config=cfg(2), seed=1).execute()
    with pytest.raises(RunRecordError, match="already holds a run"):
        Run.create(tmp_path / "run", config=cfg(2), seed=1)
    (tmp_path / "run" / CHECKPOINT).write_text("{not json")
    with pytest.raises(RunRecordError, match="checkpoint .*not valid JSON"):
        Run.open(tmp_path / "run")
    with pytest.raises(InvalidInputError, match="valid strategies"):
        Run.create(tmp_path / "other", strategy="fastest")
    with pytest.raises(InvalidInputError, match="valid parameters"):
        Run.create(tmp_path / "other", strategy_params={"target_cm": 100})


def test_robot_geometry_mismatch_is_refused(tmp_path):
    import dataclasses

    from hexlab.robot import default_robot

    Run.create(tmp_path / "run", config=cfg(2), seed=1).execute()
    longer = dataclasses.replace(default_robot(), tibia_mm=default_robot().tibia_mm + 1)
    with pytest.raises(RunRecordError, match="geometry"):
        Run.open(tmp_path / "run", robot=longer)


def test_a_run_with_a_robot_object_keeps_a_copy_and_resumes_equal_to_straight(tmp_path):
    """The app's Robot page hands Run a robot object, not a file: the run keeps the geometry it needs."""
    import dataclasses

    from hexlab.robot import default_robot, load_robot

    short = dataclasses.replace(default_robot(), name="short tibia", tibia_mm=default_robot().tibia_mm - 20)
    straight = Run.create(tmp_path / "a", config=cfg(12), seed=4, robot=short).execute()
    Run.create(tmp_path / "b", config=cfg(6), seed=4, robot=short).execute()
    manifest = read_manifest(tmp_path / "b")
    assert manifest["robot"]["embedded"] is True and manifest["robot"]["file"] == "robot.toml"
    assert load_robot(tmp_path / "b" / "robot.toml").to_dict() == short.to_dict()
    assert f"--robot {tmp_path / 'b' / 'robot.toml'}" in manifest["reproduce"]
    resumed = Run.open(tmp_path / "b", generations=12).execute()  # no robot passed: the copy is used
    np.testing.assert_array_equal(resumed.population, straight.population)
    Run.create(tmp_path / "c", config=cfg(1), seed=4).execute()
    assert "embedded" not in read_manifest(tmp_path / "c")["robot"]

    (tmp_path / "b" / "robot.toml").write_text(
        (tmp_path / "b" / "robot.toml").read_text().replace("tibia_mm = ", "tibia_mm = 1"), encoding="utf-8")
    with pytest.raises(RunRecordError, match="geometry"):
        Run.open(tmp_path / "b", generations=14)


def test_registered_strategy_drives_a_run(tmp_path):
    @register_strategy("test_forward_run", replace=True)
    def forward(summary, *, scale_mm=1.0):
        """Forward progress per cycle."""
        return FitnessResult(total=summary.dy_mm / scale_mm, components={"dy_mm": summary.dy_mm})

    try:
        state = Run.create(tmp_path / "run", strategy="test_forward_run", config=cfg(5), seed=2).execute()
        assert read_manifest(tmp_path / "run")["strategy"]["name"] == "test_forward_run"
        report = score_report(__import__("hexlab.robot").robot.default_robot(), state.best_lut)
        assert report["test_forward_run"]["total"] == pytest.approx(state.best_fitness)
    finally:
        fitness._REGISTRY.pop("test_forward_run", None)


def test_strategy_does_not_change_initial_population(tmp_path):
    a = Run.create(tmp_path / "a", strategy="paper", config=cfg(0), seed=4).execute()
    b = Run.create(tmp_path / "b", strategy="distance", config=cfg(0), seed=4).execute()
    np.testing.assert_array_equal(a.population, b.population)


# ------------------------------------------------------------------ listing and archiving


def test_list_runs_newest_first_skipping_incomplete_folders(tmp_path):
    import os

    from hexlab.runs import MANIFEST, list_runs

    root = tmp_path / "runs"
    assert list_runs(root) == []  # no folder yet: nothing, not an error
    older, newer = root / "a-older", root / "b-newer"
    for folder in (older, newer):
        Run.create(folder, config=cfg(2), seed=1).execute()
    os.utime(older / CHECKPOINT, (1_000_000, 1_000_000))
    Run.create(root / "c-created", config=cfg(2), seed=1)  # manifest written, no generation saved yet
    (root / "d-half").mkdir()
    (root / "d-half" / MANIFEST).write_text('{"format": "hexlab-ru')  # being written
    (root / "e-other").mkdir()
    (root / "e-other" / MANIFEST).write_text('{"format": "something else"}')
    (root / "f-empty").mkdir()
    (root / "loose.txt").write_text("not a folder")
    assert list_runs(root) == [newer, older]
    assert list_runs(str(root)) == [newer, older]


def test_archive_run_holds_the_record_under_its_folder_name(tmp_path):
    import io
    import zipfile

    from hexlab.runs import archive_run

    out = tmp_path / "run"
    Run.create(out, config=cfg(3), seed=2).execute()
    (out / ".manifest.json.x1y2.tmp").write_text("{")  # an interrupted atomic write
    with zipfile.ZipFile(io.BytesIO(archive_run(out))) as zf:
        names = set(zf.namelist())
        assert {"run/manifest.json", "run/generations.jsonl", "run/checkpoint.json"} <= names
        assert "run/.lock" not in names
        assert any(n.startswith("run/best/gen_") for n in names)
        assert not any(n.endswith(".tmp") for n in names)
        assert json.loads(zf.read("run/manifest.json")) == read_manifest(out)
    with pytest.raises(RunRecordError, match="run folder not found"):
        archive_run(tmp_path / "missing")
