"""Fitness strategies: contract over every registered strategy, golden worked examples."""

from __future__ import annotations

import numpy as np
import pytest

from hexlab import fitness
from hexlab.errors import InvalidInputError
from hexlab.fitness import FitnessResult, get_strategy, register_strategy, strategy_names
from hexlab.summary import CycleSummary


def make_summary(**overrides) -> CycleSummary:
    """One gait by default: straight ahead at 10 mm/cycle, 6 steps, level."""
    base = dict(
        dx_mm=0.0, dy_mm=10.0, heading_change_deg=0.0, height_mean_mm=110.0,
        height_std_mm=0.0, slide_mm=0.0, steps=6.0, increments=40.0, unstable_fraction=0.0,
    )
    base.update(overrides)
    arrays = {k: np.atleast_1d(np.asarray(v, dtype=np.float64)) for k, v in base.items()}
    batch = max(len(v) for v in arrays.values())
    arrays = {k: np.broadcast_to(v, (batch,)).copy() for k, v in arrays.items()}
    arrays["rho_mm"] = np.hypot(arrays["dx_mm"], arrays["dy_mm"])
    arrays["direction_deg"] = np.where(
        arrays["rho_mm"] > 0, np.degrees(np.arctan2(-arrays["dx_mm"], arrays["dy_mm"])), 0.0
    )
    return CycleSummary(**arrays)


def random_summary(batch: int = 64, seed: int = 0) -> CycleSummary:
    rng = np.random.default_rng(seed)
    return make_summary(
        dx_mm=rng.normal(0, 10, batch), dy_mm=rng.normal(0, 10, batch),
        heading_change_deg=rng.uniform(-20, 20, batch), height_std_mm=rng.uniform(0, 30, batch),
        steps=rng.integers(0, 40, batch).astype(float), unstable_fraction=rng.uniform(0, 1, batch),
    )


# ---------------------------------------------------------------- contract


@pytest.mark.parametrize("name", strategy_names())
def test_contract(name):
    s = random_summary()
    strat = get_strategy(name)
    result = strat(s)
    assert isinstance(result, FitnessResult)
    assert result.total.shape == (64,) and result.total.dtype == np.float64
    assert np.all(np.isfinite(result.total))
    assert np.all(result.total <= 100.0 + 1e-9)
    assert result.components, "every strategy reports its components"
    for key, comp in result.components.items():
        assert comp.shape == (64,), key
    assert {"x_mm", "y_mm", "stop_cycle"} <= set(result.components)
    np.testing.assert_array_equal(strat(s).total, result.total)  # deterministic
    # batch-first: scoring one gait equals the matching row of the batch
    np.testing.assert_allclose(strat(s[5]).total, result.total[5:6])
    assert strat.description


@pytest.mark.parametrize("name", strategy_names())
def test_contract_unknown_parameter_lists_valid(name):
    strat = get_strategy(name)
    with pytest.raises(InvalidInputError, match="valid parameters") as info:
        strat(make_summary(), no_such_param=1)
    for key in strat.defaults:
        assert key in str(info.value)


@pytest.mark.parametrize("name", strategy_names())
def test_contract_perfect_gait_scores_100(name):
    # exactly on (0, 1000) after 100 cycles, 6 steps, no height deviation
    assert get_strategy(name)(make_summary()).total[0] == pytest.approx(100.0)


@pytest.mark.parametrize("name", strategy_names())
def test_a_bound_strategy_scores_as_a_call(name):
    strat, s = get_strategy(name), random_summary(seed=4)
    params = {"cycles": 50}
    a, b = strat(s, **params), strat.bind(params)(s)
    assert a.total.tobytes() == b.total.tobytes()
    assert {k: v.tobytes() for k, v in a.components.items()} == {k: v.tobytes() for k, v in b.components.items()}
    with pytest.raises(InvalidInputError, match="valid parameters"):
        strat.bind({"no_such_param": 1})  # checked when bound
    with pytest.raises(InvalidInputError, match="summary.slide_mm contains non-finite"):
        strat.bind()(make_summary(slide_mm=np.inf))  # the summary is checked every call


def test_the_summary_check_names_the_first_bad_field():
    with pytest.raises(InvalidInputError, match=r"summary.steps must have shape \(1,\), got \(2,\)"):
        get_strategy("paper")(CycleSummary(**{**make_summary().__dict__, "steps": np.array([6.0, 6.0])}))
    with pytest.raises(InvalidInputError, match="summary.dy_mm contains non-finite"):
        get_strategy("paper")(make_summary(dy_mm=-np.inf, height_std_mm=np.nan))


def test_unknown_strategy_lists_names():
    with pytest.raises(InvalidInputError, match="valid strategies: distance, target, bounded, paper"):
        get_strategy("fastest")


def test_bad_parameter_values():
    with pytest.raises(InvalidInputError, match="'cycles'"):
        get_strategy("target")(make_summary(), cycles=2.5)
    with pytest.raises(InvalidInputError, match="'target_mm'"):
        get_strategy("target")(make_summary(), target_mm=0.0)
    with pytest.raises(InvalidInputError, match="'boundary_mm'"):
        get_strategy("bounded")(make_summary(), boundary_mm="wide")
    with pytest.raises(InvalidInputError, match="height_std_mm"):
        get_strategy("paper")(make_summary(height_std_mm=np.nan))


# ---------------------------------------------------------------- golden cases


def test_target_half_way():
    r = get_strategy("target")(make_summary(dy_mm=5.0))
    assert r.total[0] == pytest.approx(50.0)
    assert r.components["y_mm"][0] == pytest.approx(500.0)


def test_target_not_clamped_below_zero():
    # 30 mm/cycle -> 3000 mm, 2000 mm beyond the target: 100 (1 - 2) = -100
    assert get_strategy("target")(make_summary(dy_mm=30.0)).total[0] == pytest.approx(-100.0)


def test_target_distance_configurable():
    r = get_strategy("target")(make_summary(dy_mm=5.0), target_mm=500.0)
    assert r.total[0] == pytest.approx(100.0)
    r = get_strategy("target")(make_summary(dy_mm=5.0), cycles=50)
    assert r.total[0] == pytest.approx(25.0)


def test_bounded_stops_at_first_cycle_outside():
    # 7 mm right, 10 mm forward per cycle: |x| = 7n > 300 first at n = 43 cycles
    r = get_strategy("bounded")(make_summary(dx_mm=7.0, dy_mm=10.0))
    assert r.components["stop_cycle"][0] == 43
    assert r.components["x_mm"][0] == pytest.approx(301.0)
    assert r.components["y_mm"][0] == pytest.approx(430.0)
    assert r.total[0] == pytest.approx(100 - np.hypot(301.0, 570.0) / 10)
    # target (unbounded) scores the same gait at cycle 100: (700, 1000)
    assert get_strategy("target")(make_summary(dx_mm=7.0, dy_mm=10.0)).total[0] == pytest.approx(30.0)
    # inside the boundary the whole way: scored at 100
    inside = get_strategy("bounded")(make_summary(dx_mm=2.0, dy_mm=10.0))
    assert inside.components["stop_cycle"][0] == 100


def test_the_corridor_reading_scores_the_whole_walk_or_stops_where_it_leaves():
    from hexlab.fitness import corridor_exit
    from hexlab.summary import extrapolate_path

    both = make_summary(dx_mm=np.array([7.0, 2.0]), dy_mm=np.array([10.0, 10.0]))
    assert corridor_exit(extrapolate_path(both, 100)).tolist() == [43, 0]  # 7n > 300 first at n = 43; never
    assert corridor_exit(extrapolate_path(both, 100), boundary_mm=100.0).tolist() == [15, 51]
    whole = get_strategy("bounded")(both, corridor="whole")
    np.testing.assert_array_equal(whole.total, get_strategy("target")(both).total)  # the corridor scores nothing
    assert whole.components["stop_cycle"].tolist() == [100, 100]
    stop = get_strategy("paper")(both)
    assert stop.components["stop_cycle"].tolist() == [43, 100]
    walked = get_strategy("paper")(both, corridor="whole")
    assert walked.components["target_f"][0] == pytest.approx(30.0) and walked.total[1] == stop.total[1]
    with pytest.raises(InvalidInputError, match="reading 'corridor' must be one of stop, whole, got 'end'"):
        get_strategy("paper")(both, corridor="end")


def test_paper_worked_example_from_docs():
    # docs/fitness.md: 1 mm right and 8 mm forward per cycle, 10 steps, height std 5 mm
    r = get_strategy("paper")(make_summary(dx_mm=1.0, dy_mm=8.0, steps=10.0, height_std_mm=5.0))
    c = r.components
    assert c["stop_cycle"][0] == 100
    assert c["target_f"][0] == pytest.approx(100 - np.hypot(100.0, 200.0) / 10)  # 77.639...
    assert c["efficiency"][0] == pytest.approx(30.0)
    assert c["stability"][0] == pytest.approx(46.0)
    assert r.total[0] == pytest.approx(0.75 * 77.63932022500211 + 0.25 * 76.0)
    assert r.total[0] == pytest.approx(77.22949016875158)


def test_paper_minimum_of_six_steps():
    few = get_strategy("paper")(make_summary(steps=[0.0, 3.0, 6.0, 7.0]))
    np.testing.assert_allclose(few.components["efficiency"], [50, 50, 50, 45])
    np.testing.assert_allclose(few.total, [100, 100, 100, 98.75])


def test_paper_beta_in_cm_and_no_clamps():
    r = get_strategy("paper")(make_summary(height_std_mm=[10.0, 100.0], steps=[6.0, 30.0]))
    np.testing.assert_allclose(r.components["beta"], [1.0, 10.0])
    np.testing.assert_allclose(r.components["stability"], [42.0, -30.0])
    np.testing.assert_allclose(r.components["efficiency"], [50.0, -70.0])


def test_paper_weights_configurable():
    r = get_strategy("paper")(make_summary(dy_mm=5.0), target_weight=1.0, secondary_weight=0.0)
    assert r.total[0] == pytest.approx(50.0)


def test_distance_ignores_direction_rewards_straight_heading():
    diag = get_strategy("distance")(make_summary(dx_mm=[10.0, -10.0, 3.0], dy_mm=[10.0, 0.0, 4.0]))
    np.testing.assert_allclose(diag.total, [100.0, 100.0, 50.0])  # 3-4-5: 500 mm of 1000
    turning = get_strategy("distance")(make_summary(dy_mm=20.0, heading_change_deg=0.5))
    assert turning.components["heading_penalty"][0] == pytest.approx(5.0)
    assert turning.total[0] == pytest.approx(95.0)  # still > 1000 mm away after the curl


# ---------------------------------------------------------------- registry


def test_registered_strategy_is_usable_and_validated():
    @register_strategy("test_forward", replace=True)
    def forward(summary, *, scale_mm=10.0):
        """Forward progress per cycle, scaled."""
        return FitnessResult(total=summary.dy_mm / scale_mm, components={"dy_mm": summary.dy_mm})

    try:
        assert "test_forward" in strategy_names()
        assert get_strategy("test_forward")(make_summary(), scale_mm=5.0).total[0] == pytest.approx(2.0)
        with pytest.raises(InvalidInputError, match="scale_mm"):
            get_strategy("test_forward")(make_summary(), scale=5.0)
        with pytest.raises(InvalidInputError, match="already registered"):
            register_strategy("test_forward")(forward)
    finally:
        fitness._REGISTRY.pop("test_forward", None)


def test_register_rejects_bad_signatures():
    with pytest.raises(InvalidInputError, match="keyword-only"):
        register_strategy("bad")(lambda summary, scale: None)
    assert "bad" not in strategy_names()


def test_registry_is_read_only():
    with pytest.raises(TypeError):
        fitness.STRATEGIES["x"] = None  # type: ignore[index]
