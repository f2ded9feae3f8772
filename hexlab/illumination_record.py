"""Illumination run records: a folder per MAP-Elites run, checkpoints, exact resume.

A record folder (map record version 2)::

    maps/x/
      manifest.json    what was run and how to reproduce it; its ``map_sha256`` is a content
                       hash of everything that defines the map (written when a session starts)
      archive.npz      the elites as arrays: cell, states (N, 18, 9) int8, objective,
                       measures (N, D); centroids (C, D) for a CVT archive
      checkpoint.json  the one source of progress: iteration, evaluations, elapsed time, the
                       random streams' states, the history, the archive's statistics, the
                       archive's SHA-256 and size, the map's ``map_sha256``, its status and
                       its own SHA-256
      history.csv      the checkpoint's history as a table (for a reader; the checkpoint holds it)
      .lock            the one-writer lock (see :func:`hexlab.fileio.folder_lock`)

Creating, resuming, saving and closing follow :class:`hexlab.records.Record`, as a GA
run's record does: one writer at a time (the lock), signals held off during a save and
during an iteration (its randomness, archive and counters change together), a save on
Ctrl-C and on failure. Every file is written atomically and read bounded, with no link
followed inside the folder (:mod:`hexlab.fileio`); the checkpoint is written after the
archive it vouches for, so a crash at any moment leaves a loadable pair.

**Trust.** A record is checked before it is used (:func:`read_illumination`,
:func:`read_elites`, resume): the manifest against its hash and types, the checkpoint
against its own hash, the manifest's and the archive's; the archive's arrays, their
cells (worked out again from the measures), its statistics and the history against
each other. Resuming and ``hexlab adapt`` also re-score every elite and refuse a
quality or measure its gait does not give (``show`` does not: a map made by another
model version is shown as it is). The hashes are unkeyed: a forger who
recomputes them and keeps the state consistent is not stopped. The archive is an
``.npz`` of plain arrays (:func:`hexlab.fileio.read_npz`: no pickles, sizes checked
before anything is unpacked): nothing in a record is code. The zip entries carry a
fixed timestamp, so the same seed gives byte-identical ``archive.npz`` files whether
the run was stopped and resumed or not (``history.csv`` differs only in ``elapsed_s``).

A map killed before its first checkpoint restarts from its recorded seed on resume.
Version-1 maps (progress in the manifest, an unsigned checkpoint) are read and are
migrated to version 2 when resumed.

Typical use::

    run = IlluminationRun.create("maps/x", IlluminationConfig(evaluations=20_000), seed=1)
    run.execute()
    run = IlluminationRun.open("maps/x", evaluations=50_000)   # resume with a larger budget
    run.execute()
    elites = read_elites("maps/x")
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shlex
import sys
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from hexlab.errors import HexlabError, InvalidInputError, RunRecordError
from hexlab.fileio import (atomic_write_bytes, atomic_write_json, atomic_write_text, npz_arrays, read_limited,
                           remove_inside)
from hexlab.illumination import STREAMS, Elites, Illumination, IlluminationConfig, IterationStats, qd_score
from hexlab.numerics import check_model_version, model_version
from hexlab.records import (MANIFEST, STATUSES, Progress, Record, check_signed, content_sha256, header, now, read_json,
                            record_format, session, signals_deferred, signed_json)

__all__ = ["IlluminationRun", "is_illumination", "read_illumination", "read_elites", "read_history", "load_map",
           "summarize_illumination", "map_sha256", "FORMAT", "VERSION"]

FORMAT = "hexlab-illumination"
VERSION = 2
ARCHIVE = "archive.npz"
HISTORY = "history.csv"
CHECKPOINT = "checkpoint.json"
_CHECKPOINT_FORMAT = "hexlab-illumination-checkpoint"
_MAX_CHECKPOINT_BYTES = 64 << 20
_MAX_ARCHIVE_BYTES = 256 << 20
_COLUMNS = tuple(f.name for f in fields(IterationStats))
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
#: Progress keys a version-1 manifest held (version 2 keeps progress in the checkpoint only).
_PROGRESS = ("status", "iteration", "evaluations", "filled", "coverage", "qd_score", "best", "timings")
#: Manifest keys that describe a session or the progress, not the map: left out of ``map_sha256``.
_VOLATILE = frozenset({"map_sha256", "version", "sessions", "command", "reproduce", "hexlab_version",
                       "python_version", "numpy_version", "ribs_version", "platform", *_PROGRESS})


def map_sha256(manifest: Mapping[str, Any]) -> str:
    """Content hash of what defines a map: settings (less the evaluation budget a resume may raise),
    descriptor, robot, seed and checkpoint interval (:func:`hexlab.records.content_sha256`)."""
    return content_sha256(manifest, _VOLATILE, ("evaluations",))


def _npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """An ``.npz`` (as :func:`numpy.savez`) with fixed entry timestamps: same arrays, same bytes."""
    buf = io.BytesIO()
    # Closed only when complete, not by a `with`: an interrupt inside writestr (a signal pending when the
    # save began) would make ZipFile's exit raise "Can't close the ZIP file ..." in place of the interrupt,
    # and the CLI would fail with a traceback instead of saving; the unfinished in-memory archive is dropped.
    zf = zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED)
    for name in sorted(arrays):
        member = io.BytesIO()
        np.lib.format.write_array(member, np.ascontiguousarray(arrays[name]), allow_pickle=False)
        info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_TIME)
        info.compress_type = zipfile.ZIP_DEFLATED
        zf.writestr(info, member.getvalue())
    zf.close()
    return buf.getvalue()


# ------------------------------------------------------------------ reading and checking a map


def _bad(path: Path, what: str) -> RunRecordError:
    return RunRecordError(f"{path}: {what}")


def _is_int(value: Any, low: int = 0, high: int | None = None) -> bool:
    return not isinstance(value, bool) and isinstance(value, int) and value >= low and (high is None or value <= high)


def _is_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def _read_manifest(run_dir: Path) -> dict[str, Any]:
    """The map's manifest, checked: its format and version, every key's type, and (version 2) its hash."""
    from hexlab.evolution import MAX_SEED

    if not run_dir.is_dir():
        raise RunRecordError(f"illumination folder not found: {run_dir}")
    path = run_dir / MANIFEST
    doc = read_json(path, "illumination manifest", root=run_dir)
    if doc.get("format") != FORMAT:
        raise RunRecordError(f"{path} is not an illumination record (format {doc.get('format')!r})")
    version = doc.get("version")
    if version not in (1, VERSION) or isinstance(version, bool):
        raise _bad(path, f"map record version {version!r} is not one this hexlab reads (1, {VERSION})")
    if not isinstance(doc.get("config"), dict):
        raise _bad(path, "missing 'config'")
    try:
        config = IlluminationConfig.from_dict(doc["config"])
    except (InvalidInputError, TypeError, ValueError) as err:
        raise _bad(path, f"config: {err}") from None
    d = doc.get("descriptor")
    if not isinstance(d, dict) or not isinstance(d.get("name"), str) or not isinstance(d.get("labels"), list) \
            or not all(isinstance(x, str) for x in d["labels"]) or not isinstance(d.get("ranges"), list) \
            or len(d["ranges"]) != len(d["labels"]) or not all(
                isinstance(r, list) and len(r) == 2 and all(_is_number(x) for x in r) and r[0] < r[1]
                for r in d["ranges"]) or not _is_int(d.get("cells"), 1):
        raise _bad(path, "descriptor must give name, labels, ranges ([low, high] per label) and cells")
    if d["name"] != config.descriptor:
        raise _bad(path, f"descriptor {d['name']!r} is not the config's {config.descriptor!r}")
    robot = doc.get("robot")
    if not isinstance(robot, dict) or not {"geometry", "file", "damage", "name"} <= set(robot) \
            or not isinstance(robot["geometry"], dict) or not all(
                isinstance(robot[k], (str, type(None))) for k in ("file", "damage", "name")):
        raise _bad(path, "robot must hold 'name', 'geometry', 'file' and 'damage'")
    _map_robot(doc, path)  # a robot geometry hexlab's loader takes, and its damage
    if not _is_int(doc.get("seed"), 0, MAX_SEED):
        raise _bad(path, f"seed must be an integer in 0..2**128 - 1, got {doc.get('seed')!r}")
    if not _is_int(doc.get("checkpoint_every", 10), 1):
        raise _bad(path, f"checkpoint_every must be an integer >= 1, got {doc.get('checkpoint_every')!r}")
    if "transfer" in doc:
        try:
            if _transfer_config(doc["transfer"]) is None:
                raise InvalidInputError("a map of the model alone records no transfer")
        except (InvalidInputError, TypeError) as err:
            raise _bad(path, f"transfer: {err}") from None
    sessions = doc.get("sessions", [])
    if not isinstance(sessions, list) or not all(isinstance(x, dict) for x in sessions):
        raise _bad(path, "sessions must be a list of objects")
    if version == VERSION and doc.get("map_sha256") != map_sha256(doc):
        raise RunRecordError(f"{path} was changed after the map was created (its content hash does not match); "
                             f"start a new map instead of editing a record")
    return {**doc, "config": config.to_dict()}  # every setting given (a key left out is its default)


def _map_robot(manifest: Mapping[str, Any], path: Path):
    """The robot a map was illuminated on, from the geometry its manifest records (and its damage)."""
    from hexlab.damage import damaged
    from hexlab.robot import robot_from_dict

    geometry = dict(manifest["robot"]["geometry"])
    try:
        robot = robot_from_dict({k: v for k, v in geometry.items() if k != "damage"}, source=str(path))
        damage = manifest["robot"]["damage"]
        robot = damaged(robot, damage) if damage else robot
    except HexlabError as err:
        raise _bad(path, f"robot: {err}") from None
    if robot.to_dict() != geometry:
        raise _bad(path, "robot: its geometry and damage do not agree")
    return robot


@dataclass(frozen=True)
class _Saved:
    """A map's last save, checked: its checkpoint document, elites, centroids and history."""

    doc: dict[str, Any]
    elites: Elites
    centroids: np.ndarray | None
    history: list[IterationStats]


def _history(rows: Any, path: Path, batch_size: int) -> list[IterationStats]:
    if not isinstance(rows, list) or not rows:
        raise _bad(path, "history must be a list of one row per iteration")
    out, before = [], 0
    for i, row in enumerate(rows):
        if not isinstance(row, dict) or set(row) != set(_COLUMNS):
            raise _bad(path, f"history row {i + 1} must hold {', '.join(_COLUMNS)}")
        if row["iteration"] != i + 1 or not _is_int(row["evaluations"], before + 1, before + batch_size) \
                or not _is_int(row["filled"], 0, row["evaluations"]) or not all(
                    _is_number(row[k]) for k in ("coverage", "qd_score", "elapsed_s")) or not (
                    _is_number(row["best"]) or row["best"] == -math.inf):
            raise _bad(path, f"impossible state: history row {i + 1} ({row.get('evaluations')!r} evaluations after "
                             f"{before}, batches of {batch_size})")
        before = row["evaluations"]
        out.append(IterationStats(**row))
    return out


def _check_rng(states: Any, path: Path) -> dict[str, dict]:
    if not isinstance(states, dict) or set(states) != set(STREAMS):
        raise _bad(path, f"rng_states must give the streams {', '.join(STREAMS)}")
    for name, state in states.items():
        try:
            if not isinstance(state, dict) or state.get("bit_generator") != "PCG64":
                raise ValueError("not a PCG64 state")
            np.random.PCG64().state = state
        except (TypeError, ValueError, KeyError, OverflowError) as err:
            raise _bad(path, f"rng_states.{name} is invalid: {err}") from None
    return {k: dict(v) for k, v in states.items()}


def _load(run_dir: Path, manifest: Mapping[str, Any]) -> _Saved | None:
    """The map's last save, checked against itself and the manifest; ``None`` before the first one."""
    import hashlib

    path = run_dir / CHECKPOINT
    if not os.path.lexists(path):
        return None
    doc = read_json(path, "checkpoint", _MAX_CHECKPOINT_BYTES, root=run_dir)
    if doc.get("format") != _CHECKPOINT_FORMAT or doc.get("version") != manifest["version"]:
        raise _bad(path, f"not a version-{manifest['version']} illumination checkpoint")
    config = IlluminationConfig.from_dict(manifest["config"])
    if manifest["version"] == VERSION:
        check_signed(doc, path)
        if doc.get("map_sha256") != map_sha256(manifest):
            raise RunRecordError(f"{path} belongs to another map than {run_dir / MANIFEST} (map hashes differ)")
        if doc.get("status") not in STATUSES:
            raise _bad(path, f"unknown status {doc.get('status')!r}")
    for key, low in (("iteration", 1), ("evaluations", 1)):
        if not _is_int(doc.get(key), low):
            raise _bad(path, f"{key} must be an integer >= {low}, got {doc.get(key)!r}")
    if not _is_number(doc.get("elapsed_s")) or doc["elapsed_s"] < 0:
        raise _bad(path, f"elapsed_s must be a finite number >= 0, got {doc.get('elapsed_s')!r}")
    if doc.get("seed", manifest["seed"]) != manifest["seed"]:
        raise RunRecordError(f"{path} belongs to another map than {run_dir / MANIFEST} (seeds differ)")
    _check_rng(doc.get("rng_states"), path)
    history = _history(doc.get("history"), path, config.batch_size)
    if (history[-1].iteration, history[-1].evaluations) != (doc["iteration"], doc["evaluations"]):
        raise _bad(path, "impossible state: the last history row is not the checkpoint's iteration and evaluations")
    # the archive: the bytes the checkpoint vouches for, read with every size checked first
    cells = manifest["descriptor"]["cells"]
    dims = len(manifest["descriptor"]["labels"])
    unpacked = cells * (18 * 9 + 8 * (3 + 2 * dims)) + 64 * 1024
    archive = run_dir / ARCHIVE
    if not os.path.lexists(archive):
        raise RunRecordError(f"archive not found: {archive} (its checkpoint vouches for one)")
    data = read_limited(archive, _MAX_ARCHIVE_BYTES, "archive", RunRecordError, root=run_dir)
    if hashlib.sha256(data).hexdigest() != doc.get("archive_sha256"):
        raise RunRecordError(f"{archive} does not match its checkpoint (changed or swapped)")
    arrays = npz_arrays(data, unpacked, f"archive {archive}", RunRecordError)
    elites, centroids = _elites(arrays, archive, cells, dims, manifest)
    stats = {"filled": len(elites), "qd_score": qd_score(elites.objective),
             "best": float(elites.objective.max()) if len(elites) else -math.inf}
    last = history[-1]
    recorded = doc.get("stats", {"filled": last.filled, "qd_score": last.qd_score, "best": last.best})
    if not isinstance(recorded, dict) or any(recorded.get(k) != v or getattr(last, k) != v for k, v in stats.items()):
        raise _bad(path, f"impossible state: the archive holds {stats['filled']} elites, QD-score {stats['qd_score']!r} "
                         f"and best {stats['best']!r}, which the checkpoint's statistics and history do not say")
    return _Saved(doc, elites, centroids, history)


def _elites(arrays: Mapping[str, np.ndarray], path: Path, cells: int, dims: int,
            manifest: Mapping[str, Any]) -> tuple[Elites, np.ndarray | None]:
    """The archive's arrays as :class:`Elites`, every shape, type and range checked, and each cell worked out
    again from its measures (an elite whose measures were swapped or edited sits in another cell)."""
    missing = [k for k in ("cell", "states", "objective", "measures") if k not in arrays]
    if missing:
        raise RunRecordError(f"archive {path} lacks the array {missing[0]!r}")
    unknown = sorted(set(arrays) - {"cell", "states", "objective", "measures", "centroids"})
    if unknown:
        raise RunRecordError(f"archive {path} holds an array {unknown[0]!r} a map does not have")
    n = arrays["cell"].shape[0] if arrays["cell"].ndim == 1 else -1
    for key, shape in {"cell": (n,), "states": (n, 18, 9), "objective": (n,), "measures": (n, dims)}.items():
        if arrays[key].shape != shape:
            raise RunRecordError(f"archive {path}: {key} has shape {arrays[key].shape}, expected {shape}")
    for key, kinds in {"cell": "iu", "states": "iu", "objective": "f", "measures": "f"}.items():
        if arrays[key].dtype.kind not in kinds:
            raise RunRecordError(f"archive {path}: {key} has dtype {arrays[key].dtype}")
    for key in ("objective", "measures"):
        if not np.all(np.isfinite(arrays[key])):
            raise RunRecordError(f"archive {path}: {key} holds non-finite values")
    n_states = _map_robot(manifest, path).states
    states, cell = arrays["states"], arrays["cell"]
    if states.size and (states.min() < 0 or states.max() >= n_states):
        raise RunRecordError(f"archive {path}: states must be servo states 0..{n_states - 1}")
    if n > cells or (n and (cell.min() < 0 or cell.max() >= cells or np.any(np.diff(cell) <= 0))):
        raise RunRecordError(f"archive {path}: cells must be distinct, sorted and in 0..{cells - 1}")
    centroids = arrays.get("centroids")
    if centroids is not None and (centroids.shape != (cells, dims) or centroids.dtype.kind != "f"
                                  or not np.all(np.isfinite(centroids))):
        raise RunRecordError(f"archive {path}: centroids must be ({cells}, {dims}) finite numbers")
    elites = Elites(cell=cell.astype(np.int64), states=states.astype(np.int8),
                    objective=arrays["objective"].astype(np.float64), measures=arrays["measures"].astype(np.float64))
    _check_cells(elites, centroids, path, manifest)
    return elites, centroids


def _check_cells(elites: Elites, centroids, path: Path, manifest: Mapping[str, Any]) -> None:
    try:
        from hexlab.illumination import get_descriptor, make_archive

        archive = make_archive(get_descriptor(manifest["descriptor"]["name"]), manifest["config"]["cvt_cells"],
                               centroids)
    except (ImportError, InvalidInputError):  # pyribs missing: the cells are checked when the map is resumed
        return
    if archive.cells != manifest["descriptor"]["cells"]:
        raise RunRecordError(f"archive {path}: the descriptor has {archive.cells} cells, the manifest says "
                             f"{manifest['descriptor']['cells']}")
    if len(elites) and not np.array_equal(np.asarray(archive.index_of(elites.measures)), elites.cell):
        raise RunRecordError(f"archive {path}: an elite's measures do not fall in its cell (edited or swapped)")


#: A ``mujoco`` map's check re-walks this many elites in MuJoCo (the best first), not all of them.
MUJOCO_RECHECK = 5


def _transfer_config(transfer):
    """A TransferConfig from a config, its dict or ``None``; ``None`` for the model alone."""
    if transfer is None:
        return None
    from hexlab.transfer import TransferConfig

    transfer = transfer if isinstance(transfer, TransferConfig) else TransferConfig.from_dict(transfer)
    return None if transfer.method == "none" else transfer


def _observations(saved, path: Path) -> list:
    """A transferability map's replays, from its checkpoint (``[]`` for any other map)."""
    kept = (saved.doc.get("transfer") or {}) if saved is not None else {}
    if not isinstance(kept, dict) or not isinstance(kept.get("observations", []), list):
        raise _bad(path, "transfer must hold a list of observations")
    return kept.get("observations", [])


def _rescore(elites: Elites, robot, config: IlluminationConfig, path: Path, transfer=None, observations=(),
             seed: int = 0) -> None:
    """Refuse elites whose gaits do not give their recorded quality and measures (re-evaluated now).

    A map with a transfer method is re-scored by it (the replays of a transferability map
    rebuild its GP); a ``mujoco`` map re-walks its :data:`MUJOCO_RECHECK` best elites in MuJoCo.
    """
    if not len(elites):
        return
    from hexlab.illumination import _quality, evaluate_behaviour

    try:
        objective, measures = evaluate_behaviour(robot, elites.states, config.descriptor, config.quality,
                                                 config.quality_params)
    except InvalidInputError as err:  # a setting the scoring refuses (the config's own check let it through)
        raise _bad(path.with_name(MANIFEST), f"config: {err}") from None
    recorded = elites.objective
    if transfer is not None:
        from hexlab.transfer import Transfer

        try:
            fitness = Transfer(transfer, robot, _quality(config.quality, config.quality_params)[0], "paper", seed,
                               observations)
        except InvalidInputError as err:
            raise _bad(path, f"transfer: {err}") from None
        states = elites.states
        if transfer.method == "mujoco":
            rows = np.argsort(-elites.objective, kind="stable")[:MUJOCO_RECHECK]
            states, recorded = states[rows], recorded[rows]
        objective = fitness.evaluate(states, charge=False)
    if not (np.allclose(objective, recorded, rtol=1e-9, atol=1e-9)
            and np.allclose(measures, elites.measures, rtol=1e-9, atol=1e-9)):
        raise RunRecordError(f"{path}: an elite's recorded quality or measures do not match its gait (re-scored now); "
                             f"the archive was edited or made by another model")


def is_illumination(run_dir: str | Path) -> bool:
    """Whether ``run_dir`` holds an illumination record (its manifest says so)."""
    return record_format(run_dir) == FORMAT


def read_illumination(run_dir: str | Path) -> dict[str, Any]:
    """One consistent snapshot of a map: its manifest (checked) and the progress of its last checkpoint.

    Besides the manifest's keys: ``status`` (``created`` before the first save),
    ``iteration``, ``evaluations``, ``filled``, ``coverage``, ``qd_score``, ``best`` and
    ``timings``, all from the checkpoint, whose archive, statistics and history are
    checked against each other.

    Raises:
        RunRecordError: not a map, or an edited, mixed or inconsistent record (naming the file).
    """
    run_dir = Path(run_dir)
    manifest = _read_manifest(run_dir)
    return _snapshot(manifest, _load(run_dir, manifest))


def _snapshot(manifest: Mapping[str, Any], saved: _Saved | None) -> dict[str, Any]:
    out = {k: v for k, v in manifest.items() if k not in _PROGRESS}
    if saved is None:
        out.update(status="created", iteration=0, evaluations=0, filled=0, coverage=0.0, qd_score=0.0, best=None,
                   timings={})
        return out
    doc, last = saved.doc, saved.history[-1]
    status = doc.get("status", manifest.get("status", "interrupted")) if manifest["version"] == VERSION else \
        manifest.get("status") if manifest.get("status") in STATUSES else "interrupted"
    out.update(status=status, iteration=last.iteration, evaluations=last.evaluations, filled=last.filled,
               coverage=last.coverage, qd_score=last.qd_score, best=last.best if last.filled else None,
               timings={"updated_at": doc.get("updated_at"), "elapsed_s": doc["elapsed_s"],
                        "evaluations_per_s": last.evaluations / doc["elapsed_s"] if doc["elapsed_s"] > 0 else None})
    return out


def load_map(run_dir: str | Path, *, rescore: bool = True) -> tuple[dict[str, Any], Elites, Any]:
    """``(snapshot, elites, robot)`` of a map with something saved: :func:`read_illumination`'s record, its
    elites and the robot it was illuminated on (from the geometry it records); with ``rescore`` every elite
    is re-evaluated on that robot and a quality or measure its gait does not give is refused.

    Raises:
        RunRecordError: not a map, nothing saved yet, or an edited, mixed or inconsistent record.
    """
    run_dir = Path(run_dir)
    manifest, saved = _saved(run_dir)
    robot = _map_robot(manifest, run_dir / MANIFEST)
    if rescore:
        _rescore(saved.elites, robot, IlluminationConfig.from_dict(manifest["config"]), run_dir / ARCHIVE)
    return _snapshot(manifest, saved), saved.elites, robot


def read_elites(run_dir: str | Path) -> Elites:
    """The record's elites (:class:`~hexlab.illumination.Elites`, sorted by cell), checked (:func:`read_illumination`)."""
    return _saved(Path(run_dir))[1].elites


def _saved(run_dir: Path) -> tuple[dict[str, Any], _Saved]:
    """The checked manifest and last save of a map that has one."""
    manifest = _read_manifest(run_dir)
    saved = _load(run_dir, manifest)
    if saved is None:
        raise RunRecordError(f"{run_dir}: nothing saved yet (no {CHECKPOINT}); continue it with "
                             f"hexlab illuminate --resume {shlex.quote(str(run_dir))}")
    return manifest, saved


def read_history(run_dir: str | Path):
    """The history of the map's last checkpoint (one row per iteration) as a :class:`pandas.DataFrame`."""
    import pandas as pd

    run_dir = Path(run_dir)
    manifest = _read_manifest(run_dir)
    saved = _load(run_dir, manifest)
    if saved is None:
        raise RunRecordError(f"history not found: {run_dir / CHECKPOINT} (nothing saved yet)")
    return pd.DataFrame([vars(h) for h in saved.history], columns=list(_COLUMNS))


def _history_csv(history: Sequence[IterationStats]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(_COLUMNS)
    for row in history:
        writer.writerow([repr(v) if isinstance(v, float) else v for v in (getattr(row, c) for c in _COLUMNS)])
    return out.getvalue()


def reproduce_command(out, config: IlluminationConfig, seed: int, robot_file: str | None, damage: str | None,
                      checkpoint_every: int, transfer=None) -> str:
    """The ``hexlab illuminate`` command line that repeats a run."""
    default = IlluminationConfig()
    args = ["hexlab", "illuminate", "--descriptor", config.descriptor, "--quality", config.quality]
    if config.quality != "rho":
        from hexlab.fitness import get_strategy

        defaults = get_strategy(config.quality).defaults
        args += [a for k, v in config.quality_params.items() if defaults.get(k) != v
                 for a in ("--param", f"{k}={json.dumps(v)}")]
    args += ["--evaluations", str(config.evaluations)]
    for key, flag in (("batch_size", "--batch-size"), ("genes_per_child", "--genes-per-child"),
                      ("cvt_cells", "--cvt-cells")):
        if getattr(config, key) != getattr(default, key):
            args += [flag, str(getattr(config, key))]
    if robot_file:
        args += ["--robot", str(robot_file)]
    if damage:
        args += ["--damage", damage]
    if checkpoint_every != 10:
        args += ["--checkpoint-every", str(checkpoint_every)]
    if transfer is not None:
        from hexlab.transfer import TransferConfig

        args += ["--transfer", transfer.method]
        default = TransferConfig()
        args += [a for k, v in transfer.used().items() if k != "method" and v != getattr(default, k)
                 for a in ("--transfer-param", f"{k}={v}")]
    args += ["--seed", str(seed), "--out", str(out)]
    return shlex.join(args)


class IlluminationRun(Record):
    """An :class:`~hexlab.illumination.Illumination` bound to its record folder.

    Create with :meth:`create`, reopen (resume) with :meth:`open`; drive with
    :meth:`iterations` (a generator) or :meth:`execute`. It holds the folder's
    one-writer lock from creation until it is finished or :meth:`close` d
    (:class:`hexlab.records.Record`).
    """

    FORMAT = FORMAT
    KIND = "map"
    UNIT = "eval"
    VERB = "illuminate"

    def __init__(self, run_dir: Path, ill: Illumination, manifest: dict[str, Any], checkpoint_every: int,
                 lock: dict | None) -> None:
        self.illumination = ill
        self._saved_evaluations = ill.evaluations
        super().__init__(run_dir, manifest, lock, checkpoint_every)

    @classmethod
    def create(cls, out: str | Path, config: IlluminationConfig | None = None, *, seed: int | None = None,
               robot_file: str | Path | None = None, damage: str | None = None, checkpoint_every: int = 10,
               command: Sequence[str] | None = None, overwrite: bool = False, transfer=None) -> "IlluminationRun":
        """Start a new run in ``out`` (which must not hold a record unless ``overwrite``).

        Args:
            config: settings (default :class:`IlluminationConfig`).
            seed: run seed; ``None`` draws one and records it.
            robot_file: robot TOML (default: the default robot); ``damage``: a
                :func:`hexlab.damage.parse_damage` spec applied to it.
            checkpoint_every: save the record every this many iterations (>= 1).
            transfer: a :class:`hexlab.transfer.TransferConfig` (or its dict): the map's quality is
                the transfer method's; recorded under ``"transfer"`` (absent: the model alone).

        Raises:
            FolderLockedError: another process is writing ``out``.
        """
        from hexlab.damage import damaged
        from hexlab.robot import default_robot, load_robot

        out = Path(out)
        config = config or IlluminationConfig()
        if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) or checkpoint_every < 1:
            raise InvalidInputError(f"checkpoint_every must be an integer >= 1, got {checkpoint_every!r}")
        if out.exists() and not out.is_dir():
            raise InvalidInputError(f"out must be a folder, got the file {out}")
        if os.path.lexists(out / MANIFEST) and not overwrite:  # before the map is set up (again, locked, below)
            raise RunRecordError(cls._occupied(out))
        robot_file = str(robot_file) if robot_file else None
        robot = load_robot(robot_file) if robot_file else default_robot()
        robot = damaged(robot, damage) if damage else robot
        transfer = _transfer_config(transfer)
        ill = Illumination(config, robot, seed, transfer=transfer)
        manifest = {
            **header(FORMAT, VERSION, ribs_version=_ribs_version()),
            "config": config.to_dict(),
            **({"transfer": transfer.to_dict()} if transfer else {}),
            "descriptor": {"name": ill.descriptor.name, "labels": list(ill.descriptor.labels),
                           "ranges": [list(r) for r in ill.descriptor.ranges], "cells": ill.cells},
            "robot": {"name": robot.name, "file": robot_file, "damage": damage, "geometry": robot.to_dict()},
            "seed": ill.seed,
            "checkpoint_every": checkpoint_every,
            "command": list(command) if command is not None else list(sys.argv),
            "reproduce": reproduce_command(out, config, ill.seed, robot_file, damage, checkpoint_every, transfer),
            "sessions": [session(from_evaluations=0)],
        }
        manifest["map_sha256"] = map_sha256(manifest)

        def begin(lock: dict) -> "IlluminationRun":
            atomic_write_json(out / MANIFEST, manifest, root=out, what="illumination manifest")
            return cls(out, ill, manifest, checkpoint_every, lock)

        # the checkpoint goes first: a crash half-way leaves no checkpoint to mix with the new manifest
        return cls._create(out, overwrite, lambda: cls._occupied(out),
                           lambda: (out / CHECKPOINT, out / ARCHIVE, out / HISTORY), begin)

    @staticmethod
    def _occupied(out: Path) -> str:
        saved = os.path.lexists(out / CHECKPOINT)
        return (f"{out} already holds a map{'' if saved else ' with nothing saved yet'}; continue it with "
                f"`hexlab illuminate --resume {shlex.quote(str(out))}`{'' if saved else ' (it restarts from its seed)'}"
                f", or use --force to replace it")

    @classmethod
    def open(cls, run_dir: str | Path, *, evaluations: int | None = None) -> "IlluminationRun":
        """Reopen a map at its last checkpoint to continue it (optionally with a new budget).

        The record is checked first (:func:`read_illumination`) and every elite is re-scored
        on the map's robot: a quality or measure its gait does not give is refused. A map
        killed before its first checkpoint restarts from its recorded seed; a version-1 map
        is migrated to version 2 (a new checkpoint, then the manifest).

        Raises:
            RunRecordError: not a map, or an edited, mixed or inconsistent record (naming the file).
            FolderLockedError: another process is writing the map.
        """
        run_dir = Path(run_dir)
        check_model_version(_read_manifest(run_dir), str(run_dir))  # a clear error before anything is locked
        return cls._reopen(run_dir, lambda lock: cls._open_locked(run_dir, lock, evaluations))

    @classmethod
    def _open_locked(cls, run_dir: Path, lock: dict, evaluations: int | None) -> "IlluminationRun":
        manifest = _read_manifest(run_dir)
        saved = _load(run_dir, manifest)
        config = IlluminationConfig.from_dict(manifest["config"])
        if evaluations is not None:
            config = config.replace(evaluations=evaluations)
        robot = _map_robot(manifest, run_dir / MANIFEST)
        seed, every = manifest["seed"], manifest.get("checkpoint_every", 10)
        transfer = _transfer_config(manifest.get("transfer"))
        observations = _observations(saved, run_dir / CHECKPOINT) if transfer else []
        try:
            ill = Illumination(config, robot, seed, centroids=None if saved is None else saved.centroids,
                               transfer=transfer, observations=observations)
        except InvalidInputError as err:
            raise RunRecordError(f"{run_dir / CHECKPOINT}: {err}") from None
        if saved is not None:
            try:
                ill.restore(saved.elites, saved.doc["iteration"], saved.doc["evaluations"], saved.doc["elapsed_s"],
                            saved.history, saved.doc["rng_states"])
            except (InvalidInputError, TypeError, ValueError) as err:
                raise RunRecordError(f"{run_dir / CHECKPOINT}: {err}") from None
            if not np.array_equal(ill.elites().cell, saved.elites.cell):
                raise RunRecordError(f"archive {run_dir / ARCHIVE}: an elite's measures do not fall in its cell")
            _rescore(saved.elites, robot, config, run_dir / ARCHIVE, transfer, observations, seed)
        else:  # killed before its first checkpoint: the seed restarts it exactly
            remove_inside(run_dir, (run_dir / ARCHIVE, run_dir / HISTORY), "stale map file", RunRecordError)
        legacy = manifest["version"] == 1
        manifest = {k: v for k, v in manifest.items() if k not in _PROGRESS}  # version 1 kept progress there
        manifest["version"] = VERSION
        manifest["config"] = config.to_dict()
        manifest["reproduce"] = reproduce_command(run_dir, config, seed, manifest["robot"]["file"],
                                                  manifest["robot"]["damage"], every, transfer)
        manifest.setdefault("sessions", []).append(session(from_evaluations=ill.evaluations))
        manifest["map_sha256"] = map_sha256(manifest)
        run = cls(run_dir, ill, manifest, every, lock)
        if legacy and saved is not None:  # migrate: a version-2 checkpoint first (a v1 manifest reads it), then the manifest
            run.saved = -1
            run.save(status=saved.doc.get("status") or "interrupted", sync=True)
        atomic_write_json(run_dir / MANIFEST, manifest, root=run_dir, what="illumination manifest")
        return run

    # -- the record's hooks (hexlab.records.Record)
    def iterations(self) -> Iterator[IterationStats]:
        """Step to the end of the budget, yielding each iteration's stats; saves as it goes (:meth:`Record.steps`)."""
        return self.steps()

    def _advance(self) -> Iterator[IterationStats]:
        ill = self.illumination
        while not ill.done():
            # ask (the random streams), evaluate, tell (the archive) and count together: a signal waits for
            # the end of the iteration (one batch's evaluation), or a save held a batch its counters did not count
            with signals_deferred():
                stats = ill.step()
            yield stats

    def _position(self) -> int | None:
        return self.illumination.iteration or None

    def _spent(self) -> bool:
        return self.illumination.done()

    def _done(self, stats: IterationStats) -> bool:
        return self.illumination.done()

    def _result(self) -> IterationStats:
        return self.illumination.stats()

    def progress(self) -> Progress:
        ill = self.illumination
        stats = ill.stats()
        return Progress(ill.evaluations, ill.config.evaluations, stats.best if stats.filled else None,
                        ill.evaluations, ill.elapsed_s, ill.done(), f"coverage {100 * stats.coverage:.1f}%")

    def saved_text(self) -> str | None:
        return None if self.saved < 0 else f"{self._saved_evaluations} evaluations"

    def outcome_text(self) -> str:
        ill, stats = self.illumination, self.illumination.stats()
        return (f"{stats.evaluations} evaluations, {stats.filled} of {ill.cells} cells filled "
                f"({100 * stats.coverage:.1f}%), QD-score {stats.qd_score:.1f}, best {stats.best:.4f}")

    def _write(self, status: str, sync: bool) -> None:
        """Write the archive, the history table, then the checkpoint that vouches for them (one atomic rename)."""
        import hashlib

        ill = self.illumination
        elites = ill.elites()
        arrays = {"cell": elites.cell, "states": elites.states, "objective": elites.objective,
                  "measures": elites.measures}
        if ill.centroids is not None:
            arrays["centroids"] = ill.centroids
        data = _npz_bytes(arrays)
        stats = ill.stats()
        atomic_write_bytes(self.run_dir / ARCHIVE, data, sync=sync, root=self.run_dir, what="archive")
        atomic_write_text(self.run_dir / HISTORY, _history_csv(ill.history), sync=sync, root=self.run_dir,
                          what="history table")
        doc = {
            "format": _CHECKPOINT_FORMAT, "version": VERSION, "map_sha256": self.manifest["map_sha256"],
            "status": status, "updated_at": now(), "seed": ill.seed, "iteration": ill.iteration,
            "evaluations": ill.evaluations, "elapsed_s": ill.elapsed_s,
            "archive_sha256": hashlib.sha256(data).hexdigest(), "archive_bytes": len(data),
            "stats": {"filled": stats.filled, "qd_score": stats.qd_score, "best": stats.best},
            "rng_states": ill.rng_states(), "history": [vars(h) for h in ill.history],
        }
        if ill.transfer is not None and ill.transfer.config.method == "transferability":
            doc["transfer"] = {"observations": [o.to_dict() for o in ill.transfer.observations]}
        atomic_write_bytes(self.run_dir / CHECKPOINT, (signed_json(doc) + "\n").encode(), sync=sync,
                           root=self.run_dir, what="checkpoint")
        self._saved_evaluations = ill.evaluations

    def resume_hint(self) -> str:
        return f"hexlab illuminate --resume {shlex.quote(str(self.run_dir))}"


def _ribs_version() -> str:
    import ribs

    return ribs.__version__


def summarize_illumination(run_dir: str | Path) -> dict[str, Any]:
    """A JSON-able summary for ``hexlab show``: settings, stats, the best elite (one checked snapshot)."""
    run_dir = Path(run_dir)
    manifest = _read_manifest(run_dir)
    saved = _load(run_dir, manifest)  # checked; re-scoring is resume's and adapt's (a map of another model shows)
    transfer = _transfer_config(manifest.get("transfer"))
    record = _snapshot(manifest, saved)
    out = {k: record.get(k) for k in ("status", "seed", "iteration", "evaluations", "filled", "coverage",
                                       "qd_score", "best", "reproduce")}
    out.update(config=record.get("config"), descriptor=record.get("descriptor"), robot=record["robot"]["name"],
               damage=record["robot"].get("damage"), elapsed_s=record["timings"].get("elapsed_s"),
               model_version=model_version(manifest), record_version=manifest["version"],
               transfer=None if transfer is None else transfer.used())
    if saved is not None and len(saved.elites):
        elites = saved.elites
        i = elites.best()
        out["best_elite"] = {"cell": int(elites.cell[i]), "objective": float(elites.objective[i]),
                             "measures": elites.measures[i].tolist(), "states": elites.states[i].tolist()}
    return out
