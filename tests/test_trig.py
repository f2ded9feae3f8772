"""hexlab.trig: its documented error against mpmath, its exact symmetries, and its independence of the CPU."""

import math
import os
import subprocess
import sys
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexlab import trig

mp.mp.prec = 160


def ulps(got: float, exact) -> float:
    """|got - exact| in units in the last place of the double nearest ``exact``."""
    return float(abs(mp.mpf(got) - exact) / mp.mpf(np.spacing(abs(float(exact)))))


def angles(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.uniform(-4 * math.pi, 4 * math.pi, n),  # the model's range
                           rng.uniform(-1.6e6, 1.6e6, n // 4),  # the documented range
                           np.arange(-40, 41) * (math.pi / 4),  # quadrant edges and octants
                           rng.normal(0, 1e-6, 50), [0.0, -0.0, 1e-300, -1e-300]])


def test_the_reduction_constants_are_pi_over_2_split_as_documented():
    pio2 = mp.pi / 2
    assert abs(mp.mpf(trig.PIO2_1) + trig.PIO2_2 + trig.PIO2_3 - pio2) < mp.mpf(2) ** -120
    for part in (trig.PIO2_1, trig.PIO2_2):  # 33 significant bits: k * part is exact for |k| < 2^20
        mantissa, _ = math.frexp(part)
        assert (mantissa * 2 ** 33).is_integer()
    for hi, lo, exact in ((trig.PIO2_HI, trig.PIO2_LO, pio2), (trig.PI_HI, trig.PI_LO, mp.pi),
                          (trig.PIO4_HI, trig.PIO4_LO, mp.pi / 4)):
        assert hi == float(exact) and lo == float(exact - mp.mpf(hi))
    assert trig.TWO_OVER_PI == float(2 / mp.pi) and trig.TAN_PIO8 == float(mp.tan(mp.pi / 8))


@pytest.mark.parametrize("wide, bound", [(False, 1.5), (True, 2.0)])
def test_sine_and_cosine_are_within_their_documented_ulps(wide, bound):
    x = angles(1, 4000)
    x = x[np.abs(x) > 4 * math.pi] if wide else x[np.abs(x) <= 4 * math.pi]
    s, c = trig.sin_cos_array(x)
    worst_s = max(ulps(s[i], mp.sin(mp.mpf(x[i]))) for i in range(x.size) if x[i] != 0.0)
    worst_c = max(ulps(c[i], mp.cos(mp.mpf(x[i]))) for i in range(x.size))
    assert worst_s <= bound and worst_c <= bound, (worst_s, worst_c)


def test_the_coefficients_are_the_fitted_ones():
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "reproducibility"))
    import fit_trig

    assert fit_trig.fit() == trig.COEFFICIENTS


def test_arctangent_is_within_2_ulp():
    rng = np.random.default_rng(2)
    n = 4000
    y = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 6, n)
    x = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 6, n)
    y = np.concatenate([y, [1.0, 1.0, -1.0, 0.0, 0.0, 3.0, -3.0, 1e-300]])
    x = np.concatenate([x, [1.0, -1.0, -1.0, 2.0, -2.0, 0.0, 0.0, 1.0]])
    a = trig.atan2_array(y, x)
    worst = max(ulps(a[i], mp.atan2(mp.mpf(y[i]), mp.mpf(x[i]))) for i in range(y.size) if y[i] != 0.0)
    assert worst <= 2.0, worst
    assert a[-5] == 0.0 and a[-4] == trig.PI_HI  # atan2(0, x > 0) = 0, atan2(+0, x < 0) = pi


def test_atan2_of_zero_and_zero_is_zero():
    assert trig.atan2_array(0.0, 0.0) == 0.0 and trig.atan2_array(-0.0, 0.0) == 0.0


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e5, 1e5, allow_nan=False))
def test_sine_is_odd_and_cosine_even_exactly(x):
    s, c = trig.sin_cos_array(np.array([x, -x]))
    assert s[1] == -s[0] and c[1] == c[0]
    assert s[0] ** 2 + c[0] ** 2 == pytest.approx(1.0, abs=4e-16)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e6, 1e6, allow_nan=False), st.floats(1e-6, 1e6))
def test_atan2_mirrors_exactly(y, x):
    a = trig.atan2_array(np.array([y, -y, y]), np.array([x, x, -x]))
    assert a[1] == -a[0]
    if y > 0:
        assert a[2] == (trig.PI_HI - a[0]) + trig.PI_LO


def test_the_array_functions_keep_shapes_and_broadcast():
    s, c = trig.sin_cos_array(np.zeros((3, 4)))
    assert s.shape == c.shape == (3, 4) and np.all(c == 1.0)
    assert trig.atan2_array(np.ones((2, 1)), np.ones(5)).shape == (2, 5)
    assert trig.hypot_array(3.0, 4.0) == 5.0


_PROBE = ("import numpy as np, hashlib; from hexlab import trig; "
          "x = np.random.default_rng(5).uniform(-50, 50, 20000); s, c = trig.sin_cos_array(x); "
          "a = trig.atan2_array(s - 0.3, c + 0.1); "
          "print(hashlib.sha256(s.tobytes() + c.tobytes() + a.tobytes()).hexdigest())")


@pytest.mark.slow
def test_the_same_bits_under_every_floating_point_variant(tmp_path):
    """The variants of docs/reproducibility/measure.py: glibc without FMA, numpy at x86-64-v2, numba generic."""
    digests = {}
    for name, env in {"host": {}, "libm_no_fma": {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"},
                      "numpy_baseline": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
                      "numba_generic": {"NUMBA_CPU_NAME": "generic"}}.items():
        run_env = {**os.environ, **env}
        if name == "numba_generic":  # compiled afresh for the generic CPU, in a throwaway cache
            run_env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
        out = subprocess.run([sys.executable, "-c", _PROBE], env=run_env, capture_output=True, text=True, check=True)
        digests[name] = out.stdout.strip()
    assert len(set(digests.values())) == 1, digests
