"""The walker handle's support capacity and the posture that maximises it (robot/support.py)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.robot import presets
from wmm_assist.robot.model import WmmModel
from wmm_assist.robot.spec import ARM_TORQUE_LIMITS
from wmm_assist.robot.support import most_supportive_posture, self_motion, support_capacity
from wmm_assist.sim.people.prior import load_prior
from wmm_assist.sim.scene import Scene, SceneConfig

LIMITS = np.array(ARM_TORQUE_LIMITS)


@pytest.fixture(scope="module")
def model():
    return WmmModel(end_effector="walker")


def _scene_torques(q, load: float) -> np.ndarray:
    """Arm torques (7,) that hold the simulator's walker scene still at ``q`` with ``load`` N
    pressing straight down on the handle-bar centre: MuJoCo's bias forces at rest minus the
    generalised force of the load (mj_applyFT), an independent path to the same quantity."""
    scene = Scene(SceneConfig(end_effector="walker"))
    m, d = scene.model, scene.data
    d.qpos[:10] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    site = m.site("tool").id
    qfrc = np.zeros(m.nv)
    point = d.site_xpos[site].copy()
    mujoco.mj_applyFT(m, d, np.array([0.0, 0.0, -load]), np.zeros(3), point,
                      m.site_bodyid[site], qfrc)  # fmt: skip
    arm = [m.joint(f"joint_{i}").dofadr[0] for i in range(1, 8)]
    return d.qfrc_bias[arm] - qfrc[arm]


@pytest.mark.parametrize("arm_q", [presets.WALKER_ARM_Q, presets.WALKER_ARM_Q_IK])
def test_at_the_capacity_one_joint_reaches_its_limit_in_the_simulator(model, arm_q):
    q = presets.q_full(arm_q)
    cap = support_capacity(model, q, LIMITS)
    ratio = np.abs(_scene_torques(q, cap)) / LIMITS
    assert ratio.max() == pytest.approx(1.0, abs=1e-3)
    below = np.abs(_scene_torques(q, 0.98 * cap))
    assert below.max() < np.max(LIMITS)
    assert np.all(below <= LIMITS)


def test_the_self_motion_keeps_the_handle_pose(model):
    q0 = presets.q_full(presets.WALKER_ARM_Q)
    p0, r0 = model.fk(q0)
    qs = list(self_motion(model, q0, step=0.05, n_steps=40))
    assert len(qs) >= 60  # both ways, no joint limit within 2 rad of joint-space travel
    for q in qs:
        p, r = model.fk(q)
        np.testing.assert_allclose(p, p0, atol=1e-6)
        np.testing.assert_allclose(r, r0, atol=1e-6)
    # the family moves the arm, not just the numbers
    assert max(np.abs(q[3:] - q0[3:]).max() for q in qs) > 0.5


def test_the_walker_preset_is_the_most_supportive_posture_of_its_pose(model):
    old = presets.q_full(presets.WALKER_ARM_Q_IK)
    q, cap = most_supportive_posture(model, old, LIMITS)
    preset = support_capacity(model, presets.q_full(presets.WALKER_ARM_Q), LIMITS)
    assert preset == pytest.approx(cap, abs=0.1)
    assert support_capacity(model, old, LIMITS) == pytest.approx(47.1, abs=0.1)
    assert preset > 73.0
    # a local maximum along the family: every neighbour bears less
    for qn in self_motion(model, presets.q_full(presets.WALKER_ARM_Q), step=0.002, n_steps=5):
        assert support_capacity(model, qn, LIMITS) <= preset + 1e-6


def test_the_preset_bears_the_populations_heaviest_normal_lean(model):
    """The prior's largest support load plus its largest swing, grown by a minute of the largest
    fatigue drift (a study's walks are shorter), is within the preset's capacity (and was not
    within the old posture's)."""
    w = load_prior().walker
    high = {k: dict(getattr(w, k).args)["high"]
            for k in ("support_load", "support_swing_fraction", "fatigue_load_per_min")}  # fmt: skip
    heaviest = (
        high["support_load"] * (1.0 + high["support_swing_fraction"])
        * (1.0 + 1.0 * high["fatigue_load_per_min"])
    )  # fmt: skip
    assert heaviest == pytest.approx(57.7, abs=0.1)  # 40 N (1 + 0.4) (1 + 0.03)
    assert heaviest < support_capacity(model, presets.q_full(presets.WALKER_ARM_Q), LIMITS)
    assert heaviest > support_capacity(model, presets.q_full(presets.WALKER_ARM_Q_IK), LIMITS)


def test_bad_search_settings_name_the_parameter(model):
    q0 = presets.q_full(presets.WALKER_ARM_Q)
    with pytest.raises(ParameterError, match="step"):
        next(self_motion(model, q0, step=0.0))
    with pytest.raises(ParameterError, match="n_steps"):
        next(self_motion(model, q0, n_steps=0))
    with pytest.raises(ParameterError, match="q0"):
        most_supportive_posture(model, np.full(10, np.nan), LIMITS)


def _state(t, q, w, pos, rot):
    from wmm_assist.core.types import RobotState, WrenchSample

    return RobotState(
        t=t, q=q, q_dot=np.zeros(10), wheel_rates=np.zeros(4), arm_torque=np.zeros(7),
        wrench=WrenchSample(t, w), wrench_world=w, sensor_rot=np.eye(3), tool_pos=pos,
        tool_rot=rot, tool_vel=np.zeros(6),
    )  # fmt: skip


@pytest.mark.parametrize(("arm_q", "warned"), [(presets.WALKER_ARM_Q, False),
                                               (presets.WALKER_ARM_Q_IK, True)])  # fmt: skip
def test_the_walker_controller_warns_when_the_users_lean_exceeds_the_support(model, arm_q, warned):
    from wmm_assist.safety.falls import UserProfile
    from wmm_assist.skills.walker import WalkerController

    q = presets.q_full(arm_q)
    pos, rot = model.fk(q)
    w = np.array([5.0, 0.0, -40.0, 0.0, 0.0, 0.0])
    heavy = UserProfile(push_p99=20.0, load_p99=55.0, load_mean=40.0)
    ctrl = WalkerController("vac", profile=heavy)
    ctrl.reset()
    for k in range(3):
        ctrl.step(0.01, _state(0.01 * k, q, w, pos, rot))
    assert ctrl.support_capacity_N == pytest.approx(support_capacity(model, q, LIMITS))
    events = [e for e in ctrl.events if e[1] == "walker:support"]
    assert len(events) == (1 if warned else 0)  # once, at the first good state
    if warned:
        assert "55.0 N" in events[0][2] and "47.1 N" in events[0][2]
    # a light leaner is never warned, whatever the posture
    light = WalkerController("vac", profile=UserProfile(load_p99=15.0, load_mean=10.0))
    light.reset()
    light.step(0.01, _state(0.0, q, w, pos, rot))
    assert not [e for e in light.events if e[1] == "walker:support"]
