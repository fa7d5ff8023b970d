"""The types every floor shares: what a robot reports, what it is told, and who tells it.

- :class:`WrenchSample`: one F/T sensor output (sensor frame, the wrench applied to the robot).
- :class:`RobotState`: what a robot reports at one instant.
- :class:`Command`: the one robot command, wheel rates (4,) and arm joint rates (7,), rad/s.
- :class:`Robot`: the protocol a backend implements (``t``, ``read()``, ``send()``); the
  simulator (:mod:`wmm_assist.backends.sim`) and a real driver both implement it.
- :class:`Controller`: anything with ``step(dt, state) -> Command``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


@dataclass
class WrenchSample:
    """One sensor output: time stamp (s) of the measurement, wrench (6,) in the sensor frame
    [f (N), tau (Nm)], and whether the sensor flagged it out of range."""

    stamp: float
    wrench: np.ndarray
    out_of_range: bool = False


@dataclass
class Command:
    """Wheel rates (4,) FL, FR, RL, RR in rad/s and arm joint rates (7,) in rad/s.

    ``emergency=True`` asks the base for its emergency deceleration
    (:data:`wmm_assist.safety.limits.EMERGENCY_DECEL`) while it slows down; a backend maps it to
    the base's protective stop. The default keeps the normal acceleration limit.
    """

    wheel_rates: np.ndarray = field(default_factory=lambda: np.zeros(4))
    arm_rates: np.ndarray = field(default_factory=lambda: np.zeros(7))
    emergency: bool = False

    @classmethod
    def stop(cls) -> Command:
        return cls()

    @classmethod
    def from_v(cls, v) -> Command:
        """From the WMM input v = [v_p (4), v_m (7)] of eq 1."""
        v = np.asarray(v, dtype=float)
        return cls(v[:4].copy(), v[4:].copy())


@dataclass
class RobotState:
    """What the robot reports at time ``t`` (s).

    q (10,) and q_dot (10,): base pose/velocity in the world and arm joints; wheel_rates (4,)
    executed; arm_torque (7,) Nm; wrench: the newest F/T sample (sensor frame, the wrench applied
    to the robot) or None; wrench_world (6,): that sample in the world frame, taken at the
    sensor origin, with the end-effector's own weight removed; sensor_rot (3, 3); tool_pos (3,),
    tool_rot (3, 3), tool_vel (6,) [linear, angular] in the world.
    """

    t: float
    q: np.ndarray
    q_dot: np.ndarray
    wheel_rates: np.ndarray
    arm_torque: np.ndarray
    wrench: WrenchSample | None
    wrench_world: np.ndarray | None
    sensor_rot: np.ndarray
    tool_pos: np.ndarray
    tool_rot: np.ndarray
    tool_vel: np.ndarray


class Robot(Protocol):
    """What a task needs from a robot, simulated or real."""

    @property
    def t(self) -> float: ...

    def read(self) -> RobotState: ...

    def send(self, command: Command) -> None: ...


class Controller(Protocol):
    """Anything with ``step(dt, state) -> Command``; ``signals()`` (optional) adds log columns."""

    def step(self, dt: float, state: RobotState) -> Command: ...
