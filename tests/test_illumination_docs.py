"""docs/illumination.md's tables come from the committed CSVs, and the CSVs from the code."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hexlab.docblocks import script

ROOT = Path(__file__).resolve().parent.parent
HERE = ROOT / "docs" / "illumination"


def _compute():
    return script("docs/illumination/compute.py")


def test_the_docs_tables_are_generated_blocks_of_the_csvs():
    """tests/test_docblocks.py re-renders them; here: every table of markdown_tables is one of the page's blocks."""
    from hexlab.docblocks import parse_blocks

    doc = (ROOT / "docs" / "illumination.md").read_text(encoding="utf-8")
    shown = {b.content for b in parse_blocks(doc)}
    for name, table in _compute().markdown_tables().items():
        assert table in shown, f"docs/illumination.md does not show the {name} table as a block"


def test_the_random_control_offers_as_many_random_tables_to_the_same_cells():
    from hexlab.illumination import IlluminationConfig

    compute = _compute()
    config = IlluminationConfig(descriptor="travel", quality=compute.QUALITY, evaluations=300, batch_size=100)
    one, two = compute.random_map(config, 3), compute.random_map(config, 3)
    assert one.evaluations == compute.BUDGET
    np.testing.assert_array_equal(one.elites().objective, two.elites().objective)


def test_the_comparisons_have_their_seeds_and_budgets():
    compute = _compute()
    for csv in ("ga_vs_map_elites.csv", "ga_vs_map_elites_duty.csv"):
        g = pd.read_csv(HERE / csv)
        assert (g.groupby("method").seed.nunique() >= 5).all() and set(g.method) == {"ga", "map_elites", "random"}
        assert (g.evaluations == compute.BUDGET).all()
    a = pd.read_csv(HERE / "adapt.csv")
    from hexlab.damage import COMPARED_DAMAGES

    assert set(a.damage) == set(COMPARED_DAMAGES) and (a.groupby("damage").seed.nunique() >= 10).all()
    assert (a.recovered >= a.intact_best_on_damaged).all()
    reached = a.ga_evaluations_to_recovered.dropna()
    assert ((reached % 100 == 0) & (reached <= compute.BUDGET)).all()
    m = pd.read_csv(HERE / "adapt_physics.csv")  # the same maps, trials in MuJoCo
    assert set(m.damage) == set(COMPARED_DAMAGES) and (m.groupby("damage").seed.nunique() >= 10).all()
    assert (m.recovered >= m.intact_best_on_damaged).all() and m.trials.between(1, 20).all()
    same = a.merge(m[["damage", "seed", "map_cells", "intact_best"]], on=["damage", "seed"], suffixes=("", "_m"))
    assert len(same) == len(m) and (same.map_cells == same.map_cells_m).all()  # the very same maps
    np.testing.assert_allclose(same.intact_best, same.intact_best_m, rtol=1e-5)


def test_landing_is_recomputed_exactly():
    frame = _compute().landing()
    committed = pd.read_csv(HERE / "landing.csv")
    assert list(frame.run) == list(committed.run)
    np.testing.assert_allclose(frame[["direction_deg", "heading_change_deg", "paper_fitness"]].to_numpy(),
                               committed[["direction_deg", "heading_change_deg", "paper_fitness"]].to_numpy(),
                               rtol=1e-5, atol=1e-4)  # the CSV keeps 6 significant digits


@pytest.mark.slow
def test_one_adaptation_row_is_reproduced():
    import hexlab
    from hexlab.adapt import adapt
    from hexlab.damage import damaged
    from hexlab.illumination import Illumination, IlluminationConfig

    compute = _compute()
    row = pd.read_csv(HERE / "adapt.csv").iloc[0]
    ill = Illumination(IlluminationConfig(descriptor="duty", quality="paper", evaluations=compute.BUDGET,
                                          batch_size=100), seed=int(row.seed))
    for _ in ill.run():
        pass
    elites = ill.elites()
    result = adapt(elites, ill.descriptor.ranges, damaged(hexlab.default_robot(), row.damage), "paper")
    assert len(elites) == row.map_cells and len(result.trials) == row.trials
    assert result.best_observed == pytest.approx(row.recovered, rel=1e-5)
    assert result.first_observed == pytest.approx(row.intact_best_on_damaged, rel=1e-5)

    # the MuJoCo row of the same map and damage: trial 1 and the intact best in MuJoCo
    from hexlab.adapt import AdaptConfig
    from hexlab.physics import evaluate_physics

    row = pd.read_csv(HERE / "adapt_physics.csv").set_index(["damage", "seed"]).loc[(row.damage, row.seed)]
    first = adapt(elites, ill.descriptor.ranges, damaged(hexlab.default_robot(), row.name[0]), "paper",
                  config=AdaptConfig(trials="physics", physics_cycles=compute.PHYSICS_CYCLES, max_trials=1))
    assert first.first_observed == pytest.approx(row.intact_best_on_damaged, rel=1e-5)
    intact = hexlab.get_strategy("paper")(evaluate_physics(
        hexlab.default_robot(), elites.states[elites.best()][None], compute.PHYSICS_CYCLES)).total[0]
    assert intact == pytest.approx(row.intact_best_physics, rel=1e-5)
