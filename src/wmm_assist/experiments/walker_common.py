"""Shared pieces of the walker experiments (Figs 6-11): the lab, one run, and the signal metrics.

All runs use the MuJoCo walker scene, the walker arm pose ``WALKER_ARM_Q`` with the base at the
origin, heading +x, and one :class:`~wmm_assist.sim.people.walker_user.WalkerUser` holding both
handles. Speeds and positions are the base's, along world x (the walking direction).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..backends.sim.robot import SimRobot
from ..backends.sim.runner import Contact, Simulation
from ..io.recording import Recording
from ..robot import presets
from ..robot.model import WmmModel
from ..sim.people.walker_user import WalkerUser, WalkerUserParams
from ..sim.scene import Scene, SceneConfig
from ..skills.walker import WalkerController

#: Base speed (m/s) below which the walker counts as standing still.
STILL_SPEED = 0.01


class WalkerLab:
    """The walker scene, robot and kinematic model, built once and reused for every run."""

    def __init__(self):
        self.scene = Scene(SceneConfig(end_effector="walker"))
        self.robot = SimRobot(self.scene)
        self.model = WmmModel(end_effector="walker")
        self.q0 = presets.q_full(presets.WALKER_ARM_Q)

    def controller(self, mode: str, **kwargs) -> WalkerController:
        """A :class:`WalkerController` sharing this lab's kinematic model."""
        return WalkerController(mode, robot_model=self.model, **kwargs)

    def run(
        self,
        controller: WalkerController,
        user: WalkerUserParams,
        timeline: Sequence = (),
        *,
        duration: float,
        seed: int,
        distance: float | None = None,
        progress: Callable[[float], None] | None = None,
        metadata: dict | None = None,
    ) -> Recording:
        """Simulate ``duration`` s (or until the base travelled ``distance`` m along x)."""
        sim = Simulation(
            self.robot,
            [Contact("user", WalkerUser(user, timeline), "tool", ("handle_left", "handle_right"))],
        )
        stop = None
        if distance is not None:
            x0 = float(self.q0[0])

            def stop(state, _x0=x0, _d=float(distance)):
                return float(state.q[0]) - _x0 >= _d

        return sim.run(
            controller,
            duration,
            self.q0,
            seed=seed,
            progress=progress,
            stop_when=stop,
            metadata=metadata,
        )


def sub_progress(progress, lo: float, hi: float, message: str):
    """Map a run's fraction in [0, 1] onto ``[lo, hi]`` of an experiment's progress."""
    if progress is None:
        return None

    def cb(frac: float) -> None:
        progress(lo + (hi - lo) * float(frac), message)

    return cb


def window_speed(rec: Recording, t0: float, t1: float) -> float:
    """Mean base speed along x over ``[t0, t1]`` (m/s): displacement / duration."""
    t = rec["t"]
    x = rec["base_x"]
    if not (t[0] <= t0 < t1 <= t[-1] + 1e-9):
        return math.nan
    return float((np.interp(t1, t, x) - np.interp(t0, t, x)) / (t1 - t0))


def arm_rates_max(rec: Recording) -> float:
    """Largest commanded arm joint rate in a run (rad/s); 0 for a base-only walker."""
    return float(max(np.max(np.abs(rec[f"cmd_joint_{i}"])) for i in range(1, 8)))


def effort(rec: Recording, t_from: float = 0.0) -> dict[str, float]:
    """The user's effort from the F/T sensor: base-frame push ``f_x`` (N), the power
    ``p = f_x v_x`` (W) with ``v_x`` the base speed along x, and the work ``int p dt`` (J).

    Rows before ``t_from`` and rows without a sensor sample are left out.
    """
    t = rec["t"]
    fx = rec["ctrl_fx_base"]
    v = rec["base_vx"]
    ok = np.isfinite(fx) & (t >= t_from)
    t, fx, v = t[ok], fx[ok], v[ok]
    p = fx * v
    return {
        "force_mean": float(np.mean(np.abs(fx))),
        "force_signed_mean": float(np.mean(fx)),
        "force_peak": float(np.max(fx)),
        "force_min": float(np.min(fx)),
        "power_peak": float(np.max(p)),
        "work": float(np.trapezoid(p, t)),
        "work_positive": float(np.trapezoid(np.maximum(p, 0.0), t)),
        "distance": float(rec["base_x"][-1] - rec["base_x"][0]),
        "duration": float(t[-1] - t[0]),
        "speed_mean": float((rec["base_x"][-1] - rec["base_x"][0]) / (rec["t"][-1] - rec["t"][0])),
    }


def reduction(before: float, after: float) -> float:
    """Relative reduction ``1 - after / before`` (NaN when ``before`` is 0 or not finite)."""
    if not (math.isfinite(before) and math.isfinite(after)) or before == 0.0:
        return math.nan
    return float(1.0 - after / before)


def first_time(t: np.ndarray, mask: np.ndarray, t_from: float = -math.inf) -> float:
    """First time at or after ``t_from`` where ``mask`` holds (NaN if never)."""
    idx = np.flatnonzero(mask & (t >= t_from))
    return float(t[idx[0]]) if idx.size else math.nan
