"""Mass, gravity torques and presets against independent computations (Pinocchio on our URDF)."""

import numpy as np
import pinocchio as pin
import pytest

from wmm_assist.robot import WmmModel, presets
from wmm_assist.robot.ik import solve_arm_ik
from wmm_assist.robot.spec import GEN3_LINKS, arm_mass
from wmm_assist.robot.urdf import robot_urdf

MODEL = WmmModel(None, "walker")


def to_pin_q(pm, q):
    qp = pin.neutral(pm)
    for j in range(1, pm.njoints):
        jm = pm.joints[j]
        if jm.nq == 2:
            qp[jm.idx_q], qp[jm.idx_q + 1] = np.cos(q[j - 1]), np.sin(q[j - 1])
        else:
            qp[jm.idx_q] = q[j - 1]
    return qp


def test_arm_mass_matches_reference_total():
    # kinova_gen3_7dof.md §2: total incl. base_link, K-V12v = 8.189 kg
    assert arm_mass() == pytest.approx(8.189, abs=6e-4)  # reference rounds to 1 g
    m = MODEL.mj_model
    total = sum(m.body(n).mass[0] for n in ["gen3_base_link", *GEN3_LINKS])
    assert total == pytest.approx(arm_mass(), rel=1e-12)


@pytest.mark.parametrize("ee", ["walker", "attachment"])
def test_gravity_torques_agree_with_pinocchio(ee):
    model = WmmModel(None, ee)
    pm = pin.buildModelFromXML(robot_urdf(None, ee))
    pd = pm.createData()
    rng = np.random.default_rng(2)
    for q in [np.zeros(10), presets.q_full(presets.WALKER_ARM_Q), *rng.uniform(-2, 2, (5, 10))]:
        g = pin.computeGeneralizedGravity(pm, pd, to_pin_q(pm, q))
        np.testing.assert_allclose(model.gravity_torques(q), g[3:], atol=1e-4)
        pin.framesForwardKinematics(pm, pd, to_pin_q(pm, q))
        p = pd.oMf[pm.getFrameId("tool")].translation
        np.testing.assert_allclose(model.fk(q)[0], p, atol=1e-9)


def test_gravity_torque_of_horizontal_arm_by_hand():
    # joint 2 at +pi/2 lays the arm horizontal: tau_2 = g * sum(m_i * horizontal lever arm)
    q = np.zeros(10)
    q[4] = np.pi / 2
    tau = MODEL.gravity_torques(q)
    m, d = MODEL.mj_model, MODEL.mj_data
    MODEL.fk(q)  # load q
    axis_pos = d.xanchor[m.joint("joint_2").id]
    axis = d.xaxis[m.joint("joint_2").id]
    moment = 0.0
    first = m.body("half_arm_1_link").id
    for b in range(first, m.nbody):
        r = d.xipos[b] - axis_pos
        moment += np.dot(np.cross(r, m.body_mass[b] * np.array([0, 0, -9.81])), axis)
    assert tau[1] == pytest.approx(-moment, rel=1e-9)


def test_payload_adds_weight_torque():
    q = presets.q_full(presets.COMANIP_ARM_Q)
    model = WmmModel(None, "attachment")
    extra = model.gravity_torques(q, 3.0) - model.gravity_torques(q)
    p_payload = model.mj_data.xpos[model.mj_model.body("payload").id].copy()
    Jp = np.zeros((3, model.mj_model.nv))
    import mujoco

    mujoco.mj_jac(
        model.mj_model, model.mj_data, Jp, None, p_payload, model.mj_model.body("payload").id
    )
    np.testing.assert_allclose(extra, -(Jp[:, 3:].T @ [0, 0, -3.0 * 9.81]), atol=1e-2)


@pytest.mark.parametrize(
    "ee,arm_q,pos,rot",
    [
        ("walker", presets.WALKER_ARM_Q, presets.WALKER_TOOL_POS, presets.WALKER_TOOL_ROT),
        ("attachment", presets.COMANIP_ARM_Q, presets.COMANIP_TOOL_POS, presets.COMANIP_TOOL_ROT),
    ],
)
def test_presets_reach_their_targets(ee, arm_q, pos, rot):
    model = WmmModel(None, ee)
    p, R = model.fk(presets.q_full(arm_q))
    np.testing.assert_allclose(p, pos, atol=1e-6)
    np.testing.assert_allclose(R, rot, atol=1e-6)
    q = solve_arm_ik(model, presets.q_full(arm_q), pos, np.array(rot))
    assert np.all(q[3:] >= model.q_lower) and np.all(q[3:] <= model.q_upper)
