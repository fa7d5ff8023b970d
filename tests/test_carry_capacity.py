"""The check before a carry: can the arm hold the object alone (robot/holding.py,
skills/comanip/capacity.py; docs/safety.md)?"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from test_tasks_comanip import plan_recording
from wmm_assist.core.constants import GRAVITY
from wmm_assist.core.errors import ParameterError
from wmm_assist.core.types import RobotState, WrenchSample
from wmm_assist.robot import presets
from wmm_assist.robot.capability import payload_torques
from wmm_assist.robot.holding import holdable_mass, object_torques
from wmm_assist.robot.model import WmmModel
from wmm_assist.safety.comanip import TorqueSaturationParams
from wmm_assist.sim.scene import ObjectConfig, Scene, SceneConfig
from wmm_assist.skills.comanip import (
    ComanipController,
    ControlParams,
    LearnParams,
    learn_from_recordings,
)
from wmm_assist.skills.comanip.capacity import CarryCapacityParams
from wmm_assist.skills.comanip.params import ComanipSafetyParams

LIMITS = np.asarray(TorqueSaturationParams().limits)
Q0 = presets.q_full(presets.COMANIP_ARM_Q)


@pytest.fixture(scope="module")
def model():
    return WmmModel(end_effector="attachment")


def _near_start(offsets) -> np.ndarray:
    q = Q0.copy()
    q[3:] += np.asarray(offsets)
    return q


postures = st.lists(st.floats(-0.3, 0.3), min_size=7, max_size=7).map(_near_start)


@settings(max_examples=8, deadline=None)
@given(q=postures, mass=st.floats(0.2, 8.0), length=st.floats(0.3, 2.0))
def test_hold_torques_equal_the_simulators_model_with_the_bar(model, q, mass, length):
    """Independent check: the simulator's scene with the bar fastened to the tool (its own
    bodies, MuJoCo's bias forces) needs exactly the arm's torques plus J_c^T m g."""
    scene = Scene(SceneConfig(end_effector="attachment",
                              carried_object=ObjectConfig(mass=mass, length=length)))  # fmt: skip
    scene.data.qpos[:10] = q
    mujoco.mj_forward(scene.model, scene.data)
    need = model.gravity_torques(q) + object_torques(model, q, mass, (0.0, 0.0, length / 2))
    np.testing.assert_allclose(need, scene.data.qfrc_bias[scene.arm_dof], rtol=1e-6, atol=1e-6)


def test_a_point_at_the_payload_body_is_the_payload_torque(model):
    tau = object_torques(model, Q0, 2.0, (0.0, 0.0, 0.05))  # the payload body: 5 cm past the tool
    np.testing.assert_allclose(tau, payload_torques(model, Q0, 2.0), atol=1e-9)
    np.testing.assert_allclose(object_torques(model, Q0, 0.0, (0, 0, 0.5)), 0.0)


@settings(max_examples=25, deadline=None)
@given(q=postures, length=st.floats(0.0, 2.0), fraction=st.floats(0.5, 1.0))
def test_holdable_mass_is_where_the_first_joint_reaches_its_limit(model, q, length, fraction):
    lim = fraction * LIMITS
    com = (0.0, 0.0, length / 2)
    m = holdable_mass(model, q, lim, com)
    arm = model.gravity_torques(q)
    if m == 0.0:  # the arm alone is already beyond a limit
        assert np.any(np.abs(arm) > lim)
        return
    assert math.isfinite(m)
    need = arm + object_torques(model, q, m, com)
    assert np.all(np.abs(need) <= lim + 1e-9)
    assert np.isclose(np.max(np.abs(need) / lim), 1.0)  # one joint exactly at its limit
    more = arm + object_torques(model, q, m * 1.01 + 1e-6, com)
    assert np.any(np.abs(more) > lim)


def test_the_simulated_lab_holds_one_kg_of_the_bar_not_three(model):
    """The paper's 1 m bar at the co-manipulation start pose: 1 kg can be held alone (and the
    simulated arm does, test_safety_grip_loss), 3 and 5 kg cannot (and it does not)."""
    lim = CarryCapacityParams().torque_fraction * LIMITS
    m = holdable_mass(model, Q0, lim, (0.0, 0.0, 0.5))
    assert 1.0 < m < 3.0
    assert holdable_mass(model, Q0, 0.1 * LIMITS, (0, 0, 0.5)) == 0.0  # arm alone too heavy
    with pytest.raises(ParameterError, match="limits"):
        holdable_mass(model, Q0, -LIMITS, (0, 0, 0))
    with pytest.raises(ParameterError, match="com_tool"):
        holdable_mass(model, Q0, LIMITS, (0, 0, math.nan))


def test_params_validated():
    for kw, name in [({"policy": "maybe"}, "policy"), ({"torque_fraction": 0.0}, "torque_fraction"),
                     ({"object_com": (0, 0, 5.0)}, "object_com"),
                     ({"object_com": (0, 0)}, "object_com")]:  # fmt: skip
        with pytest.raises(ParameterError, match=name):
            CarryCapacityParams(**kw)
    with pytest.raises(ParameterError, match="capacity"):
        ComanipSafetyParams(capacity="refuse")


# -- in the controller ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def recordings():
    return [plan_recording(s)[0] for s in range(3)]


def _skill(recordings, mass):
    load = (0.0, 0.0, -0.5 * mass * GRAVITY) if math.isfinite(mass) else None
    return learn_from_recordings(recordings, LearnParams(mass=mass, static_load=load))


def _state(model, t: float) -> RobotState:
    """The start pose at rest, the robot end's share of a 2 kg object on the sensor."""
    pos, rot = model.fk(Q0, "tool")
    _, srot = model.fk(Q0, "ft_sensor")
    w = np.array([0.0, 0.0, -0.5 * 9.81 * 2, 0.0, 0.0, 0.0])
    return RobotState(t, Q0.copy(), np.zeros(10), np.zeros(4), np.zeros(7),
                      WrenchSample(t, np.concatenate((srot.T @ w[:3], srot.T @ w[3:]))), w,
                      srot, pos, rot, np.zeros(6))  # fmt: skip


def _first_tick(model, skill, policy):
    cap = CarryCapacityParams(object_com=(0.0, 0.0, 0.5), policy=policy)
    ctl = ComanipController(model, ControlParams(safety=ComanipSafetyParams(capacity=cap)),
                            skill=skill)  # fmt: skip
    cmd = ctl.step(0.01, _state(model, 0.0))
    events = [e for e in ctl.events if e[1] in ("safety:capacity", "comanip:capacity")]
    return ctl, cmd, events


@pytest.mark.parametrize("mass", [3.0, 5.0])
def test_refuse_keeps_a_carry_the_arm_could_not_hold_from_starting(model, recordings, mass):
    ctl, cmd, events = _first_tick(model, _skill(recordings, mass), "refuse")
    assert ctl.mode == "stop" and ctl.fault == "capacity"
    assert len(events) == 1 and f"object {mass:.2f} kg" in events[0][2]
    assert 1.0 < ctl.carry_capacity.holdable_ < 3.0
    for k in range(1, 20):  # nothing moves, tick after tick
        assert not (cmd.wheel_rates.any() or cmd.arm_rates.any())
        cmd = ctl.step(0.01, _state(model, 0.01 * k))
    assert ctl.mode == "stop"


def test_warn_logs_and_carries_on_a_holdable_object_is_silent(model, recordings):
    ctl, _, events = _first_tick(model, _skill(recordings, 5.0), "warn")
    assert ctl.mode == "lift" and not ctl.fault and len(events) == 1
    ctl, _, events = _first_tick(model, _skill(recordings, 1.0), "refuse")
    assert ctl.mode == "lift" and not events
    ctl, _, events = _first_tick(model, _skill(recordings, 5.0), "off")
    assert ctl.mode == "lift" and not events


def test_an_unknown_mass_is_logged_not_refused(model, recordings):
    ctl, _, events = _first_tick(model, _skill(recordings, math.nan), "refuse")
    assert ctl.mode == "lift" and len(events) == 1 and "unknown" in events[0][2]
