"""Run records: a folder per GA run, checkpoints, and exact resume.

A run folder::

    runs/x/
      manifest.json      what was run and how to reproduce it (see :func:`manifest`)
      generations.csv    one row per generation (GenerationStats columns)
      best/gen_0000.json the best gait of each generation in which it improved
      population.json    the population and its fitness at the last save
      checkpoint.json    the full GA state: resumes the run exactly

Everything is JSON or CSV (no pickle) and written with :mod:`hexlab.fileio`'s
atomic writes. The files are saved together every ``checkpoint_every``
generations, at the end, and when the run is interrupted; the checkpoint is
written after the files it vouches for, so a crash at any moment leaves the last
good checkpoint loadable. ``generations.csv`` is rebuilt from the checkpoint's
history, so a resumed run's table is byte-identical to an uninterrupted one's
except the ``wall_time_s`` column.

Typical use (the caller owns the loop)::

    run = Run.create("runs/x", strategy="paper", config=GAConfig(generations=700), seed=1)
    for state in run.generations():
        print(state.generation, state.best_fitness)

    run = Run.open("runs/x", generations=1000)   # resume, with a larger budget
    run.execute()
"""

from __future__ import annotations

import csv
import datetime as _dt
import io
import json
import platform
import shlex
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

import hexlab
from hexlab.errors import InvalidInputError, RunRecordError
from hexlab.evolution import STREAMS, GAConfig, GAState, GenerationStats, GeneticAlgorithm
from hexlab.fileio import atomic_write_json, atomic_write_text
from hexlab.fitness import get_strategy
from hexlab.readings import READINGS, from_manifest, reading_names, split_readings
from hexlab.readings import evaluate as evaluate_readings
from hexlab.readings import resolve as resolve_readings

__all__ = [
    "Run",
    "make_evaluator",
    "apply_readings",
    "load_checkpoint",
    "save_checkpoint",
    "read_manifest",
    "read_generations",
    "best_gait",
    "list_runs",
    "archive_run",
    "reproduce_command",
    "summarize_run",
    "score_report",
]

MANIFEST = "manifest.json"
GENERATIONS = "generations.csv"
CHECKPOINT = "checkpoint.json"
POPULATION = "population.json"
BEST_DIR = "best"
_CHECKPOINT_FORMAT = "hexlab-checkpoint"
_RUN_FORMAT = "hexlab-run"
_COLUMNS = tuple(f.name for f in fields(GenerationStats))

Summarize = Callable[[Any, np.ndarray], Any]  # (robot, (B, 18, 9)) -> CycleSummary


def _default_summarize(robot, states):
    from hexlab.motion import evaluate_gaits  # heavy (numba): import on first use

    return evaluate_gaits(robot, states)


def _summarizer(readings: Mapping[str, Any]) -> Summarize:
    """``(robot, states) -> CycleSummary`` under the readings' motion rule."""
    if all(readings[k] == READINGS[k].default for k in reading_names("model")):
        return _default_summarize
    return lambda robot, states: evaluate_readings(robot, states, readings)


def apply_readings(strategy: str, params: Mapping[str, Any] | None = None, readings: Mapping[str, Any] | None = None,
                   config: GAConfig | None = None) -> tuple[dict[str, Any], dict[str, Any], GAConfig]:
    """Put one set of readings where each is consumed: ``(full readings, strategy params, GA config)``.

    ``params`` may hold readings too (``--param target_mm=10000``); a reading given
    both in ``params`` and ``readings`` with different values is an error. Readings
    not given anywhere come from ``config`` (``gene_order``) or are the defaults.
    The returned strategy parameters are resolved (defaults filled) and carry the
    readings of the strategy's own parameters; the config carries ``gene_order``.
    """
    strat = get_strategy(strategy)
    config = config or GAConfig()
    in_params, others = split_readings(params or {})
    readings = dict(readings or {})
    for key in set(in_params) & set(readings):
        if READINGS[key].check(in_params[key]) != READINGS[key].check(readings[key]):
            raise InvalidInputError(f"reading {key!r} given twice with different values: "
                                    f"{in_params[key]!r} and {readings[key]!r}")
    given = {**{k: getattr(config, k) for k in reading_names("ga")}, **in_params, **readings}
    full = resolve_readings(given)
    own = {k: v for k, v in full.items() if k in strat.defaults}
    resolved = strat.resolve({**others, **own})
    config = config.replace(**{k: full[k] for k in reading_names("ga")})
    return full, resolved, config


def make_evaluator(robot, strategy: str, params: Mapping[str, Any] | None = None, summarize: Summarize | None = None,
                   readings: Mapping[str, Any] | None = None):
    """``evaluate((B, 18, 9) LUTs) -> (B,)`` fitness: simulate with ``robot``, score with ``strategy``.

    ``readings`` (see :mod:`hexlab.readings`) set the strategy's reading parameters
    and the motion rule of the simulation (unless ``summarize`` is given). Unknown
    strategy names, parameters or readings raise :class:`InvalidInputError` here,
    before any run starts.
    """
    strat = get_strategy(strategy)
    full, resolved, _ = apply_readings(strategy, params, readings)
    summarize = summarize or _summarizer(full)

    def evaluate(states: np.ndarray) -> np.ndarray:
        return strat(summarize(robot, states), **resolved).total

    return evaluate


# ------------------------------------------------------------------ checkpoints


def _state_to_json(state: GAState) -> dict[str, Any]:
    return {
        "generation": state.generation,
        "evaluations": state.evaluations,
        "population": np.asarray(state.population).tolist(),
        "fitness": [float(v) for v in state.fitness],
        "rng_states": {k: dict(v) for k, v in state.rng_states.items()},
        "best_lut": np.asarray(state.best_lut).tolist(),
        "best_fitness": state.best_fitness,
        "best_generation": state.best_generation,
        "history": {c: [getattr(h, c) for h in state.history] for c in _COLUMNS},
        "elapsed_s": state.elapsed_s,
        "stop_reason": state.stop_reason,
    }


def _state_from_json(data: Mapping[str, Any]) -> GAState:
    history = data["history"]
    rows = tuple(
        GenerationStats(**{c: history[c][i] for c in _COLUMNS}) for i in range(len(history["generation"]))
    )
    rng = {k: data["rng_states"][k] for k in STREAMS}
    return GAState(
        population=np.asarray(data["population"], dtype=np.int8),
        fitness=np.asarray(data["fitness"], dtype=np.float64),
        generation=int(data["generation"]),
        evaluations=int(data["evaluations"]),
        rng_states=rng,
        best_lut=np.asarray(data["best_lut"], dtype=np.int8),
        best_fitness=float(data["best_fitness"]),
        best_generation=int(data["best_generation"]),
        history=rows,
        elapsed_s=float(data["elapsed_s"]),
        stop_reason=data.get("stop_reason"),
    )


def save_checkpoint(path: str | Path, state: GAState, **extra: Any) -> Path:
    """Write ``state`` (plus JSON-able ``extra`` fields) atomically as a checkpoint."""
    doc = {"format": _CHECKPOINT_FORMAT, "version": 1, **extra, "state": _state_to_json(state)}
    return atomic_write_json(path, doc)


def load_checkpoint(path: str | Path) -> tuple[GAState, dict[str, Any]]:
    """Read a checkpoint: ``(state, the document's other fields)``.

    Raises:
        RunRecordError: missing, unreadable or not a hexlab checkpoint.
    """
    doc = _read_json(path, "checkpoint")
    if doc.get("format") != _CHECKPOINT_FORMAT:
        raise RunRecordError(f"{path} is not a hexlab checkpoint (format {doc.get('format')!r})")
    try:
        state = _state_from_json(doc["state"])
    except (KeyError, TypeError, ValueError) as err:
        raise RunRecordError(f"checkpoint {path} is incomplete or invalid: {err!r}") from None
    return state, {k: v for k, v in doc.items() if k != "state"}


def _read_json(path: str | Path, what: str) -> dict[str, Any]:
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RunRecordError(f"{what} not found: {path}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise RunRecordError(f"cannot read {what} {path}: {err}") from None
    if not isinstance(data, dict):
        raise RunRecordError(f"{what} {path} must hold a JSON object")
    return data


# ------------------------------------------------------------------ reading records


def read_manifest(run_dir: str | Path) -> dict[str, Any]:
    """The run's manifest as a dict. Raises :class:`RunRecordError` if the folder is not a run."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunRecordError(f"run folder not found: {run_dir}")
    doc = _read_json(run_dir / MANIFEST, "run manifest")
    if doc.get("format") != _RUN_FORMAT:
        raise RunRecordError(f"{run_dir / MANIFEST} is not a hexlab run manifest")
    return doc


def read_generations(run_dir: str | Path):
    """``generations.csv`` as a :class:`pandas.DataFrame`."""
    import pandas as pd

    path = Path(run_dir) / GENERATIONS
    if not path.is_file():
        raise RunRecordError(f"generations table not found: {path}")
    return pd.read_csv(path)


def best_gait(run_dir: str | Path):
    """The run's best gait so far (:class:`hexlab.gait.Gait`), from the latest ``best/`` file."""
    from hexlab.gait import load_gait

    files = sorted((Path(run_dir) / BEST_DIR).glob("gen_*.json"))
    if not files:
        raise RunRecordError(f"no best gait recorded in {Path(run_dir) / BEST_DIR}")
    return load_gait(files[-1])


def list_runs(root: str | Path) -> list[Path]:
    """Run folders directly under ``root``, newest first (by the manifest's modification time).

    A folder is listed only when its manifest reads as a hexlab run and at least one
    generation has been saved (so it has a best gait to load). Folders being created,
    half-written manifests and other folders are skipped, not errors; a missing
    ``root`` gives ``[]``.
    """
    root = Path(root)
    if not root.is_dir():
        return []
    found = []
    for path in root.glob(f"*/{MANIFEST}"):
        try:
            doc = read_manifest(path.parent)
            mtime = path.stat().st_mtime
        except (RunRecordError, OSError):  # vanished or being written meanwhile
            continue
        if doc.get("generation") is None:
            continue  # created, nothing saved yet
        found.append((mtime, path.parent.name, path.parent))
    return [folder for _, _, folder in sorted(found, reverse=True)]


def archive_run(run_dir: str | Path) -> bytes:
    """The run record as zip bytes, every file under ``<folder name>/`` (for a download).

    Atomic-write temporaries (``.name.*.tmp``) are left out. Raises
    :class:`RunRecordError` if ``run_dir`` is not a run folder.
    """
    import zipfile

    run_dir = Path(run_dir)
    read_manifest(run_dir)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(run_dir.rglob("*")):
            if path.is_file() and not (path.name.startswith(".") and path.name.endswith(".tmp")):
                zf.write(path, (Path(run_dir.name) / path.relative_to(run_dir)).as_posix())
    return buf.getvalue()


def _generations_csv(history: Sequence[GenerationStats]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(_COLUMNS)
    for row in history:
        writer.writerow([repr(v) if isinstance(v, float) else v for v in (getattr(row, c) for c in _COLUMNS)])
    return out.getvalue()


def reproduce_command(out: str | Path, config: GAConfig, strategy: str, params: Mapping[str, Any],
                      seed: int, robot_file: str | None, checkpoint_every: int, plugins: Sequence[str] = (),
                      readings: Mapping[str, Any] | None = None) -> str:
    """The ``hexlab evolve`` command line that repeats a run (strategy parameters and readings included)."""
    default = GAConfig()
    args = ["hexlab", "evolve", "--strategy", strategy]
    for plugin in plugins:
        args += ["--plugin", plugin]
    defaults = get_strategy(strategy).defaults
    readings = resolve_readings({**{k: getattr(config, k) for k in reading_names("ga")}, **(readings or {})})
    for key, value in params.items():
        if defaults.get(key) != value and key not in READINGS:
            args += ["--param", f"{key}={json.dumps(value) if isinstance(value, bool) else value}"]
    for key, value in readings.items():
        if value != READINGS[key].default:
            args += ["--param", f"{key}={json.dumps(value) if isinstance(value, bool) else value}"]
    flags = {
        "population_size": "--population", "crossover_rate": "--crossover-rate", "mutants": "--mutants",
        "genes_per_mutant": "--genes-per-mutant", "target_fitness": "--target-fitness",
        "stagnation": "--stagnation", "wall_time_s": "--wall-time",
    }
    args += ["--generations", str(config.generations)]
    for key, flag in flags.items():
        if getattr(config, key) != getattr(default, key):
            args += [flag, str(getattr(config, key))]
    if robot_file:
        args += ["--robot", str(robot_file)]
    if checkpoint_every != 10:
        args += ["--checkpoint-every", str(checkpoint_every)]
    args += ["--seed", str(seed), "--out", str(out)]
    return shlex.join(args)


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


# ------------------------------------------------------------------ the run


class Run:
    """A GA run bound to its folder. Create with :meth:`create` or :meth:`open` (resume).

    Attributes:
        run_dir: the folder.
        ga: the :class:`GeneticAlgorithm` (its config holds the current budget).
        state: the last finished generation's :class:`GAState` (``None`` before init).
        manifest: the manifest dict as last written.
    """

    def __init__(self, run_dir: Path, ga: GeneticAlgorithm, manifest: dict[str, Any], state: GAState | None,
                 checkpoint_every: int) -> None:
        self.run_dir = run_dir
        self.ga = ga
        self.manifest = manifest
        self.state = state
        self.checkpoint_every = checkpoint_every
        self._saved_generation = state.generation if state is not None else -1
        self._pending_best: list[tuple[int, np.ndarray, float]] = []

    # -- construction
    @classmethod
    def create(
        cls,
        out: str | Path,
        *,
        strategy: str = "paper",
        strategy_params: Mapping[str, Any] | None = None,
        config: GAConfig | None = None,
        seed: int | None = None,
        robot=None,
        robot_file: str | Path | None = None,
        checkpoint_every: int = 10,
        command: Sequence[str] | None = None,
        overwrite: bool = False,
        summarize: Summarize | None = None,
        plugins: Sequence[str] = (),
        readings: Mapping[str, Any] | None = None,
    ) -> "Run":
        """Start a new run in folder ``out`` (which must not already hold a run unless ``overwrite``).

        Args:
            strategy, strategy_params: registered fitness strategy and its parameters
                (readings among them are treated as ``readings``).
            readings: the paper's open readings (:mod:`hexlab.readings`); the rest are
                the defaults, except ``gene_order`` which defaults to ``config``'s. The
                manifest records all of them under ``"readings"``.
            config: GA settings (default: the paper's).
            seed: run seed; ``None`` draws one and records it.
            robot: a :class:`hexlab.robot.Robot`; else ``robot_file`` is loaded, else the default robot.
            checkpoint_every: save the record every this many generations (>= 1).
            command: the command line that started the run (recorded).
            summarize: ``(robot, (B, 18, 9)) -> CycleSummary``; default :func:`hexlab.motion.evaluate_gaits`.
            plugins: modules or ``.py`` files registering strategies, named by the caller (imported
                now; recorded as data, never imported from the record).
        """
        from hexlab.fitness import load_plugins

        plugins = [str(Path(p).resolve()) if p.endswith(".py") else p for p in plugins]
        load_plugins(plugins)
        out = Path(out)
        config = config or GAConfig()
        if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) or checkpoint_every < 1:
            raise InvalidInputError(f"checkpoint_every must be an integer >= 1, got {checkpoint_every!r}")
        if (out / MANIFEST).exists() and not overwrite:
            raise RunRecordError(f"{out} already holds a run; use `hexlab resume {out}` or choose another folder")
        if out.exists() and not out.is_dir():
            raise InvalidInputError(f"out must be a folder, got the file {out}")
        robot = cls._robot(robot, robot_file)
        if config.n_states != robot.states:
            raise InvalidInputError(f"GAConfig.n_states ({config.n_states}) must equal the robot's states ({robot.states})")
        readings, params, config = apply_readings(strategy, strategy_params, readings, config)
        evaluate = make_evaluator(robot, strategy, params, summarize, readings)
        ga = GeneticAlgorithm(config, evaluate, seed)
        if overwrite:
            for stale in [out / CHECKPOINT, out / GENERATIONS, out / POPULATION, *(out / BEST_DIR).glob("gen_*.json")]:
                stale.unlink(missing_ok=True)
        robot_file = str(robot_file) if robot_file else None  # None: the default robot
        manifest = {
            "format": _RUN_FORMAT,
            "version": 1,
            "hexlab_version": hexlab.__version__,
            "python_version": platform.python_version(),
            "numpy_version": np.__version__,
            "platform": platform.platform(),
            "config": config.to_dict(),
            "strategy": {"name": strategy, "params": params},
            "readings": readings,
            "robot": {"name": robot.name, "file": robot_file, "source": robot.source, "geometry": robot.to_dict()},
            "seed": ga.seed,
            "plugins": plugins,
            "checkpoint_every": checkpoint_every,
            "command": list(command) if command is not None else list(sys.argv),
            "reproduce": reproduce_command(out, config, strategy, params, ga.seed, robot_file, checkpoint_every, plugins,
                                           readings),
            "status": "running",
            "stop_reason": None,
            "sessions": [{"started_at": _now(), "from_generation": 0}],
        }
        atomic_write_json(out / MANIFEST, manifest)
        return cls(out, ga, manifest, None, checkpoint_every)

    @classmethod
    def open(
        cls,
        run_dir: str | Path,
        *,
        generations: int | None = None,
        wall_time_s: float | None = None,
        summarize: Summarize | None = None,
        robot=None,
        plugins: Sequence[str] = (),
    ) -> "Run":
        """Reopen a run from its last checkpoint to continue it.

        Args:
            generations: new generation budget (default: the recorded one).
            wall_time_s: new wall-time budget (default: the recorded one).
            robot: override the robot (must have the recorded geometry).
            plugins: modules or ``.py`` files the caller names to register a plug-in
                strategy. The plugins listed in the manifest are never imported (a
                record is data): a run of a plug-in strategy needs them named here.
        """
        from hexlab.fitness import load_plugins

        run_dir = Path(run_dir)
        manifest = read_manifest(run_dir)
        state, _ = load_checkpoint(run_dir / CHECKPOINT)
        load_plugins(list(plugins))
        require_strategy(manifest, run_dir)
        try:
            config = GAConfig.from_dict(manifest["config"])
            strategy = manifest["strategy"]["name"]
            params = manifest["strategy"]["params"]
            seed = int(manifest["seed"])
            robot_file = manifest["robot"]["file"]
            geometry = manifest["robot"]["geometry"]
        except (KeyError, TypeError) as err:
            raise RunRecordError(f"{run_dir / MANIFEST} is incomplete: missing {err}") from None
        changes = {}
        if generations is not None:
            changes["generations"] = generations
        if wall_time_s is not None:
            changes["wall_time_s"] = wall_time_s
        config = config.replace(**changes) if changes else config
        if robot is None:
            robot = cls._robot(None, robot_file)
        if robot.to_dict() != geometry:
            raise RunRecordError(
                f"the robot geometry ({robot_file or 'default robot'}) differs from the one recorded in {run_dir / MANIFEST}"
            )
        readings = from_manifest(manifest)
        ga = GeneticAlgorithm(config, make_evaluator(robot, strategy, params, summarize, readings), seed)
        manifest["config"] = config.to_dict()
        manifest["readings"] = readings
        manifest["reproduce"] = reproduce_command(
            run_dir, config, strategy, params, seed, robot_file, int(manifest.get("checkpoint_every", 10)),
            manifest.get("plugins", []), readings,
        )
        manifest["status"] = "running"
        manifest.setdefault("sessions", []).append({"started_at": _now(), "from_generation": state.generation})
        run = cls(run_dir, ga, manifest, state.replace(stop_reason=None), int(manifest.get("checkpoint_every", 10)))
        return run

    @staticmethod
    def _robot(robot, robot_file):
        if robot is not None:
            return robot
        from hexlab.robot import default_robot, load_robot

        return load_robot(robot_file) if robot_file else default_robot()

    # -- driving
    def generations(self) -> Iterator[GAState]:
        """Run the GA, yielding each finished generation's state; records as it goes.

        Leaving the loop early (``break``, an exception, Ctrl-C) and then calling
        :meth:`close` saves everything up to the last finished generation.
        """
        start = self.state
        if start is not None and self.ga.stop_reason(start):
            self.state = start.replace(stop_reason=self.ga.stop_reason(start))
            self.save(status="finished")
            return
        for state in self.ga.run(start):
            self._observe(state)
            if state.stop_reason is not None:
                self.save(status="finished")
            elif state.generation % self.checkpoint_every == 0:
                self.save()
            yield state

    def execute(self, on_generation: Callable[[GAState], None] | None = None) -> GAState:
        """Run to the end, calling ``on_generation(state)`` after each generation.

        On Ctrl-C the record is saved (status ``interrupted``) and the
        :class:`KeyboardInterrupt` propagates.
        """
        try:
            for state in self.generations():
                if on_generation is not None:
                    on_generation(state)
        except KeyboardInterrupt:
            self.close("interrupted")
            raise
        except BaseException:
            self.close("failed")
            raise
        return self.state

    def close(self, status: str = "interrupted") -> None:
        """Save the last finished generation if it is not saved yet (e.g. after Ctrl-C)."""
        if self.state is not None and self._saved_generation != self.state.generation:
            self.save(status=status)
        elif self.state is not None and self.manifest.get("status") == "running":
            self.save(status=status)

    def _observe(self, state: GAState) -> None:
        previous = self.state
        if previous is None or state.best_generation != previous.best_generation:
            self._pending_best.append((state.best_generation, np.array(state.best_lut), state.best_fitness))
        self.state = state

    def save(self, status: str = "running") -> None:
        """Write best gaits, the table, the population, then the checkpoint, then the manifest."""
        from hexlab.gait import Gait, save_gait

        state = self.state
        if state is None:
            return
        strategy = self.manifest["strategy"]["name"]
        for generation, lut, fit in self._pending_best:
            name = f"{self.run_dir.name} gen {generation} {strategy} {fit:.4f}"
            save_gait(Gait(lut, name=name), self.run_dir / BEST_DIR / f"gen_{generation:04d}.json")
        self._pending_best.clear()
        atomic_write_text(self.run_dir / GENERATIONS, _generations_csv(state.history))
        atomic_write_json(
            self.run_dir / POPULATION,
            {"generation": state.generation, "population": np.asarray(state.population).tolist(),
             "fitness": [float(v) for v in state.fitness]},
        )
        save_checkpoint(self.run_dir / CHECKPOINT, state, seed=self.ga.seed)
        elapsed = state.elapsed_s
        self.manifest.update(
            status=status,
            stop_reason=state.stop_reason if status == "finished" else (None if status == "running" else status),
            generation=state.generation,
            best_fitness=state.best_fitness,
            best_generation=state.best_generation,
            best_gait=f"{BEST_DIR}/gen_{state.best_generation:04d}.json",
            timings={
                "updated_at": _now(),
                "elapsed_s": elapsed,
                "evaluations": state.evaluations,
                "evaluations_per_s": state.evaluations / elapsed if elapsed > 0 else None,
            },
        )
        atomic_write_json(self.run_dir / MANIFEST, self.manifest)
        self._saved_generation = state.generation

    def resume_hint(self) -> str:
        return f"hexlab resume {shlex.quote(str(self.run_dir))}"


def require_strategy(manifest: Mapping[str, Any], run_dir: str | Path, command: str = "resume") -> str:
    """The run's strategy name; a :class:`RunRecordError` saying which plugin to name if it is not registered."""
    from hexlab.fitness import strategy_names

    name = manifest.get("strategy", {}).get("name")
    if name not in strategy_names():
        recorded = [p for p in manifest.get("plugins", []) if isinstance(p, str)]
        hint = f" (the run recorded: {', '.join(recorded)})" if recorded else ""
        raise RunRecordError(
            f"{Path(run_dir) / MANIFEST}: the run uses the fitness strategy {name!r}, which is not registered; "
            f"name the plugin that registers it: hexlab {command} {shlex.quote(str(run_dir))} --plugin FILE{hint}")
    return name


def summarize_run(run_dir: str | Path) -> dict[str, Any]:
    """A short JSON-able summary of a run for ``hexlab show``."""
    manifest = read_manifest(run_dir)
    keys = ("status", "stop_reason", "generation", "best_fitness", "best_generation", "best_gait", "seed")
    out = {k: manifest.get(k) for k in keys}
    out.update(
        strategy=manifest["strategy"]["name"],
        strategy_params=manifest["strategy"]["params"],
        readings=from_manifest(manifest),
        robot=manifest["robot"]["name"],
        population_size=manifest["config"]["population_size"],
        generations_budget=manifest["config"]["generations"],
        elapsed_s=manifest.get("timings", {}).get("elapsed_s"),
        evaluations=manifest.get("timings", {}).get("evaluations"),
        reproduce=manifest.get("reproduce"),
    )
    return out



def score_report(robot, states, strategies: Sequence[str] | None = None,
                 params: Mapping[str, Mapping[str, Any]] | None = None,
                 summarize: Summarize | None = None,
                 readings: Mapping[str, Any] | None = None) -> dict[str, dict[str, Any]]:
    """Score one LUT ``(18, 9)`` under several strategies (default: every registered one).

    ``readings`` (:mod:`hexlab.readings`) apply to every strategy and to the motion
    rule; ``params`` are per-strategy overrides on top.

    Returns:
        strategy name -> ``{"total": float, "params": {...}, "components": {name: float}}``.
    """
    from hexlab.fitness import strategy_names

    full = resolve_readings(readings)
    summary = (summarize or _summarizer(full))(robot, np.asarray(states)[None])
    report = {}
    for name in strategies or strategy_names():
        strat = get_strategy(name)
        _, resolved, _ = apply_readings(name, (params or {}).get(name), readings)
        result = strat(summary, **resolved)
        report[name] = {
            "total": float(result.total[0]),
            "params": resolved,
            "components": {k: np.asarray(v)[0].item() for k, v in result.components.items()},
        }
    return report
