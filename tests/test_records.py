"""Run records that cannot be fooled: tampering, mixed records, crashes at every write, one writer, old versions."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from hexlab import runs
from hexlab.errors import FileWriteError, FolderLockedError, RunRecordError
from hexlab.evolution import GAConfig
from hexlab.fileio import acquire_lock, compact_json, release_lock
from hexlab.runs import CHECKPOINT, LOG, MANIFEST, Run, read_generations, read_record, read_state, summarize_run

REPO = Path(__file__).resolve().parent.parent
V1_RUN = Path(__file__).parent / "data" / "v1_run"  # written by hexlab's version-1 record code (commit 33768eb)


def cfg(generations: int) -> GAConfig:
    return GAConfig(population_size=8, generations=generations)


def make(path, generations=4, seed=1, every=2) -> Path:
    Run.create(path, config=cfg(generations), seed=seed, checkpoint_every=every).execute()
    return path


def deterministic_log(run_dir):
    return [{k: v for k, v in json.loads(line).items() if k != "wall_time_s"}
            for line in (run_dir / LOG).read_text().splitlines()]


def best_files(run_dir):
    return {p.name: p.read_bytes() for p in sorted((run_dir / "best").glob("gen_*.json"))}


def edit_checkpoint(run_dir, change, rehash=True):
    doc = json.loads((run_dir / CHECKPOINT).read_text())
    change(doc)
    if rehash:  # a careful forger recomputes the checkpoint's own hash
        doc.pop("sha256")
        doc["sha256"] = runs._sha256(compact_json(doc))
    (run_dir / CHECKPOINT).write_text(compact_json(doc))


def edit_manifest(run_dir, change, rehash=False):
    doc = json.loads((run_dir / MANIFEST).read_text())
    change(doc)
    if rehash:
        doc["run_sha256"] = runs.run_sha256(doc)
    (run_dir / MANIFEST).write_text(json.dumps(doc))


# ------------------------------------------------------------------ tampering and mixing


def _set(doc, keys, value):
    for k in keys[:-1]:
        doc = doc[k]
    doc[keys[-1]] = value


TAMPERINGS = {
    # name: (edit, what the error says)
    "manifest strategy": (lambda d: edit_manifest(d, lambda m: _set(m, ["strategy", "name"], "distance")),
                          "manifest.json was changed"),
    "manifest mutants": (lambda d: edit_manifest(d, lambda m: _set(m, ["config", "mutants"], 3)), "was changed"),
    "manifest seed, rehashed": (lambda d: edit_manifest(d, lambda m: _set(m, ["seed"], 99), rehash=True),
                                "belongs to another run"),
    "manifest params, rehashed": (lambda d: edit_manifest(
        d, lambda m: _set(m, ["strategy", "params", "target_mm"], 2000.0), rehash=True), "belongs to another run"),
    "manifest seed not an integer": (lambda d: edit_manifest(d, lambda m: _set(m, ["seed"], "x"), rehash=True),
                                     "seed must be a non-negative integer"),
    "manifest checkpoint_every 0": (lambda d: edit_manifest(d, lambda m: _set(m, ["checkpoint_every"], 0),
                                                            rehash=True), "checkpoint_every must be an integer"),
    "checkpoint fitness 99": (lambda d: edit_checkpoint(d, lambda c: _set(c, ["state", "fitness"], [99.0] * 8),
                                                        rehash=False), "checkpoint.json was changed"),
    "checkpoint fitness 99, rehashed": (lambda d: edit_checkpoint(
        d, lambda c: _set(c, ["state", "fitness"], [99.0] * 8)), "impossible state"),
    "checkpoint one fitness, rehashed": (lambda d: edit_checkpoint(
        d, lambda c: c["state"]["fitness"].__setitem__(
            int(np.argmin(c["state"]["fitness"])), min(c["state"]["fitness"]) + 1e-3)),
        "does not match its population"),
    "checkpoint generation -5": (lambda d: edit_checkpoint(d, lambda c: _set(c, ["state", "generation"], -5)),
                                 "impossible state"),
    "checkpoint generation 3": (lambda d: edit_checkpoint(d, lambda c: _set(c, ["state", "generation"], 3)),
                                "impossible state"),
    "checkpoint state out of range": (lambda d: edit_checkpoint(
        d, lambda c: _set(c, ["state", "population"], ["z" * 162] * 8)), "state outside 0..19"),
    "checkpoint bad rng state": (lambda d: edit_checkpoint(
        d, lambda c: _set(c, ["state", "rng_states", "mutation", "state"], {"state": "x", "inc": 1})),
        "incomplete or invalid"),
    "checkpoint huge number": (lambda d: (d / CHECKPOINT).write_text(
        (d / CHECKPOINT).read_text().replace('"generation":4', '"generation":' + "9" * 300)), "digits"),
    "log row edited": (lambda d: (d / LOG).write_text((d / LOG).read_text().replace('"generation":1,"best":',
                                                                                   '"generation":1,"best":1')),
                       "does not hold the"),
    "log truncated": (lambda d: (d / LOG).write_text((d / LOG).read_text()[:50]), "does not hold the"),
    "checkpoint deeply nested": (lambda d: (d / CHECKPOINT).write_text("[" * 200_000), "nested deeper"),
}


def test_a_checkpoint_is_its_compact_json_with_its_own_hash(tmp_path):
    text = (make(tmp_path / "r") / CHECKPOINT).read_text()
    doc = json.loads(text)
    claimed = doc.pop("sha256")
    assert claimed == runs._sha256(compact_json(doc))
    assert text == compact_json({**doc, "sha256": claimed}) + "\n"


@pytest.mark.parametrize("name", list(TAMPERINGS))
def test_tampered_record_is_refused_naming_the_file(tmp_path, name):
    out = make(tmp_path / "run")
    edit, message = TAMPERINGS[name]
    edit(out)
    with pytest.raises(RunRecordError, match=message) as info:
        Run.open(out, generations=6)
    text = str(info.value)
    assert "\n" not in text and (MANIFEST in text or CHECKPOINT in text or LOG in text)
    if "does not match its population" not in message:  # re-scoring is resume's check; the rest is everyone's
        with pytest.raises(RunRecordError, match=message):
            read_record(out)  # show, the app and studies refuse it too


def test_foreign_checkpoint_is_refused(tmp_path):
    a, b = make(tmp_path / "a", seed=1), make(tmp_path / "b", seed=2)
    shutil.copy(b / CHECKPOINT, a / CHECKPOINT)
    shutil.copy(b / LOG, a / LOG)
    with pytest.raises(RunRecordError, match="belongs to another run"):
        Run.open(a)


def test_cli_refuses_tampered_run_in_one_line(tmp_path):
    out = make(tmp_path / "run")
    edit_checkpoint(out, lambda c: _set(c, ["state", "generation"], -5))
    for command in (["resume", out], ["show", out]):
        proc = subprocess.run([sys.executable, "-m", "hexlab", *map(str, command)], capture_output=True, text=True)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and "checkpoint.json" in proc.stderr


def test_budget_may_change_on_resume_without_breaking_the_binding(tmp_path):
    out = make(tmp_path / "run")
    Run.open(out, generations=6, wall_time_s=100.0).execute()
    assert read_record(out)["generation"] == 6 and read_record(out)["config"]["wall_time_s"] == 100.0


# ------------------------------------------------------------------ crash at every write of a save


class Crash(BaseException):
    """The process dies here."""


def _straight(tmp_path):
    out = make(tmp_path / "straight" / "run", generations=6, seed=4)  # best gaits are named after the folder
    return deterministic_log(out), best_files(out), read_state(out)


@pytest.mark.parametrize("mode", ["before", "torn"])
def test_crash_at_every_write_of_a_save_leaves_a_consistent_record(tmp_path, monkeypatch, mode):
    """Kill the writer at the k-th file operation of the save of generation 4, for every k.

    The operations are every rename of an atomic write (best gaits, checkpoint) and every
    write of log rows. ``before``: the process dies just before it; ``torn``: half the
    bytes reach the file (a torn log write; an atomic write's temporary file stays behind).
    """
    log, best, final = _straight(tmp_path)
    real_replace, real_write = os.replace, os.write
    k = 0
    while True:
        out = tmp_path / f"crash{k}" / "run"
        run = Run.create(out, config=cfg(6), seed=4, checkpoint_every=2)
        gen = run.generations()
        while next(gen).generation < 3:
            pass
        events = []

        def hit(kind):
            events.append(kind)
            return len(events) - 1 == k

        def replace(src, dst):
            if Path(dst).is_relative_to(out) and hit("replace"):
                if mode == "torn":  # the dead process leaves its half-written temporary file
                    data = Path(src).read_bytes()
                    Path(src).with_name(Path(src).name + ".left.tmp").write_bytes(data[: len(data) // 2])
                raise Crash
            return real_replace(src, dst)

        def write(fd, data):
            if run._log is not None and fd == run._log.fd and hit("write"):
                if mode == "torn":
                    real_write(fd, bytes(data)[: len(data) // 2])
                raise Crash
            return real_write(fd, data)

        monkeypatch.setattr(os, "replace", replace)
        monkeypatch.setattr(os, "write", write)
        try:
            next(gen)  # generation 4: its save
            crashed = False
        except Crash:
            crashed = True
        finally:
            monkeypatch.setattr(os, "replace", real_replace)
            monkeypatch.setattr(os, "write", real_write)
        run._release()  # the dead process's lock and descriptors go with it; its buffered rows are lost
        record = read_record(out)  # one consistent snapshot: the previous save or the new one
        assert record["generation"] in (2, 4) and record["generation"] == (2 if crashed else 4)
        assert len(record["history"]) == record["generation"] + 1
        assert record["history"][-1].best == record["best_fitness"]
        assert len(read_generations(out)) == record["generation"] + 1
        assert not [p for p in out.rglob("*") if p.suffix != ".tmp" and p.name.startswith(".") and p.name != ".lock"]
        done = Run.open(out).execute()  # and it resumes into the straight run, byte for byte
        assert deterministic_log(out) == log and best_files(out) == best
        np.testing.assert_array_equal(done.population, final.population)
        if not crashed:
            break
        k += 1
    assert k >= 2  # at least the log rows and the checkpoint (and any new best gait) were each interrupted


def test_full_disk_and_read_only_folder_keep_the_previous_save(tmp_path, monkeypatch):
    out = make(tmp_path / "run", generations=2)
    before = (out / CHECKPOINT).read_bytes()
    real_replace = os.replace

    def full(src, dst):
        raise OSError(28, "No space left on device")

    run = Run.open(out, generations=4)
    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(FileWriteError, match="No space left on device") as info:
        run.execute()
    monkeypatch.setattr(os, "replace", real_replace)
    assert str(out) in str(info.value) and (out / CHECKPOINT).read_bytes() == before
    assert not list(out.rglob("*.tmp")) and read_record(out)["generation"] == 2
    assert Run.open(out, generations=4).execute().generation == 4  # nothing was held locked


@contextmanager
def unwritable(folder: Path):
    """Make ``folder`` refuse new entries (no file can be created or renamed into it), also for root.

    A non-root owner gets ``chmod 0555``; root ignores permission bits, so it gets the immutable
    attribute (``chattr +i``), which the kernel enforces for every user. Both leave the files already
    in the folder writable (the run's ``.lock`` and its appended log), so the refusal comes where a
    real read-only folder refuses: at the save's temporary file for the next atomic write.
    """
    if os.geteuid() != 0:
        folder.chmod(0o555)
        undo = lambda: folder.chmod(0o755)  # noqa: E731
    else:
        done = subprocess.run(["chattr", "+i", str(folder)], capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"root cannot make a folder unwritable here (chattr +i: {done.stderr.strip()})")
        undo = lambda: subprocess.run(["chattr", "-i", str(folder)], check=True)  # noqa: E731
    try:
        yield
    finally:
        undo()


def test_read_only_folder_is_a_one_line_error_and_keeps_the_last_save(tmp_path):
    out = make(tmp_path / "run", generations=2)
    before = (out / CHECKPOINT).read_bytes()
    with unwritable(out):  # read-only before the session: refused when the manifest's session is recorded
        with pytest.raises(FileWriteError, match="cannot write .*manifest.json") as info:
            Run.open(out, generations=4)
        assert "\n" not in str(info.value)
        proc = subprocess.run([sys.executable, "-m", "hexlab", "resume", str(out), "--generations", "4", "--quiet"],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and str(out) in proc.stderr
    run = Run.open(out, generations=6)
    with unwritable(out):  # read-only in the middle of a session: refused at the next checkpoint
        with pytest.raises(FileWriteError, match="cannot write .*checkpoint.json"):
            run.execute()
    assert (out / CHECKPOINT).read_bytes() == before and read_record(out)["generation"] == 2
    assert not list(out.rglob("*.tmp"))
    assert Run.open(out, generations=6).execute().generation == 6  # the lock was released, the record resumes


def test_cli_full_disk_is_one_line(tmp_path):
    """A real full disk: a 1 MB tmpfs if we may mount one, else a mocked ENOSPC in the CLI process."""
    script = ("import errno, os, sys\n"
              "real = os.replace\n"
              "def full(src, dst):\n"
              "    if str(dst).endswith('checkpoint.json'): raise OSError(errno.ENOSPC, 'No space left on device')\n"
              "    return real(src, dst)\n"
              "os.replace = full\n"
              "from hexlab.cli import main\n"
              "sys.exit(main(sys.argv[1:]))\n")
    proc = subprocess.run([sys.executable, "-c", script, "evolve", "--generations", "3", "--population", "8",
                           "--seed", "1", "--quiet", "--out", str(tmp_path / "run")], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert "No space left on device" in proc.stderr and "checkpoint.json" in proc.stderr


# ------------------------------------------------------------------ one writer


def test_second_writer_gets_a_clear_error(tmp_path):
    out = tmp_path / "run"
    first = Run.create(out, config=cfg(4), seed=1)
    with pytest.raises(FolderLockedError, match=f"being written by process {os.getpid()}"):
        Run.create(out, config=cfg(4), seed=2, overwrite=True)
    with pytest.raises(FolderLockedError):
        Run.open(out)
    first.execute()  # finishing releases the lock
    Run.open(out, generations=5).execute()


def test_two_cli_writers_into_one_folder(tmp_path):
    out = tmp_path / "run"
    args = [sys.executable, "-m", "hexlab", "evolve", "--generations", "100000", "--population", "8", "--quiet",
            "--out", str(out)]
    first = subprocess.Popen([*args, "--seed", "1"], stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / CHECKPOINT).exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        second = subprocess.run([*args, "--seed", "2", "--force"], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2 and "Traceback" not in second.stderr
        assert f"being written by process {first.pid}" in second.stderr
        assert read_record(out)["seed"] == 1
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=60)
    assert read_record(out)["seed"] == 1 and read_record(out)["status"] == "interrupted"


def test_stale_lock_of_a_dead_process_is_detected(tmp_path):
    folder = tmp_path / "run"
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom hexlab.fileio import acquire_lock\n"
                               f"acquire_lock({str(folder)!r}); print('locked', flush=True); time.sleep(600)"],
                              stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "locked"
    with pytest.raises(FolderLockedError, match=f"process {holder.pid}"):
        acquire_lock(folder)
    holder.kill()
    holder.wait()
    lock = acquire_lock(folder)  # the OS lock died with its process
    try:
        assert lock["stale"] == holder.pid
    finally:
        release_lock(lock)


# ------------------------------------------------------------------ killed before the first checkpoint


def test_run_killed_before_its_first_checkpoint_resumes_from_its_seed(tmp_path):
    out = tmp_path / "run"
    Run.create(out, config=cfg(4), seed=3)._release()  # manifest written, then the process died
    assert read_record(out)["status"] == "created"
    with pytest.raises(RunRecordError, match="hexlab resume"):
        Run.create(out, config=cfg(4), seed=3)  # the obvious command is named
    done = Run.open(out).execute()
    straight = make(tmp_path / "straight", generations=4, seed=3)
    assert deterministic_log(out) == deterministic_log(straight)
    np.testing.assert_array_equal(done.population, read_state(straight).population)


# ------------------------------------------------------------------ version-1 records


def test_a_record_of_model_version_1_is_shown_but_not_resumed(tmp_path):
    record = read_record(V1_RUN)
    assert record["version"] == 1 and record["generation"] == 4 and len(record["history"]) == 5
    info = summarize_run(V1_RUN)
    assert info["best_states"] is not None and info["model_version"] == 1
    out = tmp_path / "v1"
    shutil.copytree(V1_RUN, out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    with pytest.raises(RunRecordError, match="model version 1 and this hexlab computes model version 2"):
        Run.open(out, generations=6)
    message = one_line(hexlab_cli("resume", out))
    assert f"re-run it from its seed with: hexlab evolve" in message and f"--out {out}-model2" in message
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before  # nothing written
    shown = hexlab_cli("show", out)
    assert shown.returncode == 0 and "model version 1 (this hexlab computes model version 2)" in shown.stdout


def test_committed_study_records_stay_readable():
    folders = sorted((REPO / "docs" / "study" / "records").iterdir())
    assert folders
    for folder in folders:
        info = summarize_run(folder)
        assert info["generation"] == 700 and len(info["best_states"]) == 18
    proc = subprocess.run([sys.executable, "-m", "hexlab", "show", str(folders[0])], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "FR_pelvis" in proc.stdout


def hexlab_cli(*args):
    return subprocess.run([sys.executable, "-m", "hexlab", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def one_line(proc):
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    return proc.stderr.strip()


def test_real_full_disk_and_read_only_mount(small_tmpfs):
    out = small_tmpfs / "run"
    assert hexlab_cli("evolve", "--generations", "4", "--population", "8", "--seed", "1", "--quiet",
                      "--out", out).returncode == 0
    free = os.statvfs(small_tmpfs).f_bavail * os.statvfs(small_tmpfs).f_frsize
    (small_tmpfs / "filler").write_bytes(b"x" * max(free - 6000, 0))  # room for a few log rows, not a checkpoint
    line = one_line(hexlab_cli("resume", out, "--generations", "400", "--quiet"))
    assert "No space left on device" in line and str(out) in line
    record = read_record(out)  # the last save that fitted is intact
    assert record["generation"] >= 4 and len(record["history"]) == record["generation"] + 1
    assert not list(out.rglob("*.tmp"))
    (small_tmpfs / "filler").unlink()
    subprocess.run(["mount", "-o", "remount,ro", str(small_tmpfs)], check=True)
    line = one_line(hexlab_cli("resume", out, "--generations", "6", "--quiet"))
    assert "Read-only file system" in line
    assert hexlab_cli("show", out).returncode == 0  # reading needs no write access


# ------------------------------------------------------------------ maps follow the same protocol (hexlab.records)

V1_MAP = Path(__file__).parent / "data" / "v1_map"  # written by the map record code before hexlab.records (9db7ad3)


def small_map(path, evaluations=200, **kwargs):
    from hexlab.illumination import IlluminationConfig
    from hexlab.illumination_record import IlluminationRun

    return IlluminationRun.create(path, IlluminationConfig(evaluations=evaluations, batch_size=100), seed=3,
                                  checkpoint_every=1, command=["test"], **kwargs)


def test_a_map_has_one_writer_too(tmp_path):
    from hexlab.illumination_record import IlluminationRun

    out = tmp_path / "map"
    first = small_map(out)
    with pytest.raises(FolderLockedError, match=f"being written by process {os.getpid()}"):
        small_map(out, overwrite=True)
    with pytest.raises(FolderLockedError):
        IlluminationRun.open(out)
    first.execute()  # finishing releases the lock
    IlluminationRun.open(out, evaluations=300).execute()


def test_a_map_whose_failure_save_fails_is_released(tmp_path, monkeypatch):
    # the GA record's guarantee, which the map record lacked before hexlab.records: a failure whose own
    # save fails (a full disk) leaves the last checkpoint and the folder free for the next writer
    from hexlab.illumination_record import IlluminationRun, read_illumination

    out = tmp_path / "map"
    small_map(out).execute()
    before = (out / "checkpoint.json").read_bytes()
    run = IlluminationRun.open(out, evaluations=400)
    real_replace = os.replace
    monkeypatch.setattr(os, "replace", lambda src, dst: (_ for _ in ()).throw(OSError(28, "No space left on device")))
    with pytest.raises(FileWriteError, match="No space left on device"):
        run.execute()
    monkeypatch.setattr(os, "replace", real_replace)
    assert (out / "checkpoint.json").read_bytes() == before and not list(out.rglob("*.tmp"))
    assert read_illumination(out)["evaluations"] == 200
    assert IlluminationRun.open(out, evaluations=400).execute().evaluations == 400


def test_an_interrupted_map_saves_once_with_its_status(tmp_path):
    from hexlab.illumination_record import IlluminationRun, read_illumination

    out = tmp_path / "map"
    run = small_map(out, evaluations=500)
    steps = run.iterations()
    next(steps), next(steps)
    steps.close()
    run.close("interrupted")
    manifest = read_illumination(out)
    assert manifest["status"] == "interrupted" and manifest["evaluations"] == 200
    IlluminationRun.open(out).close()  # reopened and closed at once: nothing new to save, the lock is let go
    assert read_illumination(out)["status"] == "interrupted"
    assert IlluminationRun.open(out).execute().evaluations == 500


def test_a_version_1_map_is_read_and_shown_but_not_resumed(tmp_path):
    """A map written before map records were hashed (version 1, by 9db7ad3's model version 1) opens and shows;
    resuming it is refused (its numbers are model version 1's); a new map writes the same files, and its record
    gives every key the old one did."""
    from hexlab.illumination_record import IlluminationRun, read_elites, read_illumination

    old = read_illumination(V1_MAP)
    assert len(read_elites(V1_MAP)) > 0 and old["evaluations"] == 200
    proc = subprocess.run([sys.executable, "-m", "hexlab", "show", str(V1_MAP)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0 and "best elite: quality" in proc.stdout, proc.stderr
    assert "model version 1 (this hexlab computes model version 2)" in proc.stdout
    out = tmp_path / "old"
    shutil.copytree(V1_MAP, out)
    with pytest.raises(RunRecordError, match="model version 1 and this hexlab computes model version 2"):
        IlluminationRun.open(out, evaluations=300)
    assert files(out) == files(V1_MAP)
    small_map(tmp_path / "new").execute()
    assert files(tmp_path / "new") == files(V1_MAP)
    new = read_illumination(tmp_path / "new")
    assert set(old) <= set(new) and set(old["sessions"][0]) <= set(new["sessions"][0])
    assert set(checkpoint(V1_MAP)) <= set(checkpoint(tmp_path / "new"))


V2_RUN = Path(__file__).parent / "data" / "v2_run"  # written by the version-2 run record code before hexlab.records


def files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if not p.name.startswith("."))


def checkpoint(folder: Path) -> dict:
    return json.loads((folder / CHECKPOINT).read_text())


def test_the_run_record_format_did_not_change(tmp_path):
    """A version-2 run written before the records base reads and shows; a new run with the same settings
    writes the same files and every key the old one did."""
    record = read_record(V2_RUN)
    assert record["version"] == 2 and record["status"] == "finished" and len(record["history"]) == 5
    proc = subprocess.run([sys.executable, "-m", "hexlab", "show", str(V2_RUN)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0 and "FR_pelvis" in proc.stdout, proc.stderr
    out = tmp_path / "run"
    Run.create(out, config=cfg(4), seed=2, checkpoint_every=2).execute()
    assert files(out) == files(V2_RUN)
    old, new = json.loads((V2_RUN / MANIFEST).read_text()), json.loads((out / MANIFEST).read_text())
    assert set(old) <= set(new) and set(old["sessions"][0]) <= set(new["sessions"][0])
    assert set(checkpoint(V2_RUN)) <= set(checkpoint(out))
    assert set(checkpoint(V2_RUN)["state"]) <= set(checkpoint(out)["state"])
