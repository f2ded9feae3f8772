"""Verdicts on the paper's §4 claims: the rules, their thresholds, and how far each verdict moves with them.

A **claim** is one sentence of the paper's section 4 about the gaits one strategy evolved
("the robot learned to walk in an arc"). Its **rule** says when one run's best gait meets
it, through named **thresholds** (a turn below 0.1 deg/cycle, a direction between 20 and
160 deg, ...). A claim's **verdict** over a set of runs is ``agrees`` when a share of at
least :data:`AGREE` of them meets the rule, ``partly`` from :data:`PARTLY`, ``disagrees``
below.

Every threshold is a choice, so :func:`robustness` re-reads every verdict with each
threshold at x0.5 and x1.5 (and the share cut-offs too), and with the paper-word
alternatives of :data:`ALTERNATIVES` (a diagonal read as forward-diagonal only; arcs without
the one-turn cap). A verdict no variation flips is **robust**; otherwise it **rests on** the
thresholds whose variation flips it (:func:`standing`).

The inputs are the per-run rows of :func:`hexlab.sensitivity.arm_runs`: ``arm``,
``strategy``, ``heading_change_deg``, ``direction_deg``, ``best_fitness``, ``mm_per_lift``,
``gen_to_paper_best``; ``lift`` is the tripod preset's forward mm per foot lift.

Example:
    >>> CLAIMS["arcs"].rule()
    '0.1 <= |heading change| < 3.6 deg/cycle (one turn in 100 cycles) and own fitness >= 80'
    >>> CLAIMS["arcs"].rule({"max_turn": float("inf")})
    '0.1 <= |heading change| deg/cycle and own fitness >= 80'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

__all__ = [
    "Claim",
    "CLAIMS",
    "AGREE",
    "PARTLY",
    "FACTORS",
    "ALTERNATIVES",
    "DIRECTIONS",
    "verdict",
    "claim_verdicts",
    "robustness",
    "standing",
    "direction_shares",
    "rules_markdown",
]

#: The paper's best fitness (§4) and the generation at which its gait evolved.
PAPER_BEST, PAPER_GENERATIONS = 61.06, 684
#: Share cut-offs of a verdict: ``agrees`` at >= AGREE of the runs, ``partly`` at >= PARTLY.
AGREE, PARTLY = 0.7, 0.3
#: The factors every threshold is re-read at.
FACTORS = (0.5, 1.5)


@dataclass(frozen=True, eq=False)
class Claim:
    """One §4 claim: the strategy whose runs it is about, the paper's words, and the rule's thresholds.

    Attributes:
        name: the claim's short name (``diagonal``).
        strategy: the fitness strategy whose runs it judges.
        paper: what the paper says, in short.
        quote: the paper's sentence(s), verbatim (§4).
        thresholds: name -> default value of every number the rule uses.
        labels: name -> the threshold in words, short (``turn < 3.6 deg/cycle``), for tables.
        describe: thresholds -> the whole rule in words.
        test: ``(runs of the strategy, all runs of the arm, lift, thresholds) -> (n,) bool``.
    """

    name: str
    strategy: str
    paper: str
    quote: str
    thresholds: Mapping[str, float]
    labels: Mapping[str, str]
    describe: Callable[[Mapping[str, float]], str]
    test: Callable[..., Any]

    def values(self, overrides: Mapping[str, float] | None = None) -> dict[str, float]:
        """The thresholds with ``overrides`` applied (unknown names raise ``KeyError``)."""
        unknown = set(overrides or {}) - set(self.thresholds)
        if unknown:
            raise KeyError(f"claim {self.name!r} has no threshold {sorted(unknown)[0]!r}")
        return {**self.thresholds, **(overrides or {})}

    def rule(self, overrides: Mapping[str, float] | None = None) -> str:
        """The rule in words, at these thresholds."""
        return self.describe(self.values(overrides))

    def meets(self, runs, arm_runs, lift: float, overrides: Mapping[str, float] | None = None):
        """``(n,)`` bool: which of ``runs`` (this claim's strategy, one arm) meet the rule."""
        return np.asarray(self.test(runs, arm_runs, lift, self.values(overrides)), dtype=bool)


def _g(value: float) -> str:
    return "no bound" if math.isinf(value) else f"{value:g}"


def _diagonal(g, arm, lift, t):
    d = g["direction_deg"].abs()
    return (g["heading_change_deg"].abs() < t["turn"]) & (d >= t["min_direction"]) & (d <= t["max_direction"])


def _arcs(g, arm, lift, t):
    turn = g["heading_change_deg"].abs()
    return (turn >= t["min_turn"]) & (turn < t["max_turn"]) & (g["best_fitness"] >= t["min_fitness"])


def _straighter(g, arm, lift, t):
    target = arm.loc[arm["strategy"] == "target", "heading_change_deg"].abs()
    limit = t["turn_of_target"] * target.median() if len(target) else np.inf
    return (g["heading_change_deg"].abs() < limit) & (g["mm_per_lift"] < t["lift_share"] * lift)


def _final(g, arm, lift, t):
    return ((g["heading_change_deg"].abs() < t["max_turn"]) & (g["mm_per_lift"] < t["lift_share"] * lift)
            & ((g["best_fitness"] - PAPER_BEST).abs() <= t["best_window"])
            & (g["gen_to_paper_best"] >= t["min_generation"]))


def _arcs_words(t) -> str:
    cap = "" if math.isinf(t["max_turn"]) else f" < {t['max_turn']:g}"
    why = " (one turn in 100 cycles)" if t["max_turn"] == 3.6 else ""
    return f"{t['min_turn']:g} <= |heading change|{cap} deg/cycle{why} and own fitness >= {t['min_fitness']:g}"


_LIST = (
    Claim("diagonal", "distance", "walks diagonally with a straight heading",
          '"the simulated robot learned to walk diagonally, while maintaining a straight heading"',
          {"turn": 0.1, "min_direction": 20.0, "max_direction": 160.0},
          {"turn": "heading < {} deg/cycle", "min_direction": "direction >= {} deg",
           "max_direction": "direction <= {} deg"},
          lambda t: (f"|heading change| < {t['turn']:g} deg/cycle and {t['min_direction']:g} <= |direction| <= "
                     f"{_g(t['max_direction'])} deg"), _diagonal),
    Claim("arcs", "target", "walks in an arc to the target",
          '"the robot learned to walk in an arc to the target location"',
          {"min_turn": 0.1, "max_turn": 3.6, "min_fitness": 80.0},
          {"min_turn": "turn >= {} deg/cycle", "max_turn": "turn < {} deg/cycle (the one-turn cap)",
           "min_fitness": "fitness >= {}"},
          _arcs_words, _arcs),
    Claim("straighter but inefficient", "bounded", "a straighter path, but very inefficient",
          '"the robot would now approach the target position in a straighter path, the evolved gait was very '
          'inefficient"',
          {"turn_of_target": 1.0, "lift_share": 0.5},
          {"turn_of_target": "turn < {} x the target runs' median", "lift_share": "mm per lift < {} x the tripod's"},
          lambda t: (f"|heading change| below {t['turn_of_target']:g} x the median of the arm's target runs and mm "
                     f"per foot lift below {t['lift_share']:g} x the tripod's"), _straighter),
    Claim("approximately straight, inefficient, 61 %", "paper",
          "an approximately straight path; inefficient; best 61.06 % after 684 generations",
          '"walking forward in an approximate straight line. Evolution of this gait occurred after 684 generations"; '
          '"a final fitness of 61.06%"',
          {"max_turn": 0.45, "lift_share": 0.5, "best_window": 10.0, "min_generation": PAPER_GENERATIONS / 2},
          {"max_turn": "turn < {} deg/cycle", "lift_share": "mm per lift < {} x the tripod's",
           "best_window": "best within 61.06 +- {}", "min_generation": "61.06 reached at generation >= {}"},
          lambda t: (f"|heading change| < {t['max_turn']:g} deg/cycle, mm per lift below {t['lift_share']:g} x the "
                     f"tripod's, best within 61.06 +- {t['best_window']:g} and 61.06 first reached at generation "
                     f"{t['min_generation']:g} or later"), _final),
)
#: The claims of §4 in the paper's order: name -> :class:`Claim`.
CLAIMS: Mapping[str, Claim] = {c.name: c for c in _LIST}

#: Readings of the paper's own words a threshold could also stand for: claim -> (label, overrides).
ALTERNATIVES: Mapping[str, tuple[tuple[str, Mapping[str, float]], ...]] = {
    "diagonal": (("forward-diagonal only (direction <= 70 deg)", {"max_direction": 70.0}),),
    "arcs": (("arcs without the one-turn cap", {"max_turn": math.inf}),),
}

#: Direction-of-travel classes of a best gait: name -> [low, high) of |direction|, deg from straight ahead.
DIRECTIONS: Mapping[str, tuple[float, float]] = {
    "ahead": (0.0, 20.0), "forward-diagonal": (20.0, 70.0), "sideways": (70.0, 110.0), "backward": (110.0, 180.5),
}


def verdict(share: float, agree: float = AGREE, partly: float = PARTLY) -> str:
    """``agrees``, ``partly`` or ``disagrees`` for the share of runs that meet a claim."""
    return "agrees" if share >= agree else "partly" if share >= partly else "disagrees"


def claim_verdicts(runs, lift: float, overrides: Mapping[str, Mapping[str, float]] | None = None,
                   agree: float = AGREE, partly: float = PARTLY):
    """Per (arm, claim): runs of the claim's strategy, how many meet its rule, and the verdict.

    ``overrides``: claim -> threshold overrides. Columns ``arm, claim, strategy, runs,
    meet, verdict`` (``not run`` when the arm has no run of the strategy).
    """
    import pandas as pd

    rows = []
    for arm, a in runs.groupby("arm", sort=False):
        for claim in CLAIMS.values():
            g = a[a["strategy"] == claim.strategy]
            row = {"arm": arm, "claim": claim.name, "strategy": claim.strategy, "runs": len(g), "meet": 0,
                   "verdict": "not run"}
            if len(g):
                row["meet"] = int(claim.meets(g, a, lift, (overrides or {}).get(claim.name)).sum())
                row["verdict"] = verdict(row["meet"] / len(g), agree, partly)
            rows.append(row)
    return pd.DataFrame(rows)


def _variations():
    """Every re-reading: ``(claim or None for all, label, threshold, factor, overrides, agree, partly)``."""
    for claim in CLAIMS.values():
        for key, value in claim.thresholds.items():
            for factor in FACTORS:
                label = claim.labels[key].format(f"{value * factor:g}")
                yield claim.name, label, key, f"x{factor:g}", {key: value * factor}, AGREE, PARTLY
        for label, overrides in ALTERNATIVES.get(claim.name, ()):
            yield claim.name, label, label, "paper words", overrides, AGREE, PARTLY
    for factor in FACTORS:
        agree = min(AGREE * factor, 1.0)
        yield None, f"agrees at a share >= {agree:g}", "agree", f"x{factor:g}", {}, agree, PARTLY
    for factor in FACTORS:
        partly = PARTLY * factor
        yield None, f"partly at a share >= {partly:g}", "partly", f"x{factor:g}", {}, AGREE, partly


def robustness(runs, lift: float):
    """Every verdict re-read under every variation of its rule, beside the verdict at the defaults.

    One row per (variation, arm, claim) it touches: ``claim, variation`` (the changed
    threshold in words), ``threshold`` (its name; ``agree``/``partly`` for the share
    cut-offs, the label for an alternative), ``factor`` (``x0.5``, ``x1.5`` or ``paper words``), ``arm, runs, meet,
    verdict``, ``default`` (the verdict at the defaults) and ``flipped``. Every arm of
    ``runs`` is included, so an arm added to the study tables joins without code.
    """
    import pandas as pd

    base = claim_verdicts(runs, lift).set_index(["arm", "claim"])
    frames = []
    for claim, label, key, factor, overrides, agree, partly in _variations():
        v = claim_verdicts(runs, lift, {claim: overrides} if claim else None, agree, partly)
        if claim:
            v = v[v["claim"] == claim]
        v = v.assign(variation=label, threshold=key, factor=factor)
        v["default"] = [base.loc[(a, c), "verdict"] for a, c in zip(v["arm"], v["claim"])]
        frames.append(v)
    out = pd.concat(frames, ignore_index=True)
    out["flipped"] = out["verdict"] != out["default"]
    return out[["claim", "variation", "threshold", "factor", "arm", "runs", "meet", "verdict", "default", "flipped"]]


def standing(table) -> dict[tuple[str, str], str]:
    """(arm, claim) -> ``robust`` or ``rests on <thresholds>``: the thresholds whose variation flips the verdict.

    ``table`` is :func:`robustness`'s. A threshold is named once with every factor that flips it,
    e.g. ``rests on direction <= 160 deg (x0.5), forward-diagonal only``.
    """
    out = {}
    for (arm, claim), g in table.groupby(["arm", "claim"], sort=False):
        flips = g[g["flipped"]]
        if g["default"].iloc[0] == "not run":
            out[(arm, claim)] = "not run"
        elif not len(flips):
            out[(arm, claim)] = "robust"
        else:
            names = []
            for key, h in flips.groupby("threshold", sort=False):
                factors = ", ".join(h["factor"])
                names.append(_threshold_name(claim, key) + (f" ({factors})" if factors != "paper words" else ""))
            out[(arm, claim)] = "rests on " + "; ".join(names)
    return out


def _threshold_name(claim: str, key: str) -> str:
    """A threshold in words at its default value (the share cut-offs and alternatives included)."""
    if key == "agree":
        return f"agrees at a share >= {AGREE:g}"
    if key == "partly":
        return f"partly at a share >= {PARTLY:g}"
    c = CLAIMS[claim]
    return c.labels[key].format(f"{c.thresholds[key]:g}") if key in c.thresholds else key  # an alternative's label


def direction_shares(runs):
    """Per (arm, strategy): how many best gaits walk in each :data:`DIRECTIONS` class, as ``n/N`` cells."""
    import pandas as pd

    rows = []
    for (arm, strategy), g in runs.groupby(["arm", "strategy"], sort=False):
        d = g["direction_deg"].abs()
        row = {"arm": arm, "strategy": strategy, "runs": len(g)}
        for name, (low, high) in DIRECTIONS.items():
            row[name] = f"{int(((d >= low) & (d < high)).sum())}/{len(g)}"
        rows.append(row)
    return pd.DataFrame(rows)


def rules_markdown(lift: float) -> str:
    """The rules in words: the share cut-offs, the efficiency yardstick and one table row per claim."""
    lines = [f"Per run of the claim's strategy (`hexlab.verdicts.CLAIMS`): a verdict is **agrees** when at least "
             f"{AGREE:.0%} of the runs meet every part, **partly** from {PARTLY:.0%}, **disagrees** below. "
             f"\"Inefficient\" compares a gait's forward mm per foot lift with the tripod preset's ({lift:.1f} mm).",
             "", "| claim | strategy | the paper (§4) | a run meets it when |", "|---|---|---|---|"]
    for c in CLAIMS.values():
        lines.append(f"| {c.name} | {c.strategy} | {c.quote} | {c.rule().replace('|', chr(92) + '|')} |")
    return "\n".join(lines)
