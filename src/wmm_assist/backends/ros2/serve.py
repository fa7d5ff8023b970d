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

Stamps: ``epoch + sim time``, with ``epoch`` the wall time (``time.time``) at the start minus the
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

from ...core.types import Command
from ...core.validation import in_range, positive
from ...runtime.watchdog import CommandWatchdog, WatchdogConfig
from ...sim.people.person import PointState
from ..sim.robot import SimRobot
from . import convert
from .config import QosConfig, Ros2Config
from .messages import Float64MultiArray, JointState, Odometry, Twist, WrenchStamped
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
    """

    real_time_factor: float = 1.0
    publish_hz: float | None = None
    command_period_s: float = 0.002
    duration_s: float | None = None
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)

    def __post_init__(self):
        in_range("real_time_factor", self.real_time_factor, 0.0, 100.0, low_open=True)
        if self.publish_hz is not None:
            in_range("publish_hz", self.publish_hz, 0.0, 1000.0, low_open=True)
        in_range("command_period_s", self.command_period_s, 0.0, 0.1, low_open=True)
        if self.duration_s is not None:
            positive("duration_s", self.duration_s)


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
    #: the stamps' epoch: a stamp is ``epoch + simulated time`` (s, wall clock)
    epoch: float = 0.0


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
    the end). ``on_chunk(robot, stats)`` runs after every physics chunk (for tests and logs).
    """
    config = config or Ros2Config()
    serve = serve or ServeConfig()
    if q0 is not None:
        robot.reset(q0)
    should_stop = _stop_predicate(stop)
    own = node is None
    node = node or Node(config.domain_id, config_xml)
    tp, qos, frames = config.topics, config.qos, config.frames
    # the sensors are published reliably, as the drivers do: a reliable writer matches reliable
    # and best-effort subscribers alike (the history depth is the configured one)
    w_js = node.writer(tp.joint_states, JointState, _reliable(qos.joint_states))
    w_odom = node.writer(tp.odometry, Odometry, _reliable(qos.odometry))
    w_ft = node.writer(tp.wrench, WrenchStamped, _reliable(qos.wrench))
    r_twist = node.reader(tp.base_command, Twist, qos.base_command)
    r_rates = node.reader(tp.arm_command, Float64MultiArray, qos.arm_command)
    names = config.arm_joint_names
    kin = robot.base
    h = float(robot.model.opt.timestep)
    n_chunk = max(1, round(serve.command_period_s / h))
    publish_hz = serve.publish_hz or robot.sensor.config.rate_hz
    chunks_per_publish = max(1, round(1.0 / (publish_hz * h * n_chunk)))
    rtf = serve.real_time_factor
    stats = ServeStats()
    stats.published = {"joint_states": 0, "odometry": 0, "wrench": 0}
    stats.received = {"base_command": 0, "arm_command": 0}
    stats.dropped = {"base_command": 0, "arm_command": 0}
    dogs = {
        "base_command": CommandWatchdog(serve.watchdog),
        "arm_command": CommandWatchdog(serve.watchdog),
    }
    wheels, arm = np.zeros(4), np.zeros(7)
    last_ft_stamp = [None]

    sim0 = robot.t
    epoch = wall() - sim0
    stats.epoch = epoch
    wall0 = clock()
    for dog in dogs.values():
        dog.reset(wall0)

    def publish() -> None:
        s = robot.read()
        t = epoch + s.t
        w_js.publish(convert.joint_state(t, names, s.q[3:], s.q_dot[3:], s.arm_torque))
        yaw = float(s.q[2])
        body = kin.world_to_body(yaw, s.q_dot[:3])
        w_odom.publish(convert.odometry(t, s.q[:3], body, frames.odom, frames.base))
        stats.published["joint_states"] += 1
        stats.published["odometry"] += 1
        if s.wrench is not None and s.wrench.stamp != last_ft_stamp[0]:
            last_ft_stamp[0] = s.wrench.stamp
            w_ft.publish(
                convert.wrench_stamped(epoch + s.wrench.stamp, s.wrench.wrench, frames.wrench)
            )
            stats.published["wrench"] += 1

    try:
        publish()
        while not should_stop():
            if serve.duration_s is not None and robot.t - sim0 >= serve.duration_s - 0.5 * h:
                break
            now = clock()
            for msg in r_twist.poll():
                v = convert.twist_of(msg)
                if v is None:
                    stats.dropped["base_command"] += 1
                    continue
                wheels = kin.wheel_rates(v)
                stats.received["base_command"] += 1
                dogs["base_command"].feed(now)
            for msg in r_rates.poll():
                v = convert.rates_of(msg, 7)
                if v is None:
                    stats.dropped["arm_command"] += 1
                    continue
                arm = v
                stats.received["arm_command"] += 1
                dogs["arm_command"].feed(now)
            base_off = dogs["base_command"].expired(now)
            arm_off = dogs["arm_command"].expired(now)
            stats.watchdog_trips["base_command"] = dogs["base_command"].trips
            stats.watchdog_trips["arm_command"] = dogs["arm_command"].trips
            robot.send(
                Command(
                    np.zeros(4) if base_off else wheels,
                    np.zeros(7) if arm_off else arm,
                    emergency=base_off and serve.watchdog.emergency,
                )
            )
            robot.clear_forces()
            t_sim = robot.t
            for hook in contacts:
                hook(robot, t_sim, h * n_chunk)
            robot.advance(h, n_chunk)
            stats.chunks += 1
            if stats.chunks % chunks_per_publish == 0:
                publish()
            if on_chunk is not None:
                on_chunk(robot, stats)
            target = wall0 + (robot.t - sim0) / rtf
            lag = clock() - target
            if lag < 0.0:
                time.sleep(-lag)
            elif lag > stats.max_lag_s:
                stats.max_lag_s = lag
    finally:
        robot.send(Command.stop())
        stats.sim_time = robot.t - sim0
        stats.wall_time = clock() - wall0
        for name, dog in dogs.items():
            stats.watchdog_trips[name] = dog.trips
            stats.events.extend((t, f"{name}:{e}", d) for t, e, d in dog.events)
        if own:
            node.close()
    return stats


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
