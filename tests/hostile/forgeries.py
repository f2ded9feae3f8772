"""The hostile corpus's forged records: studies and maps edited, swapped, rehashed or replaced.

Each entry of ``STUDY`` and ``MAP`` is ``(forge, words)``: ``forge(folder)`` edits a copy of a
good study or map folder as an attacker or a careless user would, and ``words`` are in the
one-line :class:`~hexlab.errors.RunRecordError` every reader must give (``report`` for a
study; ``show``, ``adapt`` and ``illuminate --resume`` for a map). A "rehashed" case
recomputes the hashes it touches, as a careful forger does. Run by
tests/test_study_checks.py and tests/test_map_records.py.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd

from hexlab.illumination_record import _npz_bytes as npz_bytes
from hexlab.illumination_record import map_sha256
from hexlab.records import signed_json
from hexlab.study import GENERATIONS_TABLE, RUNS_TABLE, STUDY_FILE


# ------------------------------------------------------------------ studies (finding 10)


def edit_table(path: Path, change) -> None:
    table = pd.read_parquet(path)
    table = change(table)
    table.to_parquet(path, index=False)


def _set_cell(column, value, row=0):
    def change(table):
        table.loc[row, column] = value
        return table
    return change


STUDY = {
    # name: (forge the study folder, words of the one-line refusal)
    "best fitness edited": (lambda s: edit_table(s / RUNS_TABLE, _set_cell("best_fitness", 99.0)),
                            "distance-seed001: best_fitness is 99.0 in the table"),
    "paper score edited": (lambda s: edit_table(s / RUNS_TABLE, _set_cell("score_paper", 61.06)),
                           "score_paper is 61.06 in the table"),
    "row dropped": (lambda s: edit_table(s / RUNS_TABLE, lambda t: t.drop(index=1)),
                    "no rows for distance-seed002"),
    "curve edited": (lambda s: edit_table(s / GENERATIONS_TABLE, _set_cell("best", 100.0, row=2)),
                     "generations.parquet does not match the run records"),
    "curve rows dropped": (lambda s: edit_table(s / GENERATIONS_TABLE, lambda t: t.iloc[:-1]), "rows"),
    "run folder deleted": (lambda s: shutil.rmtree(s / "runs" / "paper-seed002"),
                           "rows for paper-seed002, which has no record"),
    "run folders swapped": (lambda s: (os.rename(s / "runs" / "paper-seed001", s / "runs" / "x"),
                                       os.rename(s / "runs" / "paper-seed002", s / "runs" / "paper-seed001"),
                                       os.rename(s / "runs" / "x", s / "runs" / "paper-seed002")),
                            "holds a different run than the study's paper-seed001 (seed 2 != 1)"),
    "unknown strategy": (lambda s: _edit_json(s / STUDY_FILE, lambda d: d.update(strategies=["nosuch"])),
                         "unknown fitness strategy 'nosuch'"),
    "runs list edited": (lambda s: _edit_json(s / STUDY_FILE, lambda d: d["runs"].pop()), "its list of runs"),
    "junk sessions": (lambda s: _edit_json(s / STUDY_FILE, lambda d: d.update(sessions=[{"wall_time_s": "x"}])),
                      "sessions must be"),
    "seed out of range": (lambda s: _edit_json(s / STUDY_FILE, lambda d: d.update(seeds=[1, 2 ** 130])),
                          "seeds must be"),
    "junk table": (lambda s: (s / RUNS_TABLE).write_bytes(b"PAR1 junk"), "not a readable parquet table"),
    "truncated table": (lambda s: (s / GENERATIONS_TABLE).write_bytes((s / GENERATIONS_TABLE).read_bytes()[:300]),
                        "not a readable parquet table"),
    "truncated study.json": (lambda s: (s / STUDY_FILE).write_bytes((s / STUDY_FILE).read_bytes()[:40]),
                             "not valid JSON"),
    "table is a FIFO": (lambda s: ((s / RUNS_TABLE).unlink(), os.mkfifo(s / RUNS_TABLE)), "FIFO"),
    "table is a link": (lambda s: ((s / RUNS_TABLE).unlink(), (s / RUNS_TABLE).symlink_to("/dev/zero")),
                        "symbolic link inside the record"),
    "a column added": (lambda s: edit_table(s / RUNS_TABLE, lambda t: t.assign(verdict="paper wins")),
                       "column 'verdict' is not a column the records give"),
}


def _edit_json(path: Path, change) -> None:
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))


# ------------------------------------------------------------------ maps (findings 8, 14, 15)


def make_map(out: Path, evaluations: int = 200, **kw) -> Path:
    from hexlab.illumination import IlluminationConfig
    from hexlab.illumination_record import IlluminationRun

    IlluminationRun.create(out, IlluminationConfig(evaluations=evaluations, batch_size=50), seed=kw.pop("seed", 2),
                           checkpoint_every=1, command=["test"], **kw).execute()
    return out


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
    data = data if data is not None else npz_bytes(arrays)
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


MAP = {
    # name: (forge the map folder, words of the refusal)
    "archive objective 1e300": (lambda f: (f / "archive.npz").write_bytes(npz_bytes(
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


# ------------------------------------------------------------------ one value replaced (the fuzz tests)


#: What a forger or a careless edit puts in place of a record's value.
JUNK_VALUES = [None, "x", -1, 0, 1e300, [], {}, True, 2 ** 70, [[[[1]]]], {"a": None}, 1.5, "\u202e", "nosuch",
               ["x", [1]]]


def paths(doc, prefix=()):
    """Every path (dict keys, the first 3 indices of lists) to a value inside a JSON document."""
    if prefix:
        yield prefix
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from paths(value, prefix + (key,))
    elif isinstance(doc, list):
        for i, value in enumerate(doc[:3]):
            yield from paths(value, prefix + (i,))


def forge_value(doc, pick: int, value, delete: bool, keep=("sha256", "run_sha256", "map_sha256")) -> None:
    """Replace the ``pick``-th value of ``doc`` (modulo their number) by ``value``, or delete its key."""
    found = [p for p in paths(doc) if p[0] not in keep]
    path = found[pick % len(found)]
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    if delete and isinstance(parent, dict):
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
