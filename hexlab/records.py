"""Record folders: the one protocol every recorded search follows (a GA run, a MAP-Elites map).

A record is a folder that one process writes at a time and anyone may read. This
module owns what every kind of record does the same way; a kind (:class:`hexlab.runs.Run`,
:class:`hexlab.illumination_record.IlluminationRun`) says only what its files are::

    Record (here)                               a kind of record (a subclass)
    -----------------------------------------   ----------------------------------------------
    the folder's one-writer lock, held from      FORMAT, KIND, UNIT: the manifest's format, the
    create/open until finished or closed         word in the lock's message, the progress unit
    the manifest's header and session stamps     _advance(): the search's own loop, yielding
    the manifest's content hash                  each finished step
    (:func:`content_sha256`)                     _position(): steps done in memory (None: none)
    save(): signals held off, the kind's files   _write(status, sync): the kind's files, the
    written in its order (the checkpoint last)   checkpoint last
    steps() / execute() / close(): save every    _spent(), _done(step): nothing left to do /
    checkpoint_every steps, at the end, on       this step ended the search
    Ctrl-C and on failure; release the lock      progress(), saved_text(), outcome_text()

**Driving.** :meth:`Record.steps` yields each finished step and saves every
``checkpoint_every`` steps and at the end (status ``finished``, synced, lock
released). Leaving the loop early and calling :meth:`Record.close` saves what is not
saved yet. :meth:`Record.execute` runs to the end: on Ctrl-C (or SIGTERM/SIGHUP turned
into one by the CLI) it saves with status ``interrupted``, on any other error with
``failed``; if that save fails too (a full disk) the last checkpoint stands, the lock
is released and the first error propagates.

**Saving.** A save holds off Ctrl-C, SIGTERM and SIGHUP while it writes (they are
delivered right after it; :func:`signals_deferred`, which kinds also use where their
state changes in memory), writes every file atomically (:mod:`hexlab.fileio`, no link
followed inside the folder) and
syncs to the disk only when the session ends and at most every :data:`SYNC_EVERY_S`
seconds in between.

**Reading.** Records are data: :func:`read_json` reads a record's JSON with a size
limit and strict parsing, and raises :class:`~hexlab.errors.RunRecordError` naming
the file; nothing read is imported or executed.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import platform
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping

import numpy as np

import hexlab
from hexlab.errors import HexlabError, InvalidInputError, RunRecordError
from hexlab.fileio import (acquire_lock, compact_json, decode_text, read_limited, release_lock, remove_inside,
                           strict_json)

__all__ = ["Record", "Progress", "read_json", "content_sha256", "signed_json", "check_signed", "record_format",
           "header", "session", "now", "signals_deferred", "STATUSES", "SYNC_EVERY_S", "MANIFEST"]

#: Every kind of record describes itself in this file.
MANIFEST = "manifest.json"
#: Longest time between two syncs of a running record to the disk (s).
SYNC_EVERY_S = 10.0
#: Status values a save can record.
STATUSES = ("running", "finished", "interrupted", "stopped", "failed")
_MAX_MANIFEST_BYTES = 1 << 20


def now() -> str:
    """The time stamp every record uses: UTC, ISO 8601, seconds."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def read_json(path: str | Path, what: str, max_bytes: int = _MAX_MANIFEST_BYTES, *,
              root: str | Path | None = None) -> dict[str, Any]:
    """A record's JSON object (at most ``max_bytes``, strict: no duplicate keys, NaN or huge numbers).

    ``root``: the record folder ``path`` is in; no link is followed below it, and a FIFO or
    device in place of the file is refused (:func:`hexlab.fileio.read_limited`).

    Raises:
        RunRecordError: missing, too large, not UTF-8, not JSON, or not an object (naming the file).
    """
    path = Path(path)
    data = read_limited(path, max_bytes, what, error=RunRecordError, root=root)
    doc = strict_json(decode_text(data, f"{what} {path}", RunRecordError), f"{what} {path}", RunRecordError,
                      max_int_digits=40)
    if not isinstance(doc, dict):
        raise RunRecordError(f"{what} {path} must hold a JSON object")
    return doc


def record_format(folder: str | Path) -> str | None:
    """The ``format`` a folder's manifest names (``hexlab-run``, ``hexlab-illumination``), else ``None``."""
    try:
        return read_json(Path(folder) / MANIFEST, "manifest", root=folder).get("format")
    except RunRecordError:
        return None


def content_sha256(manifest: Mapping[str, Any], volatile: Iterable[str], budget: Iterable[str] = ()) -> str:
    """SHA-256 of what defines a record: its manifest less the ``volatile`` keys (sessions, progress)
    and less the ``budget`` keys of its ``config`` (what a resume may raise), as compact JSON."""
    volatile, budget = frozenset(volatile), frozenset(budget)
    ident = {k: v for k, v in manifest.items() if k not in volatile}
    if isinstance(ident.get("config"), Mapping):
        ident["config"] = {k: v for k, v in ident["config"].items() if k not in budget}
    return hashlib.sha256(compact_json(ident).encode("utf-8")).hexdigest()


def signed_json(doc: Mapping[str, Any]) -> str:
    """``compact_json({**doc, "sha256": sha256 of compact_json(doc)})``, each value encoded once (not twice).

    A checkpoint's own hash: :func:`check_signed` tells an edit from the written document.
    """
    parts = {key: compact_json(value) for key, value in doc.items()}

    def joined() -> str:  # what compact_json makes of a dict: sorted keys, no spaces
        return "{" + ",".join(f"{json.dumps(key)}:{parts[key]}" for key in sorted(parts)) + "}"

    parts["sha256"] = json.dumps(hashlib.sha256(joined().encode("utf-8")).hexdigest())
    return joined()


def check_signed(doc: dict[str, Any], path: str | Path) -> dict[str, Any]:
    """``doc`` (read from ``path``) without its ``sha256``, which must be the hash :func:`signed_json` gave it."""
    claimed = doc.pop("sha256", None)
    if claimed != hashlib.sha256(compact_json(doc).encode("utf-8")).hexdigest():
        raise RunRecordError(f"{path} was changed after it was written (its content hash does not match)")
    return doc


def header(format: str, version: int, **versions: str) -> dict[str, Any]:
    """The manifest's first keys: its format and version, the model version of its numbers
    (:data:`hexlab.numerics.MODEL_VERSION`), and the software that wrote it."""
    from hexlab.numerics import MODEL_VERSION

    return {"format": format, "version": version, "model_version": MODEL_VERSION, "hexlab_version": hexlab.__version__,
            "python_version": platform.python_version(), "numpy_version": np.__version__, **versions,
            "platform": platform.platform()}


def session(**where: Any) -> dict[str, Any]:
    """One entry of the manifest's ``sessions``: when it started, ``where`` (e.g. ``from_generation``)
    and the floating-point code it ran on (:func:`hexlab.numerics.numerics`)."""
    from hexlab.numerics import numerics

    return {"started_at": now(), **where, "numerics": numerics()}


_DEFERRED = (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", signal.SIGTERM))


@contextmanager
def signals_deferred():
    """Hold off Ctrl-C, SIGTERM and SIGHUP while a record's state changes (delivered right after the block).

    The signals' Python handlers are swapped for one that notes them, and the original
    handlers are called once the block is over (a default disposition is re-raised with
    ``os.kill``). Not a signal mask: a mask is per thread, and a signal sent to the process
    goes to any thread that does not block it -- numba's worker threads among them -- whose
    C handler then has the main thread raise at once. A signal pending when the block
    begins is held too. In other threads (which get no Python signals) it does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    old: dict[int, Any] = {}

    def hold(signum, frame) -> None:
        held.append(signum)

    try:
        for signum in _DEFERRED:
            old[signum] = signal.signal(signum, hold)
        yield
    finally:
        for signum, handler in old.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(held):
            _deliver(signum, old.get(signum))


def _deliver(signum: int, handler: Any) -> None:
    """Act on a held signal as its own handler would have."""
    if callable(handler):
        handler(signum, None)
    elif handler != signal.SIG_IGN:  # SIG_DFL, or a handler set outside Python: the default action
        os.kill(os.getpid(), signum)


@dataclass(frozen=True)
class Progress:
    """Where a record's search is, for a progress bar.

    Attributes:
        done, total: steps done and the budget, in the record's ``UNIT`` (generations, evaluations).
        best: the best quality so far (``None`` before the first step).
        evaluations, elapsed_s: gaits evaluated and search time, over every session.
        finished: the search has ended (its budget spent or its stop rule met).
        note: a few words more (e.g. a map's coverage), or ``""``.
    """

    done: int
    total: int
    best: float | None
    evaluations: int
    elapsed_s: float
    finished: bool
    note: str = ""


class Record:
    """A record folder bound to the search that writes it; subclasses name the files (module docstring).

    Attributes:
        run_dir: the folder.
        manifest: the manifest as last written (or about to be).
        checkpoint_every: steps between two saves.
        saved: the position of the last save (-1: none yet).
    """

    FORMAT = ""
    #: What the folder is called in the lock's message ("one writer per run").
    KIND = "record"
    #: The progress unit (a progress bar's ``unit``) and the verb of the command that writes it.
    UNIT = "step"
    VERB = "record"

    def __init__(self, run_dir: Path, manifest: dict[str, Any], lock: dict | None, checkpoint_every: int) -> None:
        self.run_dir = Path(run_dir)
        self.manifest = manifest
        self.checkpoint_every = checkpoint_every
        position = self._position()
        self.saved = -1 if position is None else position
        self._saved_status: str | None = None
        self._lock = lock
        self._last_sync = time.monotonic()

    # -- what a kind of record says (subclasses)
    def _advance(self) -> Iterator[Any]:
        """The search's own loop from where it is: yield each finished step (state kept in memory)."""
        raise NotImplementedError

    def _position(self) -> int | None:
        """Steps done in memory (a generation, an iteration); ``None`` before the first one."""
        raise NotImplementedError

    def _spent(self) -> bool:
        """Nothing is left to do before the first step of this session (a finished record reopened)."""
        raise NotImplementedError

    def _done(self, step: Any) -> bool:
        """``step`` ended the search (its budget is spent or it met its stop rule)."""
        raise NotImplementedError

    def _write(self, status: str, sync: bool) -> None:
        """Write every file of a save, in an order that a crash at any write leaves loadable (checkpoint last)."""
        raise NotImplementedError

    def _result(self) -> Any:
        """What :meth:`execute` returns once the search ended."""
        raise NotImplementedError

    def _released(self) -> None:
        """Close what the kind keeps open (called once the lock is let go)."""

    def progress(self) -> Progress:
        raise NotImplementedError

    def saved_text(self) -> str | None:
        """What the folder holds after an interruption (``None``: nothing saved yet)."""
        raise NotImplementedError

    def outcome_text(self) -> str:
        """How the search ended, in a few words (the CLI's last line)."""
        raise NotImplementedError

    def resume_hint(self) -> str:
        raise NotImplementedError

    # -- construction helpers
    @classmethod
    def _create(cls, out: Path, overwrite: bool, occupied: Callable[[], str], stale: Callable[[], Iterable[Path]],
                begin: Callable[[dict], "Record"]) -> "Record":
        """Lock a folder for a new record and ``begin(lock)`` it (write its first files, return the record).

        A folder holding a record is refused (``occupied()`` says how to continue it) unless
        ``overwrite``; then the files ``stale()`` lists (of the record it replaces) are removed first.
        The lock is let go if anything fails.
        """
        lock = acquire_lock(out, cls.KIND)
        try:
            if (out / MANIFEST).exists() and not overwrite:
                raise RunRecordError(occupied())
            remove_inside(out, stale(), "stale record file")  # never through a folder that is a link
            return begin(lock)
        except BaseException:
            release_lock(lock)
            raise

    @classmethod
    def _reopen(cls, run_dir: Path, build: Callable[[dict], "Record"]) -> "Record":
        """``build(lock)`` with the folder locked; the lock is let go if it fails."""
        lock = acquire_lock(run_dir, cls.KIND)
        try:
            return build(lock)
        except BaseException:
            release_lock(lock)
            raise

    # -- driving
    def steps(self) -> Iterator[Any]:
        """Run the search, yielding each finished step; records as it goes.

        Leaving the loop early (``break``, an exception, Ctrl-C) and then calling
        :meth:`close` saves everything up to the last finished step.
        """
        if self._spent():
            self._finish()
            return
        for step in self._advance():
            if self._done(step):
                self._finish()
            elif self._position() % self.checkpoint_every == 0:
                self.save()
            yield step

    def execute(self, on_step: Callable[[Any], None] | None = None) -> Any:
        """Run to the end, calling ``on_step(step)`` after each step; see the module docstring for errors."""
        try:
            for step in self.steps():
                if on_step is not None:
                    on_step(step)
        except KeyboardInterrupt:
            self.close("interrupted")
            raise
        except BaseException:
            try:
                self.close("failed")
            except (HexlabError, OSError):
                self._release()  # the save failed too (e.g. the disk is full): the last checkpoint stands
            raise
        return self._result()

    def close(self, status: str = "interrupted") -> None:
        """Save the last finished step if it is not saved yet (e.g. after Ctrl-C); release the lock."""
        pending = None
        try:
            for _ in range(3):  # at most one Ctrl-C can be pending in Python and one held by the signal mask
                position = self._position()
                if self._lock is None or position is None or (
                        self.saved == position and self._saved_status != "running"):
                    break
                try:
                    self.save(status=status, sync=True)
                except KeyboardInterrupt as err:
                    # a Ctrl-C already pending when the save began is raised inside it (the mask only holds
                    # signals that arrive later): every write is atomic and the checkpoint goes last, so
                    # saving again is safe, and `saved` then says what the record holds
                    pending = err
        finally:
            self._release()
        if pending is not None:
            raise pending

    def save(self, status: str = "running", sync: bool | None = None) -> None:
        """Write the record's files (the kind's order, the checkpoint last), signals held off.

        Args:
            status: recorded with the save (:data:`STATUSES`).
            sync: flush to the disk; default: if :data:`SYNC_EVERY_S` passed since the last sync.
        """
        position = self._position()
        if position is None or self._lock is None:
            return
        if status not in STATUSES:
            raise InvalidInputError(f"status must be one of {', '.join(STATUSES)}, got {status!r}")
        if sync is None:
            sync = time.monotonic() - self._last_sync >= SYNC_EVERY_S
        with signals_deferred():
            self._write(status, sync)
            if sync:
                self._last_sync = time.monotonic()
            self.saved = position
            self._saved_status = status

    def _finish(self) -> None:
        self.save(status="finished", sync=True)
        self._release()

    def _release(self) -> None:
        try:
            self._released()
        finally:
            release_lock(self._lock)
            self._lock = None

    def __del__(self) -> None:  # a dropped record must not keep its folder locked
        try:
            self._release()
        except Exception:
            pass
