"""The paper's open readings: every place Currie et al. (2010) can be read two ways, as a named parameter.

hexlab implements the paper's equations where they are explicit. Where the text
leaves a choice open (a unit, a number written two ways, an operator's gene
order), the choice is a **reading**: a named parameter in the one registry
:data:`READINGS`, with the paper's own sentence beside it, the values it may
take, and why hexlab's default is what it is (docs/readings.md has the evidence).

Each reading is consumed in exactly one place, its ``kind``:

=========  ====================================================================
kind       where the value goes
=========  ====================================================================
fitness    the keyword parameter of that name of every built-in strategy that
           has it (:mod:`hexlab.fitness`), e.g. ``target_mm``
ga         the :class:`hexlab.evolution.GAConfig` field of that name (``gene_order``)
model      the keyword of that name of :func:`hexlab.motion.evaluate_gaits`
           (``motion_rule``)
=========  ====================================================================

A full set of readings is a plain dict ``name -> value``; :func:`resolve` builds
and validates one (defaults, overlaid with a named :data:`PRESETS` entry, overlaid
with explicit values). Run records store the full dict (``manifest["readings"]``).

Example:
    >>> resolve({"target_mm": 10000})["target_mm"]
    10000.0
    >>> resolve(preset="hexlab") == resolve()
    True
    >>> READINGS["beta_unit"].choices
    ('cm', 'mm')
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Mapping

from hexlab.errors import InvalidInputError

__all__ = [
    "Reading",
    "READINGS",
    "PRESETS",
    "resolve",
    "reading_names",
    "split_readings",
    "summarize_options",
    "evaluate",
    "from_manifest",
]

KINDS = ("fitness", "ga", "model")


@dataclass(frozen=True)
class Reading:
    """One open reading of the paper.

    Attributes:
        name: parameter name (the same everywhere: API keyword, ``--param``, ``--set``).
        default: hexlab's reading.
        kind: ``fitness``, ``ga`` or ``model`` (see the module docstring).
        unit: unit of a number (``mm``, ``steps``) or ``""``.
        choices: the allowed values of a categorical reading (``()`` for numbers/flags).
        minimum: smallest allowed number (numbers only), inclusive unless ``exclusive``.
        exclusive: ``minimum`` itself is not allowed.
        quote: the paper's sentence(s) the reading resolves, verbatim.
        where: section / equation of the quote.
        meaning: what each value means, one line per value.
        why: why the default, in one sentence (the measurements are in docs/readings.md).
        title: a few plain words naming it for a student (the app's label; ``name`` is the code's).
    """

    name: str
    default: Any
    kind: str
    quote: str
    where: str
    meaning: str
    why: str
    unit: str = ""
    choices: tuple[Any, ...] = ()
    minimum: float | None = None
    exclusive: bool = False
    title: str = ""

    def check(self, value: Any) -> Any:
        """``value`` validated and normalised to the default's type; else :class:`InvalidInputError`."""
        where = f"reading {self.name!r}"
        if self.choices:
            if value not in self.choices or isinstance(value, bool) != isinstance(self.default, bool):
                valid = ", ".join(map(str, self.choices))
                raise InvalidInputError(f"{where} must be one of {valid}, got {value!r}")
            return value
        if isinstance(self.default, bool):
            if type(value).__name__ not in ("bool", "bool_"):
                raise InvalidInputError(f"{where} must be true or false, got {value!r}")
            return bool(value)
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or value != value or abs(value) == float("inf"):
            raise InvalidInputError(f"{where} must be a finite number{f' ({self.unit})' if self.unit else ''}, "
                                    f"got {value!r}")
        if isinstance(self.default, numbers.Integral):
            if float(value) != int(value):
                raise InvalidInputError(f"{where} must be an integer, got {value!r}")
            value = int(value)
        else:
            value = float(value)
        if self.minimum is not None and (value < self.minimum or (self.exclusive and value == self.minimum)):
            bound = f"> {self.minimum:g}" if self.exclusive else f">= {self.minimum:g}"
            raise InvalidInputError(f"{where} must be {bound}, got {value!r}")
        return value

    def describe(self) -> str:
        """``name = default (unit; choices)`` for a help line."""
        extra = [self.unit] if self.unit else []
        if self.choices:
            extra.append(" | ".join(map(str, self.choices)))
        return f"{self.name} = {self.default!r}" + (f" ({'; '.join(extra)})" if extra else "")


_ALL: tuple[Reading, ...] = (
    Reading(
        "target_mm", 1000.0, "fitness", unit="mm", minimum=0.0, exclusive=True, title="Target distance ahead",
        quote=("§3.1: \"the robot moving forward one metre in a straight line, after a maximum of 100 iterations\"; "
               "eq. 17: \"Target F = 100 - (sqrt((0-x)^2 + (1000-y)^2) / 10)\", \"the target position (0, 1,000)\"; "
               "§4: \"a target location, 1000 cm in front of the robot\"; §3.1: \"the distance is chosen based on "
               "direct experimentation with the real robot and walking gaits, but as yet unattained with hand tuning "
               "of the gaits\""),
        where="§3.1, eq. 17, §4",
        meaning=("the target is at (0, target_mm); Target F = 100 (1 - dist / target_mm), so the start scores 0 and "
                 "the target 100; 1000 = one metre (§3.1, eq. 17), 10000 = 1000 cm (§4)"),
        why=("eq. 17 is the only formula and is a percentage only at 1 m (dist in mm / 10 = cm); §3.1 agrees; "
             "the 10 m reading is measured beside it in the sensitivity study"),
    ),
    Reading(
        "boundary_mm", 300.0, "fitness", unit="mm", minimum=0.0, exclusive=True, title="Corridor half-width",
        quote=("§3.1: \"the x coordinate of the robot is checked to see if it has remained between ± 30 cm, the "
               "vertical boundaries, thus limiting the path of the robot to an approximate straight line\""),
        where="§3.1 step 2 (bounded and paper strategies)",
        meaning="vertical boundaries x = ±boundary_mm; the `corridor` reading says how leaving them is scored",
        why="stated once with its unit; kept at the paper's ±30 cm whatever the target distance",
    ),
    Reading(
        "corridor", "stop", "fitness", choices=("stop", "whole"), title="Leaving the corridor",
        quote=("§3.1 step 3: \"If the position is outside the vertical boundaries, then the iteration is terminated "
               "at its current point, and the fitness calculated at this point\"; step 2: \"the position of the robot "
               "is then calculated for every iteration of the LUT, starting at a single iteration (n = 0) and working "
               "towards 100 iterations (n = 99)\""),
        where="§3.1 steps 2-3, eq. 17 (bounded and paper strategies)",
        meaning=("stop: Target F where the path first leaves |x| <= boundary_mm (the walk is cut there, eq. 17 as "
                 "written); whole: Target F after all the cycles wherever the path went, so the corridor scores "
                 "nothing and bounded scores as target does"),
        why=("step 3 terminates the iteration where the path leaves and scores that point; the whole walk is "
             "measured beside it because a gait leaving the corridor beside the target scores as if it stopped there"),
    ),
    Reading(
        "beta_unit", "cm", "fitness", choices=("cm", "mm"), title="Unit of the height spread β (eq. 19)",
        quote=("eq. 19: \"Stability = 50 - β × 8\", \"β is the standard deviation of the height of the robot\"; "
               "eq. 12: \"BaseHeight = 5.1 cm\"; §4: \"approximately level at 11 cm\""),
        where="eq. 19 (paper strategy)",
        meaning="cm: β = height std in cm (8 points per cm); mm: β in mm (8 points per mm, 10x the penalty)",
        why="the paper states every height in cm (eq. 12, Figure 8's 11 cm) and eq. 17 alone uses mm",
    ),
    Reading(
        "min_steps", 6, "fitness", unit="steps", minimum=0, title="Fewest steps counted (eq. 18)",
        quote="eq. 18: \"Efficiency = 80 - α × 5\"; \"Note a minimum of six steps has been factored in Equation (18)\"",
        where="eq. 18 (paper strategy)",
        meaning="α = max(steps, min_steps); 6: a gait lifting fewer than six feet scores as a tripod; 0: no floor",
        why="the sentence says a minimum of six is factored in; 0 is offered to see what a 2-step shuffle earns",
    ),
    Reading(
        "distance_cap", True, "fitness", title="Cap the distance score at 100 %",
        quote=("§4: \"The first strategy was simply to get the robot to walk as far as possible while maintaining "
               "a constant forward facing heading\""),
        where="§4, first strategy (distance)",
        meaning="true: Distance F = 100 min(|p_N| / target_mm, 1); false: 100 |p_N| / target_mm, uncapped",
        why="keeps every built-in strategy on the paper's <= 100 % scale; the study shows what the cap does",
    ),
    Reading(
        "target_clamp", False, "fitness", title="Never score the target below 0",
        quote="§3.1: \"Equation (17) converts the distance from the terminated (x, y) position to the target "
              "position (0, 1,000) to a percentage, which is used as the Target Fitness\"",
        where="eq. 17 (target, bounded and paper strategies)",
        meaning="false: Target F as written, below 0 beyond target_mm from the target; true: clamped to >= 0",
        why="eq. 17 is written without a clamp; clamping makes every gait ending far away score the same 0",
    ),
    Reading(
        "gene_order", "servo", "ga", choices=("servo", "position"), title="Crossover gene order",
        quote=("§3.2: \"'Two Point Crossover', a method which chooses two random points within a parent's LUT, and "
               "copies the contents of LUT between these points into the offspring's LUT\"; §3.2: \"using "
               "Matlab's random number generation\""),
        where="§3.2 step 3 (the GA's crossover)",
        meaning=("servo: genes in C order of the (18, 9) LUT, a segment runs along one servo's positions; "
                 "position: MATLAB's column-major linear indexing, a segment runs across the 18 servos of a "
                 "position (whole static poses)"),
        why="hexlab's LUT is servo-major; the paper does not give its matrix layout; the study measures both",
    ),
    Reading(
        "motion_rule", "paper", "model", choices=("paper", "rigid"), title="How the body moves with its feet",
        quote=("§2.2 step 3: \"the supporting feet displacement vectors are added, to result in a vector which "
               "describes the net movement of the robot\"; step 5: \"The resulting change in heading of the robot "
               "is then defined as the average of dθ\"; step 6: \"the feet must have remained stationary in order "
               "for the body to have moved (based on friction)\""),
        where="§2.2 steps 3-6, eqs. 13-15 (the dynamic model)",
        meaning=("paper: eqs. 13-15, mean per-foot angle change and mean translation; rigid: least-squares rigid "
                 "fit (2-D Kabsch) of the stance feet between increments, how a body whose feet stick moves"),
        why="eqs. 13-15 are the paper's method, written out; rigid is step 6's premise taken literally",
    ),
)

_REGISTRY: dict[str, Reading] = {r.name: r for r in _ALL}
#: Read-only registry: reading name -> :class:`Reading`, in documentation order.
READINGS: Mapping[str, Reading] = MappingProxyType(_REGISTRY)

#: Named sets of readings (overrides of the defaults). ``hexlab`` is the defaults.
#: ``paper-closest`` is measured, not chosen: the combination of the joint search (every
#: combination of target distance, beta unit, gene order and motion rule) whose ``paper``
#: runs came closest to the paper's own figures (:func:`hexlab.sensitivity.closest_combination`;
#: a test recomputes it from the committed data).
PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType({
    "hexlab": MappingProxyType({}),
    "paper-closest": MappingProxyType({"beta_unit": "mm", "motion_rule": "rigid"}),
})


def reading_names(kind: str | None = None) -> tuple[str, ...]:
    """Names of the readings (of one ``kind``), in registry order."""
    if kind is not None and kind not in KINDS:
        raise InvalidInputError(f"unknown reading kind {kind!r}; valid: {', '.join(KINDS)}")
    return tuple(n for n, r in _REGISTRY.items() if kind is None or r.kind == kind)


def resolve(values: Mapping[str, Any] | None = None, preset: str | None = None) -> dict[str, Any]:
    """The full set of readings: defaults, overlaid with ``PRESETS[preset]``, overlaid with ``values``.

    Raises:
        InvalidInputError: unknown preset, unknown reading name (listing the valid
            ones) or a value the reading does not allow.
    """
    if preset is not None and preset not in PRESETS:
        raise InvalidInputError(f"unknown readings preset {preset!r}; valid presets: {', '.join(PRESETS)}")
    values = dict(values or {})
    unknown = sorted(set(values) - set(_REGISTRY))
    if unknown:
        raise InvalidInputError(f"unknown reading(s) {', '.join(map(repr, unknown))}; "
                                f"valid readings: {', '.join(_REGISTRY)}")
    out = {name: r.default for name, r in _REGISTRY.items()}
    out.update(PRESETS[preset] if preset else {})
    out.update(values)
    return {name: _REGISTRY[name].check(value) for name, value in out.items()}


def split_readings(params: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``KEY=VALUE`` pairs (e.g. ``--param``) -> ``(readings, the other parameters)``."""
    params = dict(params or {})
    return ({k: v for k, v in params.items() if k in _REGISTRY},
            {k: v for k, v in params.items() if k not in _REGISTRY})


def summarize_options(readings: Mapping[str, Any]) -> dict[str, Any]:
    """The ``model`` readings of a full set, as keywords of :func:`hexlab.motion.evaluate_gaits`."""
    return {k: readings[k] for k in reading_names("model") if k in readings}


def evaluate(robot, states, readings: Mapping[str, Any] | None = None):
    """:func:`hexlab.motion.evaluate_gaits` under these readings' motion rule -> ``CycleSummary``.

    Args:
        states: ``(B, 18, 9)`` int LUTs (or one ``(18, 9)``).
        readings: full or partial readings (default: hexlab's).
    """
    from hexlab.motion import evaluate_gaits

    return evaluate_gaits(robot, states, **summarize_options(resolve(readings)))


def markdown(source=None) -> str:
    """docs/readings.md's sections, one per reading: the paper's words, the values, why the default.

    ``source`` is the file the registry is written in (this module), named by the docs' block.
    """
    parts = []
    for r in _REGISTRY.values():
        parts += [f"### `{r.name}` ({r.kind}; default `{r.default!r}`)", "",
                  f"**Paper** ({r.where}): {r.quote}", "", f"**Values**: {r.meaning}", "", f"**Default**: {r.why}", ""]
    return "\n".join(parts).strip("\n")


def from_manifest(manifest: Mapping[str, Any]) -> dict[str, Any]:
    """The full readings a run record used.

    Records written before readings were recorded carry them only where they were
    consumed (strategy parameters, the GA config); the rest were the defaults then,
    which are the defaults now.
    """
    recorded = dict(manifest.get("readings") or {})
    if not recorded:
        params = (manifest.get("strategy") or {}).get("params") or {}
        config = manifest.get("config") or {}
        recorded = {k: v for k, v in params.items() if k in _REGISTRY}
        recorded.update({k: config[k] for k in reading_names("ga") if k in config})
    return resolve({k: v for k, v in recorded.items() if k in _REGISTRY})
