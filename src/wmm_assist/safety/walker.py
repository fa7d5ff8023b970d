"""The walker's safety layer: every monitor for the walker, composed in one object.

:class:`WalkerSafety` is what :class:`~wmm_assist.skills.walker.controller.WalkerController`
uses in every mode. Per tick:

1. :meth:`WalkerSafety.observe` parses the sample (never raises), runs the hands-on detector,
   every monitor (:func:`walker_monitors`) and, while latched, the re-grip gesture; it
   returns the :class:`~wmm_assist.safety.base.Observation` (``wrench`` parsed, ``hands_on``)
   and whether the skill may compute a command (:attr:`WalkerSafety.running`);
2. the skill computes its desired base-frame command ``(v_x, v_y, omega_z)``;
3. :meth:`WalkerSafety.command` returns the command to send: limited by
   :class:`~wmm_assist.safety.motion.WalkerMotionLimits` (and the wheel map), or the brake
   profile of the latched stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import positive
from .base import Action, MonitorFault, Observation, parse_vector
from .falls import FallParams, FallPatterns, MeasuredMotion, MeasuredMotionParams, UserProfile
from .input import (
    BiasDrift,
    BiasDriftParams,
    FrozenSignal,
    FrozenSignalParams,
    SampleValidity,
    SensorRange,
    SensorRangeParams,
    Staleness,
    StalenessParams,
)
from .motion import MotionLimiter, PullGovernorParams, WalkerMotionLimits
from .presence import HandsOffTimeout, HandsOffTimeoutParams, HandsOnDetector, HandsOnParams
from .stop import BrakeParams, LatchedStop, RegripParams, RegripReset, StopState
from .supervisor import SafeCommand, Supervisor

#: Axia80 range of the walker's wrench (f_x, f_y, f_z, tau_z), N and N m.
WALKER_SENSOR_RANGE = (500.0, 500.0, 900.0, 20.0)


@dataclass(frozen=True)
class WalkerSafetyParams:
    """Every parameter of the walker's safety layer (defaults: docs/safety.md).

    ``regrip_reset``: the re-grip gesture resets a latched stop (the simulator's stand-in for
    a reset button); ``False``: only :meth:`WalkerSafety.request_reset`. ``bias_check``,
    ``frozen_check`` and ``falls_check`` switch those monitors (all on by default; the fall
    patterns are off only for the paper-literal "barrier only" variant of the experiments,
    where the DMP's own Algorithm 2 emergency rule acts alone).
    """

    range: SensorRangeParams = field(default_factory=lambda: SensorRangeParams(WALKER_SENSOR_RANGE))
    staleness: StalenessParams = field(default_factory=StalenessParams)
    frozen: FrozenSignalParams = field(default_factory=FrozenSignalParams)
    bias: BiasDriftParams = field(default_factory=BiasDriftParams)
    hands_on: HandsOnParams = field(default_factory=HandsOnParams)
    hands_off: HandsOffTimeoutParams = field(default_factory=HandsOffTimeoutParams)
    falls: FallParams = field(default_factory=FallParams)
    motion: MeasuredMotionParams = field(default_factory=MeasuredMotionParams)
    limits: WalkerMotionLimits = field(default_factory=WalkerMotionLimits)
    pull: PullGovernorParams = field(default_factory=PullGovernorParams)
    brake: BrakeParams = field(default_factory=BrakeParams)
    regrip: RegripParams = field(default_factory=RegripParams)
    regrip_reset: bool = True
    bias_check: bool = True
    frozen_check: bool = True
    falls_check: bool = True

    def __post_init__(self):
        kinds = {
            "range": SensorRangeParams,
            "staleness": StalenessParams,
            "frozen": FrozenSignalParams,
            "bias": BiasDriftParams,
            "hands_on": HandsOnParams,
            "hands_off": HandsOffTimeoutParams,
            "falls": FallParams,
            "motion": MeasuredMotionParams,
            "limits": WalkerMotionLimits,
            "pull": PullGovernorParams,
            "brake": BrakeParams,
            "regrip": RegripParams,
        }
        for name, cls in kinds.items():
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(name, getattr(self, name), f"a {cls.__name__}")
        for name in ("regrip_reset", "bias_check", "frozen_check", "falls_check"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, getattr(self, name), "True or False")
        if len(self.range.range) != 4:
            raise ParameterError(
                "range.range", self.range.range, "4 entries (f_x, f_y, f_z, tau_z)"
            )


def walker_monitors(params: WalkerSafetyParams, profile: UserProfile | None, dt: float) -> list:
    """The walker's monitors, in order: input validity, range, staleness, frozen signal, bias
    drift, hands-off timeout, fall patterns, measured motion."""
    mons: list = [SampleValidity(), SensorRange(params.range), Staleness(params.staleness)]
    if params.frozen_check:
        mons.append(FrozenSignal(params.frozen))
    if params.bias_check:
        mons.append(BiasDrift(params.bias, dt))
    mons.append(HandsOffTimeout(params.hands_off))
    if params.falls_check:
        mons.append(FallPatterns(params.falls, profile))
    mons.append(MeasuredMotion(params.motion))
    return mons


class WalkerSafety:
    """The walker's supervisor (module docstring).

    Parameters
    ----------
    params : WalkerSafetyParams, optional
    profile : UserProfile, optional
        The user's normal forces (from the learning walks): sets the fall thresholds.
    dt : float
        Nominal control period (s) for the windowed monitors.
    """

    def __init__(
        self,
        params: WalkerSafetyParams | None = None,
        profile: UserProfile | None = None,
        dt: float = 0.01,
    ):
        self.params = params or WalkerSafetyParams()
        if not isinstance(self.params, WalkerSafetyParams):
            raise ParameterError("params", params, "a WalkerSafetyParams")
        self.dt = positive("dt", dt)
        self.profile = profile
        self.hands = HandsOnDetector(self.params.hands_on, dt)
        self.regrip = RegripReset(self.params.regrip, dt)
        self.supervisor = Supervisor(
            walker_monitors(self.params, profile, dt),
            MotionLimiter(self.params.limits),
            LatchedStop(self.params.brake),
        )
        self.obs = Observation()
        self.reset()

    def reset(self) -> None:
        """Power-on state (nothing latched)."""
        self.supervisor.reset()
        self.hands.reset()
        self.regrip.reset()
        self.obs = Observation()

    @property
    def running(self) -> bool:
        return self.supervisor.running

    @property
    def events(self) -> list[tuple[float, str, str]]:
        return self.supervisor.events

    @property
    def fall_thresholds(self) -> dict[str, float]:
        """The fall patterns' thresholds in use (N)."""
        return self.params.falls.thresholds(self.profile)

    def observe(
        self,
        t: float,
        raw,
        stamp: float,
        out_of_range: bool = False,
        velocity=(0.0, 0.0, 0.0),
        q=(),
        sample=None,
    ) -> Observation:
        """One tick's checks. ``raw``: the walker wrench ``(f_x, f_y, f_z, tau_z)`` as received
        (anything); ``velocity``: measured base-frame ``(v_x, v_y, omega_z)``; ``q``: the
        measured joint state (checked for finiteness); ``sample``: the raw sensor output (6,)
        in the sensor frame, if available (the frozen-signal check uses it)."""
        obs = self.obs
        try:
            obs.t = float(t)
        except (TypeError, ValueError):
            obs.t = math.nan
        try:
            obs.stamp = float(stamp)
        except (TypeError, ValueError):
            obs.stamp = math.nan
        obs.raw = raw
        obs.wrench = parse_vector(raw, 4)
        obs.out_of_range = bool(out_of_range) if isinstance(out_of_range, bool) else True
        vel = parse_vector(velocity, 3)
        obs.velocity = vel if vel is not None else (math.nan,) * 3
        obs.command = self.supervisor.limiter.prev
        obs.extra["q"] = _floats(q)
        obs.extra["sample"] = None if sample is None else parse_vector(sample, 6)
        self.hands.update(obs)
        sup = self.supervisor
        if not math.isfinite(obs.t):
            sup.trip(MonitorFault("bad_state", "walker_safety", 0.0, Action.STOP, "time"))
            return obs
        sup.observe(obs)
        if self.params.regrip_reset and self.regrip.update(obs, sup.state is StopState.LATCHED):
            self.request_reset(obs.t, "regrip")
            obs.hands_on = False
        return obs

    def command(self, dt: float, desired, t: float, wheel_map=None) -> SafeCommand:
        """The command to send (module docstring); a pull at the handle lowers the forward
        command (:class:`~wmm_assist.safety.motion.PullGovernorParams`)."""
        w = self.obs.wrench
        if desired is not None and w is not None and self.supervisor.running:
            try:
                d0, d1, d2 = desired  # unpacked first: no generator per tick
                d0, d1, d2 = float(d0), float(d1), float(d2)
                prev = self.supervisor.limiter.prev[0]
                lim = self.params.limits
                d0 = self.params.pull.cap(d0, prev, w[0], lim.accel_x, dt)
                desired = (d0, d1, d2)
            except (TypeError, ValueError):
                pass  # the supervisor reports a malformed desired command
        return self.supervisor.command(dt, desired, t, wheel_map)

    def request_reset(self, t: float, source: str = "api") -> bool:
        """Reset a latched stop (refused unless latched at standstill). Hands-on is decided
        afresh: the walker moves again only once the user pushes or walks (a live grip), not
        because someone still rests on the handle."""
        if not self.supervisor.request_reset(t, source):
            return False
        self.hands.reset()
        return True

    def signals(self) -> dict[str, float]:
        sig = self.supervisor.signals()
        sig["hands_on"] = 1.0 if self.obs.hands_on else 0.0
        return sig


def _floats(q) -> tuple[float, ...]:
    if isinstance(q, np.ndarray) and q.ndim == 1 and q.dtype == np.float64:
        return tuple(q.tolist())  # the same Python floats, without a float() call per entry
    try:
        return tuple(float(v) for v in q)
    except (TypeError, ValueError):
        return (math.nan,)
