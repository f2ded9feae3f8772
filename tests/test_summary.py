"""extrapolate_path (eq. 16) computed as numpy computed it before, bit for bit: the run records depend on every bit."""

import numpy as np
import pytest

import hexlab
from hexlab.summary import STRAIGHT_LIMIT_RAD, CycleSummary, _integer_powers


def numpy_path(summary: CycleSummary, cycles: int) -> np.ndarray:
    """The eq. 16 path as hexlab computed it with numpy's power, before the compiled series."""
    step = summary.dx_mm + 1j * summary.dy_mm
    theta2 = np.deg2rad(summary.heading_change_deg)
    n1 = np.arange(1, cycles + 1)
    rot = np.exp(1j * theta2)[:, None]
    straight = np.abs(theta2) < STRAIGHT_LIMIT_RAD
    safe = np.where(straight, 1.0 + 0j, 1.0 - rot[:, 0])[:, None]
    z = step[:, None] * np.where(straight[:, None], n1[None, :], (1.0 - rot ** n1[None, :]) / safe)
    return np.stack([z.real, z.imag], axis=-1)


def _complex_numbers(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    turns = np.concatenate([rng.normal(0, 0.05, n), rng.uniform(-np.pi, np.pi, n),
                            rng.normal(0, 1e-6, n) * 10.0 ** rng.integers(-4, 3, n)])
    z = np.exp(1j * turns)  # what eq. 16 raises: unit complex numbers, mostly near 1
    off = z[:n] * rng.uniform(0.5, 1.5, n)  # off the unit circle too
    special = np.array([1 + 0j, complex(1, -0.0), -1 + 0j, 1j, -1j, 0j, complex(-0.0, 0), complex(0.0, -0.0)])
    return np.concatenate([z, off, special])


CYCLES = [1, 2, 3, 4, 7, 64, 98, 99, 100, 101, 150]


@pytest.mark.parametrize("cycles", CYCLES)
def test_integer_powers_are_numpys_bit_for_bit(cycles):
    z = _complex_numbers(cycles, 3000)
    expected = z[:, None] ** np.arange(1, cycles + 1)[None, :]
    got = _integer_powers(z, cycles)
    assert got.shape == expected.shape and got.dtype == expected.dtype
    assert got.tobytes() == expected.tobytes()


@pytest.mark.parametrize("cycles", CYCLES)
def test_the_path_is_numpys_bit_for_bit(cycles):
    rng = np.random.default_rng(cycles)
    n = 4000
    heading = np.concatenate([rng.normal(0, 3, n), rng.uniform(-180, 180, n), np.zeros(50), np.full(50, -0.0),
                              rng.normal(0, 1e-7, n),  # around the straight limit, 1e-9 rad = 5.7e-8 deg
                              np.full(10, np.rad2deg(STRAIGHT_LIMIT_RAD)), np.full(10, -np.rad2deg(STRAIGHT_LIMIT_RAD))])
    b = heading.shape[0]
    dx, dy = rng.normal(0, 20, b), rng.normal(10, 40, b)
    one = np.ones(b)
    summary = CycleSummary(dx_mm=dx, dy_mm=dy, rho_mm=np.hypot(dx, dy), direction_deg=one, heading_change_deg=heading,
                           height_mean_mm=one, height_std_mm=one, slide_mm=one, steps=one, increments=one,
                           unstable_fraction=one)
    assert hexlab.extrapolate_path(summary, cycles).tobytes() == numpy_path(summary, cycles).tobytes()


def test_the_path_of_walked_gaits_is_numpys_bit_for_bit():
    summary = hexlab.evaluate_gaits(hexlab.default_robot(), np.random.default_rng(3).integers(0, 20, (300, 18, 9)))
    assert hexlab.extrapolate_path(summary, 100).tobytes() == numpy_path(summary, 100).tobytes()
