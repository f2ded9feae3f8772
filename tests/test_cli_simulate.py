"""`hexlab simulate` run as a user runs it: output, JSON, and one-line errors."""

import json
import subprocess
import sys

import pytest

import hexlab


def hexlab_cli(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hexlab", *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def test_simulate_prints_the_per_cycle_summary():
    out = hexlab_cli("simulate", "preset:tripod", "--cycles", "3")
    assert out.returncode == 0, out.stderr
    assert "Rho = 78.76 mm" in out.stdout
    assert "steps per cycle (alpha)  6" in out.stdout
    assert "stance-foot slide        389.1 mm per cycle" in out.stdout  # docs/model.md's measurement
    assert "after 3 cycle(s)" in out.stdout and "y +236.3 mm" in out.stdout


def test_simulate_json_matches_the_library(tmp_path):
    gait = hexlab.Gait.random(__import__("numpy").random.default_rng(4), name="mine")
    path = hexlab.save_gait(gait, tmp_path / "mine.json")
    out = hexlab_cli("simulate", str(path), "--cycles", "4", "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    summary = hexlab.simulate(hexlab.default_robot(), gait, cycles=4).summary
    assert report["gait"] == "mine" and report["cycles"] == 4
    assert report["summary"]["rho_mm"] == pytest.approx(summary.rho_mm[0])
    assert report["summary"]["steps"] == summary.steps[0]
    assert report["summary"]["slide_mm"] == pytest.approx(summary.slide_mm[0])
    assert report["final_position_mm"] == pytest.approx(report["final_position_eq16_mm"], abs=1e-6)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["simulate", "nope.csv"], "gait file not found: nope.csv"),
        (["simulate", "preset:gallop"], "unknown preset gait 'gallop'"),
        (["simulate", "preset:tripod", "--cycles", "0"], "--cycles: expected a positive integer, got '0'"),
        (["simulate", "preset:tripod", "--robot", "missing.toml"], "robot file not found"),
        (["simulate"], "the following arguments are required: GAIT_FILE"),
        (["fly"], "unknown command 'fly'"),
    ],
)
def test_bad_arguments_are_one_line_errors(tmp_path, args, message):
    out = hexlab_cli(*args, cwd=tmp_path)
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    usage = "required" in message  # a missing argument: the usage first, then the one error line
    assert (len(lines) == 1) != (usage and lines[0].startswith("usage: hexlab simulate")), out.stderr
    assert lines[-1].startswith("hexlab: error:") and message in lines[-1], out.stderr
    assert "Traceback" not in out.stderr


def test_a_malformed_gait_file_names_row_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    rows = ["10," * 8 + "10"] * 18
    rows[4] = "10,20" + ",10" * 7
    path.write_text("\n".join(rows))
    out = hexlab_cli("simulate", str(path))
    assert out.returncode == 2
    assert "row 5 (MR_hip), column p2: state 20 is outside 0..19" in out.stderr
