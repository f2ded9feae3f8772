"""`hexlab illuminate`, `hexlab show` of a map and `hexlab adapt`, run as a user runs them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

import hexlab
from hexlab.illumination_record import read_illumination

ROOT = Path(__file__).resolve().parent.parent


def hexlab_cli(*args, cwd):
    env = {**os.environ, "NUMBA_CACHE_DIR": os.environ.get("NUMBA_CACHE_DIR", str(ROOT / ".numba_cache"))}
    return subprocess.run([sys.executable, "-m", "hexlab", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, env=env, timeout=600)


def test_illuminate_show_adapt(tmp_path):
    r = hexlab_cli("illuminate", "--descriptor", "duty", "--cvt-cells", "40", "--evaluations", "600",
                   "--batch-size", "200", "--seed", "5", "--out", "m", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "600 evaluations" in r.stdout and "illuminate" in r.stderr  # the summary, and the progress bar
    manifest = read_illumination(tmp_path / "m")  # the manifest, and the progress of its checkpoint
    assert manifest["status"] == "finished" and manifest["seed"] == 5

    # the reproduce command repeats the map byte for byte
    cmd = manifest["reproduce"].split()[1:]
    cmd[cmd.index("--out") + 1] = "again"
    assert hexlab_cli(*cmd, "--quiet", cwd=tmp_path).returncode == 0
    assert (tmp_path / "m" / "archive.npz").read_bytes() == (tmp_path / "again" / "archive.npz").read_bytes()

    r = hexlab_cli("show", "m", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert info["descriptor"]["name"] == "duty" and info["evaluations"] == 600
    best = np.array(info["best_elite"]["states"])
    score = hexlab.get_strategy("paper")(hexlab.evaluate_gaits(hexlab.default_robot(), best[None])).total[0]
    assert score == info["best_elite"]["objective"]
    text = hexlab_cli("show", "m", cwd=tmp_path).stdout
    assert "best elite: quality" in text and "FR_pelvis" in text

    r = hexlab_cli("adapt", "m", "--damage", "leg_removed:FR", "--out", "fixed.json", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["best_observed"] >= report["first_observed"]
    gait = hexlab.load_gait(tmp_path / "fixed.json")
    assert gait.states.tolist() == report["best_states"]

    try:
        import mujoco  # noqa: F401
    except ImportError:
        return
    r = hexlab_cli("adapt", "m", "--damage", "stuck:FL_hip:0", "--trials", "physics", "--physics-cycles", "1",
                   "--max-trials", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "trial  1:" in r.stdout and "in MuJoCo (1 cycle each)" in r.stdout


def test_resume_and_errors(tmp_path):
    assert hexlab_cli("illuminate", "--evaluations", "200", "--seed", "1", "--out", "m", "--quiet",
                      cwd=tmp_path).returncode == 0
    r = hexlab_cli("illuminate", "--resume", "m", "--evaluations", "300", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert read_illumination(tmp_path / "m")["evaluations"] == 300
    for args, message in [
        (("illuminate", "--evaluations", "200", "--seed", "1", "--out", "m"), "already holds a map"),
        (("illuminate", "--descriptor", "speed", "--out", "x"), "unknown descriptor 'speed'"),
        (("illuminate", "--quality", "fast", "--out", "x"), "unknown quality 'fast'"),
        (("illuminate", "--evaluations", "0", "--out", "x"), "expected a positive integer"),
        (("illuminate",), "give --out MAP_DIR"),
        (("adapt", "m", "--damage", "leg_removed:XX"), "unknown leg 'XX'"),
        (("adapt", "m", "--damage", "intact"), "names no damage"),
        (("adapt", "nowhere", "--damage", "leg_removed:FR"), "illumination folder not found"),
    ]:
        r = hexlab_cli(*args, cwd=tmp_path)
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.startswith("hexlab: error:") and message in r.stderr, (args, r.stderr)
        assert "Traceback" not in r.stderr
