"""The Illuminate and Adapt pages, driven in-process by streamlit.testing.v1.AppTest."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("streamlit")
from streamlit.testing.v1 import AppTest  # noqa: E402

import hexlab  # noqa: E402

APP = str(Path(__file__).resolve().parents[1] / "apps" / "hexlab_app.py")


def test_illuminate_then_adapt(tmp_path, monkeypatch):
    monkeypatch.setenv("HEXLAB_RUNS_DIR", str(tmp_path / "runs"))
    at = AppTest.from_file(APP, default_timeout=300).run()
    at.switch_page("views/adapt.py").run()
    assert not at.exception and "Illuminate a map first" in at.info[0].value
    at.switch_page("views/illuminate.py").run()
    assert not at.exception, at.exception
    at.number_input(key="ill_evaluations").set_value(400)
    at.selectbox(key="ill_descriptor").set_value("duty")
    at.button(key="ill_run").click().run()
    assert not at.exception, at.exception
    ill = at.session_state["ill_map"]
    elites = ill.elites()
    got = {m.label: m.value for m in at.metric}
    assert got["Evaluations"] == "400" and got["Cells filled"] == f"{len(elites)} of 300"
    assert got["Best quality"] == f"{elites.objective.max():.2f} %"  # quality: the paper strategy's fitness
    assert at.subheader[0].value == f"Gait ranked 1 of {len(elites)}"  # the best gait is shown first
    assert any("* duty factor FR (share of the cycle on the ground): " in m.value for m in at.markdown)  # no code names
    (chart,) = [c for c in at.get("plotly_chart") if c.proto.id.endswith("-ill_figure")]
    spec = json.loads(chart.proto.spec)
    marker = spec["data"][0]["marker"]
    assert (marker["cmin"], marker["cmax"]) == (0.0, float(elites.objective.max()))  # good gaits get the colours
    assert spec["layout"]["xaxis"]["title"]["text"] == "mean duty factor, tripod FR RR ML"
    assert marker["colorbar"]["title"]["text"] == "fitness, 'paper' strategy (%)"

    # pick the worst gait by its rank, open it in the Gait page
    other = int(np.argsort(-elites.objective, kind="stable")[-1])
    at.number_input(key=f"ill_rank_{elites.best()}").set_value(len(elites)).run()
    assert at.subheader[0].value == f"Gait ranked {len(elites)} of {len(elites)}"
    at.button(key="ill_open").click().run()
    assert not at.exception, at.exception
    assert np.array_equal(at.session_state["gait"].states, elites.states[other])
    assert at.session_state["gait"].name == f"map gait ranked {len(elites)} of {len(elites)}"

    at.switch_page("views/adapt.py").run()
    at.button(key="adapt_run").click().run()  # default damage: the first compared one (leg_removed:FR)
    assert not at.exception, at.exception
    trials = at.session_state["adapt_result"]["trials"]
    assert trials[0].row == elites.best()
    got = {m.label: m.value for m in at.metric}
    assert got["Trials"] == str(len(trials))
    assert got["Recovered"] == f"{max(t.observed for t in trials):.2f} %"


def test_adapt_trials_in_mujoco(tmp_path, monkeypatch):
    """The Adapt page's MuJoCo option walks each trial in physics (hexlab.adapt with trials="physics")."""
    pytest.importorskip("mujoco")
    monkeypatch.setenv("HEXLAB_RUNS_DIR", str(tmp_path / "runs"))
    at = AppTest.from_file(APP, default_timeout=300).run()
    at.switch_page("views/illuminate.py").run()
    at.number_input(key="ill_evaluations").set_value(200)
    at.button(key="ill_run").click().run()
    at.switch_page("views/adapt.py").run()
    at.number_input(key="adapt_max").set_value(2)
    at.radio(key="adapt_where").set_value("MuJoCo (one cycle each)")
    at.button(key="adapt_run").click().run()
    assert not at.exception, at.exception
    result = at.session_state["adapt_result"]
    assert result["where"] == "MuJoCo (one cycle each)" and 1 <= len(result["trials"]) <= 2

    from hexlab.adapt import AdaptConfig, adapt_steps
    from hexlab.damage import damaged

    ill = at.session_state["ill_map"]
    again = list(adapt_steps(ill.elites(), ill.descriptor.ranges, damaged(hexlab.default_robot(), result["spec"]),
                             ill.config.quality, ill.config.quality_params, AdaptConfig(max_trials=2, trials="physics")))
    assert [t.observed for t in again] == [t.observed for t in result["trials"]]
    model = next(iter(adapt_steps(ill.elites(), ill.descriptor.ranges, damaged(hexlab.default_robot(), result["spec"]),
                                  ill.config.quality, ill.config.quality_params, AdaptConfig(max_trials=1))))
    assert model.observed != result["trials"][0].observed  # the page's trial walked in MuJoCo, not the model


def test_without_pyribs_both_pages_say_how_to_add_it(tmp_path, monkeypatch):
    import sys

    monkeypatch.setenv("HEXLAB_RUNS_DIR", str(tmp_path / "runs"))
    monkeypatch.setitem(sys.modules, "ribs", None)  # `import ribs` now fails, as in an environment without it
    at = AppTest.from_file(APP, default_timeout=120).run()
    for page, title in (("illuminate", "The Illuminate page"), ("adapt", "The Adapt page")):
        at.switch_page(f"views/{page}.py").run()
        assert not at.exception, at.exception
        assert [i.value for i in at.info] == [f"{title} needs the optional 'illumination' extra (ribs not installed): "
                                              "run `pip install -e '.[illumination]'` in the hexlab repository"]
        assert not at.button, "nothing to press that would fail"
