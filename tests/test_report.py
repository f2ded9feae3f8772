"""Study report: A12 by hand, censored generations-to-target, paired tests, the self-contained page."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from hexlab.errors import InvalidInputError
from hexlab.report import (
    build_report,
    compare_conditions,
    generations_to_target,
    preset_table,
    target_summary,
    vargha_delaney_a12,
    write_report,
)
from hexlab.study import StudySpec, run_study


def test_a12_by_hand():
    # pairs (x, y): (1,2) < (1,2) < (2,2) = (2,2) = (3,2) > (3,2) >  ->  (2 + 0.5 * 2) / 6
    assert vargha_delaney_a12([1, 2, 3], [2, 2]) == pytest.approx(0.5)
    # (3,1) > (3,3) = (4,1) > (4,3) >  ->  (3 + 0.5) / 4
    assert vargha_delaney_a12([3, 4], [1, 3]) == 0.875
    assert vargha_delaney_a12([5, 6], [1, 2]) == 1.0 and vargha_delaney_a12([1, 2], [5, 6]) == 0.0
    x, y = np.random.default_rng(0).normal(size=(2, 9))
    assert vargha_delaney_a12(x, y) + vargha_delaney_a12(y, x) == pytest.approx(1.0)
    # A12 = U / (n m) with U the Mann-Whitney statistic of x
    assert vargha_delaney_a12(x, y) == pytest.approx(stats.mannwhitneyu(x, y).statistic / 81)
    with pytest.raises(InvalidInputError, match="non-empty"):
        vargha_delaney_a12([], [1.0])


def toy_generations():
    rows = []
    curves = {"a-seed001": [10, 50, 62, 70], "a-seed002": [10, 20, 30, 40], "a-seed003": [61.06, 61.06, 62, 63],
              "b-seed001": [0, 0, 0, 0], "b-seed002": [0, 0, 0, 61.1]}
    for run_id, best in curves.items():
        for g, v in enumerate(best):
            rows.append({"run_id": run_id, "strategy": run_id[0], "seed": int(run_id[-1]), "generation": g, "best": v})
    return pd.DataFrame(rows)


def test_generations_to_target_handles_censored_runs():
    hits = generations_to_target(toy_generations(), 61.06)
    assert hits.set_index("run_id")["generation"].to_dict() == pytest.approx(
        {"a-seed001": 2.0, "a-seed002": np.nan, "a-seed003": 0.0, "b-seed001": np.nan, "b-seed002": 3.0}, nan_ok=True)
    summary = target_summary(hits).set_index("condition")
    assert summary.loc["a", "runs"] == 3 and summary.loc["a", "reached"] == 2
    assert summary.loc["a", "fraction"] == pytest.approx(2 / 3)
    assert summary.loc["a", "median_generation_if_reached"] == 1.0  # median of 2 and 0; the censored run is out
    assert summary.loc["b", "median_generation_if_reached"] == 3.0 and summary.loc["b", "budget"] == 3


def test_paired_comparison_matches_scipy():
    rng = np.random.default_rng(3)
    a, b = rng.normal(0, 1, 8), rng.normal(1, 1, 8)
    runs = pd.DataFrame({"run_id": [f"a-seed{s:03d}" for s in range(8)] + [f"b-seed{s:03d}" for s in range(8)],
                         "seed": list(range(8)) * 2, "best_fitness": np.r_[a, b]})
    row = compare_conditions(runs, "best_fitness").iloc[0]
    assert (row["a"], row["b"], row["n_pairs"]) == ("a", "b", 8)
    assert row["wilcoxon_p"] == pytest.approx(stats.wilcoxon(a, b).pvalue)
    assert row["mannwhitney_p"] == pytest.approx(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)
    assert row["a12"] == pytest.approx(vargha_delaney_a12(a, b))
    # identical samples: no Wilcoxon p (every difference is zero), A12 exactly 0.5
    same = runs.assign(best_fitness=np.r_[a, a])
    row = compare_conditions(same, "best_fitness").iloc[0]
    assert np.isnan(row["wilcoxon_p"]) and row["a12"] == 0.5 and row["effect"] == "negligible"


def test_presets_are_scored_under_every_strategy():
    table = preset_table().set_index("gait")
    assert list(table.index) == ["preset: tripod", "preset: ripple", "preset: wave"]
    assert {"distance", "target", "bounded", "paper"} <= set(table.columns)
    # ~79 mm per cycle walks 7.9 m in 100 cycles: perfect for distance, far past the 1 m target
    assert (table["distance"] > 99.99).all() and (table["target"] < -500).all()


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "s"
    spec = StudySpec.build(["distance", "paper"], [1, 2, 3], generations=5, settings={"population_size": 20})
    run_study(out, spec, workers=1)
    return out


def test_report_is_self_contained_and_has_the_statistics(study, tmp_path):
    out = write_report(study, tmp_path / "r.html", target=50.0)
    page = out.read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>")
    scripts = re.findall(r"<script[^>]*>", page)
    assert scripts and not any("src" in s for s in scripts)  # plotly.js inline, nothing fetched
    assert not re.search(r"<(link|img|iframe)[^>]+(href|src)=['\"]?https?:", page)
    assert "Plotly.newPlot" in page and page.count("plotly.js v") >= 1
    for text in ("Wilcoxon", "Mann-Whitney", "A12", "Generations to 50 %", "censored", "preset: tripod",
                 "preset: wave", "lateral drift at 100 cycles", "path curvature", "steps per cycle",
                 "heading change per cycle", "distance-seed001", "score_paper"):
        assert text in page, text


def test_report_content(study):
    content = build_report(study, target=50.0)
    assert content["order"] == ["distance", "paper"]
    comp = content["comparisons"]["score_paper"]
    assert comp[["a", "b", "n_pairs"]].values.tolist() == [["distance", "paper", 3]]
    assert 0.0 <= comp["a12"].iloc[0] <= 1.0
    assert set(content["scores"].columns) == {"gait", "distance", "paper"}
    assert content["target_summary"]["runs"].tolist() == [3, 3]
    with pytest.raises(InvalidInputError, match="target"):
        build_report(study, target=float("nan"))


def test_summary_markdown_has_a_row_per_strategy(study):
    from hexlab.report import summary_markdown

    text = summary_markdown(build_report(study, target=50.0))
    lines = text.splitlines()
    assert lines[0].startswith("| strategy | runs | final fitness (own) |")
    assert [l.split("|")[1].strip() for l in lines[2:4]] == ["distance", "paper"]
    assert all(l.count("|") == lines[0].count("|") for l in lines[:4])
