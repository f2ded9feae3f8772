"""Transfer-aware evolution: gaits evolved in the kinematic model that still walk in MuJoCo.

The kinematic model (:mod:`hexlab.motion`) can be gamed: a GA finds gaits whose
score rests on what the model gets wrong (stance feet that slide, poses near a tip),
and those gaits do not walk in physics (:mod:`hexlab.physics`, docs/robot.md). Three
remedies from evolutionary robotics, each a :class:`TransferConfig` ``method``:

``envelope`` -- *envelope of noise* (Jakobi 1997, "Evolutionary robotics and the
radical envelope-of-noise hypothesis"). Each gait is scored under ``models``
perturbed models and the scores are combined by their ``mean`` or the ``worst``, so
that a gait cannot rest on a detail the model may have wrong. A perturbed model
(:class:`Perturbation`, drawn once per run from its seed, so the fitness is a fixed
function of the table) has:

* *servo offsets*: each servo is, with probability ``offset_rate``, calibrated one
  state (4.5 deg) off, up or down (its whole row of the table shifted, kept in range);
* *missed increments*: ``missed`` (servo, position) pairs at which the servo stops
  one increment short of its target (the table's entry moved one state back towards
  the position before);
* *partial slip*: the cycle's displacement and turn scaled by ``1 - u``, ``u``
  uniform in ``[0, slip]`` (the stance feet slip back by that share of the motion).

``transferability`` -- the transferability approach (Koos, Mouret & Doncieux 2013,
"The transferability approach: crossing the reality gap in evolutionary robotics").
At generation 0 and every ``every`` generations after it (a schedule that does not
depend on the budget, so a resumed run replays where a straight one does) the ``replays`` best gaits not replayed before walk ``physics_cycles`` cycles in
MuJoCo, at most ``budget`` walks in a run. Each replay measures the *disagreement*

    d = max(|ln r| / ln 1.25, e / 10 deg),  d = D_MAX if the robot fell (capped at D_MAX)

with ``r`` the MuJoCo/model distance ratio and ``e`` the angle between the two
displacements (the issue's goal is ``d <= 1``: a ratio in 0.8..1.25 and a direction
within 10 deg). A Gaussian process (scikit-learn, as :mod:`hexlab.adapt`: Matern 5/2,
fixed length scale ``rho``, ``normalize_y`` so that far from every replay it predicts
the replays' mean) over the gait's *behaviour in the model* (:func:`behaviour`)
predicts ``d`` for every gait, and the fitness is

    fitness = score - penalty * max(0, d_predicted - gap)

**A constraint, not a second objective.** Koos et al. ran NSGA-II with the predicted
transferability as an objective beside the score. hexlab's GA is the paper's
single-objective pair tournament, and the goal is a threshold (transfers, or not)
rather than a trade-off to explore, so the prediction enters as a constraint: a gait
predicted to transfer keeps its score, one predicted not to loses ``penalty`` points
per unit of predicted disagreement beyond ``gap``. After every replay the population
is re-scored under the new prediction, so an elite found not to transfer is not kept
by a fitness it was given earlier.

``mujoco`` -- MuJoCo in the loop, the reference: every evaluation is a MuJoCo walk of
``physics_cycles`` cycles whose last cycle the strategy scores
(:func:`hexlab.physics.evaluate_physics`), which costs a MuJoCo walk per evaluation,
so a run must fit in ``budget`` walks (e.g. population 10 x 20 generations).

Every method is scored by the run's own strategy under its own readings; ``none`` is
the model alone. :class:`Transfer` is the fitness of one run, built once; its
:meth:`~Transfer.update` is called after every generation (:class:`TransferGA` does),
and its :attr:`~Transfer.observations` (the replays, plain data) are what a record
keeps to rebuild it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.evolution import GAConfig, GAState, GeneticAlgorithm

__all__ = ["METHODS", "TransferConfig", "Perturbation", "draw_perturbations", "perturb", "slip_summary",
           "behaviour", "disagreement", "replay", "walk_check", "Observation", "Transfer", "TransferGA", "D_MAX"]

#: The transfer methods, ``none`` first (the model alone).
METHODS: tuple[str, ...] = ("none", "envelope", "transferability", "mujoco")
AGGREGATES: tuple[str, ...] = ("mean", "worst")
#: The disagreement of a walk that fell, and the cap of every disagreement.
D_MAX = 4.0
#: The goal's tolerances that make ``d = 1``: distance ratio 1.25 (or 0.8), direction 10 deg.
RATIO_TOLERANCE = 1.25
DIRECTION_TOLERANCE_DEG = 10.0


@dataclass(frozen=True)
class TransferConfig:
    """How a run makes its gaits transfer (see the module docstring).

    ==============  =========  ======================================================
    field           default    meaning
    ==============  =========  ======================================================
    method          none       none, envelope, transferability or mujoco
    models          8          envelope: perturbed models per gait
    aggregate       mean       envelope: the models' scores combined by ``mean`` or ``worst``
    offset_rate     0.1        envelope: chance of each servo being one state off
    missed          2          envelope: missed increments per perturbed model
    slip            0.3        envelope: partial slip, at most this share of the motion
    replays         2          transferability: gaits replayed per replay generation
    every           8          transferability: a replay generation every this many
    gap             1.0        transferability: predicted disagreement allowed
    penalty         100.0      transferability: fitness points per unit beyond ``gap``
    rho             0.5        transferability: the GP's length scale (behaviour units)
    noise           0.01       transferability: the GP's noise variance (normalised d)
    budget          200        transferability, mujoco: MuJoCo walks at most per run
    physics_cycles  3          transferability, mujoco: cycles of a MuJoCo walk
    seed            None       envelope: the perturbations' seed (None: the run's)
    ==============  =========  ======================================================
    """

    method: str = "none"
    models: int = 8
    aggregate: str = "mean"
    offset_rate: float = 0.1
    missed: int = 2
    slip: float = 0.3
    replays: int = 2
    every: int = 8
    gap: float = 1.0
    penalty: float = 100.0
    rho: float = 0.5
    noise: float = 0.01
    budget: int = 200
    physics_cycles: int = 3
    seed: int | None = None

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InvalidInputError(f"transfer method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.aggregate not in AGGREGATES:
            raise InvalidInputError(f"transfer aggregate must be one of {', '.join(AGGREGATES)}, got {self.aggregate!r}")
        for name, low, high in (("models", 1, 1000), ("missed", 0, 162), ("replays", 1, 1000), ("every", 1, 100_000),
                                ("budget", 1, 1_000_000), ("physics_cycles", 1, 100)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
                raise InvalidInputError(f"transfer {name} must be an integer in {low}..{high}, got {value!r}")
            object.__setattr__(self, name, int(value))
        for name, low, high, open_low in (("offset_rate", 0.0, 1.0, False), ("slip", 0.0, 1.0, False),
                                          ("gap", 0.0, D_MAX, True), ("penalty", 0.0, None, False),
                                          ("rho", 0.0, None, True), ("noise", 0.0, None, True)):
            value = getattr(self, name)
            bad = (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
                   or value < low or (open_low and value == low) or (high is not None and value > high))
            if bad:
                bound = f"{'>' if open_low else '>='} {low:g}" + (f" and <= {high:g}" if high is not None else "")
                raise InvalidInputError(f"transfer {name} must be a number {bound}, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.seed is not None and (isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer))
                                      or self.seed < 0):
            raise InvalidInputError(f"transfer seed must be a non-negative integer or None, got {self.seed!r}")

    @property
    def uses_mujoco(self) -> bool:
        return self.method in ("transferability", "mujoco")

    def to_dict(self) -> dict[str, Any]:
        """Every field, for a record; ``from_dict`` reads it back."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None) -> "TransferConfig":
        data = dict(data or {})
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InvalidInputError(f"unknown transfer setting(s) {', '.join(unknown)}; valid: {', '.join(sorted(known))}")
        return cls(**data)

    def used(self) -> dict[str, Any]:
        """The fields this method reads (for a reproduce command and a summary line)."""
        names = {"none": (), "envelope": ("models", "aggregate", "offset_rate", "missed", "slip", "seed"),
                 "transferability": ("replays", "every", "gap", "penalty", "rho", "noise", "budget", "physics_cycles"),
                 "mujoco": ("budget", "physics_cycles")}[self.method]
        return {"method": self.method, **{n: getattr(self, n) for n in names}}

    def check_budget(self, config: GAConfig) -> None:
        """A ``mujoco`` run must fit its GA's evaluations, ``population x (generations + 1)``, in ``budget``."""
        if self.method != "mujoco":
            return
        needed = config.population_size * (config.generations + 1)
        if needed > self.budget:
            raise InvalidInputError(
                f"transfer method 'mujoco' walks every evaluation in MuJoCo: population {config.population_size} x "
                f"({config.generations} generations + 1) = {needed} walks, over its budget of {self.budget}; "
                f"give fewer (e.g. --population 10 --generations {max(0, self.budget // 10 - 1)}) or a larger budget")


# ------------------------------------------------------------------ envelope of noise


@dataclass(frozen=True)
class Perturbation:
    """One perturbed model of the envelope.

    ==========  ==============  ============================================
    field       shape / unit    meaning
    ==========  ==============  ============================================
    offsets     (18,) states    each servo's calibration error, -1, 0 or +1
    missed      (M, 2) int      (servo, position) pairs stopping one short
    slip        1               share of the cycle's motion lost to slip
    ==========  ==============  ============================================
    """

    offsets: tuple[int, ...]
    missed: tuple[tuple[int, int], ...]
    slip: float

    def to_dict(self) -> dict[str, Any]:
        return {"offsets": list(self.offsets), "missed": [list(m) for m in self.missed], "slip": self.slip}


def draw_perturbations(rng: np.random.Generator, config: TransferConfig) -> tuple[Perturbation, ...]:
    """``config.models`` perturbed models, drawn from ``rng`` in a fixed order (offsets, missed, slip per model)."""
    out = []
    for _ in range(config.models):
        off = rng.random(18) < config.offset_rate
        sign = np.where(rng.random(18) < 0.5, -1, 1)
        cells = rng.choice(18 * 9, size=config.missed, replace=False)
        slip = float(rng.uniform(0.0, config.slip)) if config.slip > 0 else 0.0
        out.append(Perturbation(offsets=tuple(int(v) for v in np.where(off, sign, 0)),
                                missed=tuple((int(c) // 9, int(c) % 9) for c in cells), slip=slip))
    return tuple(out)


def perturb(states, perturbation: Perturbation, n_states: int = 20) -> np.ndarray:
    """The tables ``states (B, 18, 9)`` as the perturbed model's servos play them (offsets, then missed increments).

    A missed increment at (servo ``s``, position ``j``) moves entry ``[s, j]`` one state
    back towards entry ``[s, j - 1]`` (position 1's predecessor is position 9, the cycle
    is closed); an entry equal to its predecessor has no increment to miss.
    """
    out = np.clip(np.asarray(states, dtype=np.int64).reshape(-1, 18, 9)
                  + np.asarray(perturbation.offsets, dtype=np.int64)[None, :, None], 0, n_states - 1)
    for s, j in perturbation.missed:
        target, before = out[:, s, j], out[:, s, (j - 1) % 9]
        out[:, s, j] = target - np.sign(target - before)
    return out


def slip_summary(summary, slip: float):
    """``summary`` with each cycle's displacement and turn scaled by ``1 - slip`` (partial slip)."""
    if slip == 0.0:
        return summary
    keep = 1.0 - slip
    return dataclasses.replace(summary, dx_mm=summary.dx_mm * keep, dy_mm=summary.dy_mm * keep,
                               rho_mm=summary.rho_mm * keep, heading_change_deg=summary.heading_change_deg * keep)


# ------------------------------------------------------------------ transferability

#: The behaviour the GP reads, per gait, from its walk in the model: (name, scale) -- value / scale.
BEHAVIOUR: tuple[tuple[str, float], ...] = (
    ("dx per cycle", 200.0), ("dy per cycle", 200.0), ("heading change per cycle", 30.0),
    ("height std", 20.0), ("steps", 30.0), ("log10(1 + slide per mm travelled)", 3.0), ("unstable share", 1.0),
    ("duty FR", 1.0), ("duty MR", 1.0), ("duty RR", 1.0), ("duty FL", 1.0), ("duty ML", 1.0), ("duty RL", 1.0),
)


def behaviour(summary, support) -> np.ndarray:
    """``(B, 13)`` the gaits' behaviour in the model (:data:`BEHAVIOUR`, each divided by its scale).

    Args:
        summary: the walks' :class:`~hexlab.summary.CycleSummary`.
        support: ``(B, 6)`` per-leg support counts (:func:`hexlab.motion.evaluate_gaits_support`).
    """
    poses = np.maximum(summary.increments, 1)[:, None]
    slide = np.log10(1.0 + summary.slide_mm / np.maximum(summary.rho_mm, 1.0))
    columns = [summary.dx_mm, summary.dy_mm, summary.heading_change_deg, summary.height_std_mm, summary.steps,
               slide, summary.unstable_fraction]
    scales = np.array([s for _, s in BEHAVIOUR])
    return np.column_stack([*columns, np.asarray(support) / poses]) / scales


def disagreement(model_dx, model_dy, physics_dx, physics_dy, fell) -> np.ndarray:
    """``(B,)`` the disagreement ``d`` of walks in the model and in MuJoCo (module docstring), in ``[0, D_MAX]``.

    Args: the displacements (mm, any frame shared by both, ``(B,)``) and whether MuJoCo's walk fell.
    """
    model = np.hypot(model_dx, model_dy)
    physics = np.hypot(physics_dx, physics_dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(np.log(physics / model)) / math.log(RATIO_TOLERANCE)
        turn = np.degrees(np.arctan2(physics_dy, physics_dx) - np.arctan2(model_dy, model_dx))
    error = np.abs((turn + 180.0) % 360.0 - 180.0) / DIRECTION_TOLERANCE_DEG
    d = np.maximum(ratio, error)
    still = model < 1.0  # a model walk of under 1 mm has no direction: it agrees only with a MuJoCo walk as still
    d = np.where(still, np.where(physics < 1.0, 0.0, D_MAX), d)
    d = np.where(np.asarray(fell, dtype=bool), D_MAX, d)
    return np.minimum(np.nan_to_num(d, nan=D_MAX, posinf=D_MAX), D_MAX)


@dataclass(frozen=True)
class Observation:
    """One replay: a gait walked in the model and in MuJoCo (``physics_cycles`` cycles from position 1)."""

    generation: int
    states: tuple[int, ...]     # the 162 states, C order
    behaviour: tuple[float, ...]
    model_mm: float
    physics_mm: float
    ratio: float                # physics / model distance (NaN: the model did not move)
    direction_error_deg: float  # NaN likewise
    fell: bool
    disagreement: float

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["states"], out["behaviour"] = list(self.states), list(self.behaviour)
        for key in ("ratio", "direction_error_deg"):
            out[key] = None if math.isnan(self.ratio if key == "ratio" else self.direction_error_deg) else out[key]
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Observation":
        fields_ = {f.name for f in dataclasses.fields(cls)}
        if set(data) != fields_:
            raise InvalidInputError(f"an observation must have the keys {', '.join(sorted(fields_))}")
        values = dict(data)
        for key in ("ratio", "direction_error_deg"):
            values[key] = math.nan if values[key] is None else float(values[key])
        values["states"] = tuple(int(v) for v in values["states"])
        values["behaviour"] = tuple(float(v) for v in values["behaviour"])
        if len(values["states"]) != 162 or len(values["behaviour"]) != len(BEHAVIOUR):
            raise InvalidInputError("an observation holds 162 states and one value per behaviour")
        return cls(**values)


def replay(robot, states, cycles: int, motion_rule: str = "paper", physics_options=None):
    """Walk ``states (B, 18, 9)`` ``cycles`` cycles in the model and in MuJoCo, on the same increments.

    Returns:
        per gait ``(model_dx, model_dy, physics_dx, physics_dy, fell)`` arrays ``(B,)``: the
        displacement from the first pose at position 1 to the end, each in its own start
        frame (as :func:`hexlab.sensitivity.physics_replay`).
    """
    from hexlab.gait import Gait
    from hexlab.motion import simulate
    from hexlab.physics import _path_summary, walk_physics

    arr = np.asarray(states).reshape(-1, 18, 9)
    trajs = [simulate(robot, Gait(lut), cycles=cycles, motion_rule=motion_rule).trajectory for lut in arr]
    walks = walk_physics(robot, arr, cycles, physics_options, sequences=[t.states for t in trajs])
    out = np.zeros((5, len(arr)))
    for i, (t, w) in enumerate(zip(trajs, walks)):
        m = _path_summary(t.x_mm, t.y_mm, t.heading_deg, t.height_mm, t.cycle_start)
        p = _path_summary(w.x_mm, w.y_mm, w.heading_deg, w.height_mm, w.cycle_start)
        out[:, i] = (m["dx_mm"], m["dy_mm"], p["dx_mm"], p["dy_mm"], float(w.fell))
    return out[0], out[1], out[2], out[3], out[4].astype(bool)


# ------------------------------------------------------------------ one run's fitness


class Transfer:
    """The fitness of one run under a :class:`TransferConfig`.

    Args:
        config: the method and its settings.
        robot: the robot the run evolves for.
        score: ``CycleSummary -> (B,)`` the run's strategy, bound to its parameters.
        motion_rule: the run's model reading (the model side of every walk).
        seed: the run's seed (the envelope's perturbations when ``config.seed`` is None).
        observations: replays to start from (a record's, to continue a run).
        spent: MuJoCo walks already spent by a ``mujoco`` run (its evaluations so far).

    ``evaluate(states (B, 18, 9)) -> (B,)`` is the fitness; :meth:`update` is called
    after every generation with the population and returns whether the fitness
    changed (a replay refitted the GP), in which case the caller re-scores what it holds.
    """

    def __init__(self, config: TransferConfig, robot, score, motion_rule: str = "paper", seed: int = 0,
                 observations=(), spent: int = 0) -> None:
        self.config = config
        self.robot = robot
        self.score = score
        self.motion_rule = motion_rule
        self.observations: list[Observation] = [o if isinstance(o, Observation) else Observation.from_dict(o)
                                                for o in observations]
        self.mujoco_walks = int(spent) if config.method == "mujoco" else len(self.observations)
        self._gp = None
        if config.method == "envelope":
            base = seed if config.seed is None else config.seed
            rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(base, spawn_key=(23,))))
            self.perturbations = draw_perturbations(rng, config)
        if config.uses_mujoco:
            from hexlab.physics import _mujoco

            _mujoco()  # a clear error now if MuJoCo is missing, not at the first walk
        if self.observations:
            self._fit()

    # -- fitness
    def evaluate(self, states, charge: bool = True) -> np.ndarray:
        """``(B,)`` fitness of ``states (B, 18, 9)``; ``charge=False`` (a record's check) spends no budget."""
        from hexlab.motion import evaluate_gaits, evaluate_gaits_support

        states = np.asarray(states)
        method = self.config.method
        if method == "none":
            return np.asarray(self.score(evaluate_gaits(self.robot, states, self.motion_rule)), dtype=np.float64)
        if method == "envelope":
            scores = np.stack([
                np.asarray(self.score(slip_summary(
                    evaluate_gaits(self.robot, perturb(states, p, self.robot.states), self.motion_rule), p.slip)),
                    dtype=np.float64)
                for p in self.perturbations])
            return scores.mean(axis=0) if self.config.aggregate == "mean" else scores.min(axis=0)
        if method == "mujoco":
            from hexlab.physics import evaluate_physics

            arr = states.reshape(-1, 18, 9)
            if charge:
                if self.mujoco_walks + len(arr) > self.config.budget:
                    raise InvalidInputError(f"transfer method 'mujoco' would walk {self.mujoco_walks + len(arr)} "
                                            f"gaits in MuJoCo, over its budget of {self.config.budget}")
                self.mujoco_walks += len(arr)
            return np.asarray(self.score(evaluate_physics(self.robot, arr, self.config.physics_cycles)),
                              dtype=np.float64)
        summary, support = evaluate_gaits_support(self.robot, states, self.motion_rule)
        raw = np.asarray(self.score(summary), dtype=np.float64)
        if self._gp is None:
            return raw
        predicted = self.predict(behaviour(summary, support))
        return raw - self.config.penalty * np.maximum(0.0, predicted - self.config.gap)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The GP's predicted disagreement of behaviours ``x (B, 13)`` (the replays' mean before any)."""
        if self._gp is None:
            return np.full(len(x), D_MAX)
        return self._gp.predict(np.asarray(x, dtype=np.float64))

    # -- learning
    def due(self, generation: int) -> bool:
        """Whether ``generation`` replays (transferability: 0, ``every``, ``2 every``, ... while the budget lasts)."""
        c = self.config
        return c.method == "transferability" and generation % c.every == 0 and self.mujoco_walks < c.budget

    def update(self, generation: int, population, fitness) -> bool:
        """After a generation: replay the due elites, refit the GP; ``True`` if the fitness changed."""
        if not self.due(generation):
            return False
        from hexlab.motion import evaluate_gaits_support

        seen = {o.states for o in self.observations}
        order = np.argsort(-np.asarray(fitness), kind="stable")
        chosen, keys = [], set()
        for i in order:
            key = tuple(int(v) for v in np.asarray(population[i]).ravel())
            if key not in seen and key not in keys:
                chosen.append(int(i))
                keys.add(key)
            if len(chosen) == min(self.config.replays, self.config.budget - self.mujoco_walks):
                break
        if not chosen:
            return False
        states = np.asarray(population)[chosen].astype(np.int64)
        summary, support = evaluate_gaits_support(self.robot, states, self.motion_rule)
        x = behaviour(summary, support)
        mdx, mdy, pdx, pdy, fell = replay(self.robot, states, self.config.physics_cycles, self.motion_rule)
        d = disagreement(mdx, mdy, pdx, pdy, fell)
        self.mujoco_walks += len(chosen)
        for k in range(len(chosen)):
            model, physics = math.hypot(mdx[k], mdy[k]), math.hypot(pdx[k], pdy[k])
            moved = model > 1.0
            turn = math.degrees(math.atan2(pdy[k], pdx[k]) - math.atan2(mdy[k], mdx[k]))
            self.observations.append(Observation(
                generation=int(generation), states=tuple(int(v) for v in states[k].ravel()),
                behaviour=tuple(float(v) for v in x[k]), model_mm=model, physics_mm=physics,
                ratio=physics / model if moved else math.nan,
                direction_error_deg=abs((turn + 180.0) % 360.0 - 180.0) if moved else math.nan,
                fell=bool(fell[k]), disagreement=float(d[k])))
        self._fit()
        return True

    def _fit(self) -> None:
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import Matern

        x = np.array([o.behaviour for o in self.observations])
        y = np.array([o.disagreement for o in self.observations])
        gp = GaussianProcessRegressor(kernel=Matern(length_scale=self.config.rho, length_scale_bounds="fixed", nu=2.5),
                                      alpha=self.config.noise, optimizer=None, normalize_y=True)
        self._gp = gp.fit(x, y)

    def summary(self) -> dict[str, Any]:
        """What the run spent and learnt: MuJoCo walks, replays, and how many of them transferred."""
        d = np.array([o.disagreement for o in self.observations])
        return {**self.config.used(), "mujoco_walks": self.mujoco_walks, "replays": len(self.observations),
                "replays_transferred": int((d <= self.config.gap).sum()) if len(d) else 0}


class TransferGA(GeneticAlgorithm):
    """The paper's GA whose fitness is a :class:`Transfer`: after each generation the transfer may learn.

    When :meth:`Transfer.update` changes the fitness (a replay), the population is
    re-scored, the generation's statistics are those of the re-scored population, and
    the best is the re-scored population's best (reached at this generation). Without
    a learning method this is exactly :class:`~hexlab.evolution.GeneticAlgorithm`.
    """

    def __init__(self, config: GAConfig | None, transfer: Transfer, seed: int | None = None) -> None:
        super().__init__(config, transfer.evaluate, seed)
        self.transfer = transfer
        transfer.config.check_budget(self.config)

    def init(self) -> GAState:
        return self._learn(super().init())

    def step(self, state: GAState) -> GAState:
        return self._learn(super().step(state))

    def _learn(self, state: GAState) -> GAState:
        start = time.perf_counter()
        if not self.transfer.update(state.generation, state.population, state.fitness):
            return state
        fitness = self._fitness(state.population)
        best = int(np.argmax(fitness))
        elapsed = state.elapsed_s + (time.perf_counter() - start)  # the replays' time is the run's too
        stats = self._stats(state.generation, state.population, fitness, state.evaluations,
                            state.history[-1].offspring_won, elapsed)
        return state.replace(fitness=fitness, best_lut=state.population[best], best_fitness=float(fitness[best]),
                             best_generation=state.generation, history=state.history[:-1] + (stats,),
                             elapsed_s=elapsed)


# ------------------------------------------------------------------ does it walk in physics?


def walk_check(robot, states, cycles: int = 10, motion_rule: str = "paper", physics_options=None):
    """Does each gait walk in MuJoCo as the model says? ``states (B, 18, 9)`` walk ``cycles`` cycles in both.

    Returns:
        a :class:`pandas.DataFrame`, one row per gait: ``model_mm``, ``physics_mm`` (distance from
        the first pose at position 1 to the end), ``model_mm_per_cycle``, ``physics_mm_per_cycle``,
        ``ratio`` (physics / model; NaN when the model moves under 1 mm), ``direction_error_deg``
        (angle between the two displacements, 0..180; NaN likewise), ``fell`` (MuJoCo) and
        ``disagreement`` (:func:`disagreement`; a gait transfers when it is at most 1).
    """
    import pandas as pd

    mdx, mdy, pdx, pdy, fell = replay(robot, states, cycles, motion_rule, physics_options)
    model, physics = np.hypot(mdx, mdy), np.hypot(pdx, pdy)
    moved = model > 1.0
    turn = np.degrees(np.arctan2(pdy, pdx) - np.arctan2(mdy, mdx))
    return pd.DataFrame({
        "model_mm": model, "physics_mm": physics, "model_mm_per_cycle": model / cycles,
        "physics_mm_per_cycle": physics / cycles,
        "ratio": np.where(moved, physics / np.where(moved, model, 1.0), np.nan),
        "direction_error_deg": np.where(moved, np.abs((turn + 180.0) % 360.0 - 180.0), np.nan),
        "fell": fell, "disagreement": disagreement(mdx, mdy, pdx, pdy, fell)})
