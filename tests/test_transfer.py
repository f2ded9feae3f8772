"""Transfer-aware evolution (hexlab.transfer): the envelope's perturbations, the disagreement, the GP, the GA."""

import math

import numpy as np
import pytest

import hexlab
from hexlab.evolution import GAConfig, GeneticAlgorithm
from hexlab.transfer import (D_MAX, Observation, Perturbation, Transfer, TransferConfig, TransferGA, behaviour,
                             disagreement, draw_perturbations, perturb, slip_summary)

ROBOT = hexlab.default_robot()
PAPER = hexlab.get_strategy("paper")


def score(summary):
    return PAPER(summary).total


def test_config_is_validated_with_the_field_named():
    with pytest.raises(hexlab.InvalidInputError, match="transfer method must be one of none, envelope"):
        TransferConfig(method="jakobi")
    with pytest.raises(hexlab.InvalidInputError, match="transfer models must be an integer in 1..1000, got 0"):
        TransferConfig(models=0)
    with pytest.raises(hexlab.InvalidInputError, match="transfer slip must be a number >= 0 and <= 1"):
        TransferConfig(slip=1.5)
    with pytest.raises(hexlab.InvalidInputError, match="transfer aggregate must be one of mean, worst"):
        TransferConfig(aggregate="median")
    with pytest.raises(hexlab.InvalidInputError, match="unknown transfer setting"):
        TransferConfig.from_dict({"method": "envelope", "k": 3})
    config = TransferConfig(method="envelope", models=3, aggregate="worst")
    assert TransferConfig.from_dict(config.to_dict()) == config
    assert config.used() == {"method": "envelope", "models": 3, "aggregate": "worst", "offset_rate": 0.1,
                             "missed": 2, "slip": 0.3, "seed": None}


def test_a_mujoco_run_must_fit_its_budget():
    with pytest.raises(hexlab.InvalidInputError, match=r"population 100 x \(700 generations \+ 1\) = 70100 walks"):
        TransferConfig(method="mujoco").check_budget(GAConfig())
    TransferConfig(method="mujoco", budget=200).check_budget(GAConfig(population_size=10, generations=19))


def test_perturb_shifts_rows_and_misses_one_increment():
    lut = np.full((1, 18, 9), 10)
    lut[0, 4, :] = [10, 12, 12, 8, 10, 10, 10, 10, 19]
    p = Perturbation(offsets=(0,) * 4 + (1,) + (0,) * 13, missed=((4, 1), (4, 2), (4, 3), (0, 0)), slip=0.0)
    out = perturb(lut, p)
    # row 4 one state up (19 stays 19): 11 13 13 9 11 11 11 11 19; then, in order, position 2 stops one short of
    # 13 coming from 11 (12), position 3 one short of 13 coming from that 12 (12), position 4 of 9 from 12 (10)
    assert out[0, 4].tolist() == [11, 12, 12, 10, 11, 11, 11, 11, 19]
    assert out[0, 0].tolist() == lut[0, 0].tolist()  # (0, 0): 10 coming from 10 has no increment to miss
    assert (np.delete(out[0], [4], axis=0) == 10).all()


def test_perturbations_are_drawn_as_configured_and_reproducibly():
    config = TransferConfig(method="envelope", models=50, offset_rate=0.2, missed=3, slip=0.25)
    a = draw_perturbations(np.random.default_rng(5), config)
    b = draw_perturbations(np.random.default_rng(5), config)
    assert a == b and len(a) == 50
    offsets = np.array([p.offsets for p in a])
    assert set(np.unique(offsets)) <= {-1, 0, 1} and 0.1 < np.mean(offsets != 0) < 0.3
    assert all(len(set(p.missed)) == 3 for p in a) and all(0.0 <= p.slip <= 0.25 for p in a)


def test_slip_scales_motion_only():
    summary = hexlab.evaluate_gaits(ROBOT, hexlab.load_preset("tripod").states)
    slipped = slip_summary(summary, 0.25)
    assert slipped.rho_mm[0] == pytest.approx(0.75 * summary.rho_mm[0])
    assert slipped.dy_mm[0] == pytest.approx(0.75 * summary.dy_mm[0])
    assert slipped.direction_deg[0] == summary.direction_deg[0] and slipped.steps[0] == summary.steps[0]
    assert slip_summary(summary, 0.0) is summary


def test_the_envelope_aggregates_its_models_scores():
    rng = np.random.default_rng(3)
    luts = rng.integers(0, 20, size=(6, 18, 9))
    mean = Transfer(TransferConfig(method="envelope", models=4), ROBOT, score, seed=9)
    worst = Transfer(TransferConfig(method="envelope", models=4, aggregate="worst"), ROBOT, score, seed=9)
    assert mean.perturbations == worst.perturbations
    each = np.stack([score(slip_summary(hexlab.evaluate_gaits(ROBOT, perturb(luts, p)), p.slip))
                     for p in mean.perturbations])
    np.testing.assert_array_equal(mean.evaluate(luts), each.mean(axis=0))
    np.testing.assert_array_equal(worst.evaluate(luts), each.min(axis=0))
    other = Transfer(TransferConfig(method="envelope", models=4), ROBOT, score, seed=10)
    assert other.perturbations != mean.perturbations  # drawn from the run's seed
    fixed = Transfer(TransferConfig(method="envelope", models=4, seed=9), ROBOT, score, seed=10)
    assert fixed.perturbations == mean.perturbations  # ... unless the transfer names its own


def test_none_is_the_model_alone():
    luts = np.random.default_rng(4).integers(0, 20, size=(5, 18, 9))
    np.testing.assert_array_equal(Transfer(TransferConfig(), ROBOT, score).evaluate(luts),
                                  score(hexlab.evaluate_gaits(ROBOT, luts)))


def test_disagreement_is_one_at_the_goals_tolerances():
    d = disagreement(np.zeros(6), np.full(6, 100.0),
                     np.array([0.0, 0.0, 0.0, 100 * math.sin(math.radians(10)), 0.0, 0.0]),
                     np.array([125.0, 80.0, 100.0, 100 * math.cos(math.radians(10)), 100.0, 300.0]),
                     np.array([False, False, False, False, True, False]))
    np.testing.assert_allclose(d[:4], [1.0, 1.0, 0.0, 1.0], atol=1e-12)
    assert d[4] == D_MAX and d[5] == D_MAX  # fell; 3x as far (|ln 3| / ln 1.25 = 4.9, capped)
    still = disagreement(np.zeros(2), np.zeros(2), np.array([0.0, 0.0]), np.array([0.5, 50.0]), np.zeros(2))
    assert still.tolist() == [0.0, D_MAX]


def test_behaviour_is_scaled_summary_and_duty():
    luts = np.stack([hexlab.load_preset("tripod").states, hexlab.Gait.standing().states])
    summary, support = hexlab.motion.evaluate_gaits_support(ROBOT, luts)
    x = behaviour(summary, support)
    assert x.shape == (2, 13) and np.isfinite(x).all()
    assert x[0, 1] == pytest.approx(summary.dy_mm[0] / 200.0) and x[0, 4] == pytest.approx(6 / 30)
    np.testing.assert_allclose(x[1, 7:], 1.0)  # standing: every foot always down


def test_the_plain_ga_is_a_transfer_ga_without_learning():
    config = GAConfig(population_size=12, generations=6)
    plain = list(GeneticAlgorithm(config, lambda s: score(hexlab.evaluate_gaits(ROBOT, s)), seed=2).run())
    wrapped = list(TransferGA(config, Transfer(TransferConfig(), ROBOT, score), seed=2).run())
    assert [s.best_fitness for s in plain] == [s.best_fitness for s in wrapped]
    np.testing.assert_array_equal(plain[-1].population, wrapped[-1].population)


@pytest.fixture(scope="module")
def transferability_run():
    pytest.importorskip("mujoco")
    pytest.importorskip("sklearn")
    config = GAConfig(population_size=10, generations=4)
    transfer = Transfer(TransferConfig(method="transferability", every=2, replays=2, physics_cycles=1), ROBOT, score,
                        seed=3)
    states = list(TransferGA(config, transfer, seed=3).run())
    return transfer, states


def test_transferability_replays_elites_on_schedule_and_rescores(transferability_run):
    transfer, states = transferability_run
    assert [o.generation for o in transfer.observations] == [0, 0, 2, 2, 4, 4]  # every 2nd from 0
    assert transfer.mujoco_walks == 6 and len({o.states for o in transfer.observations}) == 6
    last = states[-1]
    # the record's consistency: the fitness is what the final surrogate gives the population, and the best is its best
    np.testing.assert_allclose(transfer.evaluate(last.population), last.fitness, rtol=0, atol=1e-9)
    assert last.best_fitness == last.fitness.max() == last.history[-1].best and last.best_generation == 4
    raw = score(hexlab.evaluate_gaits(ROBOT, last.population))
    predicted = transfer.predict(behaviour(*hexlab.motion.evaluate_gaits_support(ROBOT, last.population)))
    np.testing.assert_allclose(last.fitness, raw - 100.0 * np.maximum(0.0, predicted - 1.0), atol=1e-9)
    for o in transfer.observations:
        assert 0.0 <= o.disagreement <= D_MAX and o.model_mm >= 0.0


def test_observations_rebuild_the_same_fitness(transferability_run):
    transfer, states = transferability_run
    rows = [o.to_dict() for o in transfer.observations]
    again = Transfer(transfer.config, ROBOT, score, seed=3, observations=rows)
    assert again.observations == transfer.observations and again.mujoco_walks == 6
    np.testing.assert_array_equal(again.evaluate(states[-1].population), transfer.evaluate(states[-1].population))
    with pytest.raises(hexlab.InvalidInputError, match="an observation must have the keys"):
        Observation.from_dict({"generation": 0})


def test_mujoco_in_the_loop_scores_the_physics_walk_within_budget():
    pytest.importorskip("mujoco")
    from hexlab.physics import evaluate_physics

    luts = np.random.default_rng(8).integers(0, 20, size=(3, 18, 9))
    transfer = Transfer(TransferConfig(method="mujoco", budget=5, physics_cycles=1), ROBOT, score)
    np.testing.assert_array_equal(transfer.evaluate(luts), score(evaluate_physics(ROBOT, luts, 1)))
    assert transfer.mujoco_walks == 3
    with pytest.raises(hexlab.InvalidInputError, match="would walk 6 gaits in MuJoCo, over its budget of 5"):
        transfer.evaluate(luts)


# ---------------------------------------------------------------- records and the CLI

def _hexlab(*args, check=True):
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "hexlab", *args], capture_output=True, text=True, timeout=600)
    if check:
        assert res.returncode == 0, res.stderr
    return res


def test_a_transfer_run_is_recorded_and_reproduced(tmp_path):
    from hexlab.runs import Run, read_manifest, read_state

    out = tmp_path / "env"
    res = _hexlab("evolve", "--generations", "3", "--population", "10", "--transfer", "envelope",
                  "--transfer-param", "models=3", "--transfer-param", "aggregate=worst", "--seed", "4",
                  "--out", str(out), "--quiet")
    manifest = read_manifest(out)
    assert manifest["transfer"] == TransferConfig(method="envelope", models=3, aggregate="worst").to_dict()
    assert "--transfer envelope --transfer-param models=3 --transfer-param aggregate=worst" in manifest["reproduce"]
    state = read_state(out)
    transfer = Transfer(TransferConfig(method="envelope", models=3, aggregate="worst"), ROBOT, score, seed=4)
    np.testing.assert_array_equal(transfer.evaluate(state.population), state.fitness)
    assert "transfer envelope: the fitness is not the model's score alone" in _hexlab("show", str(out)).stdout
    again = Run.create(tmp_path / "again", strategy="paper", config=GAConfig(population_size=10, generations=3),
                       seed=4, transfer=manifest["transfer"])
    again.execute()
    np.testing.assert_array_equal(read_state(tmp_path / "again").population, state.population)
    assert res.returncode == 0


def test_a_resumed_transferability_run_is_the_straight_run(tmp_path):
    pytest.importorskip("mujoco")
    from hexlab.runs import read_record, read_state

    flags = ["--population", "10", "--transfer", "transferability", "--transfer-param", "every=2",
             "--transfer-param", "physics_cycles=1", "--transfer-param", "replays=1", "--seed", "5", "--quiet"]
    _hexlab("evolve", "--generations", "4", *flags, "--out", str(tmp_path / "straight"))
    _hexlab("evolve", "--generations", "2", *flags, "--checkpoint-every", "1", "--out", str(tmp_path / "split"))
    _hexlab("resume", str(tmp_path / "split"), "--generations", "4", "--quiet")
    a, b = read_state(tmp_path / "straight"), read_state(tmp_path / "split")
    np.testing.assert_array_equal(a.population, b.population)
    np.testing.assert_array_equal(a.fitness, b.fitness)
    assert a.best_fitness == b.best_fitness and a.best_generation == b.best_generation
    record = read_record(tmp_path / "straight")
    assert record["transfer"]["method"] == "transferability"
    import json

    kept = json.loads((tmp_path / "straight" / "checkpoint.json").read_text())["state"]["transfer"]["observations"]
    assert [o["generation"] for o in kept] == [0, 2, 4]


def test_an_edited_replay_is_refused_on_resume(tmp_path):
    pytest.importorskip("mujoco")
    import json

    out = tmp_path / "tr"
    _hexlab("evolve", "--generations", "2", "--population", "10", "--transfer", "transferability",
            "--transfer-param", "every=2", "--transfer-param", "physics_cycles=1", "--seed", "6", "--quiet",
            "--out", str(out))
    doc = json.loads((out / "checkpoint.json").read_text())
    doc["state"]["transfer"]["observations"][0]["disagreement"] = 0.0
    (out / "checkpoint.json").write_text(json.dumps(doc))
    res = _hexlab("resume", str(out), "--generations", "3", check=False)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "checkpoint" in res.stderr


@pytest.mark.parametrize("args, match", [
    (["--transfer-param", "models=3"], "--transfer-param needs --transfer envelope, transferability or mujoco"),
    (["--transfer", "envelope", "--transfer-param", "budget=3"], "transfer method 'envelope' does not use it"),
    (["--transfer", "envelope", "--transfer-param", "models=0"], "--transfer-param: transfer models must be"),
    (["--transfer", "mujoco", "--generations", "2"], "walks every evaluation in MuJoCo: population 100 x"),
    (["--transfer", "jakobi"], "unknown --transfer 'jakobi' (choose from none, envelope, transferability, mujoco)"),
])
def test_bad_transfer_flags_are_one_line_and_exit_2(tmp_path, args, match):
    res = _hexlab("evolve", *args, "--out", str(tmp_path / "x"), check=False)
    assert res.returncode == 2 and match in res.stderr and not (tmp_path / "x").exists()


def test_a_map_takes_the_transfer_quality_and_keeps_the_models_measures(tmp_path):
    pytest.importorskip("ribs")
    from hexlab.illumination import IlluminationConfig
    from hexlab.illumination_record import IlluminationRun, read_elites, read_illumination

    config = IlluminationConfig(evaluations=200, batch_size=50)
    transfer = TransferConfig(method="envelope", models=2, aggregate="worst")
    run = IlluminationRun.create(tmp_path / "map", config, seed=2, transfer=transfer)
    run.execute()
    elites = read_elites(tmp_path / "map")
    quality = Transfer(transfer, ROBOT, score, seed=2)
    np.testing.assert_array_equal(elites.objective, quality.evaluate(elites.states))
    summary = hexlab.evaluate_gaits(ROBOT, elites.states)
    np.testing.assert_allclose(elites.measures[:, 0], summary.direction_deg, atol=1e-9)
    manifest = read_illumination(tmp_path / "map")
    assert manifest["transfer"] == transfer.to_dict() and "--transfer envelope" in manifest["reproduce"]
    res = _hexlab("illuminate", "--resume", str(tmp_path / "map"), "--transfer", "mujoco", check=False)
    assert res.returncode == 2 and "--transfer cannot change it" in res.stderr


def test_a_resumed_transferability_map_is_the_straight_map(tmp_path):
    pytest.importorskip("ribs")
    pytest.importorskip("mujoco")
    from hexlab.illumination_record import read_elites

    flags = ["--batch-size", "50", "--transfer", "transferability", "--transfer-param", "every=2",
             "--transfer-param", "physics_cycles=1", "--transfer-param", "replays=1", "--seed", "3", "--quiet"]
    _hexlab("illuminate", "--evaluations", "250", *flags, "--out", str(tmp_path / "straight"))
    _hexlab("illuminate", "--evaluations", "150", *flags, "--checkpoint-every", "1", "--out", str(tmp_path / "split"))
    _hexlab("illuminate", "--resume", str(tmp_path / "split"), "--evaluations", "250", "--quiet")
    a, b = read_elites(tmp_path / "straight"), read_elites(tmp_path / "split")
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.objective, b.objective)
    assert (a.objective < score(hexlab.evaluate_gaits(ROBOT, a.states)) - 1e-9).any()  # the penalty is in


def test_walk_check_compares_the_model_and_mujoco_on_the_same_increments():
    pytest.importorskip("mujoco")
    from hexlab.physics import _path_summary, simulate_physics
    from hexlab.transfer import walk_check

    luts = np.stack([hexlab.load_preset("tripod").states, hexlab.Gait.standing().states])
    check = walk_check(ROBOT, luts, 2)
    walk = simulate_physics(ROBOT, hexlab.load_preset("tripod"), 2)
    physics = _path_summary(walk.x_mm, walk.y_mm, walk.heading_deg, walk.height_mm, walk.cycle_start)
    model = hexlab.simulate(ROBOT, hexlab.load_preset("tripod"), 2).trajectory
    assert check["physics_mm"][0] == pytest.approx(physics["distance_mm"])
    assert check["model_mm"][0] == pytest.approx(2 * hexlab.evaluate_gaits(ROBOT, luts[0]).rho_mm[0], rel=1e-6)
    assert check["ratio"][0] == pytest.approx(check["physics_mm"][0] / check["model_mm"][0])
    assert 0.5 < check["ratio"][0] < 1.0 and check["direction_error_deg"][0] < 10 and not check["fell"][0]
    assert math.isnan(check["ratio"][1]) and check["disagreement"][1] == 0.0  # standing agrees: neither moves
    assert len(model.x_mm) == len(walk.x_mm)
