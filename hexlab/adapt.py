"""Damage recovery by Intelligent Trial and Error (Cully, Clune, Tarapore & Mouret 2015).

An illuminated map holds, for every behaviour cell, a gait and its quality *on
the intact robot*. After damage those predictions are wrong, but their shape is
informative: gaits with similar behaviour fail or survive together. M-BOA, the
Bayesian optimisation step of Intelligent Trial and Error, uses the map as the
prior mean of a Gaussian process over the behaviour space and tries gaits on the
damaged robot one at a time::

    x_i          the elites' measures, each scaled to [0, 1] by its range     (N, D)
    P(x_i)       the map's quality of elite i (intact robot)                  (N,)
    s            max P - min P (the quality's scale; 1 if the map is flat)
    mu(x)        P(x)/s + GP mean of the residuals (observed - P)/s           eq. (M-BOA)
    sigma(x)     GP standard deviation; Matern 5/2 kernel, length_scale rho,
                 unit signal variance, noise variance ``noise`` on the diagonal
    next trial   argmax_i mu(x_i) + kappa sigma(x_i)                          UCB
    stop         best observed >= alpha * max_i mu(x_i) (or max_trials)

All of it is computed in units of ``s``; results are reported in the quality's
own unit. The first trial is the map's best gait (the prior alone, sigma is the
same everywhere), so "the intact robot's best gait on the damaged robot" is
trial 1. When the best prediction is not positive, ``alpha * max mu`` would lie
above it; the stop is then ``best observed >= max mu``.

The GP is scikit-learn's ``GaussianProcessRegressor`` with fixed hyperparameters
(``optimizer=None``): an exact GP, as in Cully et al., with Cholesky solves and
predictive variances from a well-kept library (pyribs already brings
scikit-learn, so it costs no dependency). The defaults are Cully et al.'s:
``kappa = 0.05``, ``rho = 0.4``, ``alpha = 0.9``. A trial is one closed cycle of
the kinematic model on the damaged robot (:mod:`hexlab.damage`), scored with the
map's quality; with ``AdaptConfig(trials="physics")`` it is a MuJoCo walk of the
damaged robot instead (:func:`hexlab.physics.evaluate_physics`: ``physics_cycles``
cycles, the last one scored), the map still the kinematic model's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterator, Mapping

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.illumination import Elites, _quality

__all__ = ["AdaptConfig", "Trial", "AdaptResult", "adapt", "adapt_steps", "TRIALS"]

#: Where a trial can walk (``AdaptConfig.trials``).
TRIALS: tuple[str, ...] = ("model", "physics")


@dataclass(frozen=True)
class AdaptConfig:
    """M-BOA settings (defaults: Cully et al. 2015).

    ===========  =======  =========================================================
    field        default  meaning
    ===========  =======  =========================================================
    kappa        0.05     UCB exploration weight
    rho          0.4      Matern 5/2 length scale, in range-scaled descriptor units
    noise        0.001    observation noise variance, in units of ``s**2``
    alpha        0.9      stop once a trial reaches alpha x the best prediction
    max_trials   20       trials at most
    trials       model    where a trial walks: ``"model"`` (the kinematic model) or
                          ``"physics"`` (MuJoCo, ``hexlab[physics]``)
    physics_     1        MuJoCo trials: cycles walked after the lead-in, the last
    cycles                scored (more let the body settle into the gait first)
    ===========  =======  =========================================================
    """

    kappa: float = 0.05
    rho: float = 0.4
    noise: float = 1e-3
    alpha: float = 0.9
    max_trials: int = 20
    trials: str = "model"
    physics_cycles: int = 1

    def __post_init__(self) -> None:
        for name, low, high in (("kappa", 0.0, None), ("rho", 1e-9, None), ("noise", 1e-12, None),
                                ("alpha", 0.0, 1.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or (
                    value < low) or (high is not None and value > high):
                bound = f">= {low}" if high is None else f"in [{low}, {high}]"
                raise InvalidInputError(f"AdaptConfig.{name} must be a number {bound}, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name, high in (("max_trials", 10_000), ("physics_cycles", 100)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= high:
                raise InvalidInputError(f"AdaptConfig.{name} must be an integer in 1..{high}, got {value!r}")
            object.__setattr__(self, name, int(value))
        if self.trials not in TRIALS:
            raise InvalidInputError(f"AdaptConfig.trials must be one of {', '.join(TRIALS)}, got {self.trials!r}")

    def evaluator(self):
        """``evaluate(robot, states (B, 18, 9)) -> CycleSummary`` of this config's trials."""
        if self.trials == "model":
            from hexlab.motion import evaluate_gaits

            return evaluate_gaits
        from hexlab.physics import _mujoco, evaluate_physics

        _mujoco()  # a clear error now if MuJoCo is missing, not at the first trial
        return lambda robot, states: evaluate_physics(robot, states, self.physics_cycles)


@dataclass(frozen=True)
class Trial:
    """One trial on the damaged robot (qualities in the quality's unit)."""

    trial: int            # 1, 2, ...
    row: int              # row of the elite tried (in the map's Elites)
    cell: int             # its cell
    prior: float          # the map's quality of that gait (intact robot)
    predicted: float      # mu before the trial
    sigma: float          # sigma before the trial (units of the quality)
    observed: float       # its quality on the damaged robot
    best: float           # best observed so far
    max_predicted: float  # max mu after the trial (the stop compares best with it)


@dataclass(frozen=True)
class AdaptResult:
    """What :func:`adapt` did: every trial, the best gait found and why it stopped."""

    trials: tuple[Trial, ...]
    best_row: int
    best_states: np.ndarray   # (18, 9) int8
    stop_reason: str          # "alpha" or "max_trials"

    @property
    def best_observed(self) -> float:
        return self.trials[-1].best

    @property
    def first_observed(self) -> float:
        """Trial 1: the map's best gait (the intact robot's best) on the damaged robot."""
        return self.trials[0].observed

    def to_dict(self) -> dict[str, Any]:
        return {"trials": [vars(t) for t in self.trials], "best_row": self.best_row,
                "best_states": self.best_states.tolist(), "stop_reason": self.stop_reason,
                "best_observed": self.best_observed, "first_observed": self.first_observed}


def _scaled(measures: np.ndarray, ranges) -> np.ndarray:
    low = np.array([r[0] for r in ranges], dtype=np.float64)
    high = np.array([r[1] for r in ranges], dtype=np.float64)
    return np.clip((measures - low) / (high - low), 0.0, 1.0)


def adapt_steps(elites: Elites, ranges, damaged_robot, quality: str = "paper",
                quality_params: Mapping[str, Any] | None = None,
                config: AdaptConfig | None = None) -> Iterator[Trial]:
    """Run M-BOA trial by trial (the caller owns the loop; see :func:`adapt`).

    Args:
        elites: the map (:class:`~hexlab.illumination.Elites`, ``N >= 1``).
        ranges: the descriptor's ``D`` measure ranges (to scale measures to [0, 1]).
        damaged_robot: the robot the trials walk on.
        quality, quality_params: the map's quality (a strategy name or ``"rho"``).
    """
    from hexlab.extras import require

    require("illumination", "Intelligent Trial and Error (scikit-learn's Gaussian process)")
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import Matern

    config = config or AdaptConfig()
    evaluate = config.evaluator()
    if not isinstance(elites, Elites) or len(elites) == 0:
        raise InvalidInputError("adapt needs a map with at least one elite")
    if len(ranges) != elites.measures.shape[1]:
        raise InvalidInputError(f"ranges must give {elites.measures.shape[1]} measure ranges, got {len(ranges)}")
    score, _ = _quality(quality, quality_params)
    x = _scaled(elites.measures, ranges)
    prior = elites.objective.astype(np.float64)
    spread = float(prior.max() - prior.min())
    s = spread if spread > 0 else 1.0
    gp = GaussianProcessRegressor(kernel=Matern(length_scale=config.rho, length_scale_bounds="fixed", nu=2.5),
                                  alpha=config.noise, optimizer=None, normalize_y=False)
    mu, sigma = prior / s, np.ones(len(prior))
    tried: list[int] = []
    observed: list[float] = []
    best = -np.inf
    for t in range(1, config.max_trials + 1):
        row = int(np.argmax(mu + config.kappa * sigma))
        value = float(np.asarray(score(evaluate(damaged_robot, elites.states[row][None])))[0])
        predicted, spread_before = float(mu[row] * s), float(sigma[row] * s)
        tried.append(row)
        observed.append(value)
        best = max(best, value)
        gp.fit(x[tried], (np.array(observed) - prior[tried]) / s)
        mean, sigma = gp.predict(x, return_std=True)
        mu = prior / s + mean
        max_mu = float(mu.max() * s)
        yield Trial(trial=t, row=row, cell=int(elites.cell[row]), prior=float(prior[row]), predicted=predicted,
                    sigma=spread_before, observed=value, best=best, max_predicted=max_mu)
        if _reached(best, max_mu, config.alpha):
            return


def _reached(best: float, max_mu: float, alpha: float) -> bool:
    return best >= (alpha * max_mu if max_mu > 0 else max_mu)


def adapt(elites: Elites, ranges, damaged_robot, quality: str = "paper",
          quality_params: Mapping[str, Any] | None = None, config: AdaptConfig | None = None) -> AdaptResult:
    """Intelligent Trial and Error's M-BOA: find a gait that works on ``damaged_robot`` in few trials.

    Returns:
        :class:`AdaptResult`; ``best_states`` is the best gait tried.
    """
    config = config or AdaptConfig()
    trials = tuple(adapt_steps(elites, ranges, damaged_robot, quality, quality_params, config))
    best = max(trials, key=lambda t: (t.observed, -t.trial))
    last = trials[-1]
    stop = "alpha" if _reached(last.best, last.max_predicted, config.alpha) else "max_trials"
    return AdaptResult(trials=trials, best_row=best.row, best_states=np.array(elites.states[best.row], dtype=np.int8),
                       stop_reason=stop)
