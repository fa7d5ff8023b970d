"""Parameters and scripted events of :class:`~wmm_assist.sim.people.walking_person.WalkingPerson`.

Defaults are the paper's user (Sec 7.2: 0.1741 m/s, 2.25 s gait, 300 N/m / 30 N s/m arms)
without any variability; the population prior (:mod:`wmm_assist.sim.people.prior`) draws
everything else. Every field is checked; the physical ones against the plausibility ranges of
:mod:`wmm_assist.sim.people.plausible` (``mean_speed = 1e9`` is refused with the range).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from types import MappingProxyType
from typing import Any

from ...core.errors import ParameterError
from ...core.validation import in_range, nonnegative, positive
from .person import unit_vector
from .plausible import plausible
from .timeline import REQUIRED, EventSpec, _bool, _pace_factor


@dataclass(frozen=True)
class WalkingPersonParams:
    """Parameters of a walking person holding the walker (SI units; angles in rad).

    Attributes
    ----------
    mean_speed : float
        Intended mean walking speed ``v_bar``, m/s.
    gait_period : float
        Mean gait-cycle (stride) period ``T``, s.
    speed_amplitude : float
        Relative within-stride modulation ``a`` of the intended speed, [0, 1).
    heading : tuple of 2 floats
        Initial walking direction, world xy (normalised).
    gait_phase : float
        Gait phase at t = 0 (fraction of a cycle), [0, 1).
    body_mass : float
        ``m``, kg: the body the propulsion accelerates and the arms pull.
    propulsion_time : float
        ``tau_p``, s: relaxation time of the propulsion toward the intended speed.
    integral_time : float
        ``T_i``, s: the slow correction by which the mean speed reaches the intent despite a
        steady load in the arms (0: none).
    centring_time : float
        ``T_c``, s: how fast the person steps sideways back behind the bar's centre.
    propulsion_max : float
        Saturation of the propulsive force norm, N.
    arm_stiffness, arm_damping : float
        ``k`` (N/m), ``c`` (N s/m) of both arms together at the handle-bar centre (each arm
        holds ``k / 2`` and ``c / 2``).
    push_max : float
        Saturation of the horizontal handle force norm (both hands), N.
    comfort_force, stop_force : float
        Filtered push (N) above which the person lowers their intent, and at which they stop.
    lag_gain, lead_gain : float
        Active reaction, N s/m: extra propulsion per m/s the walker lags the intent, and extra
        braking per m/s it runs ahead (through the legs: the arms pass it to the handles).
    min_reach, rest_reach, max_reach : float
        Arm compression limit, rest length, arm's reach (let go beyond it), m.
    hand_offset : float
        Half the distance between the two handles, m (the project's walker: 0.19).
    support_load, support_swing : float
        Mean downward load on the handles (N) and its gait-phase swing amplitude (N).
    support_phase : float or None
        Phase of the swing against the speed modulation, rad (None: drawn from the seed).
    vertical_max : float
        Saturation of the downward force, N.
    speed_time_constant : float
        Smoothing of stop / go / pace changes, s.
    approach_speed : float
        Speed at which a person who wants to hold walks up to the handles, m/s.
    regrab, start_walking : bool
        Take hold again after a runaway release; start walking at t = 0.
    stride_period_cv, stride_speed_cv, stride_correlation : float
        Stride-to-stride variability (see :mod:`~wmm_assist.sim.people.gait_variability`).
    trial_speed_cv, trial_period_cv : float
        Walk-to-walk variation of ``v_bar`` and ``T`` (drawn at each reset).
    force_noise : float
        Std of white noise on each component of the handle force (sum of both hands), N.
    fatigue_speed_per_min, fatigue_load_per_min : float
        Slow drift: fraction of the intended speed lost, and of support load gained, per minute.
    regrip_hold : float
        Default time a deliberate re-grip is held still, s.
    """

    mean_speed: float = 0.1741
    gait_period: float = 2.25
    speed_amplitude: float = 0.3
    heading: tuple[float, float] = (1.0, 0.0)
    gait_phase: float = 0.0
    body_mass: float = 70.0
    propulsion_time: float = 0.5
    integral_time: float = 2.0
    centring_time: float = 1.0
    propulsion_max: float = 200.0
    arm_stiffness: float = 300.0
    arm_damping: float = 30.0
    push_max: float = 60.0
    comfort_force: float = 25.0
    stop_force: float = 45.0
    lag_gain: float = 0.0
    lead_gain: float = 0.0
    min_reach: float = 0.15
    rest_reach: float = 0.35
    max_reach: float = 0.55
    hand_offset: float = 0.19
    support_load: float = 10.0
    support_swing: float = 3.0
    support_phase: float | None = None
    vertical_max: float = 150.0
    speed_time_constant: float = 0.3
    approach_speed: float = 0.15
    regrab: bool = True
    start_walking: bool = True
    stride_period_cv: float = 0.0
    stride_speed_cv: float = 0.0
    stride_correlation: float = 0.3
    trial_speed_cv: float = 0.0
    trial_period_cv: float = 0.0
    force_noise: float = 0.0
    fatigue_speed_per_min: float = 0.0
    fatigue_load_per_min: float = 0.0
    regrip_hold: float = 1.0

    def __post_init__(self):
        plausible("mean_speed", self.mean_speed)
        plausible("gait_period", self.gait_period)
        in_range("speed_amplitude", self.speed_amplitude, 0.0, 1.0, high_open=True)
        unit_vector("heading", self.heading, 2)
        in_range("gait_phase", self.gait_phase, 0.0, 1.0, high_open=True)
        plausible("body_mass", self.body_mass)
        plausible("propulsion_time", self.propulsion_time)
        if self.integral_time != 0.0:
            in_range("integral_time", self.integral_time, 0.5, 60.0)
        in_range("centring_time", self.centring_time, 0.1, 30.0)
        plausible("propulsion_max", self.propulsion_max)
        plausible("arm_stiffness", self.arm_stiffness)
        plausible("arm_damping", self.arm_damping)
        plausible("push_max", self.push_max)
        nonnegative("comfort_force", self.comfort_force)
        in_range("stop_force", self.stop_force, self.comfort_force, self.push_max, low_open=True)
        plausible("lag_gain", self.lag_gain, "reaction_gain")
        plausible("lead_gain", self.lead_gain, "reaction_gain")
        in_range("min_reach", self.min_reach, 0.0, 1.0, low_open=True)
        in_range("rest_reach", self.rest_reach, self.min_reach, 1.2, low_open=True)
        in_range("max_reach", self.max_reach, self.rest_reach, 1.5, low_open=True)
        in_range("hand_offset", self.hand_offset, 0.05, 0.5)
        plausible("support_load", self.support_load)
        plausible("support_swing", self.support_swing)
        if self.support_phase is not None:
            in_range("support_phase", self.support_phase, -2 * math.pi, 2 * math.pi)
        in_range("vertical_max", self.vertical_max, self.support_load + self.support_swing, 2000.0)
        nonnegative("speed_time_constant", self.speed_time_constant)
        positive("approach_speed", self.approach_speed)
        plausible("approach_speed", self.approach_speed, "speed")
        for name in ("regrab", "start_walking"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, getattr(self, name), "true or false")
        for name in ("stride_period_cv", "stride_speed_cv", "trial_speed_cv", "trial_period_cv"):
            plausible(name, getattr(self, name), "cv")
        in_range("stride_correlation", self.stride_correlation, 0.0, 0.95)
        plausible("force_noise", self.force_noise)
        plausible("fatigue_speed_per_min", self.fatigue_speed_per_min, "fatigue_per_min")
        plausible("fatigue_load_per_min", self.fatigue_load_per_min, "fatigue_per_min")
        in_range("regrip_hold", self.regrip_hold, 0.0, 30.0, low_open=True)

    def as_row(self) -> dict[str, Any]:
        """Flat dict of plain numbers (one row of a people table; heading as two columns)."""
        row = asdict(self)
        hx, hy = row.pop("heading")
        row["heading_x"], row["heading_y"] = float(hx), float(hy)
        if row["support_phase"] is None:
            row["support_phase"] = math.nan
        return row


def _speed(name: str, value: Any) -> float:
    return plausible(name, value, "speed")


def _angle_deg(name: str, value: Any) -> float:
    return in_range(name, value, -180.0, 180.0)


WALKING_EVENTS: EventSpec = MappingProxyType(
    {
        # intent ramps to standing (gait stops) / walks again
        "stop": {},
        "go": {},
        # scale the mean intended speed by factor (0, 3] / set it to `value` m/s
        "pace": {"factor": (REQUIRED, _pace_factor)},
        "speed": {"value": (REQUIRED, _speed)},
        # the mean support load ramps linearly to `load` N over `duration` s
        "lean": {"load": (REQUIRED, nonnegative), "duration": (0.5, nonnegative)},
        # press down with `force` N (and lunge forward with `push` N) for `duration` s, linear
        # rise / fall of `rise` s; `halt`: the intent drops to standing at once
        "stumble": {
            "force": (REQUIRED, nonnegative),
            "duration": (0.5, positive),
            "rise": (0.05, nonnegative),
            "halt": (True, _bool),
            "push": (0.0, nonnegative),
        },
        # let go of both handles (forces 0); `walk`: keep walking (else stand still)
        "release": {"walk": (False, _bool)},
        "grab": {},
        # turn the intended heading by `angle` degrees (+: left, counter-clockwise seen from
        # above) along a minimum-jerk profile of `duration` s
        "turn": {"angle": (90.0, _angle_deg), "duration": (4.0, positive)},
        # a deliberate re-grip: hands off for `off` s, take hold, stand still holding for `hold`
        # s (default: the person's regrip_hold), then walk again if `go`
        "regrip": {
            "off": (0.3, nonnegative),
            "hold": (None, lambda n, v: v if v is None else positive(n, v)),
            "go": (False, _bool),
        },
    }
)
"""Events a :class:`~wmm_assist.sim.people.walking_person.WalkingPerson` understands."""
