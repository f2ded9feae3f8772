"""hexlab's own sine, cosine and arctangent: the same bits on every CPU.

The model's kernels and the fitness strategies call these instead of the C
library's ``sin``/``cos``/``atan2`` or numpy's transcendental loops. Those pick
their code by the CPU they run on (glibc has an FMA build, numpy has AVX2 and
AVX-512 loops), so their last bits differ between machines, and a last bit can
change a discrete decision of the model or a GA's tournament
(docs/reproducibility.md). These functions are built only from IEEE 754's
correctly rounded operations (``+ - * /``, ``sqrt``, comparisons and selects),
written out in a fixed order, and numba does not fuse a multiply and an add
unless asked to (``fastmath``): every machine that follows IEEE 754 rounds each
step the same way, so they give the same bits everywhere. They have no branch
that depends on data except selects, so a loop of them vectorises.

Method (documented error: ``tests/test_trig.py`` measures it against mpmath)::

    sin, cos   x = k pi/2 + r, |r| <= pi/4   (k rounded to nearest; pi/2 in three
               parts of 33, 33 and 53 bits, Cody & Waite, so k pi/2 is exact
               for |k| < 2^20, i.e. |x| < 1.6e6 rad);
               sin r = r + r^3 P(r^2), cos r = 1 - (r^2/2 - r^4 Q(r^2)), P and Q
               of degree 6 and 5 fitted at Chebyshev nodes (their truncation
               errors are below 1e-20 and 5e-19); k mod 4 picks +-sin r or +-cos r.
               Error at most 1.5 ulp for |x| <= 4 pi (the model's angles), 2 ulp
               for |x| < 1.6e6 rad (the reduction's rounding); beyond that, still
               the same bits on every machine but less accurate.
    atan2      by symmetry to t = min(|x|,|y|) / max(|x|,|y|) in [0, 1]; above
               tan(pi/8), atan t = pi/4 + atan u with u = (min - max)/(min + max)
               (one division either way); then atan u = u + u^3 A(u^2), A of
               degree 10 fitted at Chebyshev nodes on |u| <= tan(pi/8)
               (truncation error below 1e-17).
    Polynomials are evaluated by Estrin's scheme (short dependency chains: the
    walk's calls are latency-bound).
               Error at most 2 ulp. atan2(+-0, +-0) is 0.

The coefficients are fitted and printed by docs/reproducibility/fit_trig.py.

Symmetries hold exactly: ``sin(-x) == -sin(x)``, ``cos(-x) == cos(x)``,
``atan2(-y, x) == -atan2(y, x)`` and ``atan2(y, -x) == pi - atan2(y, x)`` in the
same rounding (for ``y > 0``).

The scalar functions (:func:`sin_cos`, :func:`atan2`) are numba kernels inlined
into the model's kernels; :func:`sin_cos_array` and :func:`atan2_array` apply them
elementwise to numpy arrays, for the array code of the fitness and summaries.
"""

from __future__ import annotations

import numpy as np

from hexlab.jit import inline, njit

# pi / 2 = PIO2_1 + PIO2_2 + PIO2_3 (+ 1e-37): the first two hold 33 bits each, so k * PIO2_1
# and k * PIO2_2 are exact for |k| < 2^20 (tests/test_trig.py checks the split with mpmath).
PIO2_1 = float.fromhex("0x1.921fb54400000p+0")
PIO2_2 = float.fromhex("0x1.0b4611a600000p-34")
PIO2_3 = float.fromhex("0x1.3198a2e037073p-69")
TWO_OVER_PI = float.fromhex("0x1.45f306dc9c883p-1")
#: pi/2 and pi, each as a double (HI) and the double nearest the rest (LO).
PIO2_HI = float.fromhex("0x1.921fb54442d18p+0")
PIO2_LO = float.fromhex("0x1.1a62633145c07p-54")
PI_HI = float.fromhex("0x1.921fb54442d18p+1")
PI_LO = float.fromhex("0x1.1a62633145c07p-53")
PIO4_HI = float.fromhex("0x1.921fb54442d18p-1")
PIO4_LO = float.fromhex("0x1.1a62633145c07p-55")
TAN_PIO8 = float.fromhex("0x1.a827999fcef32p-2")  # tan(pi/8) = sqrt(2) - 1
_ROUND = 6755399441055744.0  # 1.5 * 2^52: (v + _ROUND) - _ROUND rounds v to the nearest integer (ties to even)

# The polynomials (docs/reproducibility/fit_trig.py fits and prints them; tests/test_trig.py checks these are its
# doubles): sin r = r + r^3 P(r^2), cos r = 1 - r^2/2 + r^4 Q(r^2), atan u = u + u^3 A(u^2); lowest power first.
_HEX = {
    "P": ('-0x1.5555555555555p-3', '0x1.1111111111110p-7', '-0x1.a01a01a019937p-13', '0x1.71de3a54607a5p-19',
          '-0x1.ae64541295cdfp-26', '0x1.61217ee5cca1bp-33', '-0x1.ab17bdcbd3414p-41'),
    "Q": ('0x1.5555555555555p-5', '-0x1.6c16c16c16967p-10', '0x1.a01a019f4e9b4p-16', '-0x1.27e4fa17bf139p-22',
          '0x1.1eeb68cd22f56p-29', '-0x1.907d8f29fe831p-37'),
    "A": ('-0x1.5555555555555p-2', '0x1.999999999934cp-3', '-0x1.2492492436201p-3', '0x1.c71c71853d7fap-4',
          '-0x1.745d0b28a7e37p-4', '0x1.3b1263064f6b9p-4', '-0x1.10fa77b1a6d57p-4', '0x1.dfe6497e96323p-5',
          '-0x1.a0999c632b6edp-5', '0x1.4162c02b1dda3p-5', '-0x1.3a31b1c0fd3b7p-6'),
}
COEFFICIENTS = {name: tuple(float.fromhex(h) for h in values) for name, values in _HEX.items()}
P0, P1, P2, P3, P4, P5, P6 = COEFFICIENTS["P"]
Q0, Q1, Q2, Q3, Q4, Q5 = COEFFICIENTS["Q"]
A0, A1, A2, A3, A4, A5, A6, A7, A8, A9, A10 = COEFFICIENTS["A"]


@inline
def sin_cos(x):
    """``(sin x, cos x)`` of ``x`` rad, the same bits on every machine (module docstring)."""
    kf = (x * TWO_OVER_PI + _ROUND) - _ROUND
    r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3
    z = r * r
    z2 = z * z
    z4 = z2 * z2
    p = ((P0 + P1 * z) + (P2 + P3 * z) * z2) + ((P4 + P5 * z) + P6 * z2) * z4  # Estrin's scheme: short chains
    q = ((Q0 + Q1 * z) + (Q2 + Q3 * z) * z2) + (Q4 + Q5 * z) * z4
    s = r + (r * z) * p
    c = 1.0 - (0.5 * z - z2 * q)
    q = kf - 4.0 * ((0.25 * kf + _ROUND) - _ROUND)  # k mod 4 in -2..2, in floating point: no conversion to int
    q = q + 4.0 if q < 0.0 else q
    sin_x = s if q == 0.0 else c if q == 1.0 else -s if q == 2.0 else -c
    cos_x = c if q == 0.0 else -s if q == 1.0 else -c if q == 2.0 else s
    return sin_x, cos_x


@inline
def atan2(y, x):
    """The angle (rad, in [-pi, pi]) of the point ``(x, y)`` from ``+x``, the same bits on every machine.

    ``atan2(+-0, +-0)`` is 0; otherwise within 2 ulp of the exact angle.
    """
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    num = ax if swap else ay  # the smaller
    den = ay if swap else ax  # the larger
    big = num > TAN_PIO8 * den  # atan(num/den) = pi/4 + atan((num - den)/(num + den)), |u| <= tan(pi/8)
    u = (num - den if big else num) / (num + den if big else den if den > 0.0 else 1.0)  # one division, no branch
    z = u * u
    z2 = z * z
    z4 = z2 * z2
    z8 = z4 * z4
    p = ((((A0 + A1 * z) + (A2 + A3 * z) * z2) + ((A4 + A5 * z) + (A6 + A7 * z) * z2) * z4)
         + ((A8 + A9 * z) + A10 * z2) * z8)  # Estrin's scheme
    a = u + (u * z) * p
    a = (PIO4_HI + a) + PIO4_LO if big else a  # atan t, in [0, pi/4]
    a = (PIO2_HI - a) + PIO2_LO if swap else a  # in [0, pi/2]
    a = (PI_HI - a) + PI_LO if x < 0.0 else a  # in [0, pi]
    return -a if y < 0.0 else a


@njit(cache=True, error_model="numpy")  # IEEE division: no zero check, so the loop vectorises
def _sin_cos_flat(x, s, c):
    for i in range(x.shape[0]):
        s[i], c[i] = sin_cos(x[i])


@njit(cache=True, error_model="numpy")  # IEEE division: no zero check, so the loop vectorises
def _atan2_flat(y, x, out):
    for i in range(y.shape[0]):
        out[i] = atan2(y[i], x[i])


def sin_cos_array(x) -> tuple[np.ndarray, np.ndarray]:
    """``(sin x, cos x)`` elementwise, for an array of radians of any shape (float64, same shape)."""
    arr = np.asarray(x, dtype=np.float64)
    flat = np.ascontiguousarray(arr).reshape(-1)
    s, c = np.empty_like(flat), np.empty_like(flat)
    _sin_cos_flat(flat, s, c)
    return s.reshape(arr.shape), c.reshape(arr.shape)


def atan2_array(y, x) -> np.ndarray:
    """:func:`atan2` elementwise (rad), with numpy broadcasting of ``y`` and ``x``."""
    yb, xb = np.broadcast_arrays(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64))
    out = np.empty(yb.size)
    _atan2_flat(np.ascontiguousarray(yb).reshape(-1), np.ascontiguousarray(xb).reshape(-1), out)
    return out.reshape(yb.shape)


def hypot_array(x, y) -> np.ndarray:
    """``sqrt(x^2 + y^2)`` elementwise: only correctly rounded operations (numpy's ``hypot`` calls the C library)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    return np.sqrt(x * x + y * y)
