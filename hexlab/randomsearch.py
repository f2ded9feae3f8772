"""Random search: the control a GA result is read beside, on the same budget.

The GA of the paper evaluates a population of 100 random tables, then 100 offspring per
generation: 70,100 tables in 700 generations. :func:`random_search` draws that many
tables instead, each gene uniform in ``0..n_states-1`` as in the GA's first population,
and keeps the best under each of several
scores of the **same** draws: the simulation (the slow part) runs once per motion rule
and every fitness reading and strategy scores its output.

``index`` counts tables in draw order from 0; the table with index ``i`` is the one the GA
would have drawn by generation ``i // population`` had it drawn at random, so
:attr:`RandomSearch.generation_reached` compares with a GA's generation to a fitness.

Example:
    >>> from hexlab.fitness import get_strategy
    >>> from hexlab.motion import evaluate_gaits
    >>> from hexlab.robot import default_robot
    >>> robot = default_robot()
    >>> found = random_search(300, 1, lambda luts: evaluate_gaits(robot, luts),
    ...                       {"paper": lambda s: get_strategy("paper")(s).total}, batch_size=100)
    >>> found["paper"].evaluations, found["paper"].best_states.shape
    (300, (18, 9))
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.gait import N_POSITIONS, N_SERVOS

__all__ = ["RandomSearch", "random_search", "draw"]


@dataclass(frozen=True)
class RandomSearch:
    """The outcome of one random search under one score.

    Attributes:
        evaluations: tables drawn and scored.
        best: the highest score.
        best_index: draw index of the (first) table scoring ``best``.
        best_states: ``(18, 9)`` int8, that table.
        reach: the score asked for (``None``: not asked).
        reached_index: draw index of the first table scoring at least ``reach`` (-1: none did).
        population: tables per GA generation, for :attr:`generation_reached`.
    """

    evaluations: int
    best: float
    best_index: int
    best_states: np.ndarray
    reach: float | None
    reached_index: int
    population: int

    @property
    def generation_reached(self) -> float:
        """The GA generation by which as many tables were drawn as needed to reach ``reach`` (NaN: never)."""
        return float(self.reached_index // self.population) if self.reached_index >= 0 else float("nan")


def draw(rng: np.random.Generator, count: int, n_states: int = 20) -> np.ndarray:
    """``(count, 18, 9)`` int8 random tables, every gene uniform in ``0..n_states-1``.

    Drawn as 32-bit integers, whose stream does not depend on how the tables are split
    into calls (numpy's 8-bit draws buffer within one call), so a search's tables are the
    same whatever its batch size.
    """
    return rng.integers(0, n_states, size=(count, N_SERVOS, N_POSITIONS), dtype=np.int32).astype(np.int8)


def random_search(evaluations: int, seed, summarize: Callable[[np.ndarray], object],
                  scores: Mapping[str, Callable[[object], np.ndarray]], *, batch_size: int = 10_000,
                  reach: float | None = None, n_states: int = 20, population: int = 100) -> dict[str, RandomSearch]:
    """The best of ``evaluations`` random tables under each of ``scores``, the same tables for all.

    Args:
        evaluations: how many tables (the GA's budget: ``population * (generations + 1)``).
        seed: anything :func:`numpy.random.default_rng` takes; the draws are
            ``default_rng(seed)``'s, ``batch_size`` tables at a time (the batch size does not
            change which tables are drawn).
        summarize: ``(B, 18, 9)`` tables -> what the scores take (e.g. a ``CycleSummary``).
        scores: name -> ``summary -> (B,)`` float, higher is better.
        batch_size: tables simulated per call.
        reach: also find the first table scoring at least this (e.g. the paper's 61.06).
        n_states, population: the GA's states per gene and tables per generation.

    Returns:
        name -> :class:`RandomSearch`, in the order of ``scores``.

    Raises:
        InvalidInputError: a budget or batch size that is not a positive integer, no scores,
            or a score of the wrong shape or with a non-finite value.
    """
    for name, value in (("evaluations", evaluations), ("batch_size", batch_size), ("population", population)):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
            raise InvalidInputError(f"random search: {name} must be a positive integer, got {value!r}")
    if not scores:
        raise InvalidInputError("random search: give at least one score")
    rng = np.random.default_rng(seed)
    best = {k: (-np.inf, -1, None) for k in scores}
    reached = dict.fromkeys(scores, -1)
    done = 0
    while done < evaluations:
        luts = draw(rng, min(batch_size, evaluations - done), n_states)
        summary = summarize(luts)
        for name, score in scores.items():
            value = np.asarray(score(summary), dtype=np.float64)
            if value.shape != (len(luts),) or not np.all(np.isfinite(value)):
                raise InvalidInputError(f"random search: score {name!r} must give {len(luts)} finite values, "
                                        f"got shape {value.shape}")
            i = int(np.argmax(value))
            if value[i] > best[name][0]:
                best[name] = (float(value[i]), done + i, luts[i].copy())
            if reach is not None and reached[name] < 0 and (value >= reach).any():
                reached[name] = done + int(np.argmax(value >= reach))
        done += len(luts)
    return {k: RandomSearch(evaluations, v[0], v[1], v[2], reach, reached[k], population) for k, v in best.items()}
