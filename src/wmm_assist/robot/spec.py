"""The robot's facts, in one place: the single source from which the MJCF and URDF are generated.

Every number carries its source. Keys (see ``shared/reference/robot/`` of the project brief):

- ``K-V12v``: Kinova ros_kortex ``GEN3-7DOF-VISION_ARM_URDF_V12.urdf`` (BSD-3-Clause, (c) 2018
  Kinova inc.), commit 6cd75d45: joint origins, link inertials, velocity limits.
- ``K-X``: Kinova ros_kortex ``gen3_macro.xacro``, same commit: joint position limits (as revised
  in ros_kortex commit d8f9cc3 "Fix joint limits pertaining to Gen3 Manuals").
- ``PAPER``: the reproduced paper, Section 7.1: joint torque limits 40, 40, 40, 40, 16, 16, 16 Nm.
- ``MEC``: the brief's mecanum-base notes (``mecanum_base.md`` section 5): r, l_x, l_y, masses,
  footprint (the project's chosen research-size base, inside the range of Ridgeback / RB-Kairos /
  youBot).
- ``ATI``: ATI Axia80-M20 manuals (ranges); the 0.36 kg mass and 24.5 mm stack height come from a
  third-party simulation model (intrinsic-dev/aic, Apache-2.0); the adapter plate is our estimate.
- ``OURS``: the project's own design choice (documented in docs/robot.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

PI = math.pi
HALF_PI = math.pi / 2


@dataclass(frozen=True)
class Inertial:
    """Mass (kg), centre of mass (m, link frame) and inertia about the COM (kg m^2, link axes)."""

    mass: float
    com: tuple[float, float, float]
    # ixx, iyy, izz, ixy, ixz, iyz (MuJoCo's fullinertia order)
    inertia: tuple[float, float, float, float, float, float]

    def matrix(self) -> np.ndarray:
        ixx, iyy, izz, ixy, ixz, iyz = self.inertia
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


@dataclass(frozen=True)
class ArmJoint:
    """One revolute joint: child = parent * Trans(xyz) * RotX(roll) * RotZ(q) (URDF convention)."""

    name: str
    child: str
    xyz: tuple[float, float, float]
    roll: float
    lower: float | None  # rad; None = continuous
    upper: float | None
    velocity: float  # rad/s
    torque: float  # Nm


# Link inertials, K-V12v (vision bracelet; its COM sign as K-V12v, see kinova_gen3_7dof.md §2).
GEN3_BASE_LINK = Inertial(
    1.697, (-0.000648, -0.000166, 0.084487), (0.004622, 0.004495, 0.002079, 9e-06, 6e-05, 9e-06)
)
GEN3_LINKS: dict[str, Inertial] = {
    "shoulder_link": Inertial(
        1.3773,
        (-2.3e-05, -0.010364, -0.07336),
        (0.00457, 0.004831, 0.001409, 1e-06, 2e-06, 0.000448),
    ),
    "half_arm_1_link": Inertial(
        1.1636,
        (-4.4e-05, -0.09958, -0.013278),
        (0.011088, 0.001072, 0.011255, 5e-06, 0.0, -0.000691),
    ),
    "half_arm_2_link": Inertial(
        1.1636,
        (-4.4e-05, -0.006641, -0.117892),
        (0.010932, 0.011127, 0.001043, 0.0, -7e-06, 0.000606),
    ),
    "forearm_link": Inertial(
        0.9302,
        (-1.8e-05, -0.075478, -0.015006),
        (0.008147, 0.000631, 0.008316, -1e-06, 0.0, -0.0005),
    ),
    "spherical_wrist_1_link": Inertial(
        0.6781,
        (1e-06, -0.009432, -0.063883),
        (0.001596, 0.001607, 0.000399, 0.0, 0.0, 0.000256),
    ),
    "spherical_wrist_2_link": Inertial(
        0.6781,
        (1e-06, -0.045483, -0.00965),
        (0.001641, 0.00041, 0.001641, 0.0, 0.0, -0.000278),
    ),
    "bracelet_link": Inertial(
        0.5006,
        (-0.000281, -0.011402, -0.029798),
        (0.000587, 0.000369, 0.000609, 3e-06, 3e-06, 0.000118),
    ),
}

# Joint chain: origins K-V12v (rounded rpy strings replaced by exact pi, pi/2 as the brief
# suggests); position limits K-X; velocity limits K-V12v; torque limits PAPER.
_BIG_V, _SMALL_V = 1.3963, 1.2218
GEN3_JOINTS: tuple[ArmJoint, ...] = (
    ArmJoint("joint_1", "shoulder_link", (0.0, 0.0, 0.15643), PI, None, None, _BIG_V, 40.0),
    ArmJoint(
        "joint_2", "half_arm_1_link", (0.0, 0.005375, -0.12838), HALF_PI, -2.24, 2.24, _BIG_V, 40.0
    ),
    ArmJoint(
        "joint_3", "half_arm_2_link", (0.0, -0.21038, -0.006375), -HALF_PI, None, None, _BIG_V, 40.0
    ),
    ArmJoint(
        "joint_4", "forearm_link", (0.0, 0.006375, -0.21038), HALF_PI, -2.57, 2.57, _BIG_V, 40.0
    ),
    ArmJoint(
        "joint_5",
        "spherical_wrist_1_link",
        (0.0, -0.20843, -0.006375),
        -HALF_PI,
        None,
        None,
        _SMALL_V,
        16.0,
    ),
    ArmJoint(
        "joint_6",
        "spherical_wrist_2_link",
        (0.0, 0.00017505, -0.10593),
        HALF_PI,
        -2.09,
        2.09,
        _SMALL_V,
        16.0,
    ),
    ArmJoint(
        "joint_7",
        "bracelet_link",
        (0.0, -0.10593, -0.00017505),
        -HALF_PI,
        None,
        None,
        _SMALL_V,
        16.0,
    ),
)
# bracelet_link -> end_effector_link (the tool flange): K-V12v fixed joint.
FLANGE_XYZ = (0.0, 0.0, -0.061525)
FLANGE_ROLL = PI

ARM_TORQUE_LIMITS = tuple(j.torque for j in GEN3_JOINTS)  # PAPER
ARM_VELOCITY_LIMITS = tuple(j.velocity for j in GEN3_JOINTS)  # K-V12v


@dataclass(frozen=True)
class MecanumBase:
    """Four-wheel mecanum base (MEC). Body frame {b}: centre of the wheel contacts, on the floor,
    x forward, y left, z up. Wheel order FL, FR, RL, RR."""

    wheel_radius: float = 0.0762  # MEC: 6-inch mecanum wheel
    half_wheelbase: float = 0.22  # l_x, MEC
    half_track: float = 0.20  # l_y, MEC
    wheel_width: float = 0.05  # MEC
    chassis_size: tuple[float, float, float] = (0.60, 0.50, 0.25)  # MEC footprint L x W x H
    chassis_bottom: float = 0.08  # OURS: ground clearance of the chassis box, m
    chassis_mass: float = 60.0  # MEC
    wheel_mass: float = 2.0  # MEC
    wheel_speed_limit: float = 13.1  # rad/s, MEC (1.0 m/s at r = 0.0762)
    wheel_accel_limit: float = 13.1  # rad/s^2, OURS (1 m/s^2 straight-line)

    @property
    def k(self) -> float:
        """l_x + l_y, m."""
        return self.half_wheelbase + self.half_track

    @property
    def top_height(self) -> float:
        return self.chassis_bottom + self.chassis_size[2]


@dataclass(frozen=True)
class ForceTorqueSensor:
    """ATI Axia80-M20 on the Gen3 flange, with an adapter plate (ATI; adapter OURS)."""

    adapter_thickness: float = 0.008  # m, OURS (placeholder in ati_axia80.md)
    adapter_mass: float = 0.11  # kg, OURS
    stack_height: float = 0.0245  # m, third-party model (see module docstring)
    mass: float = 0.36  # kg, third-party model
    radius: float = 0.041  # m, third-party model
    force_range: tuple[float, float, float] = (500.0, 500.0, 900.0)  # N, ATI (SI-500-20)
    torque_range: tuple[float, float, float] = (20.0, 20.0, 20.0)  # Nm, ATI

    @property
    def tool_face(self) -> float:
        """Distance from the flange to the sensor's tool face (the sensor frame origin), m."""
        return self.adapter_thickness + self.stack_height


@dataclass(frozen=True)
class WalkerHandle:
    """Walker end-effector (paper Fig 5a): a bar with two handles (OURS, dimensions of a walker)."""

    bar_length: float = 0.50  # m, along the sensor y axis
    bar_radius: float = 0.015
    standoff: float = 0.06  # m from the sensor tool face to the bar axis
    handle_length: float = 0.12
    mass: float = 0.8  # kg


@dataclass(frozen=True)
class ObjectAttachment:
    """Horizontal attachment that fastens the object (paper Fig 5b; OURS)."""

    plate_size: tuple[float, float, float] = (0.10, 0.08, 0.012)  # m
    length: float = 0.10  # m from the tool face to the grip point
    mass: float = 0.4  # kg


@dataclass(frozen=True)
class RobotSpec:
    """Everything the model generators need. ``mount_xyz`` places the Gen3 base_link in {b}."""

    base: MecanumBase = field(default_factory=MecanumBase)
    sensor: ForceTorqueSensor = field(default_factory=ForceTorqueSensor)
    walker: WalkerHandle = field(default_factory=WalkerHandle)
    attachment: ObjectAttachment = field(default_factory=ObjectAttachment)
    # OURS: near the front of the top plate, arm base z up (mecanum_base.md suggests (+0.15, 0, top))
    mount_xyz: tuple[float, float, float] = (0.15, 0.0, 0.33)
    torque_limits: tuple[float, ...] = ARM_TORQUE_LIMITS

    def __post_init__(self):
        from ..core.validation import finite_array

        t = finite_array("torque_limits", self.torque_limits, (7,))
        if np.any(t <= 0):
            from ..core.errors import ParameterError

            raise ParameterError("torque_limits", self.torque_limits, "7 numbers > 0 (Nm)")


ARM_JOINT_NAMES = tuple(j.name for j in GEN3_JOINTS)
BASE_JOINT_NAMES = ("base_x", "base_y", "base_yaw")
END_EFFECTORS = ("walker", "attachment")


def arm_mass() -> float:
    """Total Gen3 mass including its base_link (K-V12v), kg."""
    return GEN3_BASE_LINK.mass + sum(i.mass for i in GEN3_LINKS.values())
