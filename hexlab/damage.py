"""Damaged robots: a leg removed, a shortened tibia, a servo stuck at one angle.

The damages of Cully, Clune, Tarapore & Mouret (2015, "Robots that can adapt like
animals"), on hexlab's kinematic model. A :class:`Damage` is data (numbers per leg
and per servo); :func:`damaged` applies it to a :class:`~hexlab.robot.Robot` and
returns a :class:`DamagedRobot`, a ``Robot`` whose compiled-kernel geometry
carries the damage. Every hexlab function that takes a robot --
:func:`~hexlab.motion.evaluate_gaits`, :func:`~hexlab.motion.simulate`,
:func:`~hexlab.static.static_pose`, the 3-D views -- then walks the damaged robot
unchanged, because they all reach the legs through one forward-kinematics kernel
(:func:`hexlab.kinematics.leg_points_kernel`).

=================  =============================================================
damage (spec)      model
=================  =============================================================
``leg_removed:L``  femur and tibia of leg ``L`` have length 0: the leg ends at its
                   hip, a stump in the body plane that touches the ground only if
                   the body tilts onto it
``short_tibia:L:F``the tibia of leg ``L`` is ``F`` times as long (0 < F < 1)
``stuck:L_J:S``    servo ``J`` (pelvis, hip, knee) of leg ``L`` stays at state
                   ``S`` whatever the gait commands; the controller still runs
                   the gait's timing (a transition takes as many increments as
                   the commanded moves), as a real stuck servo would
=================  =============================================================

Legs are named as everywhere in hexlab (FR, MR, RR, FL, ML, RL; see
:mod:`hexlab.robot`). Several damages combine with ``+``:
``"leg_removed:FR+stuck:ML_knee:12"``.

>>> import hexlab
>>> from hexlab.damage import damaged, parse_damage
>>> robot = damaged(hexlab.default_robot(), parse_damage("leg_removed:FR"))
>>> pose = hexlab.static_pose(robot, [0.0] * 18)
>>> bool(pose.support[0])       # the FR stump does not reach the ground
False
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from hexlab.errors import InvalidInputError
from hexlab.robot import JOINT_NAMES, LEG_NAMES, Robot

__all__ = ["Damage", "DamagedRobot", "damaged", "damage_of", "parse_damage", "INTACT", "COMPARED_DAMAGES"]

#: The damages of the committed adaptation comparison (docs/illumination.md).
COMPARED_DAMAGES: tuple[str, ...] = ("leg_removed:FR", "short_tibia:ML:0.5", "stuck:FL_hip:0")


@dataclass(frozen=True)
class Damage:
    """What is broken, per leg and per servo.

    ===============  ==========  ==================================================
    field            shape/unit  meaning
    ===============  ==========  ==================================================
    spec             -           the text it was parsed from (``"intact"`` if none)
    femur_scale      (6,) 1      femur length factor per leg (1 intact, 0 removed)
    tibia_scale      (6,) 1      tibia length factor per leg
    stuck_state      (18,) state servo state held whatever the gait says; -1 free
    ===============  ==========  ==================================================
    """

    spec: str = "intact"
    femur_scale: tuple[float, ...] = (1.0,) * 6
    tibia_scale: tuple[float, ...] = (1.0,) * 6
    stuck_state: tuple[int, ...] = (-1,) * 18

    @property
    def is_intact(self) -> bool:
        return self.femur_scale == (1.0,) * 6 and self.tibia_scale == (1.0,) * 6 and self.stuck_state == (-1,) * 18

    def kernel_tail(self, robot: Robot) -> np.ndarray:
        """``(30,)`` float64 appended to ``robot.kernel_params``: femur and tibia scales, stuck angles (rad, NaN free)."""
        stuck = np.array(self.stuck_state, dtype=np.float64)
        angles = np.where(stuck < 0, np.nan, np.deg2rad(robot.step_deg * (stuck - robot.zero_state)))
        return np.concatenate([self.femur_scale, self.tibia_scale, angles]).astype(np.float64)

    def to_dict(self) -> dict:
        return {"spec": self.spec, "femur_scale": list(self.femur_scale), "tibia_scale": list(self.tibia_scale),
                "stuck_state": list(self.stuck_state)}


INTACT = Damage()


def _leg(name: str, spec: str) -> int:
    if name not in LEG_NAMES:
        raise InvalidInputError(f"damage {spec!r}: unknown leg {name!r}; legs are {', '.join(LEG_NAMES)}")
    return LEG_NAMES.index(name)


def _one(spec: str, femur: list, tibia: list, stuck: list, n_states: int) -> None:
    kind, _, rest = spec.partition(":")
    args = rest.split(":") if rest else []
    usage = {"leg_removed": "leg_removed:LEG", "short_tibia": "short_tibia:LEG:FRACTION",
             "stuck": "stuck:LEG_JOINT:STATE"}
    if kind not in usage:
        raise InvalidInputError(f"damage {spec!r}: unknown kind {kind!r}; expected one of "
                                f"{', '.join(usage.values())} (several joined by '+')")
    expected = usage[kind].count(":")
    if len(args) != expected:
        raise InvalidInputError(f"damage {spec!r}: expected {usage[kind]}")
    if kind == "leg_removed":
        leg = _leg(args[0], spec)
        femur[leg], tibia[leg] = 0.0, 0.0
    elif kind == "short_tibia":
        leg = _leg(args[0], spec)
        try:
            fraction = float(args[1])
        except ValueError:
            fraction = math.nan
        if not 0.0 < fraction < 1.0:
            raise InvalidInputError(f"damage {spec!r}: FRACTION must be a number in (0, 1), got {args[1]!r}")
        tibia[leg] = fraction
    else:
        leg_name, _, joint = args[0].partition("_")
        leg = _leg(leg_name, spec)
        if joint not in JOINT_NAMES:
            raise InvalidInputError(f"damage {spec!r}: unknown joint {joint!r}; joints are {', '.join(JOINT_NAMES)}")
        try:
            state = int(args[1])
        except ValueError:
            state = -1
        if not 0 <= state < n_states:
            raise InvalidInputError(f"damage {spec!r}: STATE must be an integer in 0..{n_states - 1}, got {args[1]!r}")
        stuck[3 * leg + JOINT_NAMES.index(joint)] = state


def parse_damage(spec: str, n_states: int = 20) -> Damage:
    """Parse a damage spec (see the module docstring); ``"intact"`` is no damage.

    Raises:
        InvalidInputError: naming the unknown kind, leg, joint or the bad number.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise InvalidInputError(f"damage must be a non-empty text such as 'leg_removed:FR', got {spec!r}")
    spec = spec.strip()
    if spec == "intact":
        return INTACT
    femur, tibia, stuck = [1.0] * 6, [1.0] * 6, [-1] * 18
    for part in spec.split("+"):
        _one(part.strip(), femur, tibia, stuck, n_states)
    return Damage(spec=spec, femur_scale=tuple(femur), tibia_scale=tuple(tibia), stuck_state=tuple(stuck))


@dataclass(frozen=True)
class DamagedRobot(Robot):
    """A :class:`~hexlab.robot.Robot` with a :class:`Damage`; use it wherever a robot goes."""

    damage: Damage = INTACT

    @property
    def kernel_params(self) -> np.ndarray:
        """``(55,)``: the intact robot's 25 values, then :meth:`Damage.kernel_tail`."""
        return np.concatenate([super().kernel_params, self.damage.kernel_tail(self)])

    def to_dict(self) -> dict:
        """The intact geometry plus ``"damage"`` (so a run record names the damage)."""
        return {**super().to_dict(), "damage": self.damage.to_dict()}

    @property
    def intact(self) -> Robot:
        """The same robot without the damage."""
        return Robot(**{f.name: getattr(self, f.name) for f in dataclasses.fields(Robot)})


def damaged(robot: Robot, damage: Damage | str) -> Robot:
    """``robot`` with ``damage`` (a :class:`Damage` or a spec); an intact damage returns the plain robot."""
    if isinstance(damage, str):
        damage = parse_damage(damage, robot.states)
    if not isinstance(damage, Damage):
        raise InvalidInputError(f"damage must be a Damage or a spec text, got {type(damage).__name__}")
    base = robot.intact if isinstance(robot, DamagedRobot) else robot
    if damage.is_intact:
        return base
    return DamagedRobot(**{f.name: getattr(base, f.name) for f in dataclasses.fields(Robot)}, damage=damage)


def damage_of(robot: Robot) -> Damage:
    """The :class:`Damage` of ``robot`` (:data:`INTACT` for a plain robot)."""
    return robot.damage if isinstance(robot, DamagedRobot) else INTACT
