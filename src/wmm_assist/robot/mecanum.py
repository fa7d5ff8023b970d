"""Mecanum base kinematics (paper Section 4.1, q_p_dot = G(q_p) v_p; signs of mecanum_base.md).

Wheel order FL, FR, RL, RR; wheel rates positive when the wheel rolls forward; body twist
V = [v_x, v_y, omega_z] in the base frame {b}; world base velocity q_p_dot = [x_dot, y_dot,
theta_dot].
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array
from .spec import MecanumBase


class MecanumKinematics:
    """Twist <-> wheel rates and the constraint matrix G(q_p) for a four-mecanum base."""

    def __init__(self, base: MecanumBase | None = None):
        self.base = base or MecanumBase()
        r, k = self.base.wheel_radius, self.base.k
        #: H, shape (4, 3): wheel rates = H @ V / r (inverse kinematics)
        self.H = np.array([[1.0, -1.0, -k], [1.0, 1.0, k], [1.0, 1.0, -k], [1.0, -1.0, k]])
        self._inv = self.H / r
        #: F, shape (3, 4): body twist = F @ wheel rates (forward kinematics, exact pseudoinverse)
        self.F = (r / 4.0) * np.array(
            [[1.0, 1.0, 1.0, 1.0], [-1.0, 1.0, 1.0, -1.0], [-1.0 / k, 1.0 / k, -1.0 / k, 1.0 / k]]
        )

    def wheel_rates(self, twist) -> np.ndarray:
        """Wheel rates (4,) in rad/s from a body twist [v_x, v_y, omega_z] (m/s, rad/s)."""
        return self._inv @ finite_array("twist", twist, (3,))

    def body_twist(self, wheel_rates) -> np.ndarray:
        """Body twist (3,) from wheel rates (4,) (least squares; exact when they satisfy no-slip)."""
        return self.F @ finite_array("wheel_rates", wheel_rates, (4,))

    @staticmethod
    def slip(wheel_rates) -> float:
        """No-slip residual omega_FL + omega_FR - omega_RL - omega_RR (0 for consistent rates)."""
        w = finite_array("wheel_rates", wheel_rates, (4,))
        return float(w[0] + w[1] - w[2] - w[3])

    def G(self, yaw: float) -> np.ndarray:
        """Constraint matrix G(q_p), shape (3, 4): world [x_dot, y_dot, theta_dot] from wheel rates."""
        if not math.isfinite(yaw):
            raise ParameterError("yaw", yaw, "a finite angle in rad")
        c, s = math.cos(yaw), math.sin(yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return rot @ self.F

    def world_to_body(self, yaw: float, world_velocity) -> np.ndarray:
        """Body twist from the world base velocity [x_dot, y_dot, theta_dot]."""
        v = finite_array("world_velocity", world_velocity, (3,))
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]])

    def body_to_world(self, yaw: float, twist) -> np.ndarray:
        v = finite_array("twist", twist, (3,))
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])

    def limit_wheel_rates(self, wheel_rates, limit: float | None = None) -> np.ndarray:
        """Scale wheel rates uniformly so that none exceeds ``limit`` (keeps the twist direction)."""
        w = finite_array("wheel_rates", wheel_rates, (4,))
        lim = self.base.wheel_speed_limit if limit is None else limit
        peak = float(np.max(np.abs(w)))
        return w if peak <= lim else w * (lim / peak)
