"""The dynamic model (paper §2.2): servo increments, body movement, heading and height.

A walk starts standing in the neutral pose (step 1: every servo at 0 deg), facing
``+y`` at the world origin. The *lead-in* moves the servos from neutral to LUT
position 1; then each cycle runs positions 1, 2, ..., 9 and back to 1.

Increment routine: from one static position to the next every servo moves one
state (4.5 deg) per increment towards its target until all have arrived, so a
transition takes ``max |target - current|`` increments (0 if the positions are
equal). Every increment is a static pose (:mod:`hexlab.static`).

Per increment, between consecutive poses ``k`` and ``k + 1`` (ground frames):

* ``C`` = feet supporting in both poses. If fewer than two feet of ``C`` moved
  (assumption 3), the feet slip and the body does not move.
* Heading (eqs. 13-15): each foot of ``C`` gives ``dtheta_i = atan2(f_k) -
  atan2(f_{k+1})`` about the centre, wrapped to (-pi, pi]; the body turns by the
  mean over ``C`` (step 5).
* Lateral movement (step 3): the body moves so that the feet of ``C`` stay where
  they were on the ground, on average: ``dp = mean_i [Rot(psi) f_k,i -
  Rot(psi + dpsi) f_{k+1},i]``. With no turn this is minus the *mean* of the
  feet's displacement vectors in the body -- the paper's "added" vectors read
  as a mean, since a sum would move the body three times as far as its feet
  when three feet push (docs/model.md).
* Height: eq. 12 of pose ``k + 1``; world points: ``Rot(psi) local + (x, y, 0)``
  (step 6, "fed back").

``motion_rule`` chooses how the turn ``dpsi`` is found (:data:`MOTION_RULES`):
``"paper"`` is eqs. 13-15 above (the default); ``"rigid"`` is the least-squares
2-D rigid fit of the feet of ``C`` (Kabsch without scale): ``dpsi = atan2(sum
b' x a', sum b' . a')`` over the feet's positions ``a`` (pose k) and ``b`` (pose
k + 1) about their centroids -- the turn a body whose feet stick would make.
The translation rule above is then exactly the fit's translation, and
assumption 3 applies unchanged.

*Slide* (``CycleSummary.slide_mm``): per increment, the sum over the feet of
``C`` of the horizontal distance each foot moves in the world; summed over the
cycle's increments. Under ``"rigid"`` it is the fit's residual; with no body
motion (assumption 3) it is how far the feet slip.

The per-cycle summary (:class:`hexlab.summary.CycleSummary`) measures the first
cycle after the lead-in in the frame of its start; the lead-in is a one-off and
is left out, so that repeating the cycle repeats exactly the same motion (eq. 16).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import prange

from hexlab.errors import InvalidInputError
from hexlab.gait import Gait, check_states
from hexlab.jit import inline, kernel, njit
from hexlab.kinematics import leg_points_kernel, leg_tables, table_foot
from hexlab.static import _DEG, _TRIANGLES, CONTACT_TOL_MM, choose_support, ground_rotation, tilt_from_normal, to_ground
from hexlab.summary import CycleSummary
from hexlab.trig import atan2, sin_cos, sin_cos_array

#: A supporting foot that moved less than this between increments did not move (mm).
MOVE_TOL_MM = 1e-6
#: How the body turns between increments: name -> kernel code (see the module docstring).
MOTION_RULES: dict[str, int] = {"paper": 0, "rigid": 1}
#: Populations smaller than this are walked on the calling thread (no worker threads to wake).
SERIAL_BELOW_GAITS = 4
_N_REC = 8  # recorded scalars: x, y, psi, height, nx, ny, nz, stable


@kernel
def _wrap(a):
    """Wrap an angle (rad) to (-pi, pi]."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


@kernel
def count_increments(states, start):
    """Increments of the lead-in and of one cycle for ``states (18, 9)`` from ``start (18,)``."""
    lead = 0
    for s in range(18):
        lead = max(lead, abs(states[s, 0] - start[s]))
    cycle = 0
    for j in range(9):
        jj = (j + 1) % 9
        m = 0
        for s in range(18):
            m = max(m, abs(states[s, jj] - states[s, j]))
        cycle += m
    return lead, cycle


@inline
def _pose(cur, legs, geom, step_rad, zero_state, record, angles, body, feet, loc, sup, p, local, hint):
    """Static model of the pose ``cur (18,)`` states: fill ``loc[p] (6, 3)`` ground-frame feet and ``sup[p]``.

    The feet come from the per-leg tables (:func:`hexlab.kinematics.leg_tables`);
    only when recording are all the leg points computed and turned, into
    ``local (6, 4, 3)``. ``hint`` is the previous increment's support triangle
    (:func:`hexlab.static.choose_support`). Returns ``(h, nx, ny, nz, stable,
    triangle)``, the first five as :func:`hexlab.static.solve_support_kernel`.
    """
    for leg in range(6):
        table_foot(legs, cur, leg, feet)
    best, nx, ny, nz, c, ok = choose_support(feet, hint)
    h = -c
    rot = ground_rotation(nx, ny, nz)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    for leg in range(6):
        fx, fy, fz = feet[leg, 0], feet[leg, 1], feet[leg, 2]
        loc[p, leg, 0] = r00 * fx + r01 * fy + r02 * fz
        loc[p, leg, 1] = r10 * fx + r11 * fy + r12 * fz
        loc[p, leg, 2] = r20 * fx + r21 * fy + r22 * fz + h
        sup[p, leg] = abs(loc[p, leg, 2]) <= CONTACT_TOL_MM
    if record:
        for s in range(18):
            angles[s] = step_rad * (cur[s] - zero_state)
        leg_points_kernel(angles, geom, body)
        to_ground(body, rot, h, local)
    return h, nx, ny, nz, ok, best


@inline
def _foot_angles(loc, sup, p, out):
    """Eqs. 13-14: ``out[p, leg] = atan2(y, x)`` of every supporting foot of pose ``p`` about the centre (rad)."""
    for leg in range(6):
        if sup[p, leg]:
            out[p, leg] = atan2(loc[p, leg, 1], loc[p, leg, 0])


@inline
def _count_support(sup, p, counts):
    for leg in range(6):
        if sup[p, leg]:
            counts[leg] += 1


@njit(cache=True)
def workspace():
    """The scratch arrays of one :func:`walk_kernel` call: ``(cur, angles, body, feet, local, loc, ang, sup)``.

    ``loc (2, 6, 3)`` mm, ``ang (2, 6)`` rad and ``sup (2, 6)`` hold the ground-frame
    feet, their angles about the centre and their contact for two poses, the
    previous and the current one, swapped by index.
    """
    return (np.empty(18, dtype=np.int64), np.empty(18), np.empty((6, 4, 3)), np.empty((6, 3)),
            np.empty((6, 4, 3)), np.empty((2, 6, 3)), np.zeros((2, 6)), np.empty((2, 6), dtype=np.bool_))


@kernel
def walk_kernel(states, start, legs, geom, step_rad, zero_state, base_height, cycles, rule,
                rec_states, rec_points, rec_support, rec_scalars, rec_target, rec_triangle, support_counts, work):
    """Walk one gait: lead-in, then ``cycles`` cycles; return the first cycle's summary.

    ``rule`` is a :data:`MOTION_RULES` code; ``legs`` the robot's
    :func:`hexlab.kinematics.leg_tables`. Recording is on when ``rec_points``
    has a first dimension > 0 (``T`` poses). Returns ``(dx, dy, dpsi,
    height_mean, height_std, slide, steps, increments, unstable)`` with the
    displacement in the frame of the first cycle's start. When
    ``support_counts`` has 6 entries it receives, per leg, the first cycle's
    poses with that foot supporting (the poses the height statistics use).
    """
    lead, per_cycle = count_increments(states, start)
    record = rec_points.shape[0] > 0
    count = support_counts.shape[0] == 6
    if count:
        for leg in range(6):
            support_counts[leg] = 0
    cur, angles, body, feet, local, loc, ang, sup = work
    for s in range(18):
        cur[s] = start[s]
    a, b = 0, 1  # the previous pose and the current one: the first index of loc, ang and sup
    c0 = lead
    c1 = lead + per_cycle
    x = y = psi = 0.0
    s_a, c_a = sin_cos(psi)  # of the heading psi, kept up to date as it turns
    x0 = y0 = psi0 = 0.0
    x1 = y1 = psi1 = 0.0
    h_n = 0
    h_mean = 0.0
    h_m2 = 0.0
    steps = 0
    unstable = 0
    slide = 0.0
    h, nx, ny, nz, ok, tri = _pose(cur, legs, geom, step_rad, zero_state, record,
                                   angles, body, feet, loc, sup, a, local, -1)
    if rule == 0:
        _foot_angles(loc, sup, a, ang)
    height = base_height + h
    if record:
        _record(0, cur, local, sup[a], x, y, psi, height, nx, ny, nz, ok, -1, tri,
                rec_states, rec_points, rec_support, rec_scalars, rec_target, rec_triangle)
    if c0 == 0 and per_cycle == 0:
        h_n, h_mean, unstable = 1, height, 0 if ok else 1
        if count:
            _count_support(sup, a, support_counts)
    k = 0
    for seg in range(1 + cycles * 9):
        col = seg % 9  # seg 0 is the lead-in to position 1 (column 0)
        while True:
            moving = False
            for s in range(18):  # one state towards the target, without a branch
                t = states[s, col]
                step = (cur[s] < t) - (cur[s] > t)
                cur[s] += step
                moving |= step != 0
            if not moving:
                break
            h, nx, ny, nz, ok, tri = _pose(cur, legs, geom, step_rad, zero_state, record,
                                           angles, body, feet, loc, sup, b, local, tri)
            if rule == 0:
                _foot_angles(loc, sup, b, ang)
            height = base_height + h
            n_common = 0
            n_moved = 0
            for leg in range(6):
                if sup[a, leg] and sup[b, leg]:
                    n_common += 1
                    ddx = loc[b, leg, 0] - loc[a, leg, 0]
                    ddy = loc[b, leg, 1] - loc[a, leg, 1]
                    if ddx * ddx + ddy * ddy > MOVE_TOL_MM * MOVE_TOL_MM:
                        n_moved += 1
            dpsi = 0.0
            if n_moved >= 2:  # assumption 3
                if rule == 1:
                    dpsi = _rigid_turn(loc, sup, a, b)
                else:
                    for leg in range(6):
                        if sup[a, leg] and sup[b, leg]:
                            dpsi += _wrap(ang[a, leg] - ang[b, leg])  # eqs. 13-15
                    dpsi /= n_common  # step 5: the mean
                psi_b = psi + dpsi
                s_b, c_b = sin_cos(psi_b)
                mx = 0.0
                my = 0.0
                for leg in range(6):
                    if sup[a, leg] and sup[b, leg]:
                        fax, fay = loc[a, leg, 0], loc[a, leg, 1]
                        fbx, fby = loc[b, leg, 0], loc[b, leg, 1]
                        mx += (c_a * fax - s_a * fay) - (c_b * fbx - s_b * fby)
                        my += (s_a * fax + c_a * fay) - (s_b * fbx + c_b * fby)
                x += mx / n_common
                y += my / n_common
                psi = psi_b
                c_a, s_a = c_b, s_b
            k += 1
            if c0 < k <= c1:
                if n_common > 0:
                    slide += _slide(loc, sup, a, b, dpsi, n_moved >= 2)
                h_n += 1
                delta = height - h_mean
                h_mean += delta / h_n
                h_m2 += delta * (height - h_mean)
                if not ok:
                    unstable += 1
                for leg in range(6):
                    if sup[a, leg] and not sup[b, leg]:
                        steps += 1
                if count:
                    _count_support(sup, b, support_counts)
            if k == c0 and per_cycle == 0:
                h_n, h_mean, unstable = 1, height, 0 if ok else 1
                if count:
                    _count_support(sup, b, support_counts)
            if record:
                _record(k, cur, local, sup[b], x, y, psi, height, nx, ny, nz, ok, col, tri,
                        rec_states, rec_points, rec_support, rec_scalars, rec_target, rec_triangle)
            a, b = b, a
            if k == c0:
                x0, y0, psi0 = x, y, psi
            if k == c1:
                x1, y1, psi1 = x, y, psi
    if c0 == 0:
        x0, y0, psi0 = 0.0, 0.0, 0.0
    if c1 == 0:
        x1, y1, psi1 = 0.0, 0.0, 0.0
    s_, c = sin_cos(psi0)
    ex, ey = x1 - x0, y1 - y0
    dx = c * ex + s_ * ey
    dy = -s_ * ex + c * ey
    std = math.sqrt(max(h_m2, 0.0) / h_n) if h_n > 0 else 0.0
    return dx, dy, _wrap(psi1 - psi0), h_mean, std, slide, steps, per_cycle, unstable


@inline
def _foot_sums(loc, sup, a, b):
    """Count and coordinate sums (mm) of the feet supporting in both poses ``a`` and ``b``: ``(n, ax, ay, bx, by)``."""
    n = 0
    ax = ay = bx = by = 0.0
    for leg in range(6):
        if sup[a, leg] and sup[b, leg]:
            n += 1
            ax += loc[a, leg, 0]
            ay += loc[a, leg, 1]
            bx += loc[b, leg, 0]
            by += loc[b, leg, 1]
    return n, ax, ay, bx, by


@inline
def _rigid_turn(loc, sup, a, b):
    """The turn (rad) of the least-squares 2-D rigid fit taking the common feet of pose b onto pose a."""
    n, ax, ay, bx, by = _foot_sums(loc, sup, a, b)
    ax /= n
    ay /= n
    bx /= n
    by /= n
    cross = 0.0
    dot = 0.0
    for leg in range(6):
        if sup[a, leg] and sup[b, leg]:
            pax, pay = loc[a, leg, 0] - ax, loc[a, leg, 1] - ay
            pbx, pby = loc[b, leg, 0] - bx, loc[b, leg, 1] - by
            cross += pbx * pay - pby * pax
            dot += pbx * pax + pby * pay
    return atan2(cross, dot)


@inline
def _slide(loc, sup, a, b, dpsi, moved):
    """Summed horizontal world displacement (mm) of the feet supporting in both poses.

    The body turns by ``dpsi`` and moves so that the feet's centroid stays put
    (the translation rule), or, when it does not move (``moved`` false), stays.
    In the frame of pose a a foot then goes from ``a`` to ``Rot(dpsi) b + t``.
    """
    n, ax, ay, bx, by = _foot_sums(loc, sup, a, b)
    s, c = sin_cos(dpsi)  # sin_cos(+-0) is (+-0, 1) exactly
    tx = ty = 0.0
    if moved:
        tx = (ax - (c * bx - s * by)) / n
        ty = (ay - (s * bx + c * by)) / n
    total = 0.0
    for leg in range(6):
        if sup[a, leg] and sup[b, leg]:
            fbx, fby = loc[b, leg, 0], loc[b, leg, 1]
            ex = c * fbx - s * fby + tx - loc[a, leg, 0]
            ey = s * fbx + c * fby + ty - loc[a, leg, 1]
            total += math.sqrt(ex * ex + ey * ey)
    return total


@njit(cache=True)
def _evaluate_one(b, states, start, legs, geom, step_rad, zero_state, base_height, rule,
                  out_f, out_i):
    dx, dy, dpsi, hm, hs, sl, steps, inc, unst = walk_kernel(
        states[b], start, legs, geom, step_rad, zero_state, base_height, 1, rule,
        np.empty((0, 18), dtype=np.int64), np.empty((0, 6, 4, 3)), np.empty((0, 6), dtype=np.bool_),
        np.empty((0, _N_REC)), np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), out_i[b, 3:], workspace())
    out_f[b, 0] = dx
    out_f[b, 1] = dy
    out_f[b, 2] = dpsi
    out_f[b, 3] = hm
    out_f[b, 4] = hs
    out_f[b, 5] = sl
    out_i[b, 0] = steps
    out_i[b, 1] = inc
    out_i[b, 2] = unst


@njit(cache=True)
def _evaluate_serial(states, start, legs, geom, step_rad, zero_state, base_height, rule,
                     out_f, out_i):
    for b in range(states.shape[0]):
        _evaluate_one(b, states, start, legs, geom, step_rad, zero_state, base_height, rule,
                      out_f, out_i)


@njit(cache=True, parallel=True)
def _evaluate_parallel(states, start, legs, geom, step_rad, zero_state, base_height, rule,
                       out_f, out_i):
    for b in prange(states.shape[0]):
        _evaluate_one(b, states, start, legs, geom, step_rad, zero_state, base_height, rule,
                      out_f, out_i)


@kernel
def _record(k, cur, loc, sup, x, y, psi, height, nx, ny, nz, ok, col, tri,
            rec_states, rec_points, rec_support, rec_scalars, rec_target, rec_triangle):
    s, c = sin_cos(psi)
    for i in range(18):
        rec_states[k, i] = cur[i]
    for leg in range(6):
        rec_support[k, leg] = sup[leg]
        for p in range(4):
            lx, ly = loc[leg, p, 0], loc[leg, p, 1]
            rec_points[k, leg, p, 0] = c * lx - s * ly + x
            rec_points[k, leg, p, 1] = s * lx + c * ly + y
            rec_points[k, leg, p, 2] = loc[leg, p, 2]
    rec_scalars[k, 0] = x
    rec_scalars[k, 1] = y
    rec_scalars[k, 2] = psi
    rec_scalars[k, 3] = height
    rec_scalars[k, 4] = nx
    rec_scalars[k, 5] = ny
    rec_scalars[k, 6] = nz
    rec_scalars[k, 7] = 1.0 if ok else 0.0
    rec_target[k] = col
    rec_triangle[k] = tri


def _kernel_args(robot):
    start = np.full(18, robot.zero_state, dtype=np.int64)
    step = math.radians(robot.step_deg)
    return (start, leg_tables(robot), robot.kernel_params, step, robot.zero_state,
            robot.base_height_mm)


def motion_rule_code(motion_rule: str) -> int:
    """The kernel code of a :data:`MOTION_RULES` name; a clear error for any other value."""
    if not isinstance(motion_rule, str) or motion_rule not in MOTION_RULES:
        valid = ", ".join(repr(name) for name in MOTION_RULES)
        raise InvalidInputError(f"motion_rule must be one of {valid}, got {motion_rule!r}")
    return MOTION_RULES[motion_rule]


@njit(cache=True, error_model="numpy")
def _rho_direction(out_f, rho, direction):
    """The paper's Rho (mm) and the direction of travel (deg from straight ahead, 0 when Rho is 0) of each gait."""
    for b in range(out_f.shape[0]):
        dx, dy = out_f[b, 0], out_f[b, 1]
        rho[b] = math.sqrt(dx * dx + dy * dy)
        direction[b] = atan2(-dx, dy) * _DEG if rho[b] > 0.0 else 0.0


def _summary(out_f: np.ndarray, out_i: np.ndarray) -> CycleSummary:
    dx, dy = out_f[:, 0], out_f[:, 1]
    rho, direction = np.empty(out_f.shape[0]), np.empty(out_f.shape[0])
    _rho_direction(out_f, rho, direction)
    inc = out_i[:, 1]
    poses = np.maximum(inc, 1)
    return CycleSummary(
        dx_mm=dx.copy(),
        dy_mm=dy.copy(),
        rho_mm=rho,
        direction_deg=direction,
        heading_change_deg=np.rad2deg(out_f[:, 2]),
        height_mean_mm=out_f[:, 3].copy(),
        height_std_mm=out_f[:, 4].copy(),
        slide_mm=out_f[:, 5].copy(),
        steps=out_i[:, 0].copy(),
        increments=inc.copy(),
        unstable_fraction=out_i[:, 2] / poses,
    )


def evaluate_gaits(robot, states, motion_rule: str = "paper") -> CycleSummary:
    """Simulate a whole population: one closed cycle per gait, in parallel.

    Args:
        robot: a :class:`hexlab.Robot`.
        states: ``(B, 18, 9)`` int LUTs (or one ``(18, 9)`` LUT, a batch of one).
        motion_rule: how the body turns between increments, a :data:`MOTION_RULES`
            name: ``"paper"`` (eqs. 13-15) or ``"rigid"`` (least-squares fit).

    Returns:
        :class:`CycleSummary` of ``B`` gaits.
    """
    return _summary(*_evaluate(robot, states, motion_rule, 3))


def evaluate_gaits_support(robot, states, motion_rule: str = "paper") -> tuple[CycleSummary, np.ndarray]:
    """:func:`evaluate_gaits`, and per leg the cycle's poses with that foot supporting, from the same walk.

    Returns:
        the :class:`CycleSummary` and ``(B, 6)`` int counts (legs FR, MR, RR, FL, ML,
        RL) over the ``max(increments, 1)`` poses its height statistics average
        over; counts / poses is each leg's duty factor.
    """
    out_f, out_i = _evaluate(robot, states, motion_rule, 9)
    return _summary(out_f, out_i), out_i[:, 3:].copy()


def _evaluate(robot, states, motion_rule: str, columns: int) -> tuple[np.ndarray, np.ndarray]:
    rule = motion_rule_code(motion_rule)
    arr = check_states(states, n_states=robot.states)
    arr = np.ascontiguousarray(arr.reshape(-1, 18, 9))
    out_f = np.empty((arr.shape[0], 6))
    out_i = np.empty((arr.shape[0], columns), dtype=np.int64)  # steps, increments, unstable[, support counts]
    batch_kernel = _evaluate_serial if arr.shape[0] < SERIAL_BELOW_GAITS else _evaluate_parallel
    batch_kernel(arr, *_kernel_args(robot), rule, out_f, out_i)
    return out_f, out_i


@dataclass(frozen=True)
class Trajectory:
    """Every increment of a walk (``T`` poses: neutral, lead-in, then the cycles).

    ==================  ==================  ============================================
    field               shape / unit        meaning
    ==================  ==================  ============================================
    states              (T, 18) int         servo states of each pose
    points              (T, 6, 4, 3) mm     world coordinates of every leg point
    support             (T, 6) bool         feet on the ground
    triangle            (T, 3) int          legs of the chosen support triangle; -1 rows for none
    x_mm, y_mm          (T,) mm             body centre on the ground (x right, y ahead)
    heading_deg         (T,) deg            heading, CCW (left) +, not wrapped
    height_mm           (T,) mm             eq. 12 body height
    tilt_deg            (T,) deg            phi
    tilt_direction_deg  (T,) deg            theta, from straight ahead, CCW +
    stable              (T,) bool           centre inside the support triangle
    target_position     (T,) int            LUT column (0..8) being moved to; -1 at start
    cycle_start         int                 index of the first pose at position 1
    increments_per_cycle int                poses per cycle
    cycles              int                 closed cycles walked
    ==================  ==================  ============================================
    """

    states: np.ndarray
    points: np.ndarray
    support: np.ndarray
    triangle: np.ndarray
    x_mm: np.ndarray
    y_mm: np.ndarray
    heading_deg: np.ndarray
    height_mm: np.ndarray
    tilt_deg: np.ndarray
    tilt_direction_deg: np.ndarray
    stable: np.ndarray
    target_position: np.ndarray
    cycle_start: int
    increments_per_cycle: int
    cycles: int

    def __len__(self) -> int:
        return int(self.states.shape[0])

    def cycle_ends(self) -> np.ndarray:
        """Indices of the poses that end each cycle (back at position 1)."""
        return self.cycle_start + self.increments_per_cycle * np.arange(1, self.cycles + 1)

    def cycle_positions(self) -> np.ndarray:
        """``(cycles, 2)`` mm: the body at the end of each cycle, in the first cycle's frame.

        The frame eq. 16 uses (:func:`hexlab.extrapolate_path`): origin at the
        body's position at LUT position 1, ``+y`` along its heading there.
        """
        c0, ends = self.cycle_start, self.cycle_ends()
        s, c = (float(v) for v in sin_cos_array(np.deg2rad(self.heading_deg[c0])))
        ex, ey = self.x_mm[ends] - self.x_mm[c0], self.y_mm[ends] - self.y_mm[c0]
        return np.stack([c * ex + s * ey, -s * ex + c * ey], axis=-1)


@dataclass(frozen=True)
class Simulation:
    """Result of :func:`simulate`: the increments and the per-cycle summary (a batch of one)."""

    gait: Gait
    cycles: int
    trajectory: Trajectory
    summary: CycleSummary


def simulate(robot, gait: Gait, cycles: int = 1, motion_rule: str = "paper") -> Simulation:
    """Walk ``gait`` from the neutral pose through the lead-in and ``cycles`` cycles.

    Args:
        robot: a :class:`hexlab.Robot`.
        gait: a :class:`hexlab.Gait` (or an ``(18, 9)`` state array).
        cycles: number of closed cycles (>= 1).
        motion_rule: a :data:`MOTION_RULES` name, as for :func:`evaluate_gaits`.

    Returns:
        :class:`Simulation` with every increment (world frame) and the summary of
        one cycle.
    """
    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or not 1 <= cycles <= 10_000:
        raise InvalidInputError(f"cycles must be an integer in 1..10000, got {cycles!r}")
    rule = motion_rule_code(motion_rule)
    if not isinstance(gait, Gait):
        gait = Gait(np.asarray(gait))
    states = np.ascontiguousarray(check_states(gait.states, n_states=robot.states))
    start, table, geom, step, zero, base = _kernel_args(robot)
    lead, per_cycle = count_increments(states, start)
    T = 1 + lead + cycles * per_cycle
    rec_states = np.empty((T, 18), dtype=np.int64)
    rec_points = np.empty((T, 6, 4, 3))
    rec_support = np.empty((T, 6), dtype=np.bool_)
    rec_scalars = np.empty((T, _N_REC))
    rec_target = np.empty(T, dtype=np.int64)
    rec_triangle = np.empty(T, dtype=np.int64)
    result = walk_kernel(states, start, table, geom, step, zero, base, int(cycles), rule,
                         rec_states, rec_points, rec_support, rec_scalars, rec_target, rec_triangle, np.empty(0, dtype=np.int64),
                         workspace())
    out_f = np.array([result[:6]], dtype=np.float64)
    out_i = np.array([result[6:]], dtype=np.int64)
    triangle = np.where(rec_triangle[:, None] >= 0, _TRIANGLES[rec_triangle], -1)  # the walk's own choice
    tilt, direction = tilt_from_normal(rec_scalars[:, 4:7])
    trajectory = Trajectory(
        states=rec_states,
        points=rec_points,
        support=rec_support,
        triangle=triangle,
        x_mm=rec_scalars[:, 0].copy(),
        y_mm=rec_scalars[:, 1].copy(),
        heading_deg=np.rad2deg(rec_scalars[:, 2]),
        height_mm=rec_scalars[:, 3].copy(),
        tilt_deg=tilt,
        tilt_direction_deg=direction,
        stable=rec_scalars[:, 7] > 0.5,
        target_position=rec_target,
        cycle_start=int(lead),
        increments_per_cycle=int(per_cycle),
        cycles=int(cycles),
    )
    return Simulation(gait=gait, cycles=int(cycles), trajectory=trajectory, summary=_summary(out_f, out_i))
