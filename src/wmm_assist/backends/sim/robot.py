"""The narrow interface between tasks and a robot: read the sensors, send wheel and joint rates.

:class:`Robot` is what task code sees; :class:`SimRobot` implements it on the MuJoCo scene. A
driver for the real WMM implements the same two methods (and ``t``), so the tasks, controllers
and logs do not change when the simulator is swapped for hardware.

Limits applied to every command (whatever the controller asked): wheel-rate limit and
wheel-acceleration limit (scaled uniformly so the base twist keeps its direction), arm joint
velocity limits (scaled uniformly), joint position limits (the joint reference stops at them).
A command with NaN or inf is refused (:class:`ParameterError`) and nothing moves.

Emergency deceleration: a command with ``emergency=True`` asks for the base's protective stop.
:class:`SimRobot` then raises the wheel-acceleration limit to :meth:`SimRobot.protective_decel`
(default :data:`EMERGENCY_DECEL` = 6.5 m/s^2 straight-line, against the normal 1 m/s^2 comfort
limit, lowered to the tip-over deceleration of the present pose and payload over
``tip_margin``) for that command, but only while the command slows the wheels down
(``|w_cmd| <= |w_now|``, max norm); a command that speeds them up keeps the normal limit. A real
driver maps the flag to the base's protective stop.

Command watchdog (:mod:`wmm_assist.runtime.watchdog`): with no new :meth:`SimRobot.send` for more
than ``watchdog.timeout_s`` (default 50 ms) of simulated time, the robot replaces the held
command by a zero command with ``emergency=True`` (a protective stop of the base, the arm's rates
zero) within one physics step of the deadline, flags it (``robot.watchdog.tripped``) and records
an event; the next command resumes. A controller sending every 10 ms never trips it.
"""

from __future__ import annotations

import math
from operator import sub, truediv

import mujoco
import numpy as np

from ...core.constants import GRAVITY
from ...core.errors import ParameterError
from ...core.types import Command, RobotState
from ...core.validation import finite_array, positive
from ...robot.mecanum import MecanumKinematics
from ...robot.spec import ARM_VELOCITY_LIMITS
from ...robot.tipping import TIP_MARGIN, tip_over_decel
from ...runtime.watchdog import DEFAULT_WATCHDOG, CommandWatchdog, WatchdogConfig
from ...safety.limits import EMERGENCY_DECEL
from ...sim.scene import Scene
from ...sim.sensor import SimulatedFTSensor
from .servo import ServoConfig

_SITE = mujoco.mjtObj.mjOBJ_SITE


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
    watchdog : WatchdogConfig or None
        The command watchdog (default: 50 ms, emergency stop); None turns it off.
    tip_margin : float
        The protective stop decelerates at most at the tip-over deceleration over this margin
        (:func:`~wmm_assist.robot.tipping.tip_over_decel`, default :data:`TIP_MARGIN` = 1.2);
        see :meth:`protective_decel`.
    servo : ServoConfig
        The arm's joint servo (default :class:`ServoConfig`).

    Attributes
    ----------
    watchdog : CommandWatchdog or None
        Its state: ``tripped``, ``trips``, ``events`` (simulated time).
    """

    def __init__(
        self,
        scene: Scene,
        sensor: SimulatedFTSensor | None = None,
        emergency_decel: float = EMERGENCY_DECEL,
        watchdog: WatchdogConfig | None = DEFAULT_WATCHDOG,
        tip_margin: float = TIP_MARGIN,
        servo: ServoConfig | None = None,
    ):
        self.scene = scene
        self.model, self.data = scene.model, scene.data
        self.sensor = sensor or SimulatedFTSensor(hardware=scene.config.spec.sensor)
        self.base = MecanumKinematics(scene.config.spec.base)
        m = self.model
        kp = m.actuator_gainprm[3:10, 0]
        self._torque_error = (m.actuator_forcerange[3:10, 1] / kp).tolist()  # rad
        self._kv_kp = (-m.actuator_biasprm[3:10, 2] / kp).tolist()  # s: the damping's error
        self.servo = ServoConfig() if servo is None else servo
        self.wheel_speed_limit = scene.config.spec.base.wheel_speed_limit
        self.wheel_accel_limit = scene.config.spec.base.wheel_accel_limit
        radius = self._radius = scene.config.spec.base.wheel_radius
        self.emergency_accel_limit = max(
            positive("emergency_decel", emergency_decel) / radius, self.wheel_accel_limit
        )
        self.tip_margin = positive("tip_margin", tip_margin)
        self._base_body = scene.body["base"]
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
        # cached views of the MjData arrays used on every step (MjData is never reallocated)
        d = self.data
        self._qpos = d.qpos
        self._qpos10 = d.qpos[:10]
        self._qvel10 = d.qvel[:10]
        self._qpos_arm = d.qpos[3:10]
        self._qvel_arm = d.qvel[3:10]
        self._ctrl = d.ctrl
        self._ctrl_arm = d.ctrl[3:10]
        self._act_arm = d.actuator_force[3:10]
        self._xfrc = d.xfrc_applied
        self._sensordata = d.sensordata
        self._tool_xpos = d.site_xpos[self._tool_site]
        self._tool_xmat = d.site_xmat[self._tool_site].reshape(3, 3)
        self._sensor_xpos = d.site_xpos[self._sensor_site]
        self._sensor_xmat = d.site_xmat[self._sensor_site].reshape(3, 3)
        self._tool_xipos = d.xipos[self._tool_body]
        fa, ta = (int(i) for i in scene.sensor_adr)
        self._wrench_idx = np.array([fa, fa + 1, fa + 2, ta, ta + 1, ta + 2])
        # force and torque next to each other in sensordata: one slice reads both
        self._wrench_slice = slice(fa, fa + 6) if ta == fa + 3 else None
        self._vel_swap = np.array([3, 4, 5, 0, 1, 2])  # [angular, linear] -> [linear, angular]
        self._qlo_list, self._qhi_list = self._qlo.tolist(), self._qhi.tolist()
        self._site_cache: dict[str, tuple] = {}
        self.watchdog = CommandWatchdog(watchdog) if watchdog is not None else None
        self.reset(np.zeros(10))

    @property
    def servo(self) -> ServoConfig:
        """The arm's joint servo; may be replaced between runs."""
        return self._servo

    @servo.setter
    def servo(self, config: ServoConfig) -> None:
        if not isinstance(config, ServoConfig):
            raise ParameterError("servo", config, "a ServoConfig")
        self._servo = config
        k = 1.0 + config.reference_margin
        self._ref_lead = [k * e for e in self._torque_error]  # inf when off

    # -- life cycle ----------------------------------------------------------------------------
    def reset(self, q0, seed: int | None = 0) -> None:
        q0 = finite_array("q0", q0, (10,))
        d = self.data
        self.scene.set_payload(0.0)  # every run starts without a payload
        mujoco.mj_resetData(self.model, d)
        d.qpos[:10] = q0
        q_ref = q0[3:].copy()
        self._wheel_cmd = np.zeros(4)
        self._wheel_now = np.zeros(4)
        # the same as lists of floats: 4 or 7 scalars are cheaper in Python than in numpy
        self._wheel_cmd_list = [0.0] * 4
        self._wheel_now_list = [0.0] * 4
        self._emergency = False
        self._arm_cmd = np.zeros(7)
        self._arm_cmd_list = [0.0] * 7
        d.ctrl[:3] = 0.0
        mujoco.mj_forward(self.model, d)
        # start with the servo's integral holding the arm's weight (as a real arm that was already
        # standing still), so that the run does not begin with a sag transient
        kp = self.model.actuator_gainprm[3:10, 0]
        tau_g = d.qfrc_bias[self.scene.arm_dof]
        integral = np.clip(tau_g / kp, -self.servo.max_integral, self.servo.max_integral)
        d.ctrl[3:10] = q_ref + integral
        # the servo's state as lists of floats: 7 scalars are cheaper in Python than in numpy
        self._q_ref, self._integral = q_ref.tolist(), integral.tolist()
        mujoco.mj_forward(self.model, d)
        self.sensor.reset(seed)
        self._sample_sensor()
        if self.watchdog is not None:
            self.watchdog.reset(float(d.time))

    @property
    def t(self) -> float:
        return float(self.data.time)

    def protective_decel(self, direction=None) -> float:
        """The straight-line deceleration (m/s^2) of a protective stop from the present motion:
        ``emergency_decel``, lowered to the tip-over deceleration along the base's direction of
        motion (or ``direction`` (2,), base frame) with its centre of mass now (payload
        included) over ``tip_margin``, and never below the normal acceleration limit (which is
        all it gets with the centre of mass outside the wheels)."""
        b = self.scene.config.spec.base
        if direction is None:
            tx, ty, _ = self.base.F.dot(self._wheel_now).tolist()
        else:
            tx, ty = (float(v) for v in direction)
        x, y, yaw = self._qpos[:3].tolist()
        wx, wy, wz = self.data.subtree_com[self._base_body].tolist()
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = wx - x, wy - y
        com = (c * dx + s * dy, -s * dx + c * dy, wz)
        try:
            a_tip = tip_over_decel(com, (tx, ty), b.half_wheelbase, b.half_track)
        except ParameterError:  # the centre of mass outside the wheels: no harder than normal
            a_tip = 0.0
        r = self._radius
        return max(
            self.wheel_accel_limit * r, min(self.emergency_accel_limit * r, a_tip / self.tip_margin)
        )

    # -- commands ------------------------------------------------------------------------------
    def send(self, command: Command) -> None:
        w = finite_array("command.wheel_rates", command.wheel_rates, (4,))
        a = finite_array("command.arm_rates", command.arm_rates, (7,))
        w_list, a_list = w.tolist(), a.tolist()
        peak = max(map(abs, w_list))
        if peak > self.wheel_speed_limit:
            w = w * (self.wheel_speed_limit / peak)
            w_list = w.tolist()
        ratio = max(map(truediv, map(abs, a_list), self.arm_speed_limits.tolist()))
        if ratio > 1.0:
            a = a / ratio
            a_list = a.tolist()
        self._wheel_cmd, self._wheel_cmd_list = w, w_list
        self._arm_cmd, self._arm_cmd_list = a, a_list
        self._emergency = bool(command.emergency)
        if self.watchdog is not None:
            self.watchdog.feed(float(self.data.time))

    def advance(self, dt: float, n_steps: int) -> None:
        """Hold the current command for ``n_steps`` physics steps of ``dt`` (external forces
        already set by :meth:`apply_force`); the watchdog's stop replaces it from the first physics
        step that ends past the watchdog's deadline."""
        wd = self.watchdog
        if wd is not None and not wd.tripped:
            t = float(self.data.time)
            late = t + dt * n_steps - wd.deadline()
            if late > 1e-9:  # the deadline passes in this interval: stop after the step past it
                k = min(n_steps, max(0, math.ceil((wd.deadline() - t) / dt - 1e-9)))
                if k > 0:
                    self._advance(dt, k)
                wd.trip(float(self.data.time))
                self._hold_stop(wd)
                if n_steps > k:
                    self._advance(dt, n_steps - k)
                return
        self._advance(dt, n_steps)

    def _hold_stop(self, wd: CommandWatchdog) -> None:
        stop = wd.stop_command()
        self._wheel_cmd, self._wheel_cmd_list = stop.wheel_rates, [0.0] * 4
        self._arm_cmd, self._arm_cmd_list = stop.arm_rates, [0.0] * 7
        self._emergency = stop.emergency

    def _advance(self, dt: float, n_steps: int) -> None:
        d = self.data
        # wheel acceleration limit, uniform scaling keeps the twist direction
        w_cmd, w_now = self._wheel_cmd_list, self._wheel_now_list
        dw = list(map(sub, w_cmd, w_now))
        limit = self.wheel_accel_limit
        if self._emergency and max(map(abs, w_cmd)) <= max(map(abs, w_now)):
            # a protective stop: only while slowing down, and never faster than tips the robot
            limit = self.protective_decel() / self._radius
        step = limit * dt * n_steps
        peak = max(map(abs, dw))
        if peak > step:
            k = step / peak
            w_now = [n + e * k for n, e in zip(w_now, dw, strict=True)]
            self._wheel_now, self._wheel_now_list = np.array(w_now), w_now
        elif peak > 0.0:
            self._wheel_now, self._wheel_now_list = np.array(w_cmd), list(w_cmd)
        tx, ty, tz = self.base.F.dot(self._wheel_now).tolist()
        yaw = float(self._qpos[2])
        c, s = math.cos(yaw), math.sin(yaw)
        ctrl = self._ctrl
        ctrl[0] = c * tx - s * ty
        ctrl[1] = s * tx + c * ty
        ctrl[2] = tz
        h = dt * n_steps
        # the joint servo, per joint in floats (the same operations as numpy's, element by element):
        # reference clipped to the joint limits and to the torque limit's error (anti-windup),
        # integral of its error clipped to max_integral
        g = self.servo
        gain, top = g.integral_gain, g.max_integral
        bottom = -top
        q_ref, integral, ctrl_arm = [], [], []
        for r, v, lo, hi, p, i, e, c, w in zip(
            self._q_ref,
            self._arm_cmd_list,
            self._qlo_list,
            self._qhi_list,
            self._qpos_arm.tolist(),
            self._integral,
            self._ref_lead,
            self._kv_kp,
            self._qvel_arm.tolist(),
            strict=True,
        ):
            r = r + v * h
            r = lo if r < lo else (hi if r > hi else r)
            # anti-windup: the torque asked for, kp (r + i - p) - kv w, stays within the margin
            # of the limit (a joint held at its limit drags its reference along)
            m = p - i + c * w
            r = m - e if r < m - e else (m + e if r > m + e else r)
            i = i + gain * (r - p) * h
            i = bottom if i < bottom else (top if i > top else i)
            q_ref.append(r)
            integral.append(i)
            ctrl_arm.append(r + i)
        self._q_ref, self._integral = q_ref, integral
        self._ctrl_arm[:] = ctrl_arm
        mujoco.mj_step(self.model, d, nstep=n_steps)
        if self.sensor.wants_sample(d.time):
            self._sample_sensor()

    # -- sensing -------------------------------------------------------------------------------
    def _sample_sensor(self) -> None:
        # MuJoCo: wrench of the parent on the tool side; ours: wrench applied to the robot
        if self._wrench_slice is not None:
            raw = np.negative(self._sensordata[self._wrench_slice])
        else:
            raw = self._sensordata.take(self._wrench_idx)
            np.negative(raw, out=raw)
        self.sensor.sample(float(self.data.time), raw)

    def point_state(self, site: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and linear velocity (3,) of a site."""
        sid, _, xpos, _, _ = self._site_views(site)
        vel6 = self._vel6
        mujoco.mj_objectVelocity(self.model, self.data, _SITE, sid, vel6, 0)
        return xpos.copy(), vel6[3:].copy()

    def _site_views(self, site: str) -> tuple:
        """(site id, body id, site_xpos row, body xipos row, body xfrc_applied row), cached."""
        views = self._site_cache.get(site)
        if views is None:
            sid = self.scene.site[site]
            d = self.data
            b = int(self.model.site_bodyid[sid])
            views = (sid, b, d.site_xpos[sid], d.xipos[b], d.xfrc_applied[b])
            self._site_cache[site] = views
        return views

    def tool_weight_wrench_world(self) -> np.ndarray:
        """The end-effector's own weight as a wrench at the sensor origin, world frame (6,)."""
        fz, rx, ry = self._tool_weight()
        return np.array([0.0, 0.0, fz, ry * fz, -rx * fz, 0.0])

    def _tool_weight(self) -> tuple[float, float, float]:
        """The end-effector's weight fz (N, world z) and its lever (rx, ry) (m) from the sensor."""
        fz = -GRAVITY * float(self.model.body_mass[self._tool_body])
        rx, ry, _ = (self._tool_xipos - self._sensor_xpos).tolist()
        return fz, rx, ry

    def read(self) -> RobotState:
        d = self.data
        t = float(d.time)
        sample = self.sensor.read(t)
        R_s = self._sensor_xmat.copy()
        ww = None
        if sample is not None:
            # the sample in the world frame minus tool_weight_wrench_world() (zeros skipped:
            # x - 0.0 == x), in floats
            wr = sample.wrench
            f0, f1, f2 = R_s.dot(wr[:3]).tolist()
            t0, t1, t2 = R_s.dot(wr[3:]).tolist()
            fz, rx, ry = self._tool_weight()
            ww = np.array((f0, f1, f2 - fz, t0 - ry * fz, t1 - -rx * fz, t2))
        vel6 = self._vel6
        mujoco.mj_objectVelocity(self.model, d, _SITE, self._tool_site, vel6, 0)
        return RobotState(
            t,
            self._qpos10.copy(),
            self._qvel10.copy(),
            self._wheel_now.copy(),
            self._act_arm.copy(),
            sample,
            ww,
            R_s,
            self._tool_xpos.copy(),
            self._tool_xmat.copy(),
            vel6.take(self._vel_swap),
        )

    def apply_force(self, site: str, force: np.ndarray) -> None:
        """Add a world force (3,) acting at a site to its body's external wrench.

        It goes into ``xfrc_applied`` (not ``qfrc_applied``) so that MuJoCo's force/torque sensor
        sees it, as the real sensor sees a person's push."""
        _, _, xpos, xipos, w = self._site_views(site)
        if type(force) is np.ndarray and force.shape == (3,):
            fx, fy, fz = force.tolist()
        else:
            fx, fy, fz = float(force[0]), float(force[1]), float(force[2])
        rx, ry, rz = (xpos - xipos).tolist()
        w0, w1, w2, w3, w4, w5 = w.tolist()
        w[:] = (
            w0 + fx,
            w1 + fy,
            w2 + fz,
            w3 + (ry * fz - rz * fy),
            w4 + (rz * fx - rx * fz),
            w5 + (rx * fy - ry * fx),
        )

    def clear_forces(self) -> None:
        self._xfrc.fill(0.0)
