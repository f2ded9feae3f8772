"""The paper's genetic algorithm (section 3.2), batched, seeded, and driven by the caller.

One generation, for a population of ``P`` look-up tables (LUTs, ``(18, 9)`` ints
in ``0..n_states-1``; 162 genes flattened in C order, servo-major)::

    parents (P)          -- copy -->  offspring (P)
    offspring i  <- genes [a_i, b_i) of parent j_i, j_i != i     two-point crossover
    5 offspring  <- 10 distinct genes each set to a different state   mutation
    evaluate offspring
    slot i keeps the better of parent i and offspring i (a tie keeps the offspring)
    shuffle the slots

Because each slot can only keep or improve its fitness, the best individual is
never lost (the paper's "the best performing chromosome is always kept").

The caller owns the loop::

    ga = GeneticAlgorithm(GAConfig(), evaluate, seed=1)
    state = ga.init()
    while ga.stop_reason(state) is None:
        state = ga.step(state)

or ``for state in ga.run(): ...``. :class:`GAState` is frozen and holds plain data
only (arrays, numbers and the JSON-able bit-generator states), so a checkpoint of
it resumes the run exactly.

Randomness: one integer ``seed`` per run; ``SeedSequence(seed).spawn(4)`` gives
independent PCG64 streams for ``init``, ``crossover``, ``mutation`` and
``shuffle``. No draw depends on gene values or fitness, so changing the fitness
strategy changes neither the initial population nor any operator's draws.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Callable, Iterator, Mapping

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.gait import N_POSITIONS, N_SERVOS
from hexlab.jit import njit
from hexlab.readings import READINGS

__all__ = [
    "N_SERVOS",
    "N_POSITIONS",
    "N_GENES",
    "STREAMS",
    "GAConfig",
    "GenerationStats",
    "GAState",
    "GeneticAlgorithm",
    "random_population",
    "two_point_crossover",
    "mutate",
    "pair_tournament",
    "gene_diversity",
    "new_seed",
    "MAX_SEED",
]

N_GENES = N_SERVOS * N_POSITIONS  # 162
_GENES_U8 = np.arange(N_GENES, dtype=np.uint8)
#: Purposes of the independent random streams, in spawn order (never reorder).
STREAMS = ("init", "crossover", "mutation", "shuffle")
STOP_REASONS = ("target_fitness", "generations", "stagnation", "wall_time", "interrupted")

Evaluate = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class GAConfig:
    """GA settings; the defaults are the paper's (section 3.2).

    ====================  =======  ========================================================
    field                 default  meaning
    ====================  =======  ========================================================
    population_size       100      LUTs in the population (and offspring per generation)
    crossover_rate        1.0      probability that an offspring gets a crossover segment
    mutants               5        offspring mutated per generation
    genes_per_mutant      10       distinct genes changed in each mutant
    n_states              20       servo states per gene (0..19, 4.5 deg each)
    generations           700      generation budget (stop after this many steps)
    target_fitness        None     stop once the best fitness is >= this
    stagnation            None     stop after this many generations without improvement
    wall_time_s           None     stop once the run's accumulated wall time exceeds this
    gene_order            servo    crossover's gene order: ``servo`` (C order of the
                                   (18, 9) LUT) or ``position`` (MATLAB's column-major);
                                   a reading of the paper, see :mod:`hexlab.readings`
    ====================  =======  ========================================================
    """

    population_size: int = 100
    crossover_rate: float = 1.0
    mutants: int = 5
    genes_per_mutant: int = 10
    n_states: int = 20
    generations: int = 700
    target_fitness: float | None = None
    stagnation: int | None = None
    wall_time_s: float | None = None
    gene_order: str = READINGS["gene_order"].default

    def __post_init__(self) -> None:
        def integer(name: str, low: int, high: int | None = None, optional: bool = False) -> None:
            value = getattr(self, name)
            if value is None and optional:
                return
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low or (
                high is not None and value > high
            ):
                bound = f">= {low}" if high is None else f"in {low}..{high}"
                raise InvalidInputError(f"GAConfig.{name} must be an integer {bound}, got {value!r}")
            object.__setattr__(self, name, int(value))

        integer("population_size", 2)
        integer("mutants", 0, self.population_size)
        integer("genes_per_mutant", 0, N_GENES)
        integer("n_states", 2, 127)
        integer("generations", 0)
        integer("stagnation", 1, optional=True)
        rate = self.crossover_rate
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0.0 <= rate <= 1.0:
            raise InvalidInputError(f"GAConfig.crossover_rate must be a number in [0, 1], got {rate!r}")
        object.__setattr__(self, "crossover_rate", float(rate))
        object.__setattr__(self, "gene_order", READINGS["gene_order"].check(self.gene_order))
        for name in ("target_fitness", "wall_time_s"):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise InvalidInputError(f"GAConfig.{name} must be a finite number or None, got {value!r}")
            if name == "wall_time_s" and value <= 0:
                raise InvalidInputError(f"GAConfig.wall_time_s must be > 0, got {value!r}")
            object.__setattr__(self, name, float(value))

    @property
    def mutation_rate(self) -> float:
        """Share of all offspring genes mutated per generation (paper: 50/16200 = 0.31 %)."""
        return self.mutants * self.genes_per_mutant / (self.population_size * N_GENES)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "GAConfig":
        """Build from a mapping; unknown keys raise :class:`InvalidInputError` naming the valid ones."""
        valid = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(data) - set(valid))
        if unknown:
            raise InvalidInputError(f"unknown GA setting(s) {', '.join(unknown)}; valid settings: {', '.join(valid)}")
        return cls(**data)

    def replace(self, **changes: Any) -> "GAConfig":
        return self.from_dict({**self.to_dict(), **changes})


@dataclass(frozen=True)
class GenerationStats:
    """One row of the run's per-generation table (``generations.csv``)."""

    generation: int
    best: float
    mean: float
    std: float
    worst: float
    evaluations: int  # cumulative, including the initial population
    offspring_won: int  # slots whose offspring replaced the parent (ties included)
    diversity: float  # mean pairwise share of differing genes, see gene_diversity
    wall_time_s: float  # accumulated wall time at the end of the generation

    #: Columns that are identical for identical runs (all but wall time).
    DETERMINISTIC = ("generation", "best", "mean", "std", "worst", "evaluations", "offspring_won", "diversity")


@dataclass(frozen=True)
class GAState:
    """Everything the GA needs to continue, as plain data. Arrays are read-only.

    Attributes:
        population: ``(P, 18, 9)`` int8 LUTs.
        fitness: ``(P,)`` float64, fitness of each LUT.
        generation: steps taken (0 after :meth:`GeneticAlgorithm.init`).
        evaluations: fitness evaluations so far.
        rng_states: stream name -> ``bit_generator.state`` dict (JSON-able).
        best_lut: ``(18, 9)`` the best LUT so far; best_fitness, best_generation: its
            fitness and the generation in which it was first reached.
        history: one :class:`GenerationStats` per generation, 0..generation.
        elapsed_s: accumulated wall time of init and steps.
        stop_reason: set on the last state yielded by :meth:`GeneticAlgorithm.run`.
    """

    population: np.ndarray
    fitness: np.ndarray
    generation: int
    evaluations: int
    rng_states: Mapping[str, Mapping[str, Any]]
    best_lut: np.ndarray
    best_fitness: float
    best_generation: int
    history: tuple[GenerationStats, ...]
    elapsed_s: float = 0.0
    stop_reason: str | None = None

    def __post_init__(self) -> None:
        for name in ("population", "fitness", "best_lut"):
            arr = np.array(getattr(self, name), copy=True)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "rng_states", MappingProxyType(dict(self.rng_states)))

    def replace(self, **changes: Any) -> "GAState":
        return dataclasses.replace(self, **changes)


# ------------------------------------------------------------------ operators


#: Largest seed a run takes: the 128 bits :func:`new_seed` draws (records keep it as a JSON integer).
MAX_SEED = 2 ** 128 - 1


def new_seed() -> int:
    """A fresh 128-bit seed from the OS entropy pool (record it to reproduce the run)."""
    return int(np.random.SeedSequence().entropy)


def random_population(rng: np.random.Generator, size: int, n_states: int = 20) -> np.ndarray:
    """``(size, 18, 9)`` int8 LUTs with every gene uniform in ``0..n_states-1``."""
    return rng.integers(0, n_states, size=(size, N_SERVOS, N_POSITIONS), dtype=np.int8)


def two_point_crossover(
    parents: np.ndarray, rng: np.random.Generator, rate: float = 1.0, gene_order: str = "servo"
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Offspring ``i`` = parent ``i`` with genes ``[a_i, b_i)`` taken from parent ``j_i``.

    ``gene_order="servo"``: genes are numbered in C order of the ``(18, 9)`` LUT
    (servo-major, so a segment is a run of consecutive positions of one servo,
    spilling into the next servos). ``gene_order="position"``: in Fortran order, as
    MATLAB's linear indexing numbers an 18x9 matrix (position-major, so a segment
    is a run of consecutive servos of one static position, spilling into the next
    positions). The random draws are the same for both orders.
    ``j_i`` is uniform among the other ``P - 1`` parents; ``0 <= a_i < b_i <= 162``
    uniform over all such pairs. With ``rate < 1``, offspring ``i`` gets its segment
    with probability ``rate`` (else ``a_i = b_i = 0``); the draws are made anyway,
    so the stream advances the same.

    Args:
        parents: ``(P, 18, 9)`` LUTs.
    Returns:
        ``offspring (P, 18, 9)``, ``partner (P,)``, ``a (P,)``, ``b (P,)``.
    """
    if gene_order not in READINGS["gene_order"].choices:
        READINGS["gene_order"].check(gene_order)  # raises, naming the valid orders
    size = parents.shape[0]
    partner = (np.arange(size) + rng.integers(1, size, size=size)) % size
    first = rng.integers(0, N_GENES + 1, size=size)
    second = rng.integers(0, N_GENES, size=size)
    second = second + (second >= first)  # distinct from first, uniform over the rest
    a, b = np.minimum(first, second), np.maximum(first, second)
    crossed = rng.random(size) < rate
    a, b = np.where(crossed, a, 0), np.where(crossed, b, 0)
    a8, b8 = a.astype(np.uint8), b.astype(np.uint8)  # 0..162: the same comparisons on a quarter of the bytes
    take = (_GENES_U8 >= a8[:, None]) & (_GENES_U8 < b8[:, None])  # (P, 162), in gene_order numbering
    if gene_order == "position":
        take = take.reshape(size, N_POSITIONS, N_SERVOS).transpose(0, 2, 1)
    offspring = parents.copy()
    np.copyto(offspring, parents[partner], where=take.reshape(parents.shape))
    return offspring, partner, a, b


def mutate(
    population: np.ndarray,
    rng: np.random.Generator,
    mutants: int = 5,
    genes_per_mutant: int = 10,
    n_states: int = 20,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Set ``genes_per_mutant`` distinct genes of ``mutants`` distinct LUTs to new states.

    Each new state is uniform among the ``n_states - 1`` states other than the
    current one (drawn as an offset ``1..n_states-1`` added modulo ``n_states``, so
    the draw does not depend on the gene's value).

    Args:
        population: ``(P, 18, 9)`` LUTs (not modified).
    Returns:
        ``mutated (P, 18, 9)``, ``which (mutants,)`` LUT indices,
        ``sites (mutants, genes_per_mutant)`` flat gene indices.
    """
    size = population.shape[0]
    which = rng.choice(size, size=mutants, replace=False)
    sites = np.argsort(rng.random((mutants, N_GENES)), axis=1)[:, :genes_per_mutant]
    offsets = rng.integers(1, n_states, size=(mutants, genes_per_mutant))
    mutated = population.copy()
    flat = mutated.reshape(-1)  # a view: gene g of LUT i is flat[i * 162 + g]
    at = (which[:, None] * N_GENES + sites).ravel()  # distinct: distinct LUTs, distinct genes in each
    flat[at] = ((flat[at].astype(np.int16) + offsets.ravel()) % n_states).astype(flat.dtype)
    return mutated, which, sites


def pair_tournament(
    parents: np.ndarray, parent_fitness: np.ndarray, offspring: np.ndarray, offspring_fitness: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Slot ``i`` keeps the fitter of parent ``i`` and offspring ``i``; a tie keeps the offspring.

    Keeping the offspring on ties lets neutral mutations drift through the
    population instead of freezing it.

    Returns:
        ``population (P, 18, 9)``, ``fitness (P,)``, ``won (P,)`` bool (offspring kept).
    """
    won = offspring_fitness >= parent_fitness
    population = np.where(won[:, None, None], offspring, parents)
    return population, np.where(won, offspring_fitness, parent_fitness), won


def gene_diversity(population: np.ndarray, n_states: int = 20) -> float:
    """Mean share of genes that differ between two distinct LUTs of the population.

    ``P / (P - 1) * mean_g (1 - sum_k p_gk^2)`` with ``p_gk`` the share of LUTs whose
    gene ``g`` is in state ``k``: 0 for identical LUTs, about ``1 - 1/n_states`` for a
    uniformly random population.
    """
    size = population.shape[0]
    flat = population.reshape(size, -1)
    genes = flat.shape[1]
    counts = np.empty((genes, n_states), dtype=np.int64)
    if not _count_states(flat, n_states, counts):  # a state out of range: counted as before, bin by bin
        flat = flat.astype(np.int64)
        counts = np.bincount((np.arange(genes) * n_states + flat).ravel(), minlength=genes * n_states)
        counts = counts.reshape(genes, n_states)
    share = counts / size
    return float(size / (size - 1) * np.mean(1.0 - np.sum(share * share, axis=1)))


@njit(cache=True)
def _count_states(flat, n_states, counts):
    """``counts[g, k]``: the LUTs (rows of ``flat``) whose gene ``g`` is in state ``k``; ``False`` if a state
    is outside ``0..n_states-1`` (``counts`` is then unfinished)."""
    counts[:] = 0
    for i in range(flat.shape[0]):
        for g in range(flat.shape[1]):
            k = flat[i, g]
            if k < 0 or k >= n_states:
                return False
            counts[g, k] += 1
    return True


# ------------------------------------------------------------------ the GA


def _generator(state: Mapping[str, Any]) -> np.random.Generator:
    bit = np.random.PCG64()
    bit.state = dict(state)
    return np.random.Generator(bit)


class GeneticAlgorithm:
    """The paper's GA over ``(18, 9)`` LUTs, maximising ``evaluate``.

    Args:
        config: :class:`GAConfig` (default: the paper's settings).
        evaluate: ``(B, 18, 9)`` int LUTs -> ``(B,)`` finite fitness, higher is better.
        seed: non-negative integer; ``None`` draws one (see :func:`new_seed`),
            kept in :attr:`seed` so the run can be reproduced.
    """

    def __init__(self, config: GAConfig | None, evaluate: Evaluate, seed: int | None = None) -> None:
        if config is None:
            config = GAConfig()
        if not isinstance(config, GAConfig):
            raise InvalidInputError(f"config must be a GAConfig, got {type(config).__name__}")
        if not callable(evaluate):
            raise InvalidInputError(f"evaluate must be callable, got {type(evaluate).__name__}")
        if seed is None:
            seed = new_seed()
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
            raise InvalidInputError(f"seed must be an integer in 0..2**128 - 1 or None, got "
                                    f"{seed if len(str(seed)) < 50 else str(seed)[:20] + '...'!r}")
        self.config = config
        self.evaluate = evaluate
        self.seed = int(seed)

    # -- helpers
    def _fitness(self, population: np.ndarray) -> np.ndarray:
        fitness = np.asarray(self.evaluate(population), dtype=np.float64)
        if fitness.shape != (population.shape[0],):
            raise InvalidInputError(
                f"evaluate returned shape {fitness.shape}, expected ({population.shape[0]},)"
            )
        if not np.all(np.isfinite(fitness)):
            raise InvalidInputError("evaluate returned non-finite fitness values")
        return fitness

    def _stats(self, generation, population, fitness, evaluations, won, elapsed) -> GenerationStats:
        return GenerationStats(
            generation=generation,
            best=float(fitness.max()),
            mean=float(fitness.mean()),
            std=float(fitness.std()),
            worst=float(fitness.min()),
            evaluations=int(evaluations),
            offspring_won=int(won),
            diversity=gene_diversity(population, self.config.n_states),
            wall_time_s=float(elapsed),
        )

    # -- public API
    def init(self) -> GAState:
        """Generation 0: a random population, evaluated."""
        start = time.perf_counter()
        streams = {
            name: np.random.Generator(np.random.PCG64(child))
            for name, child in zip(STREAMS, np.random.SeedSequence(self.seed).spawn(len(STREAMS)))
        }
        population = random_population(streams["init"], self.config.population_size, self.config.n_states)
        fitness = self._fitness(population)
        best = int(np.argmax(fitness))
        elapsed = time.perf_counter() - start
        return GAState(
            population=population,
            fitness=fitness,
            generation=0,
            evaluations=population.shape[0],
            rng_states={name: g.bit_generator.state for name, g in streams.items()},
            best_lut=population[best],
            best_fitness=float(fitness[best]),
            best_generation=0,
            history=(self._stats(0, population, fitness, population.shape[0], 0, elapsed),),
            elapsed_s=elapsed,
        )

    def step(self, state: GAState) -> GAState:
        """One generation: crossover, mutation, evaluation, pair tournament, shuffle."""
        start = time.perf_counter()
        cfg = self.config
        if state.population.shape != (cfg.population_size, N_SERVOS, N_POSITIONS):
            raise InvalidInputError(
                f"state.population must have shape ({cfg.population_size}, {N_SERVOS}, {N_POSITIONS}), "
                f"got {state.population.shape}"
            )
        rngs = self._streams(state)
        offspring, _, _, _ = two_point_crossover(state.population, rngs["crossover"], cfg.crossover_rate,
                                              cfg.gene_order)
        offspring, _, _ = mutate(offspring, rngs["mutation"], cfg.mutants, cfg.genes_per_mutant, cfg.n_states)
        offspring_fitness = self._fitness(offspring)
        population, fitness, won = pair_tournament(state.population, state.fitness, offspring, offspring_fitness)
        order = rngs["shuffle"].permutation(cfg.population_size)
        population, fitness = population[order], fitness[order]

        generation = state.generation + 1
        evaluations = state.evaluations + cfg.population_size
        best = int(np.argmax(fitness))
        improved = fitness[best] > state.best_fitness
        elapsed = state.elapsed_s + (time.perf_counter() - start)
        rng_states = {name: g.bit_generator.state for name, g in rngs.items()}
        self._live = rngs  # where they are now is what the new state records: the next step goes on with them
        return GAState(
            population=population,
            fitness=fitness,
            generation=generation,
            evaluations=evaluations,
            rng_states=rng_states,
            best_lut=population[best] if improved else state.best_lut,
            best_fitness=float(fitness[best]) if improved else state.best_fitness,
            best_generation=generation if improved else state.best_generation,
            history=state.history
            + (self._stats(generation, population, fitness, evaluations, int(won.sum()), elapsed),),
            elapsed_s=elapsed,
        )

    def _streams(self, state: GAState) -> dict[str, np.random.Generator]:
        """The random streams at ``state.rng_states``: the previous step's generators when they are exactly
        there (a run's next step), else new ones set to those states (making one costs ~20 us)."""
        live = self.__dict__.pop("_live", None) or {}  # taken, so two steps never draw from one generator
        out = {}
        for name in STREAMS:
            recorded = state.rng_states[name]
            rng = live.get(name)
            out[name] = rng if rng is not None and rng.bit_generator.state == recorded else _generator(recorded)
        return out

    def __getstate__(self) -> dict[str, Any]:  # copies and pickles start from the recorded states
        return {k: v for k, v in self.__dict__.items() if k != "_live"}

    def stop_reason(self, state: GAState) -> str | None:
        """Why the run should stop after ``state`` (``None``: keep going).

        Checked in order: ``target_fitness``, ``generations``, ``stagnation``, ``wall_time``.
        """
        cfg = self.config
        if cfg.target_fitness is not None and state.best_fitness >= cfg.target_fitness:
            return "target_fitness"
        if state.generation >= cfg.generations:
            return "generations"
        if cfg.stagnation is not None and state.generation - state.best_generation >= cfg.stagnation:
            return "stagnation"
        if cfg.wall_time_s is not None and state.elapsed_s >= cfg.wall_time_s:
            return "wall_time"
        return None

    def run(self, state: GAState | None = None) -> Iterator[GAState]:
        """Yield generation states until a stop criterion holds.

        Starts with :meth:`init` (yielded) when ``state`` is ``None``, else continues
        from ``state`` (not yielded again). The last state yielded has
        ``stop_reason`` set. Stop iterating early to interrupt the run.
        """
        if state is None:
            state = self.init()
            reason = self.stop_reason(state)
            yield state.replace(stop_reason=reason) if reason else state
            if reason:
                return
        elif self.stop_reason(state):
            return
        while True:
            state = self.step(state)
            reason = self.stop_reason(state)
            if reason:
                yield state.replace(stop_reason=reason)
                return
            yield state


#: Why a run ended (:meth:`GeneticAlgorithm.stop_reason`), in words for a person.
STOP_REASON_TEXT = {
    "generations": "finished: ran every generation of its budget",
    "target_fitness": "finished early: reached the target fitness",
    "stagnation": "finished early: no improvement for the stagnation limit",
    "wall_time": "finished early: used its wall-time budget",
}


def stop_text(reason: str | None) -> str:
    """``reason`` (a stop reason, ``"stopped"``, ``"interrupted"`` or ``None``) in words."""
    if reason is None:
        return "running"
    return STOP_REASON_TEXT.get(reason, {"stopped": "stopped by the user", "interrupted": "interrupted"}.get(reason, reason))
