"""The robot's log columns: one row per control tick, the same in the simulator and on hardware.

:data:`ROBOT_COLUMNS` are the names (units and frames: :mod:`wmm_assist.io.schema`,
``docs/recording-schema.md``); :func:`robot_values` gives one row's values from a
:class:`~wmm_assist.core.types.RobotState` and the command sent with it.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.types import Command, RobotState

#: The robot's columns of every log, in order (units: recording schema, docs/recording-schema.md)
ROBOT_COLUMNS = (
    "t", "base_x", "base_y", "base_yaw", "base_vx", "base_vy", "base_wz",
    *(f"joint_{i}" for i in range(1, 8)),
    *(f"tau_{i}" for i in range(1, 8)),
    "wheel_FL", "wheel_FR", "wheel_RL", "wheel_RR",
    *(f"cmd_joint_{i}" for i in range(1, 8)),
    "tool_x", "tool_y", "tool_z", "tool_vx", "tool_vy", "tool_vz",
    "fx", "fy", "fz", "tx", "ty", "tz",
)  # fmt: skip

_NAN6 = np.full(6, np.nan)


def robot_values(s: RobotState, cmd: Command) -> list[float]:
    """The values of :data:`ROBOT_COLUMNS` for one row, in order (a list of floats).

    ``wheel_*`` and ``cmd_joint_*`` are the wheel and arm rates of ``cmd`` (rad/s, as sent);
    the base velocity is given in the base frame (as in a ROS Odometry twist); ``fx..tz`` are
    ``s.wrench_world`` (NaN without a sample).
    """
    q, qd = s.q, s.q_dot
    x, y, yaw = q[:3].tolist()
    vx, vy, wz = qd[:3].tolist()
    c, sn = math.cos(yaw), math.sin(yaw)
    w = s.wrench_world if s.wrench_world is not None else _NAN6
    values = [s.t, x, y, yaw, c * vx + sn * vy, -sn * vx + c * vy, wz]
    values += q[3:].tolist()
    values += s.arm_torque.tolist()
    values += np.asarray(cmd.wheel_rates, dtype=float).tolist()
    values += np.asarray(cmd.arm_rates, dtype=float).tolist()
    values += s.tool_pos.tolist()
    values += s.tool_vel[:3].tolist()
    values += w.tolist()
    return values
