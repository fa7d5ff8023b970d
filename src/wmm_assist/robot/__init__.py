"""The robot: model facts, MJCF/URDF generation, kinematics (eqs 1, 2, 6), force capability (7-9)."""

from .mecanum import MecanumKinematics
from .model import FRAMES, N_Q, N_V, WmmModel
from .pinv import WeightedPinv, base_only_weights
from .spec import RobotSpec

__all__ = [
    "FRAMES",
    "N_Q",
    "N_V",
    "MecanumKinematics",
    "RobotSpec",
    "WeightedPinv",
    "WmmModel",
    "base_only_weights",
]
