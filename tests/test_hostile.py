"""The hostile corpus of command lines and folders (tests/hostile/cases.py): one line, exit 2, nothing lost."""

from __future__ import annotations

import os
import signal
import stat
import sys
from pathlib import Path

import pytest

from hexlab.cli import main

sys.path.insert(0, str(Path(__file__).parent / "hostile"))
import cases as corpus  # noqa: E402  (tests/hostile/cases.py)
import forgeries  # noqa: E402  (tests/hostile/forgeries.py)

pytestmark = pytest.mark.skipif(os.name != "posix", reason="links, FIFOs and devices")


class Hung(Exception):
    """The command did not return within its time."""


def _alarm(signum, frame):
    raise Hung


def run_cli(argv: list[str], capsys, timeout_s: int = 60) -> tuple[int, str, str]:
    """``hexlab ARGV`` in this process: (exit code, stdout, stderr); a hang fails the case instead of the suite."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout_s)
    try:
        code = main(argv)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def tmp(tmp_path):
    (tmp_path / corpus.NOTES).write_text(corpus.NOTES_TEXT)
    return tmp_path


@pytest.mark.parametrize("name", list(corpus.CASES))
def test_hostile_case(name, tmp, capsys, monkeypatch):
    case = corpus.CASES[name]
    monkeypatch.chdir(tmp)
    argv = case.make(tmp)
    before = sorted(p.name for p in tmp.iterdir())
    code, out, err = run_cli(argv, capsys)
    assert "Traceback" not in err, err
    if case.expect == "ok":
        assert code == 0, err
    else:
        assert code == 2, (code, out, err)
        lines = [line for line in err.splitlines() if line.strip() and not line.startswith("usage:")]
        assert len(lines) == 1 and lines[0].startswith("hexlab: error:"), err
        assert case.expect in lines[0], lines[0]
        assert sorted(p.name for p in tmp.iterdir()) == before, "a refused command left a file behind"
    assert (tmp / corpus.NOTES).read_text() == corpus.NOTES_TEXT


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node needs root")
def test_export_out_a_device_node_keeps_the_node(tmp, capsys):
    """Finding 4: as root, `--out /dev/full` replaced the device node with a regular file."""
    node = tmp / "full.csv"  # a name design takes too
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 7))
    except OSError as err:
        pytest.skip(f"cannot make a device node here: {err}")
    for argv in (["export", "ssc32", "preset:tripod", "--out", str(node)], ["design", "--out", str(node)]):
        code, _, err = run_cli(argv, capsys)
        assert code == 2 and "character device, not a regular file" in err
        assert stat.S_ISCHR(os.lstat(node).st_mode)


def test_the_corpus_names_every_finding_it_covers():
    assert {c.finding for c in corpus.CASES.values()} >= {0, 4, 12}


def test_a_run_whose_best_folder_is_another_runs_writes_nothing_there(tmp, capsys):
    """Finding 3: `resume RUN --generations 100` wrote new gen_NNNN.json files into the other run."""
    run = corpus._linked_best(tmp)
    other = tmp / "other" / "best"
    before = {p.name: p.read_bytes() for p in other.iterdir()}
    for argv in (["resume", str(run), "--generations", "100", "--quiet"],
                 ["evolve", "--generations", "3", "--force", "--quiet", "--out", str(run)]):
        code, _, err = run_cli(argv, capsys)
        assert code == 2 and "best is a symbolic link inside the record" in err
        assert {p.name: p.read_bytes() for p in other.iterdir()} == before


def test_the_apps_run_list_skips_fifos_devices_and_huge_manifests_at_once(tmp):
    """Finding 14/15: a FIFO manifest hung the Gait page for every session; /dev/zero read 22.8 GB."""
    from hexlab.runs import list_runs

    good = corpus._run(tmp, "good")
    corpus._replace(corpus._run(tmp, "fifo") / "manifest.json", os.mkfifo)
    corpus._replace(corpus._run(tmp, "zero") / "manifest.json", lambda p: p.symlink_to("/dev/zero"))
    corpus._replace(corpus._run(tmp, "log-fifo") / "generations.jsonl", os.mkfifo)
    corpus._replace(corpus._run(tmp, "big") / "manifest.json", lambda p: p.write_bytes(b"{" * 50_000_000))
    problems: list = []
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(30)
    try:
        listed = list_runs(tmp, problems)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert listed == [good]
    assert sorted(folder.name for folder, _ in problems) == ["big", "fifo", "log-fifo", "zero"]
    assert all("\n" not in message for _, message in problems)


# ------------------------------------------------------------------ fuzz: one value replaced, hashes recomputed


from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    return corpus._run(tmp_path_factory.mktemp("fuzz"), generations=3)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(which=st.sampled_from(["manifest.json", "checkpoint.json"]), pick=st.integers(0, 10_000),
       value=st.sampled_from(forgeries.JUNK_VALUES), delete=st.booleans())
def test_fuzz_run_record_values_with_the_hashes_recomputed(small_run, tmp_path, which, pick, value, delete):
    """Any one value of a run's manifest or checkpoint replaced (or deleted), every hash recomputed as a careful
    forger would: show, the app's run list and resume give a record or one RunRecordError line, nothing else."""
    import json
    import shutil

    from hexlab.errors import RunRecordError
    from hexlab.records import signed_json
    from hexlab.runs import Run, list_runs, read_record, run_sha256

    folder = tmp_path / "runs" / "run"
    shutil.rmtree(folder, ignore_errors=True)
    shutil.copytree(small_run, folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    checkpoint = json.loads((folder / "checkpoint.json").read_text())
    checkpoint.pop("sha256")
    forgeries.forge_value(manifest if which == "manifest.json" else checkpoint, pick, value, delete)
    if isinstance(manifest, dict):
        manifest["run_sha256"] = run_sha256(manifest)
        checkpoint["run_sha256"] = manifest["run_sha256"]
    (folder / "manifest.json").write_text(json.dumps(manifest))
    (folder / "checkpoint.json").write_text(signed_json(checkpoint))
    for read in (read_record, lambda f: list_runs(f.parent, []), lambda f: Run.open(f).close()):
        try:
            read(folder)
        except RunRecordError as err:
            assert "\n" not in str(err)
