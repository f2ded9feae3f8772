"""Regenerate the preset gaits in this folder: ``python data/gaits/generate.py [OUT_DIR]``.

The presets are the gait designer's joint-space stroke (:func:`hexlab.designer.sweep_gait`)
with its defaults, differing only in the pattern of when each leg lifts:

* lift transition ``t``: the hip rises 18 deg (4 states) and the pelvis swings forward
  31.5 deg (7 states);
* transition ``t + 1``: the foot goes down, pelvis held, at 18 deg (4 states) forward;
* the other 7 transitions (duty factor 7/9): the pelvis pushes back 4.5 deg (1 state) each.

"Forward" is counter-clockwise for right legs and clockwise for left legs, so the pelvis
runs from +4 (front) to -3 (back) states about the zero state 10 on the right and mirrored
on the left. Knees stay at 0 deg. ``tests/test_designer.py`` checks that running this
script reproduces the committed files byte for byte.
"""

from __future__ import annotations

import sys
from pathlib import Path

from hexlab.designer import PATTERNS, sweep_gait
from hexlab.gait import Gait, save_gait


def write_presets(folder: Path) -> list[Path]:
    """Write every preset CSV into ``folder``; returns the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    out = [save_gait(sweep_gait(name, name=name), folder / f"{name}.csv") for name in PATTERNS]
    out.append(save_gait(Gait.standing(), folder / "stand.csv"))
    return out


if __name__ == "__main__":
    write_presets(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent)
