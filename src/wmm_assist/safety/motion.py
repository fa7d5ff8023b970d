"""Speed, acceleration and wheel-speed limits for walking assistance, on the final command.

:class:`WalkerMotionLimits` declares the limits (base frame, at the handle: ``v_x`` forward,
``v_y`` left, ``omega_z``); :class:`MotionLimiter` applies them to every command of every mode:

1. non-finite input -> ``None`` (the caller stops);
2. each axis clipped into its box, asymmetric in x (``-v_backward <= v_x <= v_forward``);
3. with a wheel map ``M`` (4 x 3, twist -> wheel rates, rad/s), the whole twist is scaled so
   that ``max |M v| <= wheel_speed_max`` (the axes together never exceed the base's wheels);
4. the change from the previous command is scaled *uniformly* so that every axis changes by at
   most ``accel_i dt`` (times ``soft_factor`` during a soft start, for an axis speeding up). The result is a convex
   combination of the previous command and the target, so it stays inside every convex limit
   both satisfy (box and wheel polytope).

Defaults and sources (docs/safety.md): 0.6 m/s forward, at the top of the comfortable gait
speed of frail older adults and rollator users (Studenski et al. 2011, "Gait speed and
survival in older adults", JAMA 305(1): speeds below about 0.6 m/s go with frailty; the
paper's own user walks at 0.17 m/s); 0.15 m/s backwards and 0.2 m/s sideways (older adults
step back and sideways at a fraction of their forward speed, and a walker moving toward the
user is the hazard the issue names); 0.6 rad/s yaw (a 90 degree turn in 2.6 s); 1.0 m/s^2
forward, the base's own straight-line limit (13.1 rad/s^2 at r = 0.0762 m, ``robot/spec.py``)
and within the 1-1.5 m/s^2 comfort limit for standing passengers (Hoberock 1977, a survey of
longitudinal acceleration comfort studies, ASME J. Dyn. Syst. Meas. Control); 0.5 m/s^2
sideways, 1.5 rad/s^2 yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import in_range, positive

#: Straight-line wheel-speed limit of the base (rad/s), ``MecanumBase.wheel_speed_limit``.
BASE_WHEEL_SPEED_LIMIT = 13.1


@dataclass(frozen=True)
class WalkerMotionLimits:
    """Declared command limits of the walker (m/s, rad/s, m/s^2, rad/s^2; module docstring).

    ``soft_factor`` in (0, 1]: acceleration scale during the soft start after a reset;
    ``soft_time`` (s): its duration.
    """

    v_forward: float = 0.6
    v_backward: float = 0.15
    v_side: float = 0.2
    yaw_rate: float = 0.6
    accel_x: float = 1.0
    accel_y: float = 0.5
    accel_yaw: float = 1.5
    wheel_speed_max: float = BASE_WHEEL_SPEED_LIMIT
    soft_factor: float = 0.25
    soft_time: float = 3.0

    def __post_init__(self):
        for name in (
            "v_forward",
            "v_backward",
            "v_side",
            "yaw_rate",
            "accel_x",
            "accel_y",
            "accel_yaw",
            "wheel_speed_max",
            "soft_time",
        ):
            positive(name, getattr(self, name))
        in_range("soft_factor", self.soft_factor, 0.0, 1.0, low_open=True)

    @property
    def lower(self) -> tuple[float, float, float]:
        return (-self.v_backward, -self.v_side, -self.yaw_rate)

    @property
    def upper(self) -> tuple[float, float, float]:
        return (self.v_forward, self.v_side, self.yaw_rate)

    @property
    def accel(self) -> tuple[float, float, float]:
        return (self.accel_x, self.accel_y, self.accel_yaw)

    def within(self, v, prev=None, dt: float | None = None, tol: float = 1e-9) -> bool:
        """Whether ``v`` (3,) keeps the box (and, with ``prev`` and ``dt``, the rates)."""
        lo, hi = self.lower, self.upper
        if not all(lo[i] - tol <= v[i] <= hi[i] + tol for i in range(3)):
            return False
        if prev is not None and dt is not None:
            return all(abs(v[i] - prev[i]) <= self.accel[i] * dt + tol for i in range(3))
        return True


class MotionLimiter:
    """Apply :class:`WalkerMotionLimits` tick by tick (module docstring)."""

    def __init__(self, limits: WalkerMotionLimits | None = None):
        self.limits = limits or WalkerMotionLimits()
        if not isinstance(self.limits, WalkerMotionLimits):
            raise ParameterError("limits", limits, "a WalkerMotionLimits")
        self._lo = self.limits.lower
        self._hi = self.limits.upper
        self._acc = self.limits.accel
        self.reset()

    def reset(self, prev=(0.0, 0.0, 0.0)) -> None:
        """Restart from ``prev`` (the command last sent), normal acceleration."""
        self.prev = tuple(float(v) for v in prev)
        self.soft_until = -math.inf

    def soft_start(self, t: float) -> None:
        """From now (``t``, s) to ``t + soft_time`` the accelerations are ``soft_factor``."""
        self.soft_until = t + self.limits.soft_time

    def target(self, desired, wheel_map=None) -> tuple[float, float, float] | None:
        """Steps 1-3 (box and wheels) without the rate limit; None if not 3 finite numbers."""
        try:
            d0, d1, d2 = desired  # unpacked first: no generator per tick
            d0, d1, d2 = float(d0), float(d1), float(d2)
        except (TypeError, ValueError):
            return None
        if not (math.isfinite(d0) and math.isfinite(d1) and math.isfinite(d2)):
            return None
        lo, hi = self._lo, self._hi
        v = (min(max(d0, lo[0]), hi[0]), min(max(d1, lo[1]), hi[1]), min(max(d2, lo[2]), hi[2]))
        if wheel_map is not None:
            if (
                type(wheel_map) is np.ndarray
                and wheel_map.shape == (4, 3)
                and (wheel_map.dtype.kind == "f")
            ):
                # fast path: sum_j |M_ij v_j| bounds |(M v)_i|; clearly below the limit, numpy's
                # peak (a few ulps from it at most) is too, so v is returned unscaled as below
                a0, a1, a2 = abs(v[0]), abs(v[1]), abs(v[2])
                lim = self.limits.wheel_speed_max * (1.0 - 1e-9)
                for r0, r1, r2 in wheel_map.tolist():
                    if not abs(r0) * a0 + abs(r1) * a1 + abs(r2) * a2 <= lim:  # (NaN: too)
                        break
                else:
                    return v
            peak = float(np.abs(np.asarray(wheel_map, dtype=float) @ v).max())
            wmax = self.limits.wheel_speed_max
            if not math.isfinite(peak):
                return None
            if peak > wmax:
                k = wmax / peak
                v = (v[0] * k, v[1] * k, v[2] * k)
        return v

    def step(self, dt: float, desired, t: float = 0.0, wheel_map=None):
        """The limited command (3,) for this tick, or None for a non-finite ``desired``."""
        v = self.target(desired, wheel_map)
        if v is None:
            return None
        f = self.limits.soft_factor if t < self.soft_until else 1.0
        p = self.prev
        k = 1.0
        for i in range(3):
            d = abs(v[i] - p[i])
            # the soft start slows speeding up only; slowing down keeps the full limit
            da = self._acc[i] * dt * (f if abs(v[i]) > abs(p[i]) else 1.0)
            if d > da:
                k = min(k, da / d)
        out = tuple(p[i] + k * (v[i] - p[i]) for i in range(3)) if k < 1.0 else v
        self.prev = out
        return out


@dataclass(frozen=True)
class PullGovernorParams:
    """The walker must not pull its user (a walker that runs ahead tows a frail person).

    While the handle force reads a pull ``f_x < -start`` (N) with the walker going forward,
    the forward command is lowered by up to ``accel_x dt`` per tick, in proportion to how far
    the pull is between ``start`` and ``full`` (N): a gentle slow-down at a light pull, the
    full deceleration limit from ``full`` on. Defaults 5 N and 10 N (the walker-emergency
    resume goal: handle force never below -10 N). ``enabled=False`` turns it off.
    """

    start: float = 5.0
    full: float = 10.0
    enabled: bool = True

    def __post_init__(self):
        positive("start", self.start)
        in_range("full", self.full, self.start, 1e4, low_open=True)
        if not isinstance(self.enabled, bool):
            raise ParameterError("enabled", self.enabled, "True or False")

    def cap(self, desired_x: float, prev_x: float, f_x: float, accel_x: float, dt: float):
        """The forward command after the governor (m/s)."""
        if not self.enabled or not (f_x < -self.start) or desired_x <= 0.0 or prev_x <= 0.0:
            return desired_x
        frac = min(1.0, (-f_x - self.start) / (self.full - self.start))
        return min(desired_x, max(0.0, prev_x - frac * accel_x * dt))


def wheel_limit_scale(wheels, wheel_speed_max: float = BASE_WHEEL_SPEED_LIMIT) -> float:
    """Factor in (0, 1] that brings ``max |wheels|`` within ``wheel_speed_max`` (1 if within;
    0 for non-finite wheels)."""
    w = np.asarray(wheels, dtype=float)
    peak = float(np.max(np.abs(w))) if w.size else 0.0
    if not math.isfinite(peak):
        return 0.0
    return 1.0 if peak <= wheel_speed_max else wheel_speed_max / peak
