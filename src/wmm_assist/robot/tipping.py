"""Quasi-static tip-over limit of the base under braking.

While the base decelerates at ``a`` (m/s^2) along the unit direction of motion ``u`` (base frame
{b}, xy), the d'Alembert force ``m a u`` acts at the robot's centre of mass ``c`` (m, in {b},
origin on the floor at the centre of the wheel contacts). About the support edge ahead of the
motion (``x = sign(u_x) l_x`` or ``y = sign(u_y) l_y``) the robot stays on its wheels while the
overturning moment ``m a |u_i| c_z`` is at most the restoring one ``m g (l_i - sign(u_i) c_i)``,
so the largest deceleration that keeps all four wheels on the floor is

    a_tip = g min_i (l_i - sign(u_i) c_i) / (c_z |u_i|)     over the axes with u_i != 0.

Forces from people or objects (a user's load on the handle, a co-carrier) are left out: a load
pressing down behind the rear axle makes forward tipping harder, a pull could make it easier;
:data:`TIP_MARGIN` covers the difference. Rigid wheels and floor, no suspension.
"""

from __future__ import annotations

import math

from ..core.constants import GRAVITY
from ..core.errors import ParameterError

#: Ratio kept between the tip-over deceleration and the deceleration the base may use, OURS.
TIP_MARGIN = 1.2


def tip_over_decel(com, direction, half_wheelbase: float, half_track: float) -> float:
    """``a_tip`` (m/s^2) of the module docstring; ``inf`` for a standstill direction (0, 0).

    ``com`` (3,): the centre of mass in {b} (m); ``direction`` (2,): the direction of motion in
    {b} (any length). A centre of mass outside the support rectangle, or not above the floor,
    raises :class:`ParameterError`.
    """
    cx, cy, cz = (float(v) for v in com)
    ux, uy = (float(v) for v in direction)
    if not (math.isfinite(cz) and cz > 0.0):
        raise ParameterError("com[2]", cz, "> 0 m (above the floor)")
    if abs(cx) >= half_wheelbase or abs(cy) >= half_track:
        raise ParameterError("com", (cx, cy), f"inside |x| < {half_wheelbase}, |y| < {half_track}")
    norm = math.hypot(ux, uy)
    if not math.isfinite(norm):
        raise ParameterError("direction", (ux, uy), "finite")
    if norm == 0.0:
        return math.inf
    ux, uy = ux / norm, uy / norm
    a = math.inf
    for u, c, half in ((ux, cx, half_wheelbase), (uy, cy, half_track)):
        if abs(u) > 1e-12:  # a component below that cannot tip the robot before the other
            lever = half - c if u > 0.0 else half + c
            a = min(a, GRAVITY * lever / (cz * abs(u)))
    return a
