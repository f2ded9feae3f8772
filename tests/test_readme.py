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
    """README's Speed paragraph and docs/evolution.md quote the model-version-2 benchmark files, as measured."""
    import json

    load = lambda name: json.loads((ROOT / "benchmarks" / "results" / name).read_text())  # noqa: E731
    model, evolve = load("v2_vs_9db7ad3.json")["results"], load("v2_evolve_vs_9db7ad3.json")
    text = " ".join(README[README.index("## Speed"):README.index("## Layout")].split())
    today = evolve["end_to_end_s"]["today"]
    assert len(today) == 5 and f"takes {np.median(today):.2f} s from process start to exit on 2 cores" in text
    assert f"{model['today_evaluations_per_s_pop100']:,.0f} full gaits/s" in text
    assert f"{model['today_static_poses_per_s'] / 1e6:.2f} million static poses/s" in text
    evolution = " ".join((ROOT / "docs" / "evolution.md").read_text().split())
    assert f"{np.median(today):.2f} s (best {min(today):.2f} s, 5 runs)" in evolution
