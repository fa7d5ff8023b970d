"""The simulation loop: a controller at its own rate over the physics, the people in between,
and a log of every signal.

Rates (defaults): physics 1 kHz (the scene's step), people 100 Hz (their forces are held between
their steps), controller 100 Hz. The F/T sensor has its own rate and latency
(:mod:`wmm_assist.sim.sensor`). The log has one row per controller tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..errors import ParameterError
from ..io.recording import Recording, RecordingBuilder
from ..validation import positive
from .person import PointState
from .robot_iface import Command, RobotState, SimRobot


class Controller(Protocol):
    """Anything with ``step(dt, state) -> Command``; ``signals()`` (optional) adds log columns."""

    def step(self, dt: float, state: RobotState) -> Command: ...


@dataclass
class Contact:
    """A person holding the robot (or the object): ``person.step`` gets the state of
    ``state_site`` and its force is split equally over ``force_sites``."""

    name: str
    person: Any
    state_site: str
    force_sites: Sequence[str] = ()

    def sites(self) -> Sequence[str]:
        return self.force_sites or (self.state_site,)


@dataclass(frozen=True)
class Rates:
    control_hz: float = 100.0
    people_hz: float = 100.0

    def __post_init__(self):
        positive("control_hz", self.control_hz)
        positive("people_hz", self.people_hz)


class Simulation:
    """Runs a controller against the simulated robot and people; returns a :class:`Recording`."""

    def __init__(self, robot: SimRobot, contacts: Sequence[Contact] = (), rates: Rates = Rates()):
        self.robot = robot
        self.contacts = list(contacts)
        self.rates = rates
        h = robot.model.opt.timestep
        self.physics_per_people = max(1, round(1.0 / (rates.people_hz * h)))
        self.people_per_control = max(
            1, round(1.0 / (rates.control_hz * h * self.physics_per_people))
        )
        self.dt_people = self.physics_per_people * h
        self.dt_control = self.people_per_control * self.dt_people

    def run(
        self,
        controller: Controller,
        duration: float,
        q0,
        *,
        seed: int = 0,
        schedule: Sequence[tuple[float, Callable[[], None]]] = (),
        progress: Callable[[float], None] | None = None,
        stop_when: Callable[[RobotState], bool] | None = None,
        metadata: dict | None = None,
    ) -> Recording:
        """Simulate ``duration`` s from ``q0`` (10,). ``schedule`` holds (time, action) pairs run
        once when the time is reached (e.g. hanging a payload); ``progress`` gets the fraction
        done; ``stop_when`` ends the run early."""
        positive("duration", duration)
        robot = self.robot
        robot.reset(q0, seed=seed)
        for i, c in enumerate(self.contacts):
            c.person.reset(seed + 1000 * (i + 1))
        if hasattr(controller, "reset"):
            controller.reset()
        pending = sorted(schedule, key=lambda e: e[0])
        builder: RecordingBuilder | None = None
        forces = {c.name: np.zeros(3) for c in self.contacts}
        plogs: dict[str, dict] = {c.name: {} for c in self.contacts}
        events: list[tuple[float, str, str]] = []
        n_ticks = int(round(duration / self.dt_control))
        state = robot.read()
        for tick in range(n_ticks):
            t = robot.t
            while pending and pending[0][0] <= t + 1e-9:
                pending.pop(0)[1]()
            cmd = controller.step(self.dt_control, state)
            robot.send(cmd)
            for _ in range(self.people_per_control):
                robot.clear_forces()
                tp = robot.t
                for c in self.contacts:
                    pos, vel = robot.point_state(c.state_site)
                    out = c.person.step(tp, self.dt_people, PointState(pos, vel))
                    f = np.asarray(out.force, dtype=float)
                    forces[c.name] = f
                    plogs[c.name] = out.log
                    for ev in out.log.get("events", ()) or ():
                        events.append((tp, f"{c.name}:{ev}", ""))
                    sites = c.sites()
                    for s in sites:
                        robot.apply_force(s, f / len(sites))
                robot.advance(robot.model.opt.timestep, self.physics_per_people)
            state = robot.read()
            row = self._row(state, cmd, forces, plogs, controller)
            if builder is None:
                builder = RecordingBuilder(list(row), capacity=n_ticks + 1)
                names = list(row)
            elif list(row) != names:  # a person's log changed its keys: keep the first columns
                row = {k: row.get(k, np.nan) for k in names}
            builder.append(list(row.values()))
            if progress is not None and tick % 50 == 0:
                progress(tick / n_ticks)
            if stop_when is not None and stop_when(state):
                break
        if progress is not None:
            progress(1.0)
        events.extend(getattr(controller, "events", ()))
        for t_ev, name, detail in sorted(events, key=lambda e: e[0]):
            builder.add_event(t_ev, name, detail)
        return builder.build(metadata=metadata or {})

    def _row(self, s: RobotState, cmd: Command, forces, plogs, controller) -> dict[str, float]:
        """One log row: the robot's signals (:data:`ROBOT_COLUMNS`), then each person's force and
        numeric log entries (``<name>_<key>``), then the controller's ``signals()``
        (``ctrl_<key>``)."""
        q, qd = s.q, s.q_dot
        c, sn = math.cos(q[2]), math.sin(q[2])
        w = s.wrench_world if s.wrench_world is not None else _NAN6
        values = [s.t, q[0], q[1], q[2]]
        # base velocity in the base frame, as in the recording schema (and a ROS Odometry twist)
        values += [c * qd[0] + sn * qd[1], -sn * qd[0] + c * qd[1], qd[2]]
        values += q[3:].tolist()
        values += s.arm_torque.tolist()
        values += np.asarray(cmd.wheel_rates, dtype=float).tolist()
        values += np.asarray(cmd.arm_rates, dtype=float).tolist()
        values += s.tool_pos.tolist()
        values += s.tool_vel[:3].tolist()
        values += w.tolist()
        row = dict(zip(ROBOT_COLUMNS, values, strict=True))
        for name, f in forces.items():
            row[f"{name}_fx"], row[f"{name}_fy"], row[f"{name}_fz"] = f.tolist()
            for key, val in plogs[name].items():
                if isinstance(val, bool | int | float | np.floating):
                    row[f"{name}_{key}"] = float(val)
        sig = getattr(controller, "signals", None)
        if sig is not None:
            for key, val in sig().items():
                row[f"ctrl_{key}"] = float(val)
        return row


_NAN6 = np.full(6, np.nan)
#: The robot's columns of every log, in order (units: recording schema, docs/recording-schema.md)
ROBOT_COLUMNS = (
    "t", "base_x", "base_y", "base_yaw", "base_vx", "base_vy", "base_wz",
    *(f"joint_{i}" for i in range(1, 8)),
    *(f"tau_{i}" for i in range(1, 8)),
    "wheel_FL", "wheel_FR", "wheel_RL", "wheel_RR",
    *(f"cmd_joint_{i}" for i in range(1, 8)),
    "tool_x", "tool_y", "tool_z", "tool_vx", "tool_vy", "tool_vz",
    "fx", "fy", "fz", "tx", "ty", "tz",
)  # fmt: skip


def check_duration(name: str, value: float, low: float, high: float) -> float:
    v = positive(name, value)
    if not (low <= v <= high):
        raise ParameterError(name, value, f"a duration in [{low}, {high}] s")
    return v
