"""Gait look-up tables (the GA's chromosome) and their CSV/JSON files.

A gait is an ``(18, 9)`` table of integer servo states: rows are servos in
leg-major order (FR pelvis, FR hip, FR knee, MR pelvis, ..., RL knee), columns
the 9 static positions of one cycle. With the default robot a state ``s`` is the
angle ``4.5 deg * (s - 10)``, so every entry and every servo increment lies on
the 4.5 deg grid. One cycle runs positions 1..9 and back to 1.

Files a person can read and edit:

* CSV: 18 rows of 9 integers; an optional header row (``servo,p1..p9``) and an
  optional first column of row labels (``FR_pelvis``...); ``#`` comments allowed.
* JSON: ``{"format": "hexlab-gait", "version": 1, "name": ..., "states": [[...9], x18]}``.

Loading validates the whole table before returning: a bad file raises
:class:`~hexlab.errors.GaitFileError` naming what is wrong, never a half-parsed gait.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hexlab.errors import GaitFileError, InvalidInputError
from hexlab.fileio import atomic_write_text, decode_text, printable, read_limited, strict_json
from hexlab.robot import JOINT_NAMES, LEG_NAMES, MIRROR_LEG, data_dir

N_SERVOS = 18
N_POSITIONS = 9
N_STATES = 20
ZERO_STATE = 10
SERVO_NAMES: tuple[str, ...] = tuple(f"{leg}_{joint}" for leg in LEG_NAMES for joint in JOINT_NAMES)
_FORMAT = "hexlab-gait"
_VERSION = 1
_MAX_BYTES = 1_000_000
#: Longest gait name kept (longer names are cut).
MAX_NAME = 120
_MAX_CELL = 32  # characters in one CSV cell


def check_states(states, *, name: str = "states", n_states: int = N_STATES) -> np.ndarray:
    """Validate a LUT or a batch of LUTs; return them as an int64 array.

    Args:
        states: ``(18, 9)`` or ``(B, 18, 9)`` integers in ``0..n_states-1``.

    Raises:
        InvalidInputError: wrong shape, non-integer or out-of-range entries.
    """
    arr = np.asarray(states)
    if arr.shape[-2:] != (N_SERVOS, N_POSITIONS) or arr.ndim not in (2, 3):
        raise InvalidInputError(f"{name} must have shape (18, 9) or (B, 18, 9), got {arr.shape}")
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            raise InvalidInputError(f"{name} must hold integers, got non-integer values")
    elif arr.dtype.kind not in "iu":
        raise InvalidInputError(f"{name} must hold integers, got dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    if arr.size and (arr.min() < 0 or arr.max() >= n_states):
        bad = arr[(arr < 0) | (arr >= n_states)].flat[0]
        raise InvalidInputError(f"{name} must be states in 0..{n_states - 1}, got {bad}")
    return arr


@dataclass(frozen=True, eq=False)
class Gait:
    """One gait LUT.

    Attributes:
        states: ``(18, 9)`` int64 servo states (read-only array).
        name: a label shown in plots and files.
    """

    states: np.ndarray
    name: str = field(default="")

    def __post_init__(self) -> None:
        arr = check_states(self.states)
        if arr.ndim != 2:
            raise InvalidInputError(f"Gait.states must have shape (18, 9), got {arr.shape}")
        arr = arr.copy()
        arr.setflags(write=False)
        object.__setattr__(self, "states", arr)
        if not isinstance(self.name, str):
            raise InvalidInputError(f"Gait.name must be a string, got {type(self.name).__name__}")
        # one printable line: safe in a CSV comment, a terminal (no escapes) and a page
        object.__setattr__(self, "name", printable(self.name, MAX_NAME))

    def __eq__(self, other) -> bool:
        return isinstance(other, Gait) and np.array_equal(self.states, other.states)

    def __hash__(self) -> int:
        return hash(self.states.tobytes())

    def angles_deg(self, step_deg: float = 4.5, zero_state: int = ZERO_STATE) -> np.ndarray:
        """``(18, 9)`` servo angles in degrees."""
        return step_deg * (self.states - zero_state).astype(np.float64)

    def mirrored(self, zero_state: int = ZERO_STATE) -> "Gait":
        """The gait mirrored across the forward axis: left and right legs swap, pelvis angles negate.

        Args:
            zero_state: the robot's 0 deg state (``Robot.zero_state``).

        Raises:
            InvalidInputError: a pelvis state has no mirror image on the state grid
                (with zero state 10, state 0 would need state 20).
        """
        legs = self.states.reshape(6, 3, N_POSITIONS)[list(MIRROR_LEG)].copy()
        legs[:, 0, :] = 2 * zero_state - legs[:, 0, :]
        if legs.min() < 0 or legs.max() >= N_STATES:
            raise InvalidInputError("gait cannot be mirrored: a pelvis state 0 has no mirror (20)")
        return Gait(legs.reshape(N_SERVOS, N_POSITIONS), name=f"{self.name} (mirrored)".strip())

    @classmethod
    def standing(cls) -> "Gait":
        """All servos at 0 deg in every position (the paper's Figure 1 pose)."""
        return cls(np.full((N_SERVOS, N_POSITIONS), ZERO_STATE), name="stand")

    @classmethod
    def random(cls, rng: np.random.Generator, name: str = "random") -> "Gait":
        """A uniformly random LUT drawn from ``rng``."""
        return cls(rng.integers(0, N_STATES, size=(N_SERVOS, N_POSITIONS)), name=name)


# ---------------------------------------------------------------------------- files


def gait_to_csv(gait: Gait) -> str:
    out = io.StringIO()
    out.write(f"# hexlab gait {gait.name}\n" if gait.name else "# hexlab gait\n")
    out.write("# state s = 4.5 deg * (s - 10); rows leg-major, columns static positions 1..9\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["servo", *[f"p{i}" for i in range(1, N_POSITIONS + 1)]])
    for label, row in zip(SERVO_NAMES, gait.states.tolist()):
        writer.writerow([label, *row])
    return out.getvalue()


def gait_to_json(gait: Gait) -> str:
    doc = {"format": _FORMAT, "version": 1, "name": gait.name, "servos": list(SERVO_NAMES)}
    rows = ",\n    ".join(json.dumps(r) for r in gait.states.tolist())
    head = json.dumps(doc, indent=2)[:-2]
    return f'{head},\n  "states": [\n    {rows}\n  ]\n}}\n'


def save_gait(gait: Gait, path: str | Path) -> Path:
    """Write ``gait`` to ``path`` (``.csv`` or ``.json``) atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return atomic_write_text(path, gait_to_csv(gait))
    if suffix == ".json":
        return atomic_write_text(path, gait_to_json(gait))
    raise InvalidInputError(f"gait file must end in .csv or .json, got {path.name!r}")


def _parse_cell(text: str, where: str) -> int:
    cell = text.strip()
    if len(cell) > _MAX_CELL:
        raise GaitFileError(f"{where}: a {len(cell)}-character cell is not a state")
    try:
        value = float(cell)
    except ValueError:
        raise GaitFileError(f"{where}: {printable(cell, 20)!r} is not an integer state") from None
    if not math.isfinite(value):
        raise GaitFileError(f"{where}: {cell!r} is not a finite number")
    if value != int(value):
        raise GaitFileError(f"{where}: {cell!r} is not an integer state")
    if not 0 <= value < N_STATES:
        raise GaitFileError(f"{where}: state {cell} is outside 0..{N_STATES - 1}")
    return int(value)


_LABELS = {name.lower(): i for i, name in enumerate(SERVO_NAMES)}
_POSITIONS = [f"p{j}" for j in range(1, N_POSITIONS + 1)]


def gait_from_csv(text: str, *, name: str = "", source: str = "gait") -> Gait:
    """Parse a CSV gait: 18 rows of 9 states, with an optional header and optional row labels.

    Labels are checked, not ignored: when rows carry labels (``FR_pelvis``, ...,
    case-insensitive) every row must, each of the 18 exactly once, and **rows are
    read by their label**, so a file sorted by label reads the same. A header must be
    ``servo,p1,...,p9`` (or ``p1,...,p9`` without labels); its columns are read by
    name as well. Any line ending and a BOM are accepted.
    """
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    text = "\n".join(line for line in lines if not line.lstrip().startswith("#"))  # comments before quoting
    try:
        rows = [r for r in csv.reader(io.StringIO(text)) if r]
    except csv.Error as err:
        raise GaitFileError(f"{source}: not a readable CSV file: {err}") from None
    rows = [[c.strip() for c in r] for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise GaitFileError(f"{source}: empty gait file (expected 18 rows of 9 states)")
    columns = list(range(N_POSITIONS))
    header = None
    if not _is_number(rows[0][-1]):
        header, rows = [c.lower() for c in rows[0]], rows[1:]
        cells = header[1:] if len(header) == N_POSITIONS + 1 else header
        if sorted(cells) != sorted(_POSITIONS) or (len(header) == N_POSITIONS + 1 and header[0] not in ("servo", "")):
            raise GaitFileError(f"{source}: header must be servo,p1,...,p9 (or p1,...,p9), "
                                f"got {printable(','.join(header), 80)!r}")
        columns = [cells.index(p) for p in _POSITIONS]
    if len(rows) != N_SERVOS:
        raise GaitFileError(f"{source}: expected 18 rows (servos), got {len(rows)}")
    labelled = [len(r) == N_POSITIONS + 1 and not _is_number(r[0]) for r in rows]
    if any(labelled) and not all(labelled):
        i = labelled.index(not labelled[0])
        raise GaitFileError(f"{source}: row {i + 1} {'has' if labelled[i] else 'lacks'} a servo label; "
                            f"label every row or none")
    if header is not None and len(header) == N_POSITIONS + 1 and not all(labelled):
        raise GaitFileError(f"{source}: the header has a servo column but the rows have no labels")
    order = list(range(N_SERVOS))
    if all(labelled):
        order = []
        for i, row in enumerate(rows):
            label = row[0].lower()
            if label not in _LABELS:
                raise GaitFileError(f"{source}: row {i + 1}: unknown servo {printable(row[0], 24)!r}; "
                                    f"expected {SERVO_NAMES[0]} ... {SERVO_NAMES[-1]}")
            if _LABELS[label] in order:
                raise GaitFileError(f"{source}: row {i + 1}: servo {SERVO_NAMES[_LABELS[label]]} appears twice")
            order.append(_LABELS[label])
        rows = [r[1:] for r in rows]
    table = [[0] * N_POSITIONS for _ in range(N_SERVOS)]
    for i, row in enumerate(rows):
        servo = order[i]
        if len(row) != N_POSITIONS:
            raise GaitFileError(f"{source}: row {i + 1} ({SERVO_NAMES[servo]}) has {len(row)} values, expected 9")
        for j, col in enumerate(columns):
            table[servo][j] = _parse_cell(row[col], f"{source}: row {i + 1} ({SERVO_NAMES[servo]}), column p{j + 1}")
    return _checked(np.array(table), name, source)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def gait_from_json(text: str, *, name: str = "", source: str = "gait") -> Gait:
    """Parse a JSON gait strictly: known keys only, no duplicates, ``version`` 1, ``servos`` checked.

    ``servos``, when present, must name the 18 servos once each; ``states`` rows are
    then read by those names (as CSV rows are read by their labels).
    """
    doc = strict_json(text, source, GaitFileError)
    if not isinstance(doc, dict):
        raise GaitFileError(f"{source}: expected a JSON object with a 'states' key, got {type(doc).__name__}")
    if doc.get("format", _FORMAT) != _FORMAT:
        raise GaitFileError(f"{source}: 'format' must be {_FORMAT!r}, got {printable(str(doc.get('format')), 40)!r}")
    unknown = sorted(set(doc) - {"format", "version", "name", "servos", "states"})
    if unknown:
        raise GaitFileError(f"{source}: unknown key {printable(unknown[0], 40)!r}; "
                            f"expected format, version, name, servos, states")
    version = doc.get("version", _VERSION)
    if isinstance(version, bool) or version != _VERSION:
        raise GaitFileError(f"{source}: gait version {printable(repr(version), 20)} is not one this hexlab reads "
                            f"({_VERSION})")
    if "states" not in doc:
        raise GaitFileError(f"{source}: missing key 'states' (18 lists of 9 states)")
    rows = doc["states"]
    if not isinstance(rows, list) or len(rows) != N_SERVOS:
        got = len(rows) if isinstance(rows, list) else type(rows).__name__
        raise GaitFileError(f"{source}: 'states' must be 18 lists (servos), got {got}")
    order = list(range(N_SERVOS))
    if "servos" in doc:
        servos = doc["servos"]
        if not isinstance(servos, list) or len(servos) != N_SERVOS or not all(isinstance(x, str) for x in servos) \
                or sorted(_LABELS.get(x.lower(), -1) for x in servos) != list(range(N_SERVOS)):
            raise GaitFileError(f"{source}: 'servos' must name the 18 servos once each "
                                f"({SERVO_NAMES[0]} ... {SERVO_NAMES[-1]})")
        order = [_LABELS[x.lower()] for x in servos]
    table = [[0] * N_POSITIONS for _ in range(N_SERVOS)]
    for i, row in enumerate(rows):
        servo = order[i]
        if not isinstance(row, list) or len(row) != N_POSITIONS:
            got = len(row) if isinstance(row, list) else type(row).__name__
            raise GaitFileError(f"{source}: states row {i + 1} ({SERVO_NAMES[servo]}) must list 9 states, got {got}")
        for j, v in enumerate(row):
            if isinstance(v, bool) or not isinstance(v, int):
                raise GaitFileError(f"{source}: states row {i + 1} ({SERVO_NAMES[servo]}), column p{j + 1}: "
                                    f"{printable(repr(v), 20)} is not an integer state")
            if not 0 <= v < N_STATES:
                raise GaitFileError(f"{source}: states row {i + 1} ({SERVO_NAMES[servo]}), column p{j + 1}: "
                                    f"state {v} is outside 0..{N_STATES - 1}")
            table[servo][j] = v
    label = doc.get("name", name)
    if not isinstance(label, str):
        raise GaitFileError(f"{source}: 'name' must be a string, got {type(label).__name__}")
    return _checked(np.array(table, dtype=np.int64), label or name, source)


def _checked(table: np.ndarray, name: str, source: str) -> Gait:
    bad = np.argwhere((table < 0) | (table >= N_STATES))
    if bad.size:
        i, j = bad[0]
        raise GaitFileError(
            f"{source}: row {i + 1} ({SERVO_NAMES[i]}), column p{j + 1}: state {table[i, j]} is outside 0..{N_STATES - 1}"
        )
    return Gait(table, name=name)


def parse_gait(data: bytes | str, *, fmt: str, name: str = "", source: str = "gait") -> Gait:
    """Parse gait file contents (``fmt`` is ``"csv"`` or ``"json"``), e.g. from an upload."""
    source = printable(source, 200)
    if len(data) > _MAX_BYTES:
        raise GaitFileError(f"{source}: file too large ({len(data):,} bytes; a gait is at most {_MAX_BYTES:,})")
    if isinstance(data, bytes):
        data = decode_text(data, source, GaitFileError)
    if not data.strip():
        raise GaitFileError(f"{source}: empty gait file")
    fmt = fmt.lower().lstrip(".")
    if fmt == "csv":
        return gait_from_csv(data, name=name, source=source)
    if fmt == "json":
        return gait_from_json(data, name=name, source=source)
    raise GaitFileError(f"{source}: unknown gait format {fmt!r}; expected csv or json")


def load_gait(path: str | Path) -> Gait:
    """Load a ``.csv`` or ``.json`` gait file, validated whole.

    Raises:
        GaitFileError: missing, unreadable, empty, binary, wrong shape, non-integer,
            out-of-range or wrong JSON schema; the message names the row and column.
    """
    path = Path(path)
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in ("csv", "json"):
        raise GaitFileError(f"gait file must end in .csv or .json, got {path.name!r}")
    data = read_limited(path, _MAX_BYTES, "gait file", GaitFileError)  # regular files only, size checked first
    return parse_gait(data, fmt=suffix, name=path.stem, source=str(path))


# ---------------------------------------------------------------------------- presets


def preset_names() -> list[str]:
    """Names of the preset gaits shipped in ``data/gaits/``."""
    return sorted(p.stem for p in (data_dir() / "gaits").glob("*.csv"))


def load_preset(name: str) -> Gait:
    """A preset gait by name (``tripod``, ``ripple``, ``wave``, ``stand``)."""
    names = preset_names()
    if name not in names:
        raise InvalidInputError(f"unknown preset gait {name!r}; choose one of {', '.join(names)}")
    return load_gait(data_dir() / "gaits" / f"{name}.csv")
