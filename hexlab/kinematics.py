"""Forward kinematics in the body frame (paper eqs. 1-2 and their knee/foot analogues).

The body frame has its origin at the body centre (the centre of mass, paper
assumption 2) in the plane of the pelvis servos; ``x`` right, ``y`` straight
ahead, ``z`` up; millimetres. For leg ``i`` with polar mounting angle
``delta_i`` (from ``+x``) and servo angles ``(gamma, h, k)``::

    pelvis = R (cos d, sin d, 0)                                   eq. 1
    a      = d + pelvis0 + gamma                                   eq. 2: the pelvis angle adds to delta
    hip    = pelvis + coxa  (cos a, sin a, 0)                      eq. 2
    e1     = hip0 + h                                              femur elevation
    knee   = hip    + femur (cos e1 cos a, cos e1 sin a, sin e1)
    e2     = e1 + knee0 + k                                        tibia elevation
    foot   = knee   + tibia (cos e2 cos a, cos e2 sin a, sin e2)

This is the "body sitting on the ground" stage of §2.1: feet may be at any
height; :mod:`hexlab.static` then finds the support plane.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from hexlab.errors import InvalidInputError
from hexlab.jit import inline, kernel, njit
from hexlab.trig import sin_cos

#: Points per leg, in order.
POINT_NAMES: tuple[str, ...] = ("pelvis", "hip", "knee", "foot")
_PELVIS = 13  # geom[13:19], geom[19:25]: the pelvis joints' x, y (mm), Robot.kernel_params
_INTACT = 25  # the intact robot's geometry values; a damaged robot's follow (hexlab.damage)


@inline
def _leg_lengths(geom, leg):
    """Femur and tibia of ``leg`` (mm), scaled when ``geom`` is a damaged robot's (:mod:`hexlab.damage`)."""
    femur, tibia = geom[2], geom[3]
    if geom.shape[0] > _INTACT:
        femur *= geom[_INTACT + leg]
        tibia *= geom[_INTACT + 6 + leg]
    return femur, tibia


@inline
def _servo_angle(geom, servo, commanded):
    """The angle (rad) servo ``servo`` (0..17) is at: ``commanded``, unless a damaged ``geom`` holds it stuck."""
    if geom.shape[0] > _INTACT and not math.isnan(geom[_INTACT + 12 + servo]):
        return geom[_INTACT + 12 + servo]
    return commanded


@kernel
def leg_points_kernel(angles_rad, geom, out):
    """Fill ``out (6, 4, 3)`` with body-frame points for ``angles_rad (18,)``.

    ``geom`` is ``Robot.kernel_params`` (25 values), or 55 for a damaged robot
    (:mod:`hexlab.damage`): 6 femur scales, 6 tibia scales and 18 stuck servo
    angles in rad (NaN: the servo follows its command) appended.
    """
    pelvis0, hip0, knee0 = geom[4], geom[5], geom[6]
    for leg in range(6):
        d = geom[7 + leg]
        femur, tibia = _leg_lengths(geom, leg)
        g = _servo_angle(geom, 3 * leg, angles_rad[3 * leg])
        h = _servo_angle(geom, 3 * leg + 1, angles_rad[3 * leg + 1])
        k = _servo_angle(geom, 3 * leg + 2, angles_rad[3 * leg + 2])
        a = d + pelvis0 + g
        e1 = hip0 + h
        e2 = e1 + knee0 + k
        sa, ca = sin_cos(a)
        s1, c1 = sin_cos(e1)
        s2, c2 = sin_cos(e2)
        leg_from_trig(geom, leg, femur, tibia, ca, sa, c1, s1, c2, s2, out)


@inline
def leg_from_trig(geom, leg, femur, tibia, ca, sa, c1, s1, c2, s2, out):
    """``out[leg] (4, 3)`` mm: eqs. 1-2's points of ``leg`` from the cosines and sines of its angles ``a, e1, e2``."""
    coxa = geom[1]
    px, py = geom[_PELVIS + leg], geom[_PELVIS + 6 + leg]
    hx, hy = px + coxa * ca, py + coxa * sa
    kx, ky, kz = hx + femur * c1 * ca, hy + femur * c1 * sa, femur * s1
    out[leg, 0, 0], out[leg, 0, 1], out[leg, 0, 2] = px, py, 0.0
    out[leg, 1, 0], out[leg, 1, 1], out[leg, 1, 2] = hx, hy, 0.0
    out[leg, 2, 0], out[leg, 2, 1], out[leg, 2, 2] = kx, ky, kz
    out[leg, 3, 0] = kx + tibia * c2 * ca
    out[leg, 3, 1] = ky + tibia * c2 * sa
    out[leg, 3, 2] = kz + tibia * s2


DEG_TO_RAD = math.pi / 180.0  # np.deg2rad's factor, the same double: x * DEG_TO_RAD is np.deg2rad(x) bit for bit


@inline
def leg_angles(angles_deg, geom, out, at):
    """``out[at:at + 18]`` rad: the angles ``a, e1, e2`` of each leg (leg-major) whose sines and cosines
    eqs. 1-2 take, for servo angles ``angles_deg (18,)`` deg; :func:`leg_points_kernel`'s sums, in its order.

    Returns the number of inputs that are not finite (an input check that costs nothing).
    """
    pelvis0, hip0, knee0 = geom[4], geom[5], geom[6]
    bad = 0
    for leg in range(6):
        g = _servo_angle(geom, 3 * leg, angles_deg[3 * leg] * DEG_TO_RAD)
        h = _servo_angle(geom, 3 * leg + 1, angles_deg[3 * leg + 1] * DEG_TO_RAD)
        k = _servo_angle(geom, 3 * leg + 2, angles_deg[3 * leg + 2] * DEG_TO_RAD)
        e1 = hip0 + h
        out[at + 3 * leg] = geom[7 + leg] + pelvis0 + g
        out[at + 3 * leg + 1] = e1
        out[at + 3 * leg + 2] = e1 + knee0 + k
    for s in range(18):
        v = angles_deg[s]
        bad += not (v - v == 0.0)  # NaN for NaN and infinities
    return bad


@kernel
def sin_cos_all(angles, count, sines, cosines):
    """``sines[i], cosines[i]`` of ``angles[i]`` for ``i < count``: one loop the compiler vectorises."""
    for i in range(count):
        sines[i], cosines[i] = sin_cos(angles[i])


@inline
def points_from_trig(geom, sines, cosines, at, out):
    """``out (6, 4, 3)`` mm: eqs. 1-2's points from the sines and cosines of :func:`leg_angles` at ``at``."""
    for leg in range(6):
        femur, tibia = _leg_lengths(geom, leg)
        i = at + 3 * leg
        leg_from_trig(geom, leg, femur, tibia, cosines[i], sines[i], cosines[i + 1], sines[i + 1],
                      cosines[i + 2], sines[i + 2], out)


#: Poses per task of the batched kernels: their trigonometry is worked out together (18 angles each).
CHUNK = 64


@njit(cache=True, parallel=True, error_model="numpy")
def _leg_points_batch(angles_deg, geom, out):
    n = angles_deg.shape[0]
    bad = 0
    for chunk in prange((n + CHUNK - 1) // CHUNK):
        ang, sines, cosines = np.empty(CHUNK * 18), np.empty(CHUNK * 18), np.empty(CHUNK * 18)
        lo, hi = chunk * CHUNK, min(n, (chunk + 1) * CHUNK)
        for b in range(lo, hi):
            bad += leg_angles(angles_deg[b], geom, ang, 18 * (b - lo))
        sin_cos_all(ang, 18 * (hi - lo), sines, cosines)
        for b in range(lo, hi):
            points_from_trig(geom, sines, cosines, 18 * (b - lo), out[b])
    return bad


@njit(cache=True)
def _leg_tables_kernel(geom, grid_rad, pelvis, femur_t, tibia_t):
    """Fill the tables of :func:`leg_tables` with the terms of :func:`leg_points_kernel`, for each state."""
    coxa = geom[1]
    pelvis0, hip0, knee0 = geom[4], geom[5], geom[6]
    n = grid_rad.shape[0]
    for leg in range(6):
        d = geom[7 + leg]
        femur, tibia = _leg_lengths(geom, leg)
        px, py = geom[_PELVIS + leg], geom[_PELVIS + 6 + leg]
        for i in range(n):
            g = _servo_angle(geom, 3 * leg, grid_rad[i])
            a = d + pelvis0 + g
            sa, ca = sin_cos(a)
            pelvis[leg, i, 0], pelvis[leg, i, 1] = px + coxa * ca, py + coxa * sa
            pelvis[leg, i, 2], pelvis[leg, i, 3] = ca, sa
        for i in range(n):
            h = _servo_angle(geom, 3 * leg + 1, grid_rad[i])
            e1 = hip0 + h
            s1, c1 = sin_cos(e1)
            femur_t[leg, i, 0], femur_t[leg, i, 1] = femur * c1, femur * s1
            for j in range(n):
                k = _servo_angle(geom, 3 * leg + 2, grid_rad[j])
                e2 = e1 + knee0 + k
                s2, c2 = sin_cos(e2)
                tibia_t[leg, i, j, 0], tibia_t[leg, i, j, 1] = tibia * c2, tibia * s2


@inline
def table_foot(tables, cur, leg, out):
    """``out[leg] (3,)`` mm: the body-frame foot of ``leg`` at states ``cur (18,)``, from :func:`leg_tables`.

    The sums and products of :func:`leg_points_kernel`, in its order, so the
    foot is bit for bit the computed one.
    """
    pelvis, femur, tibia = tables
    g, h, k = np.uint64(cur[3 * leg]), np.uint64(cur[3 * leg + 1]), np.uint64(cur[3 * leg + 2])  # states >= 0
    ca, sa = pelvis[leg, g, 2], pelvis[leg, g, 3]
    fc, tc = femur[leg, h, 0], tibia[leg, h, k, 0]
    out[leg, 0] = pelvis[leg, g, 0] + fc * ca + tc * ca
    out[leg, 1] = pelvis[leg, g, 1] + fc * sa + tc * sa
    out[leg, 2] = femur[leg, h, 1] + tibia[leg, h, k, 1]


_LEG_TABLES: dict = {}  # geometry -> tables, the few most recent robots
_LEG_TABLES_KEPT = 8


def leg_tables(robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-leg terms of eqs. 1-2 for every servo state, for the walk to look feet up.

    ``S = robot.states``; angles are the walk's, ``step * (state - zero)`` rad.

    Returns:
        ``pelvis (6, S, 4)``: the hip joint's x, y (mm) and the leg's ``cos a``,
        ``sin a`` per pelvis state; ``femur (6, S, 2)``: ``femur cos e1``,
        ``femur sin e1`` (mm) per hip state; ``tibia (6, S, S, 2)``: ``tibia cos
        e2``, ``tibia sin e2`` (mm) per (hip, knee) state. :func:`table_foot`
        combines them into the foot. About 40 kB for 20 states (the whole foot
        per state triple would be 1.2 MB, more than this machine's L2 cache per
        core), built once per robot geometry.
    """
    step = math.radians(robot.step_deg)
    key = (robot.kernel_params.tobytes(), robot.states, step, robot.zero_state)
    tables = _LEG_TABLES.get(key)
    if tables is None:
        n = robot.states
        grid = step * (np.arange(n, dtype=np.int64) - robot.zero_state)
        tables = (np.empty((6, n, 4)), np.empty((6, n, 2)), np.empty((6, n, n, 2)))
        _leg_tables_kernel(robot.kernel_params, grid, *tables)
        for table in tables:
            table.setflags(write=False)
        if len(_LEG_TABLES) >= _LEG_TABLES_KEPT:
            del _LEG_TABLES[next(iter(_LEG_TABLES))]
        _LEG_TABLES[key] = tables
    return tables


def as_angle_batch(angles, name: str = "angles") -> tuple[np.ndarray, tuple[int, ...]]:
    """Check the shape of servo angles; return them as ``(B, 18)`` float64 degrees and the caller's batch shape.

    Accepts ``(..., 6, 3)`` or ``(..., 18)`` degrees. Finiteness is checked by the
    kernels, which count the inputs that are not finite as they read them
    (:func:`check_finite`).
    """
    arr = np.asarray(angles, dtype=np.float64)
    if arr.ndim >= 2 and arr.shape[-2:] == (6, 3):
        batch = arr.shape[:-2]
    elif arr.ndim >= 1 and arr.shape[-1] == 18:
        batch = arr.shape[:-1]
    else:
        raise InvalidInputError(f"{name} must have shape (..., 6, 3) or (..., 18) in degrees, got {arr.shape}")
    return np.ascontiguousarray(arr.reshape(-1, 18)), batch


def check_finite(bad: int, name: str = "angles") -> None:
    """The error for a batch in which a kernel counted ``bad`` inputs that are not finite."""
    if bad:
        raise InvalidInputError(f"{name} must be finite, got NaN or infinity")


def leg_points(robot, angles) -> np.ndarray:
    """Body-frame coordinates of every leg point.

    Args:
        robot: a :class:`hexlab.Robot`.
        angles: servo angles in degrees, ``(..., 6, 3)`` (leg, joint) or ``(..., 18)``.

    Returns:
        ``(..., 6, 4, 3)`` mm: leg, point (pelvis, hip, knee, foot), xyz.

    >>> import hexlab
    >>> p = leg_points(hexlab.default_robot(), [0.0] * 18)
    >>> round(float(p[1, 3, 0]), 1), round(float(p[1, 3, 2]), 1)   # MR foot: x, z
    (307.0, -59.4)
    """
    deg, batch = as_angle_batch(angles)
    out = np.empty((deg.shape[0], 6, 4, 3))
    check_finite(_leg_points_batch(deg, robot.kernel_params, out))
    return out.reshape(*batch, 6, 4, 3)
