"""The readings registry: contract, the gene-order operator, run records and the CLI as a user runs it."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hexlab.errors import InvalidInputError
from hexlab.evolution import GAConfig, two_point_crossover
from hexlab.fitness import get_strategy
from hexlab.readings import KINDS, PRESETS, READINGS, from_manifest, resolve, split_readings
from hexlab.runs import Run, apply_readings, make_evaluator, read_manifest, score_report
from hexlab.robot import default_robot

ROOT = Path(__file__).resolve().parents[1]
BUILTINS = ("distance", "target", "bounded", "paper")


# ------------------------------------------------------------------ the registry's contract


@pytest.mark.parametrize("name", list(READINGS))
def test_every_reading_is_documented_and_consumed_somewhere(name):
    r = READINGS[name]
    assert r.name == name and r.kind in KINDS
    assert r.quote.count('"') >= 2, "the paper's own words, quoted"
    assert r.where and r.meaning and r.why
    assert r.check(r.default) == r.default
    if r.kind == "fitness":
        having = [s for s in BUILTINS if name in get_strategy(s).defaults]
        assert having, f"{name} is a parameter of no built-in strategy"
        assert all(get_strategy(s).defaults[name] == r.default for s in having)
    elif r.kind == "ga":
        assert {f.name: f.default for f in dataclasses.fields(GAConfig)}[name] == r.default
    else:
        import inspect

        from hexlab.motion import evaluate_gaits

        # the model reading is a keyword of evaluate_gaits once the kernel has it; the default is its default
        params = inspect.signature(evaluate_gaits).parameters
        if name in params:
            assert params[name].default == r.default


def test_readings_are_in_docs_with_their_quotes():
    text = (ROOT / "docs" / "readings.md").read_text(encoding="utf-8")
    for r in READINGS.values():
        assert f"`{r.name}`" in text
        first = r.quote.split('"')[1]
        assert first in text, f"docs/readings.md lacks the paper's sentence for {r.name}: {first!r}"
    for doc in ("fitness.md", "model.md"):
        assert "readings.md" in (ROOT / "docs" / doc).read_text(encoding="utf-8")


def test_resolve_validates_and_names_what_is_wrong():
    assert resolve() == {n: r.default for n, r in READINGS.items()}
    assert resolve({"target_mm": 10000})["target_mm"] == 10000.0
    with pytest.raises(InvalidInputError, match="unknown reading.*'target_m'.*valid readings: target_mm"):
        resolve({"target_m": 1})
    with pytest.raises(InvalidInputError, match="'beta_unit' must be one of cm, mm, got 'in'"):
        resolve({"beta_unit": "in"})
    with pytest.raises(InvalidInputError, match="'target_mm' must be > 0"):
        resolve({"target_mm": 0})
    with pytest.raises(InvalidInputError, match="'distance_cap' must be true or false"):
        resolve({"distance_cap": 1})
    with pytest.raises(InvalidInputError, match="'min_steps' must be an integer"):
        resolve({"min_steps": 2.5})
    with pytest.raises(InvalidInputError, match="unknown readings preset 'nope'"):
        resolve(preset="nope")
    for name, preset in PRESETS.items():
        assert set(resolve(preset=name)) == set(READINGS)
        assert all(READINGS[k].default != v for k, v in preset.items()), f"{name} repeats a default"


def test_split_readings_and_strategy_params_agree():
    readings, others = split_readings({"target_mm": 10000, "heading_weight": 2.0, "gene_order": "position"})
    assert readings == {"target_mm": 10000, "gene_order": "position"} and others == {"heading_weight": 2.0}
    full, params, config = apply_readings("distance", {"target_mm": 10000, "heading_weight": 2.0},
                                          {"gene_order": "position"})
    assert full["target_mm"] == params["target_mm"] == 10000.0 and params["heading_weight"] == 2.0
    assert config.gene_order == full["gene_order"] == "position"
    with pytest.raises(InvalidInputError, match="'target_mm' given twice"):
        apply_readings("paper", {"target_mm": 1000}, {"target_mm": 10000})


# ------------------------------------------------------------------ what each fitness reading does


def _summary(**values):
    from hexlab.summary import CycleSummary

    base = dict(dx_mm=0.0, dy_mm=80.0, rho_mm=80.0, direction_deg=0.0, heading_change_deg=0.0,
                height_mean_mm=110.0, height_std_mm=5.0, steps=2.0, increments=40.0, unstable_fraction=0.0)
    base.update(values)
    extra = {f.name: 0.0 for f in dataclasses.fields(CycleSummary) if f.name not in base}
    return CycleSummary(**{k: np.array([float(v)]) for k, v in {**base, **extra}.items()})


def test_fitness_readings_change_the_score_as_documented():
    s = _summary()  # 80 mm/cycle straight ahead: 8 m after 100 cycles, 2 steps, 5 mm height std
    paper = get_strategy("paper")
    assert paper(s).components["target_f"][0] == pytest.approx(100 * (1 - 7000 / 1000))
    assert paper(s, target_mm=10000).components["target_f"][0] == pytest.approx(80.0)
    assert paper(s, target_clamp=True).components["target_f"][0] == 0.0
    assert paper(s).components["stability"][0] == pytest.approx(50 - 8 * 0.5)
    assert paper(s, beta_unit="mm").components["stability"][0] == pytest.approx(50 - 8 * 5)
    assert paper(s).components["efficiency"][0] == 50.0  # alpha = max(2, 6)
    assert paper(s, min_steps=0).components["efficiency"][0] == 70.0
    distance = get_strategy("distance")
    assert distance(s).total[0] == pytest.approx(100.0)
    assert distance(s, distance_cap=False).total[0] == pytest.approx(800.0)


# ------------------------------------------------------------------ the gene-order operator


@pytest.mark.parametrize("order", ["servo", "position"])
def test_crossover_segment_is_contiguous_in_its_gene_order(order):
    parents = np.stack([np.full((18, 9), i) for i in range(30)])  # parent i holds only i
    offspring, partner, a, b = two_point_crossover(parents, np.random.default_rng(7), 1.0, order)
    numbering = "C" if order == "servo" else "F"  # MATLAB linear indexing is column-major
    for i in range(30):
        taken = (offspring[i] == partner[i]).ravel(order=numbering)
        assert np.array_equal(np.flatnonzero(taken), np.arange(a[i], b[i]))


def test_gene_orders_draw_the_same_points_and_differ_in_layout():
    parents = np.stack([np.full((18, 9), i) for i in range(10)])
    servo = two_point_crossover(parents, np.random.default_rng(3), 1.0, "servo")
    position = two_point_crossover(parents, np.random.default_rng(3), 1.0, "position")
    for x, y in zip(servo[1:], position[1:]):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(servo[0], position[0])
    with pytest.raises(InvalidInputError, match="'gene_order' must be one of servo, position"):
        two_point_crossover(parents, np.random.default_rng(3), 1.0, "row")


# ------------------------------------------------------------------ run records


def test_run_record_stores_every_reading_and_resume_keeps_them(tmp_path):
    out = tmp_path / "r"
    run = Run.create(out, strategy="paper", strategy_params={"beta_unit": "mm"},
                     readings={"target_mm": 10000, "gene_order": "position"},
                     config=GAConfig(population_size=6, generations=2), seed=3)
    run.execute()
    m = read_manifest(out)
    assert m["readings"] == resolve({"target_mm": 10000, "gene_order": "position", "beta_unit": "mm"})
    assert m["config"]["gene_order"] == "position" and m["strategy"]["params"]["target_mm"] == 10000.0
    assert "--param gene_order=position" in m["reproduce"] and "--param beta_unit=mm" in m["reproduce"]
    Run.open(out, generations=3).execute()
    assert read_manifest(out)["readings"] == m["readings"]


def test_records_from_before_readings_read_as_their_defaults():
    old = {"strategy": {"name": "paper", "params": {"target_mm": 10000.0, "boundary_mm": 300.0}},
           "config": {"population_size": 100}}
    assert from_manifest(old) == resolve({"target_mm": 10000.0})


def test_evaluator_and_score_report_use_the_readings():
    robot = default_robot()
    lut = np.random.default_rng(0).integers(0, 20, (4, 18, 9))
    one = make_evaluator(robot, "paper")(lut)
    ten = make_evaluator(robot, "paper", readings={"target_mm": 10000})(lut)
    assert not np.allclose(one, ten)
    np.testing.assert_allclose(ten, make_evaluator(robot, "paper", {"target_mm": 10000})(lut))
    report = score_report(robot, lut[0], readings={"target_mm": 10000})
    assert report["paper"]["total"] == pytest.approx(ten[0])
    assert report["distance"]["params"]["target_mm"] == 10000.0


# ------------------------------------------------------------------ the CLI, as a user runs it


def _hexlab(*args, cwd):
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "hexlab", *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=300)


def test_cli_param_and_readings_reach_the_record(tmp_path):
    done = _hexlab("evolve", "--generations", "2", "--population", "6", "--seed", "1", "--quiet", "--out", "r",
                   "--param", "target_mm=10000", "--param", "gene_order=position", "--param", "beta_unit=mm",
                   cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    readings = read_manifest(tmp_path / "r")["readings"]
    assert (readings["target_mm"], readings["gene_order"], readings["beta_unit"]) == (10000.0, "position", "mm")
    bad = _hexlab("evolve", "--generations", "1", "--out", "s", "--param", "gene_order=rows", cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.strip().splitlines() == [
        "hexlab: error: reading 'gene_order' must be one of servo, position, got 'rows'"]
    assert "Traceback" not in bad.stderr


def test_cli_readings_lists_the_registry_and_score_takes_readings(tmp_path):
    listed = _hexlab("readings", "--json", cwd=tmp_path)
    assert listed.returncode == 0
    doc = json.loads(listed.stdout)
    assert list(doc["readings"]) == list(READINGS) and set(doc["presets"]) == set(PRESETS)
    one = json.loads(_hexlab("score", "preset:tripod", "--json", cwd=tmp_path).stdout)
    ten = json.loads(_hexlab("score", "preset:tripod", "--json", "--param", "target_mm=10000", cwd=tmp_path).stdout)
    assert one["strategies"]["paper"]["total"] < 0 < ten["strategies"]["paper"]["total"]
    for preset in PRESETS:
        done = _hexlab("score", "preset:tripod", "--readings", preset, cwd=tmp_path)
        assert done.returncode == 0, done.stderr


def test_cli_sweep_set_reading_axis_and_tables(tmp_path):
    done = _hexlab("sweep", "--strategies", "distance,paper", "--seeds", "1", "--generations", "1", "--workers", "1",
                   "--quiet", "--set", "beta_unit=cm,mm", "--set", "gene_order=position", "--out", "st", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    import pandas as pd

    runs = pd.read_parquet(tmp_path / "st" / "runs.parquet")
    # beta_unit is a parameter of paper only: distance is not run twice
    assert sorted(runs["run_id"]) == ["distance-seed001", "paper-beta_unit=cm-seed001", "paper-beta_unit=mm-seed001"]
    assert set(runs["reading_gene_order"]) == {"position"}
    assert runs.set_index("run_id").loc["paper-beta_unit=mm-seed001", "reading_beta_unit"] == "mm"
    bad = _hexlab("sweep", "--seeds", "1", "--generations", "1", "--out", "x", "--set", "motion_rule=wobbly",
                  cwd=tmp_path)
    assert bad.returncode == 2 and "reading 'motion_rule' must be one of paper, rigid" in bad.stderr


def test_cli_sweep_readings_preset_and_motion_rule_axis(tmp_path):
    done = _hexlab("sweep", "--strategies", "paper", "--seeds", "1", "--generations", "1", "--workers", "1", "--quiet",
                   "--readings", "paper-closest", "--set", "motion_rule=paper,rigid", "--set", "population_size=6",
                   "--out", "st", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    import pandas as pd

    runs = pd.read_parquet(tmp_path / "st" / "runs.parquet").set_index("run_id")
    assert list(runs.index) == ["paper-motion_rule=paper-seed001", "paper-motion_rule=rigid-seed001"]
    for name, value in PRESETS["paper-closest"].items():
        if name != "motion_rule":  # the axis sets it in each run, over the preset
            assert set(runs[f"reading_{name}"]) == {value}, name
    assert runs.loc["paper-motion_rule=rigid-seed001", "reading_motion_rule"] == "rigid"
    assert runs.loc["paper-motion_rule=paper-seed001", "reading_motion_rule"] == "paper"
    m = read_manifest(tmp_path / "st" / "runs" / "paper-motion_rule=rigid-seed001")
    assert m["readings"] == resolve({**PRESETS["paper-closest"], "motion_rule": "rigid"})
