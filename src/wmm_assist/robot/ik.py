"""Position-and-orientation inverse kinematics of the arm (damped least squares), for presets.

Not a real-time controller: it finds arm configurations (e.g. the walker pose) from a target
tool pose with the base held still.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import ParameterError
from ..core.validation import finite_array
from .model import WmmModel


def rotation_error(R: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of R_ref R^T (world frame): the angular error from R to R_ref, rad."""
    E = R_ref @ R.T
    c = np.clip((np.trace(E) - 1.0) / 2.0, -1.0, 1.0)
    angle = float(np.arccos(c))
    axis = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    s = np.sin(angle)
    if angle < 1e-9:
        return 0.5 * axis
    if np.pi - angle < 1e-6:
        # near pi: axis from the symmetric part
        w = np.sqrt(np.maximum((np.diag(E) + 1.0) / 2.0, 0.0))
        k = int(np.argmax(w))
        w = w * np.sign(E[k] + E[:, k])
        w[k] = abs(w[k])
        return angle * w / np.linalg.norm(w)
    return angle * axis / (2.0 * s)


def solve_arm_ik(
    model: WmmModel,
    q0,
    target_pos,
    target_rot=None,
    frame: str = "tool",
    *,
    iterations: int = 500,
    tol: float = 1e-9,
    damping: float = 1e-3,
) -> np.ndarray:
    """Arm joint angles that put ``frame`` at ``target_pos`` (and ``target_rot``), base fixed.

    Returns q (10,). Raises ParameterError if the target is not reached to 1e-6 m / 1e-6 rad.
    """
    q = finite_array("q0", q0, (10,)).copy()
    p_ref = finite_array("target_pos", target_pos, (3,))
    R_ref = None if target_rot is None else finite_array("target_rot", target_rot, (3, 3))
    rows = slice(0, 6) if R_ref is not None else slice(0, 3)
    for _ in range(iterations):
        p, R = model.fk(q, frame)
        err = np.concatenate((p_ref - p, rotation_error(R, R_ref) if R_ref is not None else []))
        if np.linalg.norm(err) < tol:
            break
        Jm = model.arm_jacobian(q, frame)[rows]
        dq = Jm.T @ np.linalg.solve(Jm @ Jm.T + damping**2 * np.eye(Jm.shape[0]), err)
        q[3:] += np.clip(dq, -0.2, 0.2)
        q[3:] = np.clip(q[3:], model.q_lower + 1e-3, model.q_upper - 1e-3)
    p, R = model.fk(q, frame)
    res = np.linalg.norm(p_ref - p)
    if R_ref is not None:
        res = max(res, np.linalg.norm(rotation_error(R, R_ref)))
    if res > 1e-6:
        raise ParameterError("target_pos", target_pos, f"a reachable pose (residual {res:.2e})")
    return q
