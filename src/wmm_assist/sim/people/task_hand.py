"""Shared machinery of the two co-manipulation people: a hand that follows the task plan.

A :class:`TaskHand` holds one point (robot tool attachment or object end) with a spring-damper
hand toward ``start + plan displacement`` and supports a share of the object's weight. The
start point is the held point's position at the first step (or given to ``reset``).

Seeds: stream 0 of a seed draws the task plan, so a demonstrator and a co-carrier reset with
the same int seed (and the same task parameters) share one plan, as two people who agreed on
the task; stream 1 is the demonstrator's noise, stream 2 the co-carrier's.
"""

from __future__ import annotations

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import finite_array, in_range, nonnegative, positive
from .comanip_plan import ComanipTaskParams, TaskPlan
from .person import seed_streams

SUPPORT_MODES = ("task", "always")


def check_hand_params(p) -> None:
    """Validate the fields common to the demonstrator's and co-carrier's parameters."""
    positive("stiffness", p.stiffness)
    nonnegative("damping", p.damping)
    positive("force_max", p.force_max)
    nonnegative("object_mass", p.object_mass)
    in_range("weight_share", p.weight_share, 0.0, 1.0)
    in_range("gravity", p.gravity, 0.0, 100.0)
    if p.support not in SUPPORT_MODES:
        raise ParameterError("support", p.support, f"one of {list(SUPPORT_MODES)}")
    nonnegative("support_ramp", p.support_ramp)
    nonnegative("force_noise", p.force_noise)
    if not isinstance(p.task, ComanipTaskParams):
        raise ParameterError("task", p.task, "a ComanipTaskParams")


class TaskHand:
    """Base of :class:`Demonstrator` and :class:`CoCarrier` (not used on its own)."""

    _noise_stream = 1

    def __init__(self, params, plan: TaskPlan | None = None):
        if plan is not None and not isinstance(plan, TaskPlan):
            raise ParameterError("plan", plan, "a TaskPlan or None")
        self.params = params
        self._fixed_plan = plan
        self.reset(0)

    def reset(self, seed: int | np.random.Generator = 0, start=None) -> None:
        """Restart; draw this demonstration's plan from ``seed`` (unless one was given).

        Parameters
        ----------
        seed : int or Generator
        start : array, shape (3,), optional
            World position of the held point at t = 0, m; default: taken at the first step.
        """
        streams = seed_streams(seed, 3)
        sampled = TaskPlan.sample(self.params.task, streams[0])
        self.plan_ = self._fixed_plan if self._fixed_plan is not None else sampled
        self._noise = streams[self._noise_stream]
        self.start_ = None if start is None else finite_array("start", start, (3,)).copy()

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World reference position (m), velocity (m/s), acceleration (m/s^2), each (3,)."""
        if self.start_ is None:
            raise RuntimeError("the start point is unknown: call step() or reset(start=...)")
        disp, vel, acc = self.plan_.reference(t)
        return self.start_ + disp, vel, acc

    def phase(self, t: float) -> str:
        """Phase label ("rest", "lift", "carry", "lower") of the plan at ``t``."""
        return self.plan_.phase(t)

    def support_force(self, t: float) -> float:
        """Upward weight support (N) at ``t``: share * m * g, times the task profile."""
        p = self.params
        full = p.weight_share * p.object_mass * p.gravity
        if p.support == "always":
            return full
        return full * self.plan_.support_fraction(t, p.support_ramp)

    def _noise_vec(self) -> np.ndarray:
        if self.params.force_noise > 0.0:
            return self._noise.normal(0.0, self.params.force_noise, 3)
        return np.zeros(3)
