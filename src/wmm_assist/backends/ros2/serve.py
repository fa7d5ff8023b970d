"""The MuJoCo simulator served as a ROS 2 robot over the topics of a :class:`Ros2Config`.

:func:`serve_sim` publishes ``JointState`` and ``Odometry`` at the publish rate (default: the F/T
sensor's rate) and ``WrenchStamped`` for every new F/T sample (stamp = its measurement time),
subscribes ``Twist`` (converted back to wheel rates by the mecanum inverse kinematics) and
``Float64MultiArray`` (the seven arm rates), and steps the physics in (scaled) real time.

Command watchdog (:class:`wmm_assist.runtime.watchdog.CommandWatchdog`, one per command topic,
on the wall clock at which the commands arrive): a topic with no new valid command for
``timeout_s`` (default 50 ms) has its part of the command zeroed (the base with the emergency
deceleration flag as configured) until a new command arrives. Commands are read between physics
chunks of ``command_period_s`` (default 2 ms), so a stop starts at most one chunk after the
timeout.

Lock step (``ServeConfig.lockstep``; ROS 2's simulated time): the simulator publishes the state
and ``/clock`` of tick ``k`` (``rosgraph_msgs/Clock``, stamps = simulated time, ``epoch = 0``),
then waits for a new base command *and* a new arm command (the answer of a controller with
``use_sim_time``), applies them and advances one ``lockstep_period_s`` (one physics call, the
people once, as the in-process :class:`~wmm_assist.backends.sim.Simulation` does at 100 Hz).
The wait is bounded: after ``lockstep_wait_s`` (wall clock) without both commands the simulator
advances anyway, and the watchdog (wall clock, ``watchdog.timeout_s``) has by then zeroed the
command, so a dead controller still stops the robot (at the next tick, in simulated time); a
run's first tick waits up to ``lockstep_start_s`` for the controller to start. While it waits, the tick's state and clock are published again every
``lockstep_republish_s`` (a late subscriber or a lost best-effort sample). Commands carry no
stamp: a command that arrives after its tick was given up answers the next one.

Stamps (free running): ``epoch + sim time``, with ``epoch`` the wall time (``time.time``) at the start minus the
simulated time then; at ``real_time_factor = 1`` they follow the wall clock (a controller on this
or a clock-synchronised machine can use its own clock to judge staleness).

People and other contacts: ``contacts`` hooks ``hook(robot, t, dt)`` run before every physics
chunk, after the previous chunk's external forces were cleared, and apply forces with
:meth:`SimRobot.apply_force`; :func:`people_hook` wraps the simulator's
:class:`~wmm_assist.backends.sim.Contact` people.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ...core.errors import ParameterError
from ...core.types import Command
from ...core.validation import in_range, positive
from ...runtime.watchdog import CommandWatchdog, WatchdogConfig
from ...sim.people.person import PointState
from ..sim.robot import SimRobot
from . import convert
from .config import QosConfig, Ros2Config
from .messages import Clock, Float64MultiArray, JointState, Odometry, Twist, WrenchStamped
from .transport import Node

ContactHook = Callable[[SimRobot, float, float], None]


@dataclass(frozen=True)
class ServeConfig:
    """How the simulator is served.

    real_time_factor : float
        Simulated seconds per wall second, in (0, 100] (1: real time).
    publish_hz : float or None
        JointState/Odometry rate in simulated Hz, (0, 1000] (None: the F/T sensor's rate).
    command_period_s : float
        Simulated time between command reads (rounded to whole physics steps), (0, 0.1] s.
    duration_s : float or None
        Simulated time to serve (None: until ``stop``).
    watchdog : WatchdogConfig
        Command timeout (wall-clock s) and the stop's emergency flag.
    lockstep : bool
        Lock step with the controller (see the module docstring; default False: free running).
    lockstep_period_s : float
        Simulated time per lock-step tick (the controller's period), (0, 0.1] s, rounded to
        whole physics steps.
    lockstep_wait_s : float
        Wall s a lock-step tick waits for its commands before it advances without, (0, 60]
        (long against a controller's tick, so that a late answer is rare: commands carry no
        stamp, and an answer that comes after its tick was given up answers the next tick).
    lockstep_start_s : float
        Wall s the first lock-step tick waits for the controller, (0, 600].
    lockstep_republish_s : float
        Wall s between re-publications of a waiting tick, (0, 1].
    """

    real_time_factor: float = 1.0
    publish_hz: float | None = None
    command_period_s: float = 0.002
    duration_s: float | None = None
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)
    lockstep: bool = False
    lockstep_period_s: float = 0.01
    lockstep_wait_s: float = 1.0
    lockstep_start_s: float = 60.0
    lockstep_republish_s: float = 0.02

    def __post_init__(self):
        in_range("real_time_factor", self.real_time_factor, 0.0, 100.0, low_open=True)
        if self.publish_hz is not None:
            in_range("publish_hz", self.publish_hz, 0.0, 1000.0, low_open=True)
        in_range("command_period_s", self.command_period_s, 0.0, 0.1, low_open=True)
        if self.duration_s is not None:
            positive("duration_s", self.duration_s)
        if not isinstance(self.lockstep, bool):
            raise ParameterError("lockstep", self.lockstep, "true or false")
        in_range("lockstep_period_s", self.lockstep_period_s, 0.0, 0.1, low_open=True)
        in_range("lockstep_wait_s", self.lockstep_wait_s, 0.0, 60.0, low_open=True)
        in_range("lockstep_start_s", self.lockstep_start_s, 0.0, 600.0, low_open=True)
        in_range("lockstep_republish_s", self.lockstep_republish_s, 0.0, 1.0, low_open=True)


@dataclass
class ServeStats:
    """What a :func:`serve_sim` run did: counts per topic, watchdog trips and events, timing."""

    chunks: int = 0
    sim_time: float = 0.0
    wall_time: float = 0.0
    published: dict[str, int] = field(default_factory=dict)
    received: dict[str, int] = field(default_factory=dict)
    dropped: dict[str, int] = field(default_factory=dict)
    watchdog_trips: dict[str, int] = field(default_factory=dict)  # kept current while serving
    events: list[tuple[float, str, str]] = field(default_factory=list)
    #: largest lag of the physics behind the (scaled) wall clock, s
    max_lag_s: float = 0.0
    #: the stamps' epoch: a stamp is ``epoch + simulated time`` (s, wall clock; 0 in lock step)
    epoch: float = 0.0
    #: lock step: ticks advanced without both commands (the wait ran out), and the longest wait
    lockstep_timeouts: int = 0
    max_wait_s: float = 0.0


def people_hook(contacts: Sequence, people_hz: float = 100.0) -> ContactHook:
    """A contact hook stepping the simulator's people (:class:`~wmm_assist.backends.sim.Contact`
    objects: ``person.step(t, dt, PointState)`` at ``people_hz``, force held in between and
    split equally over the contact's force sites). The people are not reset here."""
    period = 1.0 / positive("people_hz", people_hz)
    state = {"next": -math.inf, "forces": [np.zeros(3) for _ in contacts]}

    def hook(robot: SimRobot, t: float, dt: float) -> None:
        if t >= state["next"] - 1e-9:
            for i, c in enumerate(contacts):
                pos, vel = robot.point_state(c.state_site)
                out = c.person.step(t, period, PointState(pos, vel))
                state["forces"][i] = np.asarray(out.force, dtype=float)
            state["next"] = t + period if state["next"] == -math.inf else state["next"] + period
        for c, f in zip(contacts, state["forces"], strict=True):
            sites = c.sites()
            for s in sites:
                robot.apply_force(s, f / len(sites))

    return hook


def serve_sim(
    robot: SimRobot,
    config: Ros2Config | None = None,
    serve: ServeConfig | None = None,
    *,
    q0=None,
    node: Node | None = None,
    config_xml: str | None = None,
    contacts: Sequence[ContactHook] = (),
    stop: threading.Event | Callable[[], bool] | None = None,
    on_chunk: Callable[[SimRobot, ServeStats], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
    wall: Callable[[], float] = time.time,
) -> ServeStats:
    """Serve ``robot`` over ROS 2 until ``serve.duration_s`` (simulated) or ``stop``.

    ``q0`` (10,): reset the robot there first (default: serve it as it is). ``node``: a DDS
    participant to use (default: a new one in ``config.domain_id`` with ``config_xml``, closed at
    the end). ``on_chunk(robot, stats)`` runs after every physics chunk (lock step: every tick;
    for tests and logs).
    """
    config = config or Ros2Config()
    serve = serve or ServeConfig()
    if q0 is not None:
        robot.reset(q0)
    should_stop = _stop_predicate(stop)
    own = node is None
    node = node or Node(config.domain_id, config_xml)
    s = _Served(robot, config, serve, node, clock, wall)
    try:
        if serve.lockstep:
            _run_lockstep(s, contacts, should_stop, on_chunk)
        else:
            _run_free(s, contacts, should_stop, on_chunk)
    finally:
        robot.send(Command.stop())
        stats = s.stats
        stats.sim_time = robot.t - s.sim0
        stats.wall_time = clock() - s.wall0
        for name, dog in s.dogs.items():
            stats.watchdog_trips[name] = dog.trips
            stats.events.extend((t, f"{name}:{e}", d) for t, e, d in dog.events)
        if own:
            node.close()
    return stats


class _Served:
    """The served robot's endpoints, watchdogs, held command and statistics."""

    def __init__(self, robot, config: Ros2Config, serve: ServeConfig, node: Node, clock, wall):
        tp, qos = config.topics, config.qos
        self.robot, self.config, self.serve, self.clock = robot, config, serve, clock
        # the sensors are published reliably, as the drivers do: a reliable writer matches
        # reliable and best-effort subscribers alike (the history depth is the configured one)
        self.w_js = node.writer(tp.joint_states, JointState, _reliable(qos.joint_states))
        self.w_odom = node.writer(tp.odometry, Odometry, _reliable(qos.odometry))
        self.w_ft = node.writer(tp.wrench, WrenchStamped, _reliable(qos.wrench))
        self.w_clock = node.writer(tp.clock, Clock, _reliable(qos.clock))
        self.r_twist = node.reader(tp.base_command, Twist, qos.base_command)
        self.r_rates = node.reader(tp.arm_command, Float64MultiArray, qos.arm_command)
        self.waiter = node.waiter(self.r_twist, self.r_rates)
        self.h = float(robot.model.opt.timestep)
        self.stats = stats = ServeStats()
        stats.published = {"joint_states": 0, "odometry": 0, "wrench": 0, "clock": 0}
        stats.received = {"base_command": 0, "arm_command": 0}
        stats.dropped = {"base_command": 0, "arm_command": 0}
        self.dogs = {
            "base_command": CommandWatchdog(serve.watchdog),
            "arm_command": CommandWatchdog(serve.watchdog),
        }
        self.wheels, self.arm = np.zeros(4), np.zeros(7)
        self.last_ft_stamp = None
        self.sim0 = robot.t
        self.epoch = 0.0 if serve.lockstep else wall() - self.sim0
        stats.epoch = self.epoch
        self.wall0 = clock()
        for dog in self.dogs.values():
            dog.reset(self.wall0)

    def publish(self, resend_wrench: bool = False) -> None:
        """The state (and ``/clock``) now; the F/T sample only when new (or ``resend_wrench``)."""
        robot, frames, stats, epoch = self.robot, self.config.frames, self.stats, self.epoch
        s = robot.read()
        t = epoch + s.t
        if s.wrench is not None and (resend_wrench or s.wrench.stamp != self.last_ft_stamp):
            self.last_ft_stamp = s.wrench.stamp
            self.w_ft.publish(
                convert.wrench_stamped(epoch + s.wrench.stamp, s.wrench.wrench, frames.wrench)
            )
            stats.published["wrench"] += 1
        names = self.config.arm_joint_names
        self.w_js.publish(convert.joint_state(t, names, s.q[3:], s.q_dot[3:], s.arm_torque))
        body = robot.base.world_to_body(float(s.q[2]), s.q_dot[:3])
        self.w_odom.publish(convert.odometry(t, s.q[:3], body, frames.odom, frames.base))
        self.w_clock.publish(convert.clock(t))  # last: a sim-time node waits for it
        for key in ("joint_states", "odometry", "clock"):
            stats.published[key] += 1

    def take_commands(self) -> tuple[int, int]:
        """Read the commands that arrived (the newest valid one is held); (base, arm) counts."""
        now = self.clock()
        stats, dogs = self.stats, self.dogs
        n_base = n_arm = 0
        for msg in self.r_twist.poll():
            v = convert.twist_of(msg)
            if v is None:
                stats.dropped["base_command"] += 1
                continue
            self.wheels = self.robot.base.wheel_rates(v)
            stats.received["base_command"] += 1
            dogs["base_command"].feed(now)
            n_base += 1
        for msg in self.r_rates.poll():
            v = convert.rates_of(msg, 7)
            if v is None:
                stats.dropped["arm_command"] += 1
                continue
            self.arm = v
            stats.received["arm_command"] += 1
            dogs["arm_command"].feed(now)
            n_arm += 1
        return n_base, n_arm

    def send_held(self) -> None:
        """The held command to the robot, with a part zeroed whose watchdog has expired."""
        now = self.clock()
        dogs, stats = self.dogs, self.stats
        base_off = dogs["base_command"].expired(now)
        arm_off = dogs["arm_command"].expired(now)
        stats.watchdog_trips["base_command"] = dogs["base_command"].trips
        stats.watchdog_trips["arm_command"] = dogs["arm_command"].trips
        self.robot.send(
            Command(
                np.zeros(4) if base_off else self.wheels,
                np.zeros(7) if arm_off else self.arm,
                emergency=base_off and self.serve.watchdog.emergency,
            )
        )

    def done(self) -> bool:
        d = self.serve.duration_s
        return d is not None and self.robot.t - self.sim0 >= d - 0.5 * self.h

    def advance(self, contacts, n_steps: int) -> None:
        robot = self.robot
        robot.clear_forces()
        t_sim = robot.t
        for hook in contacts:
            hook(robot, t_sim, self.h * n_steps)
        robot.advance(self.h, n_steps)
        self.stats.chunks += 1


def _run_free(s: _Served, contacts, should_stop, on_chunk) -> None:
    """Physics in chunks of ``command_period_s`` on the (scaled) wall clock."""
    serve, robot, stats = s.serve, s.robot, s.stats
    n_chunk = max(1, round(serve.command_period_s / s.h))
    publish_hz = serve.publish_hz or robot.sensor.config.rate_hz
    chunks_per_publish = max(1, round(1.0 / (publish_hz * s.h * n_chunk)))
    rtf = serve.real_time_factor
    s.publish()
    while not should_stop() and not s.done():
        s.take_commands()
        s.send_held()
        s.advance(contacts, n_chunk)
        if stats.chunks % chunks_per_publish == 0:
            s.publish()
        if on_chunk is not None:
            on_chunk(robot, stats)
        target = s.wall0 + (robot.t - s.sim0) / rtf
        lag = s.clock() - target
        if lag < 0.0:
            time.sleep(-lag)
        elif lag > stats.max_lag_s:
            stats.max_lag_s = lag


def _run_lockstep(s: _Served, contacts, should_stop, on_chunk) -> None:
    """One tick: publish, wait (bounded) for both commands, advance one period."""
    serve, robot, stats, clock = s.serve, s.robot, s.stats, s.clock
    n_period = max(1, round(serve.lockstep_period_s / s.h))
    timeout = serve.lockstep_wait_s
    first = True
    s.publish()
    while not should_stop() and not s.done():
        start = clock()
        limit = start + (serve.lockstep_start_s if first else timeout)
        republish = start + serve.lockstep_republish_s
        got_base = got_arm = False
        while True:
            n_base, n_arm = s.take_commands()
            got_base, got_arm = got_base or n_base > 0, got_arm or n_arm > 0
            now = clock()
            if (got_base and got_arm) or now >= limit or should_stop():
                break
            if now >= republish:
                s.publish(resend_wrench=True)
                republish = now + serve.lockstep_republish_s
            s.waiter.wait(min(limit, republish) - now)
        waited = clock() - start
        if not (got_base and got_arm):
            stats.lockstep_timeouts += 1
        elif waited > stats.max_wait_s and not first:
            stats.max_wait_s = waited
        first = False
        s.send_held()
        s.advance(contacts, n_period)
        s.publish()
        if on_chunk is not None:
            on_chunk(robot, stats)


def _reliable(qos: QosConfig) -> QosConfig:
    return QosConfig("reliable", qos.depth)


def _stop_predicate(stop) -> Callable[[], bool]:
    if stop is None:
        return lambda: False
    if isinstance(stop, threading.Event):
        return stop.is_set
    if callable(stop):
        return stop
    raise TypeError(f"stop must be a threading.Event or a callable, got {stop!r}")
