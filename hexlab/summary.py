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

#: Heading changes smaller than this (radians) use the straight-line limit of eq. 16.
STRAIGHT_LIMIT_RAD = 1e-9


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
    When ``theta2`` is 0 the series is ``(n + 1) Rho e^{i theta1}``, used below
    ``STRAIGHT_LIMIT_RAD`` to avoid dividing 0 by 0.

    Args:
        summary: per-cycle motion of ``B`` gaits.
        cycles: number of cycles ``N >= 1``.

    Returns:
        ``(B, N, 2)`` array of ``(x, y)`` in mm in the frame of the first cycle's
        start; row ``n`` is the position after ``n + 1`` cycles.
    """
    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or cycles < 1:
        raise InvalidInputError(f"cycles must be an integer >= 1, got {cycles!r}")
    step = summary.dx_mm + 1j * summary.dy_mm  # = Rho e^{i theta1}, (B,)
    theta2 = np.deg2rad(summary.heading_change_deg)  # (B,)
    rot = np.exp(1j * theta2)  # (B,)
    straight = np.abs(theta2) < STRAIGHT_LIMIT_RAD
    safe = np.where(straight, 1.0 + 0j, 1.0 - rot)
    # with n1 = arange(1, N + 1): np.where(straight[:, None], n1, (1 - rot[:, None] ** n1) / safe[:, None]),
    # bit for bit, without numpy's temporaries
    series = _integer_powers(rot, cycles)  # (B, N)
    _series(series, safe, straight)  # in place (a compiled call that returns nothing converts nothing back)
    z = step[:, None] * series  # (B, N)
    return np.stack([z.real, z.imag], axis=-1)


#: numpy raises a complex number to an integer power below this by multiplications, from it on with cpow.
_NUMPY_CPOW_FROM = 100


def _integer_powers(z: np.ndarray, cycles: int) -> np.ndarray:
    """``z[:, None] ** arange(1, cycles + 1)`` for a ``(B,)`` complex array, bit for bit numpy's, faster.

    numpy raises a complex ``z`` to an integer power ``n`` with ``0 < n < 100`` by
    binary exponentiation (``z``, ``z*z`` and ``z*(z*z)`` for ``n`` = 1, 2, 3; else
    ``1`` times ``z^(2^k)`` for each set bit ``k`` of ``n``, lowest first, the squares
    ``z^(2^k)`` made by repeated squaring), each product ``(ar br - ai bi, ar bi +
    ai br)`` rounded as written; from 100 on it calls the C library's ``cpow``.
    :func:`_small_powers` makes the same products in the same order, but shares them
    between exponents: the product over the bits of ``n`` below its highest bit ``k``
    is the one made for ``n - 2^k``, so each power below 100 costs one product
    instead of up to 13. Powers from 100 on are left to numpy. ``tests/test_summary.py``
    checks the equality bit for bit.
    """
    z = np.ascontiguousarray(z, dtype=np.complex128)
    out = np.empty((z.shape[0], cycles), dtype=np.complex128)
    _small_powers(z, out)
    if cycles >= _NUMPY_CPOW_FROM:
        out[:, _NUMPY_CPOW_FROM - 1:] = z[:, None] ** np.arange(_NUMPY_CPOW_FROM, cycles + 1)[None, :]
    return out


@njit(cache=True)
def _small_powers(z, out):
    """``out[b, n - 1] = z[b] ** n`` for ``n < 100`` and ``n <= out.shape[1]``, as numpy rounds it."""
    count = min(out.shape[1], _NUMPY_CPOW_FROM - 1)
    squares = np.empty((7, 2))  # z^(2^k), k = 0..6 (2^6 = 64 is the highest bit below 100)
    loop = np.empty((count + 1, 2))  # numpy's binary-exponentiation result for n, from 1 * ...
    for b in range(z.shape[0]):
        ar, ai = z[b].real, z[b].imag
        if ar == 0.0 and ai == 0.0:  # numpy: 0 ** n = 0 for n > 0
            for n in range(count):
                out[b, n] = 0.0
            continue
        squares[0, 0], squares[0, 1] = ar, ai
        k = 1
        while k < 7 and (1 << k) <= count:
            pr, pi = squares[k - 1, 0], squares[k - 1, 1]
            squares[k, 0] = pr * pr - pi * pi
            squares[k, 1] = pr * pi + pi * pr
            k += 1
        loop[0, 0], loop[0, 1] = 1.0, 0.0
        top = 0
        for n in range(1, count + 1):
            if n >= (2 << top):
                top += 1
            lr, li = loop[n - (1 << top), 0], loop[n - (1 << top), 1]
            sr, si = squares[top, 0], squares[top, 1]
            loop[n, 0] = lr * sr - li * si
            loop[n, 1] = lr * si + li * sr
        for n in range(4, count + 1):
            out[b, n - 1] = complex(loop[n, 0], loop[n, 1])
        if count >= 1:
            out[b, 0] = complex(ar, ai)
        if count >= 2:
            out[b, 1] = complex(squares[1, 0], squares[1, 1])
        if count >= 3:
            sr, si = squares[1, 0], squares[1, 1]
            out[b, 2] = complex(ar * sr - ai * si, ar * si + ai * sr)


@njit(cache=True, error_model="numpy")  # IEEE division: x / 0 is inf or nan, as in numpy
def _series(powers, safe, straight):
    """Eq. 16's series in place of ``powers`` (``(B, N)``, ``z^n``): ``n`` where ``straight``, else
    ``(1 - z^n) / safe``, each rounded as numpy's complex subtraction and division round it (Smith's method)."""
    for b in range(powers.shape[0]):
        if straight[b]:
            for n in range(powers.shape[1]):
                powers[b, n] = complex(n + 1, 0.0)
            continue
        sr, si = safe[b].real, safe[b].imag
        big_real = abs(sr) >= abs(si)
        if sr == 0.0 and si == 0.0:  # numpy: (ar / |sr|, ai / |sr|)
            for n in range(powers.shape[1]):
                powers[b, n] = complex((1.0 - powers[b, n].real) / abs(sr), (0.0 - powers[b, n].imag) / abs(sr))
            continue
        if big_real:
            rat = si / sr
            scl = 1.0 / (sr + si * rat)
        else:
            rat = sr / si
            scl = 1.0 / (si + sr * rat)
        for n in range(powers.shape[1]):
            ar, ai = 1.0 - powers[b, n].real, 0.0 - powers[b, n].imag
            if big_real:
                powers[b, n] = complex((ar + ai * rat) * scl, (ai - ar * rat) * scl)
            else:
                powers[b, n] = complex((ar * rat + ai) * scl, (ai * rat - ar) * scl)
