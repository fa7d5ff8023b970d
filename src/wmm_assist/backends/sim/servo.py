"""The simulated arm's joint servo: its parameters (docs/equations.md, "The simulated joint
servo"). The servo runs in :meth:`~wmm_assist.backends.sim.robot.SimRobot.advance`, in plain
floats, once per control period."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...core.errors import ParameterError
from ...core.validation import nonnegative


@dataclass(frozen=True)
class ServoConfig:
    """The simulated joint-velocity servo (docs/equations.md, "The simulated joint servo").

    Each arm joint is a position loop (MuJoCo's position actuator, torque clamped at the
    joint's limit) on the reference ``r`` that integrates the commanded rate, plus an integral
    ``i`` of the position error: ``tau = kp (r + i - q) - kv q_dot``.

    Attributes
    ----------
    integral_gain : float
        1/s, gain of ``i`` on the error ``r - q``.
    max_integral : float
        rad, bound of ``|i|``.
    reference_margin : float
        Anti-windup of the reference (>= 0; ``inf``, the default, turns it off): the torque
        asked for, ``kp (r + i - q) - kv q_dot``, is kept within ``(1 + reference_margin)``
        times the joint's torque limit by moving ``r``. Off, ``r`` is a held posture: a joint
        pushed away from it by a load beyond its torque limit returns to it when the load
        eases (the walker's arm, which holds the handle still). On (:meth:`velocity`), a joint
        held or pushed at its torque limit drags ``r`` along, so it does not spring back to
        where the commanded rates would have taken it (the co-manipulation arm, whose rates
        come from the whole-body inverse kinematics; docs/equations.md). Below the limit the
        bound is never reached and both are the same servo.
    """

    integral_gain: float = 1.0
    max_integral: float = 0.05  # rad
    reference_margin: float = math.inf

    @classmethod
    def velocity(cls, reference_margin: float = 0.25) -> ServoConfig:
        """The joint-speed servo of co-manipulation: anti-windup on, 25 % torque margin."""
        return cls(reference_margin=reference_margin)

    def __post_init__(self):
        nonnegative("integral_gain", self.integral_gain)
        nonnegative("max_integral", self.max_integral)
        if not self.reference_margin >= 0.0:  # inf allowed: no anti-windup
            raise ParameterError("reference_margin", self.reference_margin, ">= 0 (inf: off)")
