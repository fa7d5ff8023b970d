"""Before a carry: can the arm hold the object alone if the co-carrier lets go?

The grip-loss reaction (:mod:`.grip_loss`) holds the object and lowers it slowly, which only
works when the arm can hold the whole weight. :class:`CarryCapacity` checks that once, on the
reproduction's first tick, at the start pose (along the task the null-space term of eq 9 only
raises the capacity, as measured in the simulated lab: docs/safety.md): the largest mass the
arm holds still alone there (:func:`~wmm_assist.robot.holding.holdable_mass`, within
``torque_fraction`` of the joints' torque limits, the rest kept for catching the object)
against the skill's object mass.

A heavier object is fault ``capacity``. Under ``policy="refuse"`` the reproduction does not
start (event ``safety:capacity`` with both masses; the controller's stop, nothing has moved).
Under ``"warn"`` it is a warning, not a fault (event ``comanip:capacity``), and the carry goes
on, relying on the co-carrier (the paper's 3 and 5 kg carries of a 1 m bar: the simulated arm
holds about 1.2-1.6 kg of it alone, depending on the start pose). An unknown mass (NaN) cannot
be checked: logged under either policy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.errors import ParameterError
from ...core.validation import finite_array, in_range
from ...robot.holding import holdable_mass
from ...safety.base import Action, MonitorFault

POLICIES = ("refuse", "warn", "off")


@dataclass(frozen=True)
class CarryCapacityParams:
    """``object_com`` (3,) m: the object's centre of mass in the tool frame, from the tool point
    (default: at the tool point, a compact object; the simulated bar of length ``L`` gripped at
    its end: ``(0, 0, L / 2)``). ``torque_fraction`` (0, 1]: the share of each torque limit the
    static hold may use. ``policy``: one of :data:`POLICIES` (module docstring)."""

    object_com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque_fraction: float = 0.95
    policy: str = "refuse"

    def __post_init__(self):
        c = finite_array("object_com", self.object_com, (3,))
        if float(np.linalg.norm(c)) > 3.0:
            raise ParameterError("object_com", self.object_com, "within 3 m of the tool point")
        object.__setattr__(self, "object_com", tuple(float(v) for v in c))
        in_range("torque_fraction", self.torque_fraction, 0.0, 1.0, low_open=True)
        if self.policy not in POLICIES:
            raise ParameterError("policy", self.policy, f"one of {POLICIES}")


class CarryCapacity:
    """The check (module docstring) for one skill: ``check(t, q)`` on the first tick.

    ``model`` the controller's :class:`~wmm_assist.robot.model.WmmModel`, ``limits`` (7,) the
    joints' torque limits (N m), ``mass`` the skill's object mass (kg, NaN: unknown).
    """

    name = "carry_capacity"
    code = "capacity"

    def __init__(self, model, params: CarryCapacityParams, limits, mass: float):
        if not isinstance(params, CarryCapacityParams):
            raise ParameterError("capacity", params, "a CarryCapacityParams")
        self.model = model
        self.params = params
        self.limits = params.torque_fraction * finite_array("limits", limits, (7,))
        self.mass = float(mass)
        self.holdable_ = math.nan

    def check(self, t: float, q) -> MonitorFault | None:
        """The fault when the object is heavier than the arm holds alone at ``q`` (10,) (or
        its mass is unknown), else None; sets ``holdable_`` (kg)."""
        if self.params.policy == "off":
            return None
        self.holdable_ = holdable_mass(self.model, q, self.limits, self.params.object_com)
        if math.isnan(self.mass):
            return MonitorFault(self.code, self.name, t, Action.STOP,
                                f"object mass unknown; the arm holds {self.holdable_:.2f} kg "
                                "alone here (not checked)")  # fmt: skip
        if self.mass <= self.holdable_:
            return None
        return MonitorFault(self.code, self.name, t, Action.STOP,
                            f"object {self.mass:.2f} kg, the arm holds {self.holdable_:.2f} kg "
                            f"alone at this posture ({self.params.policy})")  # fmt: skip

    def event(self, fault: MonitorFault) -> tuple[float, str, str]:
        """The events-list entry of :meth:`check`'s ``fault``: a fault event when it refuses,
        else the warning ``comanip:capacity``."""
        if self.refuses(fault):
            return fault.as_event()
        return (fault.t, "comanip:capacity", f"{fault.monitor}: {fault.detail}")

    def refuses(self, fault: MonitorFault | None) -> bool:
        """Whether ``fault`` (of :meth:`check`) keeps the reproduction from starting."""
        return (fault is not None and self.params.policy == "refuse"
                and not math.isnan(self.mass))  # fmt: skip
