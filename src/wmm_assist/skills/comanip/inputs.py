"""What the co-manipulation controller checks before it uses a measurement: the state's shapes
and values (a safe stop, never an exception) and the safety monitors on the F/T sample (validity,
range, staleness, frozen signal), the tool force and the joint torques (docs/safety.md)."""

from __future__ import annotations

import math

import numpy as np

from ...core.types import RobotState
from ...safety.base import Observation, parse_vector
from ...safety.comanip import ToolForceLimit, TorqueSaturation
from ...safety.input import FrozenSignal, SampleValidity, SensorRange, Staleness


def _finite(val: np.ndarray) -> bool:
    """Every entry of a float array finite: a finite ``x . x`` says so in one call; only NaN,
    inf (or an overflow of absurd values) goes to the element-wise test."""
    x = val.ravel()
    return math.isfinite(x.dot(x)) or bool(np.isfinite(x).all())


class ComanipInputs:
    """The monitors of one controller, built from its ``ControlParams.safety``; ``reproduction``
    picks the torque-saturation time of the robot's own task (``torque_reproduction``) over the
    demonstrations' (``torque``)."""

    def __init__(self, sp, reproduction: bool = False):
        self.monitors = [
            SampleValidity(),
            SensorRange(sp.range),
            Staleness(sp.staleness),
            FrozenSignal(sp.frozen),
            ToolForceLimit(sp.tool_force),
            TorqueSaturation(sp.torque_reproduction if reproduction else sp.torque),
        ]
        self._obs = Observation()
        self.reset()

    def reset(self) -> None:
        for m in self.monitors:
            m.reset()
        self._seen_sample = False
        self._flagged = False

    def unusable(self, state: RobotState) -> str:
        """A non-empty reason when the measured state is unusable (never raises)."""
        shapes = (("q", (10,)), ("tool_pos", (3,)), ("tool_rot", (3, 3)), ("tool_vel", (6,)))
        for name, shape in shapes:
            try:
                val = np.asarray(getattr(state, name), dtype=float)
            except (TypeError, ValueError, AttributeError):
                return f"malformed_{name}"
            if val.shape != shape:
                return f"malformed_{name}"
            if not _finite(val):
                return f"non_finite_{name}"
        try:
            t = float(state.t)
        except (TypeError, ValueError, AttributeError):
            return "malformed_t"
        if not math.isfinite(t):
            return "non_finite_t"
        w = getattr(state, "wrench_world", None)
        if w is None:
            # no sample yet: wait at rest; after the first one a missing sample is a fault
            return "no_sample" if self._seen_sample else ""
        try:
            w = np.asarray(w, dtype=float)
        except (TypeError, ValueError):
            return "malformed_wrench"
        if w.shape != (6,):
            return "malformed_wrench"
        if not _finite(w):
            return "non_finite_wrench"
        return ""

    def monitor(self, state: RobotState, t: float, v_last: np.ndarray, events: list):
        """The safety monitors on the sample (sensor frame: validity, range with the sensor's
        flag, staleness, frozen signal), the tool force (world) and the joint torques."""
        obs = self._obs
        sample = getattr(state, "wrench", None)
        if sample is None:
            return None
        self._seen_sample = True
        obs.t = t
        try:
            obs.stamp = float(sample.stamp)
        except (TypeError, ValueError, AttributeError):
            obs.stamp = math.nan
        # the force channels (the ones the controller uses) against the range, strictly; the
        # torque channels of the paper's set-up reach the Axia80's 20 N m in normal carries, so
        # the sensor's flag (set by any clipped channel) is logged, not a stop (docs/safety.md)
        flag = bool(getattr(sample, "out_of_range", False))
        if flag and not self._flagged:
            events.append((t, "safety:torque_range", "sensor flag (logged, not a stop)"))
        self._flagged = flag
        obs.out_of_range = False
        w6 = parse_vector(getattr(sample, "wrench", None), 6)
        obs.wrench = w6 if w6 is None or not all(map(math.isfinite, w6)) else w6[:3] + (0.0,) * 3
        obs.joint_torque = np.asarray(state.arm_torque, dtype=float)
        # how far each joint is from its last command (rad/s): a saturated joint that stalls
        obs.extra["joint_lag"] = np.asarray(state.q_dot, dtype=float)[3:] - v_last[4:]
        for m in self.monitors[:4]:
            f = m.check(obs)
            if f is not None:
                return f
        obs.wrench = parse_vector(state.wrench_world, 6)
        for m in self.monitors[4:]:
            f = m.check(obs)
            if f is not None:
                return f
        return None
