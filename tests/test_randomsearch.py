"""Random search, the GA's control: the same tables whatever the batch, the best under every score, reach."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

from hexlab import randomsearch as R
from hexlab.errors import InvalidInputError


def mean_gene(luts):  # a stand-in for the model: the summary is the tables themselves
    return np.asarray(luts, dtype=np.float64)


SCORES = {"mean": lambda s: s.mean(axis=(1, 2)), "first": lambda s: s[:, 0, 0] - s[:, 1, 1]}


def test_the_module_example_holds():
    assert doctest.testmod(R).failed == 0


def test_the_tables_do_not_depend_on_the_batch_size():
    whole = R.draw(np.random.default_rng(7), 250)
    rng = np.random.default_rng(7)
    parts = np.concatenate([R.draw(rng, n) for n in (1, 99, 33, 117)])
    np.testing.assert_array_equal(whole, parts)
    assert whole.dtype == np.int8 and whole.min() == 0 and whole.max() == 19
    a = R.random_search(250, 7, mean_gene, SCORES, batch_size=250)
    b = R.random_search(250, 7, mean_gene, SCORES, batch_size=17)
    for name in SCORES:
        assert (a[name].best, a[name].best_index) == (b[name].best, b[name].best_index)
        np.testing.assert_array_equal(a[name].best_states, b[name].best_states)


def test_the_best_and_the_first_to_reach_are_those_of_an_exhaustive_look():
    luts = R.draw(np.random.default_rng(3), 1000)
    found = R.random_search(1000, 3, mean_gene, SCORES, batch_size=64, reach=10.0)
    for name, score in SCORES.items():
        values = score(mean_gene(luts))
        r = found[name]
        assert r.evaluations == 1000 and r.best == values.max() and r.best_index == int(np.argmax(values))
        np.testing.assert_array_equal(r.best_states, luts[r.best_index])
        hit = np.flatnonzero(values >= 10.0)
        assert r.reached_index == (hit[0] if len(hit) else -1)
        assert r.generation_reached == (hit[0] // 100 if len(hit) else r.generation_reached)
    never = R.random_search(100, 3, mean_gene, SCORES, reach=1e9)["mean"]
    assert never.reached_index == -1 and np.isnan(never.generation_reached)


def test_the_same_seed_gives_the_same_search_and_another_seed_another():
    a, b, c = (R.random_search(300, s, mean_gene, SCORES)["mean"] for s in (1, 1, 2))
    assert a.best_index == b.best_index and a.best == b.best
    assert not np.array_equal(a.best_states, c.best_states)


@pytest.mark.parametrize("kwargs, match", [
    (dict(evaluations=0), "evaluations must be a positive integer, got 0"),
    (dict(evaluations=2.5), "evaluations must be a positive integer"),
    (dict(batch_size=True), "batch_size must be a positive integer"),
    (dict(scores={}), "at least one score"),
    (dict(scores={"bad": lambda s: np.zeros(3)}), "score 'bad' must give 10 finite values, got shape \\(3,\\)"),
    (dict(scores={"nan": lambda s: np.full(len(s), np.nan)}), "score 'nan' must give 10 finite values"),
])
def test_bad_arguments_are_named(kwargs, match):
    args = dict(evaluations=10, seed=1, summarize=mean_gene, scores=SCORES) | kwargs
    with pytest.raises(InvalidInputError, match=match):
        R.random_search(**args)
