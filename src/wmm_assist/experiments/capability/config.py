"""Set-up of the Sec. 7.3 force-capability experiment (Figs 12-13)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import finite_array, in_range, nonnegative, positive
from ...robot.capability import PAPER_W_TAU, CapabilityParams, NullSpaceParams
from ...robot.presets import COMANIP_ARM_Q
from ...robot.spec import RobotSpec

NAME = "capability"


@dataclass(frozen=True)
class CapabilityConfig:
    """Set-up of the Sec. 7.3 force-capability experiment (defaults: the paper where it says).

    Cost and controller (Sec. 7.3): ``w_tau``, ``u``, ``rho``, ``w1``, ``w2``, W = I_11.
    ``wheel_weight`` is W's entry for the four wheel rates (the arm joints get 1): 1.0
    (default) is I_11 with the wheels in rad/s; None reads I_11 with the wheels counted by
    their rim speed (m/s), W = diag(I_4 / r^2, I_7), as the co-manipulation controller does
    (both end points in docs/equations.md, force-capability section).
    ``k_n`` is 2.0, not the paper's 0.07: in this model's units 0.07 moves the base 3 cm in
    2 min; the gain only sets the time scale of the gradient flow, whose end point is the same
    (docs/equations.md). ``k_pose`` (1/s) is the pose feedback that bounds the
    discretisation drift; ``limit_margin`` (rad) freezes a joint near its position limit.

    Optimisation: at most ``opt_duration`` s at ``control_hz``; converged when sigma rose by
    less than ``opt_tol`` over ``opt_window`` s.

    Holds (s): ``settle`` before the first payload, each payload for ``hold`` s, ``gap`` s
    between payloads, each put on over ``payload_ramp`` s. ``held_sag`` (m): largest tool
    displacement for "held"; ``stop_sag`` (m): the run stops there (the task is aborted).
    """

    arm_q0: tuple[float, ...] = COMANIP_ARM_Q
    base0: tuple[float, float, float] = (0.0, 0.0, 0.0)
    w_tau: tuple[float, ...] = PAPER_W_TAU
    u: tuple[float, float, float] = (0.0, 0.0, 1.0)
    rho: float = 600.0
    w1: float = 0.6
    w2: float = 0.4
    k_n: float = 2.0
    k_pose: float = 2.0
    limit_margin: float = 0.05
    wheel_weight: float | None = 1.0
    control_hz: float = 100.0
    opt_duration: float = 150.0
    opt_tol: float = 1e-6
    opt_window: float = 5.0
    payload_masses: tuple[float, ...] = (1.0, 3.0)
    metric_mass: float = 1.0
    settle: float = 3.0
    hold: float = 10.0
    gap: float = 5.0
    payload_ramp: float = 0.5
    held_sag: float = 0.02
    stop_sag: float = 0.10

    def __post_init__(self):
        finite_array("arm_q0", self.arm_q0, (7,))
        finite_array("base0", self.base0, (3,))
        self.capability_params()  # validates w_tau, u, rho, w1, w2, k_n
        self.nullspace_params()  # validates k_pose, limit_margin
        in_range("control_hz", self.control_hz, 25.0, 1000.0)  # a 50 ms watchdog
        in_range("opt_duration", self.opt_duration, 0.1, 3600.0)
        nonnegative("opt_tol", self.opt_tol)
        positive("opt_window", self.opt_window)
        masses = finite_array("payload_masses", self.payload_masses, (None,))
        if masses.size == 0 or np.any(masses <= 0) or np.any(masses > 20):
            raise ParameterError("payload_masses", self.payload_masses, "1+ masses in (0, 20] kg")
        in_range("metric_mass", self.metric_mass, 0.0, 20.0, low_open=True)
        in_range("settle", self.settle, 0.5, 60.0)
        in_range("hold", self.hold, 0.5, 120.0)
        in_range("gap", self.gap, 0.5, 60.0)
        in_range("payload_ramp", self.payload_ramp, 0.0, 5.0)
        if self.payload_ramp >= self.hold:
            raise ParameterError("payload_ramp", self.payload_ramp, f"< hold = {self.hold} s")
        positive("held_sag", self.held_sag)
        if not self.stop_sag > self.held_sag:
            raise ParameterError("stop_sag", self.stop_sag, f"> held_sag = {self.held_sag} m")

    def capability_params(self) -> CapabilityParams:
        return CapabilityParams(
            w_tau=tuple(self.w_tau), u=tuple(self.u), rho=self.rho, w1=self.w1, w2=self.w2,
            k_n=self.k_n,
        )  # fmt: skip

    def nullspace_params(self) -> NullSpaceParams:
        if self.wheel_weight is None:
            ww = 1.0 / RobotSpec().base.wheel_radius ** 2
        else:
            ww = positive("wheel_weight", self.wheel_weight)
        return NullSpaceParams(
            W=(ww,) * 4 + (1.0,) * 7, k_pose=self.k_pose, limit_margin=self.limit_margin
        )

    def payload_windows(self) -> list[tuple[float, float, float]]:
        """(mass kg, on s, off s) of each payload."""
        out, t = [], self.settle
        for m in self.payload_masses:
            out.append((float(m), t, t + self.hold))
            t += self.hold + self.gap
        return out

    def hold_duration(self) -> float:
        return self.payload_windows()[-1][2] + min(self.gap, 3.0)

    def quick(self) -> CapabilityConfig:
        """A short version: the same gradient flow at 4x gain for 1/4 of the time at half the
        control rate, shorter holds."""
        return replace(
            self, k_n=4 * self.k_n, opt_duration=self.opt_duration / 4,
            opt_window=self.opt_window / 4, control_hz=self.control_hz / 2,
            settle=1.0, hold=3.0, gap=1.5, payload_ramp=min(self.payload_ramp, 0.5),
        )  # fmt: skip


CONFIG_CLASS = CapabilityConfig
