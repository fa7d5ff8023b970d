"""The simulated arm's joint servo and its reference anti-windup (``ServoConfig``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.backends.sim import ServoConfig, SimRobot
from wmm_assist.core.errors import ParameterError
from wmm_assist.core.types import Command
from wmm_assist.experiments.comanip.scenario import COMANIP_SERVO
from wmm_assist.robot import presets
from wmm_assist.sim.scene import Scene, SceneConfig

PERIOD_STEPS = 10  # 10 ms control periods of 1 ms steps


def _hold_under(servo: ServoConfig, push, on: float = 1.0, off: float = 1.5):
    """Zero joint rates (hold the posture) while ``push`` (N, world) acts on the tool for ``on``
    s, then ``off`` s without it; returns the arm's q (n, 7), its torques (n, 7) and q0 (7,)."""
    scene = Scene(SceneConfig(end_effector="attachment"))
    robot = SimRobot(scene, servo=servo)
    q0 = presets.q_full(presets.COMANIP_ARM_Q)
    robot.reset(q0)
    h = float(robot.model.opt.timestep)
    q, tau = [], []
    for k in range(round((on + off) / (h * PERIOD_STEPS))):
        robot.send(Command.stop())
        robot.clear_forces()
        if k * h * PERIOD_STEPS < on:
            robot.apply_force("tool", np.asarray(push, dtype=float))
        robot.advance(h, PERIOD_STEPS)
        s = robot.read()
        q.append(s.q[3:].copy())
        tau.append(s.arm_torque.copy())
    return np.array(q), np.array(tau), q0[3:]


def test_the_anti_windup_never_acts_below_the_torque_limit():
    # a 5 N push is well within every joint's limit: the two servos are the same, bit for bit
    q_off, tau_off, _ = _hold_under(ServoConfig(), [0.0, 0.0, -5.0])
    q_on, tau_on, _ = _hold_under(ServoConfig.velocity(), [0.0, 0.0, -5.0])
    assert np.abs(tau_on).max(axis=0)[1] < 0.9 * 40.0
    np.testing.assert_array_equal(q_on, q_off)
    np.testing.assert_array_equal(tau_on, tau_off)


def test_an_overloaded_joint_does_not_spring_back_with_the_anti_windup():
    # 150 N down on the tool: beyond joints 2, 4 and 6's limits, the arm is pushed down
    push = [0.0, 0.0, -150.0]
    q_off, tau_off, q0 = _hold_under(ServoConfig(), push)
    q_on, tau_on, _ = _hold_under(ServoConfig.velocity(), push)
    for tau in (tau_off, tau_on):
        assert np.abs(tau[:, 1]).max() == pytest.approx(40.0)  # held at the torque limit
    release = round(1.0 / 0.01) - 1
    sag_off = np.abs(q_off[release] - q0).max()
    sag_on = np.abs(q_on[release] - q0).max()
    assert sag_off > 0.3 and sag_on > 0.3  # both gave way to the load
    # the held posture: back to it once the load is gone
    assert np.abs(q_off[-1] - q0).max() < 0.05 * sag_off
    # joint speeds: no wound-up reference, the arm stays about where the load left it
    assert np.abs(q_on[-1] - q0).max() > 0.8 * sag_on


def test_servo_parameters_are_checked():
    assert ServoConfig().reference_margin == math.inf  # off by default: the held posture
    assert ServoConfig.velocity().reference_margin == 0.25
    assert COMANIP_SERVO == ServoConfig.velocity()
    with pytest.raises(ParameterError, match="reference_margin"):
        ServoConfig(reference_margin=-0.1)
    with pytest.raises(ParameterError, match="reference_margin"):
        ServoConfig(reference_margin=math.nan)
    with pytest.raises(ParameterError, match="integral_gain"):
        ServoConfig(integral_gain=-1.0)
    robot = SimRobot(Scene(SceneConfig(end_effector="attachment")))
    with pytest.raises(ParameterError, match="servo"):
        robot.servo = {"reference_margin": 0.25}
