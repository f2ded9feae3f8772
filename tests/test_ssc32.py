"""SSC-32 export: pulse scale and wiring, golden exports, parser and round trip, the CLI as a user runs it.

The golden files were written by ``hexlab export ssc32 preset:tripod --out tests/golden/tripod_ssc32.txt``
and ``... --increments --ms-per-increment 60 --out tests/golden/tripod_ssc32_increments.txt``;
regenerate them only when the export format is meant to change.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hexlab
from hexlab.robot import Ssc32Config, data_dir
from hexlab.ssc32 import (
    angles_to_pulses,
    commands_text,
    commands_to_states,
    export_ssc32,
    export_states,
    parse_ssc32,
    pulses_to_states,
)

GOLDEN = Path(__file__).parent / "golden"
DEFAULT = (data_dir() / "robots" / "ch3r.toml").read_text()
HEXLAB = [sys.executable, "-m", "hexlab"]


def robot_with(text_changes: dict[str, str], tmp_path: Path | None = None):
    text = DEFAULT
    for old, new in text_changes.items():
        assert old in text, old
        text = text.replace(old, new)
    if tmp_path is None:
        import tomllib

        return hexlab.robot.robot_from_dict(tomllib.loads(text))
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def run_cli(*args, cwd=None):
    return subprocess.run([*HEXLAB, *args], capture_output=True, text=True, cwd=cwd, timeout=120)


# ---------------------------------------------------------------- pulse scale and wiring


def test_default_wiring_is_lynxmotion_phoenix_ch3r():
    cfg = hexlab.default_robot().ssc32
    assert cfg.channels[:3] == (8, 9, 10)  # FR on the right bank, front
    assert cfg.channels[6:9] == (0, 1, 2)  # RR
    assert cfg.channels[9:12] == (24, 25, 26)  # FL on the left bank
    assert cfg.direction == (1,) * 9 + (-1,) * 9  # left legs mirrored
    assert cfg.center_us == 1500.0 and cfg.us_per_deg == pytest.approx(2000 / 180)


def test_neutral_is_1500_and_one_state_is_50_us_mirrored_left_and_right():
    cfg = hexlab.default_robot().ssc32
    assert np.all(angles_to_pulses(cfg, np.zeros(18)) == 1500)
    one_state = np.full(18, 4.5)  # +1 state: 4.5 deg * 11.11 us/deg = 50 us
    np.testing.assert_array_equal(angles_to_pulses(cfg, one_state), [1550] * 9 + [1450] * 9)
    # the LUT's extremes, -45 and +40.5 deg, stay well inside 500..2500 us
    assert angles_to_pulses(cfg, np.full(18, -45.0))[0] == 1000
    assert angles_to_pulses(cfg, np.full(18, 40.5))[0] == 1950


def test_trim_and_scale_come_from_the_robot_file():
    robot = robot_with({"trim_us = [0, 0, 0,": "trim_us = [25, -30, 0,", "us_per_deg = 11.111111111111111": "us_per_deg = 10.09"})
    pulses = angles_to_pulses(robot.ssc32, np.zeros(18))
    assert pulses[:3].tolist() == [1525, 1470, 1500]
    assert angles_to_pulses(robot.ssc32, np.full(18, 10.0))[2] == round(1500 + 100.9)


def test_pulses_out_of_range_raise_naming_the_servo():
    cfg = Ssc32Config(channels=tuple(range(18)), direction=(1,) * 18, trim_us=(250.0,) + (0.0,) * 17, us_per_deg=25.0)
    with pytest.raises(hexlab.InvalidInputError, match=r"FR_pelvis \(channel 0\) needs 2750 us"):
        angles_to_pulses(cfg, np.full(18, 40.0))


def test_batched_pulses_match_one_at_a_time():
    cfg = hexlab.default_robot().ssc32
    angles = np.random.default_rng(7).uniform(-45, 40.5, size=(4, 5, 18))
    batch = angles_to_pulses(cfg, angles)
    assert batch.shape == (4, 5, 18)
    np.testing.assert_array_equal(batch[2, 3], angles_to_pulses(cfg, angles[2, 3]))


# ---------------------------------------------------------------- commands, golden files


@pytest.mark.parametrize("per, golden, time_ms", [("position", "tripod_ssc32.txt", 500),
                                                 ("increment", "tripod_ssc32_increments.txt", 60)])
def test_tripod_export_matches_the_golden_file(per, golden, time_ms):
    commands = export_ssc32(hexlab.default_robot(), hexlab.load_preset("tripod"), time_ms=time_ms, per=per)
    expected = (GOLDEN / golden).read_bytes().decode("ascii")
    assert commands_text(commands) == expected


def test_golden_file_reads_like_the_ssc32_manual():
    lines = (GOLDEN / "tripod_ssc32.txt").read_bytes().split(b"\r\n")
    assert lines[-1] == b"" and len(lines) - 1 == 2 + 9  # neutral, position 1, then 2..9 and back to 1
    assert lines[0].startswith(b"#8P1500 #9P1500 #10P1500 ") and lines[0].endswith(b" T500")
    # FR pelvis at state 7 in position 1: 1500 + 50 * (7 - 10)
    assert lines[1].startswith(b"#8P1350 ")


def test_every_command_is_a_carriage_return_terminated_group_move():
    commands = export_ssc32(hexlab.default_robot(), hexlab.load_preset("ripple"), time_ms=250, cycles=3)
    assert len(commands) == 2 + 9 * 3
    for cmd in commands:
        assert cmd.endswith(" T250\r") and cmd.count("\r") == 1 and cmd.count("#") == 18


def test_first_command_is_the_neutral_lead_in_start_and_last_closes_the_cycle():
    robot, gait = hexlab.default_robot(), hexlab.load_preset("wave")
    states = export_states(robot, gait, cycles=2)
    assert np.all(states[0] == robot.zero_state)
    np.testing.assert_array_equal(states[1], gait.states[:, 0])
    np.testing.assert_array_equal(states[-1], gait.states[:, 0])
    np.testing.assert_array_equal(states[2:10], gait.states[:, 1:].T)


@pytest.mark.parametrize("name", ["tripod", "ripple", "wave", "stand"])
@pytest.mark.parametrize("per", ["position", "increment"])
def test_round_trip_gait_commands_pulses_states(name, per):
    robot, gait = hexlab.default_robot(), hexlab.load_preset(name)
    text = commands_text(export_ssc32(robot, gait, cycles=2, per=per))
    back = commands_to_states(robot, text)
    np.testing.assert_array_equal(back, export_states(robot, gait, cycles=2, per=per))
    if per == "increment":  # exactly the sequence the kinematic model walks
        np.testing.assert_array_equal(back, hexlab.simulate(robot, gait, cycles=2).trajectory.states)


def test_round_trip_with_trims_and_another_scale():
    robot = robot_with({"trim_us = [0, 0, 0,": "trim_us = [40, -40, 13,", "us_per_deg = 11.111111111111111": "us_per_deg = 10.09"})
    gait = hexlab.Gait.random(np.random.default_rng(3))
    text = commands_text(export_ssc32(robot, gait))
    np.testing.assert_array_equal(commands_to_states(robot, text), export_states(robot, gait))


def test_parser_accepts_what_the_ssc32_accepts():
    moves = parse_ssc32("#5 P1600 #10 P750 T2500\r#5P1500S750\r\n  #3p1600t1000\r")
    assert moves == [({5: 1600, 10: 750}, 2500), ({5: 1500}, None), ({3: 1600}, 1000)]


@pytest.mark.parametrize("text, match", [
    ("#5P1600 X12 T100\r", "command 1: not an SSC-32 group move"),
    ("#5P1500\r#5P3000 T100\r", "command 2: bad or repeated"),
    ("#40P1500\r", "command 1: bad or repeated"),
    ("#5P1500 #5P1600\r", "repeated"),
    ("hello\r", "not an SSC-32 group move"),
])
def test_parser_rejects_other_text_naming_the_command(text, match):
    with pytest.raises(hexlab.InvalidInputError, match=match):
        parse_ssc32(text)


def test_states_from_foreign_pulses_are_rejected():
    robot = hexlab.default_robot()
    with pytest.raises(hexlab.InvalidInputError, match="state grid"):
        pulses_to_states(robot, np.full(18, 1522))  # 2 deg: between two states
    with pytest.raises(hexlab.InvalidInputError, match="does not set channel"):
        commands_to_states(robot, "#8P1500 T100\r")


def test_robot_without_ssc32_table_cannot_be_exported_but_still_simulates():
    start = DEFAULT.index("\n# Optional: how the 18 servos")
    import tomllib

    robot = hexlab.robot.robot_from_dict(tomllib.loads(DEFAULT[:start]), source="bare.toml")
    assert robot.ssc32 is None and robot.to_dict() == hexlab.default_robot().to_dict()
    with pytest.raises(hexlab.InvalidInputError, match=r"bare.toml has no \[ssc32\] table"):
        export_ssc32(robot, hexlab.load_preset("tripod"))
    assert hexlab.simulate(robot, hexlab.load_preset("tripod")).summary.rho_mm[0] > 0


@pytest.mark.parametrize("old, new, match", [
    ("channels = [8, 9,", "channels = [8, 8,", "ssc32.channels must be distinct, got channel 8 twice"),
    ("channels = [8, 9,", "channels = [32, 9,", r"ssc32.channels\[0\] must be an integer channel 0..31, got 32"),
    ("direction = [1, 1,", "direction = [0, 1,", r"ssc32.direction\[0\] must be 1 or -1, got 0"),
    ("trim_us = [0, 0,", "trim_us = [300, 0,", r"ssc32.trim_us\[0\] must be within -250..250 us, got 300"),
    ("trim_us = [0, 0,", "trim_us = [0,", "ssc32.trim_us must list 18 servos"),
    ("center_us = 1500.0", "center_us = 3000.0", "ssc32.center_us must be in 500..2500 us"),
    ("us_per_deg = 11.111111111111111", "us_per_deg = -1.0", "ssc32.us_per_deg must be > 0"),
    ("center_us = 1500.0", "centre_us = 1500.0", r"unknown key 'centre_us' in \[ssc32\]"),
    ("us_per_deg = 11.111111111111111", "", r"missing key 'us_per_deg' in \[ssc32\]"),
])
def test_bad_ssc32_table_names_the_field(tmp_path, old, new, match):
    path = robot_with({old: new}, tmp_path)
    with pytest.raises(hexlab.RobotFileError, match=match):
        hexlab.load_robot(path)


# ---------------------------------------------------------------- the CLI as a user runs it


def test_cli_export_prints_one_command_per_line():
    res = run_cli("export", "ssc32", "preset:tripod")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert len(lines) == 11 and "\r" not in res.stdout
    assert lines[0].startswith("#8P1500 ")


def test_cli_export_to_file_writes_the_golden_bytes(tmp_path):
    out = tmp_path / "tripod.ssc"
    res = run_cli("export", "ssc32", "preset:tripod", "--out", str(out), "--port", "/dev/ttyUSB9")
    assert res.returncode == 0, res.stderr
    assert out.read_bytes() == (GOLDEN / "tripod_ssc32.txt").read_bytes()
    assert "wrote 11 SSC-32 group moves (1760 bytes)" in res.stderr
    assert "dry run" in res.stderr  # a port without --send never opens it


def test_cli_export_options(tmp_path):
    out = tmp_path / "wave.ssc"
    res = run_cli("export", "ssc32", "preset:wave", "--out", str(out), "--ms-per-position", "800", "--cycles", "2")
    assert res.returncode == 0, res.stderr
    moves = parse_ssc32(out.read_text())
    assert len(moves) == 20 and {t for _, t in moves} == {800}


@pytest.mark.parametrize("args, match", [
    (["export", "ssc32", "missing.csv"], "gait file not found: missing.csv"),
    (["export", "ssc32", "preset:tripod", "--robot", "nope.toml"], "robot file not found: nope.toml"),
    (["export", "ssc32", "preset:tripod", "--send"], "--send needs --port"),
    (["export", "ssc32", "preset:tripod", "--ms-per-position", "0"], "expected a positive integer"),
    (["export", "ssc32", "preset:tripod", "--ms-per-position", "70000"], "time_ms must be an integer in 1..65535"),
    (["export", "plc", "preset:tripod"], "unknown target 'plc'"),
])
def test_cli_export_bad_input_is_one_line_and_exit_2(args, match):
    res = run_cli(*args)
    assert res.returncode == 2
    assert res.stdout == ""
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("hexlab: error: ") and match in res.stderr


def test_cli_export_bad_robot_file_is_one_line_and_exit_2(tmp_path):
    path = robot_with({"direction = [1, 1,": "direction = [2, 1,"}, tmp_path)
    res = run_cli("export", "ssc32", "preset:tripod", "--robot", str(path))
    assert res.returncode == 2 and res.stderr.count("\n") == 1
    assert "ssc32.direction[0] must be 1 or -1, got 2" in res.stderr


def test_cli_send_without_pyserial_says_how_to_install(tmp_path):
    try:
        import serial  # noqa: F401
        pytest.skip("pyserial is installed: sending would try the port")
    except ImportError:
        pass
    res = run_cli("export", "ssc32", "preset:stand", "--port", str(tmp_path / "tty"), "--send")
    assert res.returncode == 2 and "pip install pyserial" in res.stderr and res.stderr.count("\n") == 1
