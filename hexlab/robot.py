r"""Robot geometry: a frozen, validated description loaded from ``data/robots/*.toml``.

::

    Top view (body frame, z out of the page)       Side view of one leg (its vertical plane)

                 +y  (straight ahead)                          knee
          FL  \   |   /  FR     mount -30 deg                  o
          +30  \  |  /                              femur  /     \\  tibia
                \ | /                                     /       \\
     ML ---------(O)--------- MR  -> +x (right)   pelvis o--o hip   \\
     +90        /   \\         -90                  (rim)  coxa       \\
               /     \\                                                 * foot
          RL  /       \\  RR
         +150           -150

Leg order everywhere in hexlab: 0 front-right (FR), 1 middle-right (MR), 2 rear-right
(RR), 3 front-left (FL), 4 middle-left (ML), 5 rear-left (RL). Mirror pairs are
``(i, i + 3)``. Mounting angles are measured from straight ahead, counter-clockwise
(to the robot's left) positive; the paper's ``delta`` in eq. 1 is the polar angle
``90 deg + mount`` measured from ``+x``.

Servo angles are ``step_deg * (state - zero_state)``: positive pelvis turns the leg
counter-clockwise seen from above (it adds to the mounting angle, eq. 2); positive
hip raises the femur; positive knee raises the tibia relative to the femur.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path

import numpy as np

from hexlab.errors import RobotFileError
from hexlab.trig import sin_cos_array

LEG_NAMES: tuple[str, ...] = ("FR", "MR", "RR", "FL", "ML", "RL")
JOINT_NAMES: tuple[str, ...] = ("pelvis", "hip", "knee")
#: Index of each leg's mirror image across the forward axis.
MIRROR_LEG: tuple[int, ...] = (3, 4, 5, 0, 1, 2)

_SCHEMA: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "body", "leg", "servo", "ssc32"),
    "body": ("radius_mm", "base_height_mm", "leg_mount_deg"),
    "leg": ("coxa_mm", "femur_mm", "tibia_mm"),
    "servo": ("step_deg", "states", "zero_state", "pelvis_zero_deg", "hip_zero_deg", "knee_zero_deg"),
    "ssc32": ("channels", "direction", "trim_us", "center_us", "us_per_deg"),
}
#: Keys that may be left out (the whole ``[ssc32]`` table is optional).
_OPTIONAL: dict[str, tuple[str, ...]] = {"": ("ssc32",)}


def data_dir() -> Path:
    """The folder holding ``robots/`` and ``gaits/``: packaged copy first, else the repo's."""
    packaged = Path(__file__).parent / "_data"
    return packaged if packaged.is_dir() else Path(__file__).resolve().parent.parent / "data"


@dataclass(frozen=True)
class Ssc32Config:
    """How the 18 servos hang on a Lynxmotion SSC-32 (the optional ``[ssc32]`` table).

    A servo at hexlab angle ``a`` (deg) gets the pulse
    ``center_us + trim_us[s] + direction[s] * us_per_deg * a`` (see :mod:`hexlab.ssc32`).

    ==========  =====  ==========================================================
    field       unit   meaning
    ==========  =====  ==========================================================
    channels    -      18 SSC-32 channels (0..31, distinct), servos leg-major
    direction   -      18 of +1/-1: +1 when a longer pulse increases the angle
    trim_us     us     18 per-servo offsets added to every pulse (|trim| <= 250)
    center_us   us     pulse at 0 deg before trim (SSC-32: 1500)
    us_per_deg  us/deg pulse change per degree (SSC-32 manual: ~1000 us per 90 deg)
    ==========  =====  ==========================================================
    """

    channels: tuple[int, ...]
    direction: tuple[int, ...]
    trim_us: tuple[float, ...]
    center_us: float = 1500.0
    us_per_deg: float = 2000.0 / 180.0

    def __post_init__(self) -> None:
        for field in ("channels", "direction", "trim_us"):
            value = getattr(self, field)
            if not isinstance(value, (tuple, list)) or len(value) != 18:
                got = f"{len(value)} values" if isinstance(value, (tuple, list)) else type(value).__name__
                raise RobotFileError(f"ssc32.{field} must list 18 servos (leg-major: FR pelvis, hip, knee, ...), got {got}")
            object.__setattr__(self, field, tuple(value))
        for s, ch in enumerate(self.channels):
            if isinstance(ch, bool) or not isinstance(ch, int) or not 0 <= ch <= 31:
                raise RobotFileError(f"ssc32.channels[{s}] must be an integer channel 0..31, got {ch!r}")
        if len(set(self.channels)) != 18:
            dup = next(c for c in self.channels if self.channels.count(c) > 1)
            raise RobotFileError(f"ssc32.channels must be distinct, got channel {dup} twice")
        for s, d in enumerate(self.direction):
            if isinstance(d, bool) or d not in (1, -1):
                raise RobotFileError(f"ssc32.direction[{s}] must be 1 or -1, got {d!r}")
        trims = tuple(_number(t, f"ssc32.trim_us[{s}]") for s, t in enumerate(self.trim_us))
        for s, t in enumerate(trims):
            if abs(t) > 250.0:
                raise RobotFileError(f"ssc32.trim_us[{s}] must be within -250..250 us, got {t!r}")
        object.__setattr__(self, "trim_us", trims)
        center = _number(self.center_us, "ssc32.center_us")
        if not 500.0 <= center <= 2500.0:
            raise RobotFileError(f"ssc32.center_us must be in 500..2500 us, got {center!r}")
        scale = _number(self.us_per_deg, "ssc32.us_per_deg", positive=True)
        if scale > 25.0:
            raise RobotFileError(f"ssc32.us_per_deg must be in (0, 25] us/deg, got {scale!r}")
        object.__setattr__(self, "center_us", center)
        object.__setattr__(self, "us_per_deg", scale)

    def to_dict(self) -> dict:
        """The ``[ssc32]`` table as a dict."""
        return {"channels": list(self.channels), "direction": list(self.direction), "trim_us": list(self.trim_us),
                "center_us": self.center_us, "us_per_deg": self.us_per_deg}


@dataclass(frozen=True)
class Robot:
    """Geometry of a circular hexapod with three servos per leg.

    ===============  =====  ===================================================
    field            unit   meaning
    ===============  =====  ===================================================
    name             -      short identifier
    description      -      human-readable description
    radius_mm        mm     body centre to each pelvis servo axis
    base_height_mm   mm     eq. 12 BaseHeight (paper: 5.1 cm)
    leg_mount_deg    deg    6 mounting angles from straight ahead, CCW +
    coxa_mm          mm     pelvis stick length (pelvis axis to hip axis)
    femur_mm         mm     hip axis to knee axis
    tibia_mm         mm     knee axis to foot tip
    step_deg         deg    angle of one LUT state, also one servo increment
    states           1      number of LUT states per servo
    zero_state       1      the state whose angle is 0 deg
    pelvis_zero_deg  deg    pelvis stick direction at 0 deg, from radial, CCW +
    hip_zero_deg     deg    femur elevation at 0 deg, up +
    knee_zero_deg    deg    tibia angle relative to the femur at 0 deg, up +
    source           -      file it was loaded from ("" if built in code)
    ssc32            -      optional :class:`Ssc32Config` (servo controller wiring)
    ===============  =====  ===================================================
    """

    name: str
    description: str
    radius_mm: float
    base_height_mm: float
    leg_mount_deg: tuple[float, float, float, float, float, float]
    coxa_mm: float
    femur_mm: float
    tibia_mm: float
    step_deg: float
    states: int
    zero_state: int
    pelvis_zero_deg: float
    hip_zero_deg: float
    knee_zero_deg: float
    source: str = ""
    ssc32: Ssc32Config | None = None

    def __post_init__(self) -> None:
        _validate(self)

    @property
    def state_angles_deg(self) -> np.ndarray:
        """``(states,)`` servo angle of every LUT state, deg."""
        return self.step_deg * (np.arange(self.states) - self.zero_state)

    @property
    def mount_polar_rad(self) -> np.ndarray:
        """``(6,)`` the paper's delta: mounting angles as polar angles from ``+x``, rad."""
        return _polar_rad(self.leg_mount_deg)

    @property
    def kernel_params(self) -> np.ndarray:
        """``(25,)`` float64 geometry vector consumed by the compiled kernels (a new array each call).

        ``[radius, coxa, femur, tibia, pelvis0, hip0, knee0, delta_0..delta_5,
        pelvis_x_0..pelvis_x_5, pelvis_y_0..pelvis_y_5]``, lengths in mm, angles
        in rad. The pelvis joints (eq. 1, ``radius (cos delta, sin delta)``) are
        worked out here once, with the C library's ``cos`` and ``sin`` that the
        kernels call, so that a pose does not repeat 12 of its 48 sines and
        cosines and its numbers stay the same bit for bit. The vector is worked
        out once per geometry (:func:`_kernel_params`): working it out took a
        third of one static pose's time (docs/benchmarks.md, sixth round), and a
        walk asks for it twice.
        """
        geometry = np.array([self.radius_mm, self.coxa_mm, self.femur_mm, self.tibia_mm, self.pelvis_zero_deg,
                             self.hip_zero_deg, self.knee_zero_deg, *self.leg_mount_deg], dtype=np.float64)
        return _kernel_params(geometry.tobytes()).copy()

    def states_to_angles(self, states) -> np.ndarray:
        """Servo angles (deg) of integer LUT states, any shape."""
        return self.step_deg * (np.asarray(states, dtype=np.float64) - self.zero_state)

    def to_dict(self) -> dict:
        """The geometry tables of the TOML layout as a dict (for run manifests).

        The optional ``[ssc32]`` wiring is calibration, not geometry, and is left
        out (see ``robot.ssc32.to_dict()``), so re-trimming a servo does not make a
        run record's geometry differ.
        """
        return {
            "name": self.name,
            "description": self.description,
            "body": {
                "radius_mm": self.radius_mm,
                "base_height_mm": self.base_height_mm,
                "leg_mount_deg": list(self.leg_mount_deg),
            },
            "leg": {"coxa_mm": self.coxa_mm, "femur_mm": self.femur_mm, "tibia_mm": self.tibia_mm},
            "servo": {
                "step_deg": self.step_deg,
                "states": self.states,
                "zero_state": self.zero_state,
                "pelvis_zero_deg": self.pelvis_zero_deg,
                "hip_zero_deg": self.hip_zero_deg,
                "knee_zero_deg": self.knee_zero_deg,
            },
        }


def _polar_rad(mount_deg) -> np.ndarray:
    """Mounting angles from straight ahead (deg) as polar angles from ``+x`` (rad): :attr:`Robot.mount_polar_rad`."""
    return np.deg2rad(90.0 + np.asarray(mount_deg, dtype=float))


@lru_cache(maxsize=64)
def _kernel_params(geometry: bytes) -> np.ndarray:
    """:attr:`Robot.kernel_params` of ``geometry``: the bytes of 13 float64 (radius, coxa, femur, tibia mm;
    pelvis, hip, knee zero angles deg; 6 mounting angles deg), so that 0.0 and -0.0 are told apart.

    The robot's own fields stay as they are: nothing is kept on the instance.
    """
    g = np.frombuffer(geometry, dtype=np.float64)
    radius = float(g[0])
    delta = _polar_rad(g[7:13])
    sin_d, cos_d = sin_cos_array(delta)  # hexlab's own, the same bits on every machine
    pelvis_x, pelvis_y = radius * cos_d, radius * sin_d
    return np.concatenate([g[:4], np.deg2rad(g[4:7]), delta, pelvis_x, pelvis_y]).astype(np.float64)


def _number(value, field: str, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotFileError(f"{field} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise RobotFileError(f"{field} must be finite, got {value!r}")
    if positive and value <= 0:
        raise RobotFileError(f"{field} must be > 0, got {value!r}")
    return float(value)


#: Physical bounds of a robot's geometry (inclusive): a hexapod that fits on a table, not 1e300 mm.
BOUNDS: dict[str, tuple[float, float]] = {
    "radius_mm": (1.0, 2000.0), "base_height_mm": (0.0, 2000.0), "coxa_mm": (0.0, 2000.0),
    "femur_mm": (1.0, 2000.0), "tibia_mm": (1.0, 2000.0), "step_deg": (0.1, 45.0),
    "pelvis_zero_deg": (-180.0, 180.0), "hip_zero_deg": (-180.0, 180.0), "knee_zero_deg": (-180.0, 180.0),
    "leg_mount_deg": (-360.0, 360.0),
}
_MAX_FILE_BYTES = 64 * 1024
_MAX_TEXT = {"name": 64, "description": 300}


def _bounded(value, field: str) -> float:
    low, high = BOUNDS[field.split("[")[0]]
    number = _number(value, field)
    if not low <= number <= high:
        raise RobotFileError(f"{field} must be in {low:g}..{high:g}, got {number!r}")
    return number


def _validate(robot: Robot) -> None:
    for field in ("radius_mm", "base_height_mm", "coxa_mm", "femur_mm", "tibia_mm", "step_deg"):
        _number(getattr(robot, field), field, positive=True)
        _bounded(getattr(robot, field), field)
    for field in ("pelvis_zero_deg", "hip_zero_deg", "knee_zero_deg"):
        _bounded(getattr(robot, field), field)
    mounts = robot.leg_mount_deg
    if not isinstance(mounts, (tuple, list)) or len(mounts) != 6:
        got = len(mounts) if isinstance(mounts, (tuple, list)) else type(mounts).__name__
        raise RobotFileError(f"leg_mount_deg must list 6 legs (FR, MR, RR, FL, ML, RL), got {got}")
    for i, angle in enumerate(mounts):
        _bounded(angle, f"leg_mount_deg[{i}] ({LEG_NAMES[i]})")
    for field in ("states", "zero_state"):
        value = getattr(robot, field)
        if isinstance(value, bool) or not isinstance(value, int):
            raise RobotFileError(f"{field} must be an integer, got {value!r}")
    if not 2 <= robot.states <= 20:  # hexlab.gait's LUT holds states 0..19
        raise RobotFileError(f"states must be in 2..20 (the LUT holds states 0..19), got {robot.states}")
    if not 0 <= robot.zero_state < robot.states:
        raise RobotFileError(f"zero_state must be in 0..{robot.states - 1}, got {robot.zero_state}")
    if robot.ssc32 is not None and not isinstance(robot.ssc32, Ssc32Config):
        raise RobotFileError(f"ssc32 must be an Ssc32Config or None, got {type(robot.ssc32).__name__}")
    from hexlab.fileio import printable

    for field in ("name", "description"):
        value = getattr(robot, field)
        if not isinstance(value, str) or not value.strip():
            raise RobotFileError(f"{field} must be a non-empty string, got {value!r}")
        if len(value) > _MAX_TEXT[field] or printable(value, _MAX_TEXT[field]) != value:
            raise RobotFileError(f"{field} must be at most {_MAX_TEXT[field]} printable characters on one line, "
                                 f"got {printable(value, 40)!r}")


def _check_keys(table: dict, section: str, where: str) -> None:
    expected = _SCHEMA[section]
    optional = _OPTIONAL.get(section, ())
    label = f"[{section}]" if section else "the top level"
    unknown = sorted(set(table) - set(expected))
    if unknown:
        raise RobotFileError(f"{where}: unknown key {unknown[0]!r} in {label}; expected {', '.join(expected)}")
    missing = [k for k in expected if k not in table and k not in optional]
    if missing:
        raise RobotFileError(f"{where}: missing key {missing[0]!r} in {label}")
    for key in expected:
        if key in _SCHEMA and key in table and not isinstance(table[key], dict):
            raise RobotFileError(f"{where}: {key!r} must be a table [{key}]")


def robot_from_dict(data: dict, *, source: str = "") -> Robot:
    """Build a validated :class:`Robot` from the TOML layout (see data/robots/ch3r.toml)."""
    where = source or "robot"
    if not isinstance(data, dict):
        raise RobotFileError(f"{where}: expected a table, got {type(data).__name__}")
    _check_keys(data, "", where)
    for section in ("body", "leg", "servo"):
        _check_keys(data[section], section, where)
    body, leg, servo = data["body"], data["leg"], data["servo"]
    mounts = body["leg_mount_deg"]
    if "ssc32" in data:
        _check_keys(data["ssc32"], "ssc32", where)
    try:
        ssc32 = Ssc32Config(**data["ssc32"]) if "ssc32" in data else None
        return Robot(
            name=data["name"],
            description=data["description"],
            radius_mm=body["radius_mm"],
            base_height_mm=body["base_height_mm"],
            leg_mount_deg=tuple(mounts) if isinstance(mounts, list) else mounts,
            coxa_mm=leg["coxa_mm"],
            femur_mm=leg["femur_mm"],
            tibia_mm=leg["tibia_mm"],
            step_deg=servo["step_deg"],
            states=servo["states"],
            zero_state=servo["zero_state"],
            pelvis_zero_deg=servo["pelvis_zero_deg"],
            hip_zero_deg=servo["hip_zero_deg"],
            knee_zero_deg=servo["knee_zero_deg"],
            source=source,
            ssc32=ssc32,
        )
    except RobotFileError as err:
        raise RobotFileError(f"{where}: {err}") from None


def load_robot(path: str | Path) -> Robot:
    """Load and validate a robot geometry TOML file.

    Raises:
        RobotFileError: the file is missing, not TOML, or a field is missing,
            unknown or invalid; the message names the field.
    """
    from hexlab.fileio import read_limited

    path = Path(path)
    data = read_limited(path, _MAX_FILE_BYTES, "robot file", RobotFileError)  # regular files only, size first
    return parse_robot(data, source=str(path))


def parse_robot(data: bytes, *, source: str = "robot file") -> Robot:
    """A robot from the bytes of a TOML file (an upload, say), with :func:`load_robot`'s checks.

    At most 64 kB; UTF-8 with or without a BOM, any line ending.

    Raises:
        RobotFileError: too big, not UTF-8 TOML, nested too deeply, or a field missing, unknown
            or invalid; one line naming ``source``.
    """
    from hexlab.fileio import decode_text

    if len(data) > _MAX_FILE_BYTES:
        raise RobotFileError(f"{source}: a robot file is at most {_MAX_FILE_BYTES // 1024} kB, got {len(data):,} bytes")
    text = decode_text(data, source, RobotFileError)  # a BOM and any line ending are fine
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise RobotFileError(f"{source}: not valid TOML: {str(err).splitlines()[0]}") from None
    except RecursionError:
        raise RobotFileError(f"{source}: TOML nested too deeply") from None
    return robot_from_dict(table, source=source)


@cache
def default_robot() -> Robot:
    """The Lynxmotion CH3-R stand-in for the paper's BH3-R (data/robots/ch3r.toml)."""
    return load_robot(data_dir() / "robots" / "ch3r.toml")


def robot_to_toml(robot: Robot) -> str:
    """The robot as a TOML file in the layout of ``data/robots/ch3r.toml`` (read back by :func:`load_robot`).

    Writes the geometry tables and, if present, the ``[ssc32]`` wiring; comments
    give each field's unit.
    """
    import json

    def value(v) -> str:
        if isinstance(v, str):
            return json.dumps(v)  # a JSON string is a valid TOML basic string
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    doc = robot.to_dict()
    units = {"radius_mm": "mm", "base_height_mm": "mm", "leg_mount_deg": "deg, FR MR RR FL ML RL, CCW +",
             "coxa_mm": "mm", "femur_mm": "mm", "tibia_mm": "mm", "step_deg": "deg per state", "states": "1",
             "zero_state": "the 0 deg state", "pelvis_zero_deg": "deg", "hip_zero_deg": "deg", "knee_zero_deg": "deg"}
    lines = ["# hexlab robot geometry (mm, degrees); see docs/model.md", f"name = {value(doc['name'])}",
             f"description = {value(doc['description'])}"]
    tables = {k: doc[k] for k in ("body", "leg", "servo")}
    if robot.ssc32 is not None:
        tables["ssc32"] = robot.ssc32.to_dict()
    for table, fields in tables.items():
        lines += ["", f"[{table}]"]
        for key, v in fields.items():
            note = f"  # {units[key]}" if key in units else ""
            lines.append(f"{key} = {value(v)}{note}")
    return "\n".join(lines) + "\n"
