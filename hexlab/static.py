"""The static model (paper §2.1): support triangle, tilt, rotation onto the ground, height.

Given body-frame leg points (:mod:`hexlab.kinematics`), find the plane the robot
rests on and express the pose in the *ground frame*: the support plane is
``z = 0``, the centre of mass (the body origin, assumption 2) is at ``(0, 0, h)``.

Algorithm (equivalent to the paper's iteration, but closed-form and deterministic):

1. Every triangle of three feet (20 of them) is a candidate support plane, with
   its normal ``n`` pointing up (towards the body).
2. A candidate is *admissible* when no other foot is below its plane by more
   than ``CONTACT_TOL_MM`` -- the paper's "iterate until all feet are at
   Z >= 0", solved directly: only lower-hull facets of the feet qualify.
3. An admissible candidate is *stable* when the centre of mass, projected along
   ``n`` onto the plane, lies in the triangle (barycentric test, eq. 3:
   ``u >= 0, v >= 0, u + v <= 1``, to ``BARY_TOL``).
4. Choice (the paper's "three lowest feet first, then substitutes"): the stable
   candidate whose three feet are lowest in the body frame (smallest sum of z);
   ties (within ``1e-6`` mm, e.g. coplanar feet) go to the triangle containing
   the centre most deeply (largest smallest barycentric coordinate), then to the
   triangle furthest forward (largest sum of y), then to the first in leg order.
   The first three criteria are unchanged by mirroring the robot across its
   forward axis, so a mirrored pose chooses the mirrored triangle; only a pose
   balanced on a knife edge across that axis (two mirror-image triangles tied on
   all three) falls through to leg order.
5. If no candidate is stable the robot would tip over. The pose is flagged
   ``stable = False`` and the admissible candidate closest to containing the
   centre (largest smallest barycentric coordinate) is used. If no candidate is
   admissible at all (degenerate feet), the level plane through the lowest foot
   is used. Either way the result is finite: a batch never raises or yields NaN
   for one bad pose.

Two searches give this answer bit for bit: :func:`choose_support` tries the
candidates from a hint outwards (the walk, where the previous increment's
triangle usually wins) and :func:`choose_support_all` works out all 20 at once,
four per vector instruction (the static model, where nothing hints).

Tilt ``phi`` is the angle between ``n`` and the body's ``z`` axis, tilt
direction ``theta`` the azimuth of ``n`` in the body frame (eqs. 4-6's spherical
coordinates; :func:`tilt_from_normal`). The pose is turned by the smallest rotation taking ``n`` to
``+z`` (Rodrigues; equivalent to eqs. 7-11's change of axes) and lifted by the
centre's height ``h = -n . foot`` above the plane. Height (eq. 12) is
``BaseHeight + h``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numba import prange

from hexlab.jit import inline, kernel, njit
from hexlab.kinematics import CHUNK, as_angle_batch, check_finite, leg_angles, leg_points, points_from_trig, sin_cos_all
from hexlab.trig import atan2

#: A foot within this distance of the support plane is on the ground (mm).
CONTACT_TOL_MM = 1e-6
#: Barycentric coordinates down to ``-BARY_TOL`` count as inside (centre on an edge).
BARY_TOL = 1e-9
_KEY_TOL = 1e-6
_TIE_TOL = 1e-12
_DEGENERATE = 1e-9
#: Batches smaller than this run on the calling thread: starting the worker threads costs
#: more than the work, and on a busy machine waiting for them costs milliseconds.
SERIAL_BELOW_POSES = 256

_TRIANGLES = np.array([(i, j, k) for i in range(6) for j in range(i + 1, 6) for k in range(j + 1, 6)], dtype=np.int64)
_OTHER = np.array([[m not in t for t in _TRIANGLES] for m in range(6)])  # (6, 20): foot m is not a vertex of t
_WORK_ROWS = 16  # rows of the support search's scratch: see _planes


@inline
def _candidate(feet, i, j, k):
    """The plane through feet ``i, j, k`` of ``feet (6, 3)`` mm.

    Returns ``(admissible, nx, ny, nz, c, depth)``: whether the plane is a
    non-degenerate, non-vertical lower-hull facet (no foot below it), its upward
    unit normal, its offset ``n . foot`` and the smallest barycentric coordinate
    of the centre's projection ``c n`` (eq. 3; ``>= -BARY_TOL`` is stable).
    """
    ax, ay, az = feet[i, 0], feet[i, 1], feet[i, 2]
    ux, uy, uz = feet[j, 0] - ax, feet[j, 1] - ay, feet[j, 2] - az
    vx, vy, vz = feet[k, 0] - ax, feet[k, 1] - ay, feet[k, 2] - az
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    if norm < _DEGENERATE:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    if nz < 0.0:
        nx, ny, nz = -nx, -ny, -nz
    nx, ny, nz = nx / norm, ny / norm, nz / norm
    if nz < _DEGENERATE:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    c = nx * ax + ny * ay + nz * az
    for m in range(6):
        if m != i and m != j and m != k:
            if nx * feet[m, 0] + ny * feet[m, 1] + nz * feet[m, 2] - c < -CONTACT_TOL_MM:
                return False, 0.0, 0.0, 0.0, 0.0, 0.0
    return True, nx, ny, nz, c, _depth(ax, ay, az, ux, uy, uz, vx, vy, vz, nx, ny, nz, c)


@inline
def _depth(ax, ay, az, ux, uy, uz, vx, vy, vz, nx, ny, nz, c):
    """Eq. 3: the smallest barycentric coordinate of the centre's projection ``P = c n`` in the triangle
    ``a, a + u, a + v`` (mm); without a branch, so that :func:`_planes` vectorises it."""
    wx, wy, wz = c * nx - ax, c * ny - ay, c * nz - az
    d00 = ux * ux + uy * uy + uz * uz
    d01 = ux * vx + uy * vy + uz * vz
    d11 = vx * vx + vy * vy + vz * vz
    d20 = wx * ux + wy * uy + wz * uz
    d21 = wx * vx + wy * vy + wz * vz
    den = d00 * d11 - d01 * d01
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    u = 1.0 - v - w
    vw = v if v < w else w
    return u if u < vw else vw


@inline
def _lowest_foot(feet):
    """The leg (0..5) of the lowest foot of ``feet (6, 3)``, the first on a tie."""
    low = 0
    for m in range(1, 6):
        if feet[m, 2] < feet[low, 2]:
            low = m
    return low


@inline
def _prefer(key, depth, ahead, best_key, best_depth, best_ahead):
    """Rule 4 for candidates taken in list order: does a stable candidate replace the best so far?"""
    if key < best_key - _KEY_TOL:
        return True
    if key <= best_key + _KEY_TOL:
        if depth > best_depth + _TIE_TOL:
            return True
        if depth >= best_depth - _TIE_TOL and ahead > best_ahead + _KEY_TOL:
            return True
    return False


@inline
def _keys(feet):
    """The 20 candidates' keys, in ``_TRIANGLES`` order: the sums of their feet's z (mm), left to right."""
    z0, z1, z2, z3, z4, z5 = feet[0, 2], feet[1, 2], feet[2, 2], feet[3, 2], feet[4, 2], feet[5, 2]
    return (z0 + z1 + z2, z0 + z1 + z3, z0 + z1 + z4, z0 + z1 + z5, z0 + z2 + z3, z0 + z2 + z4, z0 + z2 + z5,
            z0 + z3 + z4, z0 + z3 + z5, z0 + z4 + z5, z1 + z2 + z3, z1 + z2 + z4, z1 + z2 + z5, z1 + z3 + z4,
            z1 + z3 + z5, z1 + z4 + z5, z2 + z3 + z4, z2 + z3 + z5, z2 + z4 + z5, z3 + z4 + z5)


_ALL_TRIED = (1 << 20) - 1


@kernel
def choose_support(feet, hint=-1):
    """The support plane of ``feet (6, 3)`` mm by the module's rules 1-5.

    Returns ``(t, nx, ny, nz, c, stable)`` with ``t`` the index of the triangle
    in ``_TRIANGLES``, or -1 for the level plane through the lowest foot (no
    admissible triangle). ``hint`` is a triangle index likely to be the answer
    (the walk passes the previous increment's); it changes how many candidates
    are tried, never the answer.

    The answer is that of rule 4 applied to all 20 candidates one by one in list
    order (the loop ``tests/test_static.py`` keeps as the oracle), found by trying
    fewer. Only candidates keyed at most a threshold ``T`` are tried; ``T`` starts
    at the hint's key (or the lowest key) plus ``2 _KEY_TOL`` and is raised until
    the highest stable key tried, ``G``, has ``G + 2 _KEY_TOL <= T``. Then every
    stable candidate keyed at most ``G`` has been tried and none is keyed in
    ``(G, G + 2 _KEY_TOL]``. Rule 4 lets no candidate keyed above ``G + _KEY_TOL``
    replace one keyed at most ``G`` and lets any of the latter replace any of the
    former, so the untried candidates cannot change the in-order answer: it is
    rule 4 in list order over the stable candidates tried. On the walk's poses
    about 4 of the 20 candidates are tried. Rule 4 is applied as the stable
    candidates are found; only when a later pass finds one earlier in the list
    are they gone through again in list order.
    """
    tried = 0  # bit t: candidate t has been tried
    stable_bits = 0
    n_stable = 0
    top = -1e300  # the highest stable key tried
    snx = sny = sc = 0.0
    snz = 1.0
    last_t = -1  # the last stable candidate found
    fall = -1
    fall_depth = -1e300
    fnx = fny = fc = 0.0
    fnz = 1.0
    in_order = True  # the stable candidates were found in list order
    b_t = -1  # rule 4 over the stable candidates found, in the order found
    b_key = b_depth = b_ahead = bnx = bny = bc = 0.0
    bnz = 1.0
    keys = _keys(feet)
    if hint >= 0:
        limit = keys[hint] + 2.0 * _KEY_TOL
    else:  # up to the lowest key
        limit = min(keys) + 2.0 * _KEY_TOL
    while True:
        for t in range(20):  # the candidates keyed at most the limit, not tried yet, in list order
            if (tried >> t) & 1 or keys[t] > limit:
                continue
            tried |= 1 << t
            i, j, k = _TRIANGLES[t, 0], _TRIANGLES[t, 1], _TRIANGLES[t, 2]
            ok, nx, ny, nz, c, depth = _candidate(feet, i, j, k)
            if not ok:
                continue
            if depth >= -BARY_TOL:
                stable_bits |= 1 << t
                n_stable += 1
                top = max(top, keys[t])
                in_order = in_order and t > last_t
                ahead = feet[i, 1] + feet[j, 1] + feet[k, 1]
                if b_t < 0 or _prefer(keys[t], depth, ahead, b_key, b_depth, b_ahead):  # rule 4 so far
                    b_t, b_key, b_depth, b_ahead = t, keys[t], depth, ahead
                    bnx, bny, bnz, bc = nx, ny, nz, c
                last_t = t
            elif depth > fall_depth or (depth == fall_depth and t < fall):  # rule 5, first in list order
                fall, fall_depth = t, depth
                fnx, fny, fnz, fc = nx, ny, nz, c
        if tried == _ALL_TRIED:
            break
        if n_stable > 0:
            if top + 2.0 * _KEY_TOL <= limit:
                break
            limit = top + 2.0 * _KEY_TOL
        else:  # up to the lowest key not tried
            above = 1e300
            for t in range(20):
                if not (tried >> t) & 1:
                    above = min(above, keys[t])
            limit = above + 2.0 * _KEY_TOL
    if n_stable > 0 and in_order:  # what the list-order loop below would find
        return b_t, bnx, bny, bnz, bc, True
    if n_stable > 0:  # found out of list order: rule 4 over them again, in list order
        best = -1
        best_key = best_depth = best_ahead = 0.0
        for t in range(20):
            if not (stable_bits >> t) & 1:
                continue
            i, j, k = _TRIANGLES[t, 0], _TRIANGLES[t, 1], _TRIANGLES[t, 2]
            ok, nx, ny, nz, c, depth = _candidate(feet, i, j, k)
            ahead = feet[i, 1] + feet[j, 1] + feet[k, 1]
            if best < 0 or _prefer(keys[t], depth, ahead, best_key, best_depth, best_ahead):
                best, best_key, best_depth, best_ahead = t, keys[t], depth, ahead
                snx, sny, snz, sc = nx, ny, nz, c
        return best, snx, sny, snz, sc, True
    if fall >= 0:
        return fall, fnx, fny, fnz, fc, False
    return -1, 0.0, 0.0, 1.0, feet[_lowest_foot(feet), 2], False


def support_work() -> np.ndarray:
    """Scratch for one :func:`choose_support_all` call at a time: ``(16, 20)`` float64."""
    return np.empty((_WORK_ROWS, 20))


@inline
def _planes(feet, work):
    """Rules 1-3 for all 20 candidates of ``feet (6, 3)`` mm at once, into ``work (16, 20)``.

    Column ``t`` is the plane through the feet of ``_TRIANGLES[t]``:

    * rows 0-3: its upward unit normal and offset ``c = n . foot``;
    * row 4: the smallest barycentric coordinate of the centre's projection ``c n`` (eq. 3);
    * row 5: its class, 0 not admissible (degenerate, vertical, or a foot more
      than ``CONTACT_TOL_MM`` below), 1 admissible, 2 admissible and stable
      (``depth >= -BARY_TOL``);
    * rows 6-14: its three feet (x, y, z of each, in leg order);
    * row 15: rule 4's key of a stable candidate (the sum of its feet's z, left
      to right, as :func:`_keys`), inf for the others.

    The arithmetic is :func:`_candidate`'s without a branch, on feet copied into
    rows 6-14 first, so that the loop reads no index and the compiler runs it four
    candidates at a time (AVX2). A vector lane rounds as a scalar does, so every
    number is :func:`_candidate`'s; lanes of degenerate candidates may hold inf
    or nan and are classed 0.
    """
    for t in range(20):
        i, j, k = _TRIANGLES[t, 0], _TRIANGLES[t, 1], _TRIANGLES[t, 2]
        work[6, t], work[7, t], work[8, t] = feet[i, 0], feet[i, 1], feet[i, 2]
        work[9, t], work[10, t], work[11, t] = feet[j, 0], feet[j, 1], feet[j, 2]
        work[12, t], work[13, t], work[14, t] = feet[k, 0], feet[k, 1], feet[k, 2]
    f0x, f0y, f0z = feet[0, 0], feet[0, 1], feet[0, 2]
    f1x, f1y, f1z = feet[1, 0], feet[1, 1], feet[1, 2]
    f2x, f2y, f2z = feet[2, 0], feet[2, 1], feet[2, 2]
    f3x, f3y, f3z = feet[3, 0], feet[3, 1], feet[3, 2]
    f4x, f4y, f4z = feet[4, 0], feet[4, 1], feet[4, 2]
    f5x, f5y, f5z = feet[5, 0], feet[5, 1], feet[5, 2]
    for t in range(20):
        ax, ay, az = work[6, t], work[7, t], work[8, t]
        bz, cz = work[11, t], work[14, t]
        ux, uy, uz = work[9, t] - ax, work[10, t] - ay, bz - az
        vx, vy, vz = work[12, t] - ax, work[13, t] - ay, cz - az
        nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        norm = math.sqrt(nx * nx + ny * ny + nz * nz)
        up = -1.0 if nz < 0.0 else 1.0  # the normal pointing up; a product by +-1 is exact
        nx, ny, nz = (up * nx) / norm, (up * ny) / norm, (up * nz) / norm
        c = nx * ax + ny * ay + nz * az
        below = (((nx * f0x + ny * f0y + nz * f0z - c < -CONTACT_TOL_MM) & _OTHER[0, t])
                 | ((nx * f1x + ny * f1y + nz * f1z - c < -CONTACT_TOL_MM) & _OTHER[1, t])
                 | ((nx * f2x + ny * f2y + nz * f2z - c < -CONTACT_TOL_MM) & _OTHER[2, t])
                 | ((nx * f3x + ny * f3y + nz * f3z - c < -CONTACT_TOL_MM) & _OTHER[3, t])
                 | ((nx * f4x + ny * f4y + nz * f4z - c < -CONTACT_TOL_MM) & _OTHER[4, t])
                 | ((nx * f5x + ny * f5y + nz * f5z - c < -CONTACT_TOL_MM) & _OTHER[5, t]))
        depth = _depth(ax, ay, az, ux, uy, uz, vx, vy, vz, nx, ny, nz, c)
        admissible = (norm >= _DEGENERATE) & (nz >= _DEGENERATE) & ~below
        stable = admissible & (depth >= -BARY_TOL)
        work[0, t], work[1, t], work[2, t], work[3, t], work[4, t] = nx, ny, nz, c, depth
        work[5, t] = 2.0 if stable else 1.0 if admissible else 0.0
        work[15, t] = az + bz + cz if stable else math.inf


@kernel
def choose_support_all(feet, work):
    """The support plane of ``feet (6, 3)`` mm by the module's rules 1-5: :func:`choose_support`'s answer.

    Found another way, bit for bit: all 20 candidates are worked out together
    (:func:`_planes`). When one stable candidate is keyed more than ``2
    _KEY_TOL`` below every other, rule 4 chooses it in any order (it replaces
    any candidate keyed above its key plus ``_KEY_TOL``, and none of those
    replaces it). Otherwise rule 4 goes through the stable ones in list order
    (the loop ``tests/test_static.py`` keeps as the oracle) and, failing any,
    rule 5 through the admissible ones. Faster than :func:`choose_support`
    when nothing hints at the answer (the static model's batches), slower when
    the previous pose does (the walk, where about 4 candidates are tried);
    docs/benchmarks.md has both. ``work`` is a :func:`support_work` array.
    """
    _planes(feet, work)
    low, first = math.inf, -1  # the lowest stable key and the first candidate with it
    for t in range(20):
        if work[15, t] < low:
            low, first = work[15, t], t
    near = 0
    for t in range(20):
        near += work[15, t] <= low + 2.0 * _KEY_TOL
    if near == 1:  # no other stable key within 2 _KEY_TOL: it wins in any order, and nothing else does
        return first, work[0, first], work[1, first], work[2, first], work[3, first], True
    best = -1
    best_key = best_depth = best_ahead = 0.0
    fall = -1
    fall_depth = -1e300
    for t in range(20):
        kind = work[5, t]
        if kind == 2.0:
            ahead = work[7, t] + work[10, t] + work[13, t]
            if best < 0 or _prefer(work[15, t], work[4, t], ahead, best_key, best_depth, best_ahead):
                best, best_key, best_depth, best_ahead = t, work[15, t], work[4, t], ahead
        elif kind == 1.0 and work[4, t] > fall_depth:  # rule 5, first in list order
            fall, fall_depth = t, work[4, t]
    if best < 0:
        best = fall
    if best >= 0:
        return best, work[0, best], work[1, best], work[2, best], work[3, best], work[5, best] == 2.0
    return -1, 0.0, 0.0, 1.0, feet[_lowest_foot(feet), 2], False


@inline
def ground_rotation(nx, ny, nz):
    """Smallest rotation taking ``n`` to ``+z``, row-major 9-tuple: ``R = I + [v]x + [v]x^2 / (1 + n.z)``, ``v = n x z``."""
    vx, vy = ny, -nx
    f = 1.0 / (1.0 + nz)
    return (1.0 - f * vy * vy, f * vx * vy, vy,
            f * vx * vy, 1.0 - f * vx * vx, -vx,
            -vy, vx, 1.0 - f * (vx * vx + vy * vy))


@kernel
def to_ground(body, rot, h, out):
    """``out (6, 4, 3)`` = ``rot`` (a :func:`ground_rotation`) applied to ``body (6, 4, 3)``, lifted by ``h`` mm."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    for leg in range(6):
        for p in range(4):
            x, y, z = body[leg, p, 0], body[leg, p, 1], body[leg, p, 2]
            out[leg, p, 0] = r00 * x + r01 * y + r02 * z
            out[leg, p, 1] = r10 * x + r11 * y + r12 * z
            out[leg, p, 2] = r20 * x + r21 * y + r22 * z + h


@kernel
def solve_support_kernel(body, triangles, out_local, support, tri, work):
    """Static model for one pose.

    Args:
        body: ``(6, 4, 3)`` body-frame points, mm.
        triangles: ``_TRIANGLES`` (``(20, 3)`` int): names the legs of the chosen candidate.
        out_local: ``(6, 4, 3)`` filled with ground-frame points, mm.
        support: ``(6,)`` bool filled: feet on the support plane.
        tri: ``(3,)`` int filled: the chosen triangle.
        work: a :func:`support_work` scratch array.

    Returns:
        ``(h, nx, ny, nz, stable)``: centre height above the plane (mm), the
        body-frame unit normal, and whether the chosen triangle contains the centre.
    """
    feet = body[:, 3, :]
    best, bnx, bny, bnz, bc, stable = choose_support_all(feet, work)
    if best < 0:
        low = _lowest_foot(feet)
        tri[0], tri[1], tri[2] = low, low, low
    else:
        tri[0], tri[1], tri[2] = triangles[best, 0], triangles[best, 1], triangles[best, 2]
    h = -bc
    to_ground(body, ground_rotation(bnx, bny, bnz), h, out_local)
    for leg in range(6):
        support[leg] = abs(out_local[leg, 3, 2]) <= CONTACT_TOL_MM
    return h, bnx, bny, bnz, stable


_DEG = 180.0 / math.pi  # np.rad2deg's factor, the same double


@inline
def tilt_of(nx, ny, nz):
    """Tilt ``phi`` and its direction ``theta`` (deg) of the unit support normal ``n`` (body frame).

    ``phi = atan2(hypot(nx, ny), nz)``, the angle between ``n`` and the body's ``z``
    axis (``arccos nz``, better conditioned near level); ``theta = atan2(-nx, ny)``,
    from straight ahead, counter-clockwise, 0 when level. With :mod:`hexlab.trig`:
    the same bits on every machine.
    """
    tilt = atan2(math.sqrt(nx * nx + ny * ny), nz) * _DEG
    return tilt, (atan2(-nx, ny) * _DEG if tilt > 0.0 else 0.0)


@njit(cache=True, error_model="numpy")
def _tilts(normal, out):
    for b in range(normal.shape[0]):
        out[b, 0], out[b, 1] = tilt_of(normal[b, 0], normal[b, 1], normal[b, 2])


def tilt_from_normal(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`tilt_of` for unit normals ``(B, 3)``: ``(tilt_deg, tilt_direction_deg)``, ``(B,)`` each."""
    out = np.empty((normal.shape[0], 2))
    _tilts(np.ascontiguousarray(normal, dtype=np.float64), out)
    return out[:, 0], out[:, 1]


@kernel
def _static_chunk(lo, hi, angles_deg, geom, triangles, local, support, tri, scalars, stable, work, ang, sines,
                  cosines, body):
    """Static model of poses ``lo:hi``: their trigonometry together (vectorised), then each pose's support.

    ``work`` is a :func:`support_work` array, ``ang``, ``sines`` and ``cosines``
    hold ``18 CHUNK`` values, ``body (6, 4, 3)`` one pose's body-frame points.
    Returns the number of angles that are not finite.
    """
    bad = 0
    for b in range(lo, hi):
        bad += leg_angles(angles_deg[b], geom, ang, 18 * (b - lo))
    sin_cos_all(ang, 18 * (hi - lo), sines, cosines)
    for b in range(lo, hi):
        points_from_trig(geom, sines, cosines, 18 * (b - lo), body)
        h, nx, ny, nz, ok = solve_support_kernel(body, triangles, local[b], support[b], tri[b], work)
        scalars[b, 0] = h
        scalars[b, 1] = nx
        scalars[b, 2] = ny
        scalars[b, 3] = nz
        scalars[b, 4], scalars[b, 5] = tilt_of(nx, ny, nz)
        stable[b] = ok
    return bad


@njit(cache=True)
def _chunk_work():
    return (np.empty((_WORK_ROWS, 20)), np.empty(18 * CHUNK), np.empty(18 * CHUNK), np.empty(18 * CHUNK),
            np.empty((6, 4, 3)))


@njit(cache=True)
def _static_serial(angles_deg, geom, triangles, local, support, tri, scalars, stable):
    work, ang, sines, cosines, body = _chunk_work()
    n = angles_deg.shape[0]
    bad = 0
    for lo in range(0, n, CHUNK):
        bad += _static_chunk(lo, min(n, lo + CHUNK), angles_deg, geom, triangles, local, support, tri, scalars,
                             stable, work, ang, sines, cosines, body)
    return bad


@njit(cache=True, parallel=True)
def _static_parallel(angles_deg, geom, triangles, local, support, tri, scalars, stable):
    n = angles_deg.shape[0]
    bad = 0
    for chunk in prange((n + CHUNK - 1) // CHUNK):
        work, ang, sines, cosines, body = _chunk_work()
        lo = chunk * CHUNK
        bad += _static_chunk(lo, min(n, lo + CHUNK), angles_deg, geom, triangles, local, support, tri, scalars,
                             stable, work, ang, sines, cosines, body)
    return bad


@dataclass(frozen=True)
class StaticPose:
    """The static model's answer for a batch of poses (leading batch shape ``...``).

    ===================  ================  =========================================
    field                shape / unit      meaning
    ===================  ================  =========================================
    points               (..., 6, 4, 3) mm ground frame: support plane z = 0,
                                           centre of mass at (0, 0, height - base)
    support              (..., 6) bool     feet on the ground plane (within tol)
    triangle             (..., 3) int      the chosen support triangle (leg indices)
    normal               (..., 3)          support-plane unit normal, body frame
    tilt_deg             (...) deg         phi: angle of the body from level
    tilt_direction_deg   (...) deg         theta: azimuth of the normal from straight
                                           ahead, CCW + (the side that is raised)
    height_mm            (...) mm          eq. 12: BaseHeight + centre height
    stable               (...) bool        the centre projects inside the triangle
    angles_deg           (..., 18) deg     the servo angles the poses were solved for
    body_points          (..., 6, 4, 3) mm body frame, before tilting (worked out
                                           on first use: most callers need only the
                                           ground frame, and a batch of 200,000
                                           poses would write 115 MB more)
    ===================  ================  =========================================
    """

    points: np.ndarray
    support: np.ndarray
    triangle: np.ndarray
    normal: np.ndarray
    tilt_deg: np.ndarray
    tilt_direction_deg: np.ndarray
    height_mm: np.ndarray
    stable: np.ndarray
    angles_deg: np.ndarray
    robot: Any = field(repr=False, compare=False)

    @cached_property
    def body_points(self) -> np.ndarray:
        """``(..., 6, 4, 3)`` mm: the body-frame points (:func:`hexlab.leg_points` of :attr:`angles_deg`)."""
        return leg_points(self.robot, self.angles_deg)


def static_pose(robot, angles) -> StaticPose:
    """Solve the static model for one pose or a batch.

    Args:
        robot: a :class:`hexlab.Robot`.
        angles: servo angles, degrees, ``(..., 6, 3)`` or ``(..., 18)``; a single
            pose is ``(6, 3)`` or ``(18,)``.

    Returns:
        :class:`StaticPose` with the caller's batch shape.

    Raises:
        InvalidInputError: a shape other than those, or an angle that is not finite.

    >>> import hexlab
    >>> pose = static_pose(hexlab.default_robot(), [0.0] * 18)
    >>> round(float(pose.height_mm), 1), float(pose.tilt_deg), int(pose.support.sum())
    (110.4, 0.0, 6)
    """
    deg, batch = as_angle_batch(angles)
    n = deg.shape[0]
    local = np.empty((n, 6, 4, 3))
    support = np.empty((n, 6), dtype=np.bool_)
    tri = np.empty((n, 3), dtype=np.int64)
    scalars = np.empty((n, 6))  # h, normal, tilt, tilt direction
    stable = np.empty(n, dtype=np.bool_)
    batch_kernel = _static_serial if n < SERIAL_BELOW_POSES else _static_parallel
    check_finite(batch_kernel(deg, robot.kernel_params, _TRIANGLES, local, support, tri, scalars, stable))
    return StaticPose(
        points=local.reshape(*batch, 6, 4, 3),
        support=support.reshape(*batch, 6),
        triangle=tri.reshape(*batch, 3),
        normal=scalars[:, 1:4].reshape(*batch, 3),
        tilt_deg=scalars[:, 4].reshape(batch),
        tilt_direction_deg=scalars[:, 5].reshape(batch),
        height_mm=(robot.base_height_mm + scalars[:, 0]).reshape(batch),
        stable=stable.reshape(batch),
        angles_deg=deg.reshape(*batch, 18),
        robot=robot,
    )
