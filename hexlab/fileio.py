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
:func:`strict_json` (no duplicate keys, no NaN, no lone surrogates, bounded nesting
and number size). :func:`printable` makes a user-given name safe for a CSV line, a
terminal and HTML; :func:`read_npz` reads an ``.npz`` of plain arrays with every
size checked before it is allocated.

**Inside a record folder** (a run, a map, a study: pass ``root=`` the folder) no
symbolic link is followed: every folder between the record's and the file is
checked to be a real folder (``lstat``), and the file itself is opened with
``O_NOFOLLOW``; a link, a pipe or a device in a record is refused with one line
naming it. The record folder itself is the user's path and may be a link. The
checks are made before each open, not atomically against another process that
swaps a folder for a link while hexlab writes (that process could write the files
itself). Outside records (an ``--out`` file, a gait to load) links are followed,
but a target that is not a regular file (``/dev/full``, a FIFO, a folder) is
refused before anything is written or read.

:func:`folder_lock` holds an OS lock (``fcntl.flock``) on a folder's ``.lock``
file while a run or a study is written; the lock dies with its process, so a lock
left by a killed process is never in the way. The lock file is a regular file
of the folder, opened without following a link and without blocking.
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

from hexlab.errors import FileWriteError, FolderLockedError, HexlabError, InvalidInputError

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


_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)


def _kind(mode: int) -> str:
    """What a non-regular file is, in a user's words."""
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISLNK, "a symbolic link")):
        if test(mode):
            return name
    return "not a regular file"


def _refused(path: Path, mode: int, what: str, error: type[Exception], root: Path | None = None) -> Exception:
    if stat.S_ISDIR(mode):
        return error(f"{what} {path} is a folder, expected a file")
    if stat.S_ISLNK(mode):
        return error(f"{what} {path} is a symbolic link inside the record folder {root}; a record holds plain "
                     f"files and folders only, refused (remove the link)")
    return error(f"{what} {path} is not a regular file ({_kind(mode)}), refused")


def check_parents(root: str | os.PathLike, path: str | os.PathLike, what: str = "file",
                  error: type[Exception] = InvalidInputError, *, create: bool = False) -> Path:
    """Check that every folder from ``root`` (excluded) down to ``path``'s parent is a real folder.

    ``path`` must lie under ``root`` (a record folder, itself possibly a link). A symbolic
    link or a file in place of one of those folders is refused with ``error``, naming it;
    missing folders are ``error`` too unless ``create``, which makes them. Returns ``path``.
    """
    root, path = Path(root), Path(path)
    try:
        parts = path.relative_to(root).parts[:-1]
    except ValueError:
        raise ValueError(f"{path} is not inside {root}") from None  # a programming error, not a user's
    current = root
    for part in parts:
        current = current / part
        try:
            info = os.lstat(current)
        except FileNotFoundError:
            if not create:
                raise error(f"{what} not found: {path} (no folder {current})") from None
            try:
                os.mkdir(current)
            except FileExistsError:  # made meanwhile, or a dangling link: look again
                pass
            except OSError as err:
                raise error(f"cannot write {path}: {err.strerror or err}") from None
            info = os.lstat(current)
        if not stat.S_ISDIR(info.st_mode):
            raise error(f"{current} is {_kind(info.st_mode)} inside the record folder {root}, expected a folder; "
                        f"refused (a record holds plain files and folders only)")
    return path


def _check_target(path: Path, root: Path | None, what: str) -> None:
    """Refuse to replace a target that is not a regular file (or, in a record, a link)."""
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as err:
        raise _write_error(path, err) from None
    if stat.S_ISLNK(info.st_mode):
        if root is not None:
            raise FileWriteError(errno.ELOOP, f"cannot write {what} {path}: it is a symbolic link inside the record "
                                              f"folder {root}; a record holds plain files and folders only, refused "
                                              f"(remove the link)")
        try:
            info = os.stat(path)
        except OSError:
            return  # a dangling link: the rename replaces the link, nothing it pointed to
    if not stat.S_ISREG(info.st_mode):
        raise FileWriteError(errno.EINVAL, f"cannot write {what} {path}: it is {_kind(info.st_mode)}, not a regular "
                                           f"file; refused (choose a file name)")


def _target_error(message: str) -> FileWriteError:
    return FileWriteError(errno.EINVAL, message)


def _nonempty(path: str | os.PathLike, what: str) -> Path:
    if not os.fspath(path):
        raise InvalidInputError(f"{what}: the file name is empty")
    return Path(path)


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, sync: bool = True,
                       root: str | os.PathLike | None = None, what: str = "file") -> Path:
    """Write ``data`` to ``path`` atomically, creating parent folders. Returns the path.

    Args:
        sync: flush the file to the disk before the rename and the folder after it
            (durable across a power failure). Without it the write is still atomic
            for every reader and against the writer being killed.
        root: the record folder ``path`` lies in: no link is followed below it (its
            folders are checked, a link in place of the file is refused).

    Raises:
        FileWriteError: the folder is read-only, the disk is full, the target is not a
            regular file (a device, a FIFO, a folder; or a link inside a record)... (the
            target is unchanged and no temporary file is left behind).
        InvalidInputError: an empty file name.
    """
    path = _nonempty(path, what)
    if root is not None:
        check_parents(root, path, what, _target_error, create=True)
    else:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise _write_error(path, err) from None
    _check_target(path, None if root is None else Path(root), what)
    # Named before it exists (64 random bits), so that an interrupt at any point below -- even
    # between the file's creation and the assignment of its name, where tempfile.mkstemp left
    # one behind -- removes it.
    tmp = path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | getattr(os, "O_BINARY", 0),
                     0o666 & ~_UMASK)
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


def open_append(path: str | os.PathLike, root: str | os.PathLike, what: str = "file",
                error: type[Exception] = FileWriteError, mode: int = 0o666) -> int:
    """A descriptor appending to the regular file ``path`` of the record folder ``root`` (created if missing).

    No link is followed (the folders are checked, the file is opened with ``O_NOFOLLOW``)
    and nothing blocks: a link, a FIFO or a device in its place is refused with ``error``.
    """
    path = Path(path)
    check_parents(root, path, what, error)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    except OSError as err:
        raise error(f"cannot write {path}: {err.strerror or err}") from None
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise _refused(path, info.st_mode, what, error, Path(root))
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND | _NOFOLLOW | _NONBLOCK, mode & ~_UMASK)
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise _refused(path, stat.S_IFLNK, what, error, Path(root)) from None
        raise error(f"cannot write {path}: {err.strerror or err}") from None
    mode_now = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode_now):  # swapped after the lstat
        os.close(fd)
        raise _refused(path, mode_now, what, error, Path(root))
    return fd


def remove_inside(root: str | os.PathLike, paths, what: str = "file",
                  error: type[Exception] = FileWriteError) -> None:
    """Remove the files ``paths`` of the record folder ``root`` (missing ones are fine).

    A folder on the way that is a link is refused, so a record's stale files are
    removed from the record and never from a folder a link points to.
    """
    for path in paths:
        path = Path(path)
        try:
            check_parents(root, path, what, error)
        except HexlabError:
            if not os.path.lexists(path.parent):
                continue  # nothing there to remove
            raise
        try:
            path.unlink(missing_ok=True)  # unlink removes a link itself, never what it points to
        except IsADirectoryError:
            raise _refused(path, stat.S_IFDIR, what, error) from None
        except OSError as err:
            raise error(f"cannot remove {path}: {err.strerror or err}") from None


def files_inside(root: str | os.PathLike, folder: str, pattern: str, what: str = "file",
                 error: type[Exception] = FileWriteError) -> list[Path]:
    """``root/folder/pattern`` matches, sorted, with ``folder`` checked to be a real folder of the record."""
    root = Path(root)
    sub = root / folder
    if not os.path.lexists(sub):
        return []
    check_parents(root, sub / "x", what, error)
    return sorted(sub.glob(pattern))


def atomic_write_text(path: str | os.PathLike, text: str, *, sync: bool = True,
                      root: str | os.PathLike | None = None, what: str = "file") -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    return atomic_write_bytes(path, text.encode("utf-8"), sync=sync, root=root, what=what)


def atomic_write_json(path: str | os.PathLike, obj: Any, *, sync: bool = True,
                      root: str | os.PathLike | None = None, what: str = "file") -> Path:
    """Write ``obj`` as indented, key-sorted JSON (stable bytes for the same object)."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n", sync=sync,
                             root=root, what=what)


def compact_json(obj: Any) -> str:
    """``obj`` as key-sorted JSON without spaces (C encoder; stable bytes for the same object)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


# ------------------------------------------------------------------ reading


def _open_regular(path: Path, what: str, error: type[Exception], root: str | os.PathLike | None) -> int:
    """A non-blocking read descriptor of the regular file ``path`` (no link followed below ``root``)."""
    if root is not None:
        check_parents(root, path, what, error)
    try:
        info = os.lstat(path) if root is not None else os.stat(path)
    except FileNotFoundError:
        raise error(f"{what} not found: {path}") from None
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror or err}") from None
    if not stat.S_ISREG(info.st_mode):  # refused before it is opened: opening a device can have effects
        raise _refused(path, info.st_mode, what, error, None if root is None else Path(root))
    try:
        fd = os.open(path, os.O_RDONLY | _NONBLOCK | (_NOFOLLOW if root is not None else 0))
    except OSError as err:
        if err.errno == errno.ELOOP and root is not None:
            raise _refused(path, stat.S_IFLNK, what, error, Path(root)) from None
        raise error(f"cannot read {what} {path}: {err.strerror or err}") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):  # swapped for a pipe or device after the stat
        os.close(fd)
        raise _refused(path, mode, what, error)
    return fd


def _read_upto(fd: int, limit: int) -> bytes:
    chunks, total = [], 0
    while total < limit:
        chunk = os.read(fd, min(1 << 20, limit - total))
        if not chunk:
            break
        chunks.append(chunk)
        total += len(chunk)
    return b"".join(chunks)


def read_limited(path: str | os.PathLike, max_bytes: int, what: str = "file",
                 error: type[Exception] = InvalidInputError, *, root: str | os.PathLike | None = None) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``, else ``error`` naming the file.

    The size is checked before reading (``stat``) and while reading (at most
    ``max_bytes + 1`` bytes are read), and the file is opened without blocking, so a
    FIFO, a device, a socket or a symlink to ``/dev/zero`` is refused instead of
    hanging or filling the memory. With ``root`` (the record folder ``path`` is in) no
    link is followed below it (:func:`check_parents`, ``O_NOFOLLOW``).
    """
    path = Path(path)
    fd = _open_regular(path, what, error, root)
    try:
        size = os.fstat(fd).st_size
        if size > max_bytes:
            raise error(f"{what} {path} is too large ({size:,} bytes; at most {max_bytes:,})")
        data = _read_upto(fd, max_bytes + 1)
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror or err}") from None
    finally:
        os.close(fd)
    if len(data) > max_bytes:
        raise error(f"{what} {path} is too large (more than {max_bytes:,} bytes)")
    return data


def read_prefix(path: str | os.PathLike, nbytes: int, what: str = "file",
                error: type[Exception] = InvalidInputError, *, root: str | os.PathLike | None = None) -> bytes:
    """The first ``nbytes`` of a regular file (fewer if it is shorter), with :func:`read_limited`'s checks.

    For an append-only log of which a checkpoint vouches for a prefix: the rest is
    not read.
    """
    path = Path(path)
    fd = _open_regular(path, what, error, root)
    try:
        return _read_upto(fd, nbytes)
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror or err}") from None
    finally:
        os.close(fd)


def read_npz(path: str | os.PathLike, max_bytes: int, max_unpacked: int, what: str = "archive",
             error: type[Exception] = InvalidInputError, *, root: str | os.PathLike | None = None
             ) -> dict[str, Any]:
    """The arrays of an ``.npz`` file (as :func:`numpy.savez` writes), every size checked before it is used.

    The file is read with :func:`read_limited` (at most ``max_bytes``); every member must
    be a ``NAME.npy`` of plain numbers (no objects, hence no pickles), and what the zip
    directory and each array's header declare is checked against ``max_unpacked`` bytes
    in all before anything is decompressed, so neither a zip bomb nor a header declaring
    two billion rows allocates the memory it asks for.
    """
    path = Path(path)
    return npz_arrays(read_limited(path, max_bytes, what, error, root=root), max_unpacked, f"{what} {path}", error)


def npz_arrays(data: bytes, max_unpacked: int, where: str = "archive",
               error: type[Exception] = InvalidInputError) -> dict[str, Any]:
    """The arrays of the ``.npz`` bytes ``data``, checked as :func:`read_npz` does (``where`` names it in errors)."""
    import io
    import zipfile

    import numpy as np

    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        members = archive.infolist()
    except (zipfile.BadZipFile, ValueError, EOFError, OSError) as err:
        raise error(f"{where} is not a readable .npz archive: {err}") from None
    names = [m.filename for m in members]
    if len(set(names)) != len(names) or not all(n.endswith(".npy") and "/" not in n for n in names):
        raise error(f"{where}: its members must be distinct NAME.npy arrays, got {printable(', '.join(names), 200)}")
    total = sum(m.file_size for m in members)
    if total > max_unpacked:
        raise error(f"{where} unpacks to {total:,} bytes (at most {max_unpacked:,}), refused")
    out = {}
    try:
        for member in members:
            with archive.open(member) as stream:
                version = np.lib.format.read_magic(stream)
                header = {(1, 0): np.lib.format.read_array_header_1_0,
                          (2, 0): np.lib.format.read_array_header_2_0}.get(version)
                if header is None:
                    raise ValueError(f"has an .npy format version {version} this reader does not take")
                shape, fortran, dtype = header(stream, max_header_size=10_000)
                if dtype.hasobject:
                    raise ValueError("holds Python objects, not numbers")
                count = 1
                for n in shape:
                    count *= int(n)
                nbytes = count * dtype.itemsize
                if nbytes > max_unpacked or nbytes > member.file_size:
                    raise ValueError(f"declares {shape} elements ({nbytes:,} bytes) in a member of "
                                     f"{member.file_size:,} bytes")
                raw = stream.read(nbytes)
                if len(raw) != nbytes:
                    raise ValueError("is shorter than its header says")
                array = np.frombuffer(raw, dtype=dtype, count=count)
                out[member.filename[:-4]] = array.reshape(shape[::-1]).T.copy() if fortran else \
                    array.reshape(shape).copy()
    except (ValueError, zipfile.BadZipFile, EOFError, OSError, TypeError, SyntaxError, OverflowError) as err:
        raise error(f"{where}: array {member.filename!r} {printable(str(err), 200)}") from None
    return out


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


def _finite_float(text: str) -> float:
    value = float(text)
    if value in (float("inf"), float("-inf")):
        raise ValueError(f"number {printable(text, 40)} is too large for a float")
    return value


def _surrogate(obj: Any) -> str | None:
    """The first string (key or value) holding a lone surrogate (``"\\ud800"``), iteratively; else ``None``."""
    stack = [obj]
    while stack:
        value = stack.pop()
        if isinstance(value, str):
            try:
                value.encode("utf-8")
            except UnicodeEncodeError:
                return value
        elif isinstance(value, dict):
            stack.extend(value.keys())
            stack.extend(value.values())
        elif isinstance(value, list):
            stack.extend(value)
    return None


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
    """Parse JSON strictly: duplicate keys, NaN/Infinity (also 1e400), huge integers, deep nesting and
    lone surrogates are errors."""
    try:
        value = json.loads(text, object_pairs_hook=_no_duplicates, parse_int=_bounded_int(max_int_digits),
                           parse_constant=_no_constant, parse_float=_finite_float)
    except json.JSONDecodeError as err:
        raise error(f"{what}: not valid JSON: {err}") from None
    except RecursionError:
        raise error(f"{what}: JSON nested deeper than {max_depth} levels") from None
    except ValueError as err:
        raise error(f"{what}: invalid JSON: {err}") from None
    if _depth(value) > max_depth:
        raise error(f"{what}: JSON nested deeper than {max_depth} levels")
    if _surrogate(value) is not None:
        raise error(f"{what}: a string holds a lone surrogate (an escape like \\ud800 that is not a character); "
                    f"expected text")
    return value


#: Longest value of a command-line setting (``--param KEY=VALUE``, ``--set KEY=V1,V2``), in characters.
MAX_ARGUMENT_CHARS = 1000


def argument_value(text: str, what: str) -> Any:
    """A value given on the command line: JSON where it parses as JSON (``50``, ``true``, ``[1, 2]``), else the text.

    Bounded like every JSON hexlab reads (:func:`strict_json`: nesting, integer digits, no
    NaN or duplicate keys) and to :data:`MAX_ARGUMENT_CHARS` characters; a lone surrogate
    (an undecodable byte in the argument) is refused. Errors name ``what`` (the flag).
    """
    text = str(text)
    if len(text) > MAX_ARGUMENT_CHARS:
        raise InvalidInputError(f"{what}: a value is at most {MAX_ARGUMENT_CHARS:,} characters, got {len(text):,}")
    if _surrogate(text) is not None:
        raise InvalidInputError(f"{what}: the value is not text (it holds an undecodable byte)")
    try:
        json.loads(text)  # short enough that only a JSONDecodeError can come
    except json.JSONDecodeError:
        return text
    return strict_json(text, what)


_UNPRINTABLE = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029\u200b-\u200f\u202a-\u202e\u2066-\u2069\ud800-\udfff]+")


def printable(text: str, max_len: int = 120) -> str:
    """``text`` on one line without control, bidi, escape or lone surrogate characters, at most ``max_len``.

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
    """Take the lock of :func:`folder_lock` and return its handle (pass it to :func:`release_lock`).

    The lock file must be a regular file of ``folder``: a link (which could point at a
    user's file, which the lock would overwrite), a FIFO or a device in its place is
    refused with one line, and nothing is written to it.
    """
    import fcntl

    folder = _nonempty(folder, what)
    path = folder / LOCK_FILE
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise _write_error(path, err) from None
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    except OSError as err:
        raise _write_error(path, err) from None
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise _lock_refused(path, info.st_mode, what)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | _NOFOLLOW | _NONBLOCK, 0o666 & ~_UMASK)
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise _lock_refused(path, stat.S_IFLNK, what) from None
        raise _write_error(path, err) from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):  # swapped after the lstat
        os.close(fd)
        raise _lock_refused(path, mode, what)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        holder = os.pread(fd, 64, 0).decode("ascii", "replace").split()
        os.close(fd)
        if err.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise _write_error(path, err) from None
        who = f"process {printable(holder[0], 20)}" if holder else "another process"
        raise FolderLockedError(f"{folder} is being written by {who}; wait for it to finish or stop it "
                                f"(one writer per {what})") from None
    previous = os.pread(fd, 64, 0).decode("ascii", "replace").split()
    stale = int(previous[0]) if previous and previous[0].isdigit() and len(previous[0]) < 12 \
        and int(previous[0]) != os.getpid() and not _pid_alive(int(previous[0])) else None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return {"fd": fd, "folder": folder, "stale": stale}


def _lock_refused(path: Path, mode: int, what: str) -> FileWriteError:
    return FileWriteError(errno.EINVAL, f"cannot lock the {what} {path.parent}: its lock file {path} is "
                                        f"{_kind(mode)}, not a regular file; refused (nothing was written to it; "
                                        f"remove it and try again)")


def release_lock(lock: dict | None) -> None:
    """Release a lock from :func:`acquire_lock` (idempotent)."""
    if lock and lock.get("fd") is not None:
        fd, lock["fd"] = lock["fd"], None
        try:
            os.ftruncate(fd, 0)
        except OSError:
            pass
        os.close(fd)  # closing the descriptor releases the flock
