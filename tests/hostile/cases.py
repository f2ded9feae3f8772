"""The hostile corpus's command lines and folders: each a way a user or an attacker broke a command.

The corpus' files (``gait_*``, ``robot_*``) are written by ``generate.py``; these cases
are made by code because they are folders, links, FIFOs, devices or arguments too big
to commit. ``CASES`` maps a name to a :class:`Case`: ``make(tmp)`` builds what the case
needs under the folder ``tmp`` and returns the ``hexlab`` command line; ``expect`` is
the words of its one-line error (exit 2), or ``"ok"``. Every case also checks that the
user's file ``tmp/notes.txt`` (which hostile records point at) is unchanged and that no
traceback is printed. ``finding`` is the item of issue 28 the case reproduces (0: one of
its "tracebacks and unclear messages").

tests/test_hostile.py runs them all, in this process (quick: no interpreter start-up).
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

HERE = Path(__file__).parent
NOTES = "notes.txt"
NOTES_TEXT = "my notes: keep them\n"


@dataclass(frozen=True)
class Case:
    finding: int
    make: Callable[[Path], list[str]]
    expect: str


def _gait_json(tmp: Path, name: str) -> Path:
    doc = json.loads((HERE / "gait_ok.json").read_text())
    text = json.dumps(doc).replace('"name": "t"', f'"name": "{name}"')  # a raw JSON escape, as a file holds it
    path = tmp / "gait.json"
    path.write_text(text)
    return path


def _fifo(tmp: Path, name: str) -> Path:
    path = tmp / name
    os.mkfifo(path)
    return path


def _study(tmp: Path, built: Path, edit: Callable[[Path], None]) -> list[str]:
    out = tmp / "study"
    shutil.copytree(built, out)
    edit(out)
    return ["report", str(out), "--out", str(tmp / "r.html")]


def _run(tmp: Path, name: str = "run", generations: int = 2, saved: bool = True) -> Path:
    """A small finished run (or one killed before its first checkpoint: ``saved=False``)."""
    from hexlab.evolution import GAConfig
    from hexlab.runs import Run

    return _finish(Run.create(tmp / name, config=GAConfig(population_size=8, generations=generations), seed=1,
                              checkpoint_every=1, command=["test"]), saved)


def _finish(record, saved: bool) -> Path:
    if saved:
        record.execute()
    else:
        record._release()  # the manifest is written, then the process died
    return record.run_dir


def _embedded_run(tmp: Path) -> Path:
    """A run of a robot given as an object: the run keeps its copy in robot.toml."""
    import dataclasses

    import hexlab
    from hexlab.evolution import GAConfig
    from hexlab.runs import Run

    robot = dataclasses.replace(hexlab.default_robot(), femur_mm=60.0)
    return _finish(Run.create(tmp / "run", robot=robot, config=GAConfig(population_size=8, generations=2), seed=1,
                              checkpoint_every=1, command=["test"]), True)


def _replace(path: Path, make) -> Path:
    """``path`` removed and made again by ``make(path)`` (a link, a FIFO)."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)
    make(path)
    return path


def _to_notes(tmp: Path):
    return lambda path: path.symlink_to(tmp / NOTES)


def _edit_manifest(run: Path, change) -> Path:
    from hexlab.runs import run_sha256

    return _rehashed(run, change, "run_sha256", run_sha256)


def _rehashed(folder: Path, change, key: str, digest) -> Path:
    """The record's manifest edited by ``change`` and its content hash recomputed (a careful forger)."""
    doc = json.loads((folder / "manifest.json").read_text())
    change(doc)
    doc[key] = digest(doc)
    (folder / "manifest.json").write_text(json.dumps(doc))
    return folder


def _map(tmp: Path, name: str = "map", saved: bool = True) -> Path:
    """A small map (or one killed before its first checkpoint: ``saved=False``)."""
    from hexlab.illumination import IlluminationConfig
    from hexlab.illumination_record import IlluminationRun

    return _finish(IlluminationRun.create(tmp / name, IlluminationConfig(evaluations=40, batch_size=20), seed=1,
                                          checkpoint_every=1, command=["test"]), saved)


def _edit_map_manifest(out: Path, change) -> Path:
    from hexlab.illumination_record import map_sha256

    return _rehashed(out, change, "map_sha256", map_sha256)


def _other_robot(tmp: Path) -> Path:
    path = tmp / "big.toml"
    path.write_text((HERE.parent.parent / "data" / "robots" / "ch3r.toml").read_text().replace(
        "femur_mm = 57.0", "femur_mm = 80.0"))
    return path


def _linked_best(tmp: Path) -> Path:
    other = _run(tmp, "other")
    run = _run(tmp)
    _replace(run / "best", lambda p: p.symlink_to(other / "best"))
    return run


DEEP = "[" * 60_000
LONG = "1" * 5_000
SEED_45 = "1" + "0" * 45

CASES: dict[str, Case] = {
    # arguments: bounds on seeds, depths and lengths
    "evolve --seed 1e45": Case(12, lambda t: ["evolve", "--seed", SEED_45, "--out", str(t / "r")], "--seed"),
    "illuminate --seed 1e45": Case(12, lambda t: ["illuminate", "--seed", SEED_45, "--out", str(t / "m")], "--seed"),
    "sweep --seeds 1e45": Case(12, lambda t: ["sweep", "--seeds", SEED_45, "--out", str(t / "s")],
                               "a seed is at most 2**128 - 1"),
    "sweep --seeds 0-100000000": Case(0, lambda t: ["sweep", "--seeds", "0-100000000", "--out", str(t / "s")],
                                      "at most 10,000 seeds"),
    "evolve --param nested 60,000 deep": Case(0, lambda t: ["evolve", "--param", f"target_mm={DEEP}", "--out",
                                                            str(t / "r")], "--param: target_mm: a value is at most"),
    "evolve --param 5,000 digits": Case(0, lambda t: ["evolve", "--param", f"target_mm={LONG}", "--out",
                                                      str(t / "r")], "at most 1,000 characters"),
    "evolve --param 30 digits": Case(0, lambda t: ["evolve", "--param", "target_mm=" + "9" * 30, "--out",
                                                   str(t / "r")], "integer with 30 digits"),
    "evolve --param NaN": Case(0, lambda t: ["evolve", "--param", "target_mm=NaN", "--out", str(t / "r")],
                               "NaN is not a JSON number"),
    "score --param 40 deep": Case(0, lambda t: ["score", "preset:tripod", "--param", "target_mm=" + "[" * 40
                                                + "]" * 40], "nested deeper than 32"),
    "score --param cycles=1e9": Case(0, lambda t: ["score", "preset:tripod", "--strategy", "paper", "--param",
                                                    "cycles=1000000000"], "'cycles' must be at most 10,000"),
    "score --param a number too large for a float": Case(0, lambda t: ["score", "preset:tripod", "--strategy",
                                                                       "paper", "--param", "efficiency_base=" + "9" * 20],
                                                         "ok"),
    "sweep --set nested 60,000 deep": Case(0, lambda t: ["sweep", "--set", f"population_size={DEEP}", "--out",
                                                         str(t / "s")], "--set population_size"),
    "sweep --set 5,000 digits": Case(0, lambda t: ["sweep", "--set", f"population_size={LONG}", "--out",
                                                   str(t / "s")], "at most 1,000 characters"),
    "evolve --generations 5,000 digits": Case(0, lambda t: ["evolve", "--generations", LONG, "--out", str(t / "r")],
                                              "--generations: expected a non-negative integer of at most 18"),
    "evolve --crossover-rate nan": Case(0, lambda t: ["evolve", "--crossover-rate", "nan", "--out", str(t / "r")],
                                        "--crossover-rate: expected a finite number"),
    "lessons --timeout nan": Case(0, lambda t: ["lessons", "--timeout", "nan", "--html", str(t / "h")],
                                  "--timeout: expected a finite number"),
    "lessons --timeout 0": Case(0, lambda t: ["lessons", "--timeout", "0", "--html", str(t / "h")],
                                "--timeout: expected a number > 0"),
    "adapt --kappa inf": Case(0, lambda t: ["adapt", str(t), "--damage", "leg_removed:FR", "--kappa", "inf"],
                              "--kappa: expected a finite number"),
    "evolve --out ''": Case(0, lambda t: ["evolve", "--generations", "1", "--out", ""], "--out: expected a file"),
    "sweep --out ''": Case(0, lambda t: ["sweep", "--out", ""], "--out: expected a file"),
    "design --out ''": Case(0, lambda t: ["design", "--out", ""], "--out: expected a file"),
    "illuminate --resume ignores --seed": Case(0, lambda t: ["illuminate", "--resume", str(t / "m"), "--seed", "3"],
                                               "--seed cannot change it"),
    "illuminate --resume ignores --batch-size": Case(
        0, lambda t: ["illuminate", "--resume", str(t / "m"), "--batch-size", "7"], "--batch-size cannot change it"),
    # hostile run folders (findings 1-3, 14, 15): nothing outside the record is written, nothing hangs
    "resume: .lock a link to the user's notes": Case(1, lambda t: ["resume", str(_replace(
        _run(t) / ".lock", _to_notes(t)).parent), "--generations", "4"], ".lock is a symbolic link"),
    "sweep: study .lock a link to the user's notes": Case(1, lambda t: ["sweep", "--strategies", "paper", "--seeds",
                                                                        "1", "--generations", "1", "--quiet", "--out", str(
        _replace(_folder(t, "study") / ".lock", _to_notes(t)).parent)], ".lock is a symbolic link"),
    "evolve --force: .lock a FIFO": Case(0, lambda t: ["evolve", "--generations", "1", "--force", "--out", str(
        _replace(_run(t) / ".lock", os.mkfifo).parent)], "named pipe (FIFO), not a regular file"),
    "resume before a checkpoint: log a link to the notes": Case(2, lambda t: ["resume", str(_replace(
        _run(t, saved=False) / "generations.jsonl", _to_notes(t)).parent)], "symbolic link inside the record"),
    "resume: best/ a link to another run's": Case(3, lambda t: ["resume", str(_linked_best(t)), "--generations",
                                                                "100", "--quiet"],
                                                  "best is a symbolic link inside the record"),
    "evolve --force: best/ a link to another run's": Case(3, lambda t: ["evolve", "--generations", "1", "--force",
                                                                        "--out", str(_linked_best(t))],
                                                          "best is a symbolic link inside the record"),
    "resume: the run's robot copy a link to the notes": Case(0, lambda t: ["resume", str(_replace(
        _embedded_run(t) / "robot.toml", _to_notes(t)).parent), "--generations", "4"],
                                                             "robot.toml is a symbolic link inside the record"),
    "show: log a FIFO": Case(14, lambda t: ["show", str(_replace(_run(t) / "generations.jsonl", os.mkfifo).parent)],
                             "named pipe (FIFO)"),
    "resume: log a FIFO": Case(14, lambda t: ["resume", str(_replace(_run(t) / "generations.jsonl",
                                                                     os.mkfifo).parent)], "named pipe (FIFO)"),
    "show: checkpoint a FIFO": Case(14, lambda t: ["show", str(_replace(_run(t) / "checkpoint.json",
                                                                        os.mkfifo).parent)], "named pipe (FIFO)"),
    "show: manifest a FIFO": Case(14, lambda t: ["show", str(_replace(_run(t) / "manifest.json", os.mkfifo).parent)],
                                  "named pipe (FIFO)"),
    "show: manifest a link to /dev/zero": Case(15, lambda t: ["show", str(_replace(
        _run(t) / "manifest.json", lambda p: p.symlink_to("/dev/zero")).parent)], "symbolic link inside the record"),
    "show: a manifest 100,000 deep": Case(0, lambda t: ["show", str(_replace(
        _run(t) / "manifest.json", lambda p: p.write_text("[" * 100_000)).parent)], "nested deeper than 32"),
    "show: a 50 MB manifest": Case(15, lambda t: ["show", str(_replace(
        _run(t) / "manifest.json", lambda p: p.write_bytes(b" " * 50_000_000)).parent)], "too large"),
    "resume: junk sessions": Case(0, lambda t: ["resume", str(_edit_manifest(_run(t), lambda d: d.update(
        sessions="x")))], "sessions must be a list"),
    # hostile maps (findings 6-9, 14, 15; tests/test_map_records.py has the forgeries one by one)
    "illuminate --resume: archive a FIFO": Case(14, lambda t: ["illuminate", "--resume", str(_replace(
        _map(t) / "archive.npz", os.mkfifo).parent), "--quiet"], "named pipe (FIFO)"),
    "show: map checkpoint a FIFO": Case(14, lambda t: ["show", str(_replace(_map(t) / "checkpoint.json",
                                                                            os.mkfifo).parent)], "FIFO"),
    "show: map archive a link to /dev/zero": Case(15, lambda t: ["show", str(_replace(
        _map(t) / "archive.npz", lambda p: p.symlink_to("/dev/zero")).parent)], "symbolic link inside the record"),
    "adapt: map manifest without its descriptor": Case(8, lambda t: ["adapt", str(_edit_map_manifest(
        _map(t), lambda d: d.pop("descriptor"))), "--damage", "leg_removed:FR"], "descriptor must give"),
    "adapt: map manifest deleted": Case(8, lambda t: ["adapt", str(_replace(_map(t) / "manifest.json", lambda p: None)
                                                                .parent), "--damage", "leg_removed:FR"],
                                     "illumination manifest not found"),
    "adapt --robot not the map's": Case(9, lambda t: ["adapt", str(_map(t)), "--damage", "leg_removed:FR",
                                                      "--robot", str(_other_robot(t))], "is not the robot"),
    "illuminate --out a map killed before its first save": Case(0, lambda t: ["illuminate", "--out", str(
        _map(t, saved=False)), "--quiet"], "with nothing saved yet; continue it with `hexlab illuminate --resume"),
    # names: lone surrogates (finding 0: broke simulate, score and the Gait page)
    "simulate a gait named \\ud800": Case(0, lambda t: ["simulate", str(_gait_json(t, "\\ud800"))],
                                          "lone surrogate"),
    "score a gait named \\udfff": Case(0, lambda t: ["score", str(_gait_json(t, "a\\udfffb"))], "lone surrogate"),
    # --out targets that are not regular files (finding 4: as root the device node was replaced)
    "export --out a FIFO": Case(4, lambda t: ["export", "ssc32", "preset:tripod", "--out", str(_fifo(t, "o"))],
                                "named pipe (FIFO), not a regular file"),
    "export --out a link to /dev/full": Case(4, lambda t: ["export", "ssc32", "preset:tripod", "--out",
                                                           str(_link(t, "o.txt", "/dev/full"))],
                                             "character device, not a regular file"),
    "design --out a link to /dev/full": Case(4, lambda t: ["design", "--out", str(_link(t, "g.csv", "/dev/full"))],
                                             "character device, not a regular file"),
    "design --out a folder": Case(4, lambda t: ["design", "--out", str(_folder(t, "g.csv"))], "is a folder"),
}


def _link(tmp: Path, name: str, target: str) -> Path:
    path = tmp / name
    path.symlink_to(target)
    return path


def _folder(tmp: Path, name: str) -> Path:
    path = tmp / name
    path.mkdir()
    return path
