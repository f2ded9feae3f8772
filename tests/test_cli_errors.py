"""CLI mistakes as a user makes them: one error line (usage first when arguments are missing), exit 2."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest


def hexlab(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hexlab", *args], capture_output=True, text=True, timeout=120)


def error_line(result: subprocess.CompletedProcess) -> str:
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert lines[-1].startswith("hexlab: error: ") and "error: hexlab" not in lines[-1], result.stderr
    return lines[-1]


def test_no_command_prints_usage_then_one_error_line():
    result = hexlab()
    assert result.stderr.startswith("usage: hexlab")
    assert error_line(result) == "hexlab: error: the following arguments are required: COMMAND"


@pytest.mark.parametrize("args, hint", [
    (("simulat", "preset:tripod"), "did you mean 'simulate'?"),
    (("evolv",), "did you mean 'evolve'?"),
    (("export", "ssc3", "preset:tripod"), "did you mean 'ssc32'?"),
    (("simulate", "preset:tripod", "--jsn"), "did you mean '--json'?"),
])
def test_mistyped_names_get_a_suggestion(args, hint):
    result = hexlab(*args)
    line = error_line(result)
    assert hint in line and len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_missing_argument_names_it_after_the_subcommand_usage():
    result = hexlab("simulate")
    assert result.stderr.startswith("usage: hexlab simulate")
    assert error_line(result) == "hexlab: error: simulate: the following arguments are required: GAIT_FILE"


@pytest.mark.parametrize("port", ["99999", "0", "http"])
def test_app_refuses_a_bad_port_in_one_line(port):
    result = hexlab("app", "--port", port)
    assert f"expected a port 1..65535, got '{port}'" in error_line(result)
    assert "http://" not in result.stderr  # no URL printed for a server that never starts


def test_app_refuses_a_taken_port_before_printing_its_url():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen()
        port = sock.getsockname()[1]
        result = hexlab("app", "--port", str(port))
    assert error_line(result) == f"hexlab: error: port {port} on 127.0.0.1: already in use; choose another with --port N"
    assert result.stdout == "" and len(result.stderr.strip().splitlines()) == 1


def test_a_finished_run_says_finished(tmp_path):
    result = subprocess.run([sys.executable, "-m", "hexlab", "evolve", "--generations", "2", "--population", "6",
                             "--seed", "1", "--quiet", "--out", str(tmp_path / "r")],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "finished: ran every generation of its budget after 2 generations" in result.stdout


@pytest.mark.parametrize("args, line", [
    (("--population", "2"), "hexlab: error: --mutants must be an integer in 0..2, got 5 (its default)"),
    (("--population", "3", "--mutants", "4"), "hexlab: error: --mutants must be an integer in 0..3, got 4"),
    (("--crossover-rate", "2"), "hexlab: error: --crossover-rate must be a number in [0, 1], got 2.0"),
    (("--wall-time", "-1"), "hexlab: error: --wall-time must be > 0, got -1.0"),
])
def test_a_refused_ga_setting_is_named_by_its_flag(tmp_path, args, line):
    result = hexlab("evolve", *args, "--out", str(tmp_path / "run"))
    assert error_line(result) == line and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()
