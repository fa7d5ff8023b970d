"""Plausibility ranges of the simulated people's parameters (SI units), with their reasons.

A parameter outside its range is refused with :class:`~wmm_assist.core.errors.ParameterError`
naming the parameter, the value and the range (e.g. ``mean_speed = 1e9`` m/s). The ranges are
wide on purpose: they bound what a human can be, not what the population prior draws (the
prior's ranges are narrower, see docs/people.md). Sources:

- walking speed: the fastest comfortable and maximal gait of older adults stays under 2 m/s
  (Bohannon & Williams Andrews 2011, Physiotherapy 97:182-189); frail rollator users walk at
  0.1-0.3 m/s (the paper's user: 0.174 m/s);
- stride (gait cycle) period: 0.6-4 s covers running-pace cadence to very slow shuffling gait
  (Grieve & Gear 1966, Ergonomics 9:379-399 for the speed-cadence relation);
- arm endpoint stiffness 10-5000 N/m and damping 0-500 N s/m: relaxed to strongly co-contracted
  arms (Mussa-Ivaldi, Hogan & Bizzi 1985, J Neurosci 5:2732-2743; Tsuji et al. 1995, Biol
  Cybern 72:475-485);
- body mass 30-200 kg; forces at the handles up to 500 N (about a body weight of a light adult);
- object mass 0-20 kg for two-person carrying tasks (occupational guidance puts the load a
  person lifts repeatedly at up to 25 kg for young men and far less for older women: HSE
  L23 "Manual handling" guidelines, 2016; ISO 11228-1:2021);
- hand reach (arm length from shoulder to handle) up to 1 m (adult arm span about 1.6-1.9 m);
- a yaw torque on two handles up to 100 N m (500 N of difference at a 0.2 m half-spacing);
- lift or lower heights up to 1.5 m (floor to above the shoulder) and carries up to 20 m (a
  room or a corridor); point-to-point human movements take 0.2 s or more (Flash & Hogan 1985,
  J Neurosci 5:1688-1703) and a step of a shared task at most a minute; pauses up to a minute;
- the time constants of a person's starts and stops, and of a compliant follower's lag, up to
  5 s (the reaction delay above is bounded at 2 s: simple reaction times are 0.2-0.5 s even for
  older adults, Woods et al. 2015, Front Hum Neurosci 9:131).
"""

from __future__ import annotations

from types import MappingProxyType

from ...core.errors import ParameterError
from ...core.validation import _real

#: name -> (low, high, unit, low_open): the plausible range of each person parameter.
RANGES = MappingProxyType(
    {
        "mean_speed": (0.0, 2.0, "m/s", True),
        "speed": (0.0, 2.0, "m/s", True),
        "gait_period": (0.6, 4.0, "s", False),
        "arm_stiffness": (10.0, 5000.0, "N/m", False),
        "arm_damping": (0.0, 500.0, "N s/m", False),
        "body_mass": (30.0, 200.0, "kg", False),
        "support_load": (0.0, 400.0, "N", False),
        "support_swing": (0.0, 200.0, "N", False),
        "push_max": (0.0, 500.0, "N", True),
        "propulsion_max": (0.0, 2000.0, "N", True),
        "propulsion_time": (0.05, 5.0, "s", False),
        "hand_stiffness": (10.0, 5000.0, "N/m", False),
        "hand_damping": (0.0, 500.0, "N s/m", False),
        "object_mass": (0.0, 20.0, "kg", False),
        "reaction_delay": (0.0, 2.0, "s", False),
        "force_noise": (0.0, 20.0, "N", False),
        "cv": (0.0, 0.3, "(coefficient of variation)", False),
        "fatigue_per_min": (0.0, 0.2, "(fraction per minute)", False),
        "reaction_gain": (0.0, 500.0, "N s/m", False),
        "hand_force": (0.0, 500.0, "N", False),
        "hand_torque": (-100.0, 100.0, "N m", False),
        "drag_stiffness": (0.0, 5000.0, "N/m", False),
        "reach": (0.0, 1.0, "m", True),
        "lift_height": (0.0, 1.5, "m", True),
        "carry_distance": (0.0, 20.0, "m", True),
        "movement_duration": (0.2, 60.0, "s", False),
        "pause": (0.0, 60.0, "s", False),
        "time_constant": (0.0, 5.0, "s", False),
    }
)


def plausible(name: str, value, kind: str | None = None) -> float:
    """Check that ``value`` lies in the plausible range of ``kind`` (default: ``name``).

    Returns the value as a float; raises ``ParameterError(name, value, "<range> <unit> ...")``.
    """
    key = kind or name
    low, high, unit, low_open = RANGES[key]
    v = _real(name, value)
    ok = (v > low if low_open else v >= low) and v <= high
    if not ok:
        lb = "(" if low_open else "["
        raise ParameterError(
            name, value, f"a number in {lb}{low:g}, {high:g}] {unit} (plausible for a person)"
        )
    return v


def plausible_hand(p) -> None:
    """Check the person fields shared by the demonstrator's and co-carrier's parameters."""
    plausible("stiffness", p.stiffness, "hand_stiffness")
    plausible("damping", p.damping, "hand_damping")
    plausible("force_max", p.force_max, "push_max")
    plausible("object_mass", p.object_mass)
    plausible("support_ramp", p.support_ramp, "time_constant")
    plausible("force_noise", p.force_noise)
