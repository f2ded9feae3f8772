"""`hexlab design` and `hexlab sweep --robot`, run as a user runs them (a subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import hexlab as hx
from hexlab.designer import design_gait

ROOT = Path(__file__).resolve().parent.parent


def hexlab(*args, check=True):
    proc = subprocess.run([sys.executable, "-m", "hexlab", *map(str, args)], capture_output=True, text=True, timeout=300)
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}: {proc.stderr}")
    return proc


def one_line_error(proc):
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexlab: error:"), proc.stderr
    return lines[0]


def test_design_writes_the_gait_the_api_designs(tmp_path):
    out = tmp_path / "g.csv"
    proc = hexlab("design", "--pattern", "tripod", "--stride", "50", "--direction", "30", "--turn", "-10", "--out", out)
    assert proc.stdout.startswith(f"wrote {out}")
    assert "the 4.5 deg grid moves a foot by up to" in proc.stdout
    want = design_gait(hx.default_robot(), stride_mm=50.0, direction_deg=30.0, turn_deg=-10.0).gait
    assert hx.load_gait(out) == want


def test_design_json_reports_asked_and_model_motion(tmp_path):
    doc = json.loads(hexlab("design", "--pattern", "0,6,3,3,0,6", "--duty", "0.667", "--json").stdout)
    assert doc["design"]["pattern"] == [0, 6, 3, 3, 0, 6]  # ripple, spelled out
    assert set(doc["intended"]) == {"rho_mm", "direction_deg", "heading_change_deg"}
    assert doc["model"]["unstable_fraction"] == 0.0 and len(doc["states"]) == 18
    assert abs(doc["model"]["direction_deg"]) < 15.0


def test_design_without_out_prints_csv():
    text = hexlab("design").stdout
    assert hx.parse_gait(text, fmt="csv") == design_gait(hx.default_robot()).gait


@pytest.mark.parametrize("args, needle", [
    (["--stride", "300"], "position 1: leg"),
    (["--pattern", "gallop"], "unknown gait pattern 'gallop'"),
    (["--pattern", "0,1,x"], "six integers 0..8"),
    (["--duty", "0.95"], "duty_factor"),
    (["--stance", "450"], "beyond femur + tibia"),
    (["--out", "g.txt"], "must end in .csv or .json"),
])
def test_design_bad_input_gives_one_line(args, needle, tmp_path):
    args = [a if a != "g.txt" else str(tmp_path / a) for a in args]
    assert needle in one_line_error(hexlab("design", *args, check=False))


def test_sweep_runs_every_run_on_the_given_robot(tmp_path):
    text = (ROOT / "data" / "robots" / "ch3r.toml").read_text().replace("femur_mm = 57.0", "femur_mm = 60.0")
    robot_file = tmp_path / "long_femur.toml"
    robot_file.write_text(text)
    study = tmp_path / "study"
    hexlab("sweep", "--strategies", "paper", "--seeds", "1-2", "--generations", "1", "--set", "population_size=8",
           "--workers", "1", "--quiet", "--robot", robot_file, "--out", study)
    assert json.loads((study / "study.json").read_text())["robot_file"] == str(robot_file)
    for run in sorted((study / "runs").iterdir()):
        manifest = json.loads((run / "manifest.json").read_text())
        assert manifest["robot"]["file"] == str(robot_file)
        assert manifest["robot"]["geometry"]["leg"]["femur_mm"] == 60.0
    # the same study on another robot is refused rather than mixed
    line = one_line_error(hexlab("sweep", "--strategies", "paper", "--seeds", "1-2", "--generations", "1", "--set",
                                 "population_size=8", "--workers", "1", "--quiet", "--out", study, check=False))
    assert "robot file" in line


def test_sweep_with_a_bad_robot_file_fails_before_any_run(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "data" / "robots" / "ch3r.toml").read_text().replace("tibia_mm = 141.0", "tibia_mm = -1"))
    line = one_line_error(hexlab("sweep", "--seeds", "1", "--robot", bad, "--out", tmp_path / "s", check=False))
    assert "tibia_mm must be > 0" in line and not (tmp_path / "s").exists()
