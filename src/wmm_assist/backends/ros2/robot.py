"""The WMM over ROS 2 topics, behind the :class:`wmm_assist.core.types.Robot` protocol.

:meth:`Ros2Robot.read` assembles a :class:`~wmm_assist.core.types.RobotState` from the newest
``JointState`` (arm), ``Odometry`` (base) and ``WrenchStamped`` (F/T sensor) received;
:meth:`Ros2Robot.send` publishes the base ``Twist`` (the body twist of the four wheel rates by
the mecanum forward kinematics F of :mod:`wmm_assist.robot.mecanum`) and the seven arm rates as
a ``Float64MultiArray``.

What the fields mean (as in :class:`wmm_assist.backends.sim.SimRobot`):

- ``q`` = [x, y, yaw (odom), q_1 .. q_7], ``q_dot`` = [world base velocity, joint rates];
- ``wheel_rates``: the wheel rates that realise the odometry twist (inverse kinematics; the
  base's own wheel encoders are not on these topics);
- ``arm_torque``: JointState efforts (NaN when the driver sends none);
- ``wrench``: the newest F/T sample (stamp = its header stamp, sensor frame, the wrench applied
  to the robot; ``out_of_range`` when a component reaches the sensor's range), or None before
  the first sample or when samples were dropped for a wrong frame id; ``wrench_world``: it in
  the world frame at the sensor origin minus the end-effector's weight (model masses);
- ``sensor_rot``, ``tool_pos``, ``tool_rot``, ``tool_vel``: the arm kinematics
  (:class:`wmm_assist.robot.model.WmmModel`) at ``q`` and ``q_dot``.

Simulated time (``config.use_sim_time``, with ``wmm-assist sim serve --lockstep``): ``t`` is the
newest ``/clock``; :meth:`Ros2Robot.wait_for_tick` waits (bounded) for a clock tick not yet
answered whose JointState and Odometry have arrived, and :meth:`Ros2Robot.send` answers each
tick once: a second command in the same tick first waits for the next tick (so that the
simulator, which advances on each answer, and the controller stay one answer per tick).

Staleness is for the caller to judge: ``t`` is the local clock (``time.time`` by default, the
clock ROS stamps use) or, with ``time_source="joint_states"``, the newest JointState stamp (a
robot or served simulator on its own clock); :meth:`Ros2Robot.stamps` gives each topic's newest
stamp. Until a JointState and an Odometry have arrived, :meth:`read` raises
:class:`StateUnavailable`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Literal

import numpy as np

from ...core.constants import GRAVITY
from ...core.errors import ParameterError, WmmAssistError
from ...core.types import Command, RobotState, WrenchSample
from ...core.validation import finite_array, positive
from ...robot.model import WmmModel
from ...robot.spec import ARM_VELOCITY_LIMITS
from . import convert
from .config import Ros2Config
from .messages import Clock, Float64MultiArray, JointState, Odometry, Twist, WrenchStamped
from .transport import Node, wait_until


class StateUnavailable(WmmAssistError):
    """No JointState or no Odometry has been received yet (the message names which)."""


class Ros2Robot:
    """A WMM that speaks the topics of a :class:`Ros2Config`.

    Parameters
    ----------
    config : Ros2Config
    model : WmmModel, optional
        The arm kinematics and end-effector masses (default ``WmmModel()``, the walker handle).
    node : Node, optional
        A DDS participant to use (default: a new one in ``config.domain_id``, closed by
        :meth:`close`).
    config_xml : str, optional
        Cyclone configuration for a new node (default: ``CYCLONEDDS_URI``).
    clock : callable
        Local time in s (default ``time.time``).
    time_source : 'clock' or 'joint_states'
        What ``t`` reports without ``use_sim_time`` (see the module docstring).
    use_sim_time : bool, optional
        Follow ``/clock`` (default: ``config.use_sim_time``).
    tick_timeout_s : float
        Wall s that :meth:`send` waits for a new tick in sim-time mode (> 0; default 0.1).
    """

    def __init__(
        self,
        config: Ros2Config | None = None,
        model: WmmModel | None = None,
        *,
        node: Node | None = None,
        config_xml: str | None = None,
        clock: Callable[[], float] = time.time,
        time_source: Literal["clock", "joint_states"] = "clock",
        use_sim_time: bool | None = None,
        tick_timeout_s: float = 0.1,
    ):
        if time_source not in ("clock", "joint_states"):
            raise ParameterError("time_source", time_source, "'clock' or 'joint_states'")
        self.config = config = config or Ros2Config()
        self.model = model or WmmModel()
        self.kinematics = self.model.base
        self._clock = clock
        self._time_source = time_source
        self._own_node = node is None
        self.node = node or Node(config.domain_id, config_xml)
        tp, qos = config.topics, config.qos
        self._js = self.node.reader(tp.joint_states, JointState, qos.joint_states)
        self._odom = self.node.reader(tp.odometry, Odometry, qos.odometry)
        self._ft = self.node.reader(tp.wrench, WrenchStamped, qos.wrench)
        self._twist = self.node.writer(tp.base_command, Twist, qos.base_command)
        self._rates = self.node.writer(tp.arm_command, Float64MultiArray, qos.arm_command)
        self.use_sim_time = config.use_sim_time if use_sim_time is None else bool(use_sim_time)
        self.tick_timeout_s = positive("tick_timeout_s", tick_timeout_s)
        self._clock_reader = None
        if self.use_sim_time:
            self._clock_reader = self.node.reader(tp.clock, Clock, qos.clock)
            self._waiter = self.node.waiter(self._clock_reader, self._js, self._odom)
        #: sim time: the newest /clock (s), the tick last answered, commands per tick
        self.sim_time: float | None = None
        self.answered: float | None = None
        self.late_commands = 0
        sensor = self.model.spec.sensor
        self._ft_range = np.array([*sensor.force_range, *sensor.torque_range])
        mj = self.model.mj_model
        self._tool_body = mj.body("tool").id
        self._tool_mass = float(mj.body_mass[self._tool_body])
        self._arm_limits = np.asarray(ARM_VELOCITY_LIMITS, dtype=float)
        self._wheel_limit = self.model.spec.base.wheel_speed_limit
        #: messages dropped per topic (wrong joint names/lengths, wrong frame id)
        self.dropped = {"joint_states": 0, "odometry": 0, "wrench": 0}
        self._arm: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._base: tuple[float, np.ndarray, np.ndarray] | None = None
        self._wrench: WrenchSample | None = None
        self.closed = False

    # -- receiving ----------------------------------------------------------------------------
    def poll(self) -> None:
        """Take every message that arrived; keep the newest valid one of each topic."""
        frames = self.config.frames
        for msg in self._js.poll():
            picked = convert.pick_joints(msg, self.config.arm_joint_names)
            if picked is None:
                self.dropped["joint_states"] += 1
                continue
            self._arm = (convert.from_time(msg.header.stamp), *picked)
        for msg in self._odom.poll():
            if frames.check and (
                msg.header.frame_id != frames.odom or msg.child_frame_id != frames.base
            ):
                self.dropped["odometry"] += 1
                continue
            pose, twist = convert.base_pose_twist(msg)
            self._base = (convert.from_time(msg.header.stamp), pose, twist)
        for msg in self._ft.poll():
            if frames.check and msg.header.frame_id != frames.wrench:
                self.dropped["wrench"] += 1
                continue
            w = convert.wrench_of(msg)
            if self.config.wrench_negate:
                w = -w
            oor = bool(np.any(np.abs(w) >= self._ft_range))
            self._wrench = WrenchSample(convert.from_time(msg.header.stamp), w, oor)
        if self._clock_reader is not None:
            for msg in self._clock_reader.poll():
                t = convert.from_time(msg.clock)
                if self.sim_time is None or t > self.sim_time:
                    self.sim_time = t

    def _tick_ready(self) -> bool:
        """Sim time: a tick not yet answered, with its JointState and Odometry here."""
        self.poll()
        t = self.sim_time
        if t is None or (self.answered is not None and t <= self.answered):
            return False
        return (
            self._arm is not None
            and self._base is not None
            and self._arm[0] >= t - 1e-9
            and self._base[0] >= t - 1e-9
        )

    def wait_for_tick(self, timeout: float | None = None) -> bool:
        """Sim time: wait up to ``timeout`` wall s (default ``tick_timeout_s``) for a new clock
        tick with its state; True when there is one (always True without sim time)."""
        if not self.use_sim_time:
            return True
        end = time.monotonic() + (self.tick_timeout_s if timeout is None else float(timeout))
        while not self._tick_ready():
            left = end - time.monotonic()
            if left <= 0.0:
                return False
            self._waiter.wait(min(left, 0.05))
        return True

    def ready(self) -> bool:
        """True once a JointState and an Odometry (and with sim time a ``/clock``) arrived."""
        self.poll()
        clock_ok = not self.use_sim_time or self.sim_time is not None
        return self._arm is not None and self._base is not None and clock_ok

    def wait_until_ready(self, timeout: float) -> bool:
        """Poll until :meth:`ready` or ``timeout`` s (wall clock) pass; returns :meth:`ready`."""
        return wait_until(self.ready, timeout)

    def stamps(self) -> dict[str, float | None]:
        """The newest stamp (s) per sensor topic, None when nothing has arrived."""
        return {
            "joint_states": None if self._arm is None else self._arm[0],
            "odometry": None if self._base is None else self._base[0],
            "wrench": None if self._wrench is None else self._wrench.stamp,
        }

    @property
    def t(self) -> float:
        if self.use_sim_time:
            self.poll()
            if self.sim_time is None:
                raise StateUnavailable(f"no Clock on {self.config.topics.clock} yet")
            return self.sim_time
        if self._time_source == "joint_states":
            self.poll()
            if self._arm is None:
                raise StateUnavailable(f"no JointState on {self.config.topics.joint_states} yet")
            return self._arm[0]
        return float(self._clock())

    def read(self) -> RobotState:
        self.poll()
        missing = [
            topic
            for topic, got in (
                (self.config.topics.joint_states, self._arm),
                (self.config.topics.odometry, self._base),
            )
            if got is None
        ]
        if missing:
            raise StateUnavailable(f"no message received yet on {', '.join(missing)}")
        t = self.t
        _, qa, dqa, tau = self._arm
        _, pose, twist = self._base
        kin = self.kinematics
        yaw = float(pose[2])
        q = np.concatenate((pose, qa))
        q_dot = np.concatenate((kin.body_to_world(yaw, twist), dqa))
        wheel_rates = kin.wheel_rates(twist)
        model = self.model
        J = model.jacobian_q(q, "tool")
        tool_vel = J @ q_dot
        tool_pos, tool_rot = model.fk(q, "tool")
        sensor_pos, sensor_rot = model.fk(q, "ft_sensor")  # leaves the model's data at q
        sample = self._wrench
        ww = None
        if sample is not None:
            f = sensor_rot @ sample.wrench[:3]
            tau_s = sensor_rot @ sample.wrench[3:]
            # the end-effector's weight at the sensor origin: fz at lever (rx, ry)
            fz = -GRAVITY * self._tool_mass
            rx, ry, _ = model.mj_data.xipos[self._tool_body] - sensor_pos
            ww = np.array([f[0], f[1], f[2] - fz, tau_s[0] - ry * fz, tau_s[1] + rx * fz, tau_s[2]])
        return RobotState(
            t,
            q,
            q_dot,
            wheel_rates,
            tau.copy(),
            sample,
            ww,
            sensor_rot,
            tool_pos,
            tool_rot,
            tool_vel,
        )

    # -- commanding ---------------------------------------------------------------------------
    def send(self, command: Command) -> None:
        """Publish the command: base Twist = F @ wheel rates, arm rates as Float64MultiArray.

        Rates are scaled uniformly to the wheel-speed limit and the arm joint velocity limits
        first (as :class:`~wmm_assist.backends.sim.SimRobot` does); NaN or inf is refused
        (:class:`ParameterError`) and nothing is published. ``command.emergency`` has no ROS 2
        message: the base driver's own deceleration limit applies (see docs/hardware.md).
        """
        w = finite_array("command.wheel_rates", command.wheel_rates, (4,))
        a = finite_array("command.arm_rates", command.arm_rates, (7,))
        peak = float(np.max(np.abs(w)))
        if peak > self._wheel_limit:
            w = w * (self._wheel_limit / peak)
        ratio = float(np.max(np.abs(a) / self._arm_limits))
        if ratio > 1.0:
            a = a / ratio
        if self.use_sim_time:
            self.poll()
            if self.answered is not None and self.sim_time is not None:
                if self.sim_time <= self.answered and not self.wait_for_tick():
                    self.late_commands += 1  # no new tick: sent all the same
            self.answered = self.sim_time
        self._twist.publish(convert.planar_twist(self.kinematics.body_twist(w)))
        self._rates.publish(convert.joint_rates(a))

    def stop(self) -> None:
        """Publish a zero command."""
        self.send(Command.stop())

    def matched(self) -> dict[str, int]:
        """Matched remote endpoints per topic (0: nobody there yet)."""
        return {
            "joint_states": self._js.matched(),
            "odometry": self._odom.matched(),
            "wrench": self._ft.matched(),
            "base_command": self._twist.matched(),
            "arm_command": self._rates.matched(),
            **({"clock": self._clock_reader.matched()} if self._clock_reader is not None else {}),
        }

    def close(self, stop: bool = True) -> None:
        """Send a zero command (``stop``), then close the node if this robot made it."""
        if self.closed:
            return
        if stop:
            self.stop()
        self.closed = True
        if self._own_node:
            self.node.close()

    def __enter__(self) -> Ros2Robot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
