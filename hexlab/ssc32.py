"""Export a gait to a Lynxmotion SSC-32 servo controller, and read such exports back.

The SSC-32 takes ASCII *group moves*: one pulse width per channel and one time for
the whole move, ended by a carriage return (ASCII 13)::

    #8P1500 #9P1500 #10P1500 ... #18P1500 T500<CR>

All servos of a group start and stop together (SSC-32U user guide, "Multiple servo
command"). Pulses are 500..2500 us with 1500 us centred; the guide says "1000 us of
travel will result in around 90 deg of rotation", so hexlab uses
``2000 us / 180 deg = 11.11 us/deg`` by default (Lynxmotion's Phoenix hexapod code
uses 10.09 us/deg; set ``us_per_deg`` in the robot file for your servos). A servo at
hexlab angle ``a`` gets::

    pulse = center_us + trim_us[s] + direction[s] * us_per_deg * a      (rounded to 1 us)

with the channel map, directions and trims from the robot file's ``[ssc32]`` table
(:class:`hexlab.robot.Ssc32Config`). A pulse outside 500..2500 us is an error, not
silently clamped: a clamped servo would walk a different gait.

What is exported (``cycles`` closed cycles, like :func:`hexlab.simulate`):

* ``per="position"`` (default, the issue's format): one group move per static
  position -- neutral (every servo at 0 deg, the lead-in's start), position 1,
  then ``cycles`` times positions 2..9 and back to 1: ``2 + 9 * cycles`` commands.
* ``per="increment"``: one group move per servo increment, exactly the sequence the
  kinematic model walks (``simulate(...).trajectory.states``). Use this to reproduce
  the model on the robot: a group move interpolates all servos so they arrive
  together, while the model moves every servo one 4.5 deg state per increment, so
  servos with a short way to go arrive early. The two paths differ in between.

Files hold one command per line, each ended by ``"\\r\\n"``: the CR ends the command
and the SSC-32 ignores the line feed ("spaces, tabs, and line feeds are ignored"),
which keeps the file readable.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.fileio import atomic_write_text
from hexlab.gait import SERVO_NAMES, Gait, check_states

PULSE_MIN_US = 500
PULSE_MAX_US = 2500
TIME_MAX_MS = 65535
TERMINATOR = "\r"
EXPORT_MODES: tuple[str, ...] = ("position", "increment")

_MOVE = re.compile(r"#\s*(\d+)\s*P\s*(\d+)(?:\s*S\s*\d+)?", re.IGNORECASE)
_TIME = re.compile(r"T\s*(\d+)\s*$", re.IGNORECASE)


def _config(robot):
    if robot.ssc32 is None:
        where = robot.source or robot.name
        raise InvalidInputError(f"robot {where} has no [ssc32] table: add the channel map, direction and trim "
                                "(see data/robots/ch3r.toml)")
    return robot.ssc32


def angles_to_pulses(config, angles_deg) -> np.ndarray:
    """Pulse widths of servo angles.

    Args:
        config: a :class:`hexlab.robot.Ssc32Config`.
        angles_deg: ``(..., 18)`` hexlab servo angles, deg, leg-major.

    Returns:
        ``(..., 18)`` int64 pulses in us, servo order (not channel order).

    Raises:
        InvalidInputError: wrong shape, or a pulse outside 500..2500 us (names the servo).
    """
    a = np.asarray(angles_deg, dtype=np.float64)
    if a.ndim < 1 or a.shape[-1] != 18 or not np.all(np.isfinite(a)):
        raise InvalidInputError(f"angles_deg must be finite with shape (..., 18), got {a.shape}")
    raw = (config.center_us + np.asarray(config.trim_us)
           + np.asarray(config.direction) * config.us_per_deg * a)
    pulses = np.rint(raw).astype(np.int64)
    bad = (pulses < PULSE_MIN_US) | (pulses > PULSE_MAX_US)
    if bad.any():
        idx = np.argwhere(bad)[0]
        s = int(idx[-1])
        raise InvalidInputError(
            f"servo {SERVO_NAMES[s]} (channel {config.channels[s]}) needs {int(pulses[tuple(idx)])} us at "
            f"{float(a[tuple(idx)]):+.1f} deg, outside the SSC-32's {PULSE_MIN_US}..{PULSE_MAX_US} us; "
            "check trim_us and us_per_deg")
    return pulses


def pulses_to_angles(config, pulses_us) -> np.ndarray:
    """Inverse of :func:`angles_to_pulses` (without its rounding): ``(..., 18)`` us -> deg."""
    p = np.asarray(pulses_us, dtype=np.float64)
    if p.ndim < 1 or p.shape[-1] != 18:
        raise InvalidInputError(f"pulses_us must have shape (..., 18), got {p.shape}")
    return (p - config.center_us - np.asarray(config.trim_us)) * np.asarray(config.direction) / config.us_per_deg


def pulses_to_states(robot, pulses_us) -> np.ndarray:
    """LUT states of pulse widths: ``(..., 18)`` us -> ``(..., 18)`` int64.

    Raises:
        InvalidInputError: a pulse is more than a quarter state off the state grid
            (the commands were not made for this robot's wiring).
    """
    angles = pulses_to_angles(_config(robot), pulses_us)
    exact = angles / robot.step_deg + robot.zero_state
    states = np.rint(exact).astype(np.int64)
    if np.any(np.abs(exact - states) > 0.25) or states.min(initial=0) < 0 or states.max(initial=0) >= robot.states:
        raise InvalidInputError("pulses do not lie on this robot's state grid: wrong [ssc32] wiring for these commands?")
    return states


def format_group_move(channels, pulses_us, time_ms: int) -> str:
    """One group move ``"#<ch>P<us> ... T<ms>\\r"``; ``channels``, ``pulses_us``: ``(n,)``."""
    if isinstance(time_ms, bool) or not isinstance(time_ms, (int, np.integer)) or not 1 <= time_ms <= TIME_MAX_MS:
        raise InvalidInputError(f"time_ms must be an integer in 1..{TIME_MAX_MS}, got {time_ms!r}")
    body = " ".join(f"#{int(c)}P{int(p)}" for c, p in zip(channels, pulses_us))
    return f"{body} T{int(time_ms)}{TERMINATOR}"


def export_states(robot, gait: Gait, *, cycles: int = 1, per: str = "position") -> np.ndarray:
    """The ``(N, 18)`` state sequence an export sends (see the module docstring)."""
    if per not in EXPORT_MODES:
        raise InvalidInputError(f"per must be one of {', '.join(EXPORT_MODES)}, got {per!r}")
    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or not 1 <= cycles <= 1000:
        raise InvalidInputError(f"cycles must be an integer in 1..1000, got {cycles!r}")
    if per == "increment":
        from hexlab.motion import simulate

        return simulate(robot, gait, cycles=int(cycles)).trajectory.states
    states = check_states(gait.states, n_states=robot.states)
    cols = [0] + [c % 9 for _ in range(cycles) for c in range(1, 10)]
    neutral = np.full((1, 18), robot.zero_state, dtype=np.int64)
    return np.concatenate([neutral, states[:, cols].T])


def export_ssc32(robot, gait: Gait, *, time_ms: int = 500, cycles: int = 1, per: str = "position") -> list[str]:
    """SSC-32 group moves that walk ``gait`` from the neutral pose.

    Args:
        robot: a :class:`hexlab.Robot` with an ``[ssc32]`` table.
        gait: a :class:`hexlab.Gait`.
        time_ms: duration of each group move, ms (1..65535): per static position,
            or per increment when ``per="increment"``.
        cycles: closed cycles after the lead-in.
        per: ``"position"`` or ``"increment"``.

    Returns:
        Commands, each ending in ``"\\r"``; the first moves every servo to neutral.
    """
    config = _config(robot)
    pulses = angles_to_pulses(config, robot.states_to_angles(export_states(robot, gait, cycles=cycles, per=per)))
    return [format_group_move(config.channels, row, time_ms) for row in pulses]


def commands_text(commands) -> str:
    """File text: one command per line, ``"\\r\\n"`` each (the SSC-32 ignores the LF)."""
    return "".join(c if c.endswith("\n") else c + "\n" for c in commands)


def write_commands(path: str | Path, commands) -> int:
    """Write commands atomically; returns the number of bytes."""
    text = commands_text(commands)
    atomic_write_text(Path(path), text)
    return len(text.encode("ascii"))


def parse_ssc32(text: str) -> list[tuple[dict[int, int], int | None]]:
    """Parse group-move commands back into ``[(channel -> pulse_us, time_ms or None), ...]``.

    Commands are split at carriage returns; spaces, tabs and line feeds are
    ignored, as the SSC-32 does. Text with no carriage return at all (a file read
    with universal newlines) is split at line feeds instead. Only position moves (``#<ch>P<pw>``, optional
    ``S<spd>``, optional trailing ``T<ms>``) are accepted.

    Raises:
        InvalidInputError: anything else, naming the command number and text.
    """
    moves = []
    text = text if TERMINATOR in text else text.replace("\n", TERMINATOR)
    for n, raw in enumerate(text.replace("\n", "").split(TERMINATOR), start=1):
        cmd = raw.replace("\t", " ").strip()
        if not cmd:
            continue
        shown = cmd if len(cmd) <= 60 else cmd[:57] + "..."
        t = _TIME.search(cmd)
        head = cmd[: t.start()] if t else cmd
        pulses: dict[int, int] = {}
        pos = 0
        for m in _MOVE.finditer(head):
            if head[pos: m.start()].strip():
                break
            ch, pw = int(m.group(1)), int(m.group(2))
            if ch > 31 or not PULSE_MIN_US <= pw <= PULSE_MAX_US or ch in pulses:
                raise InvalidInputError(f"command {n}: bad or repeated channel/pulse #{ch}P{pw} in {shown!r}")
            pulses[ch] = pw
            pos = m.end()
        if not pulses or head[pos:].strip():
            raise InvalidInputError(f"command {n}: not an SSC-32 group move (#<ch>P<us> ... T<ms>): {shown!r}")
        moves.append((pulses, int(t.group(1)) if t else None))
    return moves


def commands_to_states(robot, text: str) -> np.ndarray:
    """Round trip: exported text -> ``(N, 18)`` int64 states (every servo must be in every move)."""
    config = _config(robot)
    rows = []
    for n, (pulses, _) in enumerate(parse_ssc32(text), start=1):
        missing = [c for c in config.channels if c not in pulses]
        if missing:
            raise InvalidInputError(f"command {n} does not set channel {missing[0]}")
        rows.append([pulses[c] for c in config.channels])
    return pulses_to_states(robot, np.array(rows, dtype=np.int64).reshape(-1, 18))


def send_ssc32(commands, port: str, *, baud: int = 115200, pace: bool = True) -> int:
    """Write commands to a serial port (needs pyserial); returns the number sent.

    With ``pace`` each command is followed by a wait of its own ``T`` time, so the
    controller's one-move buffer is not overrun.
    """
    try:
        import serial  # pyserial, optional
    except ImportError:
        raise InvalidInputError("sending needs pyserial: pip install pyserial (or leave out --send for a dry run)") from None
    moves = parse_ssc32("".join(commands))
    try:
        with serial.Serial(port, baudrate=baud, timeout=1) as link:
            for cmd, (_, t_ms) in zip(commands, moves):
                link.write(cmd.encode("ascii"))
                link.flush()
                if pace and t_ms:
                    time.sleep(t_ms / 1000.0)
    except serial.SerialException as err:
        raise InvalidInputError(f"cannot use serial port {port}: {err}") from None
    return len(moves)
