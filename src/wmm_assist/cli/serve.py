"""``wmm-assist sim serve``: the MuJoCo simulator served as a ROS 2 robot, with its people.

The served robot speaks the topics of :mod:`wmm_assist.backends.ros2` (see docs/hardware.md),
steps in real time and obeys the command watchdog (50 ms). Scenarios:

- ``walker`` (default): the walker lab of the walker experiments
  (:class:`~wmm_assist.experiments.walker_lab.WalkerLab`: walker scene, arm pose
  ``WALKER_ARM_Q``, base at the origin heading +x) with the walker experiment's simulated user
  (:class:`~wmm_assist.sim.people.walker_user.WalkerUser`, ``DmpConfig().user`` unless the config
  says otherwise). The user grips the handles at simulated time ``grip_at_s`` (default 8 s) and
  walks from then on as the in-process experiment's user walks from t = 0 (people at 100 Hz,
  force split over both handles), so that a controller has time to tare the F/T sensor hands
  off before;
- ``idle``: the walker robot and nobody.

Config file (TOML/YAML; every table optional): ``[ros2]`` (:class:`Ros2Config`), ``[serve]``
(:class:`~wmm_assist.backends.ros2.serve.ServeConfig`), ``[scenario]`` (:class:`ServeScenario`,
with ``[scenario.user]`` the walker user's parameters).

``--out DIR`` writes the served side's streaming log ``DIR/served.parquet`` (one row per
physics chunk of 2 ms, simulated time ``t``; see :data:`SERVED_COLUMNS`) and ``DIR/serve.json``.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from ..core.errors import ConfigError, ParameterError
from ..core.validation import finite_array, nonnegative
from ..sim.people.walker_user import WalkerUserParams
from .app import sim_app

SCENARIOS = ("walker", "idle")

#: Columns of the served side's log (simulated time; base velocity in the base frame)
SERVED_COLUMNS = (
    "t", "base_x", "base_y", "base_yaw", "base_vx", "base_vy", "base_wz",
    "wheel_FL", "wheel_FR", "wheel_RL", "wheel_RR",
    "fx", "fy", "fz",
    "user_fx", "user_fy", "user_fz", "user_holding",
    "base_commands", "arm_commands", "wd_base_trips", "wd_arm_trips", "lag_s",
)  # fmt: skip


def _default_user() -> WalkerUserParams:
    from ..experiments.walker_dmp.config import DmpConfig

    return DmpConfig().user


@dataclass(frozen=True)
class ServeScenario:
    """Who is in the served simulator.

    name : 'walker' or 'idle'
    seed : int
        Sensor noise and the user's randomisation (``seed + 1000`` for the user, as the
        simulation runner does), >= 0.
    grip_at_s : float
        Simulated time (s, >= 0) at which the walker user grips the handles.
    user : WalkerUserParams
        The walker user (default: the walker-dmp experiment's).
    sensor_bias : 6 floats
        The simulated F/T sensor's bias (sensor frame, N and Nm; a tare must remove it).
    """

    name: str = "walker"
    seed: int = 0
    grip_at_s: float = 8.0
    user: WalkerUserParams = field(default_factory=_default_user)
    sensor_bias: tuple[float, float, float, float, float, float] = (0.0,) * 6

    def __post_init__(self):
        if self.name not in SCENARIOS:
            raise ParameterError("name", self.name, f"one of {list(SCENARIOS)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")
        nonnegative("grip_at_s", self.grip_at_s)
        finite_array("sensor_bias", self.sensor_bias, (6,))


def set_loopback(loopback: bool) -> None:
    """``--loopback``: point Cyclone DDS at the loopback-only configuration (127.0.0.1, no
    multicast, 127.0.0.1 the only peer) before any participant exists."""
    if loopback:
        from ..backends.ros2.transport import loopback_config

        os.environ["CYCLONEDDS_URI"] = loopback_config()


def load_tables(path: Path | None) -> dict:
    """The config file as a dict (empty without one)."""
    if path is None:
        return {}
    from ..io.config import load_config

    data = load_config(path)
    if not isinstance(data, dict):
        raise ConfigError(str(path), data, "a table of [ros2], [serve], [scenario], ...")
    return data


def ros2_settings(data: dict, domain_id: int | None):
    """The :class:`Ros2Config` of ``data['ros2']`` with ``--domain-id`` applied."""
    from dataclasses import replace

    from ..backends.ros2.config import Ros2Config, ros2_config_from_mapping

    cfg = ros2_config_from_mapping(data["ros2"], "ros2") if "ros2" in data else Ros2Config()
    if domain_id is not None:
        try:
            cfg = replace(cfg, domain_id=domain_id)
        except ParameterError as exc:
            raise ParameterError("--domain-id", domain_id, exc.allowed) from exc
    return cfg


def _check_tables(data: dict, allowed: tuple[str, ...]) -> None:
    for key in data:
        if key not in allowed:
            raise ConfigError(key, data[key], f"one of the tables {', '.join(allowed)}")


class _WalkerHook:
    """The walker user, gripping at ``grip_at`` (people at 100 Hz, force held in between)."""

    def __init__(self, scenario: ServeScenario):
        from ..sim.people.walker_user import WalkerUser

        self.person = WalkerUser(scenario.user)
        self.person.reset(scenario.seed + 1000)
        self.grip_at = float(scenario.grip_at_s)
        self.period = 0.01
        self.next = self.grip_at
        self.force = np.zeros(3)
        self.holding = 0.0

    def __call__(self, robot, t: float, dt: float) -> None:
        from ..sim.people.person import PointState

        if t < self.grip_at - 1e-9:
            return
        if t >= self.next - 1e-9:
            pos, vel = robot.point_state("tool")
            out = self.person.step(t - self.grip_at, self.period, PointState(pos, vel))
            self.force = np.asarray(out.force, dtype=float)
            self.holding = float(bool(out.log.get("holding", True)))
            self.next += self.period
        half = self.force / 2.0
        robot.apply_force("handle_left", half)
        robot.apply_force("handle_right", half)


def serve_scenario(
    scenario: ServeScenario,
    ros2,
    serve,
    out: Path | None = None,
    stop: threading.Event | None = None,
) -> dict:
    """Build the scenario's simulator, serve it until ``serve.duration_s`` or ``stop``; returns
    the run's summary (also written to ``out/serve.json``)."""
    from ..backends.ros2.serve import serve_sim
    from ..backends.sim.robot import SimRobot
    from ..robot import presets
    from ..runtime.log import StreamingLog
    from ..sim.scene import Scene, SceneConfig
    from ..sim.sensor import SensorConfig, SimulatedFTSensor

    scene = Scene(SceneConfig(end_effector="walker"))
    sensor = SimulatedFTSensor(SensorConfig(bias=scenario.sensor_bias), scene.config.spec.sensor)
    robot = SimRobot(scene, sensor)
    robot.reset(presets.q_full(presets.WALKER_ARM_Q), seed=scenario.seed)
    hook = _WalkerHook(scenario) if scenario.name == "walker" else None
    log = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        log = StreamingLog(
            out / "served.parquet",
            SERVED_COLUMNS,
            metadata={"source": "sim serve", "scenario": scenario.name, "seed": scenario.seed,
                      "grip_at_s": scenario.grip_at_s, "domain_id": ros2.domain_id},
        )  # fmt: skip
    zero3 = np.zeros(3)

    def on_chunk(r, stats) -> None:
        if log is None:
            return
        s = r.read()
        yaw = float(s.q[2])
        c, sn = np.cos(yaw), np.sin(yaw)
        vx, vy, wz = s.q_dot[:3].tolist()
        f = s.wrench_world[:3] if s.wrench_world is not None else zero3 * np.nan
        uf = hook.force if hook is not None else zero3
        log.append(
            [s.t, *s.q[:3].tolist(), c * vx + sn * vy, -sn * vx + c * vy, wz,
             *s.wheel_rates.tolist(), *f.tolist(), *uf.tolist(),
             hook.holding if hook is not None else 0.0,
             stats.received["base_command"], stats.received["arm_command"],
             stats.watchdog_trips.get("base_command", 0),
             stats.watchdog_trips.get("arm_command", 0), stats.max_lag_s]
        )  # fmt: skip

    stats = None
    try:
        stats = serve_sim(
            robot, ros2, serve, contacts=[hook] if hook is not None else (), stop=stop,
            on_chunk=on_chunk,
        )  # fmt: skip
    finally:
        summary = {}
        if stats is not None:
            summary = {
                "sim_time_s": stats.sim_time,
                "wall_time_s": stats.wall_time,
                "epoch": stats.epoch,
                "published": stats.published,
                "received": stats.received,
                "dropped": stats.dropped,
                "watchdog_trips": stats.watchdog_trips,
                "max_lag_s": stats.max_lag_s,
            }
        if log is not None:
            log.close(metadata={"serve": summary})
            (out / "serve.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


_CONFIG = Annotated[
    Path | None,
    typer.Option(
        "--config", help="TOML/YAML file with the tables ros2, serve, scenario (and tare)."
    ),
]
_LOOPBACK = Annotated[
    bool,
    typer.Option(
        "--loopback/--no-loopback",
        help="Keep DDS on 127.0.0.1 (sets CYCLONEDDS_URI; --no-loopback: your own CYCLONEDDS_URI).",
    ),
]
_DOMAIN = Annotated[
    int | None, typer.Option("--domain-id", help="ROS_DOMAIN_ID (0-232; default: the config's).")
]


@sim_app.command("serve")
def sim_serve(
    config: _CONFIG = None,
    duration: Annotated[
        float | None,
        typer.Option("--duration", help="Simulated seconds to serve (default: until Ctrl-C)."),
    ] = None,
    scenario: Annotated[
        str | None, typer.Option("--scenario", help="walker (the walker user) or idle.")
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Scenario seed.")] = None,
    grip_at: Annotated[
        float | None,
        typer.Option("--grip-at", help="Simulated s at which the user grips (walker; default 8)."),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", help="Write the served side's log here.")
    ] = None,
    loopback: _LOOPBACK = True,
    domain_id: _DOMAIN = None,
) -> None:
    """Serve the MuJoCo simulator as a ROS 2 robot (the same topics as the real WMM)."""
    from dataclasses import replace

    from ..backends.ros2.serve import ServeConfig
    from ..io.config import from_mapping

    data = load_tables(config)
    _check_tables(data, ("ros2", "serve", "scenario"))
    ros2 = ros2_settings(data, domain_id)
    serve = from_mapping(ServeConfig, data.get("serve", {}), "serve")
    if duration is not None:
        serve = replace(serve, duration_s=_positive("--duration", duration))
    scen = from_mapping(ServeScenario, data.get("scenario", {}), "scenario")
    changes = {"name": scenario, "seed": seed, "grip_at_s": grip_at}
    changes = {k: v for k, v in changes.items() if v is not None}
    if changes:
        try:
            scen = replace(scen, **changes)
        except ParameterError as exc:
            flag = {"name": "--scenario", "seed": "--seed", "grip_at_s": "--grip-at"}
            raise ParameterError(flag.get(exc.name, exc.name), exc.value, exc.allowed) from exc
    if out is not None and out.exists() and any(out.iterdir()):
        from .outputs import OutputExistsError

        raise OutputExistsError(f"--out {out} exists and is not empty; choose another")
    set_loopback(loopback)
    stop = threading.Event()
    got: list[str] = []

    def handler(signum, frame):
        got.append(signal.Signals(signum).name)
        stop.set()

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    print(
        f"serving the simulator ({scen.name}) on ROS 2 domain {ros2.domain_id}"
        + (" over loopback" if loopback else "")
        + (f" for {serve.duration_s:g} s" if serve.duration_s else " until Ctrl-C"),
        file=sys.stderr,
        flush=True,
    )
    try:
        summary = serve_scenario(scen, ros2, serve, out, stop)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    why = got[0] if got else "duration"
    print(
        f"sim serve: {why} after {summary.get('sim_time_s', 0.0):.2f} s simulated, "
        f"{summary.get('received', {}).get('base_command', 0)} base commands received, "
        f"watchdog trips {summary.get('watchdog_trips', {})}"
        + (f"; log {out / 'served.parquet'}" if out is not None else ""),
        file=sys.stderr,
        flush=True,
    )
    if got:
        raise typer.Exit(130 if got[0] == "SIGINT" else 143)


def _positive(name: str, value: float) -> float:
    if not value > 0:
        raise ParameterError(name, value, "a duration > 0 s")
    return float(value)
