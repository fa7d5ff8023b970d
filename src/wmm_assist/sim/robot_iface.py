"""The narrow interface between tasks and a robot: read the sensors, send wheel and joint rates.

:class:`Robot` is what task code sees; :class:`SimRobot` implements it on the MuJoCo scene. A
driver for the real WMM implements the same two methods (and ``t``), so the tasks, controllers
and logs do not change when the simulator is swapped for hardware.

Limits applied to every command (whatever the controller asked): wheel-rate limit and
wheel-acceleration limit (scaled uniformly so the base twist keeps its direction), arm joint
velocity limits (scaled uniformly), joint position limits (the joint reference stops at them).
A command with NaN or inf is refused (:class:`ParameterError`) and nothing moves.

Emergency deceleration: a command with ``emergency=True`` asks for the base's protective stop.
:class:`SimRobot` then raises the wheel-acceleration limit to ``emergency_accel_limit``
(default :data:`EMERGENCY_DECEL` = 3 m/s^2 straight-line, a typical braking deceleration of a
mecanum base on indoor floors, against the normal 1 m/s^2 comfort limit) for that command, but
only while the command slows the wheels down (``|w_cmd| <= |w_now|``, max norm); a command that
speeds them up keeps the normal limit. A real driver maps the flag to the base's protective stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np

from ..robot.mecanum import MecanumKinematics
from ..robot.spec import ARM_VELOCITY_LIMITS
from ..validation import finite_array, positive
from .scene import Scene
from .sensor import SimulatedFTSensor, WrenchSample

GRAVITY = 9.81
#: Emergency (protective-stop) deceleration of the base, straight line (m/s^2), OURS.
EMERGENCY_DECEL = 3.0


@dataclass
class Command:
    """Wheel rates (4,) FL, FR, RL, RR in rad/s and arm joint rates (7,) in rad/s.

    ``emergency=True`` asks the base for its emergency deceleration while it slows down (module
    docstring); the default keeps the normal acceleration limit.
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


@dataclass(frozen=True)
class ServoConfig:
    """The simulated joint-velocity servo: integral gain on the position error (1/s)."""

    integral_gain: float = 1.0
    max_integral: float = 0.05  # rad


class SimRobot:
    """The WMM in the MuJoCo scene, driven by wheel and joint rates.

    Parameters
    ----------
    scene : Scene
    sensor : SimulatedFTSensor, optional
    emergency_decel : float
        Straight-line deceleration (m/s^2, > 0) a command with ``emergency=True`` may use;
        ``emergency_accel_limit = max(emergency_decel / wheel_radius, wheel_accel_limit)``
        (rad/s^2), never below the normal limit.
    """

    def __init__(
        self,
        scene: Scene,
        sensor: SimulatedFTSensor | None = None,
        emergency_decel: float = EMERGENCY_DECEL,
    ):
        self.scene = scene
        self.model, self.data = scene.model, scene.data
        self.sensor = sensor or SimulatedFTSensor(hardware=scene.config.spec.sensor)
        self.base = MecanumKinematics(scene.config.spec.base)
        self.servo = ServoConfig()
        self.wheel_speed_limit = scene.config.spec.base.wheel_speed_limit
        self.wheel_accel_limit = scene.config.spec.base.wheel_accel_limit
        radius = scene.config.spec.base.wheel_radius
        self.emergency_accel_limit = max(
            positive("emergency_decel", emergency_decel) / radius, self.wheel_accel_limit
        )
        self.arm_speed_limits = np.asarray(ARM_VELOCITY_LIMITS)
        m = self.model
        self._qlo = np.full(7, -np.inf)
        self._qhi = np.full(7, np.inf)
        for i in range(7):
            j = m.joint(f"joint_{i + 1}")
            if j.limited[0]:
                self._qlo[i], self._qhi[i] = j.range
        self._tool_site = scene.site["tool"]
        self._sensor_site = scene.site["ft_sensor"]
        self._tool_body = scene.body["tool"]
        self._vel6 = np.zeros(6)
        self._zero3 = np.zeros(3)
        self.reset(np.zeros(10))

    # -- life cycle ----------------------------------------------------------------------------
    def reset(self, q0, seed: int | None = 0) -> None:
        q0 = finite_array("q0", q0, (10,))
        d = self.data
        self.scene.set_payload(0.0)  # every run starts without a payload
        mujoco.mj_resetData(self.model, d)
        d.qpos[:10] = q0
        self._q_ref = q0[3:].copy()
        self._integral = np.zeros(7)
        self._wheel_cmd = np.zeros(4)
        self._wheel_now = np.zeros(4)
        self._emergency = False
        self._arm_cmd = np.zeros(7)
        d.ctrl[:3] = 0.0
        mujoco.mj_forward(self.model, d)
        # start with the servo's integral holding the arm's weight (as a real arm that was already
        # standing still), so that the run does not begin with a sag transient
        kp = self.model.actuator_gainprm[3:10, 0]
        tau_g = d.qfrc_bias[self.scene.arm_dof]
        self._integral = np.clip(tau_g / kp, -self.servo.max_integral, self.servo.max_integral)
        d.ctrl[3:10] = self._q_ref + self._integral
        mujoco.mj_forward(self.model, d)
        self.sensor.reset(seed)
        self._sample_sensor()

    @property
    def t(self) -> float:
        return float(self.data.time)

    # -- commands ------------------------------------------------------------------------------
    def send(self, command: Command) -> None:
        w = finite_array("command.wheel_rates", command.wheel_rates, (4,))
        a = finite_array("command.arm_rates", command.arm_rates, (7,))
        peak = float(np.max(np.abs(w)))
        if peak > self.wheel_speed_limit:
            w = w * (self.wheel_speed_limit / peak)
        ratio = float(np.max(np.abs(a) / self.arm_speed_limits))
        if ratio > 1.0:
            a = a / ratio
        self._wheel_cmd = w
        self._arm_cmd = a
        self._emergency = bool(command.emergency)

    def advance(self, dt: float, n_steps: int) -> None:
        """Hold the current command for ``n_steps`` physics steps of ``dt`` (external forces
        already set by :meth:`apply_force`)."""
        d = self.data
        # wheel acceleration limit, uniform scaling keeps the twist direction
        dw = self._wheel_cmd - self._wheel_now
        limit = self.wheel_accel_limit
        if self._emergency and np.abs(self._wheel_cmd).max() <= np.abs(self._wheel_now).max():
            limit = self.emergency_accel_limit  # a protective stop: only while slowing down
        step = limit * dt * n_steps
        peak = float(np.abs(dw).max())
        if peak > step:
            self._wheel_now = self._wheel_now + dw * (step / peak)
        elif peak > 0.0:
            self._wheel_now = self._wheel_cmd.copy()
        twist = self.base.F @ self._wheel_now
        yaw = float(d.qpos[2])
        c, s = math.cos(yaw), math.sin(yaw)
        d.ctrl[0] = c * twist[0] - s * twist[1]
        d.ctrl[1] = s * twist[0] + c * twist[1]
        d.ctrl[2] = twist[2]
        h = dt * n_steps
        self._q_ref = np.clip(self._q_ref + self._arm_cmd * h, self._qlo, self._qhi)
        err = self._q_ref - d.qpos[3:10]
        g = self.servo
        self._integral = np.clip(
            self._integral + g.integral_gain * err * h, -g.max_integral, g.max_integral
        )
        d.ctrl[3:10] = self._q_ref + self._integral
        mujoco.mj_step(self.model, d, nstep=n_steps)
        if self.sensor.wants_sample(d.time):
            self._sample_sensor()

    # -- sensing -------------------------------------------------------------------------------
    def _sample_sensor(self) -> None:
        d = self.data
        fa, ta = self.scene.sensor_adr
        raw = np.concatenate((d.sensordata[fa : fa + 3], d.sensordata[ta : ta + 3]))
        # MuJoCo: wrench of the parent on the tool side; ours: wrench applied to the robot
        self.sensor.sample(float(d.time), -raw)

    def point_state(self, site: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and linear velocity (3,) of a site."""
        sid = self.scene.site[site]
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_SITE, sid, self._vel6, 0
        )
        return self.data.site_xpos[sid].copy(), self._vel6[3:].copy()

    def tool_weight_wrench_world(self) -> np.ndarray:
        """The end-effector's own weight as a wrench at the sensor origin, world frame (6,)."""
        d = self.data
        b = self._tool_body
        f = np.array([0.0, 0.0, -GRAVITY * float(self.model.body_mass[b])])
        rx, ry, _ = (d.xipos[b] - d.site_xpos[self._sensor_site]).tolist()
        return np.array([0.0, 0.0, f[2], ry * f[2], -rx * f[2], 0.0])

    def read(self) -> RobotState:
        d = self.data
        t = float(d.time)
        sample = self.sensor.read(t)
        R_s = d.site_xmat[self._sensor_site].reshape(3, 3).copy()
        ww = None
        if sample is not None:
            ww = np.concatenate((R_s @ sample.wrench[:3], R_s @ sample.wrench[3:]))
            ww -= self.tool_weight_wrench_world()
        mujoco.mj_objectVelocity(
            self.model, d, mujoco.mjtObj.mjOBJ_SITE, self._tool_site, self._vel6, 0
        )
        return RobotState(
            t=t,
            q=d.qpos[:10].copy(),
            q_dot=d.qvel[:10].copy(),
            wheel_rates=self._wheel_now.copy(),
            arm_torque=d.actuator_force[3:10].copy(),
            wrench=sample,
            wrench_world=ww,
            sensor_rot=R_s,
            tool_pos=d.site_xpos[self._tool_site].copy(),
            tool_rot=d.site_xmat[self._tool_site].reshape(3, 3).copy(),
            tool_vel=np.concatenate((self._vel6[3:], self._vel6[:3])),
        )

    def apply_force(self, site: str, force: np.ndarray) -> None:
        """Add a world force (3,) acting at a site to its body's external wrench.

        It goes into ``xfrc_applied`` (not ``qfrc_applied``) so that MuJoCo's force/torque sensor
        sees it, as the real sensor sees a person's push."""
        sid = self.scene.site[site]
        d = self.data
        b = self.model.site_bodyid[sid]
        fx, fy, fz = float(force[0]), float(force[1]), float(force[2])
        rx, ry, rz = (d.site_xpos[sid] - d.xipos[b]).tolist()
        w = d.xfrc_applied[b]
        w[0] += fx
        w[1] += fy
        w[2] += fz
        w[3] += ry * fz - rz * fy
        w[4] += rz * fx - rx * fz
        w[5] += rx * fy - ry * fx

    def clear_forces(self) -> None:
        self.data.xfrc_applied[:] = 0.0
