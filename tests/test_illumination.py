"""MAP-Elites illumination: descriptors, determinism, resume, bad input (hexlab.illumination*)."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

import hexlab
from hexlab.errors import InvalidInputError, RunRecordError
from hexlab.illumination import (DESCRIPTORS, Illumination, IlluminationConfig, duty_factors, evaluate_behaviour,
                                 quality_names)
from hexlab.illumination_record import IlluminationRun, read_elites, read_history, summarize_illumination

ROBOT = hexlab.default_robot()


def _lift_fr() -> np.ndarray:
    """Standing, except FR's hip rises 4 states (18 deg) between positions 3 and 4 and back at 7."""
    states = np.full((18, 9), 10)
    states[1] = [10, 10, 10, 14, 14, 14, 10, 10, 10]
    return states


def test_duty_factor_of_a_hand_checked_gait():
    # The cycle's poses: hip 11, 12, 13, 14 (positions 3 -> 4), then 13, 12, 11, 10 (6 -> 7): 8 poses.
    # A raised FR foot is above the plane of the five level feet, so it supports only at hip 10: 1/8.
    duty = duty_factors(ROBOT, _lift_fr())
    np.testing.assert_allclose(duty, [[1 / 8, 1, 1, 1, 1, 1]])
    objective, measures = evaluate_behaviour(ROBOT, _lift_fr()[None], "travel", "rho")
    np.testing.assert_allclose(measures, [[0.0, 0.0]], atol=1e-9)  # no supporting foot moves: no travel
    np.testing.assert_allclose(objective, [0.0], atol=1e-9)


def test_duty_factor_of_a_still_gait_and_the_tripod():
    np.testing.assert_allclose(duty_factors(ROBOT, hexlab.load_preset("stand").states), np.ones((1, 6)))
    tripod = duty_factors(ROBOT, hexlab.load_preset("tripod").states)[0]
    assert np.all((tripod > 0.5) & (tripod < 1.0))  # each foot is up part of the cycle, down more than half
    np.testing.assert_allclose(tripod, tripod[0])  # every leg does the same, shifted


@pytest.mark.parametrize("spec", ["intact", "leg_removed:FR", "stuck:FL_hip:0", "short_tibia:ML:0.5"])
def test_duty_factors_counted_in_the_walk_are_the_static_models(spec):
    # duty_factors counts support inside the walk (motion.evaluate_gaits_support); the reference
    # here solves every cycle pose again with static_pose, as the duty kernel it replaced did
    robot = hexlab.damaged(ROBOT, spec)
    states = np.random.default_rng(7).integers(0, 20, (12, 18, 9))
    states[0] = _lift_fr()
    duty = duty_factors(robot, states)
    for b, lut in enumerate(states):
        traj = hexlab.simulate(robot, hexlab.Gait(lut), cycles=1).trajectory
        a, n = traj.cycle_start, traj.increments_per_cycle
        poses = traj.states[a + 1: a + n + 1] if n else traj.states[a: a + 1]
        support = np.array([hexlab.static_pose(robot, robot.states_to_angles(p)).support for p in poses])
        np.testing.assert_array_equal(duty[b], support.sum(axis=0) / len(poses))
    summary = hexlab.evaluate_gaits(robot, states)
    with_support, _ = hexlab.motion.evaluate_gaits_support(robot, states)
    for name in ("dx_mm", "dy_mm", "heading_change_deg", "height_std_mm", "steps", "increments"):
        np.testing.assert_array_equal(getattr(with_support, name), getattr(summary, name))


def test_travel_measures_are_the_summary():
    states = np.random.default_rng(0).integers(0, 20, (20, 18, 9))
    summary = hexlab.evaluate_gaits(ROBOT, states)
    objective, measures = evaluate_behaviour(ROBOT, states, "travel", "paper")
    np.testing.assert_array_equal(measures[:, 0], summary.direction_deg)
    np.testing.assert_array_equal(measures[:, 1], summary.heading_change_deg)
    np.testing.assert_array_equal(objective, hexlab.get_strategy("paper")(summary).total)


def _run(seed=1, **changes):
    config = IlluminationConfig(**{"evaluations": 500, "batch_size": 100, **changes})
    ill = Illumination(config, seed=seed)
    history = list(ill.run())
    return ill, history


def test_same_seed_same_map_and_budget_kept():
    a, ha = _run(seed=4, evaluations=450)
    b, _ = _run(seed=4, evaluations=450)
    c, _ = _run(seed=5, evaluations=450)
    ea, eb, ec = a.elites(), b.elites(), c.elites()
    for name in ("cell", "states", "objective", "measures"):
        np.testing.assert_array_equal(getattr(ea, name), getattr(eb, name))
    assert not np.array_equal(ea.cell, ec.cell) or not np.array_equal(ea.states, ec.states)
    assert [h.evaluations for h in ha] == [100, 200, 300, 400, 450]  # the last batch is cut to the budget
    assert a.done()
    with pytest.raises(InvalidInputError, match="budget"):
        a.step()


def test_elites_are_what_they_claim():
    ill, history = _run(descriptor="travel", quality="paper")
    elites = ill.elites()
    objective, measures = evaluate_behaviour(ROBOT, elites.states, "travel", "paper")
    np.testing.assert_array_equal(objective, elites.objective)
    np.testing.assert_array_equal(measures, elites.measures)
    np.testing.assert_array_equal(ill.cell_of(measures), elites.cell)
    assert len(np.unique(elites.cell)) == len(elites)
    assert history[-1].filled == len(elites) and history[-1].best == elites.objective.max()
    # the archive only improves: coverage and QD-score never fall
    assert all(b.filled >= a.filled and b.qd_score >= a.qd_score - 1e-9 for a, b in zip(history, history[1:]))


@pytest.mark.parametrize("quality", quality_names())
def test_every_quality_illuminates(quality):
    ill, history = _run(quality=quality, evaluations=200)
    assert history[-1].filled > 0
    assert np.all(np.isfinite(ill.elites().objective))


def test_duty_map_is_a_cvt():
    ill, _ = _run(descriptor="duty", cvt_cells=40, evaluations=300)
    assert ill.cells == 40 and ill.centroids.shape == (40, 6)
    elites = ill.elites()
    np.testing.assert_allclose(elites.measures, duty_factors(ROBOT, elites.states))


def test_bad_settings_say_what_is_wrong():
    with pytest.raises(InvalidInputError, match="valid descriptors: travel, duty"):
        IlluminationConfig(descriptor="speed")
    with pytest.raises(InvalidInputError, match="valid qualities: .*rho"):
        IlluminationConfig(quality="fastest")
    with pytest.raises(InvalidInputError, match="target_mm"):
        IlluminationConfig(quality="paper", quality_params={"target": 3})
    with pytest.raises(InvalidInputError, match="evaluations"):
        IlluminationConfig(evaluations=0)
    with pytest.raises(InvalidInputError, match="seed"):
        Illumination(IlluminationConfig(), seed=-1)
    assert set(DESCRIPTORS) == {"travel", "duty"}


# ------------------------------------------------------------------ records


def _record(path, evaluations=600, stop_after=None, **changes):
    config = IlluminationConfig(**{"evaluations": evaluations, "batch_size": 100, **changes})
    run = IlluminationRun.create(path, config, seed=7, checkpoint_every=2, command=["test"])
    for i, _ in enumerate(run.iterations(), 1):
        if stop_after is not None and i == stop_after:
            break
    run.close("interrupted")
    return run


@pytest.mark.parametrize("descriptor", ["travel", "duty"])
def test_resume_equals_a_straight_run(tmp_path, descriptor):
    extra = {"descriptor": descriptor, "cvt_cells": 30}
    _record(tmp_path / "straight", **extra)
    _record(tmp_path / "stopped", stop_after=3, **extra)
    assert read_history(tmp_path / "stopped").shape[0] == 3
    IlluminationRun.open(tmp_path / "stopped").execute()
    a, b = (tmp_path / "straight" / "archive.npz").read_bytes(), (tmp_path / "stopped" / "archive.npz").read_bytes()
    assert a == b
    ha, hb = read_history(tmp_path / "straight"), read_history(tmp_path / "stopped")
    assert ha.drop(columns="elapsed_s").equals(hb.drop(columns="elapsed_s"))
    info = summarize_illumination(tmp_path / "stopped")
    assert info["status"] == "finished" and info["evaluations"] == 600
    assert info["reproduce"].startswith(f"hexlab illuminate --descriptor {descriptor} --quality paper")


def test_resume_with_a_larger_budget_continues(tmp_path):
    _record(tmp_path / "m", evaluations=300)
    run = IlluminationRun.open(tmp_path / "m", evaluations=500)
    run.execute()
    assert read_history(tmp_path / "m")["evaluations"].tolist() == [100, 200, 300, 400, 500]


def test_record_is_data_and_guarded(tmp_path):
    _record(tmp_path / "m", evaluations=200)
    with pytest.raises(RunRecordError, match="already holds a map"):
        IlluminationRun.create(tmp_path / "m", IlluminationConfig(evaluations=200), seed=1)
    elites = read_elites(tmp_path / "m")
    assert elites.states.dtype == np.int8 and elites.states.shape[1:] == (18, 9)
    # an archive changed behind the checkpoint's back is refused
    path = tmp_path / "m" / "archive.npz"
    good = path.read_bytes()
    path.write_bytes(good + b"\0")
    with pytest.raises(RunRecordError, match="does not match its checkpoint"):
        IlluminationRun.open(tmp_path / "m")
    # an archive holding a pickled object is never unpickled
    buf = io.BytesIO()
    np.savez(buf, cell=np.array([0]), states=np.array([object()], dtype=object),
             objective=np.array([1.0]), measures=np.array([[0.0, 0.0]]))
    path.write_bytes(buf.getvalue())
    with pytest.raises(RunRecordError, match="does not match its checkpoint"):  # refused before it is unpacked
        read_elites(tmp_path / "m")
    with zipfile.ZipFile(io.BytesIO(good)) as zf:  # fixed timestamps: bytes depend only on the arrays
        assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}
    with pytest.raises(RunRecordError, match="not found"):
        read_elites(tmp_path / "nothing")


def test_an_interrupt_while_the_archive_is_built_stays_an_interrupt(monkeypatch):
    # a signal pending when a save begins is raised inside zipfile, here where a CI run had it (making an
    # entry's compressor, with the entry open for writing); it must reach the CLI's handler as itself
    from hexlab.illumination_record import _npz_bytes

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(zipfile, "_get_compressor", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _npz_bytes({"a": np.zeros(3)})
