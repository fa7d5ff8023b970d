"""A planar walker without MuJoCo: a rigid handle bar with mass, yaw inertia and damping.

For tests and quick probes of the simulated people (no robot, no controller): the bar's centre
moves as the admittance ``M v' + D v = f_xy`` (world frame) and turns as
``J omega' + D_psi omega = tau_z``, driven by the people's forces at its two handles
(``handle_left`` at ``+hand_offset`` to the left of the bar's heading, ``handle_right`` opposite)
or at its centre (``tool``). A low ``D`` makes it transparent; a ``velocity`` function makes it
a kinematic walker (lagging or leading the person at will). Semi-implicit Euler, step ``dt``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...core.validation import nonnegative, positive
from .person import PointState

HANDLE_Z = 0.95  # m, height of the project's walker handles


@dataclass(frozen=True)
class HandleRigParams:
    """Mass ``M`` (kg), damping ``D`` (N s/m), yaw inertia ``J`` (kg m^2), yaw damping
    ``D_psi`` (N m s/rad), half handle spacing (m)."""

    mass: float = 10.0
    damping: float = 5.0
    yaw_inertia: float = 2.0
    yaw_damping: float = 2.0
    hand_offset: float = 0.19

    def __post_init__(self):
        positive("mass", self.mass)
        nonnegative("damping", self.damping)
        positive("yaw_inertia", self.yaw_inertia)
        nonnegative("yaw_damping", self.yaw_damping)
        positive("hand_offset", self.hand_offset)


class HandleRig:
    """The bar's state and its people; :meth:`run` returns the time series.

    Parameters
    ----------
    contacts : list of (name, person, site)
        ``site`` in {"tool", "handle_left", "handle_right"}; each person gets that point's state.
    params : HandleRigParams
    velocity : callable ``t -> (3,)`` or None
        Kinematic mode: world (vx, vy, omega) of the bar at ``t`` (forces are then ignored).
    """

    def __init__(self, contacts, params: HandleRigParams | None = None,
                 velocity: Callable[[float], np.ndarray] | None = None):  # fmt: skip
        self.contacts = list(contacts)
        self.params = params if params is not None else HandleRigParams()
        self.velocity_fn = velocity
        self.pose = np.zeros(3)  # x, y, yaw
        self.vel = np.zeros(3)  # vx, vy, omega

    def point(self, site: str) -> PointState:
        x, y, yaw = self.pose
        vx, vy, w = self.vel
        off = 0.0
        if site == "handle_left":
            off = self.params.hand_offset
        elif site == "handle_right":
            off = -self.params.hand_offset
        r = off * np.array([-math.sin(yaw), math.cos(yaw)])
        pos = np.array([x + r[0], y + r[1], HANDLE_Z])
        vel = np.array([vx - w * r[1], vy + w * r[0], 0.0])
        return PointState(pos, vel)

    def run(self, duration: float, dt: float = 0.01, seed: int = 0) -> dict[str, np.ndarray]:
        """Reset the people with ``seed + 1000 (i + 1)`` (as the simulator) and simulate.

        Returns arrays ``t`` (n,), ``pose`` (n, 3), ``vel`` (n, 3), ``force`` (n, 3) total,
        ``tau_z`` (n,) about the bar centre, and ``logs`` (the first contact's logs, a list).
        """
        positive("duration", duration)
        for i, (_, person, _) in enumerate(self.contacts):
            person.reset(seed + 1000 * (i + 1))
        p = self.params
        n = int(round(duration / dt))
        out = {"t": [], "pose": [], "vel": [], "force": [], "tau_z": [], "logs": []}
        for k in range(n):
            t = k * dt
            total = np.zeros(3)
            tau = 0.0
            first = None
            for _, person, site in self.contacts:
                st = self.point(site)
                f, log = person.step(t, dt, st)
                first = log if first is None else first
                total += f
                r = st.position[:2] - self.pose[:2]
                tau += r[0] * f[1] - r[1] * f[0]
            out["t"].append(t)
            out["pose"].append(self.pose.copy())
            out["vel"].append(self.vel.copy())
            out["force"].append(total)
            out["tau_z"].append(tau)
            out["logs"].append(first)
            if self.velocity_fn is not None:
                self.vel = np.asarray(self.velocity_fn(t + dt), dtype=float)
            else:
                acc = (total[:2] - p.damping * self.vel[:2]) / p.mass
                alpha = (tau - p.yaw_damping * self.vel[2]) / p.yaw_inertia
                self.vel = self.vel + dt * np.r_[acc, alpha]
            self.pose = self.pose + dt * self.vel
        return {k: (v if k == "logs" else np.array(v)) for k, v in out.items()}
