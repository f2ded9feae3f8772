"""The README's and docs/benchmarks.md's figures of the committed benchmark results (hexlab.docblocks renderers).

Each function takes the result files its block names (``benchmarks/results/*.json``) and
returns the block's Markdown; ``python -m hexlab.docblocks`` re-renders them.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path


def _load(path: Path) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))


#: Issue 24's goals, on 2 cores: (figure, unit, goal, higher is better).
GOALS = {
    "evaluations_per_s_pop100": ("gait evaluations/s, population 100", "/s", 40_000, True),
    "static_poses_per_s": ("static poses/s through `hexlab.static_pose`, batch of 200,000", "/s", 4_000_000, True),
    "evolve_700_s": ("`hexlab evolve --generations 700`, start to exit (median)", "s", 3.0, False),
    "one_static_pose_us_median": ("one `static_pose` with 2 busy processes (median of 300)", "µs", 100.0, False),
}


def _figures(model: Path, evolve: Path, busy: Path) -> dict[str, tuple[float, float]]:
    """figure -> (model version 1, model version 2)."""
    m, e, b = _load(model)["results"], _load(evolve), _load(busy)["results"]
    out = {key: (m[f"baseline_{key}"], m[f"today_{key}"]) for key in ("evaluations_per_s_pop100", "static_poses_per_s")}
    times = e["end_to_end_s"]
    out["evolve_700_s"] = (statistics.median(times["baseline"]), statistics.median(times["today"]))
    out["one_static_pose_us_median"] = (b["baseline_one_static_pose_us_median"], b["today_one_static_pose_us_median"])
    return out


def _fmt(value: float, unit: str) -> str:
    if unit == "/s":
        return f"{value / 1e6:.2f} M" if value >= 1e6 else f"{value:,.0f}"
    return f"{value:.2f}" if unit == "s" else f"{value:.1f}"


def goals_table(model: Path, evolve: Path, busy: Path) -> str:
    """Issue 24's goals against both model versions, measured in the same runs, with the load they ran under."""
    figures = _figures(model, evolve, busy)
    lines = ["| figure | goal | model version 1 (`9db7ad3`) | model version 2 | ratio | goal met |",
             "|---|---|---|---|---|---|"]
    for key, (label, unit, goal, higher) in GOALS.items():
        old, new = figures[key]
        ratio = new / old if higher else old / new
        met = new >= goal if higher else new <= goal
        lines.append(f"| {label} | {'≥' if higher else '≤'} {_fmt(goal, unit)}{unit if unit == '/s' else ' ' + unit} | "
                     f"{_fmt(old, unit)} | {_fmt(new, unit)} | {ratio:.2f}x | {'yes' if met else 'no'} |")
    loads = (_load(model)["uptime"][0], _load(evolve)["load_average_end"][0], _load(busy)["uptime"][0])
    lines += ["", f"Load averages (1 min) at the end of the three runs: {loads[0]:.2f}, {loads[1]:.2f} and "
              f"{loads[2]:.2f} (they lag: the runs had the machine to themselves, see above). Ratio: model version 2 "
              f"over version 1, time ratios inverted, so above 1 is faster."]
    return "\n".join(lines)


def _figure(key: str, model: Path, evolve: Path, busy: Path) -> str:
    """One model-version-2 figure for a sentence (``key`` as in :data:`GOALS`)."""
    return _fmt(_figures(model, evolve, busy)[key][1], GOALS[key][1])


def evolve_seconds(model: Path, evolve: Path, busy: Path) -> str:
    return _figure("evolve_700_s", model, evolve, busy)


def evaluations(model: Path, evolve: Path, busy: Path) -> str:
    return _figure("evaluations_per_s_pop100", model, evolve, busy)


def static_poses(model: Path, evolve: Path, busy: Path) -> str:
    return _figure("static_poses_per_s", model, evolve, busy)


def speed(model: Path, evolve: Path, busy: Path) -> str:
    """The README's Speed paragraph, from the same-run results of model version 2 against version 1."""
    figures = _figures(model, evolve, busy)
    runs = len(_load(evolve)["end_to_end_s"]["today"])
    return (f"The paper's MATLAB evolution took 39 hours. `hexlab evolve --generations 700` takes "
            f"{figures['evolve_700_s'][1]:.2f} s from process start to exit on 2 cores (median of {runs}), and the "
            f"model evaluates {figures['evaluations_per_s_pop100'][1]:,.0f} full gaits/s at population 100 and "
            f"{figures['static_poses_per_s'][1] / 1e6:.2f} million static poses/s (`benchmarks/results/"
            f"{Path(model).name}` and `{Path(evolve).name}`, each measured beside model version 1 in the same run; "
            f"the goals and the load they ran under are in [docs/benchmarks.md](docs/benchmarks.md)).")


def end_to_end(evolve: Path) -> str:
    """docs/evolution.md's figure: today's ``hexlab evolve --generations 700``, median and best of the runs."""
    times = _load(evolve)["end_to_end_s"]["today"]
    return f"{statistics.median(times):.2f} s (best {min(times):.2f} s, {len(times)} runs)"
