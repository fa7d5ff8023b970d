"""The simulation loop: a controller at its own rate over the physics, the people in between,
and a log of every signal.

Rates (defaults): physics 1 kHz (the scene's step), people 100 Hz (their forces are held between
their steps), controller 100 Hz. The F/T sensor has its own rate and latency
(:mod:`wmm_assist.sim.sensor`). The log has one row per controller tick.

The controller tick is the runtime's (:class:`wmm_assist.runtime.tick.Tick`, the same code that
:func:`wmm_assist.runtime.run_realtime` runs on hardware): a command that is not finite or of the
wrong shape, or an exception from the controller, sends a zero command and records a
``runtime:<code>`` event instead of ending the run. The robot's command watchdog
(:class:`~wmm_assist.backends.sim.robot.SimRobot`) runs in simulated time, as it would on the
real robot: a controller whose period is not shorter than the watchdog's timeout is refused
(a real WMM would stop it every tick), naming the rate and the allowed range.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.errors import ParameterError
from ...core.types import Command, Controller, RobotState
from ...core.validation import positive
from ...io.recording import Recording, RecordingBuilder
from ...runtime.columns import ROBOT_COLUMNS
from ...runtime.columns import robot_values as _robot_values
from ...runtime.tick import Tick
from ...sim.people.person import PointState
from .robot import SimRobot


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
        wd = getattr(robot, "watchdog", None)
        if wd is not None and self.dt_control >= wd.timeout_s - 1e-9:
            raise ParameterError(
                "control_hz",
                rates.control_hz,
                f"a rate whose period is shorter than the robot's command watchdog timeout "
                f"({wd.timeout_s * 1e3:g} ms): above {1.0 / wd.timeout_s:g} Hz",
            )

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
        ticker = Tick(robot, controller, self.dt_control)
        return self._run(controller, ticker, duration, schedule, progress, stop_when, metadata)

    def _run(
        self, controller, ticker, duration, schedule, progress, stop_when, metadata
    ) -> Recording:
        robot = self.robot
        tick_fn = ticker.step
        pending = sorted(schedule, key=lambda e: e[0])
        builder: RecordingBuilder | None = None
        forces = {c.name: np.zeros(3) for c in self.contacts}
        plogs: dict[str, dict] = {c.name: {} for c in self.contacts}
        events: list[tuple[float, str, str]] = []
        n_ticks = int(round(duration / self.dt_control))
        # the per-step loop's constants, looked up once
        h = robot.model.opt.timestep
        n_physics, dt_people = self.physics_per_people, self.dt_people
        people = [
            (c.name, c.person, c.state_site, tuple(c.sites()), len(c.sites()))
            for c in self.contacts
        ]
        signals = getattr(controller, "signals", None)
        first_sig: list | None = None  # the first row's raw person/controller keys (fast path)
        rows: list[list] = []  # handed to the builder in blocks of _ROW_BLOCK
        state = robot.read()
        for tick in range(n_ticks):
            t = robot.t
            while pending and pending[0][0] <= t + 1e-9:
                pending.pop(0)[1]()
            cmd = tick_fn(state)  # controller step, command check, send (runtime.tick)
            for _ in range(self.people_per_control):
                robot.clear_forces()
                tp = robot.t
                for name, person, state_site, sites, n_sites in people:
                    pos, vel = robot.point_state(state_site)
                    out = person.step(tp, dt_people, PointState(pos, vel))
                    f = np.asarray(out.force, dtype=float)
                    forces[name] = f
                    log = out.log
                    plogs[name] = log
                    for ev in log.get("events", ()) or ():
                        events.append((tp, f"{name}:{ev}", ""))
                    f_site = f if n_sites == 1 else f / n_sites  # x / 1 == x: no division
                    for s in sites:
                        robot.apply_force(s, f_site)
                robot.advance(h, n_physics)
            state = robot.read()
            sig, dyn_values, ctrl = _dynamic_values(forces, plogs, signals)
            if sig == first_sig:  # the first row's columns: the values in order, no dict
                values = _robot_values(state, cmd)
                values += dyn_values
                rows.append(values)
            else:
                row = self._row(state, cmd, forces, plogs, controller, ctrl)
                if builder is None:
                    builder = RecordingBuilder(list(row), capacity=n_ticks + 1)
                    names = list(row)
                    # rows with the same raw keys have these columns, unless two names collide
                    if len(names) == len(ROBOT_COLUMNS) + len(dyn_values) and all(
                        type(k) is str for k in sig if k is not _PERSON and k is not _CTRL
                    ):
                        first_sig = sig
                elif list(row) != names:  # a person's log changed its keys: keep the first columns
                    row = {k: row.get(k, np.nan) for k in names}
                rows.append(list(row.values()))
            if len(rows) >= _ROW_BLOCK:
                builder.extend(np.array(rows, dtype=np.float64))
                rows.clear()
            if progress is not None and tick % 50 == 0:
                progress(tick / n_ticks)
            if stop_when is not None and stop_when(state):
                break
        if rows:
            builder.extend(np.array(rows, dtype=np.float64))
        if progress is not None:
            progress(1.0)
        events.extend(getattr(controller, "events", ()))
        events.extend(ticker.events)
        if getattr(robot, "watchdog", None) is not None:
            events.extend(robot.watchdog.events)
        for t_ev, name, detail in sorted(events, key=lambda e: e[0]):
            builder.add_event(t_ev, name, detail)
        return builder.build(metadata=metadata or {})

    def _row(
        self, s: RobotState, cmd: Command, forces, plogs, controller, ctrl=None
    ) -> dict[str, float]:
        """One log row: the robot's signals (:data:`ROBOT_COLUMNS`), then each person's force and
        numeric log entries (``<name>_<key>``), then the controller's ``signals()``
        (``ctrl_<key>``; ``ctrl``: that dict if already called)."""
        row = dict(zip(ROBOT_COLUMNS, _robot_values(s, cmd), strict=True))
        for name, f in forces.items():
            row[f"{name}_fx"], row[f"{name}_fy"], row[f"{name}_fz"] = f.tolist()
            for key, val in plogs[name].items():
                if isinstance(val, _NUMERIC):
                    row[f"{name}_{key}"] = float(val)
        if ctrl is None:
            sig = getattr(controller, "signals", None)
            ctrl = sig() if sig is not None else {}
        for key, val in ctrl.items():
            row[f"ctrl_{key}"] = float(val)
        return row


_NUMERIC = (bool, int, float, np.floating)
_ROW_BLOCK = 256  # log rows kept as lists before they go into the RecordingBuilder
_PERSON, _CTRL = object(), object()  # markers in the keys of _dynamic_values


def _dynamic_values(forces, plogs, signals) -> tuple[list, list[float], dict | None]:
    """The values of the columns after the robot's (as :meth:`Simulation._row` orders them) and
    their raw keys (each person's name and numeric log keys, then the controller's keys): equal
    keys mean equal columns. Also returns the controller's ``signals()`` (None without)."""
    sig: list = []
    values: list[float] = []
    for name, f in forces.items():
        sig += (_PERSON, name)
        values += f.tolist()
        for key, val in plogs[name].items():
            if isinstance(val, _NUMERIC):
                sig.append(key)
                values.append(float(val))
    ctrl = None
    if signals is not None:
        ctrl = signals()
        sig.append(_CTRL)  # the controller's keys follow
        sig += ctrl
        values += map(float, ctrl.values())
    return sig, values, ctrl


def check_duration(name: str, value: float, low: float, high: float) -> float:
    v = positive(name, value)
    if not (low <= v <= high):
        raise ParameterError(name, value, f"a duration in [{low}, {high}] s")
    return v
