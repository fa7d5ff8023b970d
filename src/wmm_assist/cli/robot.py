"""``wmm-assist robot walker|comanip``: a controller against a robot that speaks ROS 2.

The robot is the real WMM or the served simulator (``wmm-assist sim serve``); either way it is a
:class:`~wmm_assist.backends.ros2.robot.Ros2Robot` on the topics of the ``[ros2]`` config. The
run:

1. wait (``--wait`` s) until the arm's JointState, the base's Odometry and an F/T sample arrive;
2. tare the F/T sensor (:func:`wmm_assist.runtime.tare.tare`, ``--tare-s`` s, hands off, the
   robot held still with zero commands; refused with a one-line error when the robot moves or
   somebody touches it), write ``DIR/tare.json``; the bias is removed from every sample after;
3. :func:`~wmm_assist.runtime.realtime.run_realtime` at ``--rate`` Hz for ``--duration`` s (or
   until ``--distance`` m of walking, or Ctrl-C): the streaming log ``DIR/log.parquet`` (while
   running ``DIR/log.arrows``, readable after a crash with
   :func:`~wmm_assist.runtime.log.read_stream`), SIGINT/SIGTERM -> a zero command held 0.5 s,
   the log closed, one line on stderr; ``DIR/runtime.json`` holds the summary (jitter, misses).

Controllers: ``walker`` is :class:`~wmm_assist.skills.walker.WalkerController` in ``dmp`` mode
with the gait model of ``--model`` and the walker-dmp experiment's VAC, DMP and options;
``comanip`` is :class:`~wmm_assist.skills.comanip.ComanipController` reproducing the skill of
``--model`` (the comanip experiment's parameters and targets).

Simulated time (``--use-sim-time`` or ``[ros2] use_sim_time = true``, against ``sim serve
--lockstep``): the robot's time is ``/clock``, the tare reads one sample per clock tick, and the
loop answers every tick once (:func:`run_realtime` with ``next_state``); ``--duration`` is then
simulated seconds (``duration * rate`` ticks) and ``--rate`` must be the served tick rate.

Exit codes: 0 done, 130 SIGINT, 143 SIGTERM, 3 repeated missed deadlines, 6 tare refused,
9 robot not found.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from ..core.errors import ParameterError, WmmAssistError
from .app import app
from .serve import (
    _CONFIG,
    _DOMAIN,
    _LOOPBACK,
    _check_tables,
    load_tables,
    ros2_settings,
    set_loopback,
)

robot_app = typer.Typer(
    help="Run a controller against a ROS 2 robot (the real WMM or `sim serve`).",
    no_args_is_help=True,
)
app.add_typer(robot_app, name="robot")


class RobotUnavailableError(WmmAssistError):
    """No robot answered on the configured topics in time."""

    exit_code = 9


def _controller(task: str, model_path: Path) -> tuple[Any, Any, str]:
    """(controller, WmmModel, end effector) for ``task`` with the model file."""
    from ..robot.model import WmmModel
    from .models import _load_task_model

    model = _load_task_model(task, model_path)
    if task == "walker":
        from ..experiments.walker_dmp.config import DmpConfig
        from ..learning.dmp.gait_model import GaitModel
        from ..skills.walker import WalkerController

        if not isinstance(model, GaitModel):
            raise ParameterError("--model", str(model_path), "a walker gait model")
        cfg = DmpConfig()
        wmm = WmmModel(end_effector="walker")
        ctrl = WalkerController(
            "dmp", vac_params=cfg.vac, model=model, dmp_params=cfg.dmp,
            robot_model=wmm, dmp_options=cfg.options,
        )  # fmt: skip
        return ctrl, wmm, "walker"
    from ..experiments.comanip.config import ComanipConfig
    from ..skills.comanip import ComanipController, ComanipModel, ReproductionParams

    if not isinstance(model, ComanipModel):
        raise ParameterError("--model", str(model_path), "a co-manipulation model")
    wmm = WmmModel(end_effector="attachment")
    # on a robot, the check before the carry refuses an object the arm could not hold alone
    cfg = ComanipConfig(capacity_policy="refuse")
    ctrl = ComanipController(
        wmm, cfg.control(), skill=model, reproduction=ReproductionParams(targets=cfg.targets)
    )
    return ctrl, wmm, "attachment"


def run_robot(
    task: str,
    model_path: Path,
    out: Path,
    *,
    config: Path | None = None,
    duration: float | None = None,
    rate: float = 100.0,
    distance: float | None = None,
    loopback: bool = True,
    domain_id: int | None = None,
    tare_s: float | None = None,
    wait_s: float = 30.0,
    force: bool = False,
    use_sim_time: bool | None = None,
) -> int:
    """The ``robot`` command as a function; returns the exit code (see the module docstring)."""
    from dataclasses import replace

    from ..io.config import from_mapping
    from ..runtime.tare import TareParams

    if task not in ("walker", "comanip"):
        raise ParameterError("task", task, "walker or comanip")
    if not model_path.exists():
        from ..core.errors import ModelFileError

        raise ModelFileError(f"model file {model_path} does not exist")
    data = load_tables(config)
    _check_tables(data, ("ros2", "tare", "serve", "scenario"))  # one file for both sides
    ros2 = ros2_settings(data, domain_id)
    if use_sim_time is not None:
        ros2 = replace(ros2, use_sim_time=bool(use_sim_time))
    tp = from_mapping(TareParams, data.get("tare", {}), "tare")
    if tare_s is not None:
        try:
            tp = replace(tp, duration_s=tare_s)
        except ParameterError as exc:
            raise ParameterError("--tare-s", tare_s, exc.allowed) from exc
    if not 1.0 <= rate <= 5000.0:
        raise ParameterError("--rate", rate, "a rate in [1, 5000] Hz")
    if duration is not None and not duration > 0:
        raise ParameterError("--duration", duration, "a duration > 0 s")
    if distance is not None and not (task == "walker" and distance > 0):
        raise ParameterError("--distance", distance, "a distance > 0 m (walker only)")
    if out.exists() and not out.is_dir():
        from .outputs import OutputExistsError

        raise OutputExistsError(f"--out {out} is an existing file; give a directory")
    if out.exists() and any(out.iterdir()) and not force:
        from .outputs import OutputExistsError

        raise OutputExistsError(
            f"--out {out} exists and is not empty; choose another or pass --force"
        )
    controller, wmm, ee = _controller(task, model_path)
    out.mkdir(parents=True, exist_ok=True)
    set_loopback(loopback)
    from ..backends.ros2.robot import Ros2Robot
    from ..runtime.realtime import run_realtime
    from ..runtime.tare import TaredRobot, tare

    robot = Ros2Robot(ros2, wmm)
    sim_time = robot.use_sim_time
    try:
        ok = robot.wait_until_ready(wait_s)
        if ok:
            deadline = time.monotonic() + wait_s
            while robot.read().wrench is None and time.monotonic() < deadline:
                if not sim_time:
                    time.sleep(0.01)
                elif robot.wait_for_tick(0.1):  # lock step: answer (hold still) until a sample
                    robot.stop()
        if not ok or robot.read().wrench is None:
            tp_ = ros2.topics
            raise RobotUnavailableError(
                f"no robot on ROS 2 domain {ros2.domain_id} after {wait_s:g} s (waiting for "
                f"{tp_.joint_states}, {tp_.odometry} and {tp_.wrench}; matched "
                f"{robot.matched()})"
            )
        _say(f"tare: hands off, the robot still, {tp.duration_s:g} s of F/T samples")
        result = tare(robot, tp, end_effector=ee, wait=robot.wait_for_tick if sim_time else None)
        _write_json(out / "tare.json", result.as_dict())
        _say(result.summary())
        if task == "walker":
            _say_support(wmm, robot.read().q)
        stop_when = None
        if distance is not None:
            d = float(distance)

            def stop_when(state, _c=controller, _d=d):
                return _c.progress(state.q) >= _d

        summary = run_realtime(
            TaredRobot(robot, result), controller, rate, duration, out / "log.parquet",
            stop_when=stop_when, next_state=robot.wait_for_tick if sim_time else None,
            metadata={"task": task, "model": str(model_path), "domain_id": ros2.domain_id,
                      "tare_bias": result.bias.tolist(), "loopback": loopback,
                      "use_sim_time": sim_time},
        )  # fmt: skip
        _write_json(out / "runtime.json", summary.as_dict())
        return summary.exit_code
    finally:
        robot.close(stop=True)


def _say(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _say_support(wmm, q) -> None:
    """One line: the lean (N) the arm bears at its measured posture (robot/support.py)."""
    from ..robot.presets import WALKER_ARM_Q, q_full
    from ..robot.support import support_capacity

    try:
        cap = support_capacity(wmm, q, wmm.torque_limits)
    except ParameterError:
        return  # no valid arm state yet: the controller's own checks stop the robot
    best = support_capacity(wmm, q_full(WALKER_ARM_Q), wmm.torque_limits)
    _say(f"walker: the arm bears {cap:.1f} N of lean on the handle at this posture "
         f"(presets.WALKER_ARM_Q: {best:.1f} N; docs/hardware.md)")  # fmt: skip


def _write_json(path: Path, obj: Any) -> None:
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        return v

    path.write_text(json.dumps(clean(obj), indent=2) + "\n")


_MODEL = Annotated[Path, typer.Option("--model", help="The learned model file (.npz).")]
_OUT = Annotated[Path, typer.Option("--out", help="Output directory (log, tare, summary).")]
_DURATION = Annotated[
    float | None, typer.Option("--duration", help="Seconds to run (default: until Ctrl-C).")
]
_RATE = Annotated[float, typer.Option("--rate", help="Control rate, Hz (1-5000).")]
_TARE = Annotated[
    float | None,
    typer.Option("--tare-s", help="Tare duration, s (default 2, or the tare table of --config)."),
]
_WAIT = Annotated[float, typer.Option("--wait", help="Seconds to wait for the robot's topics.")]
_FORCE = Annotated[bool, typer.Option("--force", help="Write into a non-empty --out.")]
_SIM_TIME = Annotated[
    bool | None,
    typer.Option(
        "--use-sim-time/--wall-clock",
        help="Follow /clock in lock step with `sim serve --lockstep` (default: the config's "
        "ros2.use_sim_time, else the wall clock).",
    ),
]


@robot_app.command("walker")
def robot_walker(
    model: _MODEL,
    out: _OUT,
    config: _CONFIG = None,
    duration: _DURATION = None,
    rate: _RATE = 100.0,
    distance: Annotated[
        float | None, typer.Option("--distance", help="Stop after walking this far, m.")
    ] = None,
    loopback: _LOOPBACK = True,
    domain_id: _DOMAIN = None,
    tare_s: _TARE = None,
    wait: _WAIT = 30.0,
    force: _FORCE = False,
    use_sim_time: _SIM_TIME = None,
) -> None:
    """The smart walker (cooperative DMP on the VAC) with a learned gait model."""
    code = run_robot(
        "walker", model, out, config=config, duration=duration, rate=rate, distance=distance,
        loopback=loopback, domain_id=domain_id, tare_s=tare_s, wait_s=wait, force=force,
        use_sim_time=use_sim_time,
    )  # fmt: skip
    if code:
        raise typer.Exit(code)


@robot_app.command("comanip")
def robot_comanip(
    model: _MODEL,
    out: _OUT,
    config: _CONFIG = None,
    duration: _DURATION = None,
    rate: _RATE = 100.0,
    loopback: _LOOPBACK = True,
    domain_id: _DOMAIN = None,
    tare_s: _TARE = None,
    wait: _WAIT = 30.0,
    force: _FORCE = False,
    use_sim_time: _SIM_TIME = None,
) -> None:
    """Co-manipulation (GMR, springs, admittance, null-space IK) with a learned skill."""
    code = run_robot(
        "comanip", model, out, config=config, duration=duration, rate=rate,
        loopback=loopback, domain_id=domain_id, tare_s=tare_s, wait_s=wait, force=force,
        use_sim_time=use_sim_time,
    )  # fmt: skip
    if code:
        raise typer.Exit(code)
