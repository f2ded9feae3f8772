"""Per-cycle motion summary and its extrapolation over many cycles (paper eq. 16).

Frames and units (see docs/model.md):

* world and cycle frames: ``x`` to the robot's right, ``y`` straight ahead, ``z``
  up, millimetres; angles in degrees, counter-clockwise seen from above
  (a positive heading change turns the robot to its left).
* The cycle frame is the world frame re-zeroed at the start of a cycle: the
  robot at the origin, facing ``+y``. Because the model is invariant to where
  the robot stands and which way it faces, every repetition of a closed cycle
  moves the robot by the same displacement expressed in that frame.

The paper's eq. 16 writes positions as complex numbers ``x + iy``, whose
argument is measured from ``+x``. hexlab's ``direction_deg`` is measured from
straight ahead (``+y``), so the complex argument is ``90 deg + direction_deg``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.jit import njit
from hexlab.trig import sin_cos

#: Heading changes smaller than this (radians) use the straight-line limit of eq. 16: only to keep
#: ``sin(theta2 / 2)`` clear of underflow; the closed form is exact to rounding down to it.
STRAIGHT_LIMIT_RAD = 1e-200


@dataclass(frozen=True)
class CycleSummary:
    """What one closed gait cycle does to the robot, for a batch of ``B`` gaits.

    Every field is an array of shape ``(B,)``.

    ==================  =====  ==========================================================
    field               unit   meaning
    ==================  =====  ==========================================================
    dx_mm, dy_mm        mm     displacement over one cycle in the cycle frame
    rho_mm              mm     ``hypot(dx, dy)``: the paper's Rho
    direction_deg       deg    direction of travel from straight ahead, CCW (left) > 0,
                               in (-180, 180]; 0 when ``rho_mm`` is 0
    heading_change_deg  deg    heading change over one cycle, CCW (left) > 0,
                               in (-180, 180]
    height_mean_mm      mm     mean body height (eq. 12) over the cycle's increments
    height_std_mm       mm     population standard deviation of that height
    slide_mm            mm     stance-foot slide: over the cycle's increments, the sum
                               of the horizontal world displacement of every foot
                               supporting in both poses of the increment (0 if the feet
                               stayed planted)
    steps               1      feet leaving the ground in one cycle (the paper's alpha)
    increments          1      servo increments in one cycle
    unstable_fraction   1      share of the cycle's poses with no support triangle
                               containing the centre of mass (the robot would tip)
    ==================  =====  ==========================================================
    """

    dx_mm: np.ndarray
    dy_mm: np.ndarray
    rho_mm: np.ndarray
    direction_deg: np.ndarray
    heading_change_deg: np.ndarray
    height_mean_mm: np.ndarray
    height_std_mm: np.ndarray
    slide_mm: np.ndarray
    steps: np.ndarray
    increments: np.ndarray
    unstable_fraction: np.ndarray

    def __len__(self) -> int:
        return int(self.rho_mm.shape[0])

    def __getitem__(self, index) -> "CycleSummary":
        """Select gaits: ``summary[3:5]``, ``summary[mask]``; an int keeps a batch of one."""
        if isinstance(index, (int, np.integer)):
            index = slice(int(index), int(index) + 1) if index != -1 else slice(-1, None)
        return CycleSummary(**{f.name: getattr(self, f.name)[index] for f in fields(self)})

    def to_dict(self) -> dict[str, list]:
        """Plain lists, for JSON and :class:`pandas.DataFrame`."""
        return {f.name: getattr(self, f.name).tolist() for f in fields(self)}

    @classmethod
    def concatenate(cls, parts: "list[CycleSummary]") -> "CycleSummary":
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)})


def extrapolate_path(summary: CycleSummary, cycles: int) -> np.ndarray:
    """Positions after 1, 2, ..., ``cycles`` repetitions of the cycle (eq. 16).

    Eq. 16 sums a geometric series: cycle ``k`` (from 0) moves the robot by the
    first cycle's displacement turned by ``k`` heading changes, so after
    ``n + 1`` cycles::

        x + iy = Rho e^{i theta1} (1 - e^{i (n+1) theta2}) / (1 - e^{i theta2})

    with ``theta1`` the direction of travel and ``theta2`` the heading change.
    hexlab evaluates the same sum in its closed form without cancellation: with
    ``m = n + 1`` and ``h = theta2 / 2``, ``(1 - e^{i m theta2}) / (1 - e^{i
    theta2}) = e^{i (m - 1) h} sin(m h) / sin(h)``, which tends to ``m`` as
    ``theta2`` goes to 0 (the straight line), used below ``STRAIGHT_LIMIT_RAD``.
    The sines come from :mod:`hexlab.trig`, so the path has the same bits on
    every machine (docs/reproducibility.md).

    Args:
        summary: per-cycle motion of ``B`` gaits.
        cycles: number of cycles ``N >= 1``.

    Returns:
        ``(B, N, 2)`` array of ``(x, y)`` in mm in the frame of the first cycle's
        start; row ``n`` is the position after ``n + 1`` cycles.
    """
    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or cycles < 1:
        raise InvalidInputError(f"cycles must be an integer >= 1, got {cycles!r}")
    dx = np.ascontiguousarray(summary.dx_mm, dtype=np.float64)
    dy = np.ascontiguousarray(summary.dy_mm, dtype=np.float64)
    theta2 = np.ascontiguousarray(np.deg2rad(np.asarray(summary.heading_change_deg, dtype=np.float64)))
    out = np.empty((dx.shape[0], int(cycles), 2))
    _eq16_path(dx, dy, theta2, out)
    return out


@njit(cache=True, error_model="numpy")  # IEEE division (sin h is not 0 above the straight limit)
def _eq16_path(dx, dy, theta2, out):
    """``out (B, N, 2)`` mm: eq. 16's positions, ``(dx + i dy) e^{i (m - 1) h} sin(m h) / sin(h)``, ``h = theta2 / 2``."""
    for b in range(dx.shape[0]):
        sx, sy = dx[b], dy[b]
        if abs(theta2[b]) < STRAIGHT_LIMIT_RAD:
            for n in range(out.shape[1]):
                m = n + 1.0
                out[b, n, 0] = sx * m
                out[b, n, 1] = sy * m
            continue
        h = 0.5 * theta2[b]
        sh, ch = sin_cos(h)
        for n in range(out.shape[1]):
            sm, cm = sin_cos((n + 1.0) * h)
            ratio = sm / sh
            re = (cm * ch + sm * sh) * ratio  # cos((m - 1) h) sin(m h) / sin(h)
            im = (sm * ch - cm * sh) * ratio  # sin((m - 1) h) sin(m h) / sin(h)
            out[b, n, 0] = sx * re - sy * im
            out[b, n, 1] = sx * im + sy * re
