"""SimRobot's emergency deceleration: ``Command(emergency=True)`` raises the wheel-acceleration
limit only while the command slows the wheels down."""

import numpy as np
import pytest

from wmm_assist.backends.sim.robot import SimRobot
from wmm_assist.core.errors import ParameterError
from wmm_assist.core.types import Command
from wmm_assist.robot import presets
from wmm_assist.safety.limits import EMERGENCY_DECEL
from wmm_assist.sim.scene import Scene, SceneConfig


@pytest.fixture(scope="module")
def robot():
    return SimRobot(Scene(SceneConfig(end_effector="walker")))


def spin_up(robot, rate=8.0):
    robot.reset(presets.q_full(presets.WALKER_ARM_Q))
    h = robot.model.opt.timestep
    for _ in range(200):  # a command every 10 ms, as a controller sends them (watchdog fed)
        robot.send(Command(wheel_rates=np.full(4, rate)))
        robot.advance(h, 10)
    np.testing.assert_allclose(robot.read().wheel_rates, rate)
    return h


def decel_per_tick(robot, h, emergency, target=0.0):
    robot.send(Command(wheel_rates=np.full(4, target), emergency=emergency))
    w0 = robot.read().wheel_rates.copy()
    robot.advance(h, 10)
    return float(np.max(np.abs(robot.read().wheel_rates - w0))) / (10 * h)


def test_emergency_limit_value(robot):
    r = robot.scene.config.spec.base.wheel_radius
    assert Command().emergency is False
    assert robot.emergency_accel_limit == pytest.approx(EMERGENCY_DECEL / r)
    assert robot.emergency_accel_limit > robot.wheel_accel_limit


def test_normal_stop_uses_the_comfort_limit(robot):
    h = spin_up(robot)
    assert decel_per_tick(robot, h, False) == pytest.approx(robot.wheel_accel_limit, rel=1e-9)


def test_emergency_stop_uses_the_emergency_limit(robot):
    h = spin_up(robot)
    a = decel_per_tick(robot, h, True)
    assert a == pytest.approx(robot.emergency_accel_limit, rel=1e-9)
    # and it reaches exactly zero in ceil(w / (a h_tick)) ticks, never overshooting
    n = int(np.ceil(8.0 / (a * 10 * h) - 1e-9))
    for _ in range(n - 1):
        robot.advance(h, 10)
        assert np.all(robot.read().wheel_rates >= 0.0)
    np.testing.assert_array_equal(robot.read().wheel_rates, np.zeros(4))


def test_emergency_flag_does_not_speed_up_faster(robot):
    h = spin_up(robot, rate=2.0)
    a = decel_per_tick(robot, h, True, target=10.0)  # asks to go faster: normal limit
    assert a == pytest.approx(robot.wheel_accel_limit, rel=1e-9)


def test_emergency_decel_validated():
    scene = Scene(SceneConfig(end_effector="walker"))
    with pytest.raises(ParameterError, match="emergency_decel"):
        SimRobot(scene, emergency_decel=0.0)
    low = SimRobot(scene, emergency_decel=0.1)  # never below the normal limit
    assert low.emergency_accel_limit == low.wheel_accel_limit
