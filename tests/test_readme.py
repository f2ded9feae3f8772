"""The README's promises: two command lines, the second one is what CI runs, the example runs."""

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def quick_start() -> list[str]:
    block = re.search(r"```bash\n(.*?)```", README, re.S).group(1)
    return [line for line in block.splitlines() if line.strip()]


def test_quick_start_is_exactly_two_command_lines_and_ci_runs_the_second():
    lines = quick_start()
    assert len(lines) == 2
    assert "hexlab app" in lines[0] and "pytest" in lines[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert lines[1] in ci.splitlines()


def test_the_python_example_runs():
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["sim"].summary.steps[0] == 6
    assert scope["fitness"].shape == (100,) and np.all(np.isfinite(scope["fitness"]))


def test_the_speed_figures_are_the_committed_benchmark():
    """README's Speed paragraph quotes benchmarks/results/idle.json, rounded as written."""
    import json

    r = json.loads((ROOT / "benchmarks" / "results" / "idle.json").read_text())["results"]
    speed = README[README.index("## Speed"):README.index("## Layout")]
    text = " ".join(speed.split())
    assert f"median {r['ga_run_seconds_median']:.1f} s" in text
    assert f"{r['static_poses_per_s'] / 1e6:.1f} million static poses/s" in text
    assert f"{round(r['gait_evaluations_per_s_pop100'], -2):,.0f} full gait evaluations/s" in text
    assert f"about {round(r['static_speedup'], -2):,.0f}x and {round(r['gait_speedup'], -2):,.0f}x" in text
    evolve = json.loads((ROOT / "benchmarks" / "results" / "evolve_vs_8fe5165.json").read_text())
    assert f"takes {np.median(evolve['end_to_end_s']['today']):.1f} s from process start to exit (median of 5)" in text
    assert len(evolve["end_to_end_s"]["today"]) == 5 and evolve["records_differ"] == []
    today = evolve["end_to_end_s"]["today"]
    evolution = " ".join((ROOT / "docs" / "evolution.md").read_text().split())
    assert f"median of 5 (`benchmarks/results/evolve_vs_8fe5165.json`) | {np.median(today):.2f} s (best {min(today):.2f} s)" \
        in evolution
