"""Co-manipulation monitors and the joint-rate limiter of its whole-body command.

Monitors (wrench in the world frame at the sensor, N; ``obs.wrench`` = ``(f_x, f_y, f_z)``):

- :class:`ToolForceLimit` -- ``tool_force``: ``|f - f_static| > force_max`` (the object's static
  load removed; default 150 N, OURS: three times the heaviest 5 kg object's weight, far below
  the Axia80's 500 N), and ``force_step``: a change of more than ``step_max`` (default 60 N)
  between two samples (a collision or a sensor glitch, not a person);
- :class:`GripLoss` -- ``grip_loss``: the co-carrier's force (``obs.extra["human_force"]``, N,
  the part of the measured force the controller attributes to the person) was above
  ``held`` and then stays below ``lost`` for ``lost_time``: the person let go. The controller
  holds the object, then lowers it slowly (its own behaviour, not the monitor's);
- :class:`LoadGripLoss` -- ``grip_loss`` from the F/T wrench alone: the co-carrier's vertical
  support as the robot measures it, ``h = m g + f_z`` (``f_z`` the tool-compensated world
  force on the robot, N; a load reads ``f_z < 0``), equal to the payload-compensated force
  ``f_z - f_static,z`` plus the co-carrier's nominal share ``h0 = m g - L`` (``L`` the robot
  end's static load). When the person lets go, the robot's load rises toward the whole weight
  and ``h`` falls toward 0; the :class:`GripLoss` rule runs on ``h`` with thresholds relative
  to ``h0`` (held ``>= 0.6 h0``; lost: below ``0.25 h0``, then not back above ``0.6 h0``
  for 0.3 s with a mean within ``0.25 h0`` of zero: a person pressing their end down reads
  ``h < 0`` and is no release);
- :class:`TorqueSaturation` -- ``torque_saturation``: a joint at ``fraction`` of its torque limit
  or beyond, and failing to follow its command (``|q_dot - q_dot_cmd| > lag``, from
  ``obs.extra["joint_lag"]`` when given), for longer than ``hold_time`` stops the motion: a
  joint that works at its limit but still tracks is the capability used fully, one that stalls
  there cannot hold the object.

:class:`RateLimiter` limits a whole-body command vector (wheels and joints) in magnitude and
rate, scaling the change uniformly (the task direction is kept).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, in_range, positive
from .base import Action, MonitorFault, Observation, all_finite


@dataclass(frozen=True)
class ToolForceParams:
    """``force_max`` and ``step_max`` in N (module docstring)."""

    force_max: float = 150.0
    step_max: float = 60.0

    def __post_init__(self):
        positive("force_max", self.force_max)
        positive("step_max", self.step_max)


class ToolForceLimit:
    """``tool_force`` / ``force_step``; ``obs.extra["static_force"]`` (3,) is removed first."""

    name = "tool_force"

    def __init__(self, params: ToolForceParams | None = None):
        self.params = params or ToolForceParams()
        if not isinstance(self.params, ToolForceParams):
            raise ParameterError("params", params, "a ToolForceParams")
        self.reset()

    def reset(self) -> None:
        self._last: tuple[float, ...] | None = None
        self._stamp = math.nan

    def check(self, obs: Observation) -> MonitorFault | None:
        w = obs.wrench
        if w is None or len(w) < 3 or not all_finite(w[:3]):
            self._last = None
            return None
        f = w[:3]
        s = obs.extra.get("static_force", (0.0, 0.0, 0.0))
        mag = math.sqrt(sum((a - b) ** 2 for a, b in zip(f, s, strict=False)))
        p = self.params
        if mag > p.force_max:
            return MonitorFault("tool_force", self.name, obs.t, Action.STOP, f"|f| = {mag:.0f} N")
        if obs.stamp != self._stamp:
            last = self._last
            self._last, self._stamp = f, obs.stamp
            if last is not None:
                step = math.sqrt(sum((a - b) ** 2 for a, b in zip(f, last, strict=True)))
                if step > p.step_max:
                    return MonitorFault(
                        "force_step", self.name, obs.t, Action.STOP, f"step {step:.0f} N"
                    )
        return None


@dataclass(frozen=True)
class GripLossParams:
    """``held`` (N, default 5), ``lost`` (N, default 1.5), ``lost_time`` (s, default 0.3)."""

    held: float = 5.0
    lost: float = 1.5
    lost_time: float = 0.3

    def __post_init__(self):
        positive("held", self.held)
        in_range("lost", self.lost, 0.0, self.held, low_open=True, high_open=True)
        positive("lost_time", self.lost_time)


class GripLoss:
    """``grip_loss`` (module docstring)."""

    name = "grip_loss"
    code = "grip_loss"

    def __init__(self, params: GripLossParams | None = None):
        self.params = params or GripLossParams()
        if not isinstance(self.params, GripLossParams):
            raise ParameterError("params", params, "a GripLossParams")
        self.reset()

    def reset(self) -> None:
        self._held = False
        self._since = math.nan

    def check(self, obs: Observation) -> MonitorFault | None:
        h = obs.extra.get("human_force")
        try:
            mag = float(h)
        except (TypeError, ValueError):
            return None
        return self._update(obs.t, mag)

    def _update(self, t: float, mag: float) -> MonitorFault | None:
        """The rule on the person's force ``mag`` (N) at ``t`` (s)."""
        if not math.isfinite(mag):
            return None
        p = self.params
        if mag >= p.held:
            self._held = True
            self._since = math.nan
            return None
        if not self._held or mag >= p.lost:
            self._since = math.nan
            return None
        if math.isnan(self._since):
            self._since = t
        if t - self._since >= p.lost_time - 1e-9:
            self._held = False
            self._since = math.nan
            return MonitorFault(self.code, self.name, t, Action.STOP, self._detail(mag))
        return None

    def _detail(self, mag: float) -> str:
        return "co-carrier let go"


@dataclass(frozen=True)
class LoadGripLossParams:
    """:class:`LoadGripLoss`: ``object_weight`` ``m g`` (N, > 0), ``robot_load`` ``L`` (N, the
    robot end's static share of it, in [0, m g)), ``held_fraction`` (0.6) and
    ``lost_fraction`` (0.25) of the co-carrier's share ``h0 = m g - L``, ``lost_time`` (s,
    0.3)."""

    object_weight: float
    robot_load: float
    held_fraction: float = 0.6
    lost_fraction: float = 0.25
    lost_time: float = 0.3

    def __post_init__(self):
        positive("object_weight", self.object_weight)
        in_range("robot_load", self.robot_load, 0.0, self.object_weight, high_open=True)
        in_range("held_fraction", self.held_fraction, 0.0, 1.0, low_open=True)
        in_range("lost_fraction", self.lost_fraction, 0.0, self.held_fraction, low_open=True,
                 high_open=True)  # fmt: skip
        positive("lost_time", self.lost_time)

    @property
    def share(self) -> float:
        """The co-carrier's nominal vertical support ``h0``, N."""
        return self.object_weight - self.robot_load


class LoadGripLoss(GripLoss):
    """``grip_loss`` from ``obs.wrench`` (world force on the robot, N; module docstring)."""

    def __init__(self, params: LoadGripLossParams):
        if not isinstance(params, LoadGripLossParams):
            raise ParameterError("params", params, "a LoadGripLossParams")
        h0 = params.share
        super().__init__(
            GripLossParams(params.held_fraction * h0, params.lost_fraction * h0, params.lost_time)
        )
        self.load_params = params

    def support(self, obs: Observation) -> float:
        """The co-carrier's support ``h = m g + f_z`` (N) from the sample, NaN if unusable."""
        w = obs.wrench
        if w is None or len(w) < 3:
            return math.nan
        return self.load_params.object_weight + float(w[2])

    def check(self, obs: Observation) -> MonitorFault | None:
        return self._update(obs.t, self.support(obs))

    def reset(self) -> None:
        super().reset()
        self._sum = 0.0
        self._n = 0

    def _update(self, t: float, mag: float) -> MonitorFault | None:
        """With hysteresis: the loss timer starts below ``lost`` and stops only at ``held``
        again (an object swinging after the release crosses ``lost`` back and forth); the fault
        needs the mean support since the timer started to lie within ``lost`` of zero."""
        if not math.isfinite(mag):
            return None
        p = self.params
        if mag >= p.held:
            self._held, self._since, self._sum, self._n = True, math.nan, 0.0, 0
            return None
        if not self._held:
            return None
        if math.isnan(self._since):
            if mag >= p.lost:
                return None
            self._since = t
        self._sum += mag
        self._n += 1
        # the mean and the support now near zero, not below it: a person pressing their end
        # down (h < 0) is leading the object down, not letting go of it
        near_zero = abs(self._sum / self._n) < p.lost and mag > -p.lost
        if t - self._since >= p.lost_time - 1e-9 and near_zero:
            self._held, self._since, self._sum, self._n = False, math.nan, 0.0, 0
            return MonitorFault(self.code, self.name, t, Action.STOP, self._detail(mag))
        return None

    def _detail(self, mag: float) -> str:
        h0 = self.load_params.share
        return f"co-carrier let go (support {mag:.1f} N of {h0:.1f} N)"


@dataclass(frozen=True)
class TorqueSaturationParams:
    """``limits`` (7,) N m (default: the paper's 40, 40, 40, 40, 16, 16, 16), ``fraction`` of
    a limit that counts as saturated, ``hold_time`` (s), ``lag`` (rad/s): the tracking error
    that counts as stalled."""

    limits: tuple[float, ...] = (40.0, 40.0, 40.0, 40.0, 16.0, 16.0, 16.0)
    fraction: float = 0.98
    hold_time: float = 0.2
    lag: float = 0.05

    def __post_init__(self):
        lim = finite_array("limits", self.limits, (None,))
        if lim.size == 0 or np.any(lim <= 0):
            raise ParameterError("limits", self.limits, "numbers > 0 (N m)")
        object.__setattr__(self, "limits", tuple(lim.tolist()))
        in_range("fraction", self.fraction, 0.0, 1.0, low_open=True)
        positive("hold_time", self.hold_time)
        positive("lag", self.lag)


class TorqueSaturation:
    """``torque_saturation`` from ``obs.joint_torque`` (module docstring)."""

    name = "torque_saturation"
    code = "torque_saturation"

    def __init__(self, params: TorqueSaturationParams | None = None):
        self.params = params or TorqueSaturationParams()
        if not isinstance(self.params, TorqueSaturationParams):
            raise ParameterError("params", params, "a TorqueSaturationParams")
        self._thr = np.asarray(self.params.limits) * self.params.fraction
        self.reset()

    def reset(self) -> None:
        self._since = np.full(len(self._thr), np.nan)

    def check(self, obs: Observation) -> MonitorFault | None:
        tau = obs.joint_torque
        if tau is None:
            return None
        tau = np.asarray(tau, dtype=float)
        if tau.shape != self._thr.shape:
            return MonitorFault(
                "bad_state", self.name, obs.t, Action.STOP, f"torque shape {tau.shape}"
            )
        if not np.isfinite(tau).all():
            return MonitorFault("bad_state", self.name, obs.t, Action.STOP, "non-finite torque")
        sat = np.abs(tau) >= self._thr
        if not sat.any():  # the usual tick: nothing saturated, every timer off
            self._since.fill(np.nan)
            return None
        lag = obs.extra.get("joint_lag")
        if lag is not None:
            lag = np.asarray(lag, dtype=float)
            if lag.shape == sat.shape:
                sat &= ~(np.abs(lag) <= self.params.lag)  # NaN lag counts as stalled
        since = self._since
        since[~sat] = np.nan
        start = sat & np.isnan(since)
        since[start] = obs.t
        long = sat & (obs.t - since >= self.params.hold_time - 1e-9)
        if long.any():
            j = int(np.argmax(long))
            return MonitorFault(
                self.code, self.name, obs.t, Action.STOP, f"joint {j + 1} at {tau[j]:.1f} N m"
            )
        return None


class RateLimiter:
    """Magnitude and rate limits of a command vector ``v`` (n,).

    ``step(dt, v)``: the magnitude is scaled uniformly into ``|v_i| <= v_max_i``, then the
    change from the previous output is scaled uniformly into ``|dv_i| <= a_max_i dt``.
    Non-finite input gives the previous output moved toward zero at the rate limit.
    """

    def __init__(self, v_max, a_max):
        self.v_max = finite_array("v_max", v_max, (None,))
        self.a_max = finite_array("a_max", a_max, self.v_max.shape)
        if np.any(self.v_max <= 0) or np.any(self.a_max <= 0):
            raise ParameterError("v_max/a_max", (v_max, a_max), "entries > 0")
        self.reset()

    def reset(self, prev=None) -> None:
        self.prev = np.zeros_like(self.v_max) if prev is None else np.asarray(prev, float).copy()

    def step(self, dt: float, v) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        if v.shape != self.v_max.shape or not np.isfinite(v).all():
            v = np.zeros_like(self.v_max)
        r = float((np.abs(v) / self.v_max).max())
        if r > 1.0:
            v = v / r
        d = v - self.prev
        k = float((np.abs(d) / (self.a_max * dt)).max())
        out = self.prev + d / k if k > 1.0 else v
        self.prev = out
        return out.copy()
