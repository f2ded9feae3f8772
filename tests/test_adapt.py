"""Intelligent Trial and Error (hexlab.adapt) over a small map."""

from __future__ import annotations

import numpy as np
import pytest

import hexlab
from hexlab.adapt import AdaptConfig, adapt
from hexlab.damage import damaged
from hexlab.errors import InvalidInputError
from hexlab.illumination import Elites, Illumination, IlluminationConfig

ROBOT = hexlab.default_robot()


@pytest.fixture(scope="module")
def small_map():
    ill = Illumination(IlluminationConfig(descriptor="duty", cvt_cells=60, evaluations=1500, batch_size=250), seed=2)
    for _ in ill.run():
        pass
    return ill.elites(), ill.descriptor.ranges


def test_on_the_intact_robot_the_map_is_right_first_time(small_map):
    elites, ranges = small_map
    result = adapt(elites, ranges, ROBOT, "paper")
    assert len(result.trials) == 1 and result.stop_reason == "alpha"
    assert result.trials[0].row == elites.best()
    assert result.best_observed == pytest.approx(elites.objective.max())


@pytest.mark.parametrize("spec", ["leg_removed:FR", "short_tibia:ML:0.5"])
def test_trials_recover_and_are_reproducible(small_map, spec):
    elites, ranges = small_map
    robot = damaged(ROBOT, spec)
    result = adapt(elites, ranges, robot, "paper", config=AdaptConfig(max_trials=15))
    again = adapt(elites, ranges, robot, "paper", config=AdaptConfig(max_trials=15))
    assert [t.row for t in result.trials] == [t.row for t in again.trials]
    first = result.trials[0]
    assert first.row == elites.best()  # trial 1: the intact robot's best gait
    assert first.observed < first.prior  # the damage hurts it
    assert result.best_observed >= first.observed
    best = [t.best for t in result.trials]
    assert best == sorted(best)
    # the recovered gait really scores that on the damaged robot
    score = hexlab.get_strategy("paper")(hexlab.evaluate_gaits(robot, result.best_states[None])).total[0]
    assert score == pytest.approx(result.best_observed)
    if result.stop_reason == "alpha":
        last = result.trials[-1]
        assert last.best >= 0.9 * last.max_predicted


def test_bad_input(small_map):
    elites, ranges = small_map
    empty = Elites(cell=np.zeros(0, int), states=np.zeros((0, 18, 9), np.int8), objective=np.zeros(0),
                   measures=np.zeros((0, 6)))
    with pytest.raises(InvalidInputError, match="at least one elite"):
        adapt(empty, ranges, ROBOT)
    with pytest.raises(InvalidInputError, match="6 measure ranges"):
        adapt(elites, ranges[:2], ROBOT)
    with pytest.raises(InvalidInputError, match="alpha"):
        AdaptConfig(alpha=1.5)
    with pytest.raises(InvalidInputError, match="max_trials"):
        AdaptConfig(max_trials=0)
    with pytest.raises(InvalidInputError, match="trials must be one of model, physics"):
        AdaptConfig(trials="robot")
    with pytest.raises(InvalidInputError, match="physics_cycles"):
        AdaptConfig(physics_cycles=0)


def test_trials_in_mujoco_score_the_damaged_physics_model(small_map):
    pytest.importorskip("mujoco")
    from hexlab.physics import evaluate_physics

    elites, ranges = small_map
    robot = damaged(ROBOT, "leg_removed:FR")
    config = AdaptConfig(max_trials=3, trials="physics", physics_cycles=1)
    result = adapt(elites, ranges, robot, "paper", config=config)
    first = result.trials[0]
    assert first.row == elites.best()
    paper = hexlab.get_strategy("paper")
    assert first.observed == paper(evaluate_physics(robot, elites.states[first.row][None], cycles=1)).total[0]
    assert first.observed != paper(hexlab.evaluate_gaits(robot, elites.states[first.row][None])).total[0]
    assert [t.row for t in adapt(elites, ranges, robot, "paper", config=config).trials] == [
        t.row for t in result.trials]  # MuJoCo is deterministic
