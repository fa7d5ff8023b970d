"""How much of a user's weight the walker handle bears, and the arm posture that bears the most.

A walker user leans on the handle: a downward force ``f_z`` (N) at the handle-bar centre
(site ``tool``). The arm holds it still only while every joint torque, its own gravity plus
``J^T [0, 0, f_z]`` (:func:`~.holding.point_load_torques`), stays within its limit; beyond it
the joint at its limit gives way, the handle sinks and moves (with the 0.7.0 posture and a
38 +- 15 N lean, 23 cm down over a few strides, pulling the user's hands forward as it goes).

:func:`support_capacity` is that largest load, a closed form (:func:`~.holding.holdable_mass`
with the load at the tool point). The 7-joint arm reaches the handle's pose along a one-parameter
family of postures (its self-motion, the null space of the 6 x 7 arm Jacobian, eq 6), and
the capacity changes along it by a factor of more than two (about 29 N to 74 N for the walker
handle's pose): :func:`most_supportive_posture` walks the family and returns the posture that
bears the most, the walker's choice of the redundancy in the spirit of eqs 7-9 (raise the force
the arm can exert along a direction, here straight down, net of its own gravity).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, positive
from .holding import holdable_mass
from .ik import solve_arm_ik
from .model import WmmModel

__all__ = ["support_capacity", "most_supportive_posture", "self_motion"]


def support_capacity(model: WmmModel, q, limits) -> float:
    """The largest downward force (N) on the tool point that the arm bears still at ``q`` (10,)
    with joint torque limits ``limits`` (7,) N m (0 when the arm alone exceeds a limit)."""
    g = -float(model.mj_model.opt.gravity[2])
    return holdable_mass(model, q, limits, (0.0, 0.0, 0.0)) * g


def self_motion(model: WmmModel, q0, *, step: float = 0.01, n_steps: int = 1500):
    """Postures along the arm's self-motion from ``q0`` (10,), both ways: ``step`` (rad, the
    arm's joint-space length per step) times ``n_steps`` each way, each posture put back on the
    tool pose of ``q0`` by :func:`~.ik.solve_arm_ik`. Yields q (10,) arrays; stops a direction at
    a joint limit or where the pose cannot be kept."""
    q0 = finite_array("q0", q0, (10,))
    positive("step", step)
    if n_steps < 1:
        raise ParameterError("n_steps", n_steps, "an integer >= 1")
    pos, rot = model.fk(q0, "tool")
    for sign in (1.0, -1.0):
        q, prev = q0.copy(), None
        for _ in range(int(n_steps)):
            _, _, vt = np.linalg.svd(model.arm_jacobian(q, "tool"))
            n = vt[-1]
            if prev is None:
                n = sign * n
            elif n @ prev < 0.0:
                n = -n  # keep going the same way along the family
            prev = n
            nxt = q.copy()
            nxt[3:] += step * n
            if np.any(nxt[3:] <= model.q_lower) or np.any(nxt[3:] >= model.q_upper):
                break
            try:
                q = solve_arm_ik(model, nxt, pos, rot)
            except ParameterError:
                break
            yield q


def most_supportive_posture(
    model: WmmModel, q0, limits, *, step: float = 0.01, n_steps: int = 1500
) -> tuple[np.ndarray, float]:
    """The posture (10,) of the self-motion through ``q0`` (:func:`self_motion`) with the largest
    :func:`support_capacity`, and that capacity (N); ``q0`` itself if none is better."""
    best_q = finite_array("q0", q0, (10,)).copy()
    best = support_capacity(model, best_q, limits)
    for q in self_motion(model, best_q, step=step, n_steps=n_steps):
        c = support_capacity(model, q, limits)
        if c > best:
            best_q, best = q.copy(), c
    return best_q, best
