"""The one safe way to open, read and write a file: no link followed inside a record, no special file, every read bounded."""

from __future__ import annotations

import io
import os
import stat
import zipfile
from pathlib import Path

import numpy as np
import pytest

from hexlab.errors import FileWriteError, FolderLockedError, InvalidInputError
from hexlab.fileio import (acquire_lock, atomic_write_bytes, files_inside, open_append, printable, read_limited,
                           read_npz, read_prefix, release_lock, remove_inside, strict_json)

pytestmark = pytest.mark.skipif(os.name != "posix", reason="links, FIFOs and devices")


@pytest.fixture
def notes(tmp_path):
    """A user's file that a hostile record points at."""
    path = tmp_path / "notes.txt"
    path.write_text("my notes\n")
    return path


def device(tmp_path) -> Path | None:
    """A character device node like /dev/full in ``tmp_path`` (root only), else ``None``."""
    if os.geteuid() != 0:
        return None
    path = tmp_path / "full"
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 7))
    except OSError:
        return None
    return path


# ------------------------------------------------------------------ locks (finding 1)


def test_a_lock_that_is_a_link_is_refused_and_the_file_it_points_to_is_untouched(tmp_path, notes):
    run = tmp_path / "run"
    run.mkdir()
    (run / ".lock").symlink_to(notes)
    with pytest.raises(FileWriteError, match=r"\.lock is a symbolic link, not a regular file; refused") as info:
        acquire_lock(run, "run")
    assert "\n" not in str(info.value)
    assert notes.read_text() == "my notes\n"


def test_a_fifo_or_a_device_as_the_lock_is_one_line_not_illegal_seek(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    os.mkfifo(run / ".lock")
    with pytest.raises(FileWriteError, match=r"named pipe \(FIFO\), not a regular file") as info:
        acquire_lock(run, "run")
    assert "Illegal seek" not in str(info.value)
    (run / ".lock").unlink()
    (run / ".lock").symlink_to("/dev/zero")
    with pytest.raises(FileWriteError, match="symbolic link"):
        acquire_lock(run, "run")


def test_the_lock_still_keeps_a_second_writer_out(tmp_path):
    lock = acquire_lock(tmp_path / "run", "run")
    try:
        with pytest.raises(FolderLockedError, match=f"process {os.getpid()}"):
            acquire_lock(tmp_path / "run", "run")
    finally:
        release_lock(lock)
    assert stat.S_ISREG(os.lstat(tmp_path / "run" / ".lock").st_mode)


# ------------------------------------------------------------------ writes (findings 2-4)


def test_a_write_never_replaces_a_device_a_fifo_or_a_folder(tmp_path):
    targets = [tmp_path / "fifo", tmp_path / "link-to-full", tmp_path / "folder"]
    os.mkfifo(targets[0])
    targets[1].symlink_to("/dev/full")
    targets[2].mkdir()
    node = device(tmp_path)
    if node is not None:  # as root, the old write replaced /dev/full itself with a regular file
        targets.append(node)
    for target in targets:
        before = os.lstat(target)
        with pytest.raises(FileWriteError, match="not a regular file|a folder") as info:
            atomic_write_bytes(target, b"data")
        assert str(target) in str(info.value) and "\n" not in str(info.value)
        after = os.lstat(target)
        assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(t.name for t in targets)  # no temporary left


def test_an_empty_file_name_is_refused_not_the_working_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InvalidInputError, match="the file name is empty"):
        atomic_write_bytes("", b"x", what="--out")
    assert list(tmp_path.iterdir()) == []


def test_a_record_write_follows_no_link(tmp_path, notes):
    run, other = tmp_path / "run", tmp_path / "other"
    (other / "best").mkdir(parents=True)
    run.mkdir()
    (run / "best").symlink_to(other / "best")  # finding 3: new best gaits went into the other run
    with pytest.raises(FileWriteError, match=r"run/best is a symbolic link inside the record folder"):
        atomic_write_bytes(run / "best" / "gen_0001.json", b"{}", root=run)
    assert list((other / "best").iterdir()) == []
    (run / "manifest.json").symlink_to(notes)
    with pytest.raises(FileWriteError, match="symbolic link inside the record"):
        atomic_write_bytes(run / "manifest.json", b"{}", root=run)
    assert notes.read_text() == "my notes\n" and (run / "manifest.json").is_symlink()
    atomic_write_bytes(run / "new" / "deep" / "x.json", b"{}", root=run)  # missing folders are made
    assert (run / "new" / "deep" / "x.json").read_bytes() == b"{}"


def test_a_log_append_follows_no_link_and_does_not_block(tmp_path, notes):
    run = tmp_path / "run"
    run.mkdir()
    (run / "generations.jsonl").symlink_to(notes)  # finding 2: truncated, then filled with log rows
    with pytest.raises(FileWriteError, match="symbolic link inside the record"):
        open_append(run / "generations.jsonl", run, "generation log")
    assert notes.read_text() == "my notes\n"
    (run / "generations.jsonl").unlink()
    os.mkfifo(run / "generations.jsonl")
    with pytest.raises(FileWriteError, match="FIFO"):
        open_append(run / "generations.jsonl", run, "generation log")
    (run / "generations.jsonl").unlink()
    fd = open_append(run / "generations.jsonl", run, "generation log")
    os.write(fd, b"row\n")
    os.close(fd)
    assert (run / "generations.jsonl").read_bytes() == b"row\n"


def test_stale_files_are_removed_from_the_record_never_through_a_link(tmp_path):
    run, other = tmp_path / "run", tmp_path / "other"
    (other / "best").mkdir(parents=True)
    (other / "best" / "gen_0000.json").write_text("theirs")
    run.mkdir()
    (run / "best").symlink_to(other / "best")
    with pytest.raises(FileWriteError, match="symbolic link inside the record"):
        files_inside(run, "best", "gen_*.json")
    with pytest.raises(FileWriteError, match="symbolic link inside the record"):
        remove_inside(run, [run / "best" / "gen_0000.json"])
    assert (other / "best" / "gen_0000.json").read_text() == "theirs"
    remove_inside(run, [run / "absent" / "x.json", run / "checkpoint.json"])  # nothing there: fine
    assert files_inside(run, "absent", "*") == []


# ------------------------------------------------------------------ reads (findings 14, 15)


def test_reads_inside_a_record_refuse_links_fifos_and_devices_at_once(tmp_path, notes):
    run = tmp_path / "run"
    run.mkdir()
    (run / "manifest.json").symlink_to("/dev/zero")  # finding 15: read until the memory ran out
    os.mkfifo(run / "checkpoint.json")  # finding 14: hung
    (run / "notes.json").symlink_to(notes)
    (run / "sub").symlink_to(tmp_path)
    cases = {"manifest.json": "symbolic link inside the record", "checkpoint.json": "FIFO",
             "notes.json": "symbolic link inside the record", "sub/notes.txt": "sub is a symbolic link"}
    for name, words in cases.items():
        for read in (lambda p: read_limited(p, 1 << 20, "record file", root=run),
                     lambda p: read_prefix(p, 10, "record file", root=run)):
            with pytest.raises(InvalidInputError, match=words) as info:
                read(run / name)
            assert "\n" not in str(info.value)
    # outside a record a link is the user's choice, but a device is still refused
    assert read_limited(run / "notes.json", 100) == b"my notes\n"
    with pytest.raises(InvalidInputError, match="character device"):
        read_limited(run / "manifest.json", 100)


def test_read_prefix_reads_only_what_is_asked(tmp_path):
    path = tmp_path / "log"
    path.write_bytes(b"a" * 10 + b"b" * 10)
    assert read_prefix(path, 10, root=tmp_path) == b"a" * 10
    assert read_prefix(path, 100, root=tmp_path) == b"a" * 10 + b"b" * 10


def _npz(arrays) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def test_read_npz_reads_what_numpy_writes(tmp_path):
    arrays = {"cell": np.arange(5), "states": np.arange(5 * 18 * 9, dtype=np.int8).reshape(5, 18, 9) % 20,
              "objective": np.linspace(0, 1, 5), "fortran": np.asfortranarray(np.arange(6.0).reshape(2, 3))}
    (tmp_path / "a.npz").write_bytes(_npz(arrays))
    got = read_npz(tmp_path / "a.npz", 1 << 20, 1 << 20, root=tmp_path)
    assert sorted(got) == sorted(arrays)
    for key, value in arrays.items():
        np.testing.assert_array_equal(got[key], value)
        assert got[key].dtype == value.dtype


def test_read_npz_refuses_bombs_huge_headers_objects_and_junk(tmp_path):
    bomb = tmp_path / "bomb.npz"
    bomb.write_bytes(_npz({"states": np.zeros(50_000_000, dtype=np.int8)}))  # 50 MB of zeros in ~50 kB
    assert bomb.stat().st_size < 1 << 20
    with pytest.raises(InvalidInputError, match="unpacks to 50,000,128 bytes"):
        read_npz(bomb, 1 << 20, 1 << 20)
    # a header declaring 2e9 elites in a member of a few bytes: refused before any allocation
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (2_000_000_000,)})
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("objective.npy", header.getvalue() + b"\0" * 64)
    (tmp_path / "huge.npz").write_bytes(buf.getvalue())
    with pytest.raises(InvalidInputError, match=r"declares \(2000000000,\) elements"):
        read_npz(tmp_path / "huge.npz", 1 << 20, 1 << 30)
    buf = io.BytesIO()
    np.savez(buf, o=np.array([{"a": 1}], dtype=object), allow_pickle=True)
    (tmp_path / "obj.npz").write_bytes(buf.getvalue())
    with pytest.raises(InvalidInputError, match="Python objects"):
        read_npz(tmp_path / "obj.npz", 1 << 20, 1 << 20)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("../evil.py", b"print(1)")
    (tmp_path / "names.npz").write_bytes(buf.getvalue())
    with pytest.raises(InvalidInputError, match="NAME.npy"):
        read_npz(tmp_path / "names.npz", 1 << 20, 1 << 20)
    good = _npz({"a": np.arange(1000)})
    for name, data in {"junk.npz": b"PK\x03\x04junk", "cut.npz": good[: len(good) // 2]}.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(InvalidInputError, match="npz|shorter|array") as info:
            read_npz(tmp_path / name, 1 << 20, 1 << 20)
        assert "\n" not in str(info.value)


# ------------------------------------------------------------------ text


def test_strict_json_refuses_lone_surrogates_and_overflowing_floats():
    with pytest.raises(InvalidInputError, match="lone surrogate"):
        strict_json('{"name": "\\ud800"}', "gait")
    with pytest.raises(InvalidInputError, match="lone surrogate"):
        strict_json('{"\\udfff": 1}', "gait")
    with pytest.raises(InvalidInputError, match="too large for a float"):
        strict_json("[1e400]", "gait")
    assert strict_json('"\\ud83d\\ude00"', "gait") == "\U0001f600"  # a pair is a character


def test_printable_drops_lone_surrogates():
    assert printable("a\ud800b") == "a b"
    printable("x\udfff").encode("utf-8")
