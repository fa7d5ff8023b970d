"""Fall and misuse patterns at the walker's handle, the same in every walker mode.

:class:`FallPatterns` raises ``EMERGENCY`` faults (walker wrench order ``f_x, f_y, f_z,
tau_z``, base frame, applied to the robot, z up):

- ``heavy_lean``: ``-f_z > lean`` (the paper's f_z rule: a stumble presses down), where
  ``lean`` is also at least the support load averaged over ``lean_tau`` s plus ``lean_offset``
  (a user who leans 38 N on the handles all the time is not falling; a stumble raises the load
  within a fraction of a second);
- ``push_excess``: ``f_x > push`` (the paper's f_x rule: a fall forward onto the walker, or
  an impossible push such as 499 N);
- ``pull_back``: ``f_x < -pull`` (falling backwards while holding on);
- ``side_push``: ``|f_y| > side`` (falling sideways);
- ``load_loss``: the support load drops from at least ``load_loss_from`` to below
  ``load_loss_to`` within ``load_loss_time`` while the walker moves (the user lets go all at
  once, or collapses away from the walker).

Thresholds are relative to the user where the learning walks define them
(:class:`UserProfile`: the user's normal push and load) and always clipped to
``[floor, hard]``: the *floor* is the default (the paper's 40 N), the *hard* limit is never
exceeded whatever was learned. :class:`MeasuredMotion` adds the measured walker motion:
non-finite state (``bad_state``), speed or acceleration beyond walking (``overspeed``,
``overaccel``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, nonnegative, positive
from .base import Action, MonitorFault, Observation, all_finite


@dataclass(frozen=True)
class UserProfile:
    """A user's normal handle forces, learned from their learning walks (N).

    ``push_p99`` / ``pull_p01``: 99th percentile of ``f_x`` and 1st percentile (<= 0 when they
    ever pull); ``side_p99``: 99th percentile of ``|f_y|``; ``load_p99``: 99th percentile of the
    support load ``-f_z``; ``load_mean``: its mean.
    """

    push_p99: float = 0.0
    pull_p01: float = 0.0
    side_p99: float = 0.0
    load_p99: float = 0.0
    load_mean: float = 0.0

    def __post_init__(self):
        for name in ("push_p99", "pull_p01", "side_p99", "load_p99", "load_mean"):
            v = getattr(self, name)
            if not math.isfinite(float(v)):
                raise ParameterError(name, v, "a finite number (N)")
        nonnegative("side_p99", self.side_p99)

    @classmethod
    def from_walks(cls, fx, fy, fz, hands_on=None) -> UserProfile:
        """From samples of learning walks: arrays (n,) of ``f_x, f_y, f_z`` (base frame, N);
        ``hands_on`` (n,) bool selects the samples where the user held the walker."""
        fx = finite_array("fx", fx, (None,))
        fy = finite_array("fy", fy, (fx.shape[0],))
        fz = finite_array("fz", fz, (fx.shape[0],))
        if hands_on is not None:
            m = np.asarray(hands_on, dtype=bool)
            if m.shape != fx.shape:
                raise ParameterError("hands_on.shape", m.shape, f"({fx.shape[0]},)")
            fx, fy, fz = fx[m], fy[m], fz[m]
        if fx.size < 50:
            raise ParameterError("fx.size", int(fx.size), ">= 50 samples with hands on")
        load = -fz
        return cls(
            push_p99=float(np.percentile(fx, 99)),
            pull_p01=float(min(0.0, np.percentile(fx, 1))),
            side_p99=float(np.percentile(np.abs(fy), 99)),
            load_p99=float(np.percentile(load, 99)),
            load_mean=float(np.mean(load)),
        )


@dataclass(frozen=True)
class FallParams:
    """Fall and misuse thresholds (N, s). Each pattern's threshold is
    ``clip(gain * normal + offset, floor, hard)`` from the :class:`UserProfile`.

    Defaults: lean floor 40 N (paper Sec 5), hard 60 N, ``load_p99 + 20 N``; push floor 40 N
    (paper), hard 120 N, ``1.5 push_p99 + 10 N``, raised by ``push_per_speed`` (80 Ns/m, the
    learning-mode VAC's damping) times the measured forward speed, never past the hard limit
    (the paper's user pushed 18 N at 0.17 m/s; a user walking at 0.6 m/s pushes the VAC with
    about 41-48 N in normal walking); pull floor 25 N, hard 40 N, ``|pull_p01| +
    15 N`` (the DMP walker's normal pulls reach about 16 N); side floor 45 N, hard 60 N,
    ``side_p99 + 20 N`` (a simulated 90 degree turn pushes the handle sideways with up to
    about 31 N, and the learning walks are straight); for ``grab_window`` (1 s) after a grab
    (the load rising through 8 N after at least ``grab_after`` = 0.5 s below 2 N, or
    after the start) only the hard lean limit, while the load
    average settles within ``lean_tau_grab`` (0.1 s) instead of ``lean_tau`` (3 s); load loss from >= 8 N to < 2 N within 0.15 s while moving faster
    than 0.05 m/s (OURS, docs/safety.md).
    """

    lean_floor: float = 40.0
    lean_hard: float = 60.0
    lean_offset: float = 20.0
    push_floor: float = 40.0
    push_hard: float = 120.0
    push_gain: float = 1.5
    push_offset: float = 10.0
    push_per_speed: float = 80.0
    lean_tau: float = 3.0
    lean_tau_grab: float = 0.1
    grab_window: float = 1.0
    grab_after: float = 0.5
    pull_floor: float = 25.0
    pull_hard: float = 40.0
    pull_offset: float = 15.0
    side_floor: float = 45.0
    side_hard: float = 60.0
    side_offset: float = 20.0
    load_loss_from: float = 8.0
    load_loss_to: float = 2.0
    load_loss_time: float = 0.15
    load_loss_speed: float = 0.05

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            if name.endswith("_offset") or name in ("push_gain", "push_per_speed"):
                nonnegative(name, getattr(self, name))
            else:
                positive(name, getattr(self, name))
        for pat in ("lean", "push", "pull", "side"):
            lo, hi = getattr(self, f"{pat}_floor"), getattr(self, f"{pat}_hard")
            if lo > hi:
                raise ParameterError(f"{pat}_floor", lo, f"<= {pat}_hard = {hi}")
        if self.load_loss_to >= self.load_loss_from:
            raise ParameterError(
                "load_loss_to", self.load_loss_to, f"< load_loss_from = {self.load_loss_from}"
            )

    def thresholds(self, profile: UserProfile | None) -> dict[str, float]:
        """``{"lean", "push", "pull", "side"}`` in N for a user (None: the floors)."""
        if profile is None:
            return {k: getattr(self, f"{k}_floor") for k in ("lean", "push", "pull", "side")}
        rel = {
            "lean": profile.load_p99 + self.lean_offset,
            "push": self.push_gain * profile.push_p99 + self.push_offset,
            "pull": -profile.pull_p01 + self.pull_offset,
            "side": profile.side_p99 + self.side_offset,
        }
        return {
            k: min(max(v, getattr(self, f"{k}_floor")), getattr(self, f"{k}_hard"))
            for k, v in rel.items()
        }


class FallPatterns:
    """Emergency patterns at the handle (module docstring)."""

    name = "fall_patterns"

    def __init__(self, params: FallParams | None = None, profile: UserProfile | None = None):
        self.params = params or FallParams()
        if not isinstance(self.params, FallParams):
            raise ParameterError("params", params, "a FallParams")
        if profile is not None and not isinstance(profile, UserProfile):
            raise ParameterError("profile", profile, "a UserProfile or None")
        self.profile = profile
        th = self.params.thresholds(profile)
        self.lean, self.push, self.pull, self.side = th["lean"], th["push"], th["pull"], th["side"]
        self.reset()

    def reset(self) -> None:
        self._loaded_t = -math.inf  # last time the load was >= load_loss_from
        self._load_avg = math.nan  # slow average of the support load (N), see check()
        self._avg_t = math.nan
        self._unloaded_t = None  # since when the load is below load_loss_to (None: it is not)
        self._off_len, self._off_end = 0.0, -math.inf  # the last hands-off interval (s)
        self._first = True
        self._grab_t = -math.inf  # time of the last grab (the load rising from unloaded)

    def check(self, obs: Observation) -> MonitorFault | None:
        w = obs.wrench
        if w is None or len(w) < 3 or not all_finite(w[:3]) or obs.out_of_range:
            return None  # no pattern in data the sensor itself disowns (range monitor stops)
        fx, fy, fz = w[0], w[1], w[2]
        t = obs.t
        # a user's steady support load is not a fall: the lean threshold sits lean_offset above
        # the load averaged over lean_tau s (a stumble presses down within a fraction of that),
        # never below the floor or the user's learned threshold, never above the hard limit
        p = self.params
        load = -fz
        if math.isnan(self._load_avg):  # the first sample: its load, unless it is already a fall
            self._load_avg, self._avg_t = (max(load, 0.0) if load <= self.lean else 0.0), t
        elif not t > self._avg_t:
            pass
        else:
            # for grab_window s after the hands come onto the handle (the load rising through
            # load_loss_from from below load_loss_to) the average follows within lean_tau_grab
            # and only the hard limit is a fall: a user whose normal support load is above the
            # floor must be able to take hold of a walker that does not know them yet
            grabbing = t - self._grab_t <= p.grab_window
            a = min((t - self._avg_t) / (p.lean_tau_grab if grabbing else p.lean_tau), 1.0)
            self._load_avg += a * (max(load, 0.0) - self._load_avg)
            self._avg_t = t
        self._track_grab(load, t)
        if t - self._grab_t <= p.grab_window:
            lean = p.lean_hard
        else:
            lean = min(max(self.lean, self._load_avg + p.lean_offset), p.lean_hard)
        if load > lean:
            return self._fault("heavy_lean", t, f"f_z = {fz:.1f} N < -{lean:.0f}")
        # the push a steady walk at the measured speed needs (the walker's damping, up to the
        # learning mode's 80 Ns/m) is not a fall: a forward fall pushes before the walker moves
        v_x = obs.velocity[0] if obs.velocity else 0.0
        push = self.push
        if math.isfinite(v_x) and v_x > 0.0:
            push = min(push + self.params.push_per_speed * v_x, self.params.push_hard)
        if fx > push:
            return self._fault("push_excess", t, f"f_x = {fx:.1f} N > {push:.0f}")
        if fx < -self.pull:
            return self._fault("pull_back", t, f"f_x = {fx:.1f} N < -{self.pull:.0f}")
        if abs(fy) > self.side:
            return self._fault("side_push", t, f"|f_y| = {abs(fy):.1f} N > {self.side:.0f}")
        if load >= p.load_loss_from:
            self._loaded_t = t
        elif load < p.load_loss_to and t - self._loaded_t <= p.load_loss_time:
            moving = any(abs(v) > p.load_loss_speed for v in obs.velocity[:2]) or any(
                abs(v) > p.load_loss_speed for v in obs.command[:2]
            )
            if moving:
                self._loaded_t = -math.inf
                return self._fault("load_loss", t, f"load fell to {load:.1f} N while moving")
        return None

    def _track_grab(self, load: float, t: float) -> None:
        """A grab: the load reaching load_loss_from within 0.2 s of the end of a hands-off
        interval (below load_loss_to) of at least grab_after s; the start counts as one."""
        p = self.params
        if load < p.load_loss_to:
            if self._unloaded_t is None:
                self._unloaded_t = -math.inf if self._first else t
        else:
            if self._unloaded_t is not None:
                self._off_len, self._off_end, self._unloaded_t = t - self._unloaded_t, t, None
            if load >= p.load_loss_from and self._off_len >= p.grab_after:
                if t - self._off_end <= 0.2:
                    self._grab_t = t
                self._off_len = 0.0
        self._first = False

    def _fault(self, code: str, t: float, detail: str) -> MonitorFault:
        return MonitorFault(code, self.name, t, Action.EMERGENCY, detail)


@dataclass(frozen=True)
class MeasuredMotionParams:
    """``speed_max`` (m/s, planar translational speed), ``yaw_rate_max`` (rad/s),
    ``accel_max`` (m/s^2, speeding up only) and ``accel_window`` (s, the difference quotient's
    span). Defaults 0.9 m/s, 1.2 rad/s, 2.0 m/s^2, 0.05 s: 1.5 times the command limits
    (:class:`~wmm_assist.safety.motion.WalkerMotionLimits`) and twice the base's 1 m/s^2; a
    walker moving beyond them is being pushed or dragged, not walked with."""

    speed_max: float = 0.9
    yaw_rate_max: float = 1.2
    accel_max: float = 2.0
    accel_window: float = 0.05

    def __post_init__(self):
        for name in ("speed_max", "yaw_rate_max", "accel_max", "accel_window"):
            positive(name, getattr(self, name))


class MeasuredMotion:
    """``bad_state`` (non-finite measured velocity), ``overspeed``, ``overaccel`` (EMERGENCY)."""

    name = "measured_motion"

    def __init__(self, params: MeasuredMotionParams | None = None):
        self.params = params or MeasuredMotionParams()
        if not isinstance(self.params, MeasuredMotionParams):
            raise ParameterError("params", params, "a MeasuredMotionParams")
        self.reset()

    def reset(self) -> None:
        self._hist: list[tuple[float, float]] = []

    def check(self, obs: Observation) -> MonitorFault | None:
        v = obs.velocity
        t = obs.t
        if not all_finite(v) or not math.isfinite(t) or not all_finite(obs.extra.get("q", ())):
            return MonitorFault("bad_state", self.name, t, Action.STOP, "non-finite state")
        p = self.params
        speed = math.hypot(v[0], v[1])
        if speed > p.speed_max:
            return MonitorFault(
                "overspeed", self.name, t, Action.EMERGENCY, f"speed {speed:.2f} m/s"
            )
        if len(v) > 2 and abs(v[2]) > p.yaw_rate_max:
            return MonitorFault(
                "overspeed", self.name, t, Action.EMERGENCY, f"yaw rate {v[2]:.2f} rad/s"
            )
        h = self._hist
        h.append((t, speed))
        while len(h) > 2 and t - h[1][0] >= p.accel_window - 1e-9:
            h.pop(0)
        t0, s0 = h[0]
        if t - t0 >= p.accel_window - 1e-9:
            acc = (speed - s0) / (t - t0)
            if acc > p.accel_max:
                return MonitorFault(
                    "overaccel", self.name, t, Action.EMERGENCY, f"speeding up {acc:.1f} m/s^2"
                )
        return None
