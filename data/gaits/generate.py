"""Regenerate the preset gaits in this folder: ``python data/gaits/generate.py``.

Every preset follows one rule per leg, differing only in when each leg lifts
(its *lift transition* ``t``, transition ``t`` going from position ``t+1`` to ``t+2``):

* transition ``t``: lift (hip +4 states = +18 deg) and swing forward 7 states (31.5 deg);
* transition ``t + 1``: put the foot down, pelvis held;
* the other 7 transitions: push back one state (4.5 deg) each, foot on the ground.

"Forward" is counter-clockwise for right legs and clockwise for left legs, so the
pelvis runs from +4 (front) to -3 (back) states about the zero state 10 on the right
and mirrored on the left. Knees stay at 0 deg.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hexlab.gait import ZERO_STATE, Gait, save_gait

STROKE, LIFT, FRONT = 7, 4, 4
SIDE = (1, 1, 1, -1, -1, -1)  # FR MR RR FL ML RL: sign of a forward pelvis swing
LIFT_TRANSITION = {
    # tripod: FR, RR, ML lift together; then MR, FL, RL
    "tripod": (0, 4, 0, 4, 0, 4),
    # ripple: three pairs (FR+ML, RR+FL, MR+RL), a third of a cycle apart
    "ripple": (0, 6, 3, 3, 0, 6),
    # wave: one leg at a time, alternating sides: RR, FL, MR, RL, FR, ML
    "wave": (4, 2, 0, 1, 5, 3),
}


def make(lift_transition) -> np.ndarray:
    states = np.full((18, 9), ZERO_STATE)
    for leg, t in enumerate(lift_transition):
        pelvis, lifted = FRONT, False  # at position t + 2 (0-based column t + 2): just landed
        for step in range(9):
            col = (t + 2 + step) % 9
            states[3 * leg, col] = ZERO_STATE + SIDE[leg] * pelvis
            states[3 * leg + 1, col] = ZERO_STATE + (LIFT if lifted else 0)
            transition = col  # from this column to the next
            if transition == t:
                pelvis, lifted = pelvis + STROKE, True
            elif transition == (t + 1) % 9:
                lifted = False
            else:
                pelvis -= 1
    return states


if __name__ == "__main__":
    here = Path(__file__).parent
    for name, lifts in LIFT_TRANSITION.items():
        save_gait(Gait(make(lifts), name=name), here / f"{name}.csv")
    save_gait(Gait.standing(), here / "stand.csv")
