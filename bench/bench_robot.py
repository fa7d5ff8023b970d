"""Robot kinematics benchmarks: ``jacobian`` (J(q) at one q) and ``pinv_ik`` (eq 6 at one q).

Peers: Pinocchio (frame Jacobian on the project's URDF) and a plain numpy weighted pseudoinverse.
"""

from __future__ import annotations

import numpy as np

from harness import Case
from wmm_assist.robot import WeightedPinv, WmmModel


def cases() -> list[Case]:
    model = WmmModel(None, "attachment")
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, 10)
    qs = [q + 1e-3 * rng.normal(size=10) for _ in range(64)]  # defeat the same-q cache
    it = iter(range(10**12))

    def jac():
        return model.jacobian(qs[next(it) & 63])

    out = [Case("jacobian", jac, peer=_pin_peer_name(), peer_fn=_pin_jacobian(q))]
    J = model.jacobian(q)
    P = WeightedPinv(np.eye(11))
    x = rng.normal(size=6)
    vn = rng.normal(size=11)
    W = np.eye(11)

    def numpy_pinv_ik():
        Jp = W @ J.T @ np.linalg.inv(J @ W @ J.T)
        N = np.eye(11) - Jp @ J
        return Jp @ x + N @ vn

    out.append(
        Case("pinv_ik", lambda: P.solve(J, x, vn), peer="numpy inv (W J^T (J W J^T)^-1)",
             peer_fn=numpy_pinv_ik)
    )  # fmt: skip
    return out


def _pin_peer_name() -> str:
    return "pinocchio computeFrameJacobian"


def _pin_jacobian(q):
    try:
        import pinocchio as pin
    except ImportError:
        return None
    from wmm_assist.robot.urdf import robot_urdf

    pm = pin.buildModelFromXML(robot_urdf(None, "attachment"))
    pd = pm.createData()
    qp = pin.neutral(pm)
    for j in range(1, pm.njoints):
        jm = pm.joints[j]
        if jm.nq == 2:
            qp[jm.idx_q], qp[jm.idx_q + 1] = np.cos(q[j - 1]), np.sin(q[j - 1])
        else:
            qp[jm.idx_q] = q[j - 1]
    fid = pm.getFrameId("tool")

    def fn():
        return pin.computeFrameJacobian(pm, pd, qp, fid, pin.LOCAL_WORLD_ALIGNED)

    return fn
