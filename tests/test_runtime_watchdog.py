"""The command watchdog: no new command for more than the timeout -> a flagged zero command, on
a fake robot (fake clock) and on the simulator's robot (simulated time, within one physics step
of the deadline); a controller at the simulator's rates never trips it."""

import numpy as np
import pytest

from test_runtime_fakes import FakeClock
from wmm_assist.backends.sim.robot import SimRobot
from wmm_assist.backends.sim.runner import Rates, Simulation
from wmm_assist.core.errors import ParameterError
from wmm_assist.core.types import Command
from wmm_assist.robot import presets
from wmm_assist.runtime.watchdog import DEFAULT_WATCHDOG, CommandWatchdog, WatchdogConfig
from wmm_assist.sim.scene import Scene, SceneConfig


class WatchedFakeRobot:
    """A robot that holds the newest command unless its watchdog expired (robot-side clock)."""

    def __init__(self, clock, config=DEFAULT_WATCHDOG):
        self.clock = clock
        self.watchdog = CommandWatchdog(config)
        self.watchdog.reset(clock())
        self.held = Command()

    def send(self, cmd):
        self.watchdog.feed(self.clock())
        self.held = cmd

    def executing(self) -> Command:
        if self.watchdog.expired(self.clock()):
            self.held = self.watchdog.stop_command()
        return self.held


def test_config_validated():
    with pytest.raises(ParameterError, match="timeout_s"):
        WatchdogConfig(timeout_s=0.0)
    with pytest.raises(ParameterError, match="timeout_s"):
        WatchdogConfig(timeout_s=float("nan"))


def test_fake_robot_stops_after_timeout_and_resumes():
    clock = FakeClock(10.0)
    robot = WatchedFakeRobot(clock)
    go = Command(np.full(4, 2.0), np.full(7, 0.1))
    robot.send(go)
    clock.now += 0.05  # exactly the timeout: not yet
    assert robot.executing() is go and not robot.watchdog.tripped
    clock.now += 1e-6
    stop = robot.executing()
    assert robot.watchdog.tripped and robot.watchdog.trips == 1
    np.testing.assert_array_equal(stop.wheel_rates, np.zeros(4))
    np.testing.assert_array_equal(stop.arm_rates, np.zeros(7))
    assert stop.emergency
    t_trip, name, detail = robot.watchdog.events[0]
    assert name == "watchdog:timeout" and t_trip == pytest.approx(10.050001)
    assert "0.0500" in detail
    clock.now += 1.0  # stays stopped, one trip only
    again = robot.executing()
    assert robot.watchdog.trips == 1 and again.emergency
    np.testing.assert_array_equal(again.wheel_rates, np.zeros(4))
    robot.send(go)
    assert robot.executing() is go and not robot.watchdog.tripped
    assert [e[1] for e in robot.watchdog.events] == ["watchdog:timeout", "watchdog:resumed"]


def test_regular_commands_never_trip():
    clock = FakeClock(0.0)
    robot = WatchedFakeRobot(clock, WatchdogConfig(timeout_s=0.02))
    for _ in range(1000):
        robot.send(Command(np.ones(4), np.zeros(7)))
        clock.now += 0.019
        robot.executing()
    assert robot.watchdog.trips == 0


@pytest.fixture(scope="module")
def robot():
    return SimRobot(Scene(SceneConfig(end_effector="walker")))


@pytest.mark.parametrize("chunk", [1, 10, 100])
def test_sim_robot_stops_within_timeout_plus_one_step(robot, chunk):
    robot.reset(presets.q_full(presets.WALKER_ARM_Q))
    h = robot.model.opt.timestep
    arm = np.zeros(7)
    arm[0] = 0.2
    for _ in range(100):  # 1 s at 100 Hz: wheels up to speed, joint 1 turning
        robot.send(Command(np.full(4, 5.0), arm))
        t_last = robot.t  # the time of the newest command
        robot.advance(h, 10)
    assert not robot.watchdog.tripped
    trip_seen_at = None
    while robot.t < t_last + 0.5:
        robot.advance(h, chunk)
        if trip_seen_at is None and robot.watchdog.tripped:
            trip_seen_at = robot.t
    t_trip, name, _ = robot.watchdog.events[0]
    assert name == "watchdog:timeout"
    timeout = robot.watchdog.timeout_s
    assert t_last + timeout - 1e-9 <= t_trip <= t_last + timeout + h + 1e-9
    # and from there the base brakes at its emergency rate down to rest, the arm holds still
    s = robot.read()
    np.testing.assert_array_equal(s.wheel_rates, np.zeros(4))  # 5 rad/s / 39 rad/s^2 < 0.5 s
    q1 = s.q[3]
    for _ in range(50):
        robot.advance(h, 10)
    assert abs(robot.read().q[3] - q1) < 1e-2  # turning on, it would move 0.1 rad in 0.5 s


def test_sim_robot_brakes_at_emergency_rate_after_trip(robot):
    robot.reset(presets.q_full(presets.WALKER_ARM_Q))
    h = robot.model.opt.timestep
    for _ in range(200):
        robot.send(Command(np.full(4, 8.0), np.zeros(7)))
        robot.advance(h, 10)
    n = int(round(robot.watchdog.timeout_s / h)) - 10  # the last command came 10 steps ago
    robot.advance(h, n)  # exactly the timeout: still driving
    np.testing.assert_allclose(robot.read().wheel_rates, 8.0)
    robot.advance(h, 1)  # the step past the deadline trips ...
    assert robot.watchdog.tripped
    w0 = robot.read().wheel_rates.copy()
    robot.advance(h, 1)  # ... and the next one brakes at the emergency limit
    dw = w0 - robot.read().wheel_rates
    np.testing.assert_allclose(dw, robot.emergency_accel_limit * h, rtol=1e-9)


def test_sim_robot_watchdog_can_be_turned_off():
    robot = SimRobot(Scene(SceneConfig(end_effector="walker")), watchdog=None)
    robot.reset(presets.q_full(presets.WALKER_ARM_Q))
    robot.send(Command(np.full(4, 2.0), np.zeros(7)))
    h = robot.model.opt.timestep
    for _ in range(100):
        robot.advance(h, 10)
    np.testing.assert_allclose(robot.read().wheel_rates, 2.0)


class Hold:
    def __init__(self, cmd):
        self.cmd = cmd

    def step(self, dt, state):
        return self.cmd


@pytest.mark.parametrize("hz", [100.0, 25.0])
def test_simulation_never_trips_the_watchdog(robot, hz):
    cmd = Command(np.full(4, 2.0), np.zeros(7))
    rec = Simulation(robot, rates=Rates(control_hz=hz)).run(
        Hold(cmd), 1.0, presets.q_full(presets.WALKER_ARM_Q)
    )
    assert robot.watchdog.trips == 0 and rec.events == []
    assert rec["wheel_FL"][-1] == 2.0


def test_a_controller_slower_than_the_watchdog_is_refused(robot):
    # a 10 Hz controller would be stopped by a 50 ms watchdog every tick on the real robot
    with pytest.raises(ParameterError, match="control_hz.*20 Hz"):
        Simulation(robot, rates=Rates(control_hz=10.0))
