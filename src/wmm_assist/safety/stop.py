"""The emergency brake, the latched stop and the re-grip reset gesture.

**Brake profile** (:class:`BrakeParams`, declared and tested): from the command ``v0`` sent at
the trip, every axis follows ``v(tau) = v0 max(0, 1 - tau / T)`` (``tau``: time since the trip,
the first braking tick has ``tau = dt``), with one stop time for all axes,

    T = min(max(|v0_xy| / decel_linear, |omega0| / decel_yaw, dt), max_stop_time),

so the direction of motion never changes (all axes scaled by the same factor in [0, 1], going
down monotonically), the deceleration is ``decel_linear`` (6.5 m/s^2, the base's protective stop)
unless that would take longer than ``max_stop_time`` (0.09 s: commanded standstill within
100 ms of the tick a fault is detected), and the last value is exactly zero. Sensor-fault
stops and emergencies use the same profile; emergencies also set the command's protective-stop
flag.

**Latch** (:class:`LatchedStop`): ``RUNNING`` -> (trip) ``BRAKING`` -> (standstill)
``LATCHED``; only :meth:`LatchedStop.reset` (an API call, or the re-grip gesture below) leaves
``LATCHED``, into ``RESUMING`` (the soft start of
:class:`~wmm_assist.safety.motion.MotionLimiter`) and then ``RUNNING``. A reset asked for while
still braking is refused.

**Re-grip gesture** (:class:`RegripReset`): while latched, the user lets go completely (load and
push below the hands-off levels) for ``release_time`` and then takes hold again and holds
still (load at least ``load_min``, ``|f_x|, |f_y| <= push_max``, the standard deviation of
``f_x`` and ``f_z`` at most ``still_std``) for ``hold_time``. It is the simulator's stand-in for
a reset button, documented in docs/safety.md.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from enum import IntEnum

from ..core.errors import ParameterError
from ..core.validation import positive
from .base import Observation, all_finite
from .limits import EMERGENCY_DECEL


class StopState(IntEnum):
    """Latch states (the log's ``safety_state`` column)."""

    RUNNING = 0
    BRAKING = 1
    LATCHED = 2
    RESUMING = 3


@dataclass(frozen=True)
class BrakeParams:
    """``decel_linear`` (m/s^2), ``decel_yaw`` (rad/s^2), ``max_stop_time`` (s); see the
    module docstring. Defaults 6.5 m/s^2 (:data:`EMERGENCY_DECEL`), 6 rad/s^2, 0.09 s."""

    decel_linear: float = EMERGENCY_DECEL
    decel_yaw: float = 6.0
    max_stop_time: float = 0.09

    def __post_init__(self):
        for name in ("decel_linear", "decel_yaw", "max_stop_time"):
            positive(name, getattr(self, name))

    def stop_time(self, v0, dt: float) -> float:
        """``T`` of the profile for the command ``v0`` = (v_x, v_y, omega_z)."""
        lin = math.hypot(v0[0], v0[1]) / self.decel_linear
        yaw = abs(v0[2]) / self.decel_yaw if len(v0) > 2 else 0.0
        return min(max(lin, yaw, dt), self.max_stop_time)


class LatchedStop:
    """The latch and the brake (module docstring). ``command(dt, v)`` filters every command."""

    def __init__(self, brake: BrakeParams | None = None):
        self.brake = brake or BrakeParams()
        if not isinstance(self.brake, BrakeParams):
            raise ParameterError("brake", brake, "a BrakeParams")
        self.reset_all()

    def reset_all(self) -> None:
        """Power-on state: running, nothing latched."""
        self.state = StopState.RUNNING
        self.emergency = False
        self._v0: tuple[float, ...] = ()
        self._tau = 0.0
        self._T = 0.0

    @property
    def stopped(self) -> bool:
        """True while braking or latched."""
        return self.state in (StopState.BRAKING, StopState.LATCHED)

    def trip(self, last_command, emergency: bool) -> bool:
        """Start the brake from ``last_command`` (3,); True if this call tripped it (a trip
        while already braking or latched only raises the emergency flag)."""
        self.emergency = self.emergency or emergency
        if self.stopped:
            return False
        v0 = tuple(float(v) if math.isfinite(v) else 0.0 for v in last_command)
        self.state = StopState.BRAKING
        self._v0 = v0
        self._tau = 0.0
        self._T = math.nan
        return True

    def reset(self) -> bool:
        """Leave ``LATCHED`` into ``RESUMING``; refused (False) in any other state."""
        if self.state is not StopState.LATCHED:
            return False
        self.state = StopState.RESUMING
        self.emergency = False
        return True

    def resumed(self) -> None:
        """The soft start is over: back to ``RUNNING``."""
        if self.state is StopState.RESUMING:
            self.state = StopState.RUNNING

    def command(self, dt: float) -> tuple[float, ...]:
        """The brake's command this tick (only while stopped)."""
        if self.state is StopState.LATCHED:
            return (0.0,) * len(self._v0)
        if math.isnan(self._T):
            self._T = self.brake.stop_time(self._v0, dt)
        self._tau += dt
        k = 1.0 - self._tau / self._T
        if k <= 1e-12:
            self.state = StopState.LATCHED
            return (0.0,) * len(self._v0)
        return tuple(k * v for v in self._v0)


@dataclass(frozen=True)
class RegripParams:
    """The re-grip gesture (module docstring): ``release_time`` 0.3 s with load below
    ``release_load`` 3 N and ``|f_x|`` below ``release_push`` 3 N; then ``hold_time`` 1.0 s
    with load >= ``load_min`` 5 N, ``|f_x|, |f_y| <= push_max`` 20 N (below a comfortable push;
    a user standing close to a stopped walker rests some 10 N on it) and ``still_std`` 1.5 N."""

    release_time: float = 0.3
    release_load: float = 3.0
    release_push: float = 3.0
    hold_time: float = 1.0
    load_min: float = 5.0
    push_max: float = 20.0
    still_std: float = 1.5

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            positive(name, getattr(self, name))


class RegripReset:
    """``update(obs, latched) -> bool``: True on the tick the gesture completes."""

    def __init__(self, params: RegripParams | None = None, dt: float = 0.01):
        self.params = params or RegripParams()
        if not isinstance(self.params, RegripParams):
            raise ParameterError("params", params, "a RegripParams")
        self._n = max(2, round(self.params.hold_time / positive("dt", dt)))
        self.reset()

    def reset(self) -> None:
        self._released_since = math.nan
        self._released = False
        self._hold: deque[tuple[float, float]] = deque(maxlen=self._n)
        self._hold_t0 = math.nan

    def update(self, obs: Observation, latched: bool) -> bool:
        if not latched:
            if self._released or self._hold:
                self.reset()
            return False
        w = obs.wrench
        if w is None or len(w) < 3 or not all_finite(w[:3]):
            self.reset()
            return False
        p = self.params
        fx, fy, fz = w[0], w[1], w[2]
        t = obs.t
        if -fz < p.release_load and abs(fx) < p.release_push:
            if math.isnan(self._released_since):
                self._released_since = t
            if t - self._released_since >= p.release_time - 1e-9:
                self._released = True
            self._hold.clear()
            return False
        self._released_since = math.nan
        if not self._released:
            return False
        if -fz < p.load_min or abs(fx) > p.push_max or abs(fy) > p.push_max:
            self._hold.clear()
            return False
        if not self._hold:
            self._hold_t0 = t
        self._hold.append((fx, fz))
        if t - self._hold_t0 < p.hold_time - 1e-9:
            return False
        n = len(self._hold)
        for i in (0, 1):
            m = sum(h[i] for h in self._hold) / n
            var = sum((h[i] - m) ** 2 for h in self._hold) / n
            if var > p.still_std * p.still_std:
                self._hold.clear()  # not still: the hold starts again from this sample
                self._hold.append((fx, fz))
                self._hold_t0 = t
                return False
        self.reset()
        return True
