"""The §4 verdict rules: what each claim's rule separates, and how each verdict moves with its thresholds."""

from __future__ import annotations

import doctest
import math

import pandas as pd
import pytest

from hexlab import verdicts as V

LIFT = 13.0


def run(**values):
    base = dict(arm="a", strategy="paper", heading_change_deg=0.0, direction_deg=0.0, best_fitness=61.0,
                mm_per_lift=1.0, gen_to_paper_best=600.0, generations=700)
    return {**base, **values}


def test_the_module_examples_hold():
    assert doctest.testmod(V).failed == 0


def test_claim_rules_separate_what_they_should():
    frame = pd.DataFrame([
        run(strategy="distance", heading_change_deg=0.0, direction_deg=90.0),    # diagonal
        run(strategy="distance", heading_change_deg=0.0, direction_deg=2.0),     # straight ahead: not diagonal
        run(strategy="target", heading_change_deg=1.0, best_fitness=99.0),        # one arc
        run(strategy="target", heading_change_deg=9.0, best_fitness=99.0),        # loops
        run(strategy="bounded", heading_change_deg=0.5, mm_per_lift=2.0),         # straighter, inefficient
        run(strategy="paper"),                                                    # the paper's gait
        run(strategy="paper", gen_to_paper_best=8.0),                             # 61 % far too early
    ])
    v = V.claim_verdicts(frame, LIFT).set_index("claim")
    assert (v.loc["diagonal", "meet"], v.loc["arcs", "meet"]) == (1, 1)
    assert v.loc["straighter but inefficient", "meet"] == 1
    assert v.loc["approximately straight, inefficient, 61 %", "meet"] == 1
    assert v.loc["diagonal", "verdict"] == "partly"
    assert V.claim_verdicts(frame[frame["strategy"] != "paper"], LIFT).set_index("claim").loc[
        "approximately straight, inefficient, 61 %", "verdict"] == "not run"
    assert [V.verdict(x) for x in (0.7, 0.69, 0.3, 0.29)] == ["agrees", "partly", "partly", "disagrees"]


def test_a_threshold_override_changes_only_its_claim_and_unknown_ones_are_refused():
    frame = pd.DataFrame([run(strategy="distance", direction_deg=150.0), run(strategy="target", heading_change_deg=9.0,
                                                                            best_fitness=99.0)])
    base = V.claim_verdicts(frame, LIFT).set_index("claim")["meet"]
    moved = V.claim_verdicts(frame, LIFT, {"diagonal": {"max_direction": 80.0}, "arcs": {"max_turn": math.inf}})
    moved = moved.set_index("claim")["meet"]
    assert (base["diagonal"], moved["diagonal"]) == (1, 0) and (base["arcs"], moved["arcs"]) == (0, 1)
    with pytest.raises(KeyError, match="claim 'arcs' has no threshold 'max_direction'"):
        V.CLAIMS["arcs"].rule({"max_direction": 1.0})
    assert "20 <= |direction| <= 80 deg" in V.CLAIMS["diagonal"].rule({"max_direction": 80.0})


def arms(n_arms=2):
    """Two arms: a sideways-walking distance strategy (9 of 10 at 150 deg), target runs in loops."""
    rows = []
    for a in range(n_arms):
        rows += [run(arm=f"arm{a}", strategy="distance", direction_deg=150.0 if i < 9 else 5.0) for i in range(10)]
        rows += [run(arm=f"arm{a}", strategy="target", heading_change_deg=9.0, best_fitness=99.0) for i in range(10)]
        rows += [run(arm=f"arm{a}", strategy="bounded", heading_change_deg=0.5, mm_per_lift=2.0) for i in range(10)]
    return pd.DataFrame(rows)


def test_robustness_flips_the_verdicts_that_rest_on_a_threshold():
    table = V.robustness(arms(), LIFT)
    assert set(table["arm"]) == {"arm0", "arm1"}
    diag = table[(table["claim"] == "diagonal") & (table["arm"] == "arm0")].set_index(["variation", "factor"])
    assert diag.loc[("direction <= 80 deg", "x0.5"), "verdict"] == "disagrees"
    assert diag.loc[("direction <= 80 deg", "x0.5"), "flipped"]
    assert not diag.loc[("direction <= 240 deg", "x1.5"), "flipped"]
    assert diag.loc[("forward-diagonal only (direction <= 70 deg)", "paper words"), "flipped"]
    assert diag.loc[("agrees at a share >= 1", "x1.5"), "verdict"] == "partly"  # 9 of 10 is not every run
    standing = V.standing(table)
    assert standing[("arm0", "diagonal")] == ("rests on direction <= 160 deg (x0.5); forward-diagonal only "
                                              "(direction <= 70 deg); agrees at a share >= 0.7 (x1.5)")
    assert standing[("arm0", "arcs")] == "rests on arcs without the one-turn cap"
    assert standing[("arm1", "straighter but inefficient")] == "robust"
    assert standing[("arm0", "approximately straight, inefficient, 61 %")] == "not run"
    every = {(c.name, k) for c in V.CLAIMS.values() for k in c.thresholds}
    assert every <= set(zip(table["claim"], table["threshold"]))  # every threshold of every claim is moved


def test_a_new_arm_joins_the_robustness_table_without_code():
    assert set(V.robustness(arms(3), LIFT)["arm"]) == {"arm0", "arm1", "arm2"}


def test_direction_classes_split_the_half_circle():
    frame = pd.DataFrame([run(strategy="distance", direction_deg=d) for d in (0, -19.9, 20, -69.9, 70, -109.9, 110, 180)])
    shares = V.direction_shares(frame).iloc[0]
    assert [shares[k] for k in V.DIRECTIONS] == ["2/8", "2/8", "2/8", "2/8"]
