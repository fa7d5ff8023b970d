"""The co-carrier lets go: detect it from the F/T wrench, hold the object, then lower it safely.

:class:`GripLossReaction` is the co-manipulation controller's grip-loss state machine (the
controller's ``mode``, logged as ``ctrl_mode``):

- detection (reproduction steps lift, carry, lower): :class:`~wmm_assist.safety.comanip.
  LoadGripLoss` on the tool-compensated world force, with the object's weight ``m g`` and the
  robot end's static load ``L`` of the learned model (fault ``grip_loss``);
- ``grip_hold``: the tool's commanded linear velocity ramps from its value at the detection to
  zero at ``hold_decel`` (norm; the direction is kept), the tool is then servoed at the point
  where it came to rest for ``hold_time``;
- ``grip_lower``: a vertical descent ramping to ``descent_speed`` at ``descent_accel``, x and y
  held, until contact (the support under the object, the emulated table when
  ``ControlParams.table``: the tool at or below its height; the robot's vertical load falling
  ``contact_drop`` of the load it held; or the tool not descending, ``|v_z| < stall_speed``,
  for ``stall_time`` while commanded down at full speed) or the lower bound ``max_descent``
  below the release height; then the descent ramps to zero (at ``descent_accel``);
- ``grip_rest``: the robot releases the object (event ``comanip:grip_release``) and every
  wheel and joint rate ramps to zero (the controller's stop ramp); it stays there until reset.

Frames: world, z up; forces applied to the robot, N; positions m, velocities m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import in_range, positive
from ...safety.base import MonitorFault, Observation, parse_vector
from ...safety.comanip import LoadGripLoss, LoadGripLossParams
from .vectors import toward_zero

GRIP_MODES = ("grip_hold", "grip_lower", "grip_rest")
WATCHED = ("lift", "carry", "lower")  # the steps in which the object is carried together


@dataclass(frozen=True)
class GripLossReactionParams:
    """Detection and reaction (module docstring; SI units).

    ``held_fraction``, ``lost_fraction``, ``lost_time``: :class:`LoadGripLossParams`.
    ``hold_decel`` (m/s^2), ``hold_time`` (s), ``descent_speed`` (m/s, <= 0.05 by default),
    ``descent_accel`` (m/s^2), ``max_descent`` (m), ``contact_drop`` (fraction of the held load,
    (0, 1)), ``stall_speed`` (m/s), ``stall_time`` (s), ``enabled`` (False: no detection).
    """

    held_fraction: float = 0.6
    lost_fraction: float = 0.25
    lost_time: float = 0.3
    hold_decel: float = 0.5
    hold_time: float = 0.5
    descent_speed: float = 0.05
    descent_accel: float = 0.1
    max_descent: float = 0.4
    contact_drop: float = 0.4
    stall_speed: float = 0.005
    stall_time: float = 0.5
    enabled: bool = True

    def __post_init__(self):
        LoadGripLossParams(1.0, 0.5, self.held_fraction, self.lost_fraction, self.lost_time)
        for name in ("hold_decel", "hold_time", "descent_accel", "max_descent", "stall_time"):
            positive(name, getattr(self, name))
        in_range("descent_speed", self.descent_speed, 0.0, 0.25, low_open=True)
        in_range("contact_drop", self.contact_drop, 0.0, 1.0, low_open=True, high_open=True)
        in_range("stall_speed", self.stall_speed, 0.0, self.descent_speed, low_open=True,
                 high_open=True)  # fmt: skip
        if not isinstance(self.enabled, bool):
            raise ParameterError("enabled", self.enabled, "true or false")


class GripLossReaction:
    """Detection and hold-then-lower (module docstring).

    Parameters
    ----------
    params : GripLossReactionParams
    object_weight : float
        ``m g`` of the carried object, N (> 0).
    robot_load : float
        The robot end's static vertical load, N (the payload compensation, ``-f_static,z``).
    position_gain : float
        1/s, the servo toward the held position.
    """

    def __init__(
        self,
        params: GripLossReactionParams,
        object_weight: float,
        robot_load: float,
        position_gain: float,
    ):
        if not isinstance(params, GripLossReactionParams):
            raise ParameterError("grip_loss", params, "a GripLossReactionParams")
        self.params = params
        p = params
        self.monitor = LoadGripLoss(
            LoadGripLossParams(
                float(object_weight),
                float(robot_load),
                p.held_fraction,
                p.lost_fraction,
                p.lost_time,
            )  # fmt: skip
        )
        self.kp = float(position_gain)
        self._obs = Observation()
        self.reset()

    def reset(self) -> None:
        self.monitor.reset()
        self.mode = ""
        self.released_t = math.nan
        self._x_ref = np.zeros(3)
        self._v = np.zeros(3)
        self._t0 = math.nan
        self._z_floor = -math.inf
        self._load = math.nan
        self._loads: list[float] = []
        self._stall_since = math.nan
        self._contact = ""

    # -- detection -------------------------------------------------------------------------
    def check(self, t: float, wrench_world) -> MonitorFault | None:
        """The monitor on this tick's world force (a fault once, when the person let go)."""
        if not self.params.enabled:
            return None
        self._obs.t = t
        self._obs.wrench = parse_vector(wrench_world, 6)
        return self.monitor.check(self._obs)

    def watch(self, t: float, wrench_world, x, lin, z_table: float, events: list):
        """:meth:`check`; on a grip loss, records the fault in ``events`` and starts the hold
        (:meth:`start`, arguments as there). Returns the fault or None."""
        fault = self.check(t, wrench_world)
        if fault is not None:
            events.append(fault.as_event())
            self.start(t, x, lin, z_table)
            events.append((t, "comanip:grip_hold", fault.detail))
        return fault

    def start(self, t: float, x, lin, z_table: float) -> None:
        """Enter ``grip_hold`` at ``t`` with the tool at ``x`` (3,) commanded at ``lin`` (3,);
        ``z_table``: the support's tool height (m, ``-inf`` if none is known)."""
        self.mode = "grip_hold"
        x = np.asarray(x, dtype=float)
        self._x_ref = x.copy()
        v = np.asarray(lin, dtype=float)
        self._v = v.copy() if v.shape == (3,) and np.isfinite(v).all() else np.zeros(3)
        self._t0 = math.nan  # the time the hold came to rest
        self._z_floor = max(float(x[2]) - self.params.max_descent, float(z_table))
        self._loads = []
        self._load = math.nan
        self._stall_since = math.nan
        self._contact = ""

    # -- reaction --------------------------------------------------------------------------
    def velocity(self, dt: float, t: float, x, f_z: float, v_z: float, events: list):
        """The tool's linear velocity command (3,) m/s for this tick; updates ``mode``.

        ``x`` (3,) the tool position, ``f_z`` the world vertical force on the robot (N),
        ``v_z`` the tool's measured vertical velocity (m/s); ``events`` gets the step changes.
        """
        p = self.params
        x = np.asarray(x, dtype=float)
        load = -float(f_z) if math.isfinite(float(f_z)) else math.nan
        if self.mode == "grip_hold":
            self._v = toward_zero(self._v, p.hold_decel * dt)
            if math.isnan(self._t0) and not self._v.any():
                self._t0 = t
            if math.isfinite(load):
                self._loads.append(load)
            if not math.isnan(self._t0) and t - self._t0 >= p.hold_time - 1e-9:
                self._load = float(np.median(self._loads[-50:])) if self._loads else math.nan
                self.mode = "grip_lower"
                events.append((t, "comanip:grip_lower", f"floor z = {self._z_floor:.3f} m"))
        elif self.mode == "grip_lower":
            self._lower(dt, t, x, load, v_z, events)
        self._x_ref = self._x_ref + self._v * dt
        lin = self._v + self.kp * (self._x_ref - x)
        if self.mode == "grip_lower":
            # never faster down than the declared descent speed (the servo may only slow it)
            lin[2] = max(lin[2], -p.descent_speed)
        return lin

    def _lower(self, dt, t, x, load, v_z, events) -> None:
        p = self.params
        if not self._contact:
            self._contact = self._touched(dt, t, x, load, v_z)
            if self._contact:
                events.append((t, "comanip:grip_contact", self._contact))
        if self._contact:
            self._v = toward_zero(self._v, p.descent_accel * dt)
            if not self._v.any():
                self.mode = "grip_rest"
                self.released_t = t
                events.append((t, "comanip:grip_release", self._contact))
            return
        vz = max(self._v[2] - p.descent_accel * dt, -p.descent_speed)
        # the descent ends on the floor: slow down so as to stop there (v^2 = 2 a d)
        room = max(float(x[2]) - self._z_floor, 0.0)
        vz = max(vz, -math.sqrt(2.0 * p.descent_accel * room))
        self._v = np.array([0.0, 0.0, vz])

    def _touched(self, dt, t, x, load, v_z) -> str:
        """Why the descent ends ("" while it goes on)."""
        p = self.params
        if float(x[2]) <= self._z_floor + 1e-3:
            return "floor"
        if math.isfinite(self._load) and math.isfinite(load):
            if load < (1.0 - p.contact_drop) * self._load:
                return "load_drop"
        descending_fully = self._v[2] <= -p.descent_speed + 1e-9
        if descending_fully and math.isfinite(v_z) and abs(v_z) < p.stall_speed:
            if math.isnan(self._stall_since):
                self._stall_since = t
            if t - self._stall_since >= p.stall_time - 1e-9:
                return "stalled"
        else:
            self._stall_since = math.nan
        return ""
