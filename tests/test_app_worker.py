"""The app's evolution worker process dies (killed, out of memory): every session is told what happened."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import pytest

pytest.importorskip("streamlit")

import hexlab  # noqa: E402
from hexlab.errors import HexlabError  # noqa: E402
from hexlab.evolution import GAConfig  # noqa: E402
from hexlab.readings import resolve  # noqa: E402
from hexlab.runs import Run, read_record  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "apps"))
import common  # noqa: E402  (apps/common.py)


def test_every_session_is_told_when_the_worker_process_dies_and_a_new_one_takes_new_runs(tmp_path):
    worker = common._Worker()
    base = dict(strategy="paper", seed=1, config=GAConfig(population_size=8, generations=100_000).to_dict(),
                robot=hexlab.default_robot().to_dict(), readings=resolve(), reuse=False)
    for job in (1, 2):  # two sessions' evolutions in the one worker
        worker.request(op="start", id=job, folder=str(tmp_path / f"run{job}"), **base)
        worker.request(op="advance", id=job, budget_s=0.05)
    first = worker.proc
    first.send_signal(signal.SIGKILL)  # as the kernel's out-of-memory killer would
    first.wait()
    for job in (1, 2):  # before: "unknown job or request 1", for every session
        with pytest.raises(HexlabError) as info:
            worker.request(op="advance", id=job, budget_s=0.05)
        message = str(info.value)
        assert "was stopped by signal 9" in message and f"run{job}" in message and "last save stands" in message
    assert worker.request(op="stop", id=2) == {"ok": True}  # a Stop click: nothing left to stop
    worker.request(op="start", id=3, folder=str(tmp_path / "run3"), **base)  # a new run: a new process
    assert worker.proc is not first and worker.request(op="advance", id=3, budget_s=0.05)["ok"]
    with pytest.raises(HexlabError, match="was stopped by signal 9"):  # the old job stays told, not unknown
        worker.request(op="advance", id=1, budget_s=0.05)
    worker.request(op="stop", id=3)
    for job in (1, 2):  # the dead worker's folders are free and their records consistent: they go on
        read_record(tmp_path / f"run{job}")
        Run.open(tmp_path / f"run{job}").close()
    worker.proc.stdin.close()
    worker.proc.wait(timeout=60)
