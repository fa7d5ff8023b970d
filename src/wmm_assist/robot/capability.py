"""Force capability (eqs 7-9), its gradient, the null-space optimiser (eq 6) and the weighted
joint torque of Section 7.3.

Notation (paper Sec. 4.3). J_m here is the **linear** part (3, 7) of the arm Jacobian at the tool
(world frame): the cost concerns a force direction u in R^3, so r = 3 for this purpose. W_tau is
diagonal (7,):

- eq 7: sigma1 = [u^T J_m W_tau W_tau J_m^T u]^-1 (1/m^2): for a tool force F u the joint
  torques are tau = J_m^T u F, so ||W_tau tau||^2 = F^2 / sigma1 -- sigma1 is the squared force
  per unit normalised torque in direction u.
- eq 8: sigma2 = f_g^T f_g / rho (N^2 / rho) with f_g = (J_m^T)^+ tau_g = (J_m J_m^T)^-1 J_m tau_g,
  the tool force whose joint torques best match the arm's own gravity torques tau_g (the force
  that gravity already "uses up").
- sigma = w1 sigma1 - w2 sigma2; eq 9: v_N = k_N [0_4; grad_{q_m} sigma].

The gradient is analytic: for revolute joints with world axes a_k and anchors o_k and a point p
moved by joints 1..k, column k of the linear Jacobian is J_k = a_k x (p - o_k), and
dJ_i/dq_j = a_min(i,j) x J_max(i,j). tau_g,i = g e_z . a_i x (S_i - M_i o_i) (M_i, S_i: mass and
first mass moment of everything beyond joint i) differentiates the same way. :meth:`gradient_fd`
(central differences through MuJoCo's own Jacobian and RNE) is the independent check.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, in_range, nonnegative, positive
from .ik import rotation_error
from .model import N_Q, N_V, WmmModel
from .pinv import WeightedPinv
from .spec import ARM_JOINT_NAMES, ARM_VELOCITY_LIMITS

#: Sec. 7.3: W_tau = diag(1, 1, 1, 1, 2.5, 2.5, 2.5) = 40 * diag(1/tau_lim) for limits 40 / 16 Nm
PAPER_W_TAU = (1.0, 1.0, 1.0, 1.0, 2.5, 2.5, 2.5)


@dataclass(frozen=True)
class CapabilityParams:
    """Parameters of eqs 7-9 (defaults: paper Sec. 7.3).

    Parameters
    ----------
    w_tau : tuple of 7 float
        Diagonal of W_tau (> 0). Eq 7's text gives diag(1/tau_lim_i); Sec. 7.3 uses that times 40
        (see :meth:`from_torque_limits`). A common scale multiplies sigma1 by 1/scale^2.
    u : tuple of 3 float
        Unit force direction in the world frame (norm 1 within 1e-9).
    rho : float
        sigma2 scale (> 0), N^2.
    w1, w2 : float
        Weights in [0, 1] with w1 + w2 = 1 (paper).
    k_n : float
        Null-space gain of eq 9 (>= 0).
    frame : str
        Model frame where the force acts.
    """

    w_tau: tuple[float, ...] = PAPER_W_TAU
    u: tuple[float, float, float] = (0.0, 0.0, 1.0)
    rho: float = 600.0
    w1: float = 0.6
    w2: float = 0.4
    k_n: float = 0.07
    frame: str = "tool"

    def __post_init__(self):
        w = finite_array("w_tau", self.w_tau, (7,))
        if np.any(w <= 0):
            raise ParameterError("w_tau", self.w_tau, "7 numbers > 0")
        u = finite_array("u", self.u, (3,))
        if abs(float(np.linalg.norm(u)) - 1.0) > 1e-9:
            raise ParameterError("u", self.u, "a unit vector (norm 1)")
        positive("rho", self.rho)
        in_range("w1", self.w1, 0.0, 1.0)
        in_range("w2", self.w2, 0.0, 1.0)
        if abs(self.w1 + self.w2 - 1.0) > 1e-9:
            raise ParameterError("w1 + w2", self.w1 + self.w2, "1 (paper: w1 + w2 = 1)")
        nonnegative("k_n", self.k_n)

    @classmethod
    def from_torque_limits(cls, limits, scale: float = 1.0, **kw) -> CapabilityParams:
        """W_tau = scale * diag(1 / tau_lim) as in eq 7's text (scale 40 gives Sec. 7.3's)."""
        lim = finite_array("limits", limits, (7,))
        if np.any(lim <= 0):
            raise ParameterError("limits", limits, "7 torque limits > 0 (Nm)")
        positive("scale", scale)
        return cls(w_tau=tuple(float(x) for x in scale / lim), **kw)


@dataclass(frozen=True)
class CapabilityTerms:
    """sigma1 (1/m^2), sigma2 (N^2 / rho), sigma and f_g (3,) in N at one configuration."""

    sigma1: float
    sigma2: float
    sigma: float
    f_g: np.ndarray


class ForceCapability:
    """sigma1, sigma2, sigma and grad_{q_m} sigma for one :class:`WmmModel`.

    Parameters
    ----------
    model : WmmModel
        The controller's model (its MuJoCo data is used as scratch space).
    params : CapabilityParams
    """

    def __init__(self, model: WmmModel, params: CapabilityParams | None = None):
        self.model = model
        self.params = params or CapabilityParams()
        p = self.params
        model._frame_id(p.frame)  # validates the frame name
        m = model.mj_model
        self._site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, p.frame)
        self._w2 = np.asarray(p.w_tau, dtype=float) ** 2
        self._u = np.asarray(p.u, dtype=float)
        self._jnt = np.array([m.joint(n).id for n in ARM_JOINT_NAMES], dtype=int)
        # D[k, b] = 1 when body b is beyond arm joint k (moved by it)
        jb = m.jnt_bodyid[self._jnt]
        D = np.zeros((7, m.nbody))
        for b in range(m.nbody):
            anc = set()
            p_ = b
            while p_ > 0:
                anc.add(p_)
                p_ = m.body_parentid[p_]
            D[:, b] = [1.0 if jb[k] in anc else 0.0 for k in range(7)]
        self._D = D
        self._g = -float(m.opt.gravity[2])
        self._lo = np.minimum(np.arange(7)[:, None], np.arange(7)[None, :])
        self._hi = np.maximum(np.arange(7)[:, None], np.arange(7)[None, :])

    # -- cost --------------------------------------------------------------------------------
    def _terms_from(self, Jm: np.ndarray, tau_g: np.ndarray) -> CapabilityTerms:
        p = self.params
        Ju = self._u @ Jm  # u^T J_m, (7,)
        s = float(Ju * self._w2 @ Ju)
        sigma1 = 1.0 / s if s > 0 else math.inf
        f_g = np.linalg.solve(Jm @ Jm.T, Jm @ tau_g)
        sigma2 = float(f_g @ f_g) / p.rho
        return CapabilityTerms(sigma1, sigma2, p.w1 * sigma1 - p.w2 * sigma2, f_g)

    def terms(self, q) -> CapabilityTerms:
        """sigma1, sigma2, sigma, f_g at q (10,), via MuJoCo's Jacobian and RNE."""
        Jm = self.model.arm_jacobian(q, self.params.frame)[:3]
        return self._terms_from(Jm, self.model.gravity_torques(q))

    def sigma(self, q) -> float:
        """sigma = w1 sigma1 - w2 sigma2 at q (10,)."""
        return self.terms(q).sigma

    # -- analytic kinematics -----------------------------------------------------------------
    def _kinematics(self, q):
        """Load q; return Jm (3, 7), dJ (7, 3, 7) [dJ[j] = dJm/dq_j], tau_g (7,), dtau_g (7, 7)."""
        md = self.model
        md._load(q)
        m, d = md.mj_model, md.mj_data
        a = d.xaxis[self._jnt]  # (7, 3) world axes
        o = d.xanchor[self._jnt]  # (7, 3) world anchors
        p = d.site_xpos[self._site]
        Jc = _cross(a, p - o)  # (7, 3): column k of Jm
        # dJ[j][:, i] = a_min(i,j) x J_max(i,j)
        lo, hi = self._lo, self._hi
        dJ = _cross(a[lo], Jc[hi])  # (7 j, 7 i, 3)
        M = self._D @ m.body_mass
        S = self._D @ (m.body_mass[:, None] * d.xipos)
        G = _cross(a, S - M[:, None] * o)  # (7, 3)
        tau_g = self._g * G[:, 2]
        al, Gh = a[lo], G[hi]  # z of a_min x G_max: symmetric, [i, j] = d tau_i / d q_j
        dtau = self._g * (al[..., 0] * Gh[..., 1] - al[..., 1] * Gh[..., 0])
        return Jc.T, np.transpose(dJ, (0, 2, 1)), tau_g, dtau

    def terms_analytic(self, q) -> CapabilityTerms:
        """As :meth:`terms`, from the closed-form kinematics (used by :meth:`gradient`)."""
        Jm, _, tau_g, _ = self._kinematics(q)
        return self._terms_from(Jm, tau_g)

    def gradient(self, q) -> np.ndarray:
        """grad_{q_m} sigma, shape (7,), analytic (units of sigma per rad)."""
        p = self.params
        Jm, dJ, tau_g, dtau = self._kinematics(q)
        u = self._u
        Ju = u @ Jm
        s = float(Ju * self._w2 @ Ju)
        # ds/dq_j = 2 u^T dJ_j W^2 J^T u
        ds = 2.0 * (np.einsum("k,jki->ji", u, dJ) @ (self._w2 * Ju))
        d_sigma1 = -ds / (s * s)
        A = Jm @ Jm.T
        f = np.linalg.solve(A, Jm @ tau_g)
        # df_j = A^-1 (dJ_j tau_g + J dtau_j - (dJ_j J^T + J dJ_j^T) f)
        rhs = dJ @ tau_g + (Jm @ dtau).T - dJ @ (Jm.T @ f) - (Jm @ np.transpose(dJ, (0, 2, 1)) @ f)
        df = np.linalg.solve(A, rhs.T).T  # (7, 3)
        d_sigma2 = 2.0 * (df @ f) / p.rho
        return p.w1 * d_sigma1 - p.w2 * d_sigma2

    def gradient_fd(self, q, step: float = 1e-6) -> np.ndarray:
        """grad_{q_m} sigma by central differences of :meth:`terms` (MuJoCo Jacobian + RNE)."""
        q = finite_array("q", q, (N_Q,))
        positive("step", step)
        g = np.empty(7)
        for j in range(7):
            qp, qm = q.copy(), q.copy()
            qp[3 + j] += step
            qm[3 + j] -= step
            g[j] = (self.sigma(qp) - self.sigma(qm)) / (2.0 * step)
        return g

    def null_velocity(self, q) -> np.ndarray:
        """Eq 9: v_N = k_N [0_4; grad_{q_m} sigma], shape (11,)."""
        return np.concatenate((np.zeros(4), self.params.k_n * self.gradient(q)))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (size 3); several times faster than np.cross for small arrays."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


# -- weighted joint torque (Sec. 7.3) ---------------------------------------------------------
def weighted_joint_torque(tau_e, w_tau=PAPER_W_TAU) -> float:
    """||tau_mw|| = sqrt(sum W_i tau_e_i^2 / sum W_i), Nm, for joint torques tau_e (7,)."""
    t = finite_array("tau_e", tau_e, (7,))
    w = finite_array("w_tau", w_tau, (7,))
    if np.any(w <= 0):
        raise ParameterError("w_tau", w_tau, "7 numbers > 0")
    return float(math.sqrt(float(w @ (t * t)) / float(w.sum())))


def payload_torques(model: WmmModel, q, mass: float) -> np.ndarray:
    """Joint torques (7,) Nm that hold a payload of ``mass`` kg at the model's payload point:
    J_p^T [0, 0, m g] with J_p the arm's linear Jacobian at that point (world frame).

    Equals ``gravity_torques(q, mass) - gravity_torques(q, 0)`` up to the model's 1e-6 kg
    placeholder mass of the empty payload body.
    """
    m_kg = nonnegative("mass", mass)
    model._load(q)
    mm, d = model.mj_model, model.mj_data
    bid = mm.body("payload").id
    jp = np.zeros((3, mm.nv))
    mujoco.mj_jac(mm, d, jp, None, d.xipos[bid], bid)
    return jp[2, model.arm_dof] * (m_kg * -float(mm.opt.gravity[2]))


# -- null-space optimisation (eq 6) ------------------------------------------------------------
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
