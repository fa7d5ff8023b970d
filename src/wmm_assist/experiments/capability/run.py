"""Experiment ``capability`` (paper Sec. 7.3, Figs 12-13): null-space optimisation of the WMM
configuration for vertical force capability, then payloads hung at the tool in the initial and
the optimised configuration.

1. From the co-manipulation start (presets.COMANIP_ARM_Q, "arm reaching forward", Fig 12a) the
   null-space controller of eq 6 with v_N of eq 9 moves the WMM (kinematically, at the control
   rate) while holding the 6-D tool pose, until sigma stops rising.
2. In the MuJoCo scene (attachment end-effector) each configuration is held with zero rate
   commands (the joint servos hold the joints) while 1 kg and then 3 kg hang at the tool (Fig 13).
   The payload is put on over ``payload_ramp`` s (as a hand sets a weight down). A run stops, as
   the paper's did, once the tool has sagged ``stop_sag`` m.

Metrics (:mod:`.metrics`, SI): the Sec. 7.3 weighted joint torque at 1 kg (static model), its
reduction, peak joint torques per payload and configuration (simulator), saturation and whether
the payload was held (no saturation and sag < ``held_sag``).
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np

from ...backends.sim.robot import SimRobot
from ...backends.sim.runner import Rates, Simulation
from ...core.types import Command, RobotState
from ...io.recording import Recording
from ...robot.capability import (
    ForceCapability,
    NullSpaceCapabilityController,
    OptimisationResult,
    optimise_configuration,
    payload_torques,
    weighted_joint_torque,
)
from ...robot.model import WmmModel
from ...robot.presets import q_full
from ...robot.spec import ARM_JOINT_NAMES, RobotSpec
from ...sim.scene import Scene, SceneConfig
from ..base import ExperimentResult, Progress, write_outputs
from .config import NAME, CapabilityConfig
from .headlines import notes as make_notes
from .metrics import analyse_hold, capability_metrics


class ZeroRateHold:
    """Holds the configuration: zero wheel and joint rates (the joint servos hold the joints)."""

    def reset(self) -> None:
        pass

    def step(self, dt: float, state: RobotState) -> Command:
        return Command.stop()


# -- helpers ------------------------------------------------------------------------------------
def chain_points(model: WmmModel, q) -> np.ndarray:
    """World points (13, 3) m along the WMM: base origin, arm mount, arm joints 1-7, flange,
    sensor, tool and the payload point (for the Fig 12 views)."""
    pts = [model.fk(q, "base_frame")[0]]
    d = model.mj_data
    pts.append(d.xpos[model.mj_model.body("gen3_base_link").id].copy())
    for n in ARM_JOINT_NAMES:
        pts.append(d.xanchor[model.mj_model.joint(n).id].copy())
    for f in ("flange", "ft_sensor", "tool"):
        pts.append(model.fk(q, f)[0])
    pts.append(d.xpos[model.mj_model.body("payload").id].copy())
    return np.array(pts)


def _schedule(scene: Scene, config: CapabilityConfig, dt: float):
    events = []
    for mass, on, off in config.payload_windows():
        n = max(1, int(round(config.payload_ramp / dt)))
        for k in range(1, n + 1):
            events.append((on + (k - 1) * dt, _setter(scene, mass * k / n)))
        events.append((off, _setter(scene, 0.0)))
    return events


def _setter(scene: Scene, mass: float):
    return lambda: scene.set_payload(mass)


def _hold_run(config: CapabilityConfig, q0, spec: RobotSpec, label: str) -> Recording:
    scene = Scene(SceneConfig(end_effector="attachment", spec=spec))
    robot = SimRobot(scene)
    sim = Simulation(robot, rates=Rates(control_hz=config.control_hz))
    p0 = None

    def stop(state: RobotState) -> bool:
        nonlocal p0
        if p0 is None:
            p0 = state.tool_pos.copy()
        return bool(np.linalg.norm(state.tool_pos - p0) > config.stop_sag)

    rec = sim.run(
        ZeroRateHold(), config.hold_duration(), q0,
        schedule=_schedule(scene, config, sim.dt_control), stop_when=stop,
        metadata={"experiment": NAME, "configuration": label},
    )  # fmt: skip
    t = rec["t"]
    mass = np.zeros_like(t)
    for m, on, off in config.payload_windows():
        ramp = np.clip((t - on) / max(config.payload_ramp, 1e-9), 0.0, 1.0)
        mass = np.where((t >= on) & (t < off), m * ramp, mass)
    return rec.with_columns({"payload_kg": mass}, units={"payload_kg": "kg"})


def _history_recording(res: OptimisationResult) -> Recording:
    cols = {
        "t": res.t, "sigma1": res.sigma1, "sigma2": res.sigma2, "sigma": res.sigma,
        "weighted_torque": res.weighted_torque, "pos_drift": res.pos_drift,
        "rot_drift": res.rot_drift, "base_x": res.q[:, 0], "base_y": res.q[:, 1],
        "base_yaw": res.q[:, 2],
    }  # fmt: skip
    for i in range(7):
        cols[f"joint_{i + 1}"] = res.q[:, 3 + i]
    units = {"t": "s", "sigma1": "1/m^2", "sigma2": "N^2/rho", "sigma": "-",
             "weighted_torque": "Nm", "pos_drift": "m", "rot_drift": "rad", "base_x": "m",
             "base_y": "m", "base_yaw": "rad"}  # fmt: skip
    units.update({f"joint_{i + 1}": "rad" for i in range(7)})
    meta = {"experiment": NAME, "metric_mass_kg": res.metric_mass, "converged": res.converged,
            "units": units}  # fmt: skip
    return Recording(cols, meta)


def _configurations_recording(model: WmmModel, q_init, q_final, spec: RobotSpec) -> Recording:
    pi, pf = chain_points(model, q_init), chain_points(model, q_final)
    cols = {}
    for name, P in (("initial", pi), ("final", pf)):
        for k, ax in enumerate("xyz"):
            cols[f"{name}_{ax}"] = P[:, k]
    b = spec.base
    meta = {
        "experiment": NAME, "points": "base, arm mount, joint_1..7, flange, ft_sensor, tool, payload",
        "initial_base": [float(x) for x in q_init[:3]], "final_base": [float(x) for x in q_final[:3]],
        "chassis_size": list(b.chassis_size), "chassis_bottom": b.chassis_bottom,
        "units": {k: "m" for k in cols},
    }  # fmt: skip
    return Recording(cols, meta)


# -- the experiment --------------------------------------------------------------------------------
def run(
    config: CapabilityConfig,
    out_dir: Path,
    *,
    quick: bool = False,
    progress: Progress | None = None,
) -> ExperimentResult:
    """Run the experiment; write series, figures and metrics.json to ``out_dir``."""
    cfg = config.quick() if quick else config
    out_dir = Path(out_dir)

    def report(frac: float, msg: str) -> None:
        if progress is not None:
            progress(frac, msg)

    spec = RobotSpec()
    model = WmmModel(spec, "attachment")
    cap = ForceCapability(model, cfg.capability_params())
    ctl = NullSpaceCapabilityController(cap, cfg.nullspace_params())
    q_init = q_full(cfg.arm_q0, cfg.base0)
    report(0.0, "null-space optimisation")
    res = optimise_configuration(
        ctl, q_init, duration=cfg.opt_duration, dt=1.0 / cfg.control_hz, tol=cfg.opt_tol,
        window=cfg.opt_window, metric_mass=cfg.metric_mass,
        progress=lambda f: report(0.5 * f, "null-space optimisation"),
    )  # fmt: skip
    q_final = res.q_final
    limits = model.torque_limits
    holds, analyses = {}, {}
    for i, (label, q0) in enumerate((("initial", q_init), ("final", q_final))):
        report(0.5 + 0.2 * i, f"payload hold, {label} configuration")
        holds[label] = _hold_run(cfg, q0, spec, label)
        analyses[label] = analyse_hold(holds[label], cfg, limits, cfg.w_tau)
    report(0.9, "metrics and figures")

    mm = cfg.metric_mass
    wt_i = weighted_joint_torque(payload_torques(model, q_init, mm), cfg.w_tau)
    wt_f = weighted_joint_torque(payload_torques(model, q_final, mm), cfg.w_tau)
    metrics = capability_metrics(
        mm, wt_i, wt_f, cap.terms(q_init), cap.terms(q_final), analyses, res, q_init, q_final
    )

    series = {
        "optimisation": _history_recording(res),
        "configurations": _configurations_recording(model, q_init, q_final, spec),
        "hold_initial": holds["initial"],
        "hold_final": holds["final"],
    }
    result = ExperimentResult(
        name=NAME, metrics=metrics, series=series, config=asdict(cfg),
        notes=make_notes(cfg, metrics, quick),
    )  # fmt: skip
    from ...report.figures_capability import make_figures

    out_dir.mkdir(parents=True, exist_ok=True)
    result.figures = make_figures(series, cfg, limits, out_dir)
    write_outputs(result, out_dir)
    report(1.0, "done")
    return result
