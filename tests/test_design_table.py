"""docs/designer.md's designed-vs-evolved table is the committed measurement, and it is reproducible."""

import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "designer"


def test_the_table_script_reproduces_the_committed_table(tmp_path):
    out = tmp_path / "table.csv"
    subprocess.run([sys.executable, str(DOCS / "make_table.py"), str(out)], check=True, capture_output=True)
    assert out.read_bytes() == (DOCS / "table.csv").read_bytes()
    for name in ("table.md", "accuracy.csv", "accuracy.md", "readings.csv", "readings.md"):
        assert (tmp_path / name).read_text() == (DOCS / name).read_text(), name


def test_docs_show_the_committed_table_and_its_claims():
    text = (ROOT / "docs" / "designer.md").read_text()
    for name in ("table.md", "accuracy.md", "readings.md"):
        assert (DOCS / name).read_text() in text, name
    readings = pd.read_csv(DOCS / "readings.csv").set_index("reading")
    # "the ripple sweep keeps its 91.3 under paper in every reading shown"
    assert (readings["paper_best_designed"] == 91.3).all()
    assert (readings["paper_best_designed_gait"] == "ripple sweep 4.5°").all()
    # "the evolved gaits lose most under beta_unit = mm and the rigid motion rule"
    assert readings.loc["beta_unit", "paper_evolved_median"] < 60
    assert (readings.loc["motion_rule", [f"{s}_evolved_median" for s in ("distance", "target", "bounded", "paper")]]
            < 47.0).all()
    accuracy = pd.read_csv(DOCS / "accuracy.csv").set_index(["pattern", "duty_factor"])
    # "the 4/9 tripod walks within 6 degrees of the asked direction and 3 degrees of the asked turn, on 6 steps"
    best = accuracy.loc[("tripod", "4/9")]
    assert best["direction_error_max_deg"] <= 6.0 and best["turn_error_max_deg"] <= 3.0 and best["steps_median"] == 6
    # "at the presets' 7/9 (lift and swing in one transition) the designs fall apart"
    assert accuracy.loc[("tripod", "7/9"), "direction_error_median_deg"] > 20.0
    table = pd.read_csv(DOCS / "table.csv").set_index("gait")
    # "the presets walk straight at 78.8 mm per cycle and score below zero under target, bounded and paper"
    assert round(table.loc["preset tripod", "rho_mm"], 1) == 78.8
    assert (table.loc[["preset tripod", "preset ripple", "preset wave"],
                      ["fitness_target", "fitness_bounded", "fitness_paper"]] < 0).all().all()
    # "a one-state ripple sweep, aimed at 1 m in 100 cycles, beats the evolved median under paper"
    assert table.loc["ripple sweep 4.5°", "fitness_paper"] > table.loc["evolved under paper", "fitness_paper"]
    # "but not the evolved median under target or bounded"
    for name in ("target", "bounded"):
        assert table.loc["ripple sweep 4.5°", f"fitness_{name}"] < table.loc[f"evolved under {name}", f"fitness_{name}"]
    # "the grid defeats small Cartesian strides: 5 mm asked, 2.8 mm and 30 degrees off course"
    assert table.loc["designed tripod 5 mm", "rho_mm"] < 5.0 and table.loc["designed tripod 5 mm", "direction_deg"] > 20
