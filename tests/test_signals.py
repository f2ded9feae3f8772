"""Every exit saves: SIGTERM and SIGHUP like Ctrl-C, SIGKILL at any moment, a killed sweep leaves no orphans."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexlab.runs import CHECKPOINT, LOG, read_record

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
EVOLVE = [sys.executable, "-m", "hexlab", "evolve", "--population", "10", "--seed", "6", "--quiet",
          "--checkpoint-every", "3"]


def checkpointed(out: Path) -> int:
    try:
        return json.loads((out / CHECKPOINT).read_text())["state"]["generation"]
    except (FileNotFoundError, ValueError):
        return -1


def wait_for(predicate, timeout=120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def deterministic_log(run_dir: Path):
    return [{k: v for k, v in json.loads(line).items() if k != "wall_time_s"}
            for line in (run_dir / LOG).read_text().splitlines()]


@pytest.fixture(scope="module")
def straight_long(tmp_path_factory):
    """300 generations: an interrupted run on a fast machine may pass generation 30 before its signal."""
    out = tmp_path_factory.mktemp("straight_long") / "run"
    subprocess.run([*EVOLVE, "--generations", "300", "--out", str(out)], check=True, capture_output=True)
    return deterministic_log(out)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight") / "run"
    subprocess.run([*EVOLVE, "--generations", "30", "--out", str(out)], check=True, capture_output=True)
    return deterministic_log(out)


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)])
def test_termination_signals_save_like_ctrl_c(tmp_path, straight_long, signum, code):
    out = tmp_path / "run"
    proc = subprocess.Popen([*EVOLVE, "--generations", "100000", "--out", str(out)], stderr=subprocess.PIPE,
                            text=True)
    assert wait_for(lambda: checkpointed(out) >= 3)
    time.sleep(0.2)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err and f"hexlab resume {out}" in err
    record = read_record(out)
    assert record["status"] == "interrupted"
    assert f"generations 0..{record['generation']} are saved" in err
    assert not list(out.glob(".*.tmp"))
    assert record["generation"] < 300, "signalled too late to test the resume"
    resumed = subprocess.run([sys.executable, "-m", "hexlab", "resume", str(out), "--generations", "300", "--quiet"],
                             capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert deterministic_log(out) == straight_long


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)])
def test_illuminate_saves_on_every_termination_signal_with_its_own_exit_code(tmp_path, signum, code):
    from hexlab.illumination_record import read_illumination

    out = tmp_path / "map"
    proc = subprocess.Popen([sys.executable, "-m", "hexlab", "illuminate", "--evaluations", "100000000",
                             "--batch-size", "20", "--checkpoint-every", "2", "--seed", "3", "--quiet",
                             "--out", str(out)], stderr=subprocess.PIPE, text=True)
    assert wait_for(lambda: (out / "checkpoint.json").exists())
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err and f"Resume with: hexlab illuminate --resume {out}" in err
    assert read_illumination(out)["status"] == "interrupted"


def test_repeated_ctrl_c_during_the_save_still_saves_consistently(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([*EVOLVE, "--generations", "100000", "--out", str(out)], stderr=subprocess.PIPE,
                            text=True)
    assert wait_for(lambda: checkpointed(out) >= 3)
    for _ in range(3):
        proc.send_signal(signal.SIGINT)
        time.sleep(0.002)
    _, err = proc.communicate(timeout=120)
    # 130 when the save's handler ends the run; -2 when a later Ctrl-C arrives after the save, once
    # the default disposition is back (as a shell's third Ctrl-C does). Either way the record holds.
    assert proc.returncode in (130, -2) and "Traceback" not in err
    record = read_record(out)
    if "are saved" in err:
        assert f"generations 0..{record['generation']} are saved" in err
    assert not list(out.glob(".*.tmp"))


@pytest.mark.parametrize("delay", [0.0, 0.6, 1.5])
def test_sigkill_at_any_moment_then_resume_equals_a_straight_run(tmp_path, straight, delay):
    """Killed before the first checkpoint (delay 0), or between checkpoints: one command continues it."""
    out = tmp_path / "run"
    proc = subprocess.Popen([*EVOLVE, "--generations", "30", "--out", str(out)], stderr=subprocess.PIPE)
    assert wait_for(lambda: (out / "manifest.json").exists())
    time.sleep(delay)
    proc.kill()
    proc.wait()
    again = subprocess.run([sys.executable, "-m", "hexlab", "resume", str(out), "--quiet"], capture_output=True,
                           text=True)
    assert again.returncode == 0, again.stderr
    assert deterministic_log(out) == straight


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(p) for p in text.split()]


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs /proc")
def test_killed_sweep_leaves_no_orphan_workers_and_resumes(tmp_path):
    out = tmp_path / "study"
    args = [sys.executable, "-m", "hexlab", "sweep", "--strategies", "distance,paper", "--seeds", "1",
            "--generations", "100000", "--set", "population_size=10", "--workers", "2", "--checkpoint-every", "5",
            "--quiet", "--out", str(out)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    runs = [out / "runs" / "distance-seed001", out / "runs" / "paper-seed001"]
    assert wait_for(lambda: all(checkpointed(r) >= 5 for r in runs), timeout=180)
    workers = [c for c in _children(proc.pid) if _alive(c)]
    workers += [g for c in workers for g in _children(c)]
    assert workers
    proc.kill()  # SIGKILL: no handler runs in the parent
    proc.wait()
    assert wait_for(lambda: not any(_alive(w) for w in workers), timeout=60), "orphan workers left running"
    for run in runs:  # the workers saved their runs on the way out
        assert read_record(run)["status"] == "interrupted"
    # the sweep continues with a small budget: the same command with --generations
    again = subprocess.run([*args[:9], "12", *args[10:]], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr


CLUSTER = """
import sys, time
from distributed import LocalCluster
if __name__ == "__main__":
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        print(cluster.scheduler_address, flush=True)
        sys.stdin.read()  # until the test closes our stdin
"""


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs /proc")
def test_killed_sweep_leaves_no_run_going_on_dask_workers(tmp_path):
    """`kill -9` of a sweep on a Dask cluster: its runs on the workers save and stop; the cluster serves the rerun.

    The Dask worker processes belong to the cluster (started apart from the sweep, possibly on
    other machines), so they stay up; what must not survive is the sweep's work on them.
    """
    distributed = pytest.importorskip("distributed")
    (tmp_path / "cluster.py").write_text(CLUSTER)
    cluster = subprocess.Popen([sys.executable, str(tmp_path / "cluster.py")], stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, cwd=tmp_path)
    try:
        address = cluster.stdout.readline().strip()
        assert address.startswith("tcp://127.0.0.1:")
        out = tmp_path / "study"
        args = [sys.executable, "-m", "hexlab", "sweep", "--strategies", "distance,paper", "--seeds", "1",
                "--generations", "100000", "--set", "population_size=10", "--scheduler", address,
                "--checkpoint-every", "5", "--quiet", "--out", str(out)]
        proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
        runs = [out / "runs" / "distance-seed001", out / "runs" / "paper-seed001"]
        assert wait_for(lambda: all(checkpointed(r) >= 5 for r in runs), timeout=180)
        proc.kill()  # SIGKILL: the client vanishes without a word to the scheduler
        proc.wait()

        def stopped() -> bool:
            try:
                return all(read_record(r)["status"] == "interrupted" for r in runs)
            except Exception:  # a save in progress
                return False

        assert wait_for(stopped, timeout=120), "the sweep's runs kept going on the Dask worker"
        with distributed.Client(address, timeout=30) as client:
            assert wait_for(lambda: not any(client.processing().values()), timeout=60)
            assert len(client.scheduler_info()["workers"]) == 1  # the cluster's worker is still there
        progress = [checkpointed(r) for r in runs]
        time.sleep(1.0)  # nothing writes them any more
        assert [checkpointed(r) for r in runs] == progress
        again = subprocess.run([*args[:9], "12", *args[10:]], capture_output=True, text=True, timeout=300)
        assert again.returncode == 0, again.stderr
        assert all(read_record(r)["status"] == "finished" for r in runs)
    finally:
        cluster.stdin.close()
        try:
            cluster.wait(timeout=60)
        except subprocess.TimeoutExpired:
            cluster.kill()
            cluster.wait()
