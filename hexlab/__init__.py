"""hexlab: evolve and explore hexapod walking gaits.

A faithful, fast implementation of the static and dynamic model and the genetic
algorithm of Currie, Beckerleg & Collins (2010), *Software evolution of a
hexapod robot walking gait*. Units: millimetres and degrees. See docs/model.md.

>>> import hexlab
>>> robot = hexlab.default_robot()
>>> sim = hexlab.simulate(robot, hexlab.load_preset("tripod"), cycles=2)
>>> round(float(sim.summary.rho_mm[0]))
79
"""

from hexlab.errors import GaitFileError, HexlabError, InvalidInputError, RobotFileError, RunRecordError
from hexlab.evolution import GAConfig, GAState, GeneticAlgorithm
from hexlab.fitness import STRATEGIES, FitnessResult, get_strategy, register_strategy, strategy_names
from hexlab.adapt import AdaptConfig, AdaptResult, adapt
from hexlab.damage import Damage, damaged, parse_damage
from hexlab.gait import Gait, load_gait, load_preset, parse_gait, preset_names, save_gait
from hexlab.illumination import Elites, Illumination, IlluminationConfig, duty_factors
from hexlab.kinematics import leg_points
from hexlab.ik import IKSolution, body_pose_feet, inverse_kinematics, nearest_grid_pose, snap_to_grid
from hexlab.designer import GaitDesign, design_gait, intended_motion, sweep_gait
from hexlab.motion import Simulation, Trajectory, evaluate_gaits, simulate
from hexlab.robot import JOINT_NAMES, LEG_NAMES, Robot, default_robot, load_robot
from hexlab.static import StaticPose, static_pose
from hexlab.summary import CycleSummary, extrapolate_path

__version__ = "0.1.0"

__all__ = [
    "AdaptConfig",
    "AdaptResult",
    "Damage",
    "Elites",
    "Illumination",
    "IlluminationConfig",
    "adapt",
    "damaged",
    "duty_factors",
    "parse_damage",
    "STRATEGIES",
    "FitnessResult",
    "GAConfig",
    "GAState",
    "GeneticAlgorithm",
    "get_strategy",
    "register_strategy",
    "strategy_names",
    "CycleSummary",
    "Gait",
    "GaitFileError",
    "HexlabError",
    "InvalidInputError",
    "JOINT_NAMES",
    "LEG_NAMES",
    "Robot",
    "RobotFileError",
    "RunRecordError",
    "Simulation",
    "StaticPose",
    "Trajectory",
    "default_robot",
    "evaluate_gaits",
    "extrapolate_path",
    "leg_points",
    "IKSolution",
    "inverse_kinematics",
    "snap_to_grid",
    "GaitDesign",
    "design_gait",
    "intended_motion",
    "sweep_gait",
    "body_pose_feet",
    "nearest_grid_pose",
    "load_gait",
    "load_preset",
    "load_robot",
    "parse_gait",
    "preset_names",
    "save_gait",
    "simulate",
    "static_pose",
]
