"""extrapolate_path (eq. 16): the closed form against the series it sums, and eq. 16 as the paper writes it."""

import numpy as np
import pytest

import hexlab
from hexlab.summary import STRAIGHT_LIMIT_RAD, CycleSummary

CYCLES = [1, 2, 3, 7, 99, 100, 101, 150]


def summary_of(dx, dy, heading) -> CycleSummary:
    one = np.ones(len(dx))
    return CycleSummary(dx_mm=dx, dy_mm=dy, rho_mm=np.hypot(dx, dy), direction_deg=one, heading_change_deg=heading,
                        height_mean_mm=one, height_std_mm=one, slide_mm=one, steps=one, increments=one,
                        unstable_fraction=one)


def random_summary(seed: int, n: int = 1500) -> CycleSummary:
    rng = np.random.default_rng(seed)
    heading = np.concatenate([rng.normal(0, 3, n), rng.uniform(-180, 180, n), np.zeros(20), np.full(20, -0.0),
                              rng.normal(0, 1e-7, n),  # around the straight limit, 1e-9 rad = 5.7e-8 deg
                              np.full(10, np.rad2deg(STRAIGHT_LIMIT_RAD)), np.full(10, -np.rad2deg(STRAIGHT_LIMIT_RAD))])
    b = heading.shape[0]
    return summary_of(rng.normal(0, 20, b), rng.normal(10, 40, b), heading)


def summed_path(summary: CycleSummary, cycles: int) -> np.ndarray:
    """The slow reference: cycle k moves the robot by the first cycle's step turned k times, summed one by one."""
    step = summary.dx_mm + 1j * summary.dy_mm
    turns = np.exp(1j * np.deg2rad(summary.heading_change_deg)[:, None] * np.arange(cycles)[None, :])
    z = np.cumsum(step[:, None] * turns, axis=1)
    return np.stack([z.real, z.imag], axis=-1)


@pytest.mark.parametrize("cycles", CYCLES)
def test_the_path_is_the_sum_of_turned_steps(cycles):
    summary = random_summary(cycles)
    got = hexlab.extrapolate_path(summary, cycles)
    assert got.shape == (len(summary), cycles, 2)
    scale = np.hypot(summary.dx_mm, summary.dy_mm)[:, None, None] * np.arange(1, cycles + 1)[None, :, None]
    np.testing.assert_allclose(got, summed_path(summary, cycles), rtol=0, atol=1e-9)  # mm, as docs/reproducibility.md
    assert np.all(np.abs(got) <= scale + 1e-9)  # never farther than walking straight


@pytest.mark.parametrize("cycles", [1, 100])
def test_the_path_is_eq_16_as_written_where_that_is_well_conditioned(cycles):
    summary = random_summary(100 + cycles)
    theta = np.deg2rad(summary.heading_change_deg)
    keep = np.abs(theta) > 1e-3  # (1 - e^{i n theta}) / (1 - e^{i theta}) cancels below that
    step = summary.dx_mm + 1j * summary.dy_mm
    n = np.arange(1, cycles + 1)[None, :]
    rot = np.exp(1j * theta)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):  # theta = 0 rows, dropped below
        z = step[:, None] * (1.0 - rot ** n) / (1.0 - rot)
    got = hexlab.extrapolate_path(summary, cycles)[keep]
    np.testing.assert_allclose(got[..., 0] + 1j * got[..., 1], z[keep], rtol=0, atol=1e-8)


def test_tiny_turns_curve_the_path_as_the_series_says():
    # 1e-9 rad per cycle moves a 40 mm step 2e-4 mm sideways in 100 cycles: no straight-line cut-off hides it
    heading = np.rad2deg(np.array([0.0, 1e-9, -1e-9, 1e-150, STRAIGHT_LIMIT_RAD / 2]))
    summary = summary_of(np.full(5, 3.0), np.full(5, 40.0), heading)
    path = hexlab.extrapolate_path(summary, 100)
    np.testing.assert_allclose(path, summed_path(summary, 100), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(path[0, -1], [300.0, 4000.0])
    np.testing.assert_array_equal(path[4], path[0])  # below the limit: the straight line
    assert path[1, -1, 0] == pytest.approx(300.0 - 40.0 * 1e-9 * 4950, abs=1e-9)


def test_a_mirrored_summary_gives_the_mirrored_path_exactly():
    summary = random_summary(5)
    mirror = summary_of(-summary.dx_mm, summary.dy_mm, -summary.heading_change_deg)
    a, b = hexlab.extrapolate_path(summary, 100), hexlab.extrapolate_path(mirror, 100)
    assert np.array_equal(b[..., 0], -a[..., 0]) and np.array_equal(b[..., 1], a[..., 1])


def test_a_half_turn_per_cycle_steps_back_and_forth():
    path = hexlab.extrapolate_path(summary_of(np.array([0.0]), np.array([10.0]), np.array([180.0])), 4)
    np.testing.assert_allclose(path[0], [[0, 10], [0, 0], [0, 10], [0, 0]], atol=1e-12)
