"""Base-only inverse kinematics of a planar twist in closed form (eq 2 with W = diag(I_4, 0_7)).

With the arm held still, a frame's planar velocity (v_x, v_y, omega_z) comes from the base
alone: J_w = J_b3 G(theta), J_b3 = [[1, 0, -d_y], [0, 1, d_x], [0, 0, 1]] (d: the frame's
position relative to the base's yaw axis, world) and G = R(theta) F. F's rows are orthogonal
with F F^T = diag(r^2/4, r^2/4, r^2/(4 k^2)), which commutes with a yaw rotation, so

    J_w^+ = J_w^T (J_w J_w^T)^-1 = (H / r) R(theta)^T J_b3^-1

(H / r = F^T (F F^T)^-1: the mecanum inverse kinematics). For a twist given in the **base**
frame the rotation drops out, and the map is the constant mecanum matrix applied after moving
the twist from the frame to the base's yaw axis:

    wheel rates = (H / r) [[1, 0, l_y], [0, 1, -l_x], [0, 0, 1]] (v_x, v_y, omega_z)_base

with l the lever (frame position minus yaw axis) in the base frame. This is what
``WeightedPinv(base_only_weights()).pinv(J[(0, 1, 5), :])[:4] @ R(theta)`` computes from the
full Jacobian, without forming the Jacobian or solving a system.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..core.errors import ParameterError
from .model import WmmModel


def planar_wheel_map(lever_x: float, lever_y: float, wheel_radius: float, k: float) -> np.ndarray:
    """``M`` (4, 3): base-frame planar twist of a point at lever ``(lever_x, lever_y)`` (m, base
    frame, from the yaw axis) -> wheel rates FL, FR, RL, RR (rad/s); ``k`` = half wheelbase plus
    half track (m), ``wheel_radius`` (m)."""
    return np.array(wheel_map_rows(lever_x, lever_y, wheel_radius, k))


def wheel_map_rows(lever_x: float, lever_y: float, wheel_radius: float, k: float) -> list:
    """:func:`planar_wheel_map` as nested lists of floats (4 rows of 3)."""
    c = 1.0 / wheel_radius
    a, b = lever_y + lever_x, lever_y - lever_x
    return [
        [c, -c, c * (a - k)],
        [c, c, c * (b + k)],
        [c, c, c * (b - k)],
        [c, -c, c * (a + k)],
    ]


class BaseOnlyIK:
    """Closed-form base-only inverse kinematics of one frame's planar twist (module docstring).

    Parameters
    ----------
    model : WmmModel
        The controller's model (its MuJoCo data is used; see :meth:`WmmModel._load`).
    frame : str
        The frame whose planar twist is commanded (default ``"tool"``).
    """

    def __init__(self, model: WmmModel, frame: str = "tool"):
        if not isinstance(model, WmmModel):
            raise ParameterError("model", model, "a WmmModel")
        self.model = model
        self.frame = frame
        sid = model._frame_id(frame)  # validates the name
        d = model.mj_data
        self._site_pos = d.site_xpos[sid]
        jid = mujoco.mj_name2id(model.mj_model, mujoco.mjtObj.mjOBJ_JOINT, "base_yaw")
        self._axis_pos = d.xanchor[jid]
        base = model.spec.base
        self._r = float(base.wheel_radius)
        self._k = float(base.k)

    def lever(self, q) -> tuple[float, float]:
        """The frame's position relative to the base's yaw axis, base frame, (x, y) in m."""
        yaw = self.model._load(q)
        p, o = self._site_pos, self._axis_pos
        dx, dy = float(p[0]) - float(o[0]), float(p[1]) - float(o[1])
        c, s = math.cos(yaw), math.sin(yaw)
        return c * dx + s * dy, -s * dx + c * dy

    def wheel_map(self, q) -> np.ndarray:
        """``M`` (4, 3) at ``q`` (10,): base-frame planar twist (v_x, v_y, omega_z) of the frame
        (m/s, rad/s) -> wheel rates (rad/s), the arm still."""
        lx, ly = self.lever(q)
        return planar_wheel_map(lx, ly, self._r, self._k)

    def wheel_map_rows(self, q) -> list:
        """:meth:`wheel_map` as nested lists of floats (4 rows of 3)."""
        lx, ly = self.lever(q)
        return wheel_map_rows(lx, ly, self._r, self._k)

    def wheel_rates(self, q, twist) -> np.ndarray:
        """Wheel rates (4,) rad/s for the frame's base-frame planar twist ``twist`` (3,)."""
        vx, vy, wz = (float(v) for v in twist)
        lx, ly = self.lever(q)
        # the base's own twist at its yaw axis, then the mecanum inverse kinematics (H / r)
        bx, by = vx + wz * ly, vy - wz * lx
        c, kw = 1.0 / self._r, self._k * wz
        return np.array(
            [c * (bx - by - kw), c * (bx + by + kw), c * (bx + by - kw), c * (bx - by + kw)]
        )
