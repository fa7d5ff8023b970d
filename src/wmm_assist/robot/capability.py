"""Force capability (eqs 7-9), its gradient and the weighted joint torque of Section 7.3 (the
null-space optimiser that uses them is :mod:`.nullspace`).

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
from dataclasses import dataclass

import mujoco
import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array, in_range, nonnegative, positive
from .holding import point_load_torques
from .model import N_Q, WmmModel
from .spec import ARM_JOINT_NAMES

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
        self._u_list = tuple(float(x) for x in self._u)
        self._Y = np.empty((7, 3, 2))  # scratch of gradient()
        self._lo = np.minimum(np.arange(7)[:, None], np.arange(7)[None, :])
        self._hi = np.maximum(np.arange(7)[:, None], np.arange(7)[None, :])
        # gradient()'s per-tick indexing: the arm joints as a slice when they are consecutive
        # (a view, not a copy), [lo, hi] as flat indices for take(), D @ mass while unchanged
        j0 = int(self._jnt[0])
        consecutive = np.array_equal(self._jnt, np.arange(j0, j0 + 7))
        self._jnt_rows = slice(j0, j0 + 7) if consecutive else self._jnt
        self._lo_hi = self._lo * 7 + self._hi
        self._mass_key: bytes | None = None
        self._D_mass = np.zeros(7)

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
        """grad_{q_m} sigma, shape (7,), analytic (units of sigma per rad).

        The same derivative as :meth:`_gradient_reference`, arranged to need no (7, 3, 7)
        derivative tensor and one factorisation of A = J_m J_m^T: with g = A^-1 f every term
        is a contraction v . dJ_j[:, i] for v in (u, f, g), and v . (a_l x J_h) is one
        batched product with the axes' cross-product matrices [a_l]_x.
        """
        p = self.params
        md = self.model
        md._load(q)
        m, d = md.mj_model, md.mj_data
        jnt = self._jnt_rows
        a = d.xaxis[jnt]  # (7, 3) world axes
        o = d.xanchor[jnt]  # (7, 3) world anchors
        K = (a[:, _SKEW_IDX] * _SKEW_SIGN).reshape(7, 3, 3)  # K[k] @ b = a_k x b
        mass = m.body_mass
        key = mass.tobytes()
        if key != self._mass_key:
            self._D_mass, self._mass_key = self._D @ mass, key
        Y = self._Y  # [:, :, 0] the tool point, [:, :, 1] the mass moments, both about o_k
        np.subtract(d.site_xpos[self._site], o, out=Y[:, :, 0])
        np.subtract(self._D @ (mass[:, None] * d.xipos), self._D_mass[:, None] * o,
                    out=Y[:, :, 1])  # fmt: skip
        KY = K @ Y
        Jc = KY[:, :, 0]  # (7, 3): column k of Jm
        G = KY[:, :, 1]  # (7, 3): a_k x (S_k - M_k o_k)
        tau_g = self._g * G[:, 2]
        lo_hi = self._lo_hi
        # z of a_l x G_h at (min, max): symmetric, [i, j] = d tau_i / d q_j
        Z = np.multiply.outer(a[:, 0], G[:, 1]) - np.multiply.outer(a[:, 1], G[:, 0])
        dtau = self._g * Z.take(lo_hi)  # Z[lo, hi]
        Ju = Jc @ self._u  # u^T J_m, (7,)
        wJu = self._w2 * Ju
        s = float(wJu @ Ju)
        A = Jc.T @ Jc
        f, g = _spd3_solve2(A, tau_g @ Jc)
        V = np.array((self._u_list, f, g)).T  # (3, 3), columns u, f, g
        # T[j, i, v] = v . dJ_j[:, i] = v . (a_min x Jc_max) = -(a_min x v) . Jc_max
        T = (Jc @ (K @ V)).reshape(49, 3).take(lo_hi, axis=0)  # [lo, hi]
        h_g = Jc @ V[:, 2]
        # ds/dq_j = 2 u^T dJ_j W^2 J^T u
        d_sigma1 = (2.0 / (s * s)) * (T[:, :, 0] @ wJu)
        # d sigma2 / dq_j = 2 f . df_j / rho, df_j = A^-1 (dJ_j tau_g + J dtau_j - dJ_j J^T f
        # - J dJ_j^T f), so f . df_j = g . (...); T carries the minus sign of its last line
        d_sigma2 = (2.0 / p.rho) * (
            (Jc @ V[:, 1] - tau_g) @ T[:, :, 2].T + (dtau + T[:, :, 1]) @ h_g
        )
        return p.w1 * d_sigma1 - p.w2 * d_sigma2

    def _gradient_reference(self, q) -> np.ndarray:
        """grad_{q_m} sigma through the full derivative tensor of :meth:`_kinematics` (the
        direct transcription; the test of :meth:`gradient`)."""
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


# [a]_x = [[0, -a_z, a_y], [a_z, 0, -a_x], [-a_y, a_x, 0]], row-major, from a's components
_SKEW_IDX = np.array([0, 2, 1, 2, 0, 0, 1, 0, 0])
_SKEW_SIGN = np.array([0.0, -1.0, 1.0, 1.0, 0.0, -1.0, -1.0, 1.0, 0.0])


def _spd3_solve2(A: np.ndarray, b: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``x = A^-1 b`` and ``A^-1 x`` for a symmetric positive definite 3 x 3 ``A``, by a
    Cholesky factorisation in plain floats (no LAPACK call for a 3 x 3); falls back to
    :func:`numpy.linalg.solve` when ``A`` is not numerically positive definite."""
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = A.tolist()
    l00 = a00
    if l00 > 0.0:
        l00 = math.sqrt(l00)
        l10, l20 = a01 / l00, a02 / l00
        l11 = a11 - l10 * l10
        if l11 > 0.0:
            l11 = math.sqrt(l11)
            l21 = (a12 - l20 * l10) / l11
            l22 = a22 - l20 * l20 - l21 * l21
            if l22 > 0.0:
                l22 = math.sqrt(l22)

                def solve(b0, b1, b2):
                    y0 = b0 / l00
                    y1 = (b1 - l10 * y0) / l11
                    y2 = (b2 - l20 * y0 - l21 * y1) / l22
                    x2 = y2 / l22
                    x1 = (y1 - l21 * x2) / l11
                    return ((y0 - l10 * x1 - l20 * x2) / l00, x1, x2)

                x = solve(*b.tolist())
                return x, solve(*x)
    x = np.linalg.solve(A, b)
    return tuple(x.tolist()), tuple(np.linalg.solve(A, x).tolist())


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
    model._load(q)
    bid = model.mj_model.body("payload").id
    return point_load_torques(model, model.mj_data.xipos[bid], bid, mass)


_MOVED_TO_NULLSPACE = (
    "NullSpaceParams",
    "NullSpaceCapabilityController",
    "OptimisationResult",
    "optimise_configuration",
)


def __getattr__(name: str):
    """The null-space optimiser moved to :mod:`.nullspace` (0.2); its old import path still works."""
    if name in _MOVED_TO_NULLSPACE:
        from . import nullspace

        return getattr(nullspace, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
