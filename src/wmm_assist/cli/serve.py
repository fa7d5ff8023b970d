"""``wmm-assist sim serve``: the MuJoCo simulator served as a ROS 2 robot, with its people.

The served robot speaks the topics of :mod:`wmm_assist.backends.ros2` (see docs/hardware.md)
and ``/clock``, steps in real time (or, with ``--lockstep``, one 10 ms tick per command of a
controller in simulated time) and obeys the command watchdog (50 ms). Scenarios (built in
:mod:`.serve_scenes`):

- ``walker`` (default): the walker lab of the walker experiments
  (:class:`~wmm_assist.experiments.walker_lab.WalkerLab`: walker scene, arm pose
  ``WALKER_ARM_Q``, base at the origin heading +x) with the walker experiment's simulated user
  (:class:`~wmm_assist.sim.people.walker_user.WalkerUser`, ``DmpConfig().user`` unless the config
  says otherwise). The user grips the handles at simulated time ``grip_at_s`` (default 8 s) and
  walks from then on as the in-process experiment's user walks from t = 0 (people at 100 Hz,
  force split over both handles), so that a controller has time to tare the F/T sensor hands
  off before;
- ``comanip``: the co-manipulation experiment's reproduction scene (the object of
  ``scenario.mass`` kg, default 1, the co-carrier at its far end); the object rests on a support
  until the robot first moves (at or after ``grip_at_s``, default 0), then the co-carrier takes
  it and starts the plan;
- ``idle``: the walker robot and nobody.

Config file (TOML/YAML; every table optional): ``[ros2]`` (:class:`Ros2Config`), ``[serve]``
(:class:`~wmm_assist.backends.ros2.serve.ServeConfig`), ``[scenario]`` (:class:`ServeScenario`,
with ``[scenario.user]`` the walker user's parameters).

``--out DIR`` writes the served side's streaming log ``DIR/served.parquet`` (one row per
physics chunk of 2 ms, or per lock-step tick; simulated time ``t``; see :data:`SERVED_COLUMNS`)
and ``DIR/serve.json``.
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
from ..core.validation import finite_array, in_range, nonnegative
from ..sim.people.walker_user import WalkerUserParams
from .app import sim_app

SCENARIOS = ("walker", "comanip", "idle")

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

    name : 'walker', 'comanip' or 'idle'
    seed : int
        Sensor noise and the people's randomisation (``seed + 1000`` for the person, as the
        simulation runner does), >= 0.
    grip_at_s : float or None
        Simulated time (s, >= 0) at which the walker user grips the handles (default 8), or
        from which the co-carrier takes the object once the robot moves (default 0).
    mass : float or None
        comanip: the object's mass, (0, 10] kg (default: the comanip experiment's first, 1 kg;
        the weight share is the experiment's for the nearest of its masses).
    user : WalkerUserParams
        The walker user (default: the walker-dmp experiment's).
    sensor_bias : 6 floats
        The simulated F/T sensor's bias (sensor frame, N and Nm; a tare must remove it).
    """

    name: str = "walker"
    seed: int = 0
    grip_at_s: float | None = None
    user: WalkerUserParams = field(default_factory=_default_user)
    sensor_bias: tuple[float, float, float, float, float, float] = (0.0,) * 6
    mass: float | None = None

    def __post_init__(self):
        if self.name not in SCENARIOS:
            raise ParameterError("name", self.name, f"one of {list(SCENARIOS)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")
        if self.grip_at_s is not None:
            nonnegative("grip_at_s", self.grip_at_s)
        finite_array("sensor_bias", self.sensor_bias, (6,))
        if self.mass is not None:
            in_range("mass", self.mass, 0.0, 10.0, low_open=True)

    @property
    def grip_time(self) -> float:
        """``grip_at_s`` or the scenario's default (walker 8 s, else 0 s)."""
        if self.grip_at_s is not None:
            return float(self.grip_at_s)
        return 8.0 if self.name == "walker" else 0.0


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
    from ..runtime.log import StreamingLog
    from .serve_scenes import build

    robot, hook = build(scenario)
    log = None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        log = StreamingLog(
            out / "served.parquet",
            SERVED_COLUMNS,
            metadata={"source": "sim serve", "scenario": scenario.name, "seed": scenario.seed,
                      "grip_at_s": scenario.grip_time, "domain_id": ros2.domain_id,
                      "lockstep": serve.lockstep},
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
                "lockstep": serve.lockstep,
                "lockstep_timeouts": stats.lockstep_timeouts,
                "max_wait_s": stats.max_wait_s,
            }
            if scenario.name == "comanip" and hook is not None:
                t_h = hook.started_at
                summary["handover_s"] = None if t_h != t_h else t_h  # NaN: never handed over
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
        str | None,
        typer.Option(
            "--scenario", help="walker (the walker user), comanip (the co-carrier) or idle."
        ),
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Scenario seed.")] = None,
    grip_at: Annotated[
        float | None,
        typer.Option(
            "--grip-at",
            help="Simulated s at which the user grips (walker; default 8) or from which the "
            "co-carrier takes the object (comanip; default 0).",
        ),
    ] = None,
    lockstep: Annotated[
        bool | None,
        typer.Option(
            "--lockstep/--free-running",
            help="Advance one 10 ms tick per command of a controller with --use-sim-time, "
            "publishing /clock (default: the config's serve.lockstep, else free running).",
        ),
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
    if lockstep is not None:
        serve = replace(serve, lockstep=lockstep)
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
        + (", lock step on /clock" if serve.lockstep else "")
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
