"""Input safety around any admittance controller: bad wrench -> controlled stop, with a reason.

:class:`SafetyGuard` wraps a controller with ``n_inputs``, ``n_outputs``, ``reset()`` and
``step(dt, wrench) -> tuple``. Each step the wrench sample is checked before it can reach the
controller:

- malformed (wrong length, not numbers), NaN or inf, outside the sensor's range, or stale
  (``now - stamp`` outside ``[-clock_tolerance, max_age]``; both times come from the caller)
  start a controlled stop: the command ramps linearly from its last value to exactly zero in
  ``stop_time`` seconds, and the reason is reported in every :class:`GuardedCommand` until it resumes;
- while running, the command is limited to ``|v_i| <= velocity_max_i`` and
  ``|v_i - v_prev_i| <= accel_max_i * dt`` (the stop ramp ignores the acceleration limit: its
  deceleration is at most ``velocity_max / stop_time``);
- after a stop, it resumes only once the ramp has reached zero *and* either ``resume_after``
  consecutive good samples have arrived, or :meth:`SafetyGuard.rearm` was called and a good
  sample arrives (``resume_after=None``: re-arm only). The controller is reset on resume, so it
  restarts from rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple, Protocol

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import nonnegative, positive, positive_int, positive_tuple

#: Axia80-ZC22 calibrated range (fx, fy, fz, tx, ty, tz): +-500 N, +-500 N, +-900 N, +-20 N m.
AXIA80_RANGE = (500.0, 500.0, 900.0, 20.0, 20.0, 20.0)
#: Axia80 range of the walker's wrench (f_x, f_y, f_z, tau_z).
AXIA80_WALKER_RANGE = (500.0, 500.0, 900.0, 20.0)


class Fault(StrEnum):
    """Why the guard is stopping (``NONE`` while running)."""

    NONE = "none"
    MALFORMED = "malformed"
    NON_FINITE = "non_finite"
    OUT_OF_RANGE = "out_of_range"
    STALE = "stale"
    BAD_OUTPUT = "bad_output"


class Mode(StrEnum):
    """Guard state: ``RUNNING`` -> (fault) ``STOPPING`` -> (ramp done) ``STOPPED`` -> resume."""

    RUNNING = "running"
    STOPPING = "stopping"
    STOPPED = "stopped"


class GuardedCommand(NamedTuple):
    """A guarded velocity command.

    Attributes
    ----------
    velocity : tuple of float, shape (n_outputs,)
        GuardedCommand in the controller's units (m/s, rad/s), always finite and within limits.
    mode : Mode
        Running, stopping (ramping down) or stopped.
    reason : Fault
        The fault that started the current stop; ``Fault.NONE`` while running.
    """

    velocity: tuple[float, ...]
    mode: Mode
    reason: Fault


class GuardedController(Protocol):
    """What :class:`SafetyGuard` needs from a controller."""

    n_inputs: int
    n_outputs: int

    def reset(self) -> None: ...

    def step(self, dt: float, wrench) -> tuple[float, ...]: ...


@dataclass(frozen=True)
class SafetyLimits:
    """Limits of :class:`SafetyGuard`.

    Parameters
    ----------
    sensor_range : sequence of float, shape (n_inputs,)
        Symmetric range of each wrench component, > 0 (N, N m); ``|w_i| > range_i`` is a fault.
    velocity_max : sequence of float, shape (n_outputs,)
        GuardedCommand limit per output, > 0 (m/s, rad/s).
    accel_max : sequence of float, shape (n_outputs,)
        Rate limit per output while running, > 0 (m/s^2, rad/s^2).
    max_age : float
        Oldest acceptable sample, > 0 s.
    stop_time : float
        Duration of the stop ramp, > 0 s.
    resume_after : int or None
        Consecutive good samples needed to resume after a stop (>= 1); ``None``: only after
        :meth:`SafetyGuard.rearm`.
    clock_tolerance : float
        How far a stamp may lie in the future of ``now``, >= 0 s.
    """

    sensor_range: tuple[float, ...]
    velocity_max: tuple[float, ...]
    accel_max: tuple[float, ...]
    max_age: float = 0.05
    stop_time: float = 0.2
    resume_after: int | None = 20
    clock_tolerance: float = 1e-3

    def __post_init__(self):
        for name in ("sensor_range", "velocity_max", "accel_max"):
            vals = positive_tuple(f"SafetyLimits.{name}", getattr(self, name))
            object.__setattr__(self, name, vals)
        if len(self.accel_max) != len(self.velocity_max):
            raise ParameterError(
                "SafetyLimits.accel_max",
                self.accel_max,
                f"{len(self.velocity_max)} entries, as velocity_max",
            )
        object.__setattr__(self, "max_age", positive("SafetyLimits.max_age", self.max_age))
        object.__setattr__(self, "stop_time", positive("SafetyLimits.stop_time", self.stop_time))
        object.__setattr__(
            self,
            "clock_tolerance",
            nonnegative("SafetyLimits.clock_tolerance", self.clock_tolerance),
        )
        if self.resume_after is not None:
            positive_int("SafetyLimits.resume_after", self.resume_after)

    @classmethod
    def walker(cls, **overrides) -> SafetyLimits:
        """Walker defaults: Axia80 range for (f_x, f_y, f_z, tau_z); 1.0 m/s, 1.0 m/s,
        1.0 rad/s; 1.5 m/s^2, 1.5 m/s^2, 3.0 rad/s^2; max age 50 ms; stop in 0.2 s."""
        kw = dict(
            sensor_range=AXIA80_WALKER_RANGE,
            velocity_max=(1.0, 1.0, 1.0),
            accel_max=(1.5, 1.5, 3.0),
        )
        kw.update(overrides)
        return cls(**kw)


class SafetyGuard:
    """Wrap a controller so that bad sensor samples never reach its command.

    Parameters
    ----------
    controller : GuardedController
        E.g. :class:`~wmm_assist.control.walker_vac.WalkerVac` or
        :class:`~wmm_assist.control.admittance.Admittance`.
    limits : SafetyLimits
        Lengths must match ``controller.n_inputs`` / ``controller.n_outputs``.
    """

    def __init__(self, controller: GuardedController, limits: SafetyLimits):
        if not isinstance(limits, SafetyLimits):
            raise ParameterError("limits", limits, "a SafetyLimits")
        n_in = getattr(controller, "n_inputs", None)
        n_out = getattr(controller, "n_outputs", None)
        if not callable(getattr(controller, "step", None)) or not isinstance(n_in, int):
            raise ParameterError("controller", controller, "an object with n_inputs and step()")
        if len(limits.sensor_range) != n_in:
            raise ParameterError(
                "limits.sensor_range", limits.sensor_range, f"{n_in} entries (controller inputs)"
            )
        if len(limits.velocity_max) != n_out:
            raise ParameterError(
                "limits.velocity_max", limits.velocity_max, f"{n_out} entries (controller outputs)"
            )
        self.controller = controller
        self.limits = limits
        self._n_in = n_in
        self._n_out = n_out
        self._rng = limits.sensor_range
        self._vmax = limits.velocity_max
        self._amax = limits.accel_max
        self._zero = (0.0,) * n_out
        self._tol = -limits.clock_tolerance
        self._max_age = limits.max_age
        self._dt = math.nan
        self._da = (0.0,) * n_out
        self.reset()

    def reset(self) -> None:
        """Reset the controller and arm the guard (running, zero command)."""
        self.controller.reset()
        self._mode = Mode.RUNNING
        self._reason = Fault.NONE
        self._prev = self._zero
        self._v0 = self._zero
        self._elapsed = 0.0
        self._good = 0
        self._rearmed = False

    def rearm(self) -> None:
        """Allow a resume at the next good sample once the stop ramp has finished."""
        if self._mode is not Mode.RUNNING:
            self._rearmed = True

    @property
    def mode(self) -> Mode:
        """Current :class:`Mode`."""
        return self._mode

    @property
    def reason(self) -> Fault:
        """Fault of the current stop (``Fault.NONE`` while running)."""
        return self._reason

    def check(self, wrench, now: float, stamp: float) -> Fault:
        """Classify one sample without touching the guard's state."""
        return self._classify(self._as_tuple(wrench), now, stamp)

    def step(self, dt: float, wrench, now: float, stamp: float) -> GuardedCommand:
        """One control period.

        Parameters
        ----------
        dt : float
            Control period, s (finite, > 0; a bad ``dt`` is a programming error and raises).
        wrench : sequence of float, shape (n_inputs,)
            The sensor sample (N, N m), as the controller expects it.
        now : float
            Current control time, s (caller's clock).
        stamp : float
            Acquisition time of ``wrench`` on the same clock, s.

        Returns
        -------
        GuardedCommand
        """
        if not 0.0 < dt < _INF:
            raise ParameterError("dt", dt, "a finite period > 0 s")
        if type(wrench) is not tuple:
            wrench = self._as_tuple(wrench)
        fault = self._classify(wrench, now, stamp)
        if self._mode is _RUNNING:
            if fault is _OK:
                out = self._limited(dt, self.controller.step(dt, wrench))
                if out is not None:
                    self._prev = out
                    return _new_command(_CMD, (out, _RUNNING, _OK))
                fault = Fault.BAD_OUTPUT
            self._begin_stop(fault)
        return self._stopping(dt, wrench, fault)

    def _classify(self, wrench, now, stamp) -> Fault:
        if wrench is None or len(wrench) != self._n_in:
            return Fault.MALFORMED
        try:
            if self._n_in == 4:  # the walker's wrench, unrolled (same test as the loop below)
                w0, w1, w2, w3 = wrench
                r0, r1, r2, r3 = self._rng
                ok = -r0 <= w0 <= r0 and -r1 <= w1 <= r1 and -r2 <= w2 <= r2 and -r3 <= w3 <= r3
            else:
                ok = True
                for w, r in zip(wrench, self._rng, strict=False):
                    if not -r <= w <= r:
                        ok = False
                        break
            if not ok:
                for v in wrench:
                    if not math.isfinite(v):
                        return Fault.NON_FINITE
                return Fault.OUT_OF_RANGE
            if self._tol <= now - stamp <= self._max_age:
                return _OK
            return Fault.STALE
        except TypeError:
            return Fault.MALFORMED

    @staticmethod
    def _as_tuple(wrench) -> tuple | None:
        try:
            if isinstance(wrench, np.ndarray):
                return tuple(wrench.tolist()) if wrench.ndim == 1 else None
            return tuple(wrench)
        except TypeError:
            return None

    def _stopping(self, dt: float, wrench, fault: Fault) -> GuardedCommand:
        emitted = self._prev  # the command of the previous tick
        if fault is _OK:
            self._good += 1
        else:
            self._good = 0
            self._rearmed = False
        if self._mode is Mode.STOPPING:
            self._elapsed += dt
            frac = 1.0 - self._elapsed / self.limits.stop_time
            if frac <= 1e-12:
                self._mode = Mode.STOPPED
                self._prev = self._zero
            else:
                self._prev = tuple(frac * v for v in self._v0)
        if self._mode is Mode.STOPPED and fault is _OK:
            n = self.limits.resume_after
            if self._rearmed or (n is not None and self._good >= n):
                self.controller.reset()
                self._mode = _RUNNING
                self._reason = _OK
                self._rearmed = False
                # rate-limit from what was last sent (the ramp may have ended on this very tick)
                self._prev = emitted
                out = self._limited(dt, self.controller.step(dt, wrench))
                if out is not None:
                    self._prev = out
                    return GuardedCommand(out, _RUNNING, _OK)
                self._begin_stop(Fault.BAD_OUTPUT)
        return GuardedCommand(self._prev, self._mode, self._reason)

    def _begin_stop(self, fault: Fault) -> None:
        self._mode = Mode.STOPPING
        self._reason = fault
        self._v0 = self._prev
        self._elapsed = 0.0
        self._good = 0
        self._rearmed = False

    def _limited(self, dt: float, out) -> tuple[float, ...] | None:
        """Rate- and magnitude-limit ``out``; None if it is malformed or not finite."""
        if dt != self._dt:
            self._dt = dt
            self._da = tuple(a * dt for a in self._amax)
        try:
            if len(out) != self._n_out:
                return None
            if self._n_out == 3:
                return self._limited3(out)
            res = []
            for v, p, vm, da in zip(out, self._prev, self._vmax, self._da, strict=False):
                if not (p - da <= v <= p + da and -vm <= v <= vm):
                    if not -_INF < v < _INF:
                        return None
                    v = min(max(v, p - da, -vm), p + da, vm)
                res.append(v)
            return tuple(res)
        except TypeError:
            return None

    def _limited3(self, out) -> tuple[float, float, float] | None:
        """:meth:`_limited` unrolled for three outputs (the walker), same arithmetic."""
        v0, v1, v2 = out
        p0, p1, p2 = self._prev
        m0, m1, m2 = self._vmax
        d0, d1, d2 = self._da
        if not (p0 - d0 <= v0 <= p0 + d0 and -m0 <= v0 <= m0):
            if not -_INF < v0 < _INF:
                return None
            v0 = min(max(v0, p0 - d0, -m0), p0 + d0, m0)
        if not (p1 - d1 <= v1 <= p1 + d1 and -m1 <= v1 <= m1):
            if not -_INF < v1 < _INF:
                return None
            v1 = min(max(v1, p1 - d1, -m1), p1 + d1, m1)
        if not (p2 - d2 <= v2 <= p2 + d2 and -m2 <= v2 <= m2):
            if not -_INF < v2 < _INF:
                return None
            v2 = min(max(v2, p2 - d2, -m2), p2 + d2, m2)
        return (v0, v1, v2)


_INF = math.inf
_OK = Fault.NONE
_RUNNING = Mode.RUNNING
_CMD = GuardedCommand
_new_command = tuple.__new__
