"""Weighted pseudoinverse (eq 2), null-space projector and the null-space controller (eq 6).

J^+ = W J^T (J W J^T)^-1 for a symmetric positive semi-definite W whose weighted J W J^T is
invertible; W = I gives the minimum-norm solution, W = diag(I_4, 0_7) moves only the base.
Near singularities the damped variant J^+ = W J^T (J W J^T + lambda^2 I)^-1 is used, with lambda
raised smoothly as the smallest eigenvalue of J W J^T falls below ``epsilon`` (Nakamura & Hanafusa's
singularity-robust inverse, with Chiaverini's schedule).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, nonnegative


class WeightedPinv:
    """Weighted pseudoinverse for a fixed weighting matrix ``W`` (n, n).

    Parameters
    ----------
    W : array, shape (n, n)
        Symmetric positive semi-definite weighting.
    damping : float
        lambda_max >= 0, the damping reached at a singularity (0 = exact pseudoinverse).
    epsilon : float
        Size of the singular region, on the eigenvalues of J W J^T (units of J^2).
    """

    def __init__(self, W, damping: float = 0.0, epsilon: float = 1e-4):
        W = finite_array("W", W)
        if W.ndim != 2 or W.shape[0] != W.shape[1]:
            raise ParameterError("W.shape", W.shape, "a square matrix (n, n)")
        if not np.allclose(W, W.T, atol=1e-12, rtol=0):
            raise ParameterError("W", "non-symmetric matrix", "a symmetric matrix")
        eig = np.linalg.eigvalsh(W)
        if eig.min() < -1e-12 * max(1.0, eig.max()):
            raise ParameterError("W", f"matrix with eigenvalue {eig.min():.3g}", "PSD (eig >= 0)")
        self.W = W
        self.n = W.shape[0]
        diag = np.diag(W)
        self._diag = diag.copy() if np.array_equal(np.diag(diag), W) else None
        self.damping = nonnegative("damping", damping)
        self.epsilon = nonnegative("epsilon", epsilon)
        self._eye_n = np.eye(self.n)

    def _check_J(self, J) -> np.ndarray:
        J = np.asarray(J, dtype=float)
        if J.ndim != 2 or J.shape[1] != self.n:
            raise ParameterError("J.shape", J.shape, f"(r, {self.n})")
        if not np.all(np.isfinite(J)):
            raise ParameterError("J", "matrix with NaN/inf", "finite values")
        return J

    def pinv(self, J) -> np.ndarray:
        """J^+ of shape (n, r)."""
        J = self._check_J(J)
        JW = J * self._diag if self._diag is not None else J @ self.W
        A = JW @ J.T
        if self.damping > 0.0:
            A = A + self._lambda2(A) * np.eye(A.shape[0])
        try:
            X = np.linalg.solve(A, JW)
        except np.linalg.LinAlgError:
            raise ParameterError(
                "J", "J W J^T singular", "a Jacobian of full row rank under W (or damping > 0)"
            ) from None
        return X.T

    def _lambda2(self, A: np.ndarray) -> float:
        smin = float(np.linalg.eigvalsh(A)[0])
        if smin >= self.epsilon:
            return 0.0
        return (1.0 - (max(smin, 0.0) / self.epsilon) ** 2) * self.damping**2

    def projector(self, J, J_pinv: np.ndarray | None = None) -> np.ndarray:
        """Null-space projector I - J^+ J, shape (n, n)."""
        J = self._check_J(J)
        Jp = self.pinv(J) if J_pinv is None else J_pinv
        return self._eye_n - Jp @ J

    def solve(self, J, x_dot, v_null=None) -> np.ndarray:
        """Eq 6: v = J^+ x_dot + (I - J^+ J) v_null, shape (n,). ``v_null`` None gives eq 2.

        Computed as v = v_null + W J^T (J W J^T)^-1 (x_dot - J v_null), which needs one small
        solve and never forms J^+ or the projector.
        """
        J = np.asarray(J, dtype=float)
        x_dot = np.asarray(x_dot, dtype=float)
        r = J.shape[0] if J.ndim == 2 else -1
        if J.ndim != 2 or J.shape[1] != self.n:
            self._check_J(J)
        if x_dot.shape != (r,):
            finite_array("x_dot", x_dot, (r,))
        JW = J * self._diag if self._diag is not None else J @ self.W
        A = JW @ J.T
        if self.damping > 0.0:
            A = A + self._lambda2(A) * np.eye(r)
        if v_null is None:
            rhs = x_dot
        else:
            vn = np.asarray(v_null, dtype=float)
            if vn.shape != (self.n,):
                finite_array("v_null", vn, (self.n,))
            rhs = x_dot - J @ vn
        try:
            y = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            y = None
        v = JW.T @ y if y is not None else None
        if v_null is not None and v is not None:
            v += vn
        if v is None or not np.isfinite(v).all():
            self._diagnose(J, x_dot, v_null)
        return v

    def _diagnose(self, J, x_dot, v_null) -> None:
        """Raise the precise error for a solve that failed or produced NaN/inf."""
        self._check_J(J)
        finite_array("x_dot", x_dot)
        if v_null is not None:
            finite_array("v_null", v_null)
        raise ParameterError(
            "J", "J W J^T singular", "a Jacobian of full row rank under W (or damping > 0)"
        )


def base_only_weights(n_wheels: int = 4, n_arm: int = 7) -> np.ndarray:
    """W = diag(I_4, 0_7) of Section 7.2: all motion to the base, none to the arm."""
    return np.diag(np.concatenate((np.ones(n_wheels), np.zeros(n_arm))))


def rim_speed_weights(wheel_radius: float, n_wheels: int = 4, n_arm: int = 7) -> np.ndarray:
    """W = I_11 of Section 7.3 with the wheels measured by their rim speed r omega (m/s).

    In the project's coordinates (wheel rates in rad/s) that is W = diag(I_4 / r^2, I_7). With a
    literal W = I in rad/s, a metre of base travel costs 1/r = 13 times more than a radian of
    arm motion, and the minimum-norm solution leaves the base almost still.
    """
    from ..core.validation import positive

    r = positive("wheel_radius", wheel_radius)
    return np.diag(np.concatenate((np.full(n_wheels, 1.0 / (r * r)), np.ones(n_arm))))
