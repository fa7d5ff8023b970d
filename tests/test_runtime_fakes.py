"""Fakes shared by the runtime tests: a clock whose time moves only when told, and a robot."""

from __future__ import annotations

import numpy as np

from wmm_assist.core.types import Command, RobotState


class FakeClock:
    """``clock()`` returns the fake time; ``sleep(dt)`` moves it forward by ``dt``."""

    def __init__(self, t0: float = 100.0):
        self.now = t0
        self.sleeps: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, dt: float) -> None:
        assert dt >= 0.0
        self.sleeps.append(dt)
        self.now += dt


def make_state(t: float) -> RobotState:
    return RobotState(
        t,
        np.zeros(10),
        np.zeros(10),
        np.zeros(4),
        np.zeros(7),
        None,
        None,
        np.eye(3),
        np.zeros(3),
        np.eye(3),
        np.zeros(6),
    )


class FakeRobot:
    """Remembers every command sent and the time of every read; its time is ``clock()``."""

    def __init__(self, clock=lambda: 0.0):
        self.clock = clock
        self.sent: list[Command] = []
        self.reads: list[float] = []

    @property
    def t(self) -> float:
        return self.clock()

    def read(self) -> RobotState:
        t = self.clock()
        self.reads.append(t)
        return make_state(t)

    def send(self, command: Command) -> None:
        self.sent.append(command)


class Const:
    """A controller sending one command; optional per-tick costs move a fake clock."""

    def __init__(self, cmd: Command | None = None, clock: FakeClock | None = None, costs=None):
        self.cmd = cmd or Command(np.full(4, 1.0), np.full(7, 0.1))
        self.clock = clock
        self.costs = costs or (lambda k: 0.0)
        self.k = 0

    def step(self, dt, state):
        if self.clock is not None:
            self.clock.now += self.costs(self.k)
        self.k += 1
        return self.cmd

    def signals(self):
        return {"k": float(self.k)}
