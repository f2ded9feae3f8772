"""The polynomial coefficients of hexlab.trig, fitted here (mpmath, 60 digits) and printed as Python.

    python docs/reproducibility/fit_trig.py        # prints the block hexlab/trig.py holds

Each function is reduced to a small interval and written with its leading
terms exact, ``sin r = r + r^3 P(r^2)``, ``cos r = 1 - r^2/2 + r^4 Q(r^2)``,
``atan u = u + u^3 A(u^2)``; ``P``, ``Q`` and ``A`` interpolate the rest at
Chebyshev nodes (``mpmath.chebyfit``, within a few per cent of the minimax
polynomial) on ``r^2 <= (pi/4)^2 (1 + 1e-4)`` and ``u^2 <= tan(pi/8)^2``, and
each coefficient is the double nearest the fitted one. ``tests/test_trig.py``
fits them again and checks that hexlab/trig.py holds exactly these doubles, and
measures the functions' error against mpmath.
"""

from __future__ import annotations

import mpmath as mp

#: name -> (function of z = x^2 to fit, the interval of z, coefficients)
FITS = {
    "P": (lambda z: (mp.sin(mp.sqrt(z)) / mp.sqrt(z) - 1) / z if z else mp.mpf(-1) / 6, "(pi/4)^2", 7),
    "Q": (lambda z: (mp.cos(mp.sqrt(z)) - 1 + z / 2) / z ** 2 if z else mp.mpf(1) / 24, "(pi/4)^2", 6),
    "A": (lambda z: (mp.atan(mp.sqrt(z)) / mp.sqrt(z) - 1) / z if z else mp.mpf(-1) / 3, "tan(pi/8)^2", 11),
}


def fit() -> dict[str, tuple[float, ...]]:
    """name -> coefficients, lowest power first, as doubles."""
    mp.mp.dps = 60
    tops = {"(pi/4)^2": (mp.pi / 4) ** 2 * (1 + mp.mpf("1e-4")), "tan(pi/8)^2": mp.tan(mp.pi / 8) ** 2}
    out = {}
    for name, (func, top, count) in FITS.items():
        coefficients = mp.chebyfit(func, [0, tops[top]], count)  # highest power first
        out[name] = tuple(float(c) for c in reversed(coefficients))
    return out


if __name__ == "__main__":
    for name, values in fit().items():
        print(f"{name} = ({', '.join(repr(v.hex()) for v in values)})")
