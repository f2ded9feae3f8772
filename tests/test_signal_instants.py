"""A signal at every instant where a record's state changes leaves a record that resumes to the straight run.

Deterministic, not a random loop: a first run lists the line events of the code that changes a
record's state in memory during one step (a GA generation's log append and observation; a
MAP-Elites iteration), then one run per event sends this process SIGINT exactly there
(``sys.settrace``). Each interrupted run must save a consistent record whose resume gives the
straight run's log and population (or archive), byte for byte.
"""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

import numpy as np
import pytest

from hexlab.evolution import GAConfig
from hexlab.runs import LOG, Run, _Log, read_record, read_state

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")


class Instants:
    """Line events of ``codes`` (code objects), counted from the start of the process's run of them."""

    def __init__(self, codes, fire_at: int | None = None, signum: int = signal.SIGINT) -> None:
        self.codes = set(codes)
        self.fire_at = fire_at
        self.signum = signum
        self.events: list[tuple[str, int, object]] = []

    def __enter__(self):
        sys.settrace(self._global)
        return self

    def __exit__(self, *exc):
        sys.settrace(None)

    def _global(self, frame, event, arg):
        return self._local if frame.f_code in self.codes else None

    def _local(self, frame, event, arg):
        if event == "line":
            if len(self.events) == self.fire_at:
                os.kill(os.getpid(), self.signum)
            self.events.append((frame.f_code.co_name, frame.f_lineno, self.where(frame)))
        return self._local

    @staticmethod
    def where(frame):
        """The step the frame works on (to pick one step's events from the first run)."""
        record = frame.f_locals.get("self")
        state = getattr(record, "state", None)
        ill = getattr(record, "illumination", record if hasattr(record, "iteration") else None)
        if state is not None:
            return ("generation", state.generation)
        if ill is not None and hasattr(ill, "iteration"):
            return ("iteration", ill.iteration)
        return None


def deterministic_log(run_dir: Path):
    return [{k: v for k, v in json.loads(line).items() if k != "wall_time_s"}
            for line in (run_dir / LOG).read_text().splitlines()]


GA_CODES = [Run._advance.__code__, Run._observe.__code__, _Log.append.__code__]


def new_run(out: Path) -> Run:
    return Run.create(out, config=GAConfig(population_size=8, generations=6), seed=4, checkpoint_every=2)


@pytest.fixture(scope="module")
def ga_instants(tmp_path_factory):
    """The straight run, and the indices of the line events while generation 3 is taken into the record."""
    out = tmp_path_factory.mktemp("straight") / "run"
    with Instants(GA_CODES) as seen:
        new_run(out).execute()
    # from the first line that observes generation 3 to the yield that hands it on
    start = next(i for i, e in enumerate(seen.events) if e[0] == "_observe" and e[2] == ("generation", 2))
    end = next(i for i, e in enumerate(seen.events) if i > start and e[0] == "_advance" and e[2] == ("generation", 3))
    return deterministic_log(out), read_state(out), list(range(start, end + 2))


def test_the_ga_instants_cover_the_log_append(ga_instants):
    _, _, window = ga_instants
    assert len(window) >= 8  # _advance's lines, _observe's and each line of _Log.append


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_at_every_instant_of_a_generation_leaves_a_record_that_resumes_exactly(tmp_path, ga_instants,
                                                                                       signum):
    from hexlab.cli import _signalled

    log, final, window = ga_instants
    old = {s: signal.signal(s, _signalled) for s in (signal.SIGTERM, signal.SIGHUP)}  # as the CLI turns them
    try:
        for k in window if signum == signal.SIGINT else window[len(window) // 2:len(window) // 2 + 2]:
            out = tmp_path / f"k{k}" / "run"
            run = new_run(out)
            with pytest.raises(KeyboardInterrupt):
                with Instants(GA_CODES, fire_at=k, signum=signum):
                    run.execute()
            record = read_record(out)  # consistent: the log holds what the checkpoint vouches for
            assert record["status"] == "interrupted" and len(record["history"]) == record["generation"] + 1
            assert record["generation"] in (2, 3, 4), k
            done = Run.open(out).execute()
            assert deterministic_log(out) == log, k
            np.testing.assert_array_equal(done.population, final.population)
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


# ------------------------------------------------------------------ maps


def _map_codes():
    from hexlab.illumination import Illumination
    from hexlab.illumination_record import IlluminationRun

    return [IlluminationRun._advance.__code__, Illumination.step.__code__]


def new_map(out: Path):
    from hexlab.illumination import IlluminationConfig
    from hexlab.illumination_record import IlluminationRun

    return IlluminationRun.create(out, IlluminationConfig(evaluations=160, batch_size=20), seed=5, checkpoint_every=2,
                                  command=["test"])


@pytest.fixture(scope="module")
def map_instants(tmp_path_factory):
    pytest.importorskip("ribs")
    out = tmp_path_factory.mktemp("straight_map") / "map"
    with Instants(_map_codes()) as seen:
        new_map(out).execute()
    start = next(i for i, e in enumerate(seen.events) if e[0] == "step" and e[2] == ("iteration", 2))
    end = next(i for i, e in enumerate(seen.events) if i > start and e[0] == "_advance" and e[2] == ("iteration", 3))
    return (out / "archive.npz").read_bytes(), _counters(out), list(range(start, end + 2))


def _counters(out: Path):
    from hexlab.illumination_record import read_history

    frame = read_history(out)
    return frame.drop(columns="elapsed_s").to_dict("list")


def test_a_signal_at_every_instant_of_a_map_iteration_leaves_a_map_that_resumes_exactly(tmp_path, map_instants):
    from hexlab.illumination_record import IlluminationRun, read_illumination

    archive, counters, window = map_instants
    assert len(window) >= 8
    for k in window:
        out = tmp_path / f"k{k}" / "map"
        run = new_map(out)
        with pytest.raises(KeyboardInterrupt):
            with Instants(_map_codes(), fire_at=k):
                run.execute()
        saved = read_illumination(out)
        assert saved["status"] == "interrupted" and saved["evaluations"] == 20 * saved["iteration"], k
        IlluminationRun.open(out).execute()
        assert (out / "archive.npz").read_bytes() == archive, k  # before: a batch the counters did not count
        assert _counters(out) == counters, k
