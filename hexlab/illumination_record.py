"""Illumination run records: a folder per MAP-Elites run, checkpoints, exact resume.

A record folder::

    maps/x/
      manifest.json    what was run, how to reproduce it, status, the latest stats
      archive.npz      the elites as arrays: cell, states (N, 18, 9) int8, objective,
                       measures (N, D); centroids (C, D) for a CVT archive
      history.csv      one row per iteration (IterationStats columns)
      checkpoint.json  iteration, evaluations, elapsed time and the random streams'
                       states: with archive.npz it resumes the run exactly
      .lock            the one-writer lock (see :func:`hexlab.fileio.folder_lock`)

Creating, resuming, saving and closing follow :class:`hexlab.records.Record`, as a GA
run's record does: one writer at a time (the lock), signals held off during a save,
a save on Ctrl-C and on failure. Every file is written atomically (:mod:`hexlab.fileio`);
the checkpoint is written after the archive it vouches for and names the archive's
SHA-256, so a crash at any moment leaves a loadable pair, and a mismatched pair is refused.
The archive is an ``.npz`` of plain arrays, read with ``allow_pickle=False``:
nothing in a record is code. The zip entries carry a fixed timestamp, so the
same seed gives byte-identical ``archive.npz`` files whether the run was
stopped and resumed or not (``history.csv`` differs only in ``elapsed_s``).

Typical use::

    run = IlluminationRun.create("maps/x", IlluminationConfig(evaluations=20_000), seed=1)
    run.execute()
    run = IlluminationRun.open("maps/x", evaluations=50_000)   # resume with a larger budget
    run.execute()
    elites = read_elites("maps/x")
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import shlex
import sys
import zipfile
from dataclasses import fields
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from hexlab.errors import InvalidInputError, RunRecordError
from hexlab.fileio import atomic_write_bytes, atomic_write_json, atomic_write_text
from hexlab.illumination import Elites, Illumination, IlluminationConfig, IterationStats
from hexlab.numerics import differences, started_on
from hexlab.records import MANIFEST, Progress, Record, header, now, read_json, record_format, session

__all__ = ["IlluminationRun", "is_illumination", "read_illumination", "read_elites", "read_history",
           "summarize_illumination", "FORMAT"]

FORMAT = "hexlab-illumination"
ARCHIVE = "archive.npz"
HISTORY = "history.csv"
CHECKPOINT = "checkpoint.json"
_CHECKPOINT_FORMAT = "hexlab-illumination-checkpoint"
_MAX_CHECKPOINT_BYTES = 64 << 20
_COLUMNS = tuple(f.name for f in fields(IterationStats))
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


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


def is_illumination(run_dir: str | Path) -> bool:
    """Whether ``run_dir`` holds an illumination record (its manifest says so)."""
    return record_format(run_dir) == FORMAT


def read_illumination(run_dir: str | Path) -> dict[str, Any]:
    """The record's manifest. Raises :class:`RunRecordError` if it is not an illumination record."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunRecordError(f"illumination folder not found: {run_dir}")
    doc = read_json(run_dir / MANIFEST, "illumination manifest")
    if doc.get("format") != FORMAT:
        raise RunRecordError(f"{run_dir / MANIFEST} is not an illumination record (format {doc.get('format')!r})")
    return doc


def _load_archive(path: Path, n_measures: int | None = None) -> tuple[Elites, np.ndarray | None]:
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: np.array(npz[k]) for k in npz.files}
    except FileNotFoundError:
        raise RunRecordError(f"archive not found: {path}") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as err:
        raise RunRecordError(f"cannot read archive {path}: {err}") from None
    missing = [k for k in ("cell", "states", "objective", "measures") if k not in data]
    if missing:
        raise RunRecordError(f"archive {path} lacks the array {missing[0]!r}")
    n = data["cell"].shape[0] if data["cell"].ndim == 1 else -1
    checks = {"cell": (n,), "states": (n, 18, 9), "objective": (n,)}
    for key, shape in checks.items():
        if data[key].shape != shape:
            raise RunRecordError(f"archive {path}: {key} has shape {data[key].shape}, expected {shape}")
    if data["measures"].ndim != 2 or data["measures"].shape[0] != n or (
            n_measures is not None and data["measures"].shape[1] != n_measures):
        raise RunRecordError(f"archive {path}: measures has shape {data['measures'].shape}, expected ({n}, D)")
    for key in ("objective", "measures"):
        if not np.all(np.isfinite(data[key])):
            raise RunRecordError(f"archive {path}: {key} holds non-finite values")
    states = data["states"]
    if states.dtype.kind not in "iu" or (states.size and (states.min() < 0 or states.max() > 19)):
        raise RunRecordError(f"archive {path}: states must be integer servo states 0..19")
    elites = Elites(cell=data["cell"].astype(np.int64), states=states.astype(np.int8),
                    objective=data["objective"].astype(np.float64), measures=data["measures"].astype(np.float64))
    return elites, data.get("centroids")


def read_elites(run_dir: str | Path) -> Elites:
    """The record's elites (:class:`~hexlab.illumination.Elites`, sorted by cell)."""
    manifest = read_illumination(run_dir)
    return _load_archive(Path(run_dir) / ARCHIVE, len(manifest.get("descriptor", {}).get("labels", [])) or None)[0]


def read_history(run_dir: str | Path):
    """``history.csv`` as a :class:`pandas.DataFrame`."""
    import pandas as pd

    path = Path(run_dir) / HISTORY
    if not path.is_file():
        raise RunRecordError(f"history table not found: {path}")
    return pd.read_csv(path)


def _history_csv(history: Sequence[IterationStats]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(_COLUMNS)
    for row in history:
        writer.writerow([repr(v) if isinstance(v, float) else v for v in (getattr(row, c) for c in _COLUMNS)])
    return out.getvalue()


def _history_from_json(rows: Any) -> list[IterationStats]:
    try:
        return [IterationStats(**row) for row in rows]
    except TypeError as err:
        raise RunRecordError(f"checkpoint history is invalid: {err}") from None


def reproduce_command(out, config: IlluminationConfig, seed: int, robot_file: str | None, damage: str | None,
                      checkpoint_every: int) -> str:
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
    args += ["--seed", str(seed), "--out", str(out)]
    return shlex.join(args)


def _robot(robot_file: str | None, damage: str | None):
    from hexlab.damage import damaged
    from hexlab.robot import default_robot, load_robot

    robot = load_robot(robot_file) if robot_file else default_robot()
    return damaged(robot, damage) if damage else robot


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
        super().__init__(run_dir, manifest, lock, checkpoint_every)

    @classmethod
    def create(cls, out: str | Path, config: IlluminationConfig | None = None, *, seed: int | None = None,
               robot_file: str | Path | None = None, damage: str | None = None, checkpoint_every: int = 10,
               command: Sequence[str] | None = None, overwrite: bool = False) -> "IlluminationRun":
        """Start a new run in ``out`` (which must not hold a record unless ``overwrite``).

        Args:
            config: settings (default :class:`IlluminationConfig`).
            seed: run seed; ``None`` draws one and records it.
            robot_file: robot TOML (default: the default robot); ``damage``: a
                :func:`hexlab.damage.parse_damage` spec applied to it.
            checkpoint_every: save the record every this many iterations (>= 1).

        Raises:
            FolderLockedError: another process is writing ``out``.
        """
        out = Path(out)
        config = config or IlluminationConfig()
        if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) or checkpoint_every < 1:
            raise InvalidInputError(f"checkpoint_every must be an integer >= 1, got {checkpoint_every!r}")
        if out.exists() and not out.is_dir():
            raise InvalidInputError(f"out must be a folder, got the file {out}")
        if (out / MANIFEST).exists() and not overwrite:  # before the map is set up (the same check, locked, below)
            raise RunRecordError(cls._occupied(out))
        robot_file = str(robot_file) if robot_file else None
        robot = _robot(robot_file, damage)
        ill = Illumination(config, robot, seed)
        manifest = {
            **header(FORMAT, 1, ribs_version=_ribs_version()),
            "config": config.to_dict(),
            "descriptor": {"name": ill.descriptor.name, "labels": list(ill.descriptor.labels),
                           "ranges": [list(r) for r in ill.descriptor.ranges], "cells": ill.cells},
            "robot": {"name": robot.name, "file": robot_file, "damage": damage, "geometry": robot.to_dict()},
            "seed": ill.seed,
            "checkpoint_every": checkpoint_every,
            "command": list(command) if command is not None else list(sys.argv),
            "reproduce": reproduce_command(out, config, ill.seed, robot_file, damage, checkpoint_every),
            "status": "running",
            "sessions": [session(from_evaluations=0)],
        }

        def begin(lock: dict) -> "IlluminationRun":
            atomic_write_json(out / MANIFEST, manifest)
            return cls(out, ill, manifest, checkpoint_every, lock)

        return cls._create(out, overwrite, lambda: cls._occupied(out),
                           lambda: (out / CHECKPOINT, out / ARCHIVE, out / HISTORY), begin)

    @staticmethod
    def _occupied(out: Path) -> str:
        return f"{out} already holds a record; use `hexlab illuminate --resume {out}` or choose another folder"

    @classmethod
    def open(cls, run_dir: str | Path, *, evaluations: int | None = None) -> "IlluminationRun":
        """Reopen a record at its last checkpoint to continue it (optionally with a new budget).

        Raises:
            RunRecordError: not a map, or an inconsistent record (naming the file).
            FolderLockedError: another process is writing the map.
        """
        run_dir = Path(run_dir)
        read_illumination(run_dir)  # a clear error before anything is locked or created
        return cls._reopen(run_dir, lambda lock: cls._open_locked(run_dir, lock, evaluations))

    @classmethod
    def _open_locked(cls, run_dir: Path, lock: dict, evaluations: int | None) -> "IlluminationRun":
        manifest = read_illumination(run_dir)
        doc = read_json(run_dir / CHECKPOINT, "checkpoint", _MAX_CHECKPOINT_BYTES)
        if doc.get("format") != _CHECKPOINT_FORMAT:
            raise RunRecordError(f"{run_dir / CHECKPOINT} is not an illumination checkpoint")
        try:
            config = IlluminationConfig.from_dict(manifest["config"])
            seed = int(manifest["seed"])
            robot_file, damage = manifest["robot"]["file"], manifest["robot"]["damage"]
            geometry = manifest["robot"]["geometry"]
            expected_sha = doc["archive_sha256"]
        except (KeyError, TypeError, ValueError, InvalidInputError) as err:
            raise RunRecordError(f"{run_dir} is incomplete or invalid: {err}") from None
        if evaluations is not None:
            config = config.replace(evaluations=evaluations)
        robot = _robot(robot_file, damage)
        if robot.to_dict() != geometry:
            raise RunRecordError(f"the robot ({robot_file or 'default robot'}) differs from the one recorded "
                                 f"in {run_dir / MANIFEST}")
        archive_bytes = (run_dir / ARCHIVE).read_bytes() if (run_dir / ARCHIVE).is_file() else b""
        if hashlib.sha256(archive_bytes).hexdigest() != expected_sha:
            raise RunRecordError(f"{run_dir / ARCHIVE} does not match its checkpoint (changed or missing)")
        elites, centroids = _load_archive(run_dir / ARCHIVE, len(manifest["descriptor"]["labels"]))
        ill = Illumination(config, robot, seed, centroids=centroids)
        try:
            ill.restore(elites, doc["iteration"], doc["evaluations"], doc["elapsed_s"],
                        _history_from_json(doc["history"]), doc["rng_states"])
        except (KeyError, TypeError, ValueError) as err:
            raise RunRecordError(f"checkpoint {run_dir / CHECKPOINT} is invalid: {err!r}") from None
        manifest["config"] = config.to_dict()
        manifest["reproduce"] = reproduce_command(run_dir, config, seed, robot_file, damage,
                                                  int(manifest.get("checkpoint_every", 10)))
        manifest["status"] = "running"
        manifest.setdefault("sessions", []).append(session(from_evaluations=ill.evaluations))
        return cls(run_dir, ill, manifest, int(manifest.get("checkpoint_every", 10)), lock)

    # -- the record's hooks (hexlab.records.Record)
    def iterations(self) -> Iterator[IterationStats]:
        """Step to the end of the budget, yielding each iteration's stats; saves as it goes (:meth:`Record.steps`)."""
        return self.steps()

    def _advance(self) -> Iterator[IterationStats]:
        ill = self.illumination
        while not ill.done():
            yield ill.step()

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
        return None if self.saved < 0 else f"{self.manifest.get('evaluations', 0)} evaluations"

    def outcome_text(self) -> str:
        ill, stats = self.illumination, self.illumination.stats()
        return (f"{stats.evaluations} evaluations, {stats.filled} of {ill.cells} cells filled "
                f"({100 * stats.coverage:.1f}%), QD-score {stats.qd_score:.1f}, best {stats.best:.4f}")

    def _write(self, status: str, sync: bool) -> None:
        """Write the archive, the history, then the checkpoint, then the manifest."""
        ill = self.illumination
        elites = ill.elites()
        arrays = {"cell": elites.cell, "states": elites.states, "objective": elites.objective,
                  "measures": elites.measures}
        if ill.centroids is not None:
            arrays["centroids"] = ill.centroids
        data = _npz_bytes(arrays)
        atomic_write_bytes(self.run_dir / ARCHIVE, data, sync=sync)
        atomic_write_text(self.run_dir / HISTORY, _history_csv(ill.history), sync=sync)
        atomic_write_json(self.run_dir / CHECKPOINT, {
            "format": _CHECKPOINT_FORMAT, "version": 1, "seed": ill.seed, "iteration": ill.iteration,
            "evaluations": ill.evaluations, "elapsed_s": ill.elapsed_s,
            "archive_sha256": hashlib.sha256(data).hexdigest(),
            "rng_states": ill.rng_states(), "history": [vars(h) for h in ill.history],
        }, sync=sync)
        stats = ill.stats()
        self.manifest.update(
            status=status, iteration=ill.iteration, evaluations=ill.evaluations, filled=stats.filled,
            coverage=stats.coverage, qd_score=stats.qd_score, best=stats.best if len(elites) else None,
            timings={"updated_at": now(), "elapsed_s": ill.elapsed_s,
                     "evaluations_per_s": ill.evaluations / ill.elapsed_s if ill.elapsed_s > 0 else None},
        )
        atomic_write_json(self.run_dir / MANIFEST, self.manifest, sync=sync)

    def resume_hint(self) -> str:
        return f"hexlab illuminate --resume {shlex.quote(str(self.run_dir))}"


def _ribs_version() -> str:
    import ribs

    return ribs.__version__


def summarize_illumination(run_dir: str | Path) -> dict[str, Any]:
    """A JSON-able summary for ``hexlab show``: settings, stats, the best elite."""
    manifest = read_illumination(run_dir)
    elites = read_elites(run_dir)
    out = {k: manifest.get(k) for k in ("status", "seed", "iteration", "evaluations", "filled", "coverage",
                                         "qd_score", "best", "reproduce")}
    out.update(config=manifest.get("config"), descriptor=manifest.get("descriptor"), robot=manifest["robot"]["name"],
               damage=manifest["robot"].get("damage"), elapsed_s=manifest.get("timings", {}).get("elapsed_s"),
               numerics_changed=differences(started_on(manifest)))
    if len(elites):
        i = elites.best()
        out["best_elite"] = {"cell": int(elites.cell[i]), "objective": float(elites.objective[i]),
                             "measures": elites.measures[i].tolist(), "states": elites.states[i].tolist()}
    return out
