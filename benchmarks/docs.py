"""The README's and docs' figures of the committed benchmark results (hexlab.docblocks renderers).

Each function takes the result files its block names (``benchmarks/results/*.json``) and
returns the block's Markdown; ``python -m hexlab.docblocks`` re-renders them.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path


def _load(path: Path) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def speed(idle: Path, evolve: Path) -> str:
    """The README's Speed paragraph: the GA in process, ``hexlab evolve`` end to end, the model's throughput."""
    r = _load(idle)["results"]
    runs = len(_load(idle)["runs"])
    end = _load(evolve)["end_to_end_s"]["today"]
    return (f"The paper's MATLAB evolution took 39 hours. hexlab runs {r['ga_generations']} generations of the same GA "
            f"in about {round(r['ga_run_seconds_median']):.0f} s on 2 cores (median {r['ga_run_seconds_median']:.1f} s), "
            f"and `hexlab evolve --generations 700` takes {statistics.median(end):.1f} s from process start to exit "
            f"(median of {len(end)}): {r['static_poses_per_s'] / 1e6:.1f} million static poses/s and "
            f"{round(r['gait_evaluations_per_s_pop100'], -2):,.0f} full gait evaluations/s, about "
            f"{round(r['static_speedup'], -2):,.0f}x and {round(r['gait_speedup'], -2):,.0f}x a per-pose reference "
            f"timed in the same runs (`{Path(idle).relative_to(Path(idle).parents[2]).as_posix()}`: each figure the "
            f"best of {runs} runs of `benchmarks/bench_model.py`; `{Path(evolve).name}`, made by `bench_evolve.py`; "
            f"more in [docs/benchmarks.md](docs/benchmarks.md), with what the model's C-library trigonometry and "
            f"start-up leave for faster goals).")


def model_difference(numerics: Path) -> str:
    """The largest difference between machines in the model's mm and degree outputs, inline (``9.1e-13``)."""
    counts = (".steps", ".increments", ".unstable_fraction")
    worst = max((r["max_abs"] for v in _load(numerics)["variants"].values() for k, r in v["outputs"].items()
                 if "max_abs" in r and k.startswith(("static.", "walk_")) and not k.endswith(counts)), default=0.0)
    return f"{worst:.1e}"
