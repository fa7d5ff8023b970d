"""The controller's model of the WMM: forward kinematics, the WMM Jacobian (eq 1), gravity torques.

Backed by MuJoCo on the same MJCF that the simulator uses, so the controller and the simulated
robot cannot disagree about the robot.

q = [x, y, theta, q_1 .. q_7] (m, m, rad, rad...), shape (10,);
v = [wheel rates FL, FR, RL, RR (rad/s), arm joint rates (rad/s)], shape (11,).
"""

from __future__ import annotations

import math
import struct

import mujoco
import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array
from .mecanum import MecanumKinematics
from .mjcf import robot_mjcf
from .spec import ARM_JOINT_NAMES, RobotSpec

N_Q = 10
N_V = 11
FRAMES = ("tool", "ft_sensor", "flange", "handle_left", "handle_right", "base_frame")


class WmmModel:
    """Kinematics and statics of the WMM for one end-effector (``"walker"`` or ``"attachment"``)."""

    def __init__(self, spec: RobotSpec | None = None, end_effector: str = "walker"):
        self.spec = spec or RobotSpec()
        self.end_effector = end_effector
        self.mj_model = mujoco.MjModel.from_xml_string(robot_mjcf(self.spec, end_effector))
        self.mj_data = mujoco.MjData(self.mj_model)
        self.base = MecanumKinematics(self.spec.base)
        self.frames = tuple(
            f for f in FRAMES if mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_SITE, f) >= 0
        )
        self._site = {
            f: mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_SITE, f) for f in self.frames
        }
        self._jac = np.zeros((6, self.mj_model.nv))
        self._jacp, self._jacr = self._jac[:3], self._jac[3:]
        # v -> q_dot map blockdiag(G(yaw), I_7); only its (3, 4) block changes with the yaw
        self._M = np.zeros((self.mj_model.nv, N_V))
        self._M[3:, 4:] = np.eye(7)
        F = self.base.F
        self._r4 = self.base.base.wheel_radius / 4.0
        self._M[2, :4] = F[2]
        # raw byte view of M: G's two yaw-dependent rows are written with struct (no temporaries)
        self._M_bytes = memoryview(self._M).cast("B")
        self._row1_offset = self._M.strides[0]
        # cached views of the MjData arrays used on every call
        self._qpos = self.mj_data.qpos
        d = self.mj_data
        self._pose_views = {
            sid: (d.site_xpos[sid], d.site_xmat[sid].reshape(3, 3)) for sid in self._site.values()
        }
        self.arm_dof = np.array(
            [self.mj_model.joint(n).dofadr[0] for n in ARM_JOINT_NAMES], dtype=int
        )
        self.torque_limits = np.asarray(self.spec.torque_limits, dtype=float)
        lo = np.full(7, -np.inf)
        hi = np.full(7, np.inf)
        for i, name in enumerate(ARM_JOINT_NAMES):
            j = self.mj_model.joint(name)
            if j.limited[0]:
                lo[i], hi[i] = j.range
        #: arm joint position limits, rad, shape (7,) each (inf for continuous joints)
        self.q_lower, self.q_upper = lo, hi
        self._q_key: bytes | None = None  # q of the kinematics now in mj_data (see _load)

    # -- state -------------------------------------------------------------------------------
    def _frame_id(self, frame: str) -> int:
        try:
            return self._site[frame]
        except KeyError:
            raise ParameterError("frame", frame, f"one of {list(self.frames)}") from None

    def _load(self, q) -> float:
        """Put q into the model's data and run kinematics; returns the base yaw.

        The data are kept for the last q loaded: the same q again (bit for bit) reuses them,
        so a tick that asks several frames or the Jacobian at one q runs the kinematics once.
        Call :meth:`invalidate` after changing ``mj_model`` or ``mj_data`` by hand.
        """
        q = _checked_q(q)
        key = q.tobytes()
        if key == self._q_key:
            return float(q[2])
        self._qpos[:] = q
        m, d = self.mj_model, self.mj_data
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        self._q_key = key
        return float(q[2])

    def invalidate(self) -> None:
        """Forget the cached kinematics (the next call recomputes them)."""
        self._q_key = None

    # -- kinematics --------------------------------------------------------------------------
    def fk(self, q, frame: str = "tool") -> tuple[np.ndarray, np.ndarray]:
        """Pose of ``frame`` in the world: position (3,) in m and rotation matrix (3, 3)."""
        sid = self._frame_id(frame)
        self._load(q)
        pos, rot = self._pose_views[sid]
        return pos.copy(), rot.copy()

    def position_xy(self, q, frame: str = "tool") -> tuple[float, float]:
        """World ``(x, y)`` of ``frame`` (m): :meth:`fk`'s position without the copies."""
        sid = self._frame_id(frame)
        self._load(q)
        x, y, _ = self._pose_views[sid][0].tolist()
        return x, y

    def jacobian_q(self, q, frame: str = "tool") -> np.ndarray:
        """Jacobian w.r.t. q_dot = [x_dot, y_dot, theta_dot, q_m_dot], shape (6, 10), world frame,
        linear rows (m/s) first, angular rows (rad/s) last."""
        sid = self._frame_id(frame)
        self._load(q)
        mujoco.mj_jacSite(self.mj_model, self.mj_data, self._jacp, self._jacr, sid)
        return self._jac.copy()

    def jacobian(self, q, frame: str = "tool") -> np.ndarray:
        """WMM Jacobian J(q) = [J_b G(q_p), J_m] of eq 1, shape (6, 11), world frame.

        Columns: the four wheel rates (rad/s), then the seven arm joint rates (rad/s).
        """
        sid = self._site.get(frame)
        if sid is None:
            sid = self._frame_id(frame)
        yaw = self._load(q)
        mujoco.mj_jacSite(self.mj_model, self.mj_data, self._jacp, self._jacr, sid)
        # G(yaw) = R(yaw) F fills the top-left block of M. With F's rows r/4 [1, 1, 1, 1] and
        # r/4 [-1, 1, 1, -1], R F's first two rows are [a, b, b, a] and [-b, a, a, -b].
        c, s = math.cos(yaw), math.sin(yaw)
        a = self._r4 * (c + s)
        b = self._r4 * (c - s)
        buf = self._M_bytes
        _PACK4(buf, 0, a, b, b, a)
        _PACK4(buf, self._row1_offset, -b, a, a, -b)
        # a new array each call: the caller owns the result
        return self._jac @ self._M

    def arm_jacobian(self, q, frame: str = "tool") -> np.ndarray:
        """J_m, shape (6, 7): the arm's part of the Jacobian, world frame."""
        return self.jacobian_q(q, frame)[:, 3:]

    def q_dot(self, q, v) -> np.ndarray:
        """Generalised velocity q_dot (10,) from the input v = [v_p, v_m] (11,)."""
        self._check_q(q)
        v = finite_array("v", v, (N_V,))
        return np.concatenate((self.base.G(float(q[2])) @ v[:4], v[4:]))

    # -- statics -----------------------------------------------------------------------------
    def gravity_torques(self, q, payload_mass: float = 0.0) -> np.ndarray:
        """Arm joint torques (7,) in Nm that hold the arm (and a payload at ``payload``) still.

        Includes the sensor, adapter and end-effector masses of the model.
        """
        self._load(q)
        m, d = self.mj_model, self.mj_data
        bid = m.body("payload").id
        old = m.body_mass[bid]
        if payload_mass:
            m.body_mass[bid] = payload_mass
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        mujoco.mj_comPos(m, d)  # cinert depends on the body masses
        out = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 0, out)
        m.body_mass[bid] = old
        mujoco.mj_comPos(m, d)
        return out[self.arm_dof].copy()

    def external_wrench_torques(self, q, force, frame: str = "tool", torque=None) -> np.ndarray:
        """Arm joint torques (7,) that balance a force (3,) [and torque (3,)] applied at ``frame``
        in the world frame: tau = -J_m^T w (the static torque the joints must supply)."""
        f = finite_array("force", force, (3,))
        t = np.zeros(3) if torque is None else finite_array("torque", torque, (3,))
        return -(self.arm_jacobian(q, frame).T @ np.concatenate((f, t)))

    def _check_q(self, q) -> np.ndarray:
        return finite_array("q", q, (N_Q,))


_PACK4 = struct.Struct("4d").pack_into


def _checked_q(q) -> np.ndarray:
    """q as a float array of shape (10,); anything else raises finite_array's ParameterError."""
    try:
        arr = np.asarray(q, dtype=float)
        # q.dot(q) is NaN/inf iff q has a non-finite entry (or is absurdly large): one cheap
        # check (ndarray.dot is several times cheaper than the @ operator on a 10-vector)
        if arr.shape == (N_Q,) and math.isfinite(arr.dot(arr)):
            return arr
    except (TypeError, ValueError):
        pass
    return finite_array("q", q, (N_Q,))
