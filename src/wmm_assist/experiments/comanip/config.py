"""Configuration of the co-manipulation experiment (Sec 7.3, Figs 15-20)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import finite_array, in_range, positive, positive_int
from ...sim.people.comanip_plan import ComanipTaskParams
from ...skills.comanip import ControlParams, ReproductionParams
from ...skills.comanip.capacity import POLICIES, CarryCapacityParams
from ...skills.comanip.params import ComanipSafetyParams


@dataclass(frozen=True)
class ComanipConfig:
    """Configuration of the co-manipulation experiment (SI units).

    Attributes
    ----------
    masses : tuple of float
        Object masses, kg (Sec 7.3: 1, 3, 5).
    weight_shares : tuple of float
        The demonstrator's (robot end's) share of the weight per mass; (0.50, 0.42, 0.37) give
        Sec 7.3's stable support forces 4.92, 12.32, 18.39 N. The co-carrier holds the rest.
    n_demos : int
        Demonstrations per mass (Sec 7.3: 4).
    n_components : tuple of 3 int
        K per step (10, 12, 10).
    targets : tuple of 4 float
        Reproduction targets (lift dz, carry dx, carry dy, lower |dz|), m (Sec 7.3).
    object_length : float
        m.
    demo_tail : float
        s simulated after the demonstrator's plan ends.
    repro_duration : float
        s, upper bound of a reproduction (it stops 1.5 s after the lower ends).
    repro_pause, repro_start_rest : float
        s, the co-carrier's pauses between steps and rest before the lift in the
        reproduction. The robot goes from one step to the next without pausing (it switches
        when a target is reached), so a user who keeps pace with it pauses 0 s; a user who
        lowers their end seconds after the robot does overloads the robot's wrist.
    demonstrator_stiffness, demonstrator_damping, cocarrier_stiffness, cocarrier_damping : float
        Hand spring (N/m) and damper (N s/m) of the two people.
    cocarrier_delay : float
        s.
    force_noise : float
        N, std of white noise on both people's forces.
    start : {"optimised", "initial"}
        Start configuration: the force-capability optimum (robot/capability.py, eqs 7-9) from
        COMANIP_ARM_Q, or COMANIP_ARM_Q itself.
    opt_duration, opt_k_n : float
        Null-space optimisation time (s) and gain for the start configuration.
    cocarrier_release_time, cocarrier_release_travel : float
        Grip loss in the reproduction: the co-carrier lets go at this time (s from the
        reproduction's start) or once their grip has moved this far horizontally (m), the
        first of the two (``inf``, the default: never; see
        :class:`~wmm_assist.sim.people.cocarrier.CoCarrierParams`). The robot detects it and
        holds, then lowers the object (docs/safety.md).
    capacity_policy : {"warn", "refuse", "off"}
        The reproduction's check that the arm could hold the bar alone (centre of mass
        ``object_length / 2`` past the tool point; :mod:`wmm_assist.skills.comanip.capacity`).
        "warn" (default here, unlike the controller's "refuse"): the paper's 3 and 5 kg carries
        run, with the warning ``comanip:capacity`` in their log.
    seed : int
    """

    masses: tuple[float, ...] = (1.0, 3.0, 5.0)
    weight_shares: tuple[float, ...] = (0.50, 0.42, 0.37)
    n_demos: int = 4
    n_components: tuple[int, int, int] = (10, 12, 10)
    targets: tuple[float, float, float, float] = (0.16, 0.9, -1.35, 0.16)
    object_length: float = 1.0
    demo_tail: float = 1.0
    repro_duration: float = 30.0
    repro_pause: float = 0.0
    repro_start_rest: float = 0.0
    demonstrator_stiffness: float = 400.0
    demonstrator_damping: float = 40.0
    cocarrier_stiffness: float = 300.0
    cocarrier_damping: float = 30.0
    cocarrier_delay: float = 0.1
    force_noise: float = 0.5
    start: str = "optimised"
    opt_duration: float = 20.0
    opt_k_n: float = 2.0
    cocarrier_release_time: float = math.inf
    cocarrier_release_travel: float = math.inf
    capacity_policy: str = "warn"
    seed: int = 0

    def __post_init__(self):
        m = finite_array("masses", self.masses, (None,))
        s = finite_array("weight_shares", self.weight_shares, (None,))
        if m.size == 0 or np.any(m <= 0) or np.any(m > 10):
            raise ParameterError("masses", self.masses, "1+ masses in (0, 10] kg")
        if s.shape != m.shape or np.any(s <= 0) or np.any(s >= 1):
            raise ParameterError(
                "weight_shares", self.weight_shares, "one share in (0, 1) per mass"
            )
        if positive_int("n_demos", self.n_demos) > 99:
            raise ParameterError("n_demos", self.n_demos, "an integer in [1, 99]")
        if len(self.n_components) != 3:
            raise ParameterError("n_components", self.n_components, "three ints")
        for i, k in enumerate(self.n_components):
            positive_int(f"n_components[{i}]", k)
        ReproductionParams(targets=self.targets)  # validates the targets
        in_range("object_length", self.object_length, 0.2, 3.0)
        in_range("demo_tail", self.demo_tail, 0.0, 10.0)
        in_range("repro_duration", self.repro_duration, 5.0, 120.0)
        in_range("repro_pause", self.repro_pause, 0.0, 10.0)
        in_range("repro_start_rest", self.repro_start_rest, 0.0, 10.0)
        for name in ("demonstrator_stiffness", "cocarrier_stiffness"):
            positive(name, getattr(self, name))
        for name in ("demonstrator_damping", "cocarrier_damping", "cocarrier_delay"):
            in_range(name, getattr(self, name), 0.0, 1e4)
        in_range("force_noise", self.force_noise, 0.0, 20.0)
        if self.start not in ("optimised", "initial"):
            raise ParameterError("start", self.start, "'optimised' or 'initial'")
        in_range("opt_duration", self.opt_duration, 0.0, 600.0)
        in_range("opt_k_n", self.opt_k_n, 0.0, 100.0)
        for name in ("cocarrier_release_time", "cocarrier_release_travel"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0:
                raise ParameterError(name, v, "a number > 0 (inf: never)")
        if self.capacity_policy not in POLICIES:
            raise ParameterError("capacity_policy", self.capacity_policy, f"one of {POLICIES}")
        positive_int("seed", self.seed, minimum=0)

    def control(self) -> ControlParams:
        """The reproduction's controller parameters: the defaults, with the carry-capacity check
        set for this bar under ``capacity_policy``."""
        cap = CarryCapacityParams(object_com=(0.0, 0.0, self.object_length / 2),
                                  policy=self.capacity_policy)  # fmt: skip
        return ControlParams(safety=ComanipSafetyParams(capacity=cap))

    def task(
        self, pause: float | None = None, start_rest: float | None = None
    ) -> ComanipTaskParams:
        tg = self.targets
        kw = {} if pause is None else {"pause_range": (pause, pause)}
        if start_rest is not None:
            kw["start_rest"] = start_rest
        return ComanipTaskParams(lift_height=tg[0], carry_xy=(tg[1], tg[2]), lower_height=tg[3],
                                 **kw)  # fmt: skip


CONFIG_CLASS = ComanipConfig
