"""Safe file I/O: atomic writes, bounded strict reads, and one-writer folder locks.

Every file hexlab writes (gaits, run records, checkpoints, reports) goes through
:func:`atomic_write_bytes`: the bytes go to a temporary file in the same folder and
then replace the target with :func:`os.replace`, which is atomic on POSIX and
Windows, so a reader (or a process killed mid-write) sees the old file or the new
one, never half of one. With ``sync=True`` (the default) the data is also flushed
to the disk before the rename and the folder after it, so the new file survives a
power failure; run records sync only at their sync points (see :mod:`hexlab.runs`).

Every file hexlab reads from a user goes through :func:`read_limited` (regular
files only, size checked before and while reading: no FIFO, device or
``/dev/zero`` symlink can hang or flood a reader) and JSON through
:func:`strict_json` (no duplicate keys, no NaN, bounded nesting and number size).
:func:`printable` makes a user-given name safe for a CSV line, a terminal and HTML.

:func:`folder_lock` holds an OS lock (``fcntl.flock``) on a folder's ``.lock``
file while a run or a study is written; the lock dies with its process, so a lock
left by a killed process is never in the way.
"""

from __future__ import annotations

import errno
import json
import os
import re
import secrets
import stat
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any, Iterator

from hexlab.errors import FileWriteError, FolderLockedError, InvalidInputError

LOCK_FILE = ".lock"
#: Deepest JSON nesting any hexlab file needs (a run checkpoint: 4).
MAX_JSON_DEPTH = 32
#: Longest integer literal accepted in JSON by default (20 digits: every int64; checkpoints
#: allow 40 for the 128-bit PCG64 states).
MAX_INT_DIGITS = 20


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Read once at import: os.umask briefly changes process state, which threads could see.
_UMASK = _read_umask()


def fsync_folder(folder: str | os.PathLike) -> None:
    """Flush a folder's entries (a rename, a new file) to the disk; a no-op where folders cannot be opened."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _write_error(path: Path, err: OSError) -> FileWriteError:
    return FileWriteError(err.errno, f"cannot write {path}: {err.strerror or err}")


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, sync: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically, creating parent folders. Returns the path.

    Args:
        sync: flush the file to the disk before the rename and the folder after it
            (durable across a power failure). Without it the write is still atomic
            for every reader and against the writer being killed.

    Raises:
        FileWriteError: the folder is read-only, the disk is full, ... (the target
            is unchanged and no temporary file is left behind).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise _write_error(path, err) from None
    # Named before it exists (64 random bits), so that an interrupt at any point below -- even
    # between the file's creation and the assignment of its name, where tempfile.mkstemp left
    # one behind -- removes it.
    tmp = path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666 & ~_UMASK)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            if sync:
                os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException as err:
        if not isinstance(err, FileExistsError):  # only os.open raises it: the name was another writer's
            with suppress(OSError):  # never in place of the error being raised
                tmp.unlink(missing_ok=True)
        if isinstance(err, OSError) and not isinstance(err, FileWriteError):
            raise _write_error(path, err) from None
        raise
    if sync:
        fsync_folder(path.parent)
    return path


def atomic_write_text(path: str | os.PathLike, text: str, *, sync: bool = True) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"), sync=sync)


def atomic_write_json(path: str | os.PathLike, obj: Any, *, sync: bool = True) -> Path:
    """Write ``obj`` as indented, key-sorted JSON (stable bytes for the same object)."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n", sync=sync)


def compact_json(obj: Any) -> str:
    """``obj`` as key-sorted JSON without spaces (C encoder; stable bytes for the same object)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


# ------------------------------------------------------------------ reading


def read_limited(path: str | os.PathLike, max_bytes: int, what: str = "file",
                 error: type[Exception] = InvalidInputError) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``, else ``error`` naming the file.

    The size is checked before reading (``stat``) and while reading (at most
    ``max_bytes + 1`` bytes are read), and the file is opened without blocking, so a
    FIFO, a device, a socket or a symlink to ``/dev/zero`` is refused instead of
    hanging or filling the memory.
    """
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise error(f"{what} not found: {path}") from None
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror or err}") from None
    if stat.S_ISDIR(info.st_mode):
        raise error(f"{what} {path} is a folder, expected a file")
    if not stat.S_ISREG(info.st_mode):
        raise error(f"{what} {path} is not a regular file (a pipe, device or socket), refused")
    if info.st_size > max_bytes:
        raise error(f"{what} {path} is too large ({info.st_size:,} bytes; at most {max_bytes:,})")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror or err}") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # swapped for a pipe or device after the stat
            raise error(f"{what} {path} is not a regular file (a pipe, device or socket), refused")
        chunks, total = [], 0
        while total <= max_bytes:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror or err}") from None
    finally:
        os.close(fd)
    if total > max_bytes:
        raise error(f"{what} {path} is too large (more than {max_bytes:,} bytes)")
    return b"".join(chunks)


def decode_text(data: bytes, what: str, error: type[Exception] = InvalidInputError) -> str:
    """UTF-8 text (a BOM is dropped) with every line ending (CRLF, CR) turned into ``\\n``."""
    if b"\x00" in data:
        raise error(f"{what}: binary file (NUL bytes), expected UTF-8 text")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise error(f"{what}: not UTF-8 text (byte {err.start})") from None
    return text.replace("\r\n", "\n").replace("\r", "\n")


def _no_duplicates(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _bounded_int(digits: int):
    def parse(text: str) -> int:
        if len(text.lstrip("-")) > digits:
            raise ValueError(f"integer with {len(text.lstrip('-'))} digits (at most {digits})")
        return int(text)

    return parse


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _depth(obj: Any) -> int:
    """Deepest list/dict nesting of a parsed JSON value (iterative: no recursion limit)."""
    deepest, stack = 0, [(obj, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, (list, dict)):
            deepest = max(deepest, depth)
            stack.extend((v, depth + 1) for v in (value.values() if isinstance(value, dict) else value))
    return deepest


def strict_json(text: str, what: str, error: type[Exception] = InvalidInputError,
                max_depth: int = MAX_JSON_DEPTH, max_int_digits: int = MAX_INT_DIGITS) -> Any:
    """Parse JSON strictly: duplicate keys, NaN/Infinity, huge integers and deep nesting are errors."""
    try:
        value = json.loads(text, object_pairs_hook=_no_duplicates, parse_int=_bounded_int(max_int_digits),
                           parse_constant=_no_constant)
    except json.JSONDecodeError as err:
        raise error(f"{what}: not valid JSON: {err}") from None
    except RecursionError:
        raise error(f"{what}: JSON nested deeper than {max_depth} levels") from None
    except ValueError as err:
        raise error(f"{what}: invalid JSON: {err}") from None
    if _depth(value) > max_depth:
        raise error(f"{what}: JSON nested deeper than {max_depth} levels")
    return value


_UNPRINTABLE = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029\u200b-\u200f\u202a-\u202e\u2066-\u2069]+")


def printable(text: str, max_len: int = 120) -> str:
    """``text`` on one line without control, bidi or escape characters, at most ``max_len`` characters.

    A name read from a file goes through this before it reaches a CSV comment, a
    terminal (no ANSI escapes) or a page; HTML escaping is still the page's job.
    """
    text = _UNPRINTABLE.sub(" ", str(text)).strip()
    return text if len(text) <= max_len else text[: max_len - 1] + "…"


# ------------------------------------------------------------------ locks


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextmanager
def folder_lock(folder: str | os.PathLike, what: str = "folder") -> Iterator[dict]:
    """Hold the one-writer lock of ``folder`` (created if missing) for the ``with`` block.

    Yields a dict with ``stale``: the pid of a dead process whose lock file was
    left behind (its OS lock died with it), else ``None``.

    Raises:
        FolderLockedError: another live process holds the lock (its pid is named).
    """
    lock = acquire_lock(folder, what)
    try:
        yield lock
    finally:
        release_lock(lock)


def acquire_lock(folder: str | os.PathLike, what: str = "folder") -> dict:
    """Take the lock of :func:`folder_lock` and return its handle (pass it to :func:`release_lock`)."""
    import fcntl

    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o666 & ~_UMASK)
    except OSError as err:
        raise _write_error(folder / LOCK_FILE, err) from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        holder = os.pread(fd, 64, 0).decode("ascii", "replace").split()
        os.close(fd)
        if err.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise _write_error(folder / LOCK_FILE, err) from None
        who = f"process {holder[0]}" if holder else "another process"
        raise FolderLockedError(f"{folder} is being written by {who}; wait for it to finish or stop it "
                                f"(one writer per {what})") from None
    previous = os.pread(fd, 64, 0).decode("ascii", "replace").split()
    stale = int(previous[0]) if previous and previous[0].isdigit() and int(previous[0]) != os.getpid() \
        and not _pid_alive(int(previous[0])) else None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return {"fd": fd, "folder": folder, "stale": stale}


def release_lock(lock: dict | None) -> None:
    """Release a lock from :func:`acquire_lock` (idempotent)."""
    if lock and lock.get("fd") is not None:
        fd, lock["fd"] = lock["fd"], None
        try:
            os.ftruncate(fd, 0)
        except OSError:
            pass
        os.close(fd)  # closing the descriptor releases the flock
