"""Gait LUTs: CSV/JSON round trips, presets, and every kind of bad file."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import hexlab
from hexlab.gait import gait_to_csv, gait_to_json

LUTS = arrays(np.int64, (18, 9), elements=st.integers(0, 19))


@settings(max_examples=50, deadline=None)
@given(LUTS)
def test_csv_and_json_round_trip(tmp_path_factory, states):
    gait = hexlab.Gait(states, name="g")
    folder = tmp_path_factory.mktemp("g")
    for suffix in (".csv", ".json"):
        path = hexlab.save_gait(gait, folder / f"g{suffix}")
        back = hexlab.load_gait(path)
        assert back == gait and back.states.dtype == np.int64


def test_files_are_readable_by_a_person():
    gait = hexlab.load_preset("tripod")
    text = gait_to_csv(gait)
    assert text.splitlines()[2] == "servo,p1,p2,p3,p4,p5,p6,p7,p8,p9"
    assert text.splitlines()[3].startswith("FR_pelvis,")
    doc = json.loads(gait_to_json(gait))
    assert doc["format"] == "hexlab-gait" and len(doc["states"]) == 18 and doc["servos"][17] == "RL_knee"


def test_plain_csv_without_header_or_labels_loads(tmp_path):
    path = tmp_path / "plain.csv"
    path.write_text("\n".join(",".join(["10"] * 9) for _ in range(18)))
    assert hexlab.load_gait(path) == hexlab.Gait.standing()


def test_presets():
    assert set(hexlab.preset_names()) >= {"tripod", "ripple", "wave", "stand"}
    assert hexlab.load_preset("stand") == hexlab.Gait.standing()
    with pytest.raises(hexlab.InvalidInputError, match="choose one of"):
        hexlab.load_preset("gallop")


def test_gait_is_immutable_and_validated():
    gait = hexlab.Gait.standing()
    with pytest.raises(ValueError):
        gait.states[0, 0] = 3
    with pytest.raises(hexlab.InvalidInputError, match=r"shape \(18, 9\)"):
        hexlab.Gait(np.zeros((9, 18), dtype=int))
    with pytest.raises(hexlab.InvalidInputError, match="0..19"):
        hexlab.Gait(np.full((18, 9), 20))


def test_mirrored_gait_swaps_sides_and_negates_pelvis():
    gait = hexlab.load_preset("tripod")
    mirror = gait.mirrored()
    np.testing.assert_array_equal(mirror.states[9], 20 - gait.states[0])  # FL pelvis <- FR pelvis
    np.testing.assert_array_equal(mirror.states[10], gait.states[1])  # FL hip <- FR hip
    assert mirror.mirrored() == gait


GOOD_ROW = ",".join(["10"] * 9)


def csv_with(row_index: int, row: str) -> str:
    rows = [GOOD_ROW] * 18
    rows[row_index] = row
    return "\n".join(rows)


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("empty.csv", "", "empty gait file"),
        ("blank.csv", "\n\n  \n", "empty gait file"),
        ("binary.csv", b"\x89PNG\r\n\x1a\n\x00\x00", "binary file"),
        ("latin1.csv", "caf\xe9".encode("latin-1"), "not UTF-8"),
        ("short.csv", "\n".join([GOOD_ROW] * 17), "expected 18 rows"),
        ("wide.csv", csv_with(4, GOOD_ROW + ",10"), r"row 5 \(MR_hip\) has 10 values"),
        ("float.csv", csv_with(0, "10.5" + ",10" * 8), r"row 1 \(FR_pelvis\), column p1: '10.5' is not an integer"),
        ("nan.csv", csv_with(2, "nan" + ",10" * 8), "not a finite number"),
        ("word.csv", csv_with(17, "10," * 8 + "x"), r"row 18 \(RL_knee\), column p9: 'x'"),
        ("range.csv", csv_with(3, "10,20" + ",10" * 7), r"row 4 \(MR_pelvis\), column p2: state 20 is outside 0..19"),
        ("negative.csv", csv_with(3, "-1" + ",10" * 8), "state -1 is outside"),
        ("bad.json", "{not json", "not valid JSON"),
        ("list.json", "[1, 2]", "expected a JSON object"),
        ("nostates.json", json.dumps({"name": "x"}), "missing key 'states'"),
        ("extra.json", json.dumps({"states": [[10] * 9] * 18, "speed": 3}), "unknown key 'speed'"),
        ("format.json", json.dumps({"format": "other", "states": [[10] * 9] * 18}), "'format' must be"),
        ("rows.json", json.dumps({"states": [[10] * 9] * 17}), "must be 18 lists"),
        ("cols.json", json.dumps({"states": [[10] * 9] * 17 + [[10] * 8]}), r"row 18 \(RL_knee\) must list 9"),
        ("floatjson.json", json.dumps({"states": [[10.5] + [10] * 8] + [[10] * 9] * 17}), "not an integer state"),
        ("bool.json", json.dumps({"states": [[True] + [10] * 8] + [[10] * 9] * 17}), "not an integer state"),
        ("rangejson.json", json.dumps({"states": [[10] * 9] * 17 + [[10] * 8 + [25]]}), "state 25 is outside"),
        ("gait.txt", "whatever", "must end in .csv or .json"),
    ],
)
def test_bad_gait_files_name_what_is_wrong(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(hexlab.GaitFileError, match=message):
        hexlab.load_gait(path)


def test_missing_gait_file(tmp_path):
    with pytest.raises(hexlab.GaitFileError, match="not found"):
        hexlab.load_gait(tmp_path / "nope.csv")


def test_save_is_atomic_and_leaves_no_temporary_files(tmp_path, monkeypatch):
    path = tmp_path / "g.csv"
    hexlab.save_gait(hexlab.load_preset("wave"), path)
    before = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("hexlab.fileio.os.replace", boom)
    with pytest.raises(OSError):
        hexlab.save_gait(hexlab.load_preset("tripod"), path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["g.csv"]


def test_an_interrupt_just_after_the_temporary_file_is_made_leaves_nothing_behind(tmp_path, monkeypatch):
    # A signal handler raises between bytecodes; the narrowest window is right after the temporary
    # file is created (with tempfile.mkstemp, before its name was known: a CI run left one there).
    import os

    path = tmp_path / "g.csv"
    hexlab.save_gait(hexlab.load_preset("wave"), path)
    before, tripod = path.read_bytes(), hexlab.load_preset("tripod")
    real_open = os.open

    def open_then_interrupt(*args, **kwargs):
        real_open(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr("hexlab.fileio.os.open", open_then_interrupt)  # os's own: tempfile's too
    with pytest.raises(KeyboardInterrupt):
        hexlab.save_gait(tripod, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["g.csv"]


def test_a_temporary_name_already_taken_is_an_error_and_the_other_file_is_kept(tmp_path, monkeypatch):
    path = tmp_path / "g.csv"
    taken = tmp_path / ".g.csv.0000000000000000.tmp"
    taken.write_text("another writer's")
    tripod = hexlab.load_preset("tripod")
    monkeypatch.setattr("hexlab.fileio.secrets.token_hex", lambda n: "0" * (2 * n))
    from hexlab.errors import FileWriteError

    with pytest.raises(FileWriteError, match="cannot write"):
        hexlab.save_gait(tripod, path)
    assert taken.read_text() == "another writer's" and not path.exists()


def test_saved_files_get_the_usual_permissions(tmp_path):
    import os
    import stat

    path = hexlab.save_gait(hexlab.load_preset("wave"), tmp_path / "g.json")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
