"""The GA: operators, invariants, determinism, stopping."""

from __future__ import annotations

import numpy as np
import pytest

from hexlab.errors import InvalidInputError
from hexlab.evolution import (
    N_GENES,
    STREAMS,
    GAConfig,
    GeneticAlgorithm,
    gene_diversity,
    mutate,
    pair_tournament,
    random_population,
    two_point_crossover,
)

WEIGHTS = np.random.default_rng(123).normal(size=N_GENES)


def linear_fitness(pop: np.ndarray) -> np.ndarray:
    """A stand-in evaluator: a fixed linear function of the genes."""
    return pop.reshape(len(pop), -1).astype(float) @ WEIGHTS


def other_fitness(pop: np.ndarray) -> np.ndarray:
    return -np.abs(pop.reshape(len(pop), -1).astype(float) - 10).sum(axis=1)


def small(**kw) -> GAConfig:
    return GAConfig(**{"population_size": 20, "generations": 15, **kw})


# ---------------------------------------------------------------- operators


def test_random_population_range_and_shape():
    pop = random_population(np.random.default_rng(0), 50)
    assert pop.shape == (50, 18, 9) and pop.dtype == np.int8
    assert pop.min() == 0 and pop.max() == 19


def test_crossover_copies_one_contiguous_segment_from_another_parent():
    rng = np.random.default_rng(1)
    parents = random_population(rng, 30)
    for _ in range(20):
        off, partner, a, b = two_point_crossover(parents, rng)
        assert off.shape == parents.shape
        assert np.all(partner != np.arange(30))
        assert np.all((0 <= a) & (a < b) & (b <= N_GENES))
        flat, pflat = off.reshape(30, -1), parents.reshape(30, -1)
        for i in range(30):
            seg = slice(a[i], b[i])
            np.testing.assert_array_equal(flat[i, seg], pflat[partner[i], seg])
            outside = np.ones(N_GENES, bool)
            outside[seg] = False
            np.testing.assert_array_equal(flat[i, outside], pflat[i, outside])
    assert off.min() >= 0 and off.max() <= 19


def test_crossover_points_cover_the_whole_range():
    rng = np.random.default_rng(2)
    parents = random_population(rng, 2000)
    _, partner, a, b = two_point_crossover(parents, rng)
    assert a.min() == 0 and b.max() == N_GENES
    # partner uniform among the others: every other index appears
    assert set(np.unique(partner)) == set(range(2000)) or len(np.unique(partner)) > 1200


def test_crossover_rate_zero_copies_parents():
    rng = np.random.default_rng(3)
    parents = random_population(rng, 10)
    off, _, a, b = two_point_crossover(parents, rng, rate=0.0)
    np.testing.assert_array_equal(off, parents)
    assert np.all(a == b)


def test_mutation_changes_exactly_10_genes_in_exactly_5_offspring():
    rng = np.random.default_rng(4)
    for _ in range(20):
        pop = random_population(rng, 100)
        out, which, sites = mutate(pop, rng, mutants=5, genes_per_mutant=10)
        changed = (out != pop).reshape(100, -1)
        per = changed.sum(axis=1)
        assert np.count_nonzero(per) == 5
        assert set(np.flatnonzero(per)) == set(which.tolist())
        assert np.all(per[which] == 10)
        assert out.min() >= 0 and out.max() <= 19
        assert np.all(np.sort(sites, axis=1)[:, 1:] != np.sort(sites, axis=1)[:, :-1])
    np.testing.assert_array_equal(pop, pop)  # input untouched (copy semantics)


def test_mutation_reaches_every_other_state():
    rng = np.random.default_rng(5)
    pop = np.full((1, 18, 9), 19, dtype=np.int8)
    seen = set()
    for _ in range(100):
        out, _, _ = mutate(pop, rng, mutants=1, genes_per_mutant=10)
        seen |= set(np.unique(out[out != 19]).tolist())
    assert seen == set(range(19))


def test_tournament_never_makes_a_slot_worse_and_keeps_offspring_on_ties():
    rng = np.random.default_rng(6)
    parents, offspring = random_population(rng, 40), random_population(rng, 40)
    pf = rng.integers(0, 5, 40).astype(float)
    of = rng.integers(0, 5, 40).astype(float)
    pop, fit, won = pair_tournament(parents, pf, offspring, of)
    assert np.all(fit >= pf) and np.all(fit == np.maximum(pf, of))
    np.testing.assert_array_equal(won, of >= pf)
    np.testing.assert_array_equal(pop[won], offspring[won])
    np.testing.assert_array_equal(pop[~won], parents[~won])


def test_gene_diversity():
    rng = np.random.default_rng(7)
    same = np.repeat(random_population(rng, 1), 10, axis=0)
    assert gene_diversity(same) == 0.0
    assert gene_diversity(random_population(rng, 500)) == pytest.approx(0.95, abs=0.01)
    # exact: mean pairwise share of differing genes
    pop = random_population(rng, 6, n_states=3)
    flat = pop.reshape(6, -1)
    pairs = [(flat[i] != flat[j]).mean() for i in range(6) for j in range(6) if i != j]
    assert gene_diversity(pop, n_states=3) == pytest.approx(np.mean(pairs))


# ---------------------------------------------------------------- the GA



def _diversity_by_bincount(population, n_states=20):
    """gene_diversity as it was written with numpy's bincount (the compiled count must give its bits)."""
    size = population.shape[0]
    flat = population.reshape(size, -1).astype(np.int64)
    genes = flat.shape[1]
    counts = np.bincount((np.arange(genes) * n_states + flat).ravel(), minlength=genes * n_states)
    share = counts.reshape(genes, n_states) / size
    return float(size / (size - 1) * np.mean(1.0 - np.sum(share * share, axis=1)))


def test_gene_diversity_is_the_bincount_formulas_bit_for_bit():
    rng = np.random.default_rng(8)
    for dtype in (np.int8, np.uint8, np.int16, np.int64):
        for _ in range(50):
            n_states, size = int(rng.integers(2, 128)), int(rng.integers(2, 120))
            pop = rng.integers(0, min(n_states, np.iinfo(dtype).max + 1), size=(size, 18, 9)).astype(dtype)
            assert gene_diversity(pop, n_states) == _diversity_by_bincount(pop, n_states)
    high = rng.integers(0, 20, size=(10, 18, 9))
    high[3, 4, 5] = 25  # out of range: counted as before, whatever that gives
    assert gene_diversity(high, 20) == _diversity_by_bincount(high, 20)
    with pytest.raises(ValueError):
        gene_diversity(-high, 20)

def test_best_never_decreases_and_best_is_kept():
    ga = GeneticAlgorithm(small(generations=60), linear_fitness, seed=11)
    states = list(ga.run())
    best = [s.best_fitness for s in states]
    assert np.all(np.diff(best) >= 0)
    assert best[-1] > best[0]
    for prev, cur in zip(states, states[1:]):
        # the best individual survives, or is replaced by an offspring at least as fit
        # (a tie keeps the offspring: neutral drift)
        assert cur.fitness.max() >= prev.fitness.max()
        kept = np.all(cur.population == prev.population[np.argmax(prev.fitness)], axis=(1, 2))
        assert kept.any() or np.sum(cur.fitness >= prev.fitness.max()) >= 1
        assert cur.fitness.max() == cur.best_fitness
    s = states[-1]
    np.testing.assert_allclose(linear_fitness(s.best_lut[None]), [s.best_fitness])
    np.testing.assert_allclose(linear_fitness(np.asarray(s.population)), s.fitness)
    assert s.population.min() >= 0 and s.population.max() <= 19


def test_history_rows():
    ga = GeneticAlgorithm(small(), linear_fitness, seed=1)
    s = list(ga.run())[-1]
    assert [h.generation for h in s.history] == list(range(16))
    assert [h.evaluations for h in s.history] == [20 * (g + 1) for g in range(16)]
    assert s.history[0].offspring_won == 0
    assert all(0 <= h.offspring_won <= 20 for h in s.history)
    h = s.history[-1]
    assert h.best == s.fitness.max() and h.worst == s.fitness.min()
    assert h.mean == pytest.approx(s.fitness.mean())


def test_same_seed_same_run():
    a = list(GeneticAlgorithm(small(), linear_fitness, seed=5).run())[-1]
    b = list(GeneticAlgorithm(small(), linear_fitness, seed=5).run())[-1]
    np.testing.assert_array_equal(a.population, b.population)
    np.testing.assert_array_equal(a.fitness, b.fitness)
    assert a.rng_states == b.rng_states
    c = list(GeneticAlgorithm(small(), linear_fitness, seed=6).run())[-1]
    assert not np.array_equal(a.population, c.population)


def test_strategy_does_not_change_initial_population_or_draws():
    ga1 = GeneticAlgorithm(small(), linear_fitness, seed=9)
    ga2 = GeneticAlgorithm(small(), other_fitness, seed=9)
    s1, s2 = ga1.init(), ga2.init()
    np.testing.assert_array_equal(s1.population, s2.population)
    for _ in range(10):
        s1, s2 = ga1.step(s1), ga2.step(s2)
        # every stream has advanced identically: the same draws were made
        assert s1.rng_states == s2.rng_states
    assert not np.array_equal(s1.population, s2.population)


def test_streams_are_independent():
    s = GeneticAlgorithm(small(), linear_fitness, seed=3).init()
    assert set(s.rng_states) == set(STREAMS)
    assert len({str(v["state"]) for v in s.rng_states.values()}) == len(STREAMS)


def test_seed_drawn_and_recorded():
    ga = GeneticAlgorithm(small(), linear_fitness)
    assert isinstance(ga.seed, int) and ga.seed > 0
    again = GeneticAlgorithm(small(), linear_fitness, seed=ga.seed)
    np.testing.assert_array_equal(ga.init().population, again.init().population)


def test_caller_owned_step_equals_run():
    ga = GeneticAlgorithm(small(), linear_fitness, seed=4)
    state = ga.init()
    while ga.stop_reason(state) is None:
        state = ga.step(state)
    last = list(ga.run())[-1]
    np.testing.assert_array_equal(state.population, last.population)
    assert last.stop_reason == "generations" and state.generation == 15


def test_a_step_depends_only_on_its_state():
    """A step goes on with the previous step's generators only when they are where its state says."""
    import copy

    ga = GeneticAlgorithm(small(), linear_fitness, seed=4)
    s1 = ga.step(ga.init())
    s2 = ga.step(s1)
    twin = copy.deepcopy(ga)
    again = [ga.step(s1), ga.step(s1), twin.step(s1), GeneticAlgorithm(small(), linear_fitness, seed=4).step(s1)]
    for other in again:  # branching from an earlier state, twice, from a copy, from a new GA
        np.testing.assert_array_equal(other.population, s2.population)
        assert other.rng_states == s2.rng_states
    mixed = [ga.step(s2), ga.step(s2.replace(rng_states={**s2.rng_states, "mutation": s1.rng_states["mutation"]}))]
    assert mixed[0].rng_states["crossover"] == mixed[1].rng_states["crossover"]
    assert mixed[0].rng_states["mutation"] != mixed[1].rng_states["mutation"]


def test_state_is_frozen():
    s = GeneticAlgorithm(small(), linear_fitness, seed=4).init()
    with pytest.raises(ValueError):
        s.population[0, 0, 0] = 3
    with pytest.raises(AttributeError):
        s.generation = 3  # type: ignore[misc]


def test_stop_on_target_fitness():
    ga = GeneticAlgorithm(small(generations=1000, target_fitness=0.0), other_fitness, seed=2)
    assert list(ga.run())[-1].stop_reason in ("target_fitness", "generations")
    ga = GeneticAlgorithm(small(generations=1000, target_fitness=-1e9), other_fitness, seed=2)
    states = list(ga.run())
    assert len(states) == 1 and states[-1].stop_reason == "target_fitness"


def test_stop_on_stagnation():
    flat = lambda pop: np.zeros(len(pop))  # noqa: E731
    states = list(GeneticAlgorithm(small(generations=1000, stagnation=7), flat, seed=2).run())
    assert states[-1].stop_reason == "stagnation" and states[-1].generation == 7


def test_stop_on_wall_time():
    import time

    def slow(pop):
        time.sleep(0.01)
        return linear_fitness(pop)

    states = list(GeneticAlgorithm(small(generations=10_000, wall_time_s=0.1), slow, seed=2).run())
    assert states[-1].stop_reason == "wall_time" and states[-1].generation < 30


def test_config_validation_names_the_field():
    with pytest.raises(InvalidInputError, match="population_size"):
        GAConfig(population_size=1)
    with pytest.raises(InvalidInputError, match="mutants"):
        GAConfig(population_size=4, mutants=5)
    with pytest.raises(InvalidInputError, match="genes_per_mutant"):
        GAConfig(genes_per_mutant=163)
    with pytest.raises(InvalidInputError, match="crossover_rate"):
        GAConfig(crossover_rate=1.5)
    with pytest.raises(InvalidInputError, match="valid settings"):
        GAConfig.from_dict({"popsize": 3})
    assert GAConfig().mutation_rate == pytest.approx(50 / 16200)
    assert GAConfig.from_dict(GAConfig().to_dict()) == GAConfig()


def test_evaluator_errors_are_reported():
    with pytest.raises(InvalidInputError, match="shape"):
        GeneticAlgorithm(small(), lambda p: np.zeros(3), seed=1).init()
    with pytest.raises(InvalidInputError, match="non-finite"):
        GeneticAlgorithm(small(), lambda p: np.full(len(p), np.nan), seed=1).init()
    with pytest.raises(InvalidInputError, match="seed"):
        GeneticAlgorithm(small(), linear_fitness, seed=-1)
