"""Maps as safe as runs: one writer, a hashed manifest and a checkpoint bound to the archive, re-scoring,
the map's own robot in adapt, and a restart from the seed before the first checkpoint (issue 28, findings 6-9)."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("ribs")

from hexlab.cli import main  # noqa: E402
from hexlab.errors import HexlabError, RunRecordError  # noqa: E402
from hexlab.illumination import IlluminationConfig  # noqa: E402
from hexlab.illumination_record import (IlluminationRun, load_map, read_elites, read_illumination,  # noqa: E402
                                        summarize_illumination)

sys.path.insert(0, str(Path(__file__).resolve().parent / "hostile"))
import forgeries  # noqa: E402  (tests/hostile/forgeries.py)
from forgeries import _objective_1e300, _swap_measures, edit_manifest, make_map  # noqa: E402

ROBOT = Path(__file__).resolve().parent.parent / "data" / "robots" / "ch3r.toml"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return make_map(tmp_path_factory.mktemp("map") / "m")


@pytest.fixture
def m(built, tmp_path):
    out = tmp_path / "m"
    shutil.copytree(built, out)
    return out


# ------------------------------------------------------------------ forging helpers


@pytest.mark.parametrize("name", list(forgeries.MAP))
def test_a_forged_map_is_refused_by_show_adapt_and_resume(m, name):
    forge, words = forgeries.MAP[name]
    forge(m)
    for use in (read_illumination, summarize_illumination, load_map, lambda f: IlluminationRun.open(f)):
        with pytest.raises(RunRecordError, match=words) as info:
            use(m)
        assert "\n" not in str(info.value)


def test_a_forgery_with_every_hash_and_statistic_recomputed_is_caught_by_re_scoring(m):
    """The unkeyed hashes stop no one who recomputes them; re-scoring the elites on the map's robot does."""
    _objective_1e300(m, fix_stats=True)
    assert read_illumination(m)["best"] == summarize_illumination(m)["best"] == 1e300  # consistent: shown as it is
    for use in (load_map, lambda f: IlluminationRun.open(f)):  # adapt, resume
        with pytest.raises(RunRecordError, match="do not match its gait"):
            use(m)


def test_an_edited_status_in_the_manifest_changes_nothing(m):
    edit_manifest(m, lambda d: d.update(status="finished", evaluations=10_000))
    record = read_illumination(m)
    assert record["status"] == "finished" and record["evaluations"] == 200  # from the checkpoint
    edit_manifest(m, lambda d: d.update(status="running"))
    assert read_illumination(m)["evaluations"] == 200


# ------------------------------------------------------------------ one writer (finding 6)


def test_a_second_illuminate_into_a_map_being_written_is_refused(tmp_path, capsys):
    out = tmp_path / "map"
    first = subprocess.Popen([sys.executable, "-m", "hexlab", "illuminate", "--evaluations", "100000000",
                              "--batch-size", "20", "--checkpoint-every", "1", "--seed", "3", "--quiet",
                              "--out", str(out)], stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / "checkpoint.json").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        for args in (["--resume", str(out)], ["--out", str(out), "--force"]):  # the second writer, in this process
            assert main(["illuminate", *args, "--quiet"]) == 2
            assert f"being written by process {first.pid}" in capsys.readouterr().err
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)
    record = read_illumination(out)
    assert record["status"] == "interrupted" and record["seed"] == 3  # the first writer's map, whole


# ------------------------------------------------------------------ the map's robot (finding 9)


def test_adapt_uses_the_maps_robot_and_refuses_another(tmp_path, capsys):
    from hexlab.adapt import AdaptConfig, adapt_steps
    from hexlab.damage import damaged
    from hexlab.robot import load_robot

    big = tmp_path / "big.toml"
    big.write_text(ROBOT.read_text().replace("femur_mm = 57.0", "femur_mm = 80.0").replace('name = "ch3r"',
                                                                                           'name = "big"'))
    out = make_map(tmp_path / "m", evaluations=150, robot_file=big)
    big.unlink()  # the map holds its robot's geometry: the file is not needed
    code = main(["adapt", str(out), "--damage", "leg_removed:FR", "--max-trials", "2", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0
    big.write_text(ROBOT.read_text().replace("femur_mm = 57.0", "femur_mm = 80.0").replace('name = "ch3r"',
                                                                                           'name = "big"'))
    record, elites, _ = load_map(out)
    want = next(adapt_steps(elites, record["descriptor"]["ranges"], damaged(load_robot(big), "leg_removed:FR"),
                            record["config"]["quality"], record["config"]["quality_params"],
                            AdaptConfig(max_trials=2)))
    assert report["trials"][0]["observed"] == pytest.approx(want.observed, rel=1e-12)
    code = main(["adapt", str(out), "--damage", "leg_removed:FR", "--robot", str(ROBOT)])
    err = capsys.readouterr().err
    assert code == 2 and "is not the robot" in err and "leave --robot out" in err
    assert main(["adapt", str(out), "--damage", "leg_removed:FR", "--robot", str(big), "--max-trials", "1"]) == 0


# ------------------------------------------------------------------ killed before the first checkpoint


def test_a_map_killed_before_its_first_checkpoint_restarts_from_its_seed(tmp_path, built, capsys):
    out = tmp_path / "m"
    IlluminationRun.create(out, IlluminationConfig(evaluations=200, batch_size=50), seed=2, checkpoint_every=1,
                           command=["test"])._release()  # the manifest is written, then the process died
    assert read_illumination(out)["status"] == "created"
    code = main(["illuminate", "--out", str(out), "--quiet"])
    assert code == 2 and "illuminate --resume" in capsys.readouterr().err  # the command that continues it is named
    assert main(["illuminate", "--resume", str(out), "--quiet"]) == 0
    assert (out / "archive.npz").read_bytes() == (built / "archive.npz").read_bytes()
    with pytest.raises(RunRecordError, match="nothing saved yet"):
        read_elites(_unsaved(tmp_path / "u"))


def _unsaved(out: Path) -> Path:
    IlluminationRun.create(out, IlluminationConfig(evaluations=200, batch_size=50), seed=2, command=["t"])._release()
    return out


def test_cli_show_of_a_forged_map_is_one_line(m, capsys):
    _swap_measures(m)
    assert main(["show", str(m)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "archive.npz" in err and "Traceback" not in err


def test_hexlab_errors_stay_one_family():
    assert issubclass(RunRecordError, HexlabError)


# ------------------------------------------------------------------ fuzz: arbitrary edits never crash a reader


from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def _apply(data: bytes, edits) -> bytes:
    for at, insert, cut in edits:
        at = at % (len(data) + 1)
        data = data[:at] + insert + data[at + cut:]
    return data


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(which=st.sampled_from(["manifest.json", "checkpoint.json", "archive.npz"]),
       edits=st.lists(st.tuples(st.integers(0, 40_000), st.binary(max_size=6), st.integers(0, 6)), min_size=1,
                      max_size=3),
       replace=st.booleans(), junk=st.binary(max_size=400), resign=st.booleans())
def test_fuzz_map_record_files(built, tmp_path, which, edits, replace, junk, resign):
    """An edited or garbage map file is read correctly or refused with one RunRecordError line: nothing else."""
    folder = tmp_path / "m"
    folder.mkdir(exist_ok=True)
    for name in ("manifest.json", "checkpoint.json", "archive.npz"):
        data = (built / name).read_bytes()
        (folder / name).write_bytes((junk if replace else _apply(data, edits)) if name == which else data)
    if resign and which != "archive.npz":  # a careful forger: the edit, with the hashes recomputed
        try:
            doc = json.loads((folder / which).read_bytes())
        except ValueError:
            doc = None
        if isinstance(doc, dict):
            from hexlab.illumination_record import map_sha256
            from hexlab.records import signed_json

            if which == "checkpoint.json":
                doc.pop("sha256", None)
                (folder / which).write_text(signed_json(doc))
            else:
                doc["map_sha256"] = map_sha256(doc)
                (folder / which).write_text(json.dumps(doc))
    try:
        record = read_illumination(folder)
        read_elites(folder)
    except RunRecordError as err:
        assert "\n" not in str(err)
        return
    assert record["evaluations"] == 200


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(which=st.sampled_from(["manifest.json", "checkpoint.json"]), pick=st.integers(0, 10_000),
       value=st.sampled_from(forgeries.JUNK_VALUES), delete=st.booleans())
def test_fuzz_map_record_values_with_the_hashes_recomputed(built, tmp_path, which, pick, value, delete):
    """Any one value of a map's manifest or checkpoint replaced (or a key deleted) and every hash recomputed:
    the readers give a record or one RunRecordError line, never another exception."""
    from hexlab.illumination_record import map_sha256
    from hexlab.records import signed_json

    folder = tmp_path / "m"
    if not folder.exists():
        shutil.copytree(built, folder)
    for name in ("manifest.json", "checkpoint.json"):
        (folder / name).write_bytes((built / name).read_bytes())
    doc = json.loads((folder / which).read_text())
    doc.pop("sha256", None)
    forgeries.forge_value(doc, pick, value, delete)
    if which == "checkpoint.json":
        (folder / which).write_text(signed_json(doc))
    else:
        doc["map_sha256"] = map_sha256(doc)
        manifest = doc
        (folder / which).write_text(json.dumps(manifest))
        check = json.loads((folder / "checkpoint.json").read_text())  # the checkpoint names the manifest's hash
        check.pop("sha256")
        check["map_sha256"] = map_sha256(manifest) if isinstance(manifest, dict) else check["map_sha256"]
        (folder / "checkpoint.json").write_text(signed_json(check))
    for read in (read_illumination, read_elites, summarize_illumination, load_map):
        try:
            read(folder)
        except RunRecordError as err:
            assert "\n" not in str(err)
