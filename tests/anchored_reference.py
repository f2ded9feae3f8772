"""The anchored motion rule, slow and obviously correct: the oracle of ``motion_rule="anchored"``.

A supporting foot is anchored in the world where it touched down. At every increment
the body pose is the 2-D rigid transform that best keeps the anchored feet on their
anchors (least squares over the anchors, :func:`reference.rigid_fit`); a foot that lifts
loses its anchor, a foot that touches down is anchored where the new pose puts it. With
fewer than two anchored feet the pose cannot be fitted and the body stays. The slip is
how far the supporting feet move on the ground (their world positions), as the other
rules' slide. Plain numpy, one pose at a time, on :func:`reference.static_pose`.
"""

from __future__ import annotations

import math

import numpy as np

from reference import _rot, _wrap, increments, rigid_fit, static_pose


def poses(states: np.ndarray, start: np.ndarray, cycles: int) -> tuple[list[np.ndarray], int, int]:
    """Every pose of the lead-in and ``cycles`` cycles; the lead-in's length and a cycle's."""
    one, lead = increments(np.asarray(states), start)
    per_cycle = len(one) - 1 - lead
    out = list(one)
    for _ in range(cycles - 1):
        out += one[lead + 1:]
    return out, lead, per_cycle


def walk(robot, states: np.ndarray, cycles: int = 1) -> dict:
    """The anchored walk: ``track`` ``(T, 3)`` (x, y, psi) of every pose, ``slip`` ``(T,)`` per increment,
    ``lead`` and ``per_cycle`` (increments), and ``support`` ``(T, 6)``."""
    start = np.full(18, robot.zero_state)
    seq, lead, per_cycle = poses(states, start, cycles)
    statics = [static_pose(robot, robot.states_to_angles(s)) for s in seq]
    x, y, psi = 0.0, 0.0, 0.0
    anchors = {i: statics[0]["points"][i, 3, :2].copy() for i in range(6) if statics[0]["support"][i]}
    track, slips = [(x, y, psi)], [0.0]
    for prev, cur in zip(statics[:-1], statics[1:]):
        feet = cur["points"][:, 3, :2]
        held = [i for i in sorted(anchors) if cur["support"][i]]
        before = {i: _rot(psi) @ prev["points"][i, 3, :2] + (x, y) for i in range(6) if prev["support"][i]}
        if len(held) >= 2:
            psi, t = rigid_fit(np.array([anchors[i] for i in held]), np.array([feet[i] for i in held]))
            x, y = t
        anchors = {i: a for i, a in anchors.items() if cur["support"][i]}
        for i in range(6):
            if cur["support"][i] and i not in anchors:
                anchors[i] = _rot(psi) @ feet[i] + (x, y)
        after = {i: _rot(psi) @ feet[i] + (x, y) for i in range(6) if cur["support"][i]}
        slips.append(sum(float(np.linalg.norm(after[i] - before[i])) for i in after if i in before))
        track.append((x, y, psi))
    return {"track": np.array(track), "slip": np.array(slips), "lead": lead, "per_cycle": per_cycle,
            "support": np.array([s["support"] for s in statics]),
            "height": np.array([s["height_mm"] for s in statics])}


def cycle(w: dict, n: int = 0) -> dict:
    """Cycle ``n`` (from 0) of a walk, in the frame of its start: displacement, turn and slip."""
    a = w["lead"] + n * w["per_cycle"]
    b = a + w["per_cycle"]
    x0, y0, psi0 = w["track"][a]
    x1, y1, psi1 = w["track"][b]
    c, s = math.cos(psi0), math.sin(psi0)
    dx, dy = c * (x1 - x0) + s * (y1 - y0), -s * (x1 - x0) + c * (y1 - y0)
    return {"dx_mm": dx, "dy_mm": dy, "rho_mm": math.hypot(dx, dy), "heading_change_deg": math.degrees(_wrap(psi1 - psi0)),
            "slip_mm": float(w["slip"][a + 1:b + 1].sum())}
