"""Studies: a grid of GA runs (strategies x seeds x settings) and its long-format tables.

A study folder::

    studies/x/
      study.json           the grid: strategies, seeds, settings axes, base GA config
      runs/<run_id>/       one hexlab run record per grid point (see hexlab.runs)
      runs.parquet         a row per run: settings, outcome, behaviour of the best gait
      generations.parquet  a row per run per generation (GenerationStats columns)

The grid is ``strategies x settings axes x seeds``; every strategy gets the
**same seeds**, so runs can be compared pair by pair. A settings axis is a GA
field (``population_size=50,100``), a strategy parameter of one strategy
(``paper.target_weight=0.5,0.75``) or a parameter name shared by several strategies
(``target_mm=1500``: every selected strategy that has it). A strategy-qualified axis
multiplies only that strategy's runs.

Running a sweep again skips finished runs, resumes interrupted ones from their
checkpoint (:meth:`hexlab.runs.Run.open`) and starts the missing ones, so an
interrupted sweep loses at most the generations since each running run's last
checkpoint. Runs execute in parallel in worker processes (one numba thread each)
or on a Dask cluster; results do not depend on where a run executed, only the
wall-time columns (:data:`WALL_TIME_COLUMNS`) differ.

Typical use::

    spec = StudySpec.build(["distance", "paper"], seeds=range(1, 11), generations=700)
    result = run_study("studies/x", spec, workers=2)
    runs, generations = read_study("studies/x")
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import re
import signal
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from hexlab.errors import InvalidInputError, RunRecordError
from hexlab.evolution import GAConfig, GenerationStats
from hexlab.fileio import (argument_value, atomic_write_bytes, atomic_write_json, check_parents, decode_text,
                           folder_lock, printable, read_limited, strict_json)
from hexlab.trig import hypot_array

__all__ = [
    "RunSpec",
    "StudySpec",
    "RunOutcome",
    "StudyResult",
    "parse_seeds",
    "parse_setting",
    "execute_run",
    "run_study",
    "build_tables",
    "read_study",
    "verify_study",
    "behaviour_metrics",
    "WALL_TIME_COLUMNS",
]

STUDY_FILE = "study.json"
RUNS_DIR = "runs"
#: A study committed without its run folders keeps each run's manifest and best gait here.
TRIMMED_DIR = "records"
RUNS_TABLE = "runs.parquet"
GENERATIONS_TABLE = "generations.parquet"
_STUDY_FORMAT = "hexlab-study"
#: Columns that depend on the machine and the load, not on the run's inputs.
WALL_TIME_COLUMNS = ("wall_time_s", "elapsed_s", "evaluations_per_s")
#: Cycles over which the best gait's path is extrapolated for the behaviour metrics.
BEHAVIOUR_CYCLES = 100
_GA_FIELDS = tuple(f.name for f in fields(GAConfig))
#: Most seeds a study takes (its grid is strategies x settings x seeds runs).
MAX_SEEDS = 10_000
#: Largest table a study folder may hold (bytes, read whole).
_MAX_TABLE_BYTES = 256 << 20


# ------------------------------------------------------------------ the grid


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"1-10"``, ``"1,2,5-7"`` -> sorted distinct seeds in ``0..MAX_SEED``, at most :data:`MAX_SEEDS` of them."""
    from hexlab.evolution import MAX_SEED

    seeds: set[int] = set()
    text = str(text)
    if len(text) > 1000:
        raise InvalidInputError(f"seeds: at most 1,000 characters, got {len(text):,}")
    for part in text.split(","):
        part = part.strip()
        match = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
        if not match:
            raise InvalidInputError(f"seeds: expected e.g. 1-10 or 1,2,5-7, got {printable(text, 60)!r}")
        low, high = int(match[1]), int(match[2] or match[1])
        if high < low:
            raise InvalidInputError(f"seeds: range {part!r} runs backwards")
        if high > MAX_SEED:
            raise InvalidInputError(f"seeds: a seed is at most 2**128 - 1 (39 digits), got {len(str(high))} digits")
        if high - low + 1 + len(seeds) > MAX_SEEDS:
            raise InvalidInputError(f"seeds: at most {MAX_SEEDS:,} seeds in a study, got more in {printable(text, 60)!r}")
        seeds.update(range(low, high + 1))
    return tuple(sorted(seeds))


def parse_setting(text: str) -> tuple[str, tuple[Any, ...]]:
    """``"KEY=V1,V2"`` -> ``(KEY, (V1, V2))``; values are parsed as JSON where they can be.

    Bounded like ``--param`` (:func:`hexlab.fileio.argument_value`): a value is at most 1,000
    characters, nested at most 32 deep, with integers of at most 20 digits.
    """
    key, sep, values = str(text).partition("=")
    key = key.strip()
    if not sep or not key or not values.strip():
        raise InvalidInputError(f"setting: expected KEY=VALUE[,VALUE...], got {printable(text, 80)!r}")
    return key, tuple(argument_value(v.strip(), f"--set {printable(key, 40)}") for v in values.split(","))


@dataclass(frozen=True)
class RunSpec:
    """One grid point: a run of ``strategy`` with ``seed`` and these settings.

    Attributes:
        run_id: folder name under ``runs/``, e.g. ``paper-seed003``.
        strategy: registered fitness strategy.
        seed: GA seed.
        config: the full :class:`GAConfig` as a dict.
        params: strategy parameter overrides (not defaults).
        axes: grid-axis key -> value for this run (e.g. ``{"population_size": 50}``).
        readings: the full set of the paper's readings of this run (:mod:`hexlab.readings`).
    """

    run_id: str
    strategy: str
    seed: int
    config: Mapping[str, Any]
    params: Mapping[str, Any]
    axes: Mapping[str, Any]
    readings: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in asdict(self).items()}


def _slug(value: Any) -> str:
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", str(value))


@dataclass(frozen=True)
class StudySpec:
    """The grid of a study. Build with :meth:`build`; :meth:`runs` expands it.

    Attributes:
        strategies: strategy names.
        seeds: the seeds, used for every strategy.
        config: base GA config (dict) before the axes apply.
        axes: ``(key, values)`` pairs; keys are GA fields, ``STRATEGY.PARAM`` or a shared ``PARAM``.
        checkpoint_every: run checkpoint interval in generations.
        plugins: strategy plugin modules or files.
        readings: the study's base readings (overrides of the defaults, e.g. a preset's);
            a reading that is also an axis takes the axis' values.
    """

    strategies: tuple[str, ...]
    seeds: tuple[int, ...]
    config: Mapping[str, Any]
    axes: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    checkpoint_every: int = 10
    plugins: tuple[str, ...] = ()
    robot_file: str | None = None  # every run's robot geometry file; None: the default robot
    readings: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def build(cls, strategies: Iterable[str], seeds: Iterable[int], *, generations: int | None = None,
              settings: Iterable[tuple[str, Sequence[Any]]] | Mapping[str, Any] = (), checkpoint_every: int = 10,
              plugins: Sequence[str] = (), config: GAConfig | None = None,
              robot_file: str | os.PathLike | None = None,
              readings: Mapping[str, Any] | None = None, preset: str | None = None) -> "StudySpec":
        """Validate and build a grid.

        Args:
            strategies: registered strategy names (at least one, no repeats).
            seeds: non-negative integers (at least one, no repeats).
            generations: generation budget of every run (default: ``config``'s, i.e. 700).
            settings: ``(key, values)`` grid axes, or a mapping key -> value(s). A key
                may be a reading (``motion_rule=paper,rigid``, ``beta_unit=mm``).
            config: base GA config (default: the paper's).
            robot_file: a robot TOML file every run uses (validated now; default robot if None).
            readings, preset: base readings of every run (:func:`hexlab.readings.resolve`).

        Raises:
            InvalidInputError: unknown strategy, setting or invalid value, naming it.
        """
        from hexlab.fitness import get_strategy, load_plugins

        load_plugins(list(plugins))
        strategies = tuple(strategies)
        if not strategies:
            raise InvalidInputError("strategies: expected at least one strategy name, got none")
        if len(set(strategies)) != len(strategies):
            raise InvalidInputError(f"strategies: each strategy once, got {', '.join(strategies)}")
        for name in strategies:
            get_strategy(name)
        seeds = tuple(seeds)
        if not seeds or len(set(seeds)) != len(seeds):
            raise InvalidInputError(f"seeds: expected distinct seeds, got {seeds!r}")
        for s in seeds:
            if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0:
                raise InvalidInputError(f"seeds: expected non-negative integers, got {s!r}")
        base = (config or GAConfig())
        if generations is not None:
            base = base.replace(generations=generations)
        if isinstance(settings, Mapping):
            settings = [(k, v if isinstance(v, (list, tuple)) else (v,)) for k, v in settings.items()]
        axes = []
        for key, values in settings:
            values = tuple(values)
            if not values:
                raise InvalidInputError(f"setting {key!r}: expected at least one value")
            if key in dict(axes):
                raise InvalidInputError(f"setting {key!r} given twice")
            if key == "generations" and generations is not None:
                raise InvalidInputError("setting 'generations': use --generations, not --set generations=")
            axes.append((key, values))
        if robot_file is not None:
            from hexlab.robot import load_robot

            load_robot(robot_file)  # a bad file fails here, naming the field, before any run starts
        from hexlab.readings import READINGS, resolve

        chosen = resolve(readings, preset)
        chosen = {k: v for k, v in chosen.items() if v != READINGS[k].default}
        spec = cls(strategies, tuple(int(s) for s in seeds), base.to_dict(), tuple(axes), int(checkpoint_every),
                   tuple(plugins), str(robot_file) if robot_file is not None else None, chosen)
        spec.runs()  # validates every grid point
        return spec

    def _targets(self, key: str) -> tuple[str, list[str]]:
        """Where a setting applies: ``("ga", [])`` or ``("param", [strategies])``."""
        from hexlab.fitness import get_strategy

        from hexlab.readings import reading_names

        if key in _GA_FIELDS:
            return "ga", []
        if key in reading_names("model"):
            return "reading", []
        name, dot, param = key.partition(".")
        if dot:
            if name not in self.strategies:
                raise InvalidInputError(f"setting {key!r}: strategy {name!r} is not in this study "
                                        f"({', '.join(self.strategies)})")
            if param not in get_strategy(name).defaults:
                raise InvalidInputError(f"setting {key!r}: strategy {name!r} has no parameter {param!r}; "
                                        f"valid: {', '.join(get_strategy(name).defaults)}")
            return "param", [name]
        having = [s for s in self.strategies if key in get_strategy(s).defaults]
        if not having:
            raise InvalidInputError(f"unknown setting {key!r}: not a GA setting ({', '.join(_GA_FIELDS)}) "
                                    f"nor a parameter of {', '.join(self.strategies)} (use STRATEGY.PARAM)")
        return "param", having

    def runs(self) -> list[RunSpec]:
        """Every grid point, in a fixed order: strategy, then axes, then seed."""
        from hexlab.fitness import get_strategy
        from hexlab.readings import READINGS, reading_names, resolve

        out: list[RunSpec] = []
        targets = {key: self._targets(key) for key, _ in self.axes}
        base = GAConfig.from_dict(self.config)
        base_readings = {**{k: getattr(base, k) for k in reading_names("ga")}, **self.readings}
        for strategy in self.strategies:
            mine = [(k, v) for k, v in self.axes if targets[k][0] in ("ga", "reading") or strategy in targets[k][1]]
            for combo in itertools.product(*(v for _, v in mine)):
                axes = dict(zip((k for k, _ in mine), combo))
                ga = {k: v for k, v in axes.items() if targets[k][0] == "ga"}
                params = {k.rpartition(".")[2]: v for k, v in axes.items() if targets[k][0] == "param"}
                readings = resolve({**base_readings, **{k: v for k, v in {**ga, **axes, **params}.items()
                                                        if k in READINGS}})
                ga.update({k: readings[k] for k in reading_names("ga")})
                config = GAConfig.from_dict({**self.config, **ga}).to_dict()
                get_strategy(strategy).resolve(params)  # validates types
                # only axes with several values name the folder; a fixed setting is in the manifest
                label = "".join(f"-{_slug(k.rpartition('.')[2])}={_slug(v)}" for k, v in axes.items()
                                if len(dict(self.axes)[k]) > 1)
                for seed in self.seeds:
                    out.append(RunSpec(f"{strategy}{label}-seed{seed:03d}", strategy, seed, config, params, axes,
                                       readings))
        ids = [r.run_id for r in out]
        if len(set(ids)) != len(ids):
            raise InvalidInputError("settings give two runs the same folder name; use distinct values")
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"strategies": list(self.strategies), "seeds": list(self.seeds), "config": dict(self.config),
                "axes": [[k, list(v)] for k, v in self.axes], "checkpoint_every": self.checkpoint_every,
                "plugins": list(self.plugins), **({"robot_file": self.robot_file} if self.robot_file else {}),
                "readings": dict(self.readings)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "study description") -> "StudySpec":
        """The grid of a ``study.json``, checked against the registries as :meth:`build` checks a new one.

        Its strategies must be registered (a plug-in strategy's plugin is never imported from
        the file: the caller loads it), its seeds, GA settings, axes and readings valid, and
        nothing is imported or run.

        Raises:
            RunRecordError: incomplete, of the wrong types, or naming what hexlab does not have.
        """
        from hexlab.readings import resolve

        def bad(what: str) -> RunRecordError:
            return RunRecordError(f"{where}: {printable(what, 300)}")

        try:
            spec = cls(tuple(data["strategies"]), tuple(data["seeds"]), dict(data["config"]),
                       tuple((k, tuple(v)) for k, v in data.get("axes", [])), data.get("checkpoint_every", 10),
                       tuple(data.get("plugins", [])), data.get("robot_file"), dict(data.get("readings", {})))
        except (KeyError, TypeError, ValueError) as err:
            raise bad(f"incomplete or invalid: {type(err).__name__} {err}") from None
        from hexlab.evolution import MAX_SEED

        if not spec.strategies or not all(isinstance(n, str) for n in spec.strategies) \
                or len(set(spec.strategies)) != len(spec.strategies):
            raise bad("strategies must be distinct strategy names")
        if not spec.seeds or len(spec.seeds) > MAX_SEEDS or any(
                isinstance(x, bool) or not isinstance(x, int) or not 0 <= x <= MAX_SEED for x in spec.seeds) \
                or len(set(spec.seeds)) != len(spec.seeds):
            raise bad(f"seeds must be 1..{MAX_SEEDS:,} distinct integers in 0..2**128 - 1")
        if isinstance(spec.checkpoint_every, bool) or not isinstance(spec.checkpoint_every, int) \
                or spec.checkpoint_every < 1:
            raise bad(f"checkpoint_every must be an integer >= 1, got {spec.checkpoint_every!r}")
        if not all(isinstance(x, str) for x in spec.plugins) or not isinstance(spec.robot_file, (str, type(None))):
            raise bad("plugins must be names and robot_file a file name")
        if not all(isinstance(k, str) for k, _ in spec.axes):
            raise bad("axes must be [name, [values]] pairs")
        from hexlab.fitness import strategy_names

        missing = [name for name in spec.strategies if name not in strategy_names()]
        if missing:
            recorded = f" (the study recorded the plugins {', '.join(spec.plugins)})" if spec.plugins else ""
            raise bad(f"unknown fitness strategy {missing[0]!r}: not registered here; if a plugin registers it, name "
                      f"it with --plugin FILE{recorded} (a record's plugins are never imported)")
        try:
            GAConfig.from_dict(spec.config)
            resolve(spec.readings)
            spec.runs()
        except (InvalidInputError, TypeError, ValueError, KeyError) as err:
            raise bad(str(err)) from None
        return spec


# ------------------------------------------------------------------ one run


@dataclass(frozen=True)
class RunOutcome:
    """What :func:`execute_run` did: ``action`` is ``skipped``, ``created`` or ``resumed``."""

    run_id: str
    action: str
    status: str
    generation: int
    best_fitness: float
    elapsed_s: float


def _matches(manifest: Mapping[str, Any], spec: RunSpec) -> str | None:
    """Why an existing run folder does not hold ``spec`` (``None``: it does)."""
    from hexlab.fitness import get_strategy
    from hexlab.readings import from_manifest

    if manifest.get("strategy", {}).get("name") != spec.strategy:
        return f"strategy {manifest.get('strategy', {}).get('name')!r} != {spec.strategy!r}"
    if manifest.get("seed") != spec.seed:
        return f"seed {manifest.get('seed')!r} != {spec.seed!r}"
    from hexlab.runs import apply_readings

    strategy = get_strategy(spec.strategy)
    if strategy.resolve(manifest.get("strategy", {}).get("params")) != apply_readings(
            spec.strategy, spec.params, spec.readings or None)[1]:
        return "strategy parameters differ"
    if spec.readings and from_manifest(manifest) != dict(spec.readings):
        return "readings differ"
    recorded = {k: v for k, v in GAConfig.from_dict(manifest.get("config", {})).to_dict().items() if k != "generations"}
    wanted = {k: v for k, v in spec.config.items() if k != "generations"}
    if recorded != wanted:
        return "GA settings differ"
    return None


class _SweepGone(KeyboardInterrupt):
    """The sweep that asked for a run on a Dask worker is gone: the run saves itself and stops."""


def execute_run(study_dir: str | os.PathLike, spec: RunSpec | Mapping[str, Any], checkpoint_every: int = 10,
                plugins: Sequence[str] = (), robot_file: str | None = None,
                wanted: Callable[[], bool] | None = None) -> RunOutcome:
    """Bring one run of a study to its end: skip it if finished, resume it, or start it.

    This is the unit of work sent to a worker process or a Dask worker; it only
    needs the study folder to be reachable (a shared file system for a cluster).

    Args:
        wanted: asked after every generation; once it says ``False`` the run is saved
            (status ``interrupted``) and the outcome's status is ``interrupted``.

    Raises:
        RunRecordError: the run folder holds a different run (other seed, strategy or settings).
    """
    from hexlab.fitness import load_plugins
    from hexlab.runs import MANIFEST, Run, read_record

    load_plugins(list(plugins))
    if isinstance(spec, Mapping):
        spec = RunSpec(**spec)
    out = Path(study_dir) / RUNS_DIR / spec.run_id
    config = GAConfig.from_dict(spec.config)
    run = None
    action = "created"
    if (out / MANIFEST).is_file():
        record = read_record(out)  # the manifest and the progress of its last checkpoint, checked
        why = _matches(record, spec)
        recorded_robot = record.get("robot", {}).get("file")
        if not why and recorded_robot != robot_file:
            why = f"robot file {recorded_robot!r} != {robot_file!r}"
        if why:
            raise RunRecordError(f"{out} holds a different run ({why}); remove it or use another study folder")
        done = record.get("status") == "finished" and (
            record.get("stop_reason") != "generations" or record.get("generation", -1) >= config.generations)
        if done:
            return RunOutcome(spec.run_id, "skipped", "finished", int(record["generation"]),
                              float(record["best_fitness"]), float(record["timings"]["elapsed_s"]))
        # resumed from its checkpoint, or restarted from its seed if none was saved
        run, action = Run.open(out, generations=config.generations), "resumed"
    if run is None:
        command = ["hexlab", "sweep", f"(study {Path(study_dir).name}, run {spec.run_id})"]
        run = Run.create(out, strategy=spec.strategy, strategy_params=dict(spec.params), config=config,
                         seed=spec.seed, checkpoint_every=checkpoint_every, command=command, overwrite=True,
                         plugins=list(plugins), robot_file=robot_file, readings=dict(spec.readings) or None)
    def check(_state) -> None:
        if not wanted():
            raise _SweepGone

    try:
        state = run.execute(check if wanted is not None else None)
    except _SweepGone:  # Run.execute saved it
        state = run.state
        return RunOutcome(spec.run_id, action, "interrupted", state.generation, state.best_fitness, state.elapsed_s)
    return RunOutcome(spec.run_id, action, "finished", state.generation, state.best_fitness, state.elapsed_s)


def _dask_execute(*task) -> RunOutcome:
    """:func:`execute_run` on a Dask worker, stopped once nobody wants its result.

    A Dask worker runs a task to its end even when the client that submitted it is gone
    (a sweep killed by ``kill -9``): the scheduler only marks the task cancelled. Each
    generation this checks the worker's own record of the task, so a run whose sweep died
    saves itself (status ``interrupted``) and frees the worker within one generation of
    the scheduler noticing; the same sweep command continues it.
    """
    from distributed import get_worker

    worker = get_worker()
    key = worker.get_current_task()

    def wanted() -> bool:
        task = worker.state.tasks.get(key)
        return task is not None and task.state not in ("cancelled", "released", "forgotten")

    return execute_run(*task, wanted=wanted)


# ------------------------------------------------------------------ the sweep


@dataclass
class StudyResult:
    """Outcome of :func:`run_study`: one :class:`RunOutcome` per run done now, and the wall time."""

    study_dir: Path
    outcomes: list[RunOutcome] = field(default_factory=list)
    wall_time_s: float = 0.0
    interrupted: bool = False

    def count(self, action: str) -> int:
        return sum(o.action == action for o in self.outcomes)


@contextmanager
def _environ(**values: str):
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


_WORKER_INTERRUPTED = False
_IN_TASK = False
_PARENT_PID: int | None = None
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", signal.SIGTERM))


def _parent_gone() -> bool:
    return _PARENT_PID is not None and os.getppid() != _PARENT_PID


def _worker_signal(signum, frame):
    """Ctrl-C, SIGTERM or SIGHUP in a worker: stop the current run (it saves itself), refuse queued ones.

    A second signal (the terminal's and the parent's forward) is ignored, so the
    interrupted run's save is not itself interrupted. An idle worker whose parent
    died (or that is told to terminate) just exits.
    """
    global _WORKER_INTERRUPTED
    if not _IN_TASK and (_parent_gone() or signum != signal.SIGINT):
        os._exit(128 + signum)
    if not _WORKER_INTERRUPTED:
        _WORKER_INTERRUPTED = True
        raise KeyboardInterrupt


def _die_with_parent(parent_pid: int) -> None:
    """Get SIGTERM when the sweep's process dies, even by SIGKILL: no orphan keeps running.

    Linux: ``prctl(PR_SET_PDEATHSIG)``; elsewhere (and as a backstop) a thread that
    watches the parent pid once a second.
    """
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass

    def watch() -> None:
        while not _parent_gone():
            time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGTERM)

    import threading

    threading.Thread(target=watch, name="hexlab-parent-watch", daemon=True).start()
    if _parent_gone():  # the parent died before prctl took effect
        os._exit(128 + signal.SIGTERM)


def _worker_init(parent_pid: int | None = None) -> None:
    """A worker's handlers, installed before the stop signals it was started with blocked are let in.

    The sweep starts its workers with Ctrl-C, SIGTERM and SIGHUP blocked (:func:`_local`), so
    a Ctrl-C during a worker's start-up (importing numpy and hexlab) waits here instead of
    printing a traceback from multiprocessing's bootstrap; once let in, it marks the worker
    interrupted (no task is taken) as one arriving later would.
    """
    global _PARENT_PID
    _PARENT_PID = parent_pid
    for signum in _STOP_SIGNALS:
        signal.signal(signum, _worker_signal)
    if parent_pid is not None:
        _die_with_parent(parent_pid)
    try:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, set(_STOP_SIGNALS))
    except KeyboardInterrupt:  # a Ctrl-C held since start-up: the worker refuses its tasks
        pass


def _worker_execute(*task) -> RunOutcome:
    global _IN_TASK
    if _WORKER_INTERRUPTED:
        raise KeyboardInterrupt
    _IN_TASK = True
    try:
        return execute_run(*task)
    except KeyboardInterrupt:
        if _parent_gone():  # the run saved itself; nobody is left to report to
            os._exit(128 + signal.SIGTERM)
        raise
    finally:
        _IN_TASK = False


def _local(tasks, workers: int):
    """Yield outcomes of ``tasks`` (argument tuples of execute_run) from ``workers`` processes."""
    if workers == 1:
        for task in tasks:
            yield execute_run(*task)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn, not fork: numba's OpenMP threads do not survive a fork. Children inherit
    # this environment, so each worker runs numba on one thread (no oversubscription).
    with _environ(NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1"):
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_worker_init, initargs=(os.getpid(),))
        try:
            futures = _submit_blocked(pool, tasks)
            for future in as_completed(futures):
                yield future.result()
        except BaseException as err:
            if isinstance(err, KeyboardInterrupt):  # e.g. `kill -INT` of this process only: tell the workers
                for process in list(getattr(pool, "_processes", {}).values()):
                    if process.is_alive():
                        os.kill(process.pid, signal.SIGINT)
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)


def _submit_blocked(pool, tasks) -> list:
    """Submit ``tasks`` with the stop signals blocked: the worker processes started now inherit the mask.

    A terminal's Ctrl-C goes to the whole process group; a worker still importing would print
    multiprocessing's traceback (26 of 80 Ctrl-Cs at start-up did). Blocked, it waits for the
    worker's handlers (:func:`_worker_init`); this process gets its own as soon as the mask
    is restored. multiprocessing's resource tracker unblocks SIGINT and SIGTERM after it
    starts, so it is started first.
    """
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, set(_STOP_SIGNALS))
    try:
        return [pool.submit(_worker_execute, *task) for task in tasks]
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _dask(tasks, scheduler, timeout_s: float = 10.0):
    """Yield outcomes from a Dask cluster: ``scheduler`` is an address or a ``distributed.Client``."""
    from hexlab.extras import require

    require("studies", "--scheduler (a Dask cluster)")
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler, timeout=timeout_s) if own else scheduler
    except (OSError, TimeoutError, ValueError) as err:
        raise InvalidInputError(f"cannot connect to the Dask scheduler {scheduler!r}: {err}") from None
    try:
        futures = [client.submit(_dask_execute, *task, pure=False, key=f"hexlab-run-{task[1]['run_id']}-{os.getpid()}")
                   for task in tasks]
        for future in as_completed(futures):
            yield future.result()
    finally:
        if own:
            client.close()


def run_study(study_dir: str | os.PathLike, spec: StudySpec, *, workers: int | None = None, scheduler=None,
              on_outcome: Callable[[RunOutcome, int, int], None] | None = None,
              connect_timeout_s: float = 10.0) -> StudyResult:
    """Run every grid point of ``spec`` in ``study_dir`` that is not finished, then write the tables.

    Args:
        study_dir: the study folder (created if needed). If it already holds a study,
            that study's runs are reused where they match (finished ones are skipped).
        workers: local worker processes (default: the number of CPUs; 1 runs in this process).
        scheduler: a Dask scheduler address (``tcp://host:port``) or ``distributed.Client``;
            runs go to the cluster instead of local processes.
        on_outcome: called as ``on_outcome(outcome, done, total)`` after each run.
        connect_timeout_s: how long to wait for the Dask scheduler.

    Returns:
        A :class:`StudyResult`. On Ctrl-C the tables of the runs so far are written,
        ``interrupted`` is set and :class:`KeyboardInterrupt` propagates.
    """
    study_dir = Path(study_dir)
    if study_dir.exists() and not study_dir.is_dir():
        raise InvalidInputError(f"study folder must be a folder, got the file {study_dir}")
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError(f"workers must be an integer >= 1, got {workers!r}")
    runs = spec.runs()
    with folder_lock(study_dir, "study"):  # one sweep per study folder (each run is locked by its writer too)
        return _run_study_locked(study_dir, spec, runs, workers, scheduler, on_outcome, connect_timeout_s)


def _run_study_locked(study_dir, spec, runs, workers, scheduler, on_outcome, connect_timeout_s) -> StudyResult:
    doc = {"format": _STUDY_FORMAT, "version": 1, **spec.to_dict(), "runs": [r.run_id for r in runs]}
    sessions = _check_before_writing(study_dir, spec, runs)
    if sessions:  # keep the record of earlier sessions
        doc["sessions"] = sessions
    atomic_write_json(study_dir / STUDY_FILE, doc, root=study_dir, what="study description")
    tasks = [(str(study_dir), r.to_dict(), spec.checkpoint_every, list(spec.plugins), spec.robot_file) for r in runs]
    result = StudyResult(study_dir)
    start = time.perf_counter()
    stream = _dask(tasks, scheduler, connect_timeout_s) if scheduler is not None else _local(tasks, min(workers, len(tasks)))
    try:
        for outcome in stream:
            result.outcomes.append(outcome)
            if on_outcome is not None:
                on_outcome(outcome, len(result.outcomes), len(tasks))
    except KeyboardInterrupt:
        result.interrupted = True
        raise
    finally:
        result.wall_time_s = time.perf_counter() - start
        _record_session(study_dir, result)
        build_tables(study_dir)
    return result


def _check_before_writing(study_dir: Path, spec: StudySpec, runs: Sequence[RunSpec]) -> list:
    """Check the folder before a sweep writes anything in it; the earlier sweeps' sessions.

    A study there must be readable, and every run of this grid that has a folder must be
    the same run (seed, strategy, settings, readings, robot) with a consistent record; the
    grid may add runs to the study but not leave out runs it has recorded. Otherwise one
    line, and nothing is written (``study.json`` and the tables are the earlier sweep's).
    """
    from hexlab.runs import MANIFEST, read_record

    sessions: list = []
    if os.path.lexists(study_dir / STUDY_FILE):
        old = read_spec_doc(study_dir)
        sessions = old.get("sessions", [])
        wanted = {r.run_id for r in runs}
        kept = [rid for rid in old.get("runs", []) if isinstance(rid, str) and rid not in wanted
                and os.path.lexists(study_dir / RUNS_DIR / rid)]
        if kept:
            raise RunRecordError(f"{study_dir} holds a study with {len(kept)} recorded run(s) this grid leaves out "
                                 f"({', '.join(printable(k, 60) for k in kept[:3])}{', ...' if len(kept) > 3 else ''});"
                                 f" a sweep can add runs to a study but not drop them: give the study's own grid, or "
                                 f"use another --out (nothing was written)")
    if os.path.lexists(study_dir / RUNS_DIR):
        check_parents(study_dir, study_dir / RUNS_DIR / "x", "run folder", RunRecordError)
    for r in runs:
        out = study_dir / RUNS_DIR / r.run_id
        if not os.path.lexists(out):
            continue
        if os.path.islink(out) or not out.is_dir():
            raise RunRecordError(f"{out} is not a folder of the study (a link or a file); remove it (nothing was "
                                 f"written)")
        if not os.path.lexists(out / MANIFEST):
            continue  # made, then killed before its manifest: the sweep starts it
        record = read_record(out)
        why = _matches(record, r)
        recorded_robot = record.get("robot", {}).get("file")
        if not why and recorded_robot != spec.robot_file:
            why = f"robot file {recorded_robot!r} != {spec.robot_file!r}"
        if why:
            raise RunRecordError(f"{out} holds a different run ({why}); remove it or use another study folder "
                                 f"(nothing was written)")
    return sessions


def _record_session(study_dir: Path, result: StudyResult) -> None:
    doc = read_spec_doc(study_dir)
    doc.setdefault("sessions", []).append({
        "wall_time_s": round(result.wall_time_s, 3), "interrupted": result.interrupted,
        "created": result.count("created"), "resumed": result.count("resumed"), "skipped": result.count("skipped"),
    })
    atomic_write_json(study_dir / STUDY_FILE, doc, root=study_dir, what="study description")


# ------------------------------------------------------------------ tables


def read_spec(study_dir: str | os.PathLike) -> StudySpec:
    """The :class:`StudySpec` recorded in a study folder, checked (:meth:`StudySpec.from_dict`)."""
    doc = read_spec_doc(study_dir)
    spec = StudySpec.from_dict(doc, str(Path(study_dir) / STUDY_FILE))
    if doc.get("runs", [r.run_id for r in spec.runs()]) != [r.run_id for r in spec.runs()]:
        raise RunRecordError(f"{Path(study_dir) / STUDY_FILE}: its list of runs is not the runs of its grid "
                             f"(edited?)")
    return spec


def read_spec_doc(study_dir: str | os.PathLike) -> dict[str, Any]:
    """``study.json`` as a dict (the grid, its run ids and the sweep sessions)."""
    study_dir = Path(study_dir)
    path = study_dir / STUDY_FILE
    if not os.path.lexists(path):
        raise RunRecordError(f"not a hexlab study (no {STUDY_FILE}): {study_dir}")
    data = read_limited(path, 16 << 20, "study description", RunRecordError, root=study_dir)
    doc = strict_json(decode_text(data, str(path), RunRecordError), str(path), RunRecordError, max_int_digits=40)
    if not isinstance(doc, dict) or doc.get("format") != _STUDY_FORMAT:
        raise RunRecordError(f"{path} is not a hexlab study description")
    sessions = doc.get("sessions", [])
    if not isinstance(sessions, list) or not all(
            isinstance(x, dict) and not isinstance(x.get("wall_time_s", 0.0), bool)
            and isinstance(x.get("wall_time_s", 0.0), (int, float)) and x.get("wall_time_s", 0.0) >= 0
            for x in sessions):
        raise RunRecordError(f"{path}: sessions must be a list of {{wall_time_s: seconds, ...}}")
    if not isinstance(doc.get("runs", []), list):
        raise RunRecordError(f"{path}: runs must be a list of run names")
    return doc


def behaviour_metrics(summary, cycles: int = BEHAVIOUR_CYCLES) -> dict[str, np.ndarray]:
    """Behaviour of ``B`` gaits from their :class:`~hexlab.summary.CycleSummary`, as ``(B,)`` arrays.

    ======================  ======  ===================================================
    key                     unit    meaning
    ======================  ======  ===================================================
    direction_deg           deg     direction of travel from straight ahead (left +)
    heading_change_deg      deg     heading change per cycle (left +)
    curvature_per_m         1/m     path curvature ``dtheta / ds`` (0: straight line)
    steps                   1       feet lifted per cycle (the paper's alpha)
    height_std_mm           mm      body height standard deviation over a cycle
    slide_mm                mm      stance-foot slide per cycle (CycleSummary.slide_mm)
    rho_mm                  mm      distance moved per cycle
    end_x_mm, end_y_mm      mm      position after ``cycles`` cycles (eq. 16)
    lateral_drift_mm        mm      ``end_x_mm`` (right +): sideways error at the end
    distance_to_target_mm   mm      from the end to the paper's target (0, 1000)
    unstable_fraction       1       share of poses that would tip
    ======================  ======  ===================================================
    """
    from hexlab.summary import extrapolate_path

    rho = np.asarray(summary.rho_mm, dtype=np.float64)
    turn = np.deg2rad(np.asarray(summary.heading_change_deg, dtype=np.float64))
    end = extrapolate_path(summary, cycles)[:, -1]
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(rho > 0, np.abs(turn) / (rho / 1000.0), np.where(turn != 0, np.inf, 0.0))
    return {
        "direction_deg": np.asarray(summary.direction_deg, dtype=np.float64),
        "heading_change_deg": np.asarray(summary.heading_change_deg, dtype=np.float64),
        "curvature_per_m": curvature,
        "steps": np.asarray(summary.steps, dtype=np.float64),
        "height_std_mm": np.asarray(summary.height_std_mm, dtype=np.float64),
        "slide_mm": np.asarray(summary.slide_mm, dtype=np.float64),
        "rho_mm": rho,
        "end_x_mm": end[:, 0],
        "end_y_mm": end[:, 1],
        "lateral_drift_mm": end[:, 0],
        "distance_to_target_mm": hypot_array(end[:, 0], end[:, 1] - 1000.0),
        "unstable_fraction": np.asarray(summary.unstable_fraction, dtype=np.float64),
    }


def _json(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


def build_tables(study_dir: str | os.PathLike) -> tuple[Any, Any]:
    """(Re)write ``runs.parquet`` and ``generations.parquet`` from the run folders; return both.

    Runs of the grid that have no record yet are left out; unfinished runs are
    included with their ``status``. Row order is the grid's order, so the tables
    are identical for identical runs wherever they executed (apart from
    :data:`WALL_TIME_COLUMNS`).
    """
    study_dir = Path(study_dir)
    runs, generations, _ = _tables(study_dir, read_spec(study_dir))
    _write_parquet(study_dir / RUNS_TABLE, runs, study_dir)
    _write_parquet(study_dir / GENERATIONS_TABLE, generations, study_dir)
    return runs, generations


def _record_folder(study_dir: Path, run_id: str) -> Path:
    """A run's record: ``runs/<run_id>``; in a study committed without its run folders, ``records/<run_id>``."""
    if not os.path.lexists(study_dir / RUNS_DIR) and os.path.lexists(study_dir / TRIMMED_DIR):
        return study_dir / TRIMMED_DIR / run_id
    return study_dir / RUNS_DIR / run_id


def _tables(study_dir: Path, spec: StudySpec) -> tuple[Any, Any, set[str]]:
    """``(runs, generations, trimmed)``: the tables as the run records give them, and the runs whose
    records were trimmed to their final values (no per-generation log)."""
    import pandas as pd

    from hexlab.fitness import get_strategy, strategy_names
    from hexlab.gait import Gait
    from hexlab.readings import evaluate as evaluate_gaits
    from hexlab.readings import from_manifest
    from hexlab.robot import default_robot, load_robot
    from hexlab.runs import MANIFEST, apply_readings, read_record

    # plug-in strategies must already be loaded by the caller (never from the record)
    axis_keys = [k for k, _ in spec.axes]
    run_rows, gen_frames, lut_rows, robots, trimmed = [], [], [], {}, set()
    if os.path.lexists(study_dir / RUNS_DIR):
        check_parents(study_dir, study_dir / RUNS_DIR / "x", "run folder", RunRecordError)
    for r in spec.runs():
        folder = _record_folder(study_dir, r.run_id)
        if not os.path.lexists(folder / MANIFEST):
            continue
        if os.path.islink(folder):
            raise RunRecordError(f"{folder} is a symbolic link inside the study {study_dir}; a study holds its runs' "
                                 f"folders, refused")
        m = read_record(folder)  # one consistent snapshot: progress, best gait and table from one checkpoint
        why = _matches(m, r)
        if why:
            raise RunRecordError(f"{folder} holds a different run than the study's {r.run_id} ({why})")
        if m["generation"] is None:
            continue  # started, but not one generation saved yet
        if not m["history"]:
            trimmed.add(r.run_id)
        gait = Gait(m["best_states"])
        robot_file = m["robot"]["file"]
        if robot_file not in robots:
            robots[robot_file] = load_robot(robot_file) if robot_file else default_robot()
        readings = from_manifest(m)
        lut_rows.append(((robot_file, _json(readings)), gait.states))
        base = {"run_id": r.run_id, "strategy": r.strategy, "seed": r.seed, "params": _json(dict(r.params)),
                **{k: r.axes.get(k) for k in axis_keys}}
        timings = m.get("timings", {})
        run_rows.append({
            **base,
            "strategy_params": _json(m["strategy"]["params"]),
            "readings": _json(readings),
            **{f"reading_{k}": v for k, v in readings.items()},
            "ga": _json(m["config"]),
            "population_size": m["config"]["population_size"],
            "status": m.get("status"),
            "stop_reason": m.get("stop_reason"),
            "generation": m.get("generation"),
            "best_fitness": m.get("best_fitness"),
            "best_generation": m.get("best_generation"),
            "evaluations": timings.get("evaluations"),
            "sessions": len(m.get("sessions", [])),
            "best_gait": f"{RUNS_DIR}/{r.run_id}/{m.get('best_gait')}",
            "best_states": _json(np.asarray(gait.states).tolist()),
            "elapsed_s": timings.get("elapsed_s"),
            "evaluations_per_s": timings.get("evaluations_per_s"),
        })
        if m["history"]:
            frame = pd.DataFrame([dataclasses.asdict(row) for row in m["history"]])
            for key, value in reversed(list(base.items())):
                frame.insert(0, key, value)
            gen_frames.append(frame)
    columns = ["run_id", "strategy", "seed", "params", *axis_keys]
    if not run_rows:
        runs = pd.DataFrame(columns=columns)
    else:
        runs = pd.DataFrame(run_rows)
        # behaviour and cross-scores of each best gait under its run's readings,
        # one batched evaluation per robot and set of readings
        extra = [None] * len(lut_rows)
        for key in dict.fromkeys(k for k, _ in lut_rows):
            robot_file, readings = key[0], json.loads(key[1])
            index = [i for i, (k, _) in enumerate(lut_rows) if k == key]
            summary = evaluate_gaits(robots[robot_file], np.stack([lut_rows[i][1] for i in index]), readings)
            metrics = behaviour_metrics(summary)
            scores = {f"score_{name}": get_strategy(name)(summary, **apply_readings(name, None, readings)[1]).total
                      for name in strategy_names()}
            for j, i in enumerate(index):
                extra[i] = {**{k: float(v[j]) for k, v in metrics.items()}, **{k: float(v[j]) for k, v in scores.items()}}
        runs = pd.concat([runs, pd.DataFrame(extra)], axis=1)
    if gen_frames:
        generations = pd.concat(gen_frames, ignore_index=True)
    else:
        generations = pd.DataFrame(columns=columns + [f.name for f in fields(GenerationStats)])
    return runs, generations, trimmed


def verify_study(study_dir: str | os.PathLike):
    """``(spec, study.json, runs, generations, trimmed)`` of a study, each table checked against the run records.

    ``study.json`` is checked against the registries (:meth:`StudySpec.from_dict`); the tables
    are rebuilt in memory from the run records (each checked, :func:`hexlab.runs.read_record`,
    and matched to its grid point) and must equal the tables on disk: a row edited, dropped
    or added, a run folder deleted or swapped is refused, naming the first difference.
    Columns worked out from the best gaits (behaviour, scores) may differ by a relative
    1e-6 (another machine's rounding); the rest must be equal. In a study committed with
    trimmed records (``records/<run>/manifest.json`` and its best gait, no log), each of
    those runs' curve is checked at its last row only; ``trimmed`` lists them.

    The hashes this rests on are unkeyed: someone who edits a record and recomputes its
    hashes, and then rebuilds the tables, is not stopped.

    Raises:
        RunRecordError: naming the file and what differs.
    """
    study_dir = Path(study_dir)
    doc = read_spec_doc(study_dir)
    spec = read_spec(study_dir)
    runs, generations = read_study(study_dir)
    want_runs, want_generations, trimmed = _tables(study_dir, spec)
    _same_table(runs, want_runs, study_dir / RUNS_TABLE, study_dir, set())
    _same_table(generations, want_generations, study_dir / GENERATIONS_TABLE, study_dir, trimmed)
    return spec, doc, runs, generations, sorted(trimmed)


def _same_table(table, want, path: Path, study_dir: Path, trimmed: set[str]) -> None:
    """Refuse ``table`` (read from ``path``) unless it equals ``want`` (rebuilt from the records)."""
    def differ(what: str) -> RunRecordError:
        return RunRecordError(f"{path} does not match the run records: {printable(what, 400)} (the table was "
                              f"edited, or the records changed since the tables were built; the study's sweep "
                              f"command rebuilds them)")

    extra = [c for c in table.columns if c not in want.columns]
    if extra:
        raise differ(f"column {extra[0]!r} is not a column the records give")
    want = want[list(table.columns)]  # a table of an older hexlab may lack newer columns; each it has is checked
    ids = list(dict.fromkeys(table["run_id"])) if len(table) else []
    for run_id in trimmed:  # only the last row of a trimmed record's curve can be checked
        mine = table[table["run_id"] == run_id]
        if not len(mine):
            raise differ(f"no rows for {run_id}")
        final = mine.iloc[-1]
        from hexlab.runs import read_record

        want_final = read_record(_record_folder(study_dir, run_id))
        if list(mine["generation"]) != list(range(int(want_final["generation"]) + 1)) \
                or float(final["best"]) != float(want_final["best_fitness"]):
            raise differ(f"the curve of {run_id} does not end at its record's generation "
                         f"{want_final['generation']} and best fitness {want_final['best_fitness']!r}")
    if trimmed:
        table = table[~table["run_id"].isin(trimmed)]
    want_ids = list(dict.fromkeys(want["run_id"])) if len(want) else []
    ids = [i for i in ids if i not in trimmed]
    if ids != want_ids:
        gone = [i for i in want_ids if i not in ids]
        added = [i for i in ids if i not in want_ids]
        if gone:
            raise differ(f"it has no rows for {gone[0]}, whose record {_record_folder(study_dir, gone[0])} is there")
        if added:
            raise differ(f"it has rows for {added[0]}, which has no record in {study_dir / RUNS_DIR}")
        raise differ("its runs are in another order")
    if len(table) != len(want):
        raise differ(f"{len(table)} rows, the records give {len(want)}")
    table, want = table.reset_index(drop=True), want.reset_index(drop=True)
    for column in want.columns:
        a, b = table[column].to_numpy(), want[column].to_numpy()
        if a.dtype.kind in "fiu" and b.dtype.kind in "fiu":
            close = np.isclose(a.astype(np.float64), b.astype(np.float64), rtol=1e-6, atol=1e-9, equal_nan=True)
            if column not in _MODEL_COLUMNS and not column.startswith("score_"):
                close &= (a == b) | (np.isnan(a.astype(np.float64)) & np.isnan(b.astype(np.float64)))
        else:
            close = np.array([_same(x, y) for x, y in zip(a, b)], dtype=bool)
        if not close.all():
            i = int(np.argmin(close))
            raise differ(f"{want['run_id'].iloc[i]}: {column} is {_cell(a[i])} in the table, {_cell(b[i])} in its "
                         f"record" + (f" (generation {want['generation'].iloc[i]})" if "best" in want else ""))


#: Columns worked out from the best gaits by the model (may differ in the last digits between machines), with
#: the ``score_<strategy>`` columns.
_MODEL_COLUMNS = frozenset({"direction_deg", "heading_change_deg", "curvature_per_m", "steps", "height_std_mm",
                            "slide_mm", "rho_mm", "end_x_mm", "end_y_mm", "lateral_drift_mm",
                            "distance_to_target_mm", "unstable_fraction"})


def _same(x, y) -> bool:
    """Two cells of an object column (strings, axis values, None) are the same value."""
    def missing(v) -> bool:
        return v is None or (isinstance(v, float) and v != v)

    if missing(x) or missing(y):
        return missing(x) and missing(y)
    numbers = all(isinstance(v, (int, float, np.number)) and not isinstance(v, (bool, np.bool_)) for v in (x, y))
    if numbers:
        return bool(np.isclose(float(x), float(y), rtol=1e-6, atol=1e-9))
    return type(x) is type(y) and bool(x == y)


def _cell(value) -> str:
    return printable(repr(value.item() if isinstance(value, np.generic) else value), 60)


def _write_parquet(path: Path, frame, study_dir: Path) -> None:
    import io

    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    atomic_write_bytes(path, buffer.getvalue(), root=study_dir, what="study table")


def read_study(study_dir: str | os.PathLike):
    """``(runs, generations)`` DataFrames of a study folder (see :func:`build_tables`), as they are on disk.

    Each table is read whole (at most 256 MB, a regular file of the study: no link, FIFO or
    device) and must be a parquet table with the study's key columns; :func:`verify_study`
    also checks them against the run records.
    """
    import io

    import pandas as pd

    study_dir = Path(study_dir)
    read_spec(study_dir)
    tables = []
    for name, needed in ((RUNS_TABLE, _RUNS_KEYS), (GENERATIONS_TABLE, _GENERATIONS_KEYS)):
        path = study_dir / name
        if not os.path.lexists(path):
            raise RunRecordError(f"study table not found: {path} (run `hexlab sweep` first)")
        data = read_limited(path, _MAX_TABLE_BYTES, "study table", RunRecordError, root=study_dir)
        try:
            table = pd.read_parquet(io.BytesIO(data))
        except Exception as err:  # noqa: BLE001 -- pyarrow raises its own families for junk bytes
            raise RunRecordError(f"study table {path} is not a readable parquet table: "
                                 f"{printable(str(err), 200)}") from None
        missing = [c for c in needed if c not in table.columns]
        if missing:
            raise RunRecordError(f"study table {path} lacks the column {missing[0]!r}")
        tables.append(table)
    return tables[0], tables[1]


_RUNS_KEYS = ("run_id", "strategy", "seed", "params")
_GENERATIONS_KEYS = ("run_id", "generation", "best")


def progress_line(outcome: RunOutcome, done: int, total: int) -> str:
    """One line per finished run for a console."""
    what = {"skipped": "already finished", "created": "finished", "resumed": "resumed and finished"}[outcome.action]
    return (f"[{done}/{total}] {outcome.run_id}: {what}, generation {outcome.generation}, "
            f"best {outcome.best_fitness:.3f} ({outcome.elapsed_s:.1f} s)")
