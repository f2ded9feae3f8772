"""The reality-gap study's script (docs/reality-gap/make.py): one short cell, and the goal's rule."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent


def _make():
    spec = importlib.util.spec_from_file_location("reality_gap_make", ROOT / "docs" / "reality-gap" / "make.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cell(**values):
    base = {"fell": False, "ratio": 1.0, "direction_error_deg": 0.0, "physics_mm_per_cycle": 100.0,
            "mujoco_evaluations": 0}
    return {**base, **values}


def test_the_goal_is_every_part_at_its_threshold():
    make = _make()
    cells = pd.DataFrame([_cell(), _cell(fell=True), _cell(ratio=0.79), _cell(ratio=1.25), _cell(ratio=1.26),
                          _cell(direction_error_deg=10.0), _cell(direction_error_deg=10.1),
                          _cell(physics_mm_per_cycle=29.0), _cell(mujoco_evaluations=201), _cell(ratio=math.nan)])
    goal = make.meets(cells, tripod_mm_per_cycle=60.0)["goal"].tolist()
    assert goal == [True, False, False, True, False, True, False, False, False, False]
    # the thresholds scaled: x0.5 narrows the ratio band in log terms and halves the direction and speed bounds
    half = make.meets(pd.DataFrame([_cell(ratio=1.11), _cell(ratio=1.2), _cell(direction_error_deg=6.0)]), 60.0, 0.5)
    assert half["distance ratio"].tolist() == [True, False, True] and half["direction"].tolist() == [True, True, False]


def test_one_short_cell_is_measured_in_the_model_and_mujoco(tmp_path):
    pytest.importorskip("mujoco")
    make = _make()
    row = make.run_cell("envelope", "paper", 1, tmp_path, {"generations": 1, "population_size": 6})
    assert row["method"] == "envelope" and row["mujoco_evaluations"] == 0 and row["motion_rule"] == "paper"
    assert row["physics_mm"] >= 0 and (math.isnan(row["ratio"]) or row["ratio"] >= 0)
    assert "--transfer envelope" in row["reproduce"] and row["evaluations"] == 12
    states = np.asarray(__import__("json").loads(row["best_states"]))
    assert states.shape == (18, 9)
