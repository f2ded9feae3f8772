"""Run records: a folder per GA run, checkpoints, and exact resume.

A run folder (record version 2)::

    runs/x/
      manifest.json      what was run and how to reproduce it; its ``run_sha256`` is a
                         content hash of everything that defines the run
      generations.jsonl  append-only log: one compact JSON object per generation
      checkpoint.json    the GA state at the last save (population, fitness, RNG states,
                         best gait, status), bound to the manifest and to the log
      best/gen_0000.json the best gait of each generation in which it improved
      .lock              the one-writer lock (see :func:`hexlab.fileio.folder_lock`)

**Cost.** A generation appends one ~200-byte line to the log (buffered); a save
writes the new best gaits and a compact checkpoint (the population as one string
per LUT), so a save costs the same at generation 10 and at generation 100,000.
The files are synced to the disk (``fsync``) only at *sync points*: when a session
ends (finished, interrupted, stopped, failed) and at most every
:data:`SYNC_EVERY_S` seconds in between.

**Consistency.** The checkpoint is the one source of progress: it names the run it
belongs to (``run_sha256``), how many log rows and bytes it vouches for and their
SHA-256, and carries a hash of itself. Every save writes the best gaits, then the
log rows, then the checkpoint (one atomic rename), so a process killed at any write
leaves the previous checkpoint, which still matches the log prefix it names; rows
after it are ignored by readers and dropped on resume. Readers (``hexlab show``, the
app, studies) take everything from one checkpoint and the log prefix it names.

**Trust.** Records are data: nothing in them is imported or executed (a run of a
plug-in strategy needs the plugin named by the user). A manifest or checkpoint that
was edited, mixed with another run's, or holds impossible values (a generation that
does not match the log, fitness that its population does not score, states out of
range) is refused with a one-line :class:`RunRecordError` naming the file.

Typical use (the caller owns the loop)::

    run = Run.create("runs/x", strategy="paper", config=GAConfig(generations=700), seed=1)
    for state in run.generations():
        print(state.generation, state.best_fitness)

    run = Run.open("runs/x", generations=1000)   # resume, with a larger budget
    run.execute()
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import shlex
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

import hexlab
from hexlab.errors import FileWriteError, HexlabError, InvalidInputError, RunRecordError
from hexlab.evolution import MAX_SEED, STOP_REASONS, STREAMS, GAConfig, GAState, GenerationStats, GeneticAlgorithm
from hexlab.fileio import (atomic_write_bytes, atomic_write_json, atomic_write_text, decode_text,
                           files_inside, fsync_folder, open_append, read_limited, read_prefix, remove_inside)
from hexlab.fitness import get_strategy
from hexlab.numerics import check_model_version, model_version
from hexlab.records import (MANIFEST, STATUSES, SYNC_EVERY_S, Progress, Record, check_signed, content_sha256, header,
                            now, read_json, session, signals_deferred, signed_json)
from hexlab.readings import READINGS, from_manifest, reading_names, split_readings
from hexlab.readings import evaluate as evaluate_readings
from hexlab.readings import resolve as resolve_readings

__all__ = [
    "Run",
    "make_evaluator",
    "apply_readings",
    "read_manifest",
    "read_record",
    "read_state",
    "read_generations",
    "best_gait",
    "list_runs",
    "archive_run",
    "reproduce_command",
    "require_strategy",
    "run_sha256",
    "summarize_run",
    "score_report",
    "SYNC_EVERY_S",
]

LOG = "generations.jsonl"
CHECKPOINT = "checkpoint.json"
BEST_DIR = "best"
#: A robot given as an object (not a file) and not the default is copied into the run
#: folder under this name (``"embedded": true`` in the manifest), so resume and the
#: reproduce command find it.
ROBOT_COPY = "robot.toml"
#: Files of version-1 records (read, and migrated on resume).
LEGACY_GENERATIONS = "generations.csv"
LEGACY_POPULATION = "population.json"
LEGACY_BEST = "best_gait.json"  # the trimmed records committed with a study
VERSION = 2
_CHECKPOINT_FORMAT = "hexlab-checkpoint"
_RUN_FORMAT = "hexlab-run"
_COLUMNS = tuple(f.name for f in fields(GenerationStats))
_MAX_MANIFEST_BYTES = 1 << 20
_MAX_CHECKPOINT_BYTES = 64 << 20
#: Largest run folder :func:`archive_run` zips (bytes, summed over its files).
_MAX_ARCHIVE_BYTES = 256 << 20
#: Manifest keys that describe a session or the record's progress, not the run: left out of ``run_sha256``.
_VOLATILE = frozenset({
    "run_sha256", "version", "status", "stop_reason", "generation", "best_fitness", "best_generation", "best_gait",
    "timings", "sessions", "command", "reproduce", "hexlab_version", "python_version", "numpy_version", "platform",
})
#: Progress keys of version-1 manifests (version 2 keeps progress in the checkpoint only).
_PROGRESS = frozenset({"status", "stop_reason", "generation", "best_fitness", "best_generation", "best_gait", "timings"})
#: GA settings a resume may change (the budget).
_BUDGET = ("generations", "wall_time_s")
#: One character per LUT state in checkpoints (state s -> _ALPHABET[s]).
_ALPHABET = "0123456789abcdefghijklmnopqrstuvwxyz"
_DECODE = np.full(256, -1, dtype=np.int16)
_DECODE[np.frombuffer(_ALPHABET.encode(), dtype=np.uint8)] = np.arange(len(_ALPHABET))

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
    full, resolved, _ = apply_readings(strategy, params, readings)
    score = get_strategy(strategy).bind(resolved)
    summarize = summarize or _summarizer(full)

    def evaluate(states: np.ndarray) -> np.ndarray:
        return score(summarize(robot, states)).total

    return evaluate


def _transfer_of(manifest: Mapping[str, Any]):
    """The run's :class:`~hexlab.transfer.TransferConfig`, ``None`` for the model alone (records before it too)."""
    if "transfer" not in manifest:
        return None
    from hexlab.transfer import TransferConfig

    return TransferConfig.from_dict(manifest["transfer"])


def _learns(manifest: Mapping[str, Any]) -> bool:
    entry = manifest.get("transfer")
    return isinstance(entry, dict) and entry.get("method") == "transferability"


def _make_ga(robot, strategy: str, params, summarize, readings, config: GAConfig, seed, transfer=None,
             observations=(), spent: int = 0) -> GeneticAlgorithm:
    """The run's GA: the paper's on the model's fitness, or a :class:`~hexlab.transfer.TransferGA`."""
    if transfer is None:
        return GeneticAlgorithm(config, make_evaluator(robot, strategy, params, summarize, readings), seed)
    from hexlab.evolution import new_seed
    from hexlab.transfer import Transfer, TransferGA

    if summarize is not None:
        raise InvalidInputError("a run with a transfer method walks its own model: it takes no summarize")
    seed = new_seed() if seed is None else seed
    score = get_strategy(strategy).bind(params)
    fitness = Transfer(transfer, robot, lambda summary: score(summary).total, readings["motion_rule"], seed,
                       observations, spent)
    return TransferGA(config, fitness, seed)


def _sha256(text: str | bytes) -> str:
    return hashlib.sha256(text.encode("utf-8") if isinstance(text, str) else text).hexdigest()


def run_sha256(manifest: Mapping[str, Any]) -> str:
    """Content hash of what defines a run: every manifest key but the session and progress ones.

    Covers the GA settings (less the budget a resume may raise), the strategy and
    its parameters, the seed, the robot geometry and anything else recorded about
    the run (e.g. readings), so an edit to any of them is detected.
    """
    return content_sha256(manifest, _VOLATILE, _BUDGET)


# ------------------------------------------------------------------ encoding


def _encode_luts(luts: np.ndarray) -> list[str]:
    """``(P, 18, 9)`` states -> P strings of 162 characters (one per gene, C order)."""
    flat = np.asarray(luts, dtype=np.int64).reshape(len(luts), -1)
    text = np.frombuffer(_ALPHABET.encode(), dtype=np.uint8)[flat].tobytes().decode("ascii")
    n = flat.shape[1]
    return [text[i * n:(i + 1) * n] for i in range(flat.shape[0])]


def _decode_luts(rows: Any, n_states: int, where: str) -> np.ndarray:
    if not isinstance(rows, list) or not all(isinstance(r, str) and len(r) == 162 for r in rows):
        raise RunRecordError(f"{where} must be strings of 162 states")
    try:
        codes = _DECODE[np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8)]
    except UnicodeEncodeError:
        raise RunRecordError(f"{where} holds a character that is not a state") from None
    if codes.size and (codes.min() < 0 or codes.max() >= n_states):
        raise RunRecordError(f"{where} holds a state outside 0..{n_states - 1}")
    return codes.reshape(len(rows), 18, 9).astype(np.int8)


def _row_line(row: GenerationStats) -> bytes:
    return (json.dumps({c: getattr(row, c) for c in _COLUMNS}, separators=(",", ":"), allow_nan=False) + "\n").encode()


def _parse_rows(data: bytes, where: str) -> list[GenerationStats]:
    rows = []
    for i, line in enumerate(data.split(b"\n")[:-1]):
        try:
            item = json.loads(line)
        except (ValueError, RecursionError):
            raise RunRecordError(f"{where}: line {i + 1} is not valid JSON") from None
        if not isinstance(item, dict) or tuple(item) != _COLUMNS:
            raise RunRecordError(f"{where}: line {i + 1} must hold the columns {', '.join(_COLUMNS)}")
        for c in _COLUMNS:
            value = item[c]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise RunRecordError(f"{where}: line {i + 1}: {c} must be a finite number, got {value!r}")
        if item["generation"] != i:
            raise RunRecordError(f"{where}: line {i + 1} is generation {item['generation']!r}, expected {i}")
        rows.append(GenerationStats(**item))
    return rows


class _Log:
    """The append-only generation log: rows buffered here, written at each save, hashed as written."""

    def __init__(self, path: Path, prefix: bytes = b"") -> None:
        self.path = path
        self.hasher = hashlib.sha256(prefix)
        self.rows = prefix.count(b"\n")
        self.bytes = len(prefix)
        self.pending: list[bytes] = []
        # a regular file of the run (no link followed, no FIFO: open_append refuses them), appended to
        self.fd = open_append(path, path.parent, "generation log", RunRecordError)
        try:
            os.ftruncate(self.fd, len(prefix))  # drop rows written after the last checkpoint
        except OSError as err:
            os.close(self.fd)
            raise RunRecordError(f"cannot write {path}: {err.strerror or err}") from None

    def append(self, row: GenerationStats) -> None:
        line = _row_line(row)
        self.pending.append(line)
        self.hasher.update(line)
        self.rows += 1
        self.bytes += len(line)

    def write(self, sync: bool) -> dict[str, Any]:
        """Write the pending rows (and fsync if ``sync``); the log's ``{rows, bytes, sha256}``."""
        if self.pending:
            data = b"".join(self.pending)
            done = 0
            try:
                while done < len(data):
                    done += os.write(self.fd, data[done:])
            except OSError as err:
                os.ftruncate(self.fd, self.bytes - len(data))  # no torn row left behind
                raise FileWriteError(err.errno, f"cannot write {self.path}: {err.strerror or err}") from None
            self.pending.clear()
        if sync:
            os.fsync(self.fd)
        return {"rows": self.rows, "bytes": self.bytes, "sha256": self.hasher.hexdigest()}

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


# ------------------------------------------------------------------ reading and checking records


def read_manifest(run_dir: str | Path) -> dict[str, Any]:
    """The run's manifest as a dict, checked (types, ranges, its ``run_sha256``).

    Raises:
        RunRecordError: the folder is not a run, or the manifest is malformed or was edited.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunRecordError(f"run folder not found: {run_dir}")
    path = run_dir / MANIFEST
    doc = read_json(path, "run manifest", _MAX_MANIFEST_BYTES, root=run_dir)
    if doc.get("format") != _RUN_FORMAT:
        raise RunRecordError(f"{path} is not a hexlab run manifest")
    version = doc.get("version")
    if version not in (1, VERSION) or isinstance(version, bool):
        raise RunRecordError(f"{path}: record version {version!r} is not one this hexlab reads (1, {VERSION})")
    _check_manifest(doc, path)
    if version == VERSION and doc.get("run_sha256") != run_sha256(doc):
        raise RunRecordError(f"{path} was changed after the run was created (its content hash does not match); "
                             f"start a new run instead of editing a record")
    return doc


def _check_manifest(doc: Mapping[str, Any], path: Path) -> None:
    def bad(what: str) -> RunRecordError:
        return RunRecordError(f"{path}: {what}")

    try:
        GAConfig.from_dict(doc["config"])
    except KeyError:
        raise bad("missing 'config'") from None
    except (InvalidInputError, TypeError) as err:
        raise bad(f"config: {err}") from None
    seed = doc.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise bad(f"seed must be a non-negative integer of at most 128 bits, got {seed!r}")
    sessions = doc.get("sessions", [])
    if not isinstance(sessions, list) or not all(isinstance(x, dict) for x in sessions):
        raise bad("sessions must be a list of objects")
    every = doc.get("checkpoint_every", 10)
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise bad(f"checkpoint_every must be an integer >= 1, got {every!r}")
    strategy = doc.get("strategy")
    if not isinstance(strategy, dict) or not isinstance(strategy.get("name"), str) \
            or not isinstance(strategy.get("params"), dict):
        raise bad("strategy must be {'name': ..., 'params': {...}}")
    robot = doc.get("robot")
    if not isinstance(robot, dict) or not {"geometry", "file", "name"} <= set(robot) \
            or not isinstance(robot["geometry"], dict) or not isinstance(robot["file"], (str, type(None))) \
            or not isinstance(robot["name"], str):
        raise bad("robot must hold 'name', 'geometry' and 'file'")
    if not isinstance(doc.get("readings", {}), dict):
        raise bad("readings must be an object of reading names and values")
    try:
        from_manifest(doc)
    except InvalidInputError as err:
        raise bad(f"readings: {err}") from None
    if robot.get("embedded", False) not in (True, False) or (robot.get("embedded") and robot["file"] != ROBOT_COPY):
        raise bad(f"robot: 'embedded' must be true or false, and an embedded robot's file must be {ROBOT_COPY!r}")
    plugins = doc.get("plugins", [])
    if not isinstance(plugins, list) or not all(isinstance(p, str) for p in plugins):
        raise bad("plugins must be a list of names")


def _state_from_doc(doc: Mapping[str, Any], config: GAConfig, where: str, learning: bool = False) -> GAState:
    """A checkpoint's ``state`` (version 2, no history yet), checked against the run's config."""
    try:
        s = doc["state"]
        population = _decode_luts(s["population"], config.n_states, f"{where}: population")
        best = _decode_luts([s["best_lut"]], config.n_states, f"{where}: best_lut")[0]
        fitness = np.asarray(s["fitness"], dtype=np.float64)
        rng = {k: dict(s["rng_states"][k]) for k in STREAMS}
        for name, st in rng.items():
            if st.get("bit_generator") != "PCG64":
                raise RunRecordError(f"{where}: rng_states.{name} is not a PCG64 state")
            np.random.PCG64().state = st
        state = GAState(population=population, fitness=fitness, generation=s["generation"],
                        evaluations=s["evaluations"], rng_states=rng, best_lut=best,
                        best_fitness=s["best_fitness"], best_generation=s["best_generation"], history=(),
                        elapsed_s=s["elapsed_s"], stop_reason=s["stop_reason"])
    except RunRecordError:
        raise
    except (KeyError, TypeError, ValueError, OverflowError) as err:
        raise RunRecordError(f"{where} is incomplete or invalid: {type(err).__name__} {err}") from None
    _check_state(state, config, where, learning)
    return state


def _check_state(state: GAState, config: GAConfig, where: str, learning: bool = False) -> None:
    """Refuse impossible states: what a real run of ``config`` can never produce.

    ``learning``: the run's fitness learns as it goes (:mod:`hexlab.transfer`'s
    transferability re-scores the population), so its best may fall; the best must
    still be where the log reaches it, but need not be where it was first reached.
    """
    def bad(what: str) -> RunRecordError:
        return RunRecordError(f"{where}: impossible state: {what}")

    p = config.population_size
    g = state.generation
    for name in ("generation", "evaluations", "best_generation"):
        value = getattr(state, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise bad(f"{name} must be a non-negative integer, got {value!r}")
    if state.population.shape != (p, 18, 9):
        raise bad(f"population has shape {state.population.shape}, the run's population is {p}")
    if state.population.min() < 0 or state.population.max() >= config.n_states:
        raise bad(f"population holds states outside 0..{config.n_states - 1}")
    if state.fitness.shape != (p,) or not np.all(np.isfinite(state.fitness)):
        raise bad(f"fitness must be {p} finite numbers")
    if not isinstance(state.best_fitness, float) or state.best_fitness != float(state.fitness.max()):
        raise bad(f"best_fitness {state.best_fitness!r} is not the population's best {float(state.fitness.max())!r}")
    if state.best_generation > g:
        raise bad(f"best_generation {state.best_generation} is after generation {g}")
    if state.evaluations != p * (g + 1):
        raise bad(f"evaluations {state.evaluations} != population x (generation + 1) = {p * (g + 1)}")
    if not isinstance(state.elapsed_s, (int, float)) or not math.isfinite(state.elapsed_s) or state.elapsed_s < 0:
        raise bad(f"elapsed_s must be a finite number >= 0, got {state.elapsed_s!r}")
    if state.stop_reason is not None and state.stop_reason not in STOP_REASONS:
        raise bad(f"unknown stop_reason {state.stop_reason!r}")
    rows = state.history
    if rows:
        if len(rows) != g + 1:
            raise bad(f"{len(rows)} generations logged for generation {g}")
        if rows[-1].best != state.best_fitness or rows[-1].evaluations != state.evaluations:
            raise bad("the last logged generation does not match the state")
        if rows[state.best_generation].best != state.best_fitness or (not learning and
                state.best_generation > 0 and rows[state.best_generation - 1].best >= state.best_fitness):
            raise bad(f"best_generation {state.best_generation} is not where the log first reaches the best")


def _read_checkpoint(run_dir: Path, manifest: Mapping[str, Any]) -> dict[str, Any] | None:
    """The version-2 checkpoint document, checked against itself and the manifest (``None``: none yet)."""
    path = run_dir / CHECKPOINT
    if not os.path.lexists(path):
        return None
    doc = read_json(path, "checkpoint", _MAX_CHECKPOINT_BYTES, root=run_dir)
    if doc.get("format") != _CHECKPOINT_FORMAT:
        raise RunRecordError(f"{path} is not a hexlab checkpoint (format {doc.get('format')!r})")
    if doc.get("version") != VERSION:
        raise RunRecordError(f"{path}: checkpoint version {doc.get('version')!r}, expected {VERSION}")
    check_signed(doc, path)
    if doc.get("run_sha256") != run_sha256(manifest):
        raise RunRecordError(f"{path} belongs to another run than {run_dir / MANIFEST} (run hashes differ)")
    if doc.get("status") not in STATUSES:
        raise RunRecordError(f"{path}: unknown status {doc.get('status')!r}")
    log = doc.get("log")
    if not isinstance(log, dict) or any(isinstance(log.get(k), bool) or not isinstance(log.get(k), int)
                                        or log[k] < 0 for k in ("rows", "bytes")):
        raise RunRecordError(f"{path}: 'log' must give rows and bytes")
    return doc


def _read_log(run_dir: Path, log: Mapping[str, Any]) -> tuple[bytes, list[GenerationStats]]:
    """The log prefix a checkpoint vouches for, checked against its hash."""
    path = run_dir / LOG
    data = read_prefix(path, log["bytes"], "generation log", RunRecordError, root=run_dir)  # no link, FIFO, device
    if len(data) != log["bytes"] or _sha256(data) != log.get("sha256"):
        raise RunRecordError(f"{path} does not hold the {log['rows']} generations its checkpoint vouches for "
                             f"(truncated or edited)")
    rows = _parse_rows(data, str(path))
    if len(rows) != log["rows"]:
        raise RunRecordError(f"{path}: {len(rows)} generations, its checkpoint says {log['rows']}")
    return data, rows


def _load_v2(run_dir: Path, manifest: Mapping[str, Any]) -> tuple[GAState | None, dict | None, bytes]:
    """``(state with history, checkpoint doc, log prefix)`` of a version-2 record; ``(None, None, b"")`` if unsaved."""
    doc = _read_checkpoint(run_dir, manifest)
    if doc is None:
        return None, None, b""
    config = GAConfig.from_dict(manifest["config"])
    where = str(run_dir / CHECKPOINT)
    learning = _learns(manifest)
    state = _state_from_doc(doc, config, where, learning)
    data, rows = _read_log(run_dir, doc["log"])
    state = state.replace(history=tuple(rows))
    _check_state(state, config, where, learning)
    return state, doc, data


def _load_v1(run_dir: Path, manifest: Mapping[str, Any]) -> GAState | None:
    """The state of a version-1 checkpoint (history inside), checked; ``None`` if there is none."""
    path = run_dir / CHECKPOINT
    if not os.path.lexists(path):
        return None
    doc = read_json(path, "checkpoint", _MAX_CHECKPOINT_BYTES, root=run_dir)
    if doc.get("format") != _CHECKPOINT_FORMAT or doc.get("version") != 1:
        raise RunRecordError(f"{path} is not a version-1 hexlab checkpoint")
    config = GAConfig.from_dict(manifest["config"])
    try:
        data = doc["state"]
        history = data["history"]
        rows = tuple(GenerationStats(**{c: history[c][i] for c in _COLUMNS}) for i in range(len(history["generation"])))
        rng = {k: dict(data["rng_states"][k]) for k in STREAMS}
        for st in rng.values():
            np.random.PCG64().state = st
        population = np.asarray(data["population"], dtype=np.int64)
        best = np.asarray(data["best_lut"], dtype=np.int64)
        if population.ndim != 3 or best.shape != (18, 9) or population.min() < 0 or population.max() >= config.n_states \
                or best.min() < 0 or best.max() >= config.n_states:
            raise ValueError("population or best_lut out of shape or range")
        state = GAState(population=population.astype(np.int8), fitness=np.asarray(data["fitness"], dtype=np.float64),
                        generation=data["generation"], evaluations=data["evaluations"], rng_states=rng,
                        best_lut=best.astype(np.int8), best_fitness=data["best_fitness"],
                        best_generation=data["best_generation"], history=rows, elapsed_s=data["elapsed_s"],
                        stop_reason=data.get("stop_reason"))
    except (KeyError, TypeError, ValueError, OverflowError, IndexError) as err:
        raise RunRecordError(f"checkpoint {path} is incomplete or invalid: {type(err).__name__} {err}") from None
    _check_state(state, config, str(path))
    return state


def read_state(run_dir: str | Path) -> GAState | None:
    """The run's last saved :class:`GAState`, with its history, checked (``None``: nothing saved yet)."""
    run_dir = Path(run_dir)
    manifest = read_manifest(run_dir)
    if manifest["version"] == 1 and not _is_v2_checkpoint(run_dir):
        return _load_v1(run_dir, manifest)
    return _load_v2(run_dir, manifest)[0]


def _is_v2_checkpoint(run_dir: Path) -> bool:
    """A version-1 manifest beside a version-2 checkpoint: a migration that was interrupted."""
    try:
        return json.loads(read_limited(run_dir / CHECKPOINT, _MAX_CHECKPOINT_BYTES, error=RunRecordError,
                                       root=run_dir)).get("version") == VERSION
    except (RunRecordError, ValueError, AttributeError, RecursionError):
        return False


def read_record(run_dir: str | Path) -> dict[str, Any]:
    """One consistent snapshot of a run: the manifest plus the progress of its last checkpoint.

    Besides the manifest's keys: ``status`` (``created`` before the first save),
    ``stop_reason``, ``generation``, ``best_fitness``, ``best_generation``,
    ``best_gait`` (its file), ``best_states`` (``(18, 9)`` list), ``timings``
    (``elapsed_s``, ``evaluations``, ``evaluations_per_s``, ``updated_at``) and
    ``history`` (the :class:`GenerationStats` up to that checkpoint). Everything
    comes from one checkpoint read, so a writer saving meanwhile cannot mix two
    generations. Version-1 records are read from their manifest.
    """
    run_dir = Path(run_dir)
    manifest = read_manifest(run_dir)
    out = dict(manifest)
    if manifest["version"] == 1 and not _is_v2_checkpoint(run_dir):
        return _snapshot_v1(run_dir, out)
    state, doc, _ = _load_v2(run_dir, manifest)
    if state is None:
        out.update(status="created", stop_reason=None, generation=None, best_fitness=None, best_generation=None,
                   best_gait=None, best_states=None, timings={}, history=())
        return out
    out.update(
        status=doc["status"], stop_reason=state.stop_reason, generation=state.generation,
        best_fitness=state.best_fitness, best_generation=state.best_generation,
        best_gait=f"{BEST_DIR}/gen_{state.best_generation:04d}.json",
        best_states=np.asarray(state.best_lut).tolist(),
        timings={"updated_at": doc.get("updated_at"), "elapsed_s": state.elapsed_s, "evaluations": state.evaluations,
                 "evaluations_per_s": state.evaluations / state.elapsed_s if state.elapsed_s > 0 else None},
        history=state.history,
    )
    return out


def _snapshot_v1(run_dir: Path, out: dict[str, Any]) -> dict[str, Any]:
    from hexlab.gait import parse_gait

    out.setdefault("generation", None)
    if out.get("generation") is None:
        out.update(status="created", best_states=None, history=())
        return out
    for key in ("generation", "best_generation"):
        if isinstance(out.get(key), bool) or not isinstance(out.get(key), int) or out[key] < 0:
            raise RunRecordError(f"{run_dir / MANIFEST}: {key} must be a non-negative integer, got {out.get(key)!r}")
    best = out.get("best_fitness")
    if isinstance(best, bool) or not isinstance(best, (int, float)) or not math.isfinite(best):
        raise RunRecordError(f"{run_dir / MANIFEST}: best_fitness must be a finite number, got {best!r}")
    if not isinstance(out.get("timings", {}), dict):
        raise RunRecordError(f"{run_dir / MANIFEST}: timings must be an object")
    candidates = [run_dir / str(out.get("best_gait") or ""), run_dir / LEGACY_BEST]
    gait_file = next((p for p in candidates if p.suffix == ".json" and ".." not in p.relative_to(run_dir).parts
                      and os.path.lexists(p)), None)
    if gait_file is None:
        raise RunRecordError(f"no best gait recorded in {run_dir}")
    data = read_limited(gait_file, 1 << 20, "best gait", RunRecordError, root=run_dir)
    try:
        out["best_states"] = parse_gait(data, fmt="json", source=str(gait_file)).states.tolist()
    except HexlabError as err:
        raise RunRecordError(str(err)) from None
    history = ()
    if (run_dir / LEGACY_GENERATIONS).is_file():
        frame = _read_legacy_csv(run_dir)
        history = tuple(GenerationStats(**{c: (int(r[c]) if c in ("generation", "evaluations", "offspring_won")
                                               else float(r[c])) for c in _COLUMNS}) for r in frame)
    out["history"] = history
    return out


def _read_legacy_csv(run_dir: Path) -> list[dict[str, str]]:
    path = run_dir / LEGACY_GENERATIONS
    text = decode_text(read_limited(path, _MAX_CHECKPOINT_BYTES, "generations table", RunRecordError, root=run_dir),
                       str(path), RunRecordError)
    return list(csv.DictReader(io.StringIO(text)))


def read_generations(run_dir: str | Path):
    """The run's per-generation table up to its last checkpoint, as a :class:`pandas.DataFrame`."""
    import pandas as pd

    rows = read_record(run_dir)["history"]
    if not rows:
        raise RunRecordError(f"no generation saved yet in {run_dir}")
    return pd.DataFrame([{c: getattr(r, c) for c in _COLUMNS} for r in rows], columns=list(_COLUMNS))


def best_gait(run_dir: str | Path):
    """The run's best gait at its last checkpoint (:class:`hexlab.gait.Gait`)."""
    from hexlab.gait import Gait

    record = read_record(run_dir)
    if record["best_states"] is None:
        raise RunRecordError(f"no best gait recorded in {run_dir} yet")
    return Gait(record["best_states"], name=_best_name(Path(run_dir), record["best_generation"] or 0,
                                                      record["strategy"]["name"], record["best_fitness"] or 0.0))


def _best_name(run_dir: Path, generation: int, strategy: str, fitness: float) -> str:
    return f"{run_dir.name} gen {generation} {strategy} {fitness:.4f}"


def list_runs(root: str | Path, problems: list[tuple[Path, str]] | None = None) -> list[Path]:
    """Run folders directly under ``root``, newest first (by the last save).

    A folder is listed only when it reads as a consistent hexlab run with at least
    one saved generation. Folders being created, other folders and corrupt records
    are skipped, not errors; pass a list as ``problems`` to collect
    ``(folder, message)`` for every record that is there but unreadable. A missing
    ``root`` gives ``[]``.
    """
    root = Path(root)
    if not root.is_dir():
        return []
    found = []
    for path in root.glob(f"*/{MANIFEST}"):
        folder = path.parent
        try:
            record = read_record(folder)  # bounded reads of regular files only: a FIFO or /dev/zero cannot hang it
            stamp = (folder / CHECKPOINT) if os.path.lexists(folder / CHECKPOINT) else path
            mtime = stamp.lstat().st_mtime
        except HexlabError as err:
            if problems is not None and path.exists() and not _being_written(path):
                problems.append((folder, str(err)))
            continue
        except OSError:  # vanished meanwhile
            continue
        if record.get("generation") is None:
            continue  # created, nothing saved yet
        found.append((mtime, folder.name, folder))
    return [folder for _, _, folder in sorted(found, reverse=True)]


def _being_written(manifest: Path) -> bool:
    try:
        data = read_limited(manifest, _MAX_MANIFEST_BYTES, "run manifest", RunRecordError, root=manifest.parent)
        return json.loads(data).get("format") != _RUN_FORMAT
    except RunRecordError:
        return False  # a FIFO, a link, too large: there, and unreadable
    except (ValueError, AttributeError, RecursionError):
        return True  # half-written, or not a run at all: not a problem worth a notice


def archive_run(run_dir: str | Path) -> bytes:
    """The run record as zip bytes, every file under ``<folder name>/`` (for a download).

    Atomic-write temporaries (``.name.*.tmp``) and the lock file are left out. Raises
    :class:`RunRecordError` if ``run_dir`` is not a run folder.
    """
    import zipfile

    run_dir = Path(run_dir)
    read_manifest(run_dir)
    buf = io.BytesIO()
    total = 0
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(run_dir.rglob("*")):
            if path.is_symlink() or path.name.startswith(".") or not path.is_file():
                continue  # links, FIFOs and devices are not part of a record
            data = read_limited(path, _MAX_ARCHIVE_BYTES - total, "record file", RunRecordError, root=run_dir)
            total += len(data)
            zf.writestr((Path(run_dir.name) / path.relative_to(run_dir)).as_posix(), data)
    return buf.getvalue()


def reproduce_command(out: str | Path, config: GAConfig, strategy: str, params: Mapping[str, Any],
                      seed: int, robot_file: str | None, checkpoint_every: int, plugins: Sequence[str] = (),
                      readings: Mapping[str, Any] | None = None, transfer=None) -> str:
    """The ``hexlab evolve`` command line that repeats a run (strategy parameters, readings and transfer included)."""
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
    if transfer is not None and transfer.method != "none":
        from hexlab.transfer import TransferConfig

        args += ["--transfer", transfer.method]
        default_transfer = TransferConfig()
        for key, value in transfer.used().items():
            if key != "method" and value != getattr(default_transfer, key):
                args += ["--transfer-param", f"{key}={value}"]
    args += ["--seed", str(seed), "--out", str(out)]
    return shlex.join(args)


# ------------------------------------------------------------------ the run


class Run(Record):
    """A GA run bound to its folder. Create with :meth:`create` or :meth:`open` (resume).

    A :class:`Run` holds the folder's one-writer lock from creation until it is
    finished or :meth:`close` d; driving, saving and closing follow
    :class:`hexlab.records.Record`.

    Attributes:
        run_dir: the folder.
        ga: the :class:`GeneticAlgorithm` (its config holds the current budget).
        state: the last finished generation's :class:`GAState` (``None`` before init).
        manifest: the manifest dict as last written.
        saved_generation: the generation of the last checkpoint (-1: none yet).
    """

    FORMAT = _RUN_FORMAT
    KIND = "run"
    UNIT = "gen"
    VERB = "evolve"

    def __init__(self, run_dir: Path, ga: GeneticAlgorithm, manifest: dict[str, Any], state: GAState | None,
                 checkpoint_every: int, lock: dict, log: _Log) -> None:
        self.ga = ga
        self.state = state
        self._pending_best: list[tuple[int, np.ndarray, float]] = []
        self._log = log
        super().__init__(run_dir, manifest, lock, checkpoint_every)

    @property
    def saved_generation(self) -> int:
        """The generation of the last checkpoint (-1: none yet)."""
        return self.saved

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
        transfer=None,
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
            transfer: a :class:`hexlab.transfer.TransferConfig` (or its dict): how the run makes
                its gaits walk in MuJoCo too; recorded under ``"transfer"`` (absent: the model alone).

        Raises:
            FolderLockedError: another process is writing ``out``.
        """
        from hexlab.fitness import load_plugins
        from hexlab.transfer import TransferConfig

        plugins = [str(Path(p).resolve()) if p.endswith(".py") else p for p in plugins]
        load_plugins(plugins)
        out = Path(out)
        config = config or GAConfig()
        if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) or checkpoint_every < 1:
            raise InvalidInputError(f"checkpoint_every must be an integer >= 1, got {checkpoint_every!r}")
        if out.exists() and not out.is_dir():
            raise InvalidInputError(f"out must be a folder, got the file {out}")
        robot = cls._robot(robot, robot_file)
        if config.n_states != robot.states:
            raise InvalidInputError(f"GAConfig.n_states ({config.n_states}) must equal the robot's states ({robot.states})")
        readings, params, config = apply_readings(strategy, strategy_params, readings, config)
        if transfer is not None and not isinstance(transfer, TransferConfig):
            transfer = TransferConfig.from_dict(transfer)
        transfer = None if transfer is None or transfer.method == "none" else transfer
        ga = _make_ga(robot, strategy, params, summarize, readings, config, seed, transfer)
        embedded = robot_file is None and robot.to_dict() != cls._robot(None, None).to_dict()
        robot_file = ROBOT_COPY if embedded else str(robot_file) if robot_file else None  # None: the default robot
        robot_entry = {"name": robot.name, "file": robot_file, "source": robot.source, "geometry": robot.to_dict()}
        if embedded:
            robot_entry["embedded"] = True
        manifest = {
            **header(_RUN_FORMAT, VERSION),
            "config": config.to_dict(),
            "strategy": {"name": strategy, "params": params},
            "readings": readings,
            **({"transfer": transfer.to_dict()} if transfer else {}),
            "robot": robot_entry,
            "seed": ga.seed,
            "plugins": plugins,
            "checkpoint_every": checkpoint_every,
            "command": list(command) if command is not None else list(sys.argv),
            "reproduce": reproduce_command(out, config, strategy, params, ga.seed,
                                           str(out / ROBOT_COPY) if embedded else robot_file, checkpoint_every,
                                           plugins, readings, transfer),
            "sessions": [session(from_generation=0, hexlab_version=hexlab.__version__)],
        }
        manifest["run_sha256"] = run_sha256(manifest)

        def occupied() -> str:
            saved = (out / CHECKPOINT).exists()
            return (f"{out} already holds a run{'' if saved else ' with nothing saved yet'}; continue it with "
                    f"`hexlab resume {shlex.quote(str(out))}`{'' if saved else ' (it restarts from generation 0)'}, "
                    f"or use --force to replace it")

        def begin(lock: dict) -> "Run":
            if embedded:
                from hexlab.robot import robot_to_toml

                atomic_write_text(out / ROBOT_COPY, robot_to_toml(robot), root=out, what="robot copy")
            atomic_write_json(out / MANIFEST, manifest, root=out, what="run manifest")
            return cls(out, ga, manifest, None, checkpoint_every, lock, _Log(out / LOG))

        # the checkpoint goes first: a crash half-way leaves no checkpoint to mix with the new manifest
        stale = lambda: [out / CHECKPOINT, out / LOG, out / LEGACY_GENERATIONS, out / LEGACY_POPULATION,  # noqa: E731
                         *files_inside(out, BEST_DIR, "gen_*.json", "best gait", RunRecordError)]
        return cls._create(out, overwrite, occupied, stale, begin)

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
        """Reopen a run from its last checkpoint to continue it (from generation 0 if none was saved).

        The record is checked first: manifest and checkpoint must belong together,
        the log must hold what the checkpoint vouches for, and the population must
        score the fitness recorded for it (re-evaluated here).

        Args:
            generations: new generation budget (default: the recorded one).
            wall_time_s: new wall-time budget (default: the recorded one).
            robot: override the robot (must have the recorded geometry).
            plugins: modules or ``.py`` files the caller names to register a plug-in
                strategy. The plugins listed in the manifest are never imported (a
                record is data): a run of a plug-in strategy needs them named here.

        Raises:
            RunRecordError: not a run, an inconsistent or edited record (naming the file).
            FolderLockedError: another process is writing the run.
        """
        from hexlab.fitness import load_plugins

        run_dir = Path(run_dir)
        # a clear error before anything is locked or created
        check_model_version(read_manifest(run_dir), str(run_dir))
        return cls._reopen(run_dir, lambda lock: cls._open_locked(run_dir, lock, generations, wall_time_s, summarize,
                                                                   robot, plugins, load_plugins))

    @classmethod
    def _open_locked(cls, run_dir, lock, generations, wall_time_s, summarize, robot, plugins, load_plugins) -> "Run":
        manifest = read_manifest(run_dir)
        files_inside(run_dir, BEST_DIR, "gen_*.json", "best gait", RunRecordError)  # best/ is a folder, not a link
        legacy = manifest["version"] == 1 and not _is_v2_checkpoint(run_dir)
        doc = None
        if legacy:
            state, prefix = _load_v1(run_dir, manifest), None
        else:
            state, doc, prefix = _load_v2(run_dir, manifest)
        load_plugins(list(plugins))
        strategy = require_strategy(manifest, run_dir)
        config = GAConfig.from_dict(manifest["config"])
        params = manifest["strategy"]["params"]
        seed = manifest["seed"]
        robot_file = manifest["robot"]["file"]
        if manifest["robot"].get("embedded"):
            robot_file = str(run_dir / ROBOT_COPY)
        changes = {k: v for k, v in (("generations", generations), ("wall_time_s", wall_time_s)) if v is not None}
        config = config.replace(**changes) if changes else config
        try:
            if robot is None and manifest["robot"].get("embedded"):  # the run's own copy: no link followed to it
                from hexlab.robot import parse_robot

                robot = parse_robot(read_limited(run_dir / ROBOT_COPY, 64 * 1024, "robot copy", RunRecordError,
                                                 root=run_dir), source=robot_file)
            elif robot is None:
                robot = cls._robot(None, robot_file)
            readings = from_manifest(manifest)
            transfer = _transfer_of(manifest)
            kept = (doc or {}).get("state", {}).get("transfer", {}) if transfer else {}
            if not isinstance(kept, dict) or not isinstance(kept.get("observations", []), list):
                raise InvalidInputError(f"{CHECKPOINT}: transfer must hold a list of observations")
            ga = _make_ga(robot, strategy, params, summarize, readings, config, seed, transfer,
                          kept.get("observations", []), state.evaluations if state else 0)
        except InvalidInputError as err:
            raise RunRecordError(f"{run_dir / MANIFEST}: {err}") from None
        if robot.to_dict() != manifest["robot"]["geometry"]:
            raise RunRecordError(
                f"the robot geometry ({robot_file or 'default robot'}) differs from the one recorded in {run_dir / MANIFEST}")
        if state is not None:
            population = np.asarray(state.population)
            rescore = getattr(ga, "transfer", None)
            try:
                scored = np.asarray(ga.evaluate(population) if rescore is None
                                    else rescore.evaluate(population, charge=False), dtype=np.float64)
            except InvalidInputError as err:  # a parameter the strategy refuses only when it scores
                raise RunRecordError(f"{run_dir / MANIFEST}: {err}") from None
            if not np.allclose(scored, state.fitness, rtol=1e-9, atol=1e-9):
                raise RunRecordError(f"{run_dir / CHECKPOINT}: the recorded fitness does not match its population "
                                     f"(re-scored now); the checkpoint was edited or made by another model")
        every = manifest.get("checkpoint_every", 10)
        manifest = {k: v for k, v in manifest.items() if k not in _PROGRESS}  # a version-1 manifest held progress
        manifest["version"] = VERSION
        manifest["config"] = config.to_dict()
        manifest["readings"] = readings
        manifest["reproduce"] = reproduce_command(run_dir, config, strategy, params, seed, robot_file, every,
                                                  manifest.get("plugins", []), readings, transfer)
        manifest.setdefault("sessions", []).append(session(hexlab_version=hexlab.__version__,
                                                           from_generation=state.generation if state else 0))
        manifest["run_sha256"] = run_sha256(manifest)
        if state is None:  # killed before its first checkpoint: the seed restarts it exactly
            remove_inside(run_dir, files_inside(run_dir, BEST_DIR, "gen_*.json", "best gait", RunRecordError),
                          "best gait", RunRecordError)
        log = _Log(run_dir / LOG, b"" if legacy or state is None else prefix)
        run = cls(run_dir, ga, manifest, None if state is None else state.replace(stop_reason=None), every, lock, log)
        if legacy:  # migrate: the whole history into the log, a version-2 checkpoint, then the manifest
            for row in state.history:
                log.append(row)
            run.saved = -1
            run.save(status="interrupted", sync=True)
        atomic_write_json(run_dir / MANIFEST, manifest, root=run_dir, what="run manifest")
        if legacy:
            remove_inside(run_dir, [run_dir / LEGACY_GENERATIONS, run_dir / LEGACY_POPULATION], "old record file",
                          RunRecordError)
        return run

    @staticmethod
    def _robot(robot, robot_file):
        if robot is not None:
            return robot
        from hexlab.robot import default_robot, load_robot

        return load_robot(robot_file) if robot_file else default_robot()

    # -- the record's hooks (hexlab.records.Record)
    def generations(self) -> Iterator[GAState]:
        """Run the GA, yielding each finished generation's state; records as it goes (:meth:`Record.steps`)."""
        return self.steps()

    def _advance(self) -> Iterator[GAState]:
        for state in self.ga.run(self.state):
            with signals_deferred():  # the log, the pending best gaits and the state change together
                self._observe(state)
            yield state

    def _position(self) -> int | None:
        return None if self.state is None else self.state.generation

    def _spent(self) -> bool:
        start = self.state
        if start is not None and self.ga.stop_reason(start):
            self.state = start.replace(stop_reason=self.ga.stop_reason(start))
            return True
        return False

    def _done(self, state: GAState) -> bool:
        return state.stop_reason is not None

    def _result(self) -> GAState:
        return self.state

    def _released(self) -> None:
        if self._log is not None:
            self._log.close()
            self._log = None

    def progress(self) -> Progress:
        s = self.state
        return Progress(0 if s is None else s.generation, self.ga.config.generations,
                        None if s is None else s.best_fitness, 0 if s is None else s.evaluations,
                        0.0 if s is None else s.elapsed_s, s is not None and s.stop_reason is not None)

    def saved_text(self) -> str | None:
        return None if self.saved < 0 else f"generations 0..{self.saved}"

    def outcome_text(self) -> str:
        from hexlab.evolution import stop_text

        s = self.state
        return (f"{stop_text(s.stop_reason)} after {s.generation} generations; best fitness {s.best_fitness:.4f} "
                f"(generation {s.best_generation})")

    def _observe(self, state: GAState) -> None:
        previous = self.state
        if previous is None or state.best_generation != previous.best_generation:
            self._pending_best.append((state.best_generation, np.array(state.best_lut), state.best_fitness))
        self._log.append(state.history[-1])
        self.state = state

    def _write(self, status: str, sync: bool) -> None:
        """Write the new best gaits, the new log rows, then the checkpoint (one atomic rename)."""
        from hexlab.gait import Gait, gait_to_json

        state = self.state
        strategy = self.manifest["strategy"]["name"]
        for generation, lut, fit in self._pending_best:
            gait = Gait(lut, name=_best_name(self.run_dir, generation, strategy, fit))
            atomic_write_bytes(self.run_dir / BEST_DIR / f"gen_{generation:04d}.json",
                               gait_to_json(gait).encode(), sync=False, root=self.run_dir, what="best gait")
        self._pending_best.clear()
        log = self._log.write(sync)
        doc = {
            "format": _CHECKPOINT_FORMAT,
            "version": VERSION,
            "run_sha256": self.manifest["run_sha256"],
            "status": status,
            "updated_at": now(),
            "log": log,
            "state": {
                "generation": state.generation,
                "evaluations": state.evaluations,
                "population": _encode_luts(state.population),
                "fitness": state.fitness.tolist(),
                "rng_states": {k: dict(v) for k, v in state.rng_states.items()},
                "best_lut": _encode_luts(np.asarray(state.best_lut)[None])[0],
                "best_fitness": state.best_fitness,
                "best_generation": state.best_generation,
                "elapsed_s": state.elapsed_s,
                "stop_reason": state.stop_reason if status == "finished" else None,
            },
        }
        transfer = getattr(self.ga, "transfer", None)
        if transfer is not None and transfer.config.method == "transferability":
            doc["state"]["transfer"] = {"observations": [o.to_dict() for o in transfer.observations]}
        atomic_write_bytes(self.run_dir / CHECKPOINT, (signed_json(doc) + "\n").encode(), sync=sync,
                           root=self.run_dir, what="checkpoint")
        if sync:
            fsync_folder(self.run_dir / BEST_DIR)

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
    """A short JSON-able summary of a run for ``hexlab show``, from one consistent snapshot."""
    record = read_record(run_dir)
    keys = ("status", "stop_reason", "generation", "best_fitness", "best_generation", "best_gait", "seed",
            "best_states")
    out = {k: record.get(k) for k in keys}
    out.update(
        strategy=record["strategy"]["name"],
        strategy_params=record["strategy"]["params"],
        readings=from_manifest(record),
        transfer=None if "transfer" not in record else _transfer_of(record).used(),
        robot=record["robot"]["name"],
        population_size=record["config"]["population_size"],
        generations_budget=record["config"]["generations"],
        elapsed_s=record.get("timings", {}).get("elapsed_s"),
        evaluations=record.get("timings", {}).get("evaluations"),
        reproduce=record.get("reproduce"),
        record_version=record["version"],
        model_version=model_version(record),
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
