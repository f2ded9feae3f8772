"""Maps as safe as runs: one writer, a hashed manifest and a checkpoint bound to the archive, re-scoring,
the map's own robot in adapt, and a restart from the seed before the first checkpoint (issue 28, findings 6-9)."""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ribs")

from hexlab.cli import main  # noqa: E402
from hexlab.errors import HexlabError, RunRecordError  # noqa: E402
from hexlab.illumination import IlluminationConfig  # noqa: E402
from hexlab.illumination_record import (IlluminationRun, _npz_bytes, load_map, map_sha256, read_elites,  # noqa: E402
                                        read_illumination, summarize_illumination)
from hexlab.records import signed_json  # noqa: E402

ROBOT = Path(__file__).resolve().parent.parent / "data" / "robots" / "ch3r.toml"


def make_map(out: Path, evaluations: int = 200, **kw) -> Path:
    IlluminationRun.create(out, IlluminationConfig(evaluations=evaluations, batch_size=50), seed=kw.pop("seed", 2),
                           checkpoint_every=1, command=["test"], **kw).execute()
    return out


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return make_map(tmp_path_factory.mktemp("map") / "m")


@pytest.fixture
def m(built, tmp_path):
    out = tmp_path / "m"
    shutil.copytree(built, out)
    return out


# ------------------------------------------------------------------ forging helpers


def checkpoint(folder: Path) -> dict:
    return json.loads((folder / "checkpoint.json").read_text())


def write_checkpoint(folder: Path, doc: dict, resign: bool = True) -> None:
    doc = dict(doc)
    if resign:  # a careful forger recomputes the checkpoint's own hash
        doc.pop("sha256", None)
        (folder / "checkpoint.json").write_text(signed_json(doc))
    else:
        (folder / "checkpoint.json").write_text(json.dumps(doc))


def edit_manifest(folder: Path, change, rehash: bool = False) -> None:
    doc = json.loads((folder / "manifest.json").read_text())
    change(doc)
    if rehash:
        doc["map_sha256"] = map_sha256(doc)
    (folder / "manifest.json").write_text(json.dumps(doc))


def archive_arrays(folder: Path) -> dict:
    with np.load(folder / "archive.npz", allow_pickle=False) as npz:
        return {k: np.array(npz[k]) for k in npz.files}


def write_archive(folder: Path, arrays: dict | None = None, data: bytes | None = None, fix_stats: bool = False):
    """Replace the archive and bind the checkpoint to it again (hash, and with ``fix_stats`` its statistics)."""
    data = data if data is not None else _npz_bytes(arrays)
    (folder / "archive.npz").write_bytes(data)
    doc = checkpoint(folder)
    doc["archive_sha256"], doc["archive_bytes"] = hashlib.sha256(data).hexdigest(), len(data)
    if fix_stats and arrays is not None:
        from hexlab.illumination import qd_score

        best, qd = float(arrays["objective"].max()), qd_score(arrays["objective"])
        doc["stats"].update(best=best, qd_score=qd)
        doc["history"][-1].update(best=best, qd_score=qd)
    write_checkpoint(folder, doc)


def _objective_1e300(folder, fix_stats):
    arrays = archive_arrays(folder)
    arrays["objective"][0] = 1e300
    write_archive(folder, arrays, fix_stats=fix_stats)


def _swap_measures(folder):
    arrays = archive_arrays(folder)
    arrays["measures"][[0, -1]] = arrays["measures"][[-1, 0]]
    write_archive(folder, arrays)


def _npy_header(shape) -> bytes:
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": shape})
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:  # the huge header first: it is refused before any other member is read
        zf.writestr("objective.npy", header.getvalue() + b"\0" * 64)
        for name in ("cell", "states", "measures"):
            zf.writestr(f"{name}.npy", b"")
    return buf.getvalue()


def _bomb() -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, cell=np.zeros(80_000_000, dtype=np.int8))
    return buf.getvalue()


def _other_map(folder):
    other = folder.parent / "other"
    return other if other.exists() else make_map(other, seed=9)


FORGERIES = {
    # name: (forge the map folder, words of the refusal)
    "archive objective 1e300": (lambda f: (f / "archive.npz").write_bytes(_npz_bytes(
        {**archive_arrays(f), "objective": np.r_[1e300, archive_arrays(f)["objective"][1:]]})),
        "does not match its checkpoint"),
    "archive objective 1e300, rehashed": (lambda f: _objective_1e300(f, False), "impossible state: the archive holds"),
    "measures swapped, rehashed": (_swap_measures, "do not fall in its cell"),
    "another map's archive linked in": (lambda f: ((f / "archive.npz").unlink(), (f / "archive.npz").symlink_to(
        _other_map(f) / "archive.npz")), "symbolic link inside the record"),
    "another map's archive copied in": (lambda f: shutil.copy(_other_map(f) / "archive.npz", f / "archive.npz"),
                                        "does not match its checkpoint"),
    "another map's checkpoint and archive": (lambda f: [shutil.copy(_other_map(f) / n, f / n) for n in (
        "archive.npz", "checkpoint.json")], "belongs to another map"),
    "manifest quality_params": (lambda f: edit_manifest(f, lambda d: d["config"]["quality_params"].update(
        target_mm=5000.0)), "was changed after the map was created"),
    "manifest batch_size": (lambda f: edit_manifest(f, lambda d: d["config"].update(batch_size=7)), "was changed"),
    "manifest seed": (lambda f: edit_manifest(f, lambda d: d.update(seed=99)), "was changed"),
    "manifest ranges": (lambda f: edit_manifest(f, lambda d: d["descriptor"]["ranges"][0].__setitem__(1, 90.0)),
                        "was changed"),
    "manifest seed, rehashed": (lambda f: edit_manifest(f, lambda d: d.update(seed=99), rehash=True),
                                "belongs to another map"),
    "manifest without descriptor, rehashed": (lambda f: edit_manifest(f, lambda d: d.pop("descriptor"), rehash=True),
                                              "descriptor must give"),
    "manifest 100,000 deep": (lambda f: (f / "manifest.json").write_text("[" * 100_000), "nested deeper than 32"),
    "manifest 50 MB": (lambda f: (f / "manifest.json").write_bytes(b" " * 50_000_000), "too large"),
    "manifest a FIFO": (lambda f: ((f / "manifest.json").unlink(), os.mkfifo(f / "manifest.json")), "FIFO"),
    "checkpoint evaluations": (lambda f: write_checkpoint(f, {**checkpoint(f), "evaluations": 300}, resign=False),
                               "was changed after it was written"),
    "checkpoint evaluations, rehashed": (lambda f: write_checkpoint(f, {**checkpoint(f), "evaluations": 300}),
                                         "impossible state"),
    "checkpoint rng, unsigned": (lambda f: write_checkpoint(f, {**checkpoint(f), "rng_states": {}}, resign=False),
                                 "was changed after it was written"),
    "checkpoint rng junk, rehashed": (lambda f: write_checkpoint(f, {**checkpoint(f), "rng_states": {"x": 1}}),
                                      "rng_states must give"),
    "checkpoint a FIFO": (lambda f: ((f / "checkpoint.json").unlink(), os.mkfifo(f / "checkpoint.json")), "FIFO"),
    "archive a FIFO": (lambda f: ((f / "archive.npz").unlink(), os.mkfifo(f / "archive.npz")), "FIFO"),
    "archive header of 2e9 elites, rehashed": (lambda f: write_archive(f, data=_npy_header((2_000_000_000,))),
                                               "declares"),
    "archive zip bomb, rehashed": (lambda f: write_archive(f, data=_bomb()), "unpacks to 80,000,"),
}


@pytest.mark.parametrize("name", list(FORGERIES))
def test_a_forged_map_is_refused_by_show_adapt_and_resume(m, name):
    forge, words = FORGERIES[name]
    forge(m)
    for use in (read_illumination, summarize_illumination, load_map, lambda f: IlluminationRun.open(f)):
        with pytest.raises(RunRecordError, match=words) as info:
            use(m)
        assert "\n" not in str(info.value)


def test_a_forgery_with_every_hash_and_statistic_recomputed_is_caught_by_re_scoring(m):
    """The unkeyed hashes stop no one who recomputes them; re-scoring the elites on the map's robot does."""
    _objective_1e300(m, fix_stats=True)
    assert read_illumination(m)["best"] == 1e300  # consistent as a record: read as it is
    for use in (summarize_illumination, load_map, lambda f: IlluminationRun.open(f)):  # show, adapt, resume
        with pytest.raises(RunRecordError, match="do not match its gait"):
            use(m)


def test_an_edited_status_in_the_manifest_changes_nothing(m):
    edit_manifest(m, lambda d: d.update(status="finished", evaluations=10_000))
    record = read_illumination(m)
    assert record["status"] == "finished" and record["evaluations"] == 200  # from the checkpoint
    edit_manifest(m, lambda d: d.update(status="running"))
    assert read_illumination(m)["evaluations"] == 200


# ------------------------------------------------------------------ one writer (finding 6)


def test_a_second_illuminate_into_a_map_being_written_is_refused(tmp_path, capsys):
    out = tmp_path / "map"
    first = subprocess.Popen([sys.executable, "-m", "hexlab", "illuminate", "--evaluations", "100000000",
                              "--batch-size", "20", "--checkpoint-every", "1", "--seed", "3", "--quiet",
                              "--out", str(out)], stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / "checkpoint.json").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        for args in (["--resume", str(out)], ["--out", str(out), "--force"]):  # the second writer, in this process
            assert main(["illuminate", *args, "--quiet"]) == 2
            assert f"being written by process {first.pid}" in capsys.readouterr().err
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)
    record = read_illumination(out)
    assert record["status"] == "interrupted" and record["seed"] == 3  # the first writer's map, whole


# ------------------------------------------------------------------ the map's robot (finding 9)


def test_adapt_uses_the_maps_robot_and_refuses_another(tmp_path, capsys):
    from hexlab.adapt import AdaptConfig, adapt_steps
    from hexlab.damage import damaged
    from hexlab.robot import load_robot

    big = tmp_path / "big.toml"
    big.write_text(ROBOT.read_text().replace("femur_mm = 57.0", "femur_mm = 80.0").replace('name = "ch3r"',
                                                                                           'name = "big"'))
    out = make_map(tmp_path / "m", evaluations=150, robot_file=big)
    big.unlink()  # the map holds its robot's geometry: the file is not needed
    code = main(["adapt", str(out), "--damage", "leg_removed:FR", "--max-trials", "2", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0
    big.write_text(ROBOT.read_text().replace("femur_mm = 57.0", "femur_mm = 80.0").replace('name = "ch3r"',
                                                                                           'name = "big"'))
    record, elites, _ = load_map(out)
    want = next(adapt_steps(elites, record["descriptor"]["ranges"], damaged(load_robot(big), "leg_removed:FR"),
                            record["config"]["quality"], record["config"]["quality_params"],
                            AdaptConfig(max_trials=2)))
    assert report["trials"][0]["observed"] == pytest.approx(want.observed, rel=1e-12)
    code = main(["adapt", str(out), "--damage", "leg_removed:FR", "--robot", str(ROBOT)])
    err = capsys.readouterr().err
    assert code == 2 and "is not the robot" in err and "leave --robot out" in err
    assert main(["adapt", str(out), "--damage", "leg_removed:FR", "--robot", str(big), "--max-trials", "1"]) == 0


# ------------------------------------------------------------------ killed before the first checkpoint


def test_a_map_killed_before_its_first_checkpoint_restarts_from_its_seed(tmp_path, built, capsys):
    out = tmp_path / "m"
    IlluminationRun.create(out, IlluminationConfig(evaluations=200, batch_size=50), seed=2, checkpoint_every=1,
                           command=["test"])._release()  # the manifest is written, then the process died
    assert read_illumination(out)["status"] == "created"
    code = main(["illuminate", "--out", str(out), "--quiet"])
    assert code == 2 and "illuminate --resume" in capsys.readouterr().err  # the command that continues it is named
    assert main(["illuminate", "--resume", str(out), "--quiet"]) == 0
    assert (out / "archive.npz").read_bytes() == (built / "archive.npz").read_bytes()
    with pytest.raises(RunRecordError, match="nothing saved yet"):
        read_elites(_unsaved(tmp_path / "u"))


def _unsaved(out: Path) -> Path:
    IlluminationRun.create(out, IlluminationConfig(evaluations=200, batch_size=50), seed=2, command=["t"])._release()
    return out


def test_cli_show_of_a_forged_map_is_one_line(m, capsys):
    _swap_measures(m)
    assert main(["show", str(m)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "archive.npz" in err and "Traceback" not in err


def test_hexlab_errors_stay_one_family():
    assert issubclass(RunRecordError, HexlabError)
