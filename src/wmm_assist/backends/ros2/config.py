"""Topic names, frame ids, joint names and QoS of the ROS 2 backend, with a TOML/YAML loader.

The defaults match the drivers a lab is most likely to run (override any of them in a file):

- arm: Kinova ``ros2_kortex`` with ros2_control. ``joint_state_broadcaster`` publishes
  ``/joint_states`` (``sensor_msgs/JointState``, joints ``joint_1`` .. ``joint_7`` without a
  prefix); a ``velocity_controllers/JointGroupVelocityController`` (or
  ``forward_command_controller`` on the velocity interface) named ``forward_velocity_controller``
  takes ``/forward_velocity_controller/commands`` (``std_msgs/Float64MultiArray``, one rate per
  joint in the order of the controller's ``joints`` parameter, which must be ``arm_joint_names``).
- base: a mecanum base driver (or ros2_control's ``mecanum_drive_controller`` remapped) that
  subscribes ``/cmd_vel`` (``geometry_msgs/Twist``, base frame) and publishes ``/odom``
  (``nav_msgs/Odometry``, ``odom`` -> ``base_link``, twist in the child frame).
- F/T sensor: ros2_control's ``force_torque_sensor_broadcaster`` named ``ft_sensor`` publishes
  ``/ft_sensor/wrench`` (``geometry_msgs/WrenchStamped``); vendor drivers (ATI NetFT, Bota,
  Robotiq) use other names: set ``topics.wrench``.
- clock: ``/clock`` (``rosgraph_msgs/Clock``), the simulated time a simulator publishes and a
  node with ``use_sim_time`` follows (only ``wmm-assist sim serve`` publishes it here).

QoS: the sensor readers are best effort (they match both reliable and best-effort publishers,
as ROS 2's sensor-data profile recommends for readers) with depth 1 (only the newest sample
matters); the command writers are reliable with depth 1 (a reliable writer matches both kinds of
subscriber; ros2_control's controllers subscribe reliably). ``/clock`` is read best effort with
depth 1 (rclcpp's ClockQoS). Durability is always volatile.

File layout (TOML; a ``[ros2]`` table of a larger file works the same)::

    domain_id = 0
    arm_joint_names = ["joint_1", ..., "joint_7"]
    [topics]
    joint_states = "/joint_states"
    [frames]
    wrench = "ft_sensor"
    [qos.wrench]
    reliability = "best_effort"
    depth = 1
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from ...core.errors import ConfigError, ParameterError
from ...core.validation import positive_int
from ...io.config import from_mapping, load_config

RELIABILITIES = ("reliable", "best_effort")
#: ROS 2 domain ids a participant can use (the RTPS port mapping leaves 0..232)
MAX_DOMAIN_ID = 232
_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def check_topic_name(name: str, value: object) -> str:
    """A fully qualified ROS 2 topic name: ``/token[/token...]``, tokens ``[A-Za-z_][A-Za-z0-9_]*``
    (no ``~``, no substitutions, no trailing or double slash)."""
    if not isinstance(value, str) or not value.startswith("/") or len(value) < 2:
        raise ParameterError(name, value, "an absolute ROS 2 topic name such as '/joint_states'")
    tokens = value[1:].split("/")
    if not all(_TOKEN.fullmatch(t) for t in tokens):
        raise ParameterError(
            name,
            value,
            "an absolute ROS 2 topic name: '/'-separated tokens of letters, digits and '_', "
            "not starting with a digit",
        )
    return value


def check_frame_id(name: str, value: object) -> str:
    """A tf2 frame id: a non-empty token of letters, digits, ``_`` and ``/`` (no leading ``/``)."""
    if not isinstance(value, str) or not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_/]*", value):
        raise ParameterError(name, value, "a frame id such as 'base_link' (no leading '/')")
    return value


def dds_topic_name(ros_topic: str) -> str:
    """The DDS topic of a ROS 2 topic: ``/joint_states`` -> ``rt/joint_states``."""
    return "rt" + check_topic_name("topic", ros_topic)


@dataclass(frozen=True)
class QosConfig:
    """One topic's DDS QoS: ``reliability`` ('reliable' or 'best_effort') and ``depth`` (the
    KEEP_LAST history depth, 1 .. 1000 samples)."""

    reliability: Literal["reliable", "best_effort"] = "best_effort"
    depth: int = 1

    def __post_init__(self):
        if self.reliability not in RELIABILITIES:
            raise ParameterError("reliability", self.reliability, f"one of {list(RELIABILITIES)}")
        positive_int("depth", self.depth)
        if self.depth > 1000:
            raise ParameterError("depth", self.depth, "an integer in [1, 1000]")


def _reliable() -> QosConfig:
    return QosConfig("reliable", 1)


@dataclass(frozen=True)
class TopicsConfig:
    """ROS 2 topic names (absolute). Defaults: ros2_kortex + ros2_control (``joint_states``,
    ``arm_command``), a mecanum base driver (``base_command``, ``odometry``), ros2_control's
    force_torque_sensor_broadcaster named ``ft_sensor`` (``wrench``), ROS 2's ``/clock``."""

    joint_states: str = "/joint_states"
    odometry: str = "/odom"
    wrench: str = "/ft_sensor/wrench"
    base_command: str = "/cmd_vel"
    arm_command: str = "/forward_velocity_controller/commands"
    clock: str = "/clock"

    def __post_init__(self):
        names = {}
        for key in ("joint_states", "odometry", "wrench", "base_command", "arm_command", "clock"):
            value = check_topic_name(key, getattr(self, key))
            if value in names:
                raise ParameterError(key, value, f"a topic other than {names[value]}'s")
            names[value] = key


@dataclass(frozen=True)
class FramesConfig:
    """tf2 frame ids: ``odom`` and ``base`` (Odometry header / child frame; base drivers' usual
    ``odom`` and ``base_link``), ``wrench`` (the WrenchStamped frame, which must be the model's
    ``ft_sensor`` frame), ``joint_states`` (JointState header frame; ros2_control leaves it
    empty, so it is not checked). Received messages whose frame id differs from ``odom`` /
    ``base`` / ``wrench`` are dropped (and counted) when ``check`` is true."""

    odom: str = "odom"
    base: str = "base_link"
    wrench: str = "ft_sensor"
    check: bool = True

    def __post_init__(self):
        for key in ("odom", "base", "wrench"):
            check_frame_id(key, getattr(self, key))


@dataclass(frozen=True)
class QosTable:
    """QoS per topic (see the module docstring for the defaults and why)."""

    joint_states: QosConfig = field(default_factory=QosConfig)
    odometry: QosConfig = field(default_factory=QosConfig)
    wrench: QosConfig = field(default_factory=QosConfig)
    base_command: QosConfig = field(default_factory=_reliable)
    arm_command: QosConfig = field(default_factory=_reliable)
    clock: QosConfig = field(default_factory=QosConfig)

    def __post_init__(self):
        for key in ("joint_states", "odometry", "wrench", "base_command", "arm_command", "clock"):
            if not isinstance(getattr(self, key), QosConfig):
                raise ParameterError(key, getattr(self, key), "a QosConfig")


_GEN3_JOINTS = tuple(f"joint_{i}" for i in range(1, 8))


@dataclass(frozen=True)
class Ros2Config:
    """Everything the ROS 2 backend needs to find the robot's topics.

    domain_id : int
        ROS_DOMAIN_ID, 0 .. 232 (default 0, ROS 2's default).
    arm_joint_names : tuple of 7 str
        Gen3 joint names in the model's order (ros2_kortex without prefix: ``joint_1`` ..
        ``joint_7``); JointState entries are picked by name, and the Float64MultiArray command
        is written in this order.
    wrench_negate : bool
        True when the sensor driver reports the wrench the robot applies to the environment
        (then it is negated on reception; the project's convention is the wrench applied to the
        robot, in the sensor frame).
    use_sim_time : bool
        Follow ``/clock`` as ROS 2's ``use_sim_time`` does, in lock step with a simulator that
        waits for each command (``wmm-assist sim serve --lockstep``): the robot's time is the
        newest ``/clock``, and the control loop answers each new clock tick once (default False:
        the local wall clock and a fixed-rate loop).
    """

    domain_id: int = 0
    arm_joint_names: tuple[str, ...] = _GEN3_JOINTS
    topics: TopicsConfig = field(default_factory=TopicsConfig)
    frames: FramesConfig = field(default_factory=FramesConfig)
    qos: QosTable = field(default_factory=QosTable)
    wrench_negate: bool = False
    use_sim_time: bool = False

    def __post_init__(self):
        if not isinstance(self.use_sim_time, bool):
            raise ParameterError("use_sim_time", self.use_sim_time, "true or false")
        if (
            isinstance(self.domain_id, bool)
            or not isinstance(self.domain_id, int)
            or not 0 <= self.domain_id <= MAX_DOMAIN_ID
        ):
            raise ParameterError("domain_id", self.domain_id, f"an integer in [0, {MAX_DOMAIN_ID}]")
        names = self.arm_joint_names
        if (
            not isinstance(names, tuple)
            or len(names) != 7
            or not all(isinstance(n, str) and n for n in names)
            or len(set(names)) != 7
        ):
            raise ParameterError("arm_joint_names", names, "7 distinct non-empty joint names")


def ros2_config_from_mapping(mapping: dict, prefix: str = "") -> Ros2Config:
    """A :class:`Ros2Config` from a dict (a ``ros2`` sub-table is used when present)."""
    if isinstance(mapping, dict) and "ros2" in mapping:
        return from_mapping(Ros2Config, mapping["ros2"], f"{prefix}ros2")
    return from_mapping(Ros2Config, mapping, prefix)


def load_ros2_config(path: str | Path | None) -> Ros2Config:
    """Read a ``.toml``/``.yaml`` file into a :class:`Ros2Config` (``None``: the defaults).

    Raises
    ------
    ConfigError
        Its ``name`` is the dotted key (e.g. ``qos.wrench.reliability``), with the value given
        and the allowed values.
    """
    if path is None:
        return Ros2Config()
    data = load_config(path)
    try:
        return ros2_config_from_mapping(data)
    except ConfigError:
        raise
    except ParameterError as exc:  # pragma: no cover - from_mapping relabels these
        raise ConfigError(exc.name, exc.value, exc.allowed) from exc
