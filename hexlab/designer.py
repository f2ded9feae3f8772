r"""A parametric gait designer: a few numbers -> an 18 x 9 LUT on the state grid.

A designed gait is built in three steps, the way a person would hand-tune one:

1. **When each leg lifts** (:func:`leg_schedule`). Nine static positions make nine
   transitions per cycle. A leg spends ``S`` of them pushing on the ground (``S =
   round(9 * duty_factor)``, 1..7) and ``W = 9 - S`` in the air: one to lift, ``W - 2``
   moving forward in the air, one to put the foot down. Leg ``i`` lifts at transition
   ``t_i`` (from position ``t_i + 1`` to ``t_i + 2``; positions 1..9): the *pattern*,
   ``PATTERNS`` by name or six integers 0..8 (per-leg phase offsets in ninths of a cycle).
   Each position of each leg is then a *keyframe*: stance ``j = 0..S`` (0 just put down,
   at the front; ``S`` about to lift, at the back) or airborne ``k = 1..W-1``.
2. **Where each foot goes** at each keyframe. Two strokes:

   * :func:`sweep_gait`, joint space: the pelvis sweeps from ``front_deg`` back by
     ``stride_deg`` on the ground, the hip rises by ``lift_deg`` in the air, the knee
     holds. Each foot moves on a circle about its own pelvis axis. The shipped presets
     (tripod, ripple, wave) are this stroke with ``stride_deg = 31.5``, ``lift_deg =
     18``, ``front_deg = 18`` and ``duty_factor = 7/9`` (``data/gaits/generate.py``).
   * :func:`design_gait`, Cartesian: every supporting foot moves by the inverse of one
     rigid body motion per transition -- a translation of ``stride_mm / S`` in the
     direction of travel and a turn of ``turn_deg / n`` (``n`` transitions a cycle have a
     foot pushing) -- so that the body moves as asked while no foot slips against
     another (:func:`intended_motion`). With ``W >= 3`` a foot lifts straight up by
     ``lift_mm``, moves forward in the air and comes straight down; with ``W = 2`` (the
     presets' duty factor) it lifts and swings in one transition.
3. **Angles on the grid**: :func:`hexlab.ik.inverse_kinematics` solves every keyframe
   (each solved closest to the previous one), :func:`hexlab.ik.snap_to_grid` rounds
   to the 4.5 deg states and reports the foot error this costs.

The model then decides what the LUT really does: between positions every servo
moves one state per increment (the increment routine), so the feet do not follow
the designed path exactly; the tests state the tolerances on direction and turning.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.gait import N_POSITIONS, Gait
from hexlab.ik import GridPose, UnreachableError, inverse_kinematics, nearest_grid_pose, snap_to_grid
from hexlab.kinematics import leg_points

#: Lift transition of each leg (FR, MR, RR, FL, ML, RL), 0..8, by pattern name.
PATTERNS: dict[str, tuple[int, ...]] = {
    # tripod: FR, RR, ML lift together; then MR, FL, RL
    "tripod": (0, 4, 0, 4, 0, 4),
    # ripple: three pairs (FR+ML, RR+FL, MR+RL), a third of a cycle apart
    "ripple": (0, 6, 3, 3, 0, 6),
    # wave: one leg at a time, alternating sides: RR, FL, MR, RL, FR, ML
    "wave": (4, 2, 0, 1, 5, 3),
}
#: Sign of a forward pelvis swing: counter-clockwise on the right, clockwise on the left.
SIDE = np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])
#: The presets' duty factor: 7 of 9 transitions on the ground.
PRESET_DUTY = 7 / 9
#: The Cartesian designer's default: 4 of 9 transitions on the ground, so a foot can lift
#: straight up, move forward in the air and come straight down (see ``_stroke_fraction``).
DESIGN_DUTY = 4 / 9


def pattern_offsets(pattern) -> tuple[int, ...]:
    """The six lift transitions of ``pattern`` (a name in ``PATTERNS`` or six integers 0..8)."""
    if isinstance(pattern, str):
        if pattern not in PATTERNS:
            raise InvalidInputError(f"unknown gait pattern {pattern!r}; choose one of {', '.join(PATTERNS)} "
                                    "or give six lift transitions 0..8")
        return PATTERNS[pattern]
    values = list(pattern) if isinstance(pattern, (list, tuple, np.ndarray)) else None
    if values is None or len(values) != 6:
        raise InvalidInputError(f"pattern must be a name or six lift transitions (FR, MR, RR, FL, ML, RL), got {pattern!r}")
    out = []
    for leg, v in enumerate(values):
        if isinstance(v, bool) or not float(v).is_integer() or not 0 <= int(v) < N_POSITIONS:
            raise InvalidInputError(f"pattern[{leg}] must be an integer lift transition 0..8, got {v!r}")
        out.append(int(v))
    return tuple(out)


def stance_transitions(duty_factor: float) -> int:
    """``S = round(9 * duty_factor)``, the transitions a foot pushes on the ground (1..7)."""
    if isinstance(duty_factor, bool) or not isinstance(duty_factor, (int, float)) or not math.isfinite(duty_factor):
        raise InvalidInputError(f"duty_factor must be a number, got {duty_factor!r}")
    s = int(math.floor(duty_factor * N_POSITIONS + 0.5))
    if not 1 <= s <= N_POSITIONS - 2:
        raise InvalidInputError(f"duty_factor must give 1..7 of 9 transitions on the ground (0.06..0.83), "
                                f"got {duty_factor!r} ({s} of 9)")
    return s


def leg_schedule(pattern, duty_factor: float = PRESET_DUTY) -> np.ndarray:
    """``(6, 9)`` int keyframe of each leg at each position.

    ``0..S`` stance (0 just landed, at the front), ``S + 1 .. 8`` airborne (airborne
    keyframe ``k = value - S``). Leg ``i`` is at the back (``S``) at position ``t_i + 1``
    and lifts on the way to position ``t_i + 2``.
    """
    offsets = np.array(pattern_offsets(pattern))
    s = stance_transitions(duty_factor)
    w = N_POSITIONS - s
    cols = np.arange(N_POSITIONS)
    return (cols[None, :] - offsets[:, None] - w) % N_POSITIONS  # m <= S: stance j = m


def pushing_transitions(pattern, duty_factor: float = PRESET_DUTY) -> np.ndarray:
    """``(9,)`` bool: transition ``c`` (position ``c + 1`` to ``c + 2``) has a foot pushing on the ground."""
    schedule = leg_schedule(pattern, duty_factor)
    return np.any(schedule < stance_transitions(duty_factor), axis=0)


def _stroke_fraction(schedule: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray]:
    """``(6, 9)`` position along the stroke (0 front .. 1 back) and the airborne mask."""
    w = N_POSITIONS - s
    air = schedule > s
    k = schedule - s  # airborne keyframe 1..W-1: lifted above the back, ..., above the front
    up = 1.0 - (k - 1) / (w - 2) if w > 2 else np.zeros_like(schedule, dtype=float)
    frac = np.where(air, up, schedule / s)
    return frac, air


def sweep_gait(pattern="tripod", *, duty_factor: float = PRESET_DUTY, stride_deg: float = 31.5,
               lift_deg: float = 18.0, front_deg: float = 18.0, robot=None, name: str = "") -> Gait:
    """The joint-space stroke: pelvis sweeps, hip lifts, knee holds (the shipped presets).

    Args:
        pattern: a name in ``PATTERNS`` or six lift transitions 0..8.
        duty_factor: share of the 9 transitions a foot is on the ground.
        stride_deg: pelvis sweep on the ground, deg (front to back).
        lift_deg: hip raise in the air, deg.
        front_deg: pelvis angle at touch-down, deg, forward +.
        robot: its state grid (default :func:`hexlab.default_robot`); angles are rounded
            to the nearest state (exact for multiples of ``step_deg``).

    Returns:
        :class:`hexlab.Gait`.
    """
    from hexlab.robot import default_robot

    robot = robot or default_robot()
    for key, value in dict(stride_deg=stride_deg, lift_deg=lift_deg, front_deg=front_deg).items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InvalidInputError(f"{key} must be a finite number, got {value!r}")
    schedule = leg_schedule(pattern, duty_factor)
    frac, air = _stroke_fraction(schedule, stance_transitions(duty_factor))
    angles = np.zeros((6, 3, N_POSITIONS))
    angles[:, 0] = SIDE[:, None] * (front_deg - stride_deg * frac)
    angles[:, 1] = np.where(air, lift_deg, 0.0)
    grid = snap_to_grid(robot, np.moveaxis(angles, -1, 0))  # (9, 6, 3); raises outside the range
    return Gait(grid.states.reshape(N_POSITIONS, 18).T, name=name or _pattern_label(pattern))


def _pattern_label(pattern) -> str:
    return pattern if isinstance(pattern, str) else "custom"


@dataclass(frozen=True)
class GaitDesign:
    """Parameters of a Cartesian designed gait (:func:`design_gait`).

    ===============  =====  =============================================================
    field            unit   meaning
    ===============  =====  =============================================================
    pattern          -      ``PATTERNS`` name or six lift transitions 0..8 (FR..RL)
    duty_factor      1      share of the 9 transitions each foot is on the ground
    stride_mm        mm     a foot's stroke on the ground (body moves ~ 9 / S of it a cycle)
    lift_mm          mm     foot height above the ground in the air
    direction_deg    deg    direction of travel from straight ahead, left (CCW) +
    turn_deg         deg    heading change per cycle, left (CCW) +
    stance_mm        mm     foot distance from the body centre; None: the neutral pose's
    height_mm        mm     eq. 12 body height; None: the neutral pose's
    ===============  =====  =============================================================
    """

    pattern: str | tuple[int, ...] = "tripod"
    duty_factor: float = DESIGN_DUTY
    stride_mm: float = 60.0
    lift_mm: float = 20.0
    direction_deg: float = 0.0
    turn_deg: float = 0.0
    stance_mm: float | None = None
    height_mm: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "pattern", self.pattern if isinstance(self.pattern, str)
                           else pattern_offsets(self.pattern))
        pattern_offsets(self.pattern)
        stance_transitions(self.duty_factor)
        for key in ("stride_mm", "lift_mm", "direction_deg", "turn_deg", "stance_mm", "height_mm"):
            value = getattr(self, key)
            if value is None and key in ("stance_mm", "height_mm"):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InvalidInputError(f"{key} must be a finite number, got {value!r}")
        if self.stride_mm < 0 or self.lift_mm < 0:
            raise InvalidInputError(f"stride_mm and lift_mm must be >= 0, got {self.stride_mm!r}, {self.lift_mm!r}")

    def to_dict(self) -> dict:
        out = asdict(self)
        out["pattern"] = self.pattern if isinstance(self.pattern, str) else list(self.pattern)
        return out


@dataclass(frozen=True)
class DesignedGait:
    """What :func:`design_gait` made, and what the grid cost.

    ================  ==================  =============================================
    field             shape / unit        meaning
    ================  ==================  =============================================
    gait              -                   the :class:`hexlab.Gait` (18 x 9 states)
    design            -                   the :class:`GaitDesign` it came from
    feet_mm           (9, 6, 3) mm        designed foot targets per position, body frame
    airborne          (9, 6) bool         foot in the air at that position
    angles_deg        (9, 6, 3) deg       exact IK angles
    grid              GridPose (9, 6, 3)  snapped states, angle and foot errors
    ================  ==================  =============================================
    """

    gait: Gait
    design: GaitDesign
    feet_mm: np.ndarray
    airborne: np.ndarray
    angles_deg: np.ndarray
    grid: GridPose = field(repr=False)

    @property
    def max_foot_error_mm(self) -> float:
        """Largest distance of a snapped foot from its designed target, mm."""
        return float(self.grid.foot_error_mm.max())

    @property
    def mean_foot_error_mm(self) -> float:
        return float(self.grid.foot_error_mm.mean())


def _twist(design: GaitDesign) -> tuple[complex, float]:
    """Body motion per pushing transition: translation ``x + iy`` (mm) and turn (rad)."""
    pushes = int(pushing_transitions(design.pattern, design.duty_factor).sum())
    heading = np.deg2rad(90.0 + design.direction_deg)
    return (design.stride_mm / stance_transitions(design.duty_factor) * np.exp(1j * heading),
            float(np.deg2rad(design.turn_deg)) / pushes)


def intended_motion(design: GaitDesign) -> dict[str, float]:
    """What one cycle of the design asks of the body, in the cycle frame (before the grid).

    The body makes the same small motion (turn ``w``, then a step ``d`` in its own frame)
    at each of the ``n`` transitions where a foot pushes, so the cycle's chord is
    ``sum_k e^{i k w} d``: it turns by ``turn_deg`` and travels in ``direction_deg +
    turn_deg (n - 1) / (2 n)`` (an arc's chord points half-way round it).

    Returns:
        ``rho_mm``, ``direction_deg`` (from straight ahead, left +), ``heading_change_deg``.
    """
    d, w = _twist(design)
    n = int(pushing_transitions(design.pattern, design.duty_factor).sum())
    chord = d * np.exp(1j * w * np.arange(n)).sum()
    direction = design.direction_deg + design.turn_deg * (n - 1) / (2 * n)
    return {"rho_mm": float(abs(chord)), "direction_deg": float((direction + 180.0) % 360.0 - 180.0),
            "heading_change_deg": float(design.turn_deg)}


def design_feet(robot, design: GaitDesign) -> tuple[np.ndarray, np.ndarray]:
    """``(9, 6, 3)`` mm foot targets (body frame) and the ``(9, 6)`` airborne mask."""
    s = stance_transitions(design.duty_factor)
    frac, air = _stroke_fraction(leg_schedule(design.pattern, design.duty_factor), s)
    neutral = leg_points(robot, np.zeros((6, 3)))[:, 3]
    stance = design.stance_mm if design.stance_mm is not None else float(np.hypot(*neutral[:, :2].T).mean())
    height = design.height_mm if design.height_mm is not None else robot.base_height_mm - float(neutral[:, 2].mean())
    if stance <= 0:
        raise InvalidInputError(f"stance_mm must be > 0, got {stance!r}")
    ground_z = robot.base_height_mm - height  # body frame z of the ground
    p0 = stance * np.exp(1j * robot.mount_polar_rad)  # (6,) stroke centres, complex x + iy
    d, w = _twist(design)
    ds = s * (frac - 0.5)  # (6, 9) transitions from the stroke centre (front -S/2 .. back +S/2)
    if abs(w) < 1e-12:
        xy = p0[:, None] - ds * d
    else:  # each stance foot turns about the instantaneous centre c of the body's motion
        c = 1j * d / w
        xy = c + np.exp(-1j * w * ds) * (p0[:, None] - c)
    z = np.where(air, ground_z + design.lift_mm, ground_z)
    feet = np.stack([xy.real, xy.imag, z], axis=-1)  # (6, 9, 3)
    return np.moveaxis(feet, 1, 0), air.T


def design_gait(robot, design: GaitDesign | None = None, *, name: str = "", snap: str = "nearest",
                **params) -> DesignedGait:
    """Design a gait in Cartesian space, solve it by IK and snap it to the state grid.

    Args:
        robot: a :class:`hexlab.Robot`.
        design: a :class:`GaitDesign`, or give its fields as keywords.
        name: the gait's label (default from the parameters).

    Raises:
        UnreachableError: a designed foot position is out of reach or needs a joint
            outside its range; the message names the position, the leg and why.
    """
    if design is None:
        design = GaitDesign(**params)
    elif params:
        raise InvalidInputError("give either a GaitDesign or keyword parameters, not both")
    feet, air = design_feet(robot, design)
    angles = np.empty_like(feet)
    prev = np.zeros((6, 3))
    for col in range(N_POSITIONS):  # solved in order, each closest to the previous position
        sol = inverse_kinematics(robot, feet[col], prefer=prev)
        if not sol.reachable.all():
            raise UnreachableError(f"position {col + 1}: " + "; ".join(sol.explain()))
        angles[col] = prev = sol.angles_deg
    grid = nearest_grid_pose(robot, feet, angles) if snap == "nearest" else snap_to_grid(robot, angles, target_mm=feet)
    label = name or (f"designed {_pattern_label(design.pattern)} {design.stride_mm:g} mm, "
                     f"{design.direction_deg:+g} deg, {design.turn_deg:+g} deg/cycle")
    gait = Gait(grid.states.reshape(N_POSITIONS, 18).T, name=label)
    return DesignedGait(gait=gait, design=design, feet_mm=feet, airborne=air, angles_deg=angles, grid=grid)
