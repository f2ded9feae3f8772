"""Loaders that cannot be fooled: a hostile-file corpus, special files, and every loader fuzzed on arbitrary bytes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hexlab
from hexlab.errors import GaitFileError, HexlabError, RobotFileError, RunRecordError
from hexlab.gait import gait_to_csv, load_gait, load_preset, parse_gait
from hexlab.robot import load_robot

sys.path.insert(0, str(Path(__file__).parent / "hostile"))
import generate as corpus  # noqa: E402  (tests/hostile/generate.py)

HOSTILE = Path(__file__).parent / "hostile"
TRIPOD = load_preset("tripod")
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def one_line(err: BaseException) -> str:
    text = str(err)
    assert "\n" not in text and "\r" not in text and "\x1b" not in text
    return text


def test_corpus_is_current():
    for name, data in corpus.files().items():
        assert (HOSTILE / name).read_bytes() == data, f"run tests/hostile/generate.py ({name})"


@pytest.mark.parametrize("name", sorted(corpus.EXPECT))
def test_hostile_file(name):
    path = HOSTILE / name
    expect = corpus.EXPECT[name]
    load = load_robot if name.endswith(".toml") else load_gait
    if expect == "ok":
        loaded = load(path)
        if name.startswith("gait"):  # read by label: the same gait as tripod.csv, whatever the order
            np.testing.assert_array_equal(loaded.states, TRIPOD.states)
            assert hexlab.fileio.printable(loaded.name) == loaded.name
        else:
            assert loaded.to_dict() == hexlab.default_robot().to_dict()
        return
    with pytest.raises(GaitFileError if name.startswith("gait") else RobotFileError) as info:
        load(path)
    assert expect in one_line(info.value) and name in str(info.value)


def test_sorted_rows_simulate_like_the_original():
    sim = hexlab.simulate(hexlab.default_robot(), load_gait(HOSTILE / "gait_sorted_by_label.csv"))
    assert sim.summary.rho_mm[0] == pytest.approx(hexlab.simulate(hexlab.default_robot(), TRIPOD).summary.rho_mm[0])


def test_big_and_deep_inputs(tmp_path):
    field = tmp_path / "field.csv"
    field.write_text(gait_to_csv(TRIPOD).replace("FR_pelvis,", "FR_pelvis," + "7" * 200_000 + "x", 1))
    with pytest.raises(GaitFileError, match="not a readable CSV|not an integer state"):
        load_gait(field)
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 200_000)
    with pytest.raises(GaitFileError, match="nested deeper|not valid JSON"):
        load_gait(deep)
    big = tmp_path / "big.csv"
    big.write_bytes(b"#" * 2_000_000)
    with pytest.raises(GaitFileError, match="too large"):
        load_gait(big)


@pytest.mark.skipif(os.name != "posix", reason="FIFOs and /dev/zero")
def test_special_files_are_refused_without_reading(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    zero = tmp_path / "zero.csv"
    zero.symlink_to("/dev/zero")
    for path in (fifo, zero):
        with pytest.raises(GaitFileError, match="not a regular file"):
            load_gait(path)
    robot = tmp_path / "zero.toml"
    robot.symlink_to("/dev/zero")
    with pytest.raises(RobotFileError, match="not a regular file"):
        load_robot(robot)
    (tmp_path / "folder.csv").mkdir()
    with pytest.raises(GaitFileError, match="is a folder"):
        load_gait(tmp_path / "folder.csv")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "hexlab", *map(str, args)], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.skipif(os.name != "posix", reason="FIFOs")
def test_cli_one_line_errors_for_hostile_files(tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    cases = [("simulate", fifo), ("simulate", HOSTILE / "gait_state_huge.json"),
             ("simulate", HOSTILE / "gait_unknown_label.csv"),
             ("simulate", "preset:tripod", "--robot", HOSTILE / "robot_femur_1e300.toml"),
             ("score", HOSTILE / "gait_duplicate_key.json")]
    for args in cases:
        proc = _cli(*args)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, (args, proc.stderr)
        assert len(proc.stderr.strip().splitlines()) == 1 and proc.stderr.startswith("hexlab: error:")
    ok = _cli("simulate", HOSTILE / "gait_sorted_by_label.csv", "--json")
    assert ok.returncode == 0 and json.loads(ok.stdout)["summary"]["rho_mm"] == pytest.approx(78.76, abs=0.01)
    named = _cli("simulate", HOSTILE / "gait_ansi_name.json")  # the name reaches the terminal without escapes
    assert named.returncode == 0 and "\x1b" not in named.stdout


def test_names_are_one_printable_line_everywhere(tmp_path):
    gait = hexlab.Gait(TRIPOD.states, name="a\nb\x1b[31m,\"=1+1\u202e")
    assert "\n" not in gait.name and "\x1b" not in gait.name and "\u202e" not in gait.name
    path = tmp_path / "g.csv"
    hexlab.save_gait(gait, path)
    np.testing.assert_array_equal(load_gait(path).states, TRIPOD.states)  # the CSV reloads
    assert hexlab.Gait(TRIPOD.states, name="x" * 500).name.endswith("…")


# ------------------------------------------------------------------ fuzz: arbitrary bytes never crash a loader


@FUZZ
@given(data=st.binary(max_size=4000), fmt=st.sampled_from(["csv", "json"]))
def test_fuzz_gait_bytes(data, fmt):
    try:
        gait = parse_gait(data, fmt=fmt)
    except GaitFileError as err:
        one_line(err)
        return
    assert gait.states.shape == (18, 9) and 0 <= gait.states.min() and gait.states.max() <= 19


def _mutations():
    """Bytes near a valid file: a real file with a few bytes replaced, inserted or cut."""
    seeds = [gait_to_csv(TRIPOD).encode(), hexlab.gait.gait_to_json(TRIPOD).encode()]
    return st.tuples(st.sampled_from(range(len(seeds))), st.lists(
        st.tuples(st.integers(0, 1500), st.binary(max_size=8), st.integers(0, 8)), max_size=6)).map(
        lambda t: (t[0], _apply(seeds[t[0]], t[1])))


def _apply(data: bytes, edits) -> bytes:
    for at, insert, cut in edits:
        at = at % (len(data) + 1)
        data = data[:at] + insert + data[at + cut:]
    return data


@FUZZ
@given(case=_mutations())
def test_fuzz_gait_near_valid_files(case):
    which, data = case
    try:
        parse_gait(data, fmt=["csv", "json"][which])
    except GaitFileError as err:
        one_line(err)


@FUZZ
@given(data=st.binary(max_size=3000))
def test_fuzz_robot_bytes(tmp_path, data):
    path = tmp_path / "r.toml"
    path.write_bytes(data)
    try:
        load_robot(path)
    except RobotFileError as err:
        one_line(err)


@FUZZ
@given(edits=st.lists(st.tuples(st.integers(0, 3000), st.binary(max_size=6), st.integers(0, 6)), min_size=1,
                      max_size=4))
def test_fuzz_robot_near_valid(tmp_path, edits):
    path = tmp_path / "r.toml"
    path.write_bytes(_apply((Path(hexlab.robot.data_dir()) / "robots" / "ch3r.toml").read_bytes(), edits))
    try:
        load_robot(path)
    except RobotFileError as err:
        one_line(err)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    from hexlab.evolution import GAConfig
    from hexlab.runs import Run

    out = tmp_path_factory.mktemp("fuzzrun") / "run"
    Run.create(out, config=GAConfig(population_size=6, generations=2), seed=1).execute()
    return {name: (out / name).read_bytes() for name in ("manifest.json", "checkpoint.json", "generations.jsonl")}


@FUZZ
@given(which=st.sampled_from(["manifest.json", "checkpoint.json", "generations.jsonl"]),
       edits=st.lists(st.tuples(st.integers(0, 20000), st.binary(max_size=6), st.integers(0, 6)), min_size=1,
                      max_size=3),
       replace=st.booleans(), junk=st.binary(max_size=500))
def test_fuzz_run_record_files(tmp_path, tiny_run, which, edits, replace, junk):
    """An edited or garbage record file is read correctly or refused with a RunRecordError: nothing else."""
    from hexlab.runs import read_record

    folder = tmp_path / "run"
    folder.mkdir(exist_ok=True)
    for name, data in tiny_run.items():
        (folder / name).write_bytes(junk if replace and name == which else
                                    _apply(data, edits) if name == which else data)
    try:
        record = read_record(folder)
    except RunRecordError as err:
        one_line(err)
        return
    assert record["generation"] in (None, 2)


@FUZZ
@given(data=st.binary(max_size=2000))
def test_fuzz_study_description(tmp_path, data):
    from hexlab.study import read_spec

    (tmp_path / "study.json").write_bytes(data)
    try:
        read_spec(tmp_path)
    except HexlabError as err:
        one_line(err)
