"""Illumination: MAP-Elites over gaits, with pyribs (docs/illumination.md).

The paper's GA returns one gait; its §4 is the story of that one objective being
gamed (diagonal walking, arcs, inefficiency). MAP-Elites (Mouret & Clune 2015)
instead keeps the best gait found for every *kind* of behaviour: the behaviour
space is cut into cells, and each cell holds its elite. Iteration::

    parents  <- B elites drawn uniformly from the archive (random LUTs at first)
    children <- the GA's mutation operator on every parent (genes_per_child genes)
    evaluate children: one closed cycle each (hexlab.evaluate_gaits), batched
    each child replaces the elite of its cell if it scores higher (or fills it)

The archive, the scheduler and the insertion rule are pyribs' (``GridArchive``,
``CVTArchive``, ``Scheduler``); only the emitter is hexlab's, because a gait is a
table of integer servo states and pyribs' emitters vary real vectors.

Behaviour descriptors (:data:`DESCRIPTORS`):

=========  ====  ==================================================================
name       dims  measures (units) and archive
=========  ====  ==================================================================
travel     2     direction of travel (deg from ahead, CCW +, [-180, 180]) x heading
                 change per cycle (deg, CCW +, clipped to [-30, 30]): the axes along
                 which §4's strategies were gamed; a 36 x 30 grid (10 deg x 2 deg)
duty       6     duty factor of each leg (FR, MR, RR, FL, ML, RL): the share of the
                 cycle's poses in which its foot supports the body, [0, 1] (Cully et
                 al. 2015); a CVT archive of ``cvt_cells`` cells
=========  ====  ==================================================================

Quality: any registered fitness strategy (:func:`hexlab.get_strategy`), or
``"rho"``, the distance walked per cycle in mm.

Randomness: ``SeedSequence(seed).spawn(3)`` gives the streams ``init`` (the first
batch of random LUTs), ``variation`` (parent choice and mutation) and ``cvt``
(the CVT centroids). Parents are drawn from the elites sorted by cell, so the
draw depends only on the archive's content, and an archive rebuilt from its
saved arrays continues exactly (:mod:`hexlab.illumination_record`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Mapping

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.evolution import MAX_SEED, mutate, random_population
from hexlab.fitness import get_strategy, strategy_names
from hexlab.motion import evaluate_gaits, evaluate_gaits_support
from hexlab.robot import LEG_NAMES

__all__ = [
    "DESCRIPTORS",
    "STREAMS",
    "Descriptor",
    "IlluminationConfig",
    "IterationStats",
    "Elites",
    "Illumination",
    "duty_factors",
    "quality_names",
    "evaluate_behaviour",
]

#: Purposes of the independent random streams, in spawn order (never reorder).
STREAMS = ("init", "variation", "cvt")
#: The distance walked per cycle (mm) as quality, beside the registered strategies.
RHO = "rho"


# ------------------------------------------------------------------ descriptors


def duty_factors(robot, states) -> np.ndarray:
    """Duty factor of every leg: the share of one cycle's poses with its foot on the ground.

    The cycle's poses are the ones :class:`~hexlab.summary.CycleSummary` averages
    over: every servo increment from LUT position 1 through 2..9 and back to 1
    (the pose at position 1 counted once, at the end); a gait that holds one
    pose has that pose. Support is the static model's (:mod:`hexlab.static`),
    counted during the walk of :func:`hexlab.motion.evaluate_gaits_support`, so a
    ``duty`` map walks each gait once.

    Args:
        robot: a :class:`hexlab.Robot` (a damaged one too, :mod:`hexlab.damage`).
        states: ``(B, 18, 9)`` int LUTs (or one ``(18, 9)``).

    Returns:
        ``(B, 6)`` float in [0, 1], legs FR, MR, RR, FL, ML, RL.
    """
    summary, support = evaluate_gaits_support(robot, states)
    return _duty(robot, states, summary, support)


@dataclass(frozen=True)
class Descriptor:
    """A behaviour space: how to measure a gait and how to cut the space into cells.

    ``measure(robot, states (B, 18, 9), summary, support) -> (B, len(labels))``;
    ``support`` is the walk's per-leg support counts (:func:`hexlab.motion.evaluate_gaits_support`)
    when ``uses_support``, else ``None``. Measures beyond ``ranges`` go to the
    edge cells (pyribs clips them). ``cells`` is the grid's cells per dimension,
    or ``None`` for a CVT archive (``cvt_cells`` of the config).
    """

    name: str
    labels: tuple[str, ...]
    ranges: tuple[tuple[float, float], ...]
    cells: tuple[int, ...] | None
    measure: Callable[[Any, np.ndarray, Any, Any], np.ndarray]
    description: str
    uses_support: bool = False
    titles: tuple[str, ...] = ()  # the measures in plain words, with units (figures, the app); labels are the code's

    def evaluate(self, robot, states: np.ndarray):
        """``(summary, measures)`` of ``states (B, 18, 9)``: one walk each."""
        if self.uses_support:
            summary, support = evaluate_gaits_support(robot, states)
        else:
            summary, support = evaluate_gaits(robot, states), None
        return summary, self.measure(robot, states, summary, support)


def _travel(robot, states, summary, support) -> np.ndarray:
    return np.stack([summary.direction_deg, summary.heading_change_deg], axis=1)


def _duty(robot, states, summary, support) -> np.ndarray:
    """:func:`duty_factors`: the walk's support counts over the cycle's poses."""
    return support / np.maximum(summary.increments, 1)[:, None]


DESCRIPTORS: Mapping[str, Descriptor] = {
    "travel": Descriptor("travel", ("direction_deg", "heading_change_deg"), ((-180.0, 180.0), (-30.0, 30.0)),
                         (36, 30), _travel, "direction of travel x heading change per cycle (36 x 30 grid)",
                         titles=("direction of travel (° from ahead, left +)", "turn per cycle (°, left +)")),
    "duty": Descriptor("duty", tuple(f"duty_{leg}" for leg in LEG_NAMES), ((0.0, 1.0),) * 6, None, _duty,
                       "duty factor of each leg (6-D, CVT archive)", uses_support=True,
                       titles=tuple(f"duty factor {leg} (share of the cycle on the ground)" for leg in LEG_NAMES)),
}


def get_descriptor(name: str) -> Descriptor:
    """The descriptor called ``name``; an unknown name raises listing the valid ones."""
    try:
        return DESCRIPTORS[name]
    except (KeyError, TypeError):
        raise InvalidInputError(f"unknown descriptor {name!r}; valid descriptors: {', '.join(DESCRIPTORS)}") from None


def quality_names() -> tuple[str, ...]:
    """Valid qualities: every registered strategy, then ``"rho"``."""
    return (*strategy_names(), RHO)


def quality_unit(name: str) -> str:
    """The unit of a quality: ``"mm"`` for ``"rho"``, ``"%"`` for a fitness strategy."""
    return "mm" if name == RHO else "%"


def quality_title(name: str) -> str:
    """A quality in plain words with its unit, e.g. ``"fitness, 'paper' strategy (%)"``."""
    return "distance per cycle ρ (mm)" if name == RHO else f"fitness, '{name}' strategy (%)"


def _quality(name: str, params: Mapping[str, Any] | None) -> tuple[Callable, dict]:
    if name == RHO:
        if params:
            raise InvalidInputError(f"quality 'rho' takes no parameters, got {', '.join(map(repr, params))}")
        return (lambda summary: summary.rho_mm), {}
    if name not in strategy_names():
        raise InvalidInputError(f"unknown quality {name!r}; valid qualities: {', '.join(quality_names())}")
    strategy = get_strategy(name)
    resolved = strategy.resolve(params)
    return (lambda summary: strategy(summary, **resolved).total), resolved


def evaluate_behaviour(robot, states, descriptor: str = "travel", quality: str = "paper",
                       params: Mapping[str, Any] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Quality and measures of a batch of gaits.

    Args:
        states: ``(B, 18, 9)`` int LUTs.

    Returns:
        ``objective (B,)`` (the quality's unit: percent, or mm for ``"rho"``) and
        ``measures (B, D)`` (the descriptor's units, unclipped).
    """
    score, _ = _quality(quality, params)
    desc = get_descriptor(descriptor)
    summary, measures = desc.evaluate(robot, np.asarray(states).reshape(-1, 18, 9))
    return np.asarray(score(summary), dtype=np.float64), measures


# ------------------------------------------------------------------ config and results


@dataclass(frozen=True)
class IlluminationConfig:
    """MAP-Elites settings.

    ===============  ========  ===================================================
    field            default   meaning
    ===============  ========  ===================================================
    descriptor       travel    behaviour space (:data:`DESCRIPTORS`)
    quality          paper     a registered strategy, or ``"rho"`` (mm per cycle)
    quality_params   {}        the strategy's parameters (defaults when left out)
    evaluations      20000     evaluation budget (the first batch included)
    batch_size       100       gaits per iteration (the first batch is random)
    genes_per_child  10        genes each child's mutation changes (the GA's
                               ``mutate``, applied to every child)
    cvt_cells        1000      cells of a CVT archive (``duty``)
    ===============  ========  ===================================================
    """

    descriptor: str = "travel"
    quality: str = "paper"
    quality_params: Mapping[str, Any] = field(default_factory=dict)
    evaluations: int = 20_000
    batch_size: int = 100
    genes_per_child: int = 10
    cvt_cells: int = 1000

    def __post_init__(self) -> None:
        get_descriptor(self.descriptor)
        _, resolved = _quality(self.quality, self.quality_params)
        object.__setattr__(self, "quality_params", resolved)
        for name, low, high in (("evaluations", 1, None), ("batch_size", 1, 100_000), ("genes_per_child", 1, 162),
                                ("cvt_cells", 2, 100_000)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low or (
                    high is not None and value > high):
                bound = f">= {low}" if high is None else f"in {low}..{high}"
                raise InvalidInputError(f"IlluminationConfig.{name} must be an integer {bound}, got {value!r}")
            object.__setattr__(self, name, int(value))

    def to_dict(self) -> dict[str, Any]:
        return {**dataclasses.asdict(self), "quality_params": dict(self.quality_params)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "IlluminationConfig":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InvalidInputError(f"unknown illumination setting(s) {', '.join(unknown)}; valid: {', '.join(sorted(known))}")
        return cls(**data)

    def replace(self, **changes: Any) -> "IlluminationConfig":
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class IterationStats:
    """One row of an illumination's history (``history.csv``).

    ``coverage`` is the share of cells filled; ``qd_score`` the sum over filled
    cells of ``max(quality, 0)`` (only gaits that score above zero count);
    ``best`` the best quality in the archive.
    """

    iteration: int
    evaluations: int
    filled: int
    coverage: float
    qd_score: float
    best: float
    elapsed_s: float


@dataclass(frozen=True)
class Elites:
    """The archive's content as arrays, sorted by cell (``N`` filled cells).

    ==========  ==================  ===========================================
    field       shape / unit        meaning
    ==========  ==================  ===========================================
    cell        (N,) int            cell index (pyribs' integer index)
    states      (N, 18, 9) int8     the elite LUT of each cell
    objective   (N,)                its quality (percent, or mm for ``rho``)
    measures    (N, D)              its descriptor values (as measured; cells clip)
    ==========  ==================  ===========================================
    """

    cell: np.ndarray
    states: np.ndarray
    objective: np.ndarray
    measures: np.ndarray

    def __len__(self) -> int:
        return int(self.cell.shape[0])

    def best(self) -> int:
        """Row of the best elite (the first of equals)."""
        return int(np.argmax(self.objective))


def qd_score(objective: np.ndarray) -> float:
    """Sum of ``max(quality, 0)`` over filled cells."""
    return float(np.maximum(np.asarray(objective, dtype=np.float64), 0.0).sum())


# ------------------------------------------------------------------ emitter and loop


def _require_ribs() -> None:
    from hexlab.extras import require

    require("illumination", "illumination (MAP-Elites, with pyribs)")


def _make_emitter(archive, batch_size: int, genes: int, n_states: int, rng: np.random.Generator,
                  init_rng: np.random.Generator):
    from ribs.emitters import EmitterBase

    class LutEmitter(EmitterBase):
        """Uniform parent choice among the elites (sorted by cell), then the GA's mutation."""

        def __init__(self) -> None:
            super().__init__(archive, solution_dim=(18, 9), bounds=None, lower_bounds=np.zeros((18, 9)),
                             upper_bounds=np.full((18, 9), n_states - 1))
            self.batch_size = batch_size  # the last iteration asks only for what is left of the budget

        def ask(self) -> np.ndarray:
            size = self.batch_size
            if archive.empty:
                return random_population(init_rng, size, n_states)
            data = archive.data(["index", "solution"])
            pool = data["solution"][np.argsort(data["index"], kind="stable")]
            parents = pool[rng.integers(0, len(pool), size=size)]
            children, _, _ = mutate(parents, rng, mutants=size, genes_per_mutant=genes, n_states=n_states)
            return children

    return LutEmitter()


def make_archive(descriptor: Descriptor, cvt_cells: int, centroids: np.ndarray | None = None, cvt_seed: int = 0):
    """An empty pyribs archive for ``descriptor`` (int8 ``(18, 9)`` solutions)."""
    from ribs.archives import CVTArchive, GridArchive

    common = dict(solution_dim=(18, 9), ranges=descriptor.ranges, solution_dtype=np.int8)
    if descriptor.cells is not None:
        return GridArchive(dims=descriptor.cells, **common)
    if centroids is None:
        from ribs.archives import k_means_centroids

        centroids, _ = k_means_centroids(centroids=cvt_cells, ranges=descriptor.ranges, samples=50_000, seed=cvt_seed)
    return CVTArchive(centroids=np.asarray(centroids, dtype=np.float64), **common)


class Illumination:
    """A MAP-Elites run in memory. The caller owns the loop::

        ill = Illumination(IlluminationConfig(evaluations=20_000), seed=1)
        for stats in ill.run():
            print(stats.evaluations, stats.coverage)
        elites = ill.elites()

    Args:
        config: settings (default :class:`IlluminationConfig`).
        robot: the robot whose gaits are illuminated (default: the default robot).
        seed: run seed (an integer; ``None`` draws one, see :attr:`seed`).
        transfer: a :class:`hexlab.transfer.TransferConfig`: the quality is the transfer method's
            (the envelope's aggregate, MuJoCo's, or the score less the transferability penalty;
            the measures stay the model's), and with ``transferability`` the archive is re-scored
            after each replay of its best elites (every ``every`` iterations).
        observations: a record's replays to continue from (:class:`hexlab.transfer.Observation` dicts).
    """

    def __init__(self, config: IlluminationConfig | None = None, robot=None, seed: int | None = None,
                 centroids: np.ndarray | None = None, transfer=None, observations=()) -> None:
        from hexlab.evolution import new_seed
        from hexlab.robot import default_robot

        _require_ribs()
        from ribs.schedulers import Scheduler

        self.config = config or IlluminationConfig()
        self.robot = robot or default_robot()
        if seed is None:
            seed = new_seed()
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
            raise InvalidInputError(f"seed must be an integer in 0..2**128 - 1, got {seed!r}")
        self.seed = int(seed)
        seqs = np.random.SeedSequence(self.seed).spawn(len(STREAMS))
        self.rngs = {name: np.random.Generator(np.random.PCG64(s)) for name, s in zip(STREAMS, seqs)}
        self.descriptor = get_descriptor(self.config.descriptor)
        self._score, _ = _quality(self.config.quality, self.config.quality_params)
        cvt_seed = int(seqs[2].generate_state(1)[0])
        self.archive = make_archive(self.descriptor, self.config.cvt_cells, centroids, cvt_seed)
        self._emitter = _make_emitter(self.archive, self.config.batch_size, self.config.genes_per_child, self.robot.states,
                                self.rngs["variation"], self.rngs["init"])
        self.scheduler = Scheduler(self.archive, [self._emitter])
        self.iteration = 0
        self.evaluations = 0
        self.elapsed_s = 0.0
        self.history: list[IterationStats] = []
        self.transfer = None
        if transfer is not None and transfer.method != "none":
            from hexlab.transfer import Transfer

            if transfer.method == "mujoco" and self.config.evaluations > transfer.budget:
                raise InvalidInputError(
                    f"transfer method 'mujoco' walks every evaluation in MuJoCo: {self.config.evaluations} "
                    f"evaluations, over its budget of {transfer.budget}; give --evaluations {transfer.budget} "
                    "or fewer, or a larger budget")
            self.transfer = Transfer(transfer, self.robot, self._score, "paper", self.seed, observations)

    @property
    def cells(self) -> int:
        return int(self.archive.cells)

    @property
    def centroids(self) -> np.ndarray | None:
        """``(cells, D)`` CVT centroids, or ``None`` for a grid."""
        return np.array(self.archive.centroids) if hasattr(self.archive, "centroids") else None

    def done(self) -> bool:
        return self.evaluations >= self.config.evaluations

    def measure(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``objective (B,)`` and ``measures (B, D)`` of ``states (B, 18, 9)`` on this run's robot."""
        summary, measures = self.descriptor.evaluate(self.robot, states)
        if self.transfer is not None:
            return self.transfer.evaluate(states), measures
        return np.asarray(self._score(summary), dtype=np.float64), measures

    def _learn(self) -> None:
        """Transferability: after an iteration, replay the due elites; if the quality changed, re-score the archive."""
        elites = self.elites()
        if not len(elites) or not self.transfer.update(self.iteration, elites.states, elites.objective):
            return
        objective = self.transfer.evaluate(elites.states, charge=False)
        self.archive.clear()
        self.archive.add(elites.states, objective, elites.measures)

    def step(self) -> IterationStats:
        """One iteration: ask a batch (cut to the remaining budget), evaluate, insert."""
        if self.done():
            raise InvalidInputError(f"the evaluation budget ({self.config.evaluations}) is spent")
        start = time.perf_counter()
        self._emitter.batch_size = min(self.config.batch_size, self.config.evaluations - self.evaluations)
        states = np.ascontiguousarray(self.scheduler.ask())
        objective, measures = self.measure(states)
        self.scheduler.tell(objective, measures)
        self.iteration += 1
        self.evaluations += len(states)
        if self.transfer is not None:
            self._learn()
        self.elapsed_s += time.perf_counter() - start
        stats = self.stats()
        self.history.append(stats)
        return stats

    def insert(self, states: np.ndarray) -> np.ndarray:
        """Evaluate ``states (B, 18, 9)`` and offer them to the archive; returns their quality ``(B,)``.

        For a map of what *another* optimiser tried: pass it as the GA's
        ``evaluate`` and the archive fills with every gait the GA evaluated.
        Counts towards :attr:`evaluations`, not towards the history.
        """
        states = np.ascontiguousarray(states)
        objective, measures = self.measure(states)
        self.archive.add(states.astype(np.int8), objective, measures)
        self.evaluations += len(states)
        return objective

    def stats(self) -> IterationStats:
        data = self.archive.data(["index", "objective"])  # by cell: the sum's order, hence its bits, is fixed
        objective = data["objective"][np.argsort(data["index"], kind="stable")]
        return IterationStats(
            iteration=self.iteration,
            evaluations=self.evaluations,
            filled=int(len(objective)),
            coverage=len(objective) / self.cells,
            qd_score=qd_score(objective),
            best=float(objective.max()) if len(objective) else -math.inf,
            elapsed_s=self.elapsed_s,
        )

    def run(self) -> Iterator[IterationStats]:
        """Step until the budget is spent, yielding each iteration's stats."""
        while not self.done():
            yield self.step()

    def elites(self) -> Elites:
        """The archive as arrays, sorted by cell."""
        data = self.archive.data(["index", "solution", "objective", "measures"])
        order = np.argsort(data["index"], kind="stable")
        return Elites(cell=data["index"][order].astype(np.int64), states=data["solution"][order].astype(np.int8),
                      objective=data["objective"][order].astype(np.float64),
                      measures=data["measures"][order].astype(np.float64))

    def restore(self, elites: Elites, iteration: int, evaluations: int, elapsed_s: float,
                history: list[IterationStats], rng_states: Mapping[str, Mapping]) -> None:
        """Put a saved state back (:mod:`hexlab.illumination_record`): elites, counters, streams."""
        self.archive.clear()
        if len(elites):
            self.archive.add(elites.states, elites.objective, elites.measures)
            if len(self.archive) != len(elites):
                raise InvalidInputError(f"{len(elites)} saved elites filled {len(self.archive)} cells; "
                                        "the saved archive does not match this descriptor's cells")
        for name, state in rng_states.items():
            self.rngs[name].bit_generator.state = dict(state)
        self.iteration, self.evaluations, self.elapsed_s = int(iteration), int(evaluations), float(elapsed_s)
        self.history = list(history)
        if self.transfer is not None and self.transfer.config.method == "mujoco":
            self.transfer.mujoco_walks = self.evaluations

    def rng_states(self) -> dict[str, dict]:
        return {name: rng.bit_generator.state for name, rng in self.rngs.items()}

    def cell_of(self, measures: np.ndarray) -> np.ndarray:
        """``(B,)`` cell index of ``measures (B, D)``."""
        return np.asarray(self.archive.index_of(np.asarray(measures, dtype=np.float64)), dtype=np.int64)
