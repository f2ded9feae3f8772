"""A slow, obviously-correct reference implementation of the static and dynamic model.

It follows the paper step by step, one pose at a time, with plain numpy and
scipy's rotations, sharing no code with hexlab's compiled kernels except the
robot geometry. The tests check the fast batched path against it on random
inputs; benchmarks/bench_model.py measures the speed-up over it.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.spatial.transform import Rotation

TOL = 1e-6


def leg_points(robot, angles_deg: np.ndarray) -> np.ndarray:
    """(6, 3) deg -> (6, 4, 3) mm body-frame points, eqs. 1-2 written out."""
    angles = np.deg2rad(np.asarray(angles_deg, dtype=float).reshape(6, 3))
    out = np.zeros((6, 4, 3))
    for leg in range(6):
        delta = math.radians(90.0 + robot.leg_mount_deg[leg])
        gamma, hip, knee = angles[leg]
        a = delta + math.radians(robot.pelvis_zero_deg) + gamma
        e1 = math.radians(robot.hip_zero_deg) + hip
        e2 = e1 + math.radians(robot.knee_zero_deg) + knee
        pelvis = np.array([robot.radius_mm * math.cos(delta), robot.radius_mm * math.sin(delta), 0.0])
        hip_p = pelvis + robot.coxa_mm * np.array([math.cos(a), math.sin(a), 0.0])
        knee_p = hip_p + robot.femur_mm * np.array([math.cos(e1) * math.cos(a), math.cos(e1) * math.sin(a), math.sin(e1)])
        foot = knee_p + robot.tibia_mm * np.array([math.cos(e2) * math.cos(a), math.cos(e2) * math.sin(a), math.sin(e2)])
        out[leg] = [pelvis, hip_p, knee_p, foot]
    return out


def _barycentric(p, a, b, c):
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = v0 @ v0, v0 @ v1, v1 @ v1
    d20, d21 = v2 @ v0, v2 @ v1
    den = d00 * d11 - d01 * d01
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    return 1.0 - v - w, v, w


def static_pose(robot, angles_deg):
    """The static model for one pose: returns a dict of plain values."""
    body = leg_points(robot, angles_deg)
    feet = body[:, 3]
    candidates = []
    for tri in itertools.combinations(range(6), 3):
        a, b, c = feet[list(tri)]
        n = np.cross(b - a, c - a)
        if np.linalg.norm(n) < 1e-9:
            continue
        n = n / np.linalg.norm(n)
        if n[2] < 0:
            n = -n
        if n[2] < 1e-9:
            continue
        others = [m for m in range(6) if m not in tri]
        if any((feet[m] - a) @ n < -TOL for m in others):
            continue  # some foot would be under the ground
        p = (a @ n) * n  # the centre projected along n onto the plane
        depth = min(_barycentric(p, a, b, c))
        zsum = a[2] + b[2] + c[2]
        candidates.append((tri, n, depth, zsum))
    stable = [cand for cand in candidates if cand[2] >= -1e-9]
    if stable:
        best = min(stable, key=lambda cand: (round(cand[3] / 1e-6), round(-cand[2] / 1e-12), -round(sum(feet[list(cand[0]), 1]) / 1e-6), cand[0]))
        ok = True
    else:
        best = max(candidates, key=lambda cand: cand[2])
        ok = False
    tri, n, _, _ = best
    h = -(feet[tri[0]] @ n)
    angle = math.acos(min(1.0, n[2]))
    if angle > 0:
        axis = np.cross(n, [0.0, 0.0, 1.0])
        rot = Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()
    else:
        rot = np.eye(3)
    ground = body @ rot.T + np.array([0.0, 0.0, h])
    support = np.abs(ground[:, 3, 2]) <= TOL
    return {
        "body": body,
        "points": ground,
        "support": support,
        "triangle": tri,
        "normal": n,
        "tilt_deg": math.degrees(angle),
        "height_mm": robot.base_height_mm + h,
        "stable": ok,
    }


def increments(states: np.ndarray, start: np.ndarray):
    """Every pose of the lead-in and one cycle, as (18,) state arrays, and the lead-in length."""
    cur = start.copy()
    poses = [cur.copy()]
    lead = None
    for seg, col in enumerate([0, 1, 2, 3, 4, 5, 6, 7, 8, 0]):
        target = states[:, col]
        while np.any(cur != target):
            cur = cur + np.sign(target - cur)
            poses.append(cur.copy())
        if seg == 0:
            lead = len(poses) - 1
    return poses, lead


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _rot(angle):
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


def rigid_fit(a: np.ndarray, b: np.ndarray) -> tuple[float, np.ndarray]:
    """Least-squares rigid motion ``(angle, t)`` with ``R(angle) b + t ~ a`` for ``(n, 2)`` points.

    Kabsch/Umeyama without scale, by the SVD of the cross-covariance, with the
    reflection excluded; checked in the tests against a brute-force search.
    """
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    r = u @ np.diag([1.0, d]) @ vt
    return math.atan2(r[1, 0], r[0, 0]), ca - r @ cb


def cycle_summary(robot, states: np.ndarray, motion_rule: str = "paper") -> dict:
    """The dynamic model over the lead-in and one cycle, as the paper's steps 1-6.

    ``motion_rule`` ``"paper"``: the turn is the mean of the feet's angle changes
    (eqs. 13-15); ``"rigid"``: the turn of the least-squares rigid fit of the feet.
    Slide is measured on the feet's world positions, walked explicitly.
    """
    start = np.full(18, robot.zero_state)
    poses, lead = increments(np.asarray(states), start)
    statics = [static_pose(robot, robot.states_to_angles(s)) for s in poses]
    x = y = psi = 0.0
    track = [(x, y, psi)]
    slides = []
    for prev, cur in zip(statics[:-1], statics[1:]):
        common = [i for i in range(6) if prev["support"][i] and cur["support"][i]]
        fa = [prev["points"][i, 3, :2] for i in common]
        fb = [cur["points"][i, 3, :2] for i in common]
        moved = sum(np.linalg.norm(b - a) > 1e-6 for a, b in zip(fa, fb))
        x_a, y_a, psi_a = x, y, psi
        if moved >= 2:
            ra = _rot(psi)
            if motion_rule == "rigid":
                dpsi, t = rigid_fit(np.array(fa), np.array(fb))
                dp = ra @ t
            else:
                dpsi = np.mean([_wrap(math.atan2(a[1], a[0]) - math.atan2(b[1], b[0])) for a, b in zip(fa, fb)])
                rb = _rot(psi + dpsi)
                dp = np.mean([ra @ a - rb @ b for a, b in zip(fa, fb)], axis=0)
            x, y, psi = x + dp[0], y + dp[1], psi + dpsi
        world_a = [_rot(psi_a) @ a + (x_a, y_a) for a in fa]
        world_b = [_rot(psi) @ b + (x, y) for b in fb]
        slides.append(sum(np.linalg.norm(wb - wa) for wa, wb in zip(world_a, world_b)))
        track.append((x, y, psi))
    x0, y0, psi0 = track[lead]
    x1, y1, psi1 = track[-1]
    c, s = math.cos(psi0), math.sin(psi0)
    dx = c * (x1 - x0) + s * (y1 - y0)
    dy = -s * (x1 - x0) + c * (y1 - y0)
    cycle = statics[lead + 1:] if len(statics) > lead + 1 else statics[lead:]
    heights = np.array([p["height_mm"] for p in cycle])
    steps = sum(
        int(np.sum(a["support"] & ~b["support"])) for a, b in zip(statics[lead:-1], statics[lead + 1:])
    )
    return {
        "dx_mm": dx,
        "dy_mm": dy,
        "heading_change_deg": math.degrees(_wrap(psi1 - psi0)),
        "height_mean_mm": float(heights.mean()),
        "height_std_mm": float(heights.std()),
        "slide_mm": float(sum(slides[lead:])),
        "steps": steps,
        "increments": len(statics) - 1 - lead,
    }
