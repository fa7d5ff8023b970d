"""The null-space optimiser (eq 6 with the capability velocity of eq 9): a controller that moves
the WMM through its null space toward more force capability, and the offline optimisation of the
configuration (Sec. 7.3, Fig 12)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, in_range, nonnegative, positive
from .capability import (
    ForceCapability,
    payload_torques,
    weighted_joint_torque,
)
from .ik import rotation_error
from .model import N_Q, N_V
from .pinv import WeightedPinv
from .spec import ARM_VELOCITY_LIMITS


@dataclass(frozen=True)
class NullSpaceParams:
    """The null-space controller of eq 6 with the capability velocity of eq 9.

    Parameters
    ----------
    W : tuple of 11 float
        Diagonal of eq 6's weighting (Sec. 7.3: I_11).
    k_pose : float
        Pose-error feedback gain (1/s): x_dot_r = k_pose [p_ref - p; rot_err]; keeps the
        discretisation drift bounded (eq 6 with x_dot_r = 0 would drift at O(dt) per step).
    limit_margin : float
        rad; a limited joint closer than this to its limit and moving toward it is frozen
        (its weight and its v_N entry set to 0 for that step).
    velocity_scale : float
        Fraction (0, 1] of the joint and wheel velocity limits that v may reach (v is scaled
        uniformly, which keeps its direction and therefore the task).
    """

    W: tuple[float, ...] = (1.0,) * N_V
    k_pose: float = 2.0
    limit_margin: float = 0.05
    velocity_scale: float = 1.0

    def __post_init__(self):
        w = finite_array("W", self.W, (N_V,))
        if np.any(w <= 0):
            raise ParameterError("W", self.W, "11 numbers > 0 (diagonal of eq 6's W)")
        nonnegative("k_pose", self.k_pose)
        in_range("limit_margin", self.limit_margin, 0.0, 0.5)
        in_range("velocity_scale", self.velocity_scale, 0.0, 1.0, low_open=True)


class NullSpaceCapabilityController:
    """Eq 6: v = J^+ x_dot_r + (I - J^+ J) v_N, holding the tool pose latched at the first step
    after :meth:`reset`, with v_N of eq 9.

    ``step(dt, q) -> v`` (11,) [wheel rates rad/s, arm rates rad/s]; never NaN, never above the
    velocity limits.
    """

    def __init__(self, capability: ForceCapability, params: NullSpaceParams | None = None):
        self.capability = capability
        self.model = capability.model
        self.params = params or NullSpaceParams()
        self._W = np.asarray(self.params.W, dtype=float)
        self._pinv = WeightedPinv(np.diag(self._W))
        vlim = np.concatenate(
            (np.full(4, self.model.spec.base.wheel_speed_limit), ARM_VELOCITY_LIMITS)
        )
        self._vlim = self.params.velocity_scale * vlim
        self.reset()

    def reset(self) -> None:
        self.p_ref: np.ndarray | None = None
        self.R_ref: np.ndarray | None = None
        self.frozen: np.ndarray = np.zeros(7, dtype=bool)

    def pose_error(self, q) -> np.ndarray:
        """[p_ref - p (m); rotation error (rad)], shape (6,)."""
        p, R = self.model.fk(q, self.capability.params.frame)
        return np.concatenate((self.p_ref - p, rotation_error(R, self.R_ref)))

    def step(self, dt: float, q) -> np.ndarray:
        positive("dt", dt)
        q = finite_array("q", q, (N_Q,))
        frame = self.capability.params.frame
        if self.p_ref is None:
            self.p_ref, self.R_ref = self.model.fk(q, frame)
        x_dot = self.params.k_pose * self.pose_error(q)
        J = self.model.jacobian(q, frame)
        v_n = self.capability.null_velocity(q)
        v = self._pinv.solve(J, x_dot, v_n)
        frozen = np.zeros(7, dtype=bool)
        qm = q[3:]
        m = self.params.limit_margin
        lo, hi = self.model.q_lower, self.model.q_upper
        for _ in range(7):
            vm = v[4:]
            push = ((qm - lo < m) & (vm < 0)) | ((hi - qm < m) & (vm > 0))
            new = push & ~frozen
            if not new.any():
                break
            frozen |= new
            w = self._W.copy()
            w[4:][frozen] = 0.0
            vn = v_n.copy()
            vn[4:][frozen] = 0.0
            v = WeightedPinv(np.diag(w), damping=1e-3).solve(J, x_dot, vn)
        self.frozen = frozen
        ratio = float(np.max(np.abs(v) / self._vlim))
        if ratio > 1.0:
            v = v / ratio
        if not np.isfinite(v).all():
            v = np.zeros(N_V)
        return v


@dataclass
class OptimisationResult:
    """History of a null-space optimisation, one row per step.

    Attributes
    ----------
    t : array (n,) s; q : array (n, 10); sigma1, sigma2, sigma : arrays (n,);
    weighted_torque : array (n,) Nm, Sec. 7.3 metric for ``metric_mass`` kg at the tool;
    pos_drift : array (n,) m and rot_drift : array (n,) rad, tool pose error w.r.t. the start;
    converged : bool, the stop criterion was met before ``duration``.
    """

    t: np.ndarray
    q: np.ndarray
    sigma1: np.ndarray
    sigma2: np.ndarray
    sigma: np.ndarray
    weighted_torque: np.ndarray
    pos_drift: np.ndarray
    rot_drift: np.ndarray
    converged: bool
    metric_mass: float

    @property
    def q_final(self) -> np.ndarray:
        return self.q[-1].copy()


def optimise_configuration(
    controller: NullSpaceCapabilityController,
    q0,
    *,
    duration: float = 30.0,
    dt: float = 0.01,
    tol: float = 1e-5,
    window: float = 2.0,
    metric_mass: float = 1.0,
    progress: Callable[[float], None] | None = None,
) -> OptimisationResult:
    """Integrate q <- q + dt q_dot(v) (kinematic) with the null-space controller from q0 (10,).

    Stops after ``duration`` s, or earlier when sigma rose by less than ``tol`` over the last
    ``window`` s (converged). Records sigma1, sigma2, sigma, the weighted torque for
    ``metric_mass`` kg and the tool pose drift at every step.
    """
    q = finite_array("q0", q0, (N_Q,)).copy()
    positive("duration", duration)
    positive("dt", dt)
    nonnegative("tol", tol)
    positive("window", window)
    nonnegative("metric_mass", metric_mass)
    cap = controller.capability
    model = controller.model
    w_tau = cap.params.w_tau
    controller.reset()
    p0, R0 = model.fk(q, cap.params.frame)
    n_steps = int(round(duration / dt))
    n_win = max(1, int(round(window / dt)))
    rows = []
    converged = False
    for k in range(n_steps + 1):
        tm = cap.terms(q)
        wt = weighted_joint_torque(payload_torques(model, q, metric_mass), w_tau)
        p, R = model.fk(q, cap.params.frame)
        rows.append(
            (k * dt, q.copy(), tm.sigma1, tm.sigma2, tm.sigma, wt,
             float(np.linalg.norm(p - p0)), float(np.linalg.norm(rotation_error(R, R0))))
        )  # fmt: skip
        if k >= n_win and rows[-1][4] - rows[-1 - n_win][4] < tol:
            converged = True
            break
        if k == n_steps:
            break
        v = controller.step(dt, q)
        q = q + dt * model.q_dot(q, v)
        if progress is not None and k % 100 == 0:
            progress(k / n_steps)
    if progress is not None:
        progress(1.0)
    cols = list(zip(*rows, strict=True))
    return OptimisationResult(
        t=np.array(cols[0]),
        q=np.array(cols[1]),
        sigma1=np.array(cols[2]),
        sigma2=np.array(cols[3]),
        sigma=np.array(cols[4]),
        weighted_torque=np.array(cols[5]),
        pos_drift=np.array(cols[6]),
        rot_drift=np.array(cols[7]),
        converged=converged,
        metric_mass=float(metric_mass),
    )
