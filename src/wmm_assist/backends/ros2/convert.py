"""Between the ROS 2 messages and the project's arrays: stamps, joint states, odometry, wrenches,
twists, joint-rate arrays and the simulated clock.

Conventions: time stamps in s (float) <-> ``builtin_interfaces/Time`` (sec, nanosec in
[0, 1e9)); planar base pose [x, y, yaw] (m, m, rad) in the odom frame <-> ``Pose`` (z = 0,
quaternion about z); base twist [v_x, v_y, omega_z] in the base frame {b} <-> ``Twist`` (the
other three components zero); wrench (6,) [f (N), tau (Nm)] <-> ``Wrench``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ...core.errors import ParameterError
from .messages import (
    Clock,
    Float64MultiArray,
    Header,
    JointState,
    Odometry,
    Point,
    Pose,
    PoseWithCovariance,
    Quaternion,
    Time,
    Twist,
    TwistWithCovariance,
    Vector3,
    Wrench,
    WrenchStamped,
)

_NS = 1_000_000_000


def to_time(stamp: float) -> Time:
    """A stamp in s -> ``Time`` (rounded to the nearest ns; sec within int32)."""
    if not math.isfinite(stamp):
        raise ParameterError("stamp", stamp, "a finite time in s")
    ns = round(stamp * _NS)
    sec, nanosec = divmod(ns, _NS)
    if not -(2**31) <= sec < 2**31:
        raise ParameterError("stamp", stamp, "a time within int32 seconds")
    return Time(sec=int(sec), nanosec=int(nanosec))


def from_time(t: Time) -> float:
    """``Time`` -> s."""
    return t.sec + t.nanosec * 1e-9


def clock(stamp: float) -> Clock:
    """The ``/clock`` message of simulated time ``stamp`` (s)."""
    return Clock(clock=to_time(stamp))


def header(stamp: float, frame_id: str = "") -> Header:
    return Header(stamp=to_time(stamp), frame_id=frame_id)


# -- arm -------------------------------------------------------------------------------------
def joint_state(
    stamp: float, names: Sequence[str], position, velocity, effort, frame_id: str = ""
) -> JointState:
    """A JointState with one entry per name (arrays of len(names); effort may be empty)."""
    return JointState(
        header=header(stamp, frame_id),
        name=list(names),
        position=_floats(position),
        velocity=_floats(velocity),
        effort=_floats(effort),
    )


def pick_joints(msg: JointState, names: Sequence[str]) -> tuple[np.ndarray, ...] | None:
    """(position (n,), velocity (n,), effort (n,)) of ``names`` from a JointState, or None when
    a name is missing or position/velocity do not have one value per name. A missing effort
    (empty array, as some drivers send) gives NaN efforts."""
    n = len(msg.name)
    if len(msg.position) != n or len(msg.velocity) != n:
        return None
    index = {name: i for i, name in enumerate(msg.name)}
    try:
        idx = [index[name] for name in names]
    except KeyError:
        return None
    pos = np.asarray(msg.position, dtype=float)[idx]
    vel = np.asarray(msg.velocity, dtype=float)[idx]
    if len(msg.effort) == n:
        eff = np.asarray(msg.effort, dtype=float)[idx]
    else:
        eff = np.full(len(names), np.nan)
    return pos, vel, eff


def joint_rates(values) -> Float64MultiArray:
    """The forward (velocity) controller's command: one rate per joint, layout left empty (as
    ros2_control's forward_command_controller expects)."""
    return Float64MultiArray(data=_floats(values))


def rates_of(msg: Float64MultiArray, n: int) -> np.ndarray | None:
    """The ``n`` rates of a Float64MultiArray, or None when the length is not ``n`` or a value is
    not finite."""
    if len(msg.data) != n:
        return None
    v = np.asarray(msg.data, dtype=float)
    return v if np.isfinite(v).all() else None


# -- base ------------------------------------------------------------------------------------
def yaw_quaternion(yaw: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def yaw_of(q: Quaternion) -> float:
    """The rotation about z of a quaternion (the yaw of a ZYX decomposition), rad."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def odometry(
    stamp: float, pose, twist, frame_id: str = "odom", child_frame_id: str = "base_link"
) -> Odometry:
    """Odometry of a planar base: pose [x, y, yaw] in ``frame_id``, twist [v_x, v_y, omega_z] in
    ``child_frame_id`` (ROS convention); covariances zero (unknown)."""
    x, y, yaw = (float(v) for v in pose)
    vx, vy, wz = (float(v) for v in twist)
    return Odometry(
        header=header(stamp, frame_id),
        child_frame_id=child_frame_id,
        pose=PoseWithCovariance(
            pose=Pose(position=Point(x=x, y=y, z=0.0), orientation=yaw_quaternion(yaw))
        ),
        twist=TwistWithCovariance(twist=planar_twist((vx, vy, wz))),
    )


def base_pose_twist(msg: Odometry) -> tuple[np.ndarray, np.ndarray]:
    """([x, y, yaw], [v_x, v_y, omega_z]) of an Odometry (twist in the child frame)."""
    p = msg.pose.pose
    t = msg.twist.twist
    pose = np.array([p.position.x, p.position.y, yaw_of(p.orientation)])
    return pose, np.array([t.linear.x, t.linear.y, t.angular.z])


def planar_twist(twist) -> Twist:
    """Twist from a base twist [v_x, v_y, omega_z] (m/s, m/s, rad/s)."""
    vx, vy, wz = (float(v) for v in twist)
    return Twist(linear=Vector3(x=vx, y=vy, z=0.0), angular=Vector3(x=0.0, y=0.0, z=wz))


def twist_of(msg: Twist) -> np.ndarray | None:
    """[v_x, v_y, omega_z] of a Twist, or None when one of them is not finite (the other three
    components are ignored: a planar base cannot follow them)."""
    v = np.array([msg.linear.x, msg.linear.y, msg.angular.z])
    return v if np.isfinite(v).all() else None


# -- F/T sensor ------------------------------------------------------------------------------
def wrench_stamped(stamp: float, wrench, frame_id: str) -> WrenchStamped:
    f0, f1, f2, t0, t1, t2 = (float(v) for v in wrench)
    return WrenchStamped(
        header=header(stamp, frame_id),
        wrench=Wrench(force=Vector3(x=f0, y=f1, z=f2), torque=Vector3(x=t0, y=t1, z=t2)),
    )


def wrench_of(msg: WrenchStamped) -> np.ndarray:
    """(6,) [f_x, f_y, f_z, tau_x, tau_y, tau_z] of a WrenchStamped (not checked: NaN stays NaN,
    for the safety layer to see)."""
    f, t = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).reshape(-1)]
