"""The Streamlit app's page logic, driven in-process by streamlit.testing.v1.AppTest."""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("streamlit")
from streamlit.testing.v1 import AppTest  # noqa: E402

import hexlab  # noqa: E402
from hexlab.gait import gait_to_csv, gait_to_json  # noqa: E402
from hexlab.runs import read_record  # noqa: E402

APP = str(Path(__file__).resolve().parents[1] / "apps" / "hexlab_app.py")


@pytest.fixture()
def app(tmp_path, monkeypatch):
    monkeypatch.setenv("HEXLAB_RUNS_DIR", str(tmp_path / "runs"))
    at = AppTest.from_file(APP, default_timeout=60)
    at.run()
    assert not at.exception
    return at


def metrics(at):
    return {m.label: m.value for m in at.metric}


def goto(at, page):
    at.switch_page(f"views/{page}.py").run()
    assert not at.exception, at.exception
    return at


# ------------------------------------------------------------------ Pose


def viewer_args(at):
    """The Pose page's persistent 3-D viewer (apps/viewer_component.py): its JSON args."""
    (element,) = at.get("component_instance")
    assert element.proto.component_name.endswith("hexlab_viewer")
    return json.loads(element.proto.json_args)


def test_pose_slider_updates_readouts(app):
    assert len([s for s in app.slider if s.key.startswith("pose_")]) == 18
    assert metrics(app)["Height"] == "110.4 mm" and metrics(app)["Stable"] == "yes"
    view = viewer_args(app)
    assert view["scene"]["commands"] and view["pose"]["scene"] == view["scene"]["id"], "the 3-D viewer is embedded"
    app.slider(key="pose_FR_hip").set_value(-27.0).run()
    moved = viewer_args(app)
    assert moved["scene"]["id"] == view["scene"]["id"], "the viewer keeps its scene; only the pose changes"
    assert moved["pose"]["matrices"] != view["pose"]["matrices"]
    m = metrics(app)
    assert float(m["Tilt φ"].rstrip("°")) == pytest.approx(6.6, abs=0.1)
    assert float(m["Height"].split()[0]) == pytest.approx(140.5, abs=0.1)


def test_pose_reset_preset_and_state_survives_page_switch(app):
    app.slider(key="pose_MR_knee").set_value(-27.0).run()
    goto(app, "gait")
    goto(app, "pose")
    assert app.slider(key="pose_MR_knee").value == -27.0
    app.button(key="pose_reset").click().run()
    assert all(s.value == 0.0 for s in app.slider if s.key.startswith("pose_"))
    app.selectbox(key="pose_preset").set_value("tripod gait, position 2").run()  # applied when chosen: one click
    angles = hexlab.default_robot().states_to_angles(hexlab.load_preset("tripod").states[:, 1]).reshape(6, 3)
    assert app.slider(key="pose_FR_pelvis").value == angles[0, 0]
    assert app.slider(key="pose_FR_hip").value == angles[0, 1]


# ------------------------------------------------------------------ Gait


def test_gait_page_simulates_and_scores_every_registered_strategy(app):
    from hexlab.fitness import FitnessResult, STRATEGIES, register_strategy

    @register_strategy("app_test_forward")
    def forward(summary, *, scale_mm=10.0):
        """Forward progress per cycle (a user strategy registered at run time)."""
        return FitnessResult(total=summary.dy_mm / scale_mm, components={"dy_mm": summary.dy_mm})

    try:
        goto(app, "gait")
        m = metrics(app)
        assert m["Feet lifted per cycle α"] == "6" and m["Turn per cycle"] == "+0.00°"
        assert m["Stance-foot slide"] == "389 mm"  # the tripod, docs/model.md
        scores = [d for d in app.dataframe if "fitness" in d.value.index][0].value
        assert set(STRATEGIES) == set(scores.columns)
        assert scores.loc["fitness", "app_test_forward"] == "7.9 %"
        # Labels and units from hexlab.fitness, no internal names or empty cells; negative scores explained.
        assert "Target F (eq. 17)" in scores.index and "stop_cycle" not in scores.index
        assert scores.loc["distance to the target", "target"].endswith(" mm") and not scores.isna().any().any()
        assert scores.loc["Target F (eq. 17)", "distance"] == "—"
        assert float(scores.loc["fitness", "target"].split()[0]) < 0
        why = [m.value for m in app.markdown if m.value.startswith("**target**")]
        assert why and "Why below zero" in why[0] and "walked past it" in why[0], why
        assert app.get("plotly_chart"), "path and motion figures"
        goto(app, "evolve")
        assert "app_test_forward" in app.selectbox(key="evo_strategy").options
    finally:
        hexlab.fitness._REGISTRY.pop("app_test_forward", None)  # keep the registry as other tests expect it


def test_gait_upload_good_files_and_reject_bad_ones(app):
    goto(app, "gait")
    wave = hexlab.load_preset("wave")
    app.file_uploader[0].upload("mine.json", gait_to_json(wave).encode(), "application/json").run()
    assert not app.error and any("Loaded mine.json" in s.value for s in app.success)
    assert np.array_equal(app.session_state["gait"].states, wave.states)

    bad = "\n".join(gait_to_csv(hexlab.load_preset("tripod")).splitlines()[:-1])  # 17 servo rows
    app.file_uploader[0].upload("broken.csv", bad.encode(), "text/csv").run()
    assert any("expected 18 rows" in e.value and "unchanged" in e.value for e in app.error)
    assert np.array_equal(app.session_state["gait"].states, wave.states)

    out_of_range = "\n".join(line if not line.startswith("FR_hip") else "FR_hip,25,10,10,10,10,10,10,10,10"
                             for line in gait_to_csv(wave).splitlines())
    app.file_uploader[0].upload("range.csv", out_of_range.encode(), "text/csv").run()
    assert any("outside 0..19" in e.value for e in app.error)
    assert np.array_equal(app.session_state["gait"].states, wave.states)


def test_gait_set_entry_mirror_preset_and_download(app):
    goto(app, "gait")
    app.selectbox(key="entry_servo").set_value("FR_hip")
    app.number_input(key="entry_position").set_value(3)
    app.slider(key="entry_state").set_value(4)
    app.button(key="entry_set").click().run()
    states = app.session_state["gait"].states
    assert states[1, 2] == 4
    assert hexlab.parse_gait(gait_to_csv(app.session_state["gait"]), fmt="csv") == app.session_state["gait"]
    app.selectbox(key="gait_preset").set_value("wave").run()
    app.button(key="gait_load_preset").click().run()
    assert app.session_state["gait"] == hexlab.load_preset("wave")
    app.button(key="gait_mirror").click().run()
    assert app.session_state["gait"] == hexlab.load_preset("wave").mirrored()


# ------------------------------------------------------------------ Evolve


def test_evolve_tiny_run_saves_a_record_and_opens_in_gait_page(app, tmp_path):
    goto(app, "evolve")
    app.selectbox(key="evo_strategy").set_value("bounded")
    app.number_input(key="evo_seed").set_value(3)
    app.number_input(key="evo_population").set_value(10)
    app.number_input(key="evo_generations").set_value(8)
    app.button(key="evo_start").click().run()
    assert not app.exception
    m = metrics(app)
    assert m["Generations"] == "8"
    job = app.session_state["evolve_job"]
    assert job.done and job.status == "generations"
    manifest = read_record(job.folder)
    assert manifest["status"] == "finished" and manifest["strategy"]["name"] == "bounded" and manifest["seed"] == 3
    assert job.folder.parent == tmp_path / "runs"
    names = zipfile.ZipFile(io.BytesIO(__import__("common").zip_folder(job.folder))).namelist()
    assert any(n.endswith("manifest.json") for n in names) and any(n.endswith("generations.jsonl") for n in names)

    app.button(key="evo_open").click().run()
    assert np.array_equal(app.session_state["gait"].states, job.state.best_lut)
    assert any("best" in h.value for h in app.subheader)
    # The run is listed as a saved run on the Gait page.
    assert any(job.folder.name in label for label in app.selectbox(key="gait_run").options)


def test_evolve_transfer_options_are_recorded_in_the_run(app):
    goto(app, "evolve")
    app.selectbox(key="evo_transfer").set_value("envelope of noise (Jakobi 1997)").run()
    app.number_input(key="evo_models").set_value(3)
    app.selectbox(key="evo_aggregate").set_value("worst")
    app.number_input(key="evo_population").set_value(10)
    app.number_input(key="evo_generations").set_value(3)
    app.button(key="evo_start").click().run()
    assert not app.exception
    job = app.session_state["evolve_job"]
    manifest = read_record(job.folder)
    assert manifest["transfer"]["method"] == "envelope" and manifest["transfer"]["models"] == 3
    assert manifest["transfer"]["aggregate"] == "worst" and "--transfer envelope" in job.reproduce
    app.selectbox(key="evo_transfer").set_value("MuJoCo in the loop").run()
    app.number_input(key="evo_population").set_value(100)
    app.number_input(key="evo_generations").set_value(10)
    app.button(key="evo_start").click().run()  # 1,100 MuJoCo walks: refused in one line, nothing started
    assert any("over its budget of 200" in e.value for e in app.error) and not app.exception


def test_evolve_stop_keeps_the_finished_generations(app):
    import common

    goto(app, "evolve")
    job = common.start_job("paper", 1, 10, 400)
    common.advance(job, 0.0)
    common.advance(job, 0.0)
    common.stop_job(job)  # what the Stop button calls (AppTest cannot click it mid-run)
    app.session_state["evolve_job"] = job
    app.run()
    assert job.stopped and job.done and 0 < job.generation < 400
    assert read_record(job.folder)["status"] == "stopped"
    assert any("stopped" in c.value for c in app.caption)


def test_sessions_do_not_share_state(app, tmp_path, monkeypatch):
    goto(app, "evolve")
    app.number_input(key="evo_population").set_value(6)
    app.number_input(key="evo_generations").set_value(2)
    app.button(key="evo_start").click().run()
    other = AppTest.from_file(APP, default_timeout=60).run()
    goto(other, "evolve")
    assert "evolve_job" not in other.session_state and not other.metric


# ------------------------------------------------------------------ Compare


def test_compare_runs_strategies_side_by_side_and_loads_saved_runs(app):
    goto(app, "compare")
    app.multiselect(key="cmp_strategies").set_value(["distance", "paper"])
    app.text_input(key="cmp_seeds").set_value("1, 2")
    app.number_input(key="cmp_population").set_value(8)
    app.number_input(key="cmp_generations").set_value(4)
    app.button(key="cmp_run").click().run()
    assert not app.exception
    table = [d for d in app.dataframe if "strategy" in d.value.columns][0].value
    assert list(table.index) == ["distance s1", "distance s2", "paper s1", "paper s2"]
    for column in ("direction of travel vs ahead (°)", "heading change (°/cycle)",
                   "lateral drift after 100 cycles (mm)", "feet lifted per cycle α", "height std (mm)",
                   "stance-foot slide (mm/cycle)"):
        assert np.isfinite(table[column].astype(float)).all()
    assert len(app.get("plotly_chart")) == 2

    saved = app.multiselect(key="cmp_loaded").options
    assert len(saved) == 4
    app.button(key="cmp_clear").click().run()
    app.multiselect(key="cmp_loaded").set_value(saved[:1]).run()
    table = [d for d in app.dataframe if "strategy" in d.value.columns][0].value
    assert len(table) == 1


def test_compare_rejects_bad_seeds(app):
    goto(app, "compare")
    app.text_input(key="cmp_seeds").set_value("1, x")
    app.button(key="cmp_run").click().run()
    assert any("seeds must be" in e.value for e in app.error)


# ------------------------------------------------------------------ Gait: to the robot and to physics


@pytest.fixture()
def downloads(monkeypatch):
    """url -> data of every file the app hands to Streamlit's media manager (download buttons)."""
    from streamlit.runtime.media_file_manager import MediaFileManager

    files = {}
    add = MediaFileManager.add

    def recording_add(self, path_or_data, mimetype, coordinates, file_name=None, is_for_static_download=False):
        url = add(self, path_or_data, mimetype, coordinates, file_name, is_for_static_download)
        files[url] = path_or_data
        return url

    monkeypatch.setattr(MediaFileManager, "add", recording_add)
    return files


def download_text(at, files, key):
    (button,) = [b for b in at.get("download_button") if b.proto.id.endswith(f"-{key}")]
    data = files[button.proto.url]
    return data.decode("ascii") if isinstance(data, bytes) else data


def test_gait_ssc32_download_parses_back_to_the_gait(app, downloads):
    from hexlab.ssc32 import commands_to_states, parse_ssc32

    robot = hexlab.default_robot()
    goto(app, "gait")
    tripod = hexlab.load_preset("tripod")
    text = download_text(app, downloads, "gait_ssc32")
    moves = parse_ssc32(text)
    assert len(moves) == 2 + 9 and {t for _, t in moves} == {500}  # neutral, position 1, one cycle
    assert all(set(pulses) == set(robot.ssc32.channels) for pulses, _ in moves)
    states = commands_to_states(robot, text)
    assert (states[0] == robot.zero_state).all()
    np.testing.assert_array_equal(states[1:10].T, tripod.states)
    np.testing.assert_array_equal(states[10], tripod.states[:, 0])

    app.radio(key="ssc_per").set_value("increment").run()
    app.number_input(key="ssc_ms_increment").set_value(80)
    app.number_input(key="ssc_cycles").set_value(2).run()
    text = download_text(app, downloads, "gait_ssc32")
    assert {t for _, t in parse_ssc32(text)} == {80}
    np.testing.assert_array_equal(commands_to_states(robot, text),
                                  hexlab.simulate(robot, tripod, cycles=2).trajectory.states)

    app.selectbox(key="gait_preset").set_value("wave").run()
    app.button(key="gait_load_preset").click().run()
    app.radio(key="ssc_per").set_value("static position").run()
    np.testing.assert_array_equal(commands_to_states(robot, download_text(app, downloads, "gait_ssc32"))[1:10].T,
                                  hexlab.load_preset("wave").states)


def test_gait_physics_cross_check_overlays_model_and_mujoco(app):
    pytest.importorskip("mujoco")
    goto(app, "gait")
    assert not [c for c in app.get("plotly_chart") if c.proto.id.endswith("-physics_fig")]
    app.number_input(key="phys_cycles").set_value(1)
    views = len(app.get("iframe"))
    app.button(key="phys_run").click().run()
    assert not app.exception
    (chart,) = [c for c in app.get("plotly_chart") if c.proto.id.endswith("-physics_fig")]
    spec = json.loads(chart.proto.spec)
    assert {t.get("name") for t in spec["data"]} >= {"kinematic model", "MuJoCo"}
    m = metrics(app)
    assert m["Fell in MuJoCo"] == "no" and 0.5 < float(m["MuJoCo / model distance"]) < 1.0
    assert float(m["Directions apart"].rstrip("°")) < 20
    assert len(app.get("iframe")) == views + 1  # and MuJoCo's walk in 3-D
    numbers = [d for d in app.dataframe if "MuJoCo" in d.value.columns][0].value
    assert numbers.loc["forward dy (mm)", "kinematic model"] == pytest.approx(236.3 / 3, abs=0.2)
    # Another gait: the old cross-check is no longer shown as if it were this gait's.
    app.selectbox(key="gait_preset").set_value("wave").run()
    app.button(key="gait_load_preset").click().run()
    assert not [c for c in app.get("plotly_chart") if c.proto.id.endswith("-physics_fig")]


def test_gait_physics_without_mujoco_says_how_to_install(app, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` now fails
    goto(app, "gait")
    assert not app.error
    assert any("`pip install -e '.[physics]'` in the hexlab repository" in i.value for i in app.info)
    assert not [b for b in app.button if b.key == "phys_run"]


def test_readings_control_rescores_the_gait_and_reaches_evolve_records(app):
    goto(app, "gait")
    # The score table: rows are labelled numbers, columns strategies ("-415.7 %": rounded to 0.1).
    paper = lambda: float([d for d in app.dataframe if "fitness" in d.value.index][0].value  # noqa: E731
                          .loc["fitness", "paper"].split()[0])
    assert paper() == pytest.approx(-415.75, abs=0.06)  # tripod, 7.9 m past a 1 m target
    app.number_input(key="reading_target_mm").set_value(10000.0).run()
    assert not app.exception
    assert paper() == pytest.approx(84.04, abs=0.06)
    goto(app, "evolve")  # the choice persists across pages and is recorded by new runs
    app.selectbox(key="reading_gene_order").set_value("position").run()
    app.number_input(key="evo_population").set_value(6)
    app.number_input(key="evo_generations").set_value(2)
    app.button(key="evo_start").click().run()
    manifest = json.loads((app.session_state["evolve_job"].folder / "manifest.json").read_text())
    assert manifest["readings"]["target_mm"] == 10000.0 and manifest["readings"]["gene_order"] == "position"
    app.button(key="readings_reset").click().run()
    assert app.number_input(key="reading_target_mm").value == 1000.0
    assert app.selectbox(key="reading_gene_order").value == "servo"


# ------------------------------------------------------------------ bad neighbours


def test_corrupt_records_in_the_runs_folder_are_skipped_with_a_notice(app, tmp_path):
    """A manifest with best_fitness null, an edited checkpoint, junk: every page still works for everyone."""
    from hexlab.evolution import GAConfig
    from hexlab.runs import Run

    runs = tmp_path / "runs"
    good = runs / "good"
    Run.create(good, config=GAConfig(population_size=6, generations=2), seed=1).execute()
    (runs / "v1-null").mkdir()
    (runs / "v1-null" / "manifest.json").write_text(json.dumps({
        "format": "hexlab-run", "version": 1, "config": {"population_size": 6}, "seed": 1,
        "strategy": {"name": "paper", "params": {}}, "robot": {"file": None, "geometry": {}},
        "generation": 3, "best_fitness": None, "best_generation": 1}))
    edited = runs / "edited"
    Run.create(edited, config=GAConfig(population_size=6, generations=2), seed=2).execute()
    checkpoint = edited / "checkpoint.json"
    checkpoint.write_text(checkpoint.read_text().replace('"generation":2', '"generation":-5'))
    (runs / "junk").mkdir()
    (runs / "junk" / "manifest.json").write_bytes(b"\x00\xff" * 100)
    for page in ("gait", "compare"):
        goto(app, page)
        assert any("Skipped" in c.value and "unreadable run record" in c.value for c in app.caption), page
    goto(app, "gait")
    assert [o for o in app.selectbox(key="gait_run").options if o.startswith("good")]
    assert not [o for o in app.selectbox(key="gait_run").options if o.startswith(("v1-null", "edited"))]


def test_smallest_population_the_widget_allows_works(app):
    goto(app, "evolve")
    app.number_input(key="evo_population").set_value(app.number_input(key="evo_population").min)
    app.number_input(key="evo_generations").set_value(2)
    app.button(key="evo_start").click().run()
    assert not app.exception
    assert app.session_state["evolve_job"].done


def test_compare_caps_the_number_of_runs(app, tmp_path):
    goto(app, "compare")
    app.text_input(key="cmp_seeds").set_value(",".join(str(i) for i in range(100)))
    app.button(key="cmp_run").click().run()
    assert any("at most 24 runs" in e.value for e in app.error)
    assert not (tmp_path / "runs").exists() or not list((tmp_path / "runs").iterdir())


# ------------------------------------------------------------------ Compare's run folders, every error one line

HOSTILE = Path(__file__).resolve().parent / "hostile"


def compare_folders(tmp_path) -> list[Path]:
    root = tmp_path / "runs" / "compare"
    return sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []


def run_comparison(app, seeds: str, strategies=("distance", "paper")):
    app.multiselect(key="cmp_strategies").set_value(list(strategies))
    app.text_input(key="cmp_seeds").set_value(seeds)
    app.number_input(key="cmp_population").set_value(8)
    app.number_input(key="cmp_generations").set_value(4)
    app.button(key="cmp_run").click().run()
    assert not app.exception and not app.error, [e.value for e in app.error]
    return [d for d in app.dataframe if "strategy" in d.value.columns][0].value


def test_compare_reuses_its_run_folders_and_keeps_them_bounded(app, tmp_path, monkeypatch):
    import common  # the app's module, as the pages imported it

    goto(app, "compare")
    first = run_comparison(app, "1, 2")
    folders = compare_folders(tmp_path)
    assert len(folders) == 4 and [p.name for p in (tmp_path / "runs").iterdir()] == ["compare"]
    second = run_comparison(app, "1, 2")  # the same comparison again: the same four folders, reopened
    assert compare_folders(tmp_path) == folders
    assert all(len(json.loads((f / "manifest.json").read_text())["sessions"]) == 2 for f in folders)
    assert second.equals(first)
    monkeypatch.setattr(common, "MAX_COMPARE_FOLDERS", 6)
    counts = []
    for seeds in ("3, 4", "5, 6", "7, 8"):  # new seeds: new folders, the least recently used go
        run_comparison(app, seeds)
        counts.append(len(compare_folders(tmp_path)))
        assert {job.folder for job in app.session_state["compare_jobs"]} <= set(compare_folders(tmp_path))
    assert counts == [6, 6, 6]
    monkeypatch.setattr(common, "MAX_COMPARE_BYTES", 1)  # the disk cap: only the runs on show stay
    run_comparison(app, "9")
    assert len(compare_folders(tmp_path)) == 2


def assert_one_readable_line(app, tmp_path):
    assert not app.exception, app.exception
    for element in [*app.error, *app.warning, *app.info]:
        text = element.value
        assert "\n" not in text and "Traceback" not in text, text
        assert str(tmp_path) not in text and str(HOSTILE.parent.parent) not in text, text


def test_hostile_uploads_are_one_readable_line_on_every_page(app, tmp_path):
    goto(app, "gait")
    extra = {"gait_field_200k.csv": b"servo,p1\nFR_hip," + b"1" * 200_000, "gait_nested.json": b"[" * 200_000,
             "gait_empty.csv": b"", "gait_junk.json": bytes(range(256)) * 4}
    for path in sorted(HOSTILE.glob("gait_*")):
        extra[path.name] = path.read_bytes()
    for name, data in extra.items():
        app.file_uploader[0].upload(name, data, "text/plain").run()
        assert_one_readable_line(app, tmp_path)
        assert app.error or any(f"Loaded {name}" in s.value for s in app.success), name
    goto(app, "robot")
    robots = {"robot_empty.toml": b"", "robot_big.toml": b"# " + b"x" * 100_000 + b"\n",
              "robot_junk.toml": bytes(range(256))}
    for path in sorted(HOSTILE.glob("robot_*")):
        robots[path.name] = path.read_bytes()
    loaded = []
    for name, data in robots.items():
        app.file_uploader(key="robot_upload").upload(name, data, "application/toml").run()
        assert_one_readable_line(app, tmp_path)
        if any(f"Loaded {name}" in s.value for s in app.success):
            loaded.append(name)
        else:
            assert app.error, name
    assert loaded == ["robot_bom.toml", "robot_crlf.toml"]  # as the command line reads them


def test_unwritable_runs_folder_is_one_line_on_evolve_and_compare(app, tmp_path, monkeypatch):
    (tmp_path / "a-file").write_text("not a folder")
    monkeypatch.setenv("HEXLAB_RUNS_DIR", str(tmp_path / "a-file"))
    goto(app, "evolve")
    app.number_input(key="evo_population").set_value(8)
    app.number_input(key="evo_generations").set_value(3)
    app.button(key="evo_start").click().run()
    assert_one_readable_line(app, tmp_path)
    assert any(e.value.startswith("Not started:") and "a-file" in e.value for e in app.error)
    goto(app, "compare")
    app.text_input(key="cmp_seeds").set_value("1")
    app.button(key="cmp_run").click().run()
    assert_one_readable_line(app, tmp_path)
    assert any("not started" in e.value for e in app.error)


def test_disk_full_during_an_evolution_is_one_line_and_keeps_the_last_save(app, small_tmpfs, monkeypatch):
    """A real full disk (a 256 kB tmpfs): the manifest fits, the evolution's saves do not."""
    from hexlab.runs import Run

    monkeypatch.setenv("HEXLAB_RUNS_DIR", str(small_tmpfs / "runs"))
    goto(app, "evolve")
    app.number_input(key="evo_population").set_value(200)
    app.number_input(key="evo_generations").set_value(60)
    free = os.statvfs(small_tmpfs).f_bavail * os.statvfs(small_tmpfs).f_frsize
    (small_tmpfs / "filler").write_bytes(b"x" * max(free - 60_000, 0))  # room for the manifest, not 2 checkpoints
    app.button(key="evo_start").click().run()
    assert_one_readable_line(app, small_tmpfs)
    assert any("The run stopped" in e.value and "No space left on device" in e.value for e in app.error)
    job = app.session_state["evolve_job"]
    assert job.done and job.error
    (small_tmpfs / "filler").unlink()
    Run.open(job.folder).close()  # the failed run left its folder unlocked and readable


def test_a_reload_keeps_the_gait_and_the_robot(tmp_path, monkeypatch):
    """The session's gait and robot are in the page's address; a new session (a reload) with it gets them back."""
    from hexlab.robot import robot_from_dict

    monkeypatch.setenv("HEXLAB_RUNS_DIR", str(tmp_path / "runs"))
    first = AppTest.from_file(APP, default_timeout=60).run()
    goto(first, "gait")
    first.number_input(key="random_seed").set_value(7).run()
    first.button(key="gait_random").click().run()
    mine = robot_from_dict({**hexlab.default_robot().to_dict(), "name": "longer", "leg": {
        **hexlab.default_robot().to_dict()["leg"], "femur_mm": 70.0}})
    first.session_state["robot"] = mine  # as the Robot page's "Use this robot" sets it
    first.run()
    address = {k: first.query_params[k] for k in first.query_params}
    assert set(address) == {"gait", "gait_name", "robot"} and len(address["gait"]) == 162

    again = AppTest.from_file(APP, default_timeout=60)
    for key, value in address.items():
        again.query_params[key] = value
    again.run()
    goto(again, "gait")
    assert not again.warning
    assert np.array_equal(again.session_state["gait"].states, first.session_state["gait"].states)
    assert again.session_state["gait"].name == "random s7"
    assert again.session_state["robot"].to_dict() == mine.to_dict()

    broken = AppTest.from_file(APP, default_timeout=60)
    broken.query_params["gait"] = address["gait"][:-1] + "~"  # not a state
    broken.query_params["robot"] = address["robot"][:40]  # cut short
    broken.run()
    warnings = sorted(w.value for w in broken.warning)
    assert warnings[0].startswith("The gait in the page's address was not used: the address's gait must be 162")
    assert warnings[1].startswith("The robot in the page's address was not used: ")
    assert "robot" not in broken.session_state and "gait" not in broken.session_state
