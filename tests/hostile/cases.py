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
