"""docs/robot.md's model-versus-MuJoCo tables are the committed measurement (docs/robot/physics.csv), and it reproduces."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hexlab.docblocks import script


def _make():
    return script("docs/robot/make.py")


def test_the_csv_holds_every_gait_under_every_setting():
    make = _make()
    table = pd.read_csv(make.CSV)
    assert [g for g, _ in make.gaits()] == list(dict.fromkeys(table["gait"]))
    assert (table.groupby("gait")["setting"].apply(list) == [list(make.SETTINGS)] * table["gait"].nunique()).all()
    assert set(make.SWEPT) <= set(table["gait"])


@pytest.mark.parametrize("gait, setting", [("tripod", "default"), ("tripod", "stiff")])
def test_a_committed_row_is_measured_again(gait, setting):
    pytest.importorskip("mujoco")
    make = _make()
    row = pd.read_csv(make.CSV).set_index(["gait", "setting"]).loc[(gait, setting)]
    again = make.measure(gait, dict(make.gaits())[gait], setting)
    assert again["increments_per_cycle"] == row["increments_per_cycle"] and bool(again["physics_fell"]) == \
        bool(row["physics_fell"])
    for key in ("model_dy_mm", "physics_dy_mm", "physics_dx_mm", "physics_heading_change_deg"):
        np.testing.assert_allclose(again[key], row[key], rtol=1e-5, atol=1e-3, err_msg=key)  # the CSV keeps 6 digits
