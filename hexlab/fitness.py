"""Fitness strategies: score a batch of simulated gaits on the paper's percent scale.

A strategy is a plain function ``strategy(summary, **params) -> FitnessResult``
over a :class:`~hexlab.summary.CycleSummary` of ``B`` gaits; higher is better.
Its keyword-only parameters, with their defaults, are its documented, configurable
parameters. All strategies live in one registry, :data:`STRATEGIES`, filled by the
:func:`register_strategy` decorator and read through :func:`get_strategy`; the CLI,
the app, notebooks and studies list and resolve strategies only through it.

The four built-in strategies follow the paper's history (section 4); every formula,
unit choice and default is explained with a worked example in docs/fitness.md:

=========  ===================================================================
name       total
=========  ===================================================================
distance   ``min(100, 100 |p_N| / D) - heading_weight |dtheta|``: far, any
           direction, with a straight heading (the paper's first strategy)
target     eq. 17 at the position after all ``cycles`` cycles
bounded    eq. 17 at the first cycle whose ``|x| > boundary_mm`` (else the last)
paper      ``0.75 Target F + 0.25 (Efficiency + Stability)``, eqs. 16-20,
           with the bounded Target F
=========  ===================================================================

Units: mm for lengths (the target distance ``D = target_mm``, boundaries), degrees
per cycle for heading change; the paper's beta (eq. 19) is the height standard
deviation in ``beta_unit`` (cm by default).

Parameters that resolve an open reading of the paper (``target_mm``, ``boundary_mm``,
``corridor``, ``beta_unit``, ``min_steps``, ``distance_cap``, ``target_clamp``) take their defaults
and allowed values from :data:`hexlab.readings.READINGS` (docs/readings.md).

Example:
    >>> import numpy as np
    >>> from hexlab.summary import CycleSummary
    >>> one = lambda v: np.array([float(v)])
    >>> s = CycleSummary(dx_mm=one(0), dy_mm=one(5), rho_mm=one(5), direction_deg=one(0),
    ...                  heading_change_deg=one(0), height_mean_mm=one(110),
    ...                  height_std_mm=one(0), slide_mm=one(0), steps=one(6), increments=one(40),
    ...                  unstable_fraction=one(0))
    >>> get_strategy("target")(s).total
    array([50.])
"""

from __future__ import annotations

import inspect
import math
import numbers
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any, Callable, Mapping

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.readings import READINGS
from hexlab.summary import CycleSummary, extrapolate_path
from hexlab.trig import hypot_array

__all__ = [
    "FitnessResult",
    "Strategy",
    "STRATEGIES",
    "register_strategy",
    "get_strategy",
    "strategy_names",
    "target_fitness",
    "corridor_exit",
    "load_plugins",
]


@dataclass(frozen=True)
class FitnessResult:
    """Scores of ``B`` gaits.

    Attributes:
        total: ``(B,)`` float, the fitness the GA maximises (percent scale, <= 100
            for the built-in strategies at their defaults).
        components: name -> ``(B,)`` array, the terms the total was built from
            (e.g. ``target_f``, ``efficiency``, ``stop_cycle``, ``x_mm``).
    """

    total: np.ndarray
    components: Mapping[str, np.ndarray]

    def __len__(self) -> int:
        return int(self.total.shape[0])


def _check_param(strategy: str, name: str, value: Any, default: Any) -> Any:
    """Type-check one parameter against the kind of its default (a reading against its registry entry)."""
    where = f"strategy {strategy!r} parameter {name!r}"
    if name in READINGS and default == READINGS[name].default:
        return READINGS[name].check(value)
    if isinstance(default, bool):
        if not isinstance(value, (bool, np.bool_)):
            raise InvalidInputError(f"{where} must be true or false, got {value!r}")
        return bool(value)
    if isinstance(default, numbers.Integral):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
            if isinstance(value, numbers.Real) and float(value).is_integer():
                return int(value)
            raise InvalidInputError(f"{where} must be an integer, got {value!r}")
        return int(value)
    if isinstance(default, numbers.Real):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not _finite(value):
            raise InvalidInputError(f"{where} must be a finite number, got {value!r}")
        return float(value)
    return value


def _finite(value: numbers.Real) -> bool:
    """A finite number (an integer too large for a float is not: numpy's isfinite raised TypeError on it)."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


@dataclass(frozen=True)
class Strategy:
    """A registered fitness strategy: the function plus its parameter defaults.

    Calling it validates the parameters (unknown names, wrong types) and the
    summary, calls the function and checks the result's shape.
    """

    name: str
    func: Callable[..., FitnessResult]
    defaults: Mapping[str, Any]
    description: str

    def resolve(self, params: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Defaults overlaid with ``params``, validated. Unknown names raise
        :class:`InvalidInputError` listing the valid ones."""
        params = dict(params or {})
        unknown = sorted(set(params) - set(self.defaults))
        if unknown:
            valid = ", ".join(self.defaults) or "(none)"
            raise InvalidInputError(
                f"unknown parameter(s) {', '.join(map(repr, unknown))} for strategy {self.name!r}; "
                f"valid parameters: {valid}"
            )
        out = dict(self.defaults)
        for key, value in params.items():
            out[key] = _check_param(self.name, key, value, self.defaults[key])
        return out

    def __call__(self, summary: CycleSummary, **params: Any) -> FitnessResult:
        """Score ``summary`` (``B`` gaits). Returns a :class:`FitnessResult` of ``(B,)`` arrays."""
        return self._score(summary, params, resolved=False)

    def bind(self, params: Mapping[str, Any] | None = None) -> Callable[[CycleSummary], FitnessResult]:
        """``summary -> FitnessResult`` with ``params`` resolved (checked) once, here: for a caller that
        scores many batches with the same parameters, as a GA's evaluator does every generation."""
        resolved = self.resolve(params)
        return lambda summary: self._score(summary, resolved, resolved=True)

    def _score(self, summary: CycleSummary, params: Mapping[str, Any], resolved: bool) -> FitnessResult:
        batch = _check_summary(summary)
        result = self.func(summary, **(params if resolved else self.resolve(params)))
        if not isinstance(result, FitnessResult):
            raise InvalidInputError(f"strategy {self.name!r} must return a FitnessResult, got {type(result).__name__}")
        total = np.asarray(result.total, dtype=np.float64)
        if total.shape != (batch,):
            raise InvalidInputError(f"strategy {self.name!r} returned total of shape {total.shape}, expected ({batch},)")
        if not np.all(np.isfinite(total)):
            raise InvalidInputError(f"strategy {self.name!r} returned a non-finite total")
        comps = {k: np.asarray(v) for k, v in result.components.items()}
        return FitnessResult(total=total, components=MappingProxyType(comps))


_SUMMARY_FIELDS = tuple(f.name for f in fields(CycleSummary))


def _check_summary(summary: CycleSummary) -> int:
    if not isinstance(summary, CycleSummary):
        raise InvalidInputError(f"summary must be a CycleSummary, got {type(summary).__name__}")
    batch = len(summary)
    values = [getattr(summary, name) for name in _SUMMARY_FIELDS]
    if all(isinstance(v, np.ndarray) and v.shape == (batch,) and v.dtype.kind in "biuf" for v in values) \
            and np.isfinite(np.stack(values)).all():
        return batch  # the usual case in one test; else the first bad field is named below
    for name, value in zip(_SUMMARY_FIELDS, values):
        value = np.asarray(value)
        if value.shape != (batch,):
            raise InvalidInputError(f"summary.{name} must have shape ({batch},), got {value.shape}")
        if not np.all(np.isfinite(value)):
            raise InvalidInputError(f"summary.{name} contains non-finite values")
    return batch


_REGISTRY: dict[str, Strategy] = {}
#: Read-only view of the one registry: strategy name -> :class:`Strategy`.
STRATEGIES: Mapping[str, Strategy] = MappingProxyType(_REGISTRY)


def register_strategy(name: str | None = None, *, replace: bool = False) -> Callable:
    """Decorator adding a strategy to :data:`STRATEGIES`.

    The function takes the summary as its only positional argument and every
    parameter as keyword-only with a default::

        @register_strategy("forward")
        def forward(summary, *, scale_mm=10.0):
            total = summary.dy_mm / scale_mm
            return FitnessResult(total=total, components={"dy_mm": summary.dy_mm})

    Args:
        name: registry name (default: the function's name).
        replace: allow replacing an existing strategy of that name.
    """

    def decorate(func: Callable[..., FitnessResult]) -> Callable[..., FitnessResult]:
        key = name or func.__name__
        if not isinstance(key, str) or not key:
            raise InvalidInputError(f"strategy name must be a non-empty string, got {key!r}")
        if key in _REGISTRY and not replace:
            raise InvalidInputError(f"strategy {key!r} is already registered (pass replace=True to replace it)")
        params = list(inspect.signature(func).parameters.values())
        if not params or params[0].kind not in (params[0].POSITIONAL_ONLY, params[0].POSITIONAL_OR_KEYWORD):
            raise InvalidInputError(f"strategy {key!r} must take the summary as its first positional argument")
        defaults = {}
        for p in params[1:]:
            if p.kind is not p.KEYWORD_ONLY or p.default is p.empty:
                raise InvalidInputError(
                    f"strategy {key!r}: parameter {p.name!r} must be keyword-only with a default"
                )
            defaults[p.name] = p.default
        doc = (inspect.getdoc(func) or "").strip().splitlines()
        _REGISTRY[key] = Strategy(key, func, MappingProxyType(defaults), doc[0] if doc else "")
        return func

    return decorate


def get_strategy(name: str) -> Strategy:
    """The registered strategy called ``name``; an unknown name raises
    :class:`InvalidInputError` listing the valid names."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise InvalidInputError(
            f"unknown fitness strategy {name!r}; valid strategies: {', '.join(strategy_names())}"
        ) from None


def strategy_names() -> tuple[str, ...]:
    """Names of all registered strategies, in registration order."""
    return tuple(_REGISTRY)


def load_plugins(specs: "list[str] | tuple[str, ...]") -> None:
    """Import modules that register strategies: a dotted module name or a ``.py`` file path each.

    This is how a user's own strategy reaches the CLI (``--plugin my_fitness.py``).
    Only call it with specs the user named explicitly: run and study records list
    the plugins a run used, as data, and nothing read from a record is imported.
    """
    import importlib
    import importlib.util
    import sys
    from pathlib import Path

    for spec in specs:
        path = Path(spec)
        if spec.endswith(".py"):
            if not path.is_file():
                raise InvalidInputError(f"plugin file not found: {spec}")
            key = f"hexlab_plugin_{abs(hash(str(path.resolve())))}"
            if key in sys.modules:
                continue
            module_spec = importlib.util.spec_from_file_location(key, path)
            module = importlib.util.module_from_spec(module_spec)
            sys.modules[key] = module
            try:
                module_spec.loader.exec_module(module)
            except Exception:
                del sys.modules[key]
                raise
        else:
            try:
                importlib.import_module(spec)
            except ImportError as err:
                raise InvalidInputError(f"cannot import plugin module {spec!r}: {err}") from None


# --------------------------------------------------------------------- helpers


#: Most cycles a strategy extrapolates a path over (eq. 16): a ``(B, cycles)`` array is made, so a
#: million cycles of a population of 100 would take 1.6 GB (the paper uses 100).
MAX_CYCLES = 10_000


def _positive(strategy: str, **values: float) -> None:
    for key, value in values.items():
        if not value > 0:
            raise InvalidInputError(f"strategy {strategy!r} parameter {key!r} must be > 0, got {value!r}")
        if key == "cycles" and value > MAX_CYCLES:
            raise InvalidInputError(f"strategy {strategy!r} parameter 'cycles' must be at most {MAX_CYCLES:,}, "
                                    f"got {value!r}")


_R = {name: r.default for name, r in READINGS.items()}


def target_fitness(x_mm: np.ndarray, y_mm: np.ndarray, target_mm: float = _R["target_mm"],
                   clamp: bool = _R["target_clamp"]) -> np.ndarray:
    """Eq. 17 generalised to a target ``target_mm`` straight ahead, at ``(0, target_mm)``.

    ``Target F = 100 (1 - dist / target_mm)``; at 1 m it is the paper's
    ``100 - dist_cm``. With ``clamp`` false (the default, as eq. 17 is written),
    ending further away than the target distance scores below 0; with ``clamp``
    it scores 0 (the ``target_clamp`` reading).

    Args:
        x_mm, y_mm: ``(B,)`` positions, mm.
    Returns:
        ``(B,)`` Target F, percent.
    """
    dist = hypot_array(x_mm, y_mm - target_mm)
    score = 100.0 * (1.0 - dist / target_mm)
    return np.maximum(score, 0.0) if clamp else score


def corridor_exit(path: np.ndarray, boundary_mm: float = _R["boundary_mm"]) -> np.ndarray:
    """The cycle at which each path first leaves the corridor ``|x| <= boundary_mm``.

    Args:
        path: ``(B, N, 2)`` mm, the eq. 16 positions after cycles 1..N (:func:`extrapolate_path`).
    Returns:
        ``(B,)`` int: the first cycle (1..N) whose ``|x| > boundary_mm``, 0 for a path that stays inside.
    """
    outside = np.abs(path[:, :, 0]) > boundary_mm
    return np.where(outside.any(axis=1), outside.argmax(axis=1) + 1, 0)


def _bounded_stop(path: np.ndarray, boundary_mm: float, corridor: str) -> tuple[np.ndarray, np.ndarray]:
    """Where ``path`` ``(B, N, 2)`` is scored: its first row with ``|x| > boundary_mm`` (else the last) under
    ``corridor="stop"``, its last row under ``"whole"``.

    Returns ``(positions (B, 2), stop_cycle (B,) int in 1..N)``.
    """
    last = path.shape[1]
    left = corridor_exit(path, boundary_mm) if corridor == "stop" else np.zeros(path.shape[0], dtype=np.int64)
    cycle = np.where(left > 0, left, last)
    return path[np.arange(path.shape[0]), cycle - 1], cycle


def _position_components(pos: np.ndarray, stop_cycle: np.ndarray, target_mm: float,
                         clamp: bool) -> dict[str, np.ndarray]:
    x, y = pos[:, 0], pos[:, 1]
    return {
        "target_f": target_fitness(x, y, target_mm, clamp),
        "distance_to_target_mm": hypot_array(x, y - target_mm),
        "x_mm": x,
        "y_mm": y,
        "stop_cycle": np.asarray(stop_cycle, dtype=np.int64),
    }


# --------------------------------------------------------------------- built-ins


@register_strategy("distance")
def distance(
    summary: CycleSummary,
    *,
    target_mm: float = _R["target_mm"],
    cycles: int = 100,
    heading_weight: float = 10.0,
    distance_cap: bool = _R["distance_cap"],
) -> FitnessResult:
    """Walk as far as possible, in any direction, with a constant heading (the paper's first strategy).

    ``Distance F = 100 min(|p_N| / target_mm, 1)`` with ``p_N`` the eq. 16 position
    after ``cycles`` cycles (uncapped ``100 |p_N| / target_mm`` when ``distance_cap``
    is false), minus ``heading_weight`` points per degree of heading change per
    cycle. The direction of travel is not scored.

    Parameters: ``target_mm`` (mm, distance that earns 100), ``cycles``,
    ``heading_weight`` (points per deg/cycle), ``distance_cap``.
    """
    _positive("distance", target_mm=target_mm, cycles=cycles)
    if heading_weight < 0:
        raise InvalidInputError(f"strategy 'distance' parameter 'heading_weight' must be >= 0, got {heading_weight!r}")
    end = extrapolate_path(summary, cycles)[:, -1]
    covered = hypot_array(end[:, 0], end[:, 1])
    distance_f = 100.0 * (np.minimum(covered / target_mm, 1.0) if distance_cap else covered / target_mm)
    penalty = heading_weight * np.abs(np.asarray(summary.heading_change_deg, dtype=np.float64))
    return FitnessResult(
        total=distance_f - penalty,
        components={
            "distance_f": distance_f,
            "heading_penalty": penalty,
            "covered_mm": covered,
            "x_mm": end[:, 0],
            "y_mm": end[:, 1],
            "stop_cycle": np.full(len(summary), cycles, dtype=np.int64),
        },
    )


@register_strategy("target")
def target(summary: CycleSummary, *, target_mm: float = _R["target_mm"], cycles: int = 100,
           target_clamp: bool = _R["target_clamp"]) -> FitnessResult:
    """Eq. 17 at the eq. 16 position after all ``cycles`` cycles (the paper's second strategy).

    Parameters: ``target_mm`` (mm, the target is at ``(0, target_mm)``), ``cycles``,
    ``target_clamp`` (Target F >= 0).
    """
    _positive("target", target_mm=target_mm, cycles=cycles)
    end = extrapolate_path(summary, cycles)[:, -1]
    comps = _position_components(end, np.full(len(summary), cycles), target_mm, target_clamp)
    return FitnessResult(total=comps["target_f"], components=comps)


@register_strategy("bounded")
def bounded(
    summary: CycleSummary, *, target_mm: float = _R["target_mm"], cycles: int = 100,
    boundary_mm: float = _R["boundary_mm"], target_clamp: bool = _R["target_clamp"],
    corridor: str = _R["corridor"],
) -> FitnessResult:
    """Eq. 17 where the path first leaves ``|x| <= boundary_mm`` (the paper's third strategy).

    Parameters: ``target_mm`` (mm), ``cycles``, ``boundary_mm`` (mm, the vertical
    boundaries ``x = +-boundary_mm``), ``target_clamp``, ``corridor`` (``stop``: scored
    where the path leaves; ``whole``: after all ``cycles`` cycles).
    """
    _positive("bounded", target_mm=target_mm, cycles=cycles, boundary_mm=boundary_mm)
    pos, stop = _bounded_stop(extrapolate_path(summary, cycles), boundary_mm, corridor)
    comps = _position_components(pos, stop, target_mm, target_clamp)
    return FitnessResult(total=comps["target_f"], components=comps)


@register_strategy("paper")
def paper(
    summary: CycleSummary,
    *,
    target_mm: float = _R["target_mm"],
    cycles: int = 100,
    boundary_mm: float = _R["boundary_mm"],
    target_weight: float = 0.75,
    secondary_weight: float = 0.25,
    efficiency_base: float = 80.0,
    efficiency_per_step: float = 5.0,
    min_steps: int = _R["min_steps"],
    stability_base: float = 50.0,
    stability_per_cm: float = 8.0,
    beta_unit: str = _R["beta_unit"],
    target_clamp: bool = _R["target_clamp"],
    corridor: str = _R["corridor"],
) -> FitnessResult:
    """The paper's final strategy, eqs. 16-20: bounded Target F, Efficiency and Stability.

    ``Efficiency = efficiency_base - efficiency_per_step * max(alpha, min_steps)``
    (eq. 18, alpha = ``summary.steps``); ``Stability = stability_base -
    stability_per_cm * beta`` (eq. 19, beta = height std in ``beta_unit``, cm or mm;
    ``stability_per_cm`` is then points per that unit);
    ``total = target_weight * Target F + secondary_weight * (Efficiency + Stability)``
    (eq. 20). No clamps: the penalties are linear, as written. Target F is the bounded
    strategy's, under the same ``corridor`` reading.
    """
    _positive("paper", target_mm=target_mm, cycles=cycles, boundary_mm=boundary_mm)
    pos, stop = _bounded_stop(extrapolate_path(summary, cycles), boundary_mm, corridor)
    comps = _position_components(pos, stop, target_mm, target_clamp)
    alpha = np.maximum(np.asarray(summary.steps, dtype=np.float64), float(min_steps))
    beta = np.asarray(summary.height_std_mm, dtype=np.float64) / (10.0 if beta_unit == "cm" else 1.0)
    efficiency = efficiency_base - efficiency_per_step * alpha
    stability = stability_base - stability_per_cm * beta
    total = target_weight * comps["target_f"] + secondary_weight * (efficiency + stability)
    comps.update(efficiency=efficiency, stability=stability, alpha=alpha, beta=beta)
    return FitnessResult(total=total, components=comps)


# --------------------------------------------------------------------- words for readers

#: Label and unit of each built-in strategy's components, for tables a person reads
#: (``"beta_unit"``: the unit is that reading's value, cm or mm).
COMPONENT_LABELS: dict[str, tuple[str, str]] = {
    "distance_f": ("Distance F", "%"),
    "heading_penalty": ("heading penalty", "points"),
    "covered_mm": ("distance covered", "mm"),
    "target_f": ("Target F (eq. 17)", "%"),
    "distance_to_target_mm": ("distance to the target", "mm"),
    "x_mm": ("end point x (right +)", "mm"),
    "y_mm": ("end point y (ahead)", "mm"),
    "stop_cycle": ("scored at cycle", ""),
    "efficiency": ("Efficiency (eq. 18)", "points"),
    "stability": ("Stability (eq. 19)", "points"),
    "alpha": ("steps α", ""),
    "beta": ("height std β", "beta_unit"),
}


def component_label(name: str, params: Mapping[str, Any] | None = None) -> tuple[str, str]:
    """``(label, unit)`` of a component (a registered user strategy's unknown name: its words)."""
    label, unit = COMPONENT_LABELS.get(name, (name.replace("_", " "), ""))
    if unit == "beta_unit":
        unit = str((params or {}).get("beta_unit", _R["beta_unit"]))
    return label, unit


def explain_score(total: float, components: Mapping[str, float], params: Mapping[str, Any]) -> str | None:
    """One line saying why a score is below zero (the surprise a reader meets first), else ``None``.

    Built from the score's own components and parameters (``score_report``'s ``components``
    and ``params``), so it holds for any readings.
    """
    if not total < 0:
        return None
    target_f, dist = components.get("target_f"), components.get("distance_to_target_mm")
    if target_f is not None and dist is not None and target_f < 0 and "target_mm" in params:
        target = float(params["target_mm"])
        past = components.get("y_mm", 0.0) > target
        return (f"Target F = 100 (1 − d / {target / 1000:g} m) (eq. 17) is below zero once the end point is farther "
                f"than {target / 1000:g} m from the target: at cycle {int(components.get('stop_cycle', 0))} it is "
                f"d = {dist / 1000:.2f} m away" + (", having walked past it" if past else "")
                + " (the target_clamp reading would score it 0).")
    if "heading_penalty" in components and components["heading_penalty"] > components.get("distance_f", 0.0):
        return (f"the heading penalty ({components['heading_penalty']:.1f} points for turning) is larger "
                f"than Distance F ({components.get('distance_f', 0.0):.1f} %).")
    negative = [component_label(k, params)[0] for k in ("efficiency", "stability") if components.get(k, 0.0) < 0]
    if negative:
        return f"{' and '.join(negative)} below zero: the paper's linear penalties have no floor."
    return None
