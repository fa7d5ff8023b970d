"""Static holding capacity: how heavy an object the arm can hold still, alone, at a posture.

A co-carrier who lets go leaves the whole object to the robot. Whether the arm can then hold
it is a static question at the current posture ``q``: the joint torques that hold the arm
itself (``WmmModel.gravity_torques``) plus those that hold the object's weight at its centre
of mass, ``J_c^T [0, 0, m g]`` (``J_c`` the arm's linear Jacobian at that point, world frame),
must stay within the joints' torque limits. Both are linear in the object's mass ``m``, so the
largest holdable mass is a closed form per joint (:func:`holdable_mass`).

The object's centre of mass is given in the tool frame, from the tool point (site ``tool``),
m: for the simulated bar of length ``L`` gripped at one end it is ``(0, 0, L / 2)``
(``sim.scene`` fastens the bar at the tool point along the tool's z).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, nonnegative
from .model import WmmModel


def object_torques(model: WmmModel, q, mass: float, com_tool) -> np.ndarray:
    """Arm joint torques (7,) N m that hold ``mass`` kg whose centre of mass is at ``com_tool``
    (3,) m in the tool frame still at ``q`` (10,): ``J_c^T [0, 0, m g]``."""
    c = finite_array("com_tool", com_tool, (3,))
    pos, rot = model.fk(q, "tool")
    mm = model.mj_model
    return point_load_torques(model, pos + rot @ c, mm.site_bodyid[mm.site("tool").id], mass)


def point_load_torques(model: WmmModel, point, body_id: int, mass: float) -> np.ndarray:
    """``J_p^T [0, 0, m g]`` (7,) N m for a ``mass`` kg at the world ``point`` (3,) fixed to
    body ``body_id``, at the configuration last loaded into ``model``."""
    m_kg = nonnegative("mass", mass)
    mm = model.mj_model
    jp = np.zeros((3, mm.nv))
    mujoco.mj_jac(mm, model.mj_data, jp, None, np.asarray(point, dtype=float), body_id)
    return jp[2, model.arm_dof] * (m_kg * -float(mm.opt.gravity[2]))


def holdable_mass(model: WmmModel, q, limits, com_tool) -> float:
    """The largest mass (kg, >= 0; inf if no joint bounds it) the arm holds still alone at
    ``q`` with the object's centre of mass at ``com_tool`` (tool frame, m): the largest ``m``
    with ``|tau_arm,i + m tau_kg,i| <= limits_i`` for every joint, ``limits`` (7,) N m. 0 when
    the arm alone already needs more than a limit."""
    lim = finite_array("limits", limits, (7,))
    if np.any(lim <= 0):
        raise ParameterError("limits", limits, "7 numbers > 0 (N m)")
    arm = model.gravity_torques(q)
    per_kg = object_torques(model, q, 1.0, com_tool)
    best = math.inf
    for g, p, L in zip(arm.tolist(), per_kg.tolist(), lim.tolist(), strict=True):
        if abs(g) > L:
            return 0.0
        if p != 0.0:  # g + m p reaches the limit on p's side at m = (L sign(p) - g) / p
            best = min(best, (math.copysign(L, p) - g) / p)
    return max(best, 0.0)
