"""The evolve/resume/show/score commands, run as a user runs them (a subprocess)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexlab.gait import Gait, save_gait

SMALL = ["--population", "12", "--seed", "3", "--quiet"]


def hexlab(*args, cwd=None, check=True):
    proc = subprocess.run([sys.executable, "-m", "hexlab", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=120)
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}: {proc.stderr}")
    return proc


def one_line_error(proc):
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexlab: error:"), proc.stderr
    return lines[0]


def test_evolve_resume_show(tmp_path):
    out = tmp_path / "run"
    proc = hexlab("evolve", "--strategy", "paper", "--generations", "6", *SMALL, "--out", out)
    assert "finished: ran every generation of its budget after 6 generations" in proc.stdout
    assert (out / "manifest.json").is_file() and (out / "checkpoint.json").is_file()

    proc = hexlab("resume", out, "--generations", "9", "--quiet")
    assert "after 9 generations" in proc.stdout

    straight = tmp_path / "straight"
    hexlab("evolve", "--generations", "9", *SMALL, "--out", straight)
    strip = lambda p: [{k: v for k, v in json.loads(line).items() if k != "wall_time_s"}  # noqa: E731
                       for line in p.read_text().splitlines()]
    assert strip(out / "generations.jsonl") == strip(straight / "generations.jsonl")

    proc = hexlab("show", out)
    assert "finished (generations), generation 9 of 9" in proc.stdout
    assert "FR_pelvis" in proc.stdout and "target_f" in proc.stdout
    info = json.loads(hexlab("show", out, "--json").stdout)
    assert info["generation"] == 9 and len(info["best_states"]) == 18
    assert info["best_components"]["stop_cycle"] >= 1


def test_progress_bar_on_stderr(tmp_path):
    proc = hexlab("evolve", "--generations", "3", "--population", "8", "--seed", "1", "--out", tmp_path / "r")
    assert "gen" in proc.stderr and "best" in proc.stderr and "eval/s" in proc.stderr
    assert "seed 1" in proc.stderr


def test_score_every_strategy(tmp_path):
    from hexlab.fitness import strategy_names

    gait = tmp_path / "g.csv"
    save_gait(Gait([[10] * 9] * 18, name="stand"), gait)
    report = json.loads(hexlab("score", gait, "--json").stdout)
    assert set(report["strategies"]) == set(strategy_names())
    assert report["strategies"]["paper"]["components"]["efficiency"] == pytest.approx(50.0)
    text = hexlab("score", gait).stdout
    for name in strategy_names():
        assert name in text


_EXIT_PLUGIN = """
import atexit, pathlib, tempfile, threading
from hexlab.fitness import FitnessResult, register_strategy

MARKS = pathlib.Path(__file__).with_name("marks")


def mark(text):
    with open(MARKS, "a") as handle:
        handle.write(text + "\\n")


SCRATCH = tempfile.TemporaryDirectory(dir=MARKS.parent, prefix="scratch")  # removed by a weakref.finalize at exit
RELEASE = threading.Event()
atexit.register(mark, "atexit")


def release():  # called by every normal exit before it waits for the threads, never by os._exit
    mark("threads")
    RELEASE.set()


threading._register_atexit(release)
if WAIT:  # a thread alive until the exit: not a daemon, so the interpreter waits for it
    threading.Thread(target=lambda: (RELEASE.wait(60), mark("thread"))).start()


@register_strategy("flat")
def flat(summary):
    "Zero for every gait."
    return FitnessResult(total=0.0 * summary.dy_mm, components={})
"""


@pytest.mark.parametrize("wait", [False, True])
def test_the_command_ends_after_the_exit_handlers_and_for_the_threads_it_must_wait_for(tmp_path, wait):
    """``hexlab`` ends with os._exit once the exit handlers ran (hexlab.cli.run), unless a thread the
    interpreter waits for is alive: then it waits and exits the normal way."""
    plugin = tmp_path / "exiting.py"
    plugin.write_text(f"WAIT = {wait}\n" + _EXIT_PLUGIN)
    gait = tmp_path / "g.json"
    save_gait(Gait([[10] * 9] * 18), gait)
    report = json.loads(hexlab("score", gait, "--plugin", plugin, "--json").stdout)  # the whole output arrived
    assert "flat" in report["strategies"]
    marks = (tmp_path / "marks").read_text().split()
    assert not list(tmp_path.glob("scratch*")), "a weakref.finalize exit handler did not run"
    if wait:
        assert marks == ["threads", "thread", "atexit"], marks  # the normal exit, which waited for the thread
    else:
        assert marks == ["atexit"], marks  # the handlers ran, and the process ended before a normal exit


def test_plugin_strategy_in_score_and_evolve(tmp_path):
    plugin = tmp_path / "my_fitness.py"
    plugin.write_text(
        "from hexlab.fitness import FitnessResult, register_strategy\n\n"
        "@register_strategy('forward')\n"
        "def forward(summary, *, scale_mm=1.0):\n"
        "    '''Forward progress per cycle.'''\n"
        "    return FitnessResult(total=summary.dy_mm / scale_mm, components={'dy_mm': summary.dy_mm})\n"
    )
    gait = tmp_path / "g.json"
    save_gait(Gait([[10] * 9] * 18), gait)
    report = json.loads(hexlab("score", gait, "--plugin", plugin, "--json").stdout)
    assert "forward" in report["strategies"]
    out = tmp_path / "run"
    hexlab("evolve", "--strategy", "forward", "--plugin", plugin, "--param", "scale_mm=2",
           "--generations", "2", *SMALL, "--out", out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["strategy"] == {"name": "forward", "params": {"scale_mm": 2.0}}
    # the record lists the plugin as data: resume needs it named, show works without it
    line = one_line_error(hexlab("resume", out, "--generations", "4", "--quiet", check=False))
    assert "'forward'" in line and "--plugin" in line and str(plugin) in line
    assert "not registered" in hexlab("show", out).stdout
    hexlab("resume", out, "--generations", "4", "--quiet", "--plugin", plugin)
    shown = json.loads(hexlab("show", out, "--json", "--plugin", plugin).stdout)
    assert shown["generation"] == 4 and "dy_mm" in shown["best_components"]


def test_records_never_execute_plugins(tmp_path):
    """A plugin planted in a run's manifest or a study's study.json is never imported."""
    marker = tmp_path / "executed"
    evil = tmp_path / "evil.py"
    evil.write_text(f"open({str(marker)!r}, 'w').write('ran')\n")
    out = tmp_path / "run"
    hexlab("evolve", "--generations", "2", *SMALL, "--out", out)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["plugins"] = [str(evil)]
    (out / "manifest.json").write_text(json.dumps(manifest))
    hexlab("show", out, check=False)
    hexlab("resume", out, "--generations", "3", "--quiet", check=False)
    study = tmp_path / "study"
    hexlab("sweep", "--strategies", "paper", "--seeds", "1", "--generations", "1", "--set", "population_size=8",
           "--workers", "1", "--quiet", "--out", study)
    doc = json.loads((study / "study.json").read_text())
    doc["plugins"] = [str(evil)]
    (study / "study.json").write_text(json.dumps(doc))
    hexlab("report", study, "--out", tmp_path / "r.html", check=False)
    assert not marker.exists()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["evolve", "--strategy", "fastest", "--out", "{tmp}/x"], "valid strategies"),
        (["evolve", "--param", "target_cm=3", "--out", "{tmp}/x"], "valid parameters"),
        (["evolve", "--generations", "-3", "--out", "{tmp}/x"], "non-negative integer"),
        (["evolve", "--population", "1", "--out", "{tmp}/x"], "--population must be an integer >= 2, got 1"),
        (["resume", "{tmp}/nothing"], "run folder not found"),
        (["show", "{tmp}"], "run manifest not found"),
        (["score", "{tmp}/missing.csv"], "missing.csv"),
    ],
)
def test_bad_input_gives_one_line(tmp_path, args, needle):
    line = one_line_error(hexlab(*[a.format(tmp=tmp_path) for a in args], check=False))
    assert needle in line


def test_existing_run_is_not_overwritten(tmp_path):
    out = tmp_path / "run"
    hexlab("evolve", "--generations", "1", *SMALL, "--out", out)
    assert "already holds a run" in one_line_error(hexlab("evolve", "--generations", "1", *SMALL, "--out", out, check=False))
    hexlab("evolve", "--generations", "1", *SMALL, "--out", out, "--force")


@pytest.mark.skipif(os.name != "posix", reason="SIGINT delivery")
def test_ctrl_c_saves_and_prints_resume_hint(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexlab", "evolve", "--generations", "100000", "--checkpoint-every", "5",
         "--seed", "2", "--quiet", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    def checkpointed_generation() -> int:
        try:  # checkpoints are written atomically: a file that exists is complete
            return json.loads((out / "checkpoint.json").read_text())["state"]["generation"]
        except FileNotFoundError:
            return -1

    deadline = time.time() + 120
    while checkpointed_generation() < 5 and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "hexlab resume" in err and "Traceback" not in err
    checkpoint = json.loads((out / "checkpoint.json").read_text())
    assert checkpoint["status"] == "interrupted" and checkpoint["state"]["generation"] >= 5
    assert f"generations 0..{checkpoint['state']['generation']} are saved" in err
    rows = Path(out / "generations.jsonl").read_text().splitlines()
    assert len(rows) == checkpoint["state"]["generation"] + 1 == checkpoint["log"]["rows"]
