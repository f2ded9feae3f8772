r"""Inverse kinematics of hexlab's leg: foot positions in the body frame -> servo angles.

The inverse of :func:`hexlab.kinematics.leg_points` (same frames, same zeros; mm and
degrees). Seen from above, a leg is a vertical plane through the pelvis axis at
azimuth ``a = delta + pelvis0 + gamma``; in that plane the femur and tibia form a
two-link arm from the hip::

        z                            knee
        ^                           o
        |               femur     /   \  tibia         e1 = hip0 + h        (femur elevation)
        |                       /  beta \              beta = knee0 + k     (tibia relative to femur)
    ----o-------o-------------o          \             e2 = e1 + beta       (tibia elevation)
     pelvis   coxa          hip      D     \
     axis  <----- r: horizontal reach ---->  * foot     D = |foot - hip| in the plane

Solution branches. For a foot at horizontal offset ``(dx, dy)`` from the pelvis axis:

* **pelvis**: the leg's plane points at the foot (``a = atan2(dy, dx)``, reach
  ``r = +|d|``) or away from it (``a + 180 deg``, ``r = -|d|``, the leg folded back
  under itself past the pelvis axis);
* **knee**: ``beta = -acos(c)`` (knee above the line hip-foot: "knee up", the
  CH3-R's usual stance) or ``beta = +acos(c)`` ("knee down"), with
  ``c = (D^2 - femur^2 - tibia^2) / (2 femur tibia)`` (law of cosines).

That is four candidates per leg (``BRANCHES``); a straight (``c = 1``) or folded
(``c = -1``) leg has equal knee branches. A foot exactly on the pelvis axis leaves the
pelvis free; hexlab then keeps the pelvis at 0 deg (and its 180 deg twin).

A candidate is *valid* when the geometry is reachable (``|femur - tibia| <= D <=
femur + tibia``, to ``REACH_TOL_MM``) and every joint lies in the robot file's range
``step_deg * (0 - zero_state) .. step_deg * (states - 1 - zero_state)`` (-45 .. +40.5
deg for the CH3-R stand-in), to ``ANGLE_TOL_DEG``. Among valid candidates the one
closest to ``prefer`` (default: every servo at 0 deg) in summed squared angle is
chosen, so a sequence of targets can be solved continuously by passing the previous
solution. Angles are wrapped to (-180, 180].

A leg with no valid candidate is *unreachable*; :attr:`IKSolution.reason` says why
(``REASONS``), :meth:`IKSolution.explain` says it in words, naming the leg, and
:meth:`IKSolution.require` raises :class:`UnreachableError`. Unreachable legs hold
NaN angles in ``angles_deg``, so they can never be mistaken for a pose.

The LUT can only hold multiples of ``step_deg``: :func:`snap_to_grid` rounds explicitly
and reports both the angle error and the resulting foot error (forward kinematics of
the snapped angles against the target).

>>> import hexlab, numpy as np
>>> robot = hexlab.default_robot()
>>> feet = hexlab.leg_points(robot, np.zeros((6, 3)))[:, 3]     # (6, 3) neutral feet, mm
>>> sol = inverse_kinematics(robot, feet)
>>> bool(sol.reachable.all()), float(np.abs(sol.angles_deg).max()) < 1e-9
(True, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexlab.errors import HexlabError, InvalidInputError
from hexlab.kinematics import leg_points
from hexlab.robot import JOINT_NAMES, LEG_NAMES

#: Candidate order on the branch axis: (pelvis branch, knee branch).
BRANCHES: tuple[str, ...] = ("toward/knee-up", "toward/knee-down", "away/knee-up", "away/knee-down")
#: ``IKSolution.reason`` codes.
REASONS: tuple[str, ...] = ("ok", "too far", "too close", "joint range")
OK, TOO_FAR, TOO_CLOSE, JOINT_RANGE = range(4)
#: A target this far outside the two-link annulus still counts as on its boundary (mm).
REACH_TOL_MM = 1e-9
#: A joint this far outside its range still counts as in range (deg).
ANGLE_TOL_DEG = 1e-9


class UnreachableError(HexlabError, ValueError):
    """A foot target no leg configuration within the joint ranges reaches."""


def joint_range_deg(robot) -> tuple[float, float]:
    """``(lowest, highest)`` servo angle of the robot's state grid, deg (the same for every joint)."""
    angles = robot.state_angles_deg
    return float(angles[0]), float(angles[-1])


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return a - 360.0 * np.ceil((a - 180.0) / 360.0)


@dataclass(frozen=True)
class IKSolution:
    """Inverse kinematics of a batch of foot targets (leading batch shape ``...``).

    ==============  =================  ==================================================
    field           shape / unit       meaning
    ==============  =================  ==================================================
    target_mm       (..., 6, 3) mm     the requested feet, body frame
    angles_deg      (..., 6, 3) deg    chosen (pelvis, hip, knee) per leg; NaN if unreachable
    reachable       (..., 6) bool      the leg has a valid candidate
    reason          (..., 6) int       index into ``REASONS`` (0 when reachable)
    branch          (..., 6) int       chosen index into ``BRANCHES``; -1 if unreachable
    candidates_deg  (..., 6, 4, 3) deg every branch's angles (NaN where the geometry fails)
    valid           (..., 6, 4) bool   branch reachable and inside the joint range
    distance_mm     (..., 6) mm        hip-to-foot distance D in the leg's plane (toward branch)
    ==============  =================  ==================================================
    """

    target_mm: np.ndarray
    angles_deg: np.ndarray
    reachable: np.ndarray
    reason: np.ndarray
    branch: np.ndarray
    candidates_deg: np.ndarray
    valid: np.ndarray
    distance_mm: np.ndarray
    limits_deg: tuple[float, float]
    reach_mm: tuple[float, float]

    def explain(self) -> list[str]:
        """One sentence per unreachable leg: which (batch index and leg) and why."""
        lines = []
        lo, hi = self.limits_deg
        near, far = self.reach_mm
        for idx in zip(*np.nonzero(~self.reachable)):
            *b, leg = idx
            where = f"pose {tuple(int(i) for i in b)} " if b else ""
            x, y, z = self.target_mm[idx]
            head = f"{where}leg {LEG_NAMES[leg]}: foot ({x:.1f}, {y:.1f}, {z:.1f}) mm"
            d = float(self.distance_mm[idx])
            code = int(self.reason[idx])
            if code == TOO_FAR:
                lines.append(f"{head} is {d:.1f} mm from the hip, beyond femur + tibia = {far:.1f} mm")
            elif code == TOO_CLOSE:
                lines.append(f"{head} is {d:.1f} mm from the hip, inside |femur - tibia| = {near:.1f} mm")
            else:
                cand = self.candidates_deg[idx]
                over = np.where(np.isnan(cand), np.inf, np.maximum(lo - cand, cand - hi).clip(min=0.0))
                best = int(np.argmin(over.max(axis=1)))
                joint = int(np.argmax(over[best]))
                lines.append(f"{head} needs {JOINT_NAMES[joint]} {cand[best, joint]:.1f} deg "
                             f"(best branch {BRANCHES[best]}), outside the joint range {lo:.1f}..{hi:.1f} deg")
        return lines

    def require(self) -> np.ndarray:
        """The angles ``(..., 6, 3)`` deg, or :class:`UnreachableError` naming every unreachable leg."""
        if not self.reachable.all():
            lines = self.explain()
            more = f" (and {len(lines) - 3} more)" if len(lines) > 3 else ""
            raise UnreachableError("unreachable foot target: " + "; ".join(lines[:3]) + more)
        return self.angles_deg


def _as_feet(feet_mm) -> np.ndarray:
    arr = np.asarray(feet_mm, dtype=np.float64)
    if arr.ndim < 2 or arr.shape[-2:] != (6, 3):
        raise InvalidInputError(f"feet_mm must have shape (..., 6, 3) (leg, xyz) in mm, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("feet_mm must be finite, got NaN or infinity")
    return arr


def inverse_kinematics(robot, feet_mm, *, prefer=None) -> IKSolution:
    """Servo angles that put each foot at its target, every branch considered.

    Args:
        robot: a :class:`hexlab.Robot`.
        feet_mm: ``(..., 6, 3)`` foot targets in the body frame, mm (leg order FR, MR,
            RR, FL, ML, RL).
        prefer: ``(..., 6, 3)`` deg (broadcast), the pose to stay closest to among valid
            branches; default every servo at 0 deg.

    Returns:
        :class:`IKSolution`; call ``.require()`` for the angles or an error.
    """
    feet = _as_feet(feet_mm)
    lo, hi = joint_range_deg(robot)
    f, t, coxa = robot.femur_mm, robot.tibia_mm, robot.coxa_mm
    delta = robot.mount_polar_rad  # (6,)
    pelvis = robot.radius_mm * np.stack([np.cos(delta), np.sin(delta)], axis=-1)  # (6, 2)
    dxy = feet[..., :2] - pelvis
    horiz = np.hypot(dxy[..., 0], dxy[..., 1])  # (..., 6)
    on_axis = horiz < 1e-12
    toward = np.where(on_axis, delta + np.deg2rad(robot.pelvis_zero_deg), np.arctan2(dxy[..., 1], dxy[..., 0]))
    z = feet[..., 2]
    gammas, reach = [], []
    for flip, sign in ((0.0, 1.0), (np.pi, -1.0)):  # pelvis branch: toward, away
        a = toward + flip
        gammas.append(_wrap_deg(np.rad2deg(a - delta) - robot.pelvis_zero_deg))
        reach.append(sign * horiz - coxa)  # horizontal hip-to-foot in the leg's plane
    near, far = abs(f - t), f + t
    cands = np.full(feet.shape[:-1] + (4, 3), np.nan)
    geom_ok = np.zeros(feet.shape[:-1] + (4,), dtype=bool)
    dist = None
    for p, (gamma, u) in enumerate(zip(gammas, reach)):
        d = np.hypot(u, z)
        if dist is None:
            dist = d
        ok = (d <= far + REACH_TOL_MM) & (d >= near - REACH_TOL_MM)
        c = np.clip((d * d - f * f - t * t) / (2.0 * f * t), -1.0, 1.0)
        base = np.arctan2(z, u)
        for q, sign in enumerate((-1.0, 1.0)):  # knee branch: up (beta < 0), down (beta > 0)
            beta = sign * np.arccos(c)
            e1 = base - np.arctan2(t * np.sin(beta), f + t * np.cos(beta))
            k = 2 * p + q
            cands[..., k, 0] = np.where(ok, gamma, np.nan)
            cands[..., k, 1] = np.where(ok, _wrap_deg(np.rad2deg(e1) - robot.hip_zero_deg), np.nan)
            cands[..., k, 2] = np.where(ok, _wrap_deg(np.rad2deg(beta) - robot.knee_zero_deg), np.nan)
            geom_ok[..., k] = ok
    in_range = np.all((cands >= lo - ANGLE_TOL_DEG) & (cands <= hi + ANGLE_TOL_DEG), axis=-1)
    valid = geom_ok & in_range
    ref = np.zeros(3) if prefer is None else np.asarray(prefer, dtype=np.float64)
    cost = np.where(valid, np.nansum((cands - np.expand_dims(ref, -2)) ** 2, axis=-1), np.inf)
    branch = np.argmin(cost, axis=-1)
    reachable = valid.any(axis=-1)
    chosen = np.take_along_axis(cands, branch[..., None, None], axis=-2)[..., 0, :]
    angles = np.where(reachable[..., None], np.clip(chosen, lo, hi), np.nan)
    any_geom = geom_ok.any(axis=-1)
    reason = np.where(reachable, OK, np.where(any_geom, JOINT_RANGE, np.where(dist > far, TOO_FAR, TOO_CLOSE)))
    return IKSolution(target_mm=feet, angles_deg=angles, reachable=reachable, reason=reason.astype(np.int64),
                      branch=np.where(reachable, branch, -1), candidates_deg=cands, valid=valid, distance_mm=dist,
                      limits_deg=(lo, hi), reach_mm=(near, far))


@dataclass(frozen=True)
class GridPose:
    """Angles snapped to the LUT's state grid (leading batch shape ``...``).

    ===============  ================  ===============================================
    field            shape / unit      meaning
    ===============  ================  ===============================================
    states           (..., 6, 3) int   nearest state of every servo
    angles_deg       (..., 6, 3) deg   the snapped angles (multiples of ``step_deg``)
    angle_error_deg  (..., 6, 3) deg   snapped minus requested angle (|.| <= step / 2)
    foot_error_mm    (..., 6) mm       distance of each snapped foot from the target
                                       (the requested angles' foot if no target given)
    ===============  ================  ===============================================
    """

    states: np.ndarray
    angles_deg: np.ndarray
    angle_error_deg: np.ndarray
    foot_error_mm: np.ndarray


def snap_to_grid(robot, angles_deg, target_mm=None) -> GridPose:
    """Round servo angles to the nearest LUT state and report what that costs.

    Args:
        robot: a :class:`hexlab.Robot`.
        angles_deg: ``(..., 6, 3)`` deg, finite and inside the joint range (e.g.
            ``inverse_kinematics(...).require()``).
        target_mm: ``(..., 6, 3)`` feet the angles were meant to reach; default the
            forward kinematics of ``angles_deg``.

    Raises:
        InvalidInputError: an angle is NaN (an unreachable leg) or outside the range.
    """
    arr = np.asarray(angles_deg, dtype=np.float64)
    if arr.ndim < 2 or arr.shape[-2:] != (6, 3):
        raise InvalidInputError(f"angles_deg must have shape (..., 6, 3) in degrees, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("angles_deg must be finite (an unreachable leg has NaN angles: see IKSolution.explain)")
    lo, hi = joint_range_deg(robot)
    if arr.min() < lo - ANGLE_TOL_DEG or arr.max() > hi + ANGLE_TOL_DEG:
        bad = arr[(arr < lo - ANGLE_TOL_DEG) | (arr > hi + ANGLE_TOL_DEG)].flat[0]
        raise InvalidInputError(f"angles_deg must lie in the joint range {lo:g}..{hi:g} deg, got {bad:g}")
    states = np.clip(np.rint(arr / robot.step_deg) + robot.zero_state, 0, robot.states - 1).astype(np.int64)
    snapped = robot.states_to_angles(states)
    goal = leg_points(robot, arr)[..., 3, :] if target_mm is None else _as_feet(target_mm)
    got = leg_points(robot, snapped)[..., 3, :]
    return GridPose(states=states, angles_deg=snapped, angle_error_deg=snapped - arr,
                    foot_error_mm=np.linalg.norm(got - goal, axis=-1))


def nearest_grid_pose(robot, target_mm, angles_deg, *, radius: int = 1, z_weight: float = 3.0) -> GridPose:
    """The grid pose whose feet come closest to ``target_mm``, searched around ``angles_deg``.

    Plain rounding (:func:`snap_to_grid`) rounds each servo on its own; on a 4.5 deg grid
    with a 141 mm tibia that can put a foot 10 mm off, and stance feet at different
    heights rock the body. This searches every combination of states within ``radius``
    of the rounded ones (``(2 radius + 1)^3`` per leg, legs independently) and keeps the
    one with the smallest ``|dx|^2 + |dy|^2 + (z_weight dz)^2``, so height errors (which
    decide which feet touch the ground) count ``z_weight`` times more than sideways ones.

    Args:
        robot: a :class:`hexlab.Robot`.
        target_mm: ``(..., 6, 3)`` feet, body frame, mm.
        angles_deg: ``(..., 6, 3)`` exact solutions in the joint range (the search centre).

    Returns:
        :class:`GridPose` (errors against ``target_mm``).
    """
    if isinstance(radius, bool) or not isinstance(radius, int) or not 0 <= radius <= 3:
        raise InvalidInputError(f"radius must be an integer 0..3, got {radius!r}")
    if not np.isfinite(z_weight) or z_weight <= 0:
        raise InvalidInputError(f"z_weight must be > 0, got {z_weight!r}")
    base = snap_to_grid(robot, angles_deg, target_mm)
    goal = base_goal = _as_feet(target_mm)
    best_states, best_cost = base.states, None
    steps = range(-radius, radius + 1)
    offsets = np.array([(a, b, c) for a in steps for b in steps for c in steps])  # (K, 3)
    trial = np.clip(base.states[..., None, :, :] + offsets[:, None, :], 0, robot.states - 1)  # (..., K, 6, 3)
    got = leg_points(robot, robot.states_to_angles(trial))[..., 3, :]  # (..., K, 6, 3)
    err = got - base_goal[..., None, :, :]
    cost = err[..., 0] ** 2 + err[..., 1] ** 2 + (z_weight * err[..., 2]) ** 2  # (..., K, 6)
    pick = np.argmin(cost, axis=-2)  # (..., 6)
    best_states = np.take_along_axis(trial, pick[..., None, :, None], axis=-3)[..., 0, :, :]
    snapped = robot.states_to_angles(best_states)
    feet = leg_points(robot, snapped)[..., 3, :]
    return GridPose(states=best_states, angles_deg=snapped, angle_error_deg=snapped - np.asarray(angles_deg, float),
                    foot_error_mm=np.linalg.norm(feet - goal, axis=-1))


def body_pose_feet(robot, *, height_mm=None, roll_deg=0.0, pitch_deg=0.0, yaw_deg=0.0,
                   shift_x_mm=0.0, shift_y_mm=0.0, stance_mm=None) -> np.ndarray:
    """Body-frame foot targets for a body posed above feet planted on level ground.

    The feet stand on the ground (``z = 0``) at ``stance_mm`` from the point under
    the body's unshifted centre, each on its leg's mounting direction. The body is then
    raised so that eq. 12's height is ``height_mm``, shifted by ``(shift_x_mm,
    shift_y_mm)`` (right, ahead), and turned: ``roll_deg`` about the forward axis
    (right side down +), ``pitch_deg`` about the right axis (nose up +), ``yaw_deg``
    about the vertical (to the left +), applied in the order roll, pitch, yaw.

    Args:
        robot: a :class:`hexlab.Robot`.
        height_mm: eq. 12 height, mm; default the neutral pose's (every servo at 0 deg).
        stance_mm: horizontal distance of each foot from the centre, mm; default the
            neutral pose's.

    Returns:
        ``(6, 3)`` mm, body frame: feed to :func:`inverse_kinematics`.
    """
    values = dict(height_mm=height_mm, roll_deg=roll_deg, pitch_deg=pitch_deg, yaw_deg=yaw_deg,
                  shift_x_mm=shift_x_mm, shift_y_mm=shift_y_mm, stance_mm=stance_mm)
    for name, value in values.items():
        if value is not None and (isinstance(value, bool) or not np.isfinite(value)):
            raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
    neutral = leg_points(robot, np.zeros((6, 3)))[:, 3]  # (6, 3)
    if height_mm is None:
        height_mm = robot.base_height_mm - float(neutral[:, 2].mean())
    if stance_mm is None:
        stance_mm = float(np.hypot(neutral[:, 0], neutral[:, 1]).mean())
    if stance_mm <= 0:
        raise InvalidInputError(f"stance_mm must be > 0, got {stance_mm!r}")
    lift = height_mm - robot.base_height_mm  # the body origin above the ground
    delta = robot.mount_polar_rad
    ground = np.stack([stance_mm * np.cos(delta), stance_mm * np.sin(delta), np.zeros(6)], axis=-1)
    rot = _rot_z(yaw_deg) @ _rot_x(pitch_deg) @ _rot_y(roll_deg)  # body -> ground
    origin = np.array([shift_x_mm, shift_y_mm, lift], dtype=np.float64)
    return (ground - origin) @ rot  # rows: rot.T @ (g - origin)


def _rot_x(deg):
    c, s = np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(deg):
    c, s = np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(deg):
    c, s = np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
