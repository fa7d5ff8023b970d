"""The runtime tick: a bad command or a controller's exception gives a zero command and an
event, never a crash; good commands pass untouched; the simulator runs the same tick."""

import math

import numpy as np
import pytest

from test_runtime_fakes import FakeRobot, make_state
from wmm_assist.core.errors import ParameterError
from wmm_assist.core.types import Command
from wmm_assist.runtime.tick import FAULT_CODES, Tick, check_command


class Returns:
    def __init__(self, out):
        self.out = out

    def step(self, dt, state):
        return self.out() if callable(self.out) else self.out


class Raises:
    def step(self, dt, state):
        raise RuntimeError(f"boom at {state.t:.2f}")


def assert_zero(cmd, emergency=True):
    assert isinstance(cmd, Command)
    np.testing.assert_array_equal(cmd.wheel_rates, np.zeros(4))
    np.testing.assert_array_equal(cmd.arm_rates, np.zeros(7))
    assert cmd.emergency is emergency


GOOD = Command(np.arange(4.0), np.arange(7.0) / 10)

BAD = [
    ("nan_wheel", Command(np.array([0.0, np.nan, 0.0, 0.0]), np.zeros(7)), "nonfinite_command"),
    ("inf_arm", Command(np.zeros(4), np.array([0, 0, 0, np.inf, 0, 0, 0.0])), "nonfinite_command"),
    ("short_wheels", Command(np.zeros(3), np.zeros(7)), "bad_command_shape"),
    ("2d_arm", Command(np.zeros(4), np.zeros((7, 1))), "bad_command_shape"),
    ("text", Command(np.zeros(4), "fast"), "bad_command_shape"),
    ("array", np.zeros(11), "bad_command_type"),
    ("none", None, "bad_command_type"),
]


def test_good_command_is_sent_unchanged():
    robot = FakeRobot()
    tick = Tick(robot, Returns(GOOD), 0.01)
    out = tick.step(make_state(1.0))
    assert out is GOOD and robot.sent == [GOOD]
    assert tick.events == [] and tick.fault_counts == {} and tick.fault is None


@pytest.mark.parametrize("name,cmd,code", BAD, ids=[b[0] for b in BAD])
def test_bad_command_gives_zero_and_event(name, cmd, code):
    robot = FakeRobot()
    tick = Tick(robot, Returns(cmd), 0.01)
    out = tick.step(make_state(2.5))
    assert_zero(out)
    assert len(robot.sent) == 1 and robot.sent[0] is out
    assert tick.events[0][:2] == (2.5, f"runtime:{code}")
    assert tick.fault_counts == {code: 1}
    assert code in FAULT_CODES


def test_exception_gives_zero_event_with_message_and_no_crash():
    robot = FakeRobot()
    tick = Tick(robot, Raises(), 0.01, emergency_on_fault=False)
    for t in (0.0, 0.01, 0.02):
        assert_zero(tick.step(make_state(t)), emergency=False)
    assert len(robot.sent) == 3
    # one event for the episode, every faulty tick counted
    assert tick.events == [(0.0, "runtime:controller_exception", "RuntimeError: boom at 0.00")]
    assert tick.fault_counts == {"controller_exception": 3}


def test_episodes_and_recovery_are_recorded():
    seq = iter([GOOD, BAD[0][1], BAD[0][1], BAD[2][1], GOOD, GOOD])
    robot = FakeRobot()
    tick = Tick(robot, Returns(lambda: next(seq)), 0.01)
    sent = [tick.step(make_state(k * 0.01)) for k in range(6)]
    assert sent[0] is GOOD and sent[4] is GOOD and sent[5] is GOOD
    for s in sent[1:4]:
        assert_zero(s)
    names = [(round(t, 3), n) for t, n, _ in tick.events]
    assert names == [
        (0.01, "runtime:nonfinite_command"),
        (0.03, "runtime:bad_command_shape"),
        (0.04, "runtime:command_ok"),
    ]
    assert tick.events[-1][2] == "after 3 faulty ticks"
    assert tick.fault_counts == {"nonfinite_command": 2, "bad_command_shape": 1}


def test_list_rates_are_checked_exactly():
    cmd = Command([0.0, 1.0, 2.0, 3.0], [0.0] * 7)  # lists, not arrays: the slow path
    robot = FakeRobot()
    assert Tick(robot, Returns(cmd), 0.01).step(make_state(0.0)) is cmd
    # huge but finite values overflow the fast sum and still pass the exact check
    big = Command(np.full(4, 1e308), np.full(7, 1e308))
    assert check_command(big) == (None, "")
    assert Tick(robot, Returns(big), 0.01).step(make_state(0.0)) is big


class RefusingRobot(FakeRobot):
    """Refuses non-zero commands as a driver might (ParameterError), takes zero ones."""

    def send(self, command):
        if np.any(np.asarray(command.wheel_rates) != 0.0):
            raise ParameterError("command.wheel_rates", command.wheel_rates, "zero")
        super().send(command)


class FailingReadRobot(FakeRobot):
    def read(self):
        raise OSError("sensor bus down")


def test_send_and_read_errors_give_zero_and_event():
    robot = RefusingRobot()
    tick = Tick(robot, Returns(GOOD), 0.01)
    assert_zero(tick.step(make_state(0.5)))
    assert [e[1] for e in tick.events] == ["runtime:send_error"]
    assert_zero(robot.sent[-1])
    robot = FailingReadRobot(clock=lambda: 3.0)
    tick = Tick(robot, Returns(GOOD), 0.01)
    state, cmd = tick.run_once()
    assert state is None
    assert_zero(cmd)
    assert (
        tick.events[0][:2] == (3.0, "runtime:read_error") and "sensor bus down" in tick.events[0][2]
    )


def test_dt_is_validated_and_given_to_the_controller():
    with pytest.raises(ParameterError, match="dt"):
        Tick(FakeRobot(), Returns(GOOD), 0.0)
    seen = []

    class Spy:
        def step(self, dt, state):
            seen.append(dt)
            return GOOD

    Tick(FakeRobot(), Spy(), 0.004).step(make_state(0.0))
    assert seen == [0.004]


def test_simulation_runs_the_tick_zero_commands_on_nan():
    from wmm_assist.backends.sim.robot import SimRobot
    from wmm_assist.backends.sim.runner import Simulation
    from wmm_assist.robot import presets
    from wmm_assist.sim.scene import Scene, SceneConfig

    class NanAfter:
        """Drives forward, then emits NaN from 0.5 s on."""

        def step(self, dt, state):
            w = np.full(4, 3.0) if state.t < 0.5 - 1e-9 else np.full(4, math.nan)
            return Command(w, np.zeros(7))

    robot = SimRobot(Scene(SceneConfig(end_effector="walker")))
    rec = Simulation(robot).run(NanAfter(), 1.0, presets.q_full(presets.WALKER_ARM_Q))
    wheel = rec["wheel_FL"]
    t = rec["t"]
    assert np.all(wheel[t < 0.5 - 1e-9] == 3.0)  # logged with the command that led to it
    assert np.all(wheel[t > 0.51] == 0.0)
    assert [e[1] for e in rec.events] == ["runtime:nonfinite_command"]
    assert rec.events[0][0] == pytest.approx(0.5)
    assert np.isfinite(rec["base_x"]).all()
