"""Orientation hold (Sec. 7.1): a PD law that keeps the end-effector orientation constant.

With ``R`` the tool orientation in the world frame and ``R_ref`` the one to hold, the error is
the world-frame rotation vector ``e = log(R_ref R^T)`` (rad): rotating the tool by ``e`` about
the world axes brings it to ``R_ref``. The angular-velocity command (world frame, rad/s) is::

    omega_cmd = sat(k_p e + k_d e_dot),     e_dot = -omega (measured)  or  (e_k - e_{k-1}) / dt,

saturated in norm at ``omega_max`` (direction kept).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, nonnegative, positive

_ORTHO_TOL = 1e-6


def so3_exp(rotvec) -> np.ndarray:
    """Rotation matrix of a rotation vector (Rodrigues), shape (3,) -> (3, 3)."""
    w = np.asarray(rotvec, dtype=float)
    theta = math.sqrt(float(w @ w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if theta < 1e-8:
        return np.eye(3) + k + 0.5 * (k @ k)
    s = math.sin(theta) / theta
    c = (1.0 - math.cos(theta)) / (theta * theta)
    return np.eye(3) + s * k + c * (k @ k)


def so3_log(rotation) -> np.ndarray:
    """Rotation vector of a rotation matrix, shape (3, 3) -> (3,), angle in [0, pi].

    Accurate near 0 and near pi (at exactly pi either of the two equivalent vectors is returned).
    """
    r = np.asarray(rotation, dtype=float)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r.tolist()
    w = np.array([r21 - r12, r02 - r20, r10 - r01])
    c = min(1.0, max(-1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    s = 0.5 * math.sqrt(float(w @ w))
    theta = math.atan2(s, c)
    if theta < 1e-6:
        return 0.5 * (1.0 + theta * theta / 6.0) * w
    if theta < math.pi - 1e-3:
        return (0.5 * theta / math.sin(theta)) * w
    # near pi: n n^T = (sym(R) - c I) / (1 - c); take the best-conditioned column
    b = (0.5 * (r + r.T) - c * np.eye(3)) / (1.0 - c)
    k = int(np.argmax(np.diag(b)))
    n = b[:, k] / math.sqrt(max(b[k, k], 1e-300))
    n /= np.linalg.norm(n)
    if float(n @ w) < 0.0:
        n = -n
    return theta * n


def check_rotation(name: str, value) -> np.ndarray:
    """Return ``value`` as a (3, 3) rotation matrix or raise ParameterError."""
    r = finite_array(name, value, (3, 3))
    if np.abs(r.T @ r - _EYE3).max() > _ORTHO_TOL or _det3(r) <= 0.0:
        raise ParameterError(name, value, f"a rotation matrix (R^T R = I within {_ORTHO_TOL})")
    return r


_EYE3 = np.eye(3)


def _det3(r: np.ndarray) -> float:
    """Determinant of a 3 x 3 matrix by cofactors (plain floats; the sign test of
    :func:`check_rotation`, where the matrix is orthonormal to 1e-6 and det is +-1)."""
    (a, b, c), (d, e, f), (g, h, i) = r.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


@dataclass(frozen=True)
class OrientationHoldParams:
    """Gains of the orientation PD law.

    Parameters
    ----------
    kp : float
        Proportional gain, > 0 (1/s): omega = kp * error for a slow error.
    kd : float
        Derivative gain, >= 0 (dimensionless: rad/s of command per rad/s of error rate).
    omega_max : float
        Norm limit of the command, > 0 (rad/s).
    """

    kp: float = 2.0
    kd: float = 0.2
    omega_max: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "kp", positive("OrientationHoldParams.kp", self.kp))
        object.__setattr__(self, "kd", nonnegative("OrientationHoldParams.kd", self.kd))
        object.__setattr__(
            self, "omega_max", positive("OrientationHoldParams.omega_max", self.omega_max)
        )


class OrientationHold:
    """Hold a tool orientation: rotation (+ angular velocity) in, angular velocity out.

    Parameters
    ----------
    params : OrientationHoldParams, optional
        Gains and saturation.
    reference : array, shape (3, 3), optional
        Orientation to hold (world frame). ``None``: the first rotation passed to
        :meth:`step` after construction or :meth:`reset` is latched.
    """

    n_outputs = 3

    def __init__(self, params: OrientationHoldParams | None = None, reference=None):
        if params is None:
            params = OrientationHoldParams()
        if not isinstance(params, OrientationHoldParams):
            raise ParameterError("params", params, "an OrientationHoldParams")
        self.params = params
        self._fixed = None if reference is None else check_rotation("reference", reference)
        self.reset()

    def reset(self, reference=None) -> None:
        """Forget the derivative memory; optionally set a new reference (else keep/relatch)."""
        if reference is not None:
            self._fixed = check_rotation("reference", reference)
        self.reference_ = None if self._fixed is None else self._fixed.copy()
        self._e_prev: np.ndarray | None = None
        self.error_ = np.zeros(3)

    def step(self, dt: float, rotation, angular_velocity=None) -> np.ndarray:
        """One control period.

        Parameters
        ----------
        dt : float
            Control period, s (> 0); used for the finite-difference rate when no
            ``angular_velocity`` is given.
        rotation : array, shape (3, 3)
            Current tool orientation, world frame.
        angular_velocity : array, shape (3,), optional
            Measured tool angular velocity, world frame, rad/s. Gives ``e_dot = -omega``.

        Returns
        -------
        array, shape (3,)
            Angular-velocity command, world frame, rad/s, norm <= omega_max.
        """
        dt = positive("dt", dt)
        r = check_rotation("rotation", rotation)
        if self.reference_ is None:
            self.reference_ = r.copy()
        e = so3_log(self.reference_ @ r.T)
        p = self.params
        if angular_velocity is not None:
            e_dot = -finite_array("angular_velocity", angular_velocity, (3,))
        elif self._e_prev is not None:
            e_dot = (e - self._e_prev) / dt
        else:
            e_dot = np.zeros(3)
        self._e_prev = e
        self.error_ = e
        cmd = p.kp * e + p.kd * e_dot
        norm = math.sqrt(float(cmd @ cmd))
        if norm > p.omega_max:
            cmd *= p.omega_max / norm
        return cmd
