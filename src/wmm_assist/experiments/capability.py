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

Metrics (SI): the Sec. 7.3 weighted joint torque at 1 kg (static model), its reduction, peak
joint torques per payload and configuration (simulator), saturation and whether the payload was
held (no saturation and sag < ``held_sag``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..backends.sim.robot import SimRobot
from ..backends.sim.runner import Rates, Simulation
from ..core.errors import ParameterError
from ..core.types import Command, RobotState
from ..core.validation import finite_array, in_range, nonnegative, positive
from ..io.recording import Recording
from ..robot.capability import (
    PAPER_W_TAU,
    CapabilityParams,
    ForceCapability,
    NullSpaceCapabilityController,
    NullSpaceParams,
    OptimisationResult,
    optimise_configuration,
    payload_torques,
    weighted_joint_torque,
)
from ..robot.model import WmmModel
from ..robot.presets import COMANIP_ARM_Q, q_full
from ..robot.spec import ARM_JOINT_NAMES, RobotSpec
from ..sim.scene import Scene, SceneConfig
from .base import ExperimentResult, Headline, Progress, write_outputs

NAME = "capability"
SATURATION_TOL = 1e-6  # Nm: |tau_i| >= limit - tol counts as saturated


@dataclass(frozen=True)
class CapabilityConfig:
    """Set-up of the Sec. 7.3 force-capability experiment (defaults: the paper where it says).

    Cost and controller (Sec. 7.3): ``w_tau``, ``u``, ``rho``, ``w1``, ``w2``, W = I_11.
    ``wheel_weight`` is W's entry for the four wheel rates (the arm joints get 1): 1.0
    (default) is I_11 with the wheels in rad/s; None reads I_11 with the wheels counted by
    their rim speed (m/s), W = diag(I_4 / r^2, I_7), as the co-manipulation controller does
    (both end points in docs/equations.md, force-capability section).
    ``k_n`` is 2.0, not the paper's 0.07: in this model's units 0.07 moves the base 3 cm in
    2 min; the gain only sets the time scale of the gradient flow, whose end point is the same
    (docs/equations.md). ``k_pose`` (1/s) is the pose feedback that bounds the
    discretisation drift; ``limit_margin`` (rad) freezes a joint near its position limit.

    Optimisation: at most ``opt_duration`` s at ``control_hz``; converged when sigma rose by
    less than ``opt_tol`` over ``opt_window`` s.

    Holds (s): ``settle`` before the first payload, each payload for ``hold`` s, ``gap`` s
    between payloads, each put on over ``payload_ramp`` s. ``held_sag`` (m): largest tool
    displacement for "held"; ``stop_sag`` (m): the run stops there (the task is aborted).
    """

    arm_q0: tuple[float, ...] = COMANIP_ARM_Q
    base0: tuple[float, float, float] = (0.0, 0.0, 0.0)
    w_tau: tuple[float, ...] = PAPER_W_TAU
    u: tuple[float, float, float] = (0.0, 0.0, 1.0)
    rho: float = 600.0
    w1: float = 0.6
    w2: float = 0.4
    k_n: float = 2.0
    k_pose: float = 2.0
    limit_margin: float = 0.05
    wheel_weight: float | None = 1.0
    control_hz: float = 100.0
    opt_duration: float = 150.0
    opt_tol: float = 1e-6
    opt_window: float = 5.0
    payload_masses: tuple[float, ...] = (1.0, 3.0)
    metric_mass: float = 1.0
    settle: float = 3.0
    hold: float = 10.0
    gap: float = 5.0
    payload_ramp: float = 0.5
    held_sag: float = 0.02
    stop_sag: float = 0.10

    def __post_init__(self):
        finite_array("arm_q0", self.arm_q0, (7,))
        finite_array("base0", self.base0, (3,))
        self.capability_params()  # validates w_tau, u, rho, w1, w2, k_n
        self.nullspace_params()  # validates k_pose, limit_margin
        in_range("control_hz", self.control_hz, 10.0, 1000.0)
        in_range("opt_duration", self.opt_duration, 0.1, 3600.0)
        nonnegative("opt_tol", self.opt_tol)
        positive("opt_window", self.opt_window)
        masses = finite_array("payload_masses", self.payload_masses, (None,))
        if masses.size == 0 or np.any(masses <= 0) or np.any(masses > 20):
            raise ParameterError("payload_masses", self.payload_masses, "1+ masses in (0, 20] kg")
        in_range("metric_mass", self.metric_mass, 0.0, 20.0, low_open=True)
        in_range("settle", self.settle, 0.5, 60.0)
        in_range("hold", self.hold, 0.5, 120.0)
        in_range("gap", self.gap, 0.5, 60.0)
        in_range("payload_ramp", self.payload_ramp, 0.0, 5.0)
        if self.payload_ramp >= self.hold:
            raise ParameterError("payload_ramp", self.payload_ramp, f"< hold = {self.hold} s")
        positive("held_sag", self.held_sag)
        if not self.stop_sag > self.held_sag:
            raise ParameterError("stop_sag", self.stop_sag, f"> held_sag = {self.held_sag} m")

    def capability_params(self) -> CapabilityParams:
        return CapabilityParams(
            w_tau=tuple(self.w_tau), u=tuple(self.u), rho=self.rho, w1=self.w1, w2=self.w2,
            k_n=self.k_n,
        )  # fmt: skip

    def nullspace_params(self) -> NullSpaceParams:
        if self.wheel_weight is None:
            ww = 1.0 / RobotSpec().base.wheel_radius ** 2
        else:
            ww = positive("wheel_weight", self.wheel_weight)
        return NullSpaceParams(
            W=(ww,) * 4 + (1.0,) * 7, k_pose=self.k_pose, limit_margin=self.limit_margin
        )

    def payload_windows(self) -> list[tuple[float, float, float]]:
        """(mass kg, on s, off s) of each payload."""
        out, t = [], self.settle
        for m in self.payload_masses:
            out.append((float(m), t, t + self.hold))
            t += self.hold + self.gap
        return out

    def hold_duration(self) -> float:
        return self.payload_windows()[-1][2] + min(self.gap, 3.0)

    def quick(self) -> CapabilityConfig:
        """A short version: the same gradient flow at 4x gain for 1/4 of the time at half the
        control rate, shorter holds."""
        return replace(
            self, k_n=4 * self.k_n, opt_duration=self.opt_duration / 4,
            opt_window=self.opt_window / 4, control_hz=self.control_hz / 2,
            settle=1.0, hold=3.0, gap=1.5, payload_ramp=min(self.payload_ramp, 0.5),
        )  # fmt: skip


CONFIG_CLASS = CapabilityConfig

HEADLINES: list[Headline] = [
    Headline("weighted_torque_reduction", "weighted joint torque reduction at 1 kg", 0.265, "",
             ">= 0.265", lambda v: v >= 0.265),
    Headline("saturated_3kg_initial", "3 kg saturates a joint, initial configuration", 1.0, "",
             "true", lambda v: bool(v)),
    Headline("held_3kg_final", "3 kg held, optimised configuration", 1.0, "", "true",
             lambda v: bool(v)),
    Headline("max_torque_1kg_initial_Nm", "peak joint torque, 1 kg, initial", 35.31, "Nm",
             "(informational)"),
    Headline("max_torque_3kg_final_Nm", "peak joint torque, 3 kg, optimised", 37.22, "Nm",
             "(informational)"),
    Headline("weighted_torque_1kg_initial_Nm", "weighted joint torque, 1 kg, initial", 1.182,
             "Nm", "(informational)"),
    Headline("weighted_torque_1kg_final_Nm", "weighted joint torque, 1 kg, optimised", 0.869,
             "Nm", "(informational)"),
]  # fmt: skip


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


def _analyse_hold(rec: Recording, config: CapabilityConfig, limits: np.ndarray, w_tau) -> dict:
    t = rec["t"]
    tau = rec.stack([f"tau_{i}" for i in range(1, 8)])
    tool = rec.stack(["tool_x", "tool_y", "tool_z"])
    stopped_at = float(t[-1]) if t[-1] < config.hold_duration() - 1.5 / config.control_hz else None
    out: dict = {"stopped_at_s": stopped_at, "per_mass": {}}
    for mass, on, off in config.payload_windows():
        key = f"{mass:g}kg"
        sel = (t >= on) & (t < off)
        before = (t >= on - 1.0) & (t < on)
        if not sel.any():
            out["per_mass"][key] = {"reached": False}
            continue
        ref = tool[before].mean(axis=0) if before.any() else tool[sel][0]
        sag = float(np.max(np.linalg.norm(tool[sel] - ref, axis=1)))
        a = np.abs(tau[sel])
        peak = a.max(axis=0)
        sat = a >= limits - SATURATION_TOL
        events = []
        for j in range(7):
            if sat[:, j].any():
                events.append({"joint": j + 1, "t_s": float(t[sel][np.argmax(sat[:, j])])})
        completed = stopped_at is None or stopped_at >= off
        row = {
            "reached": True,
            "max_torque_Nm": float(peak.max()),
            "max_torque_joint": int(np.argmax(peak)) + 1,
            "peak_torques_Nm": peak.tolist(),
            "sag_m": sag,
            "saturated": bool(sat.any()),
            "saturation_events": events,
            "held": bool(not sat.any() and sag < config.held_sag and completed),
        }
        steady = sel & (t >= on + 0.6 * (off - on))
        if completed and before.any() and steady.any():
            tau_e = np.median(tau[steady], axis=0) - np.median(tau[before], axis=0)
            row["weighted_torque_sim_Nm"] = weighted_joint_torque(tau_e, w_tau)
        out["per_mass"][key] = row
    return out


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
        analyses[label] = _analyse_hold(holds[label], cfg, limits, cfg.w_tau)
    report(0.9, "metrics and figures")

    mm = cfg.metric_mass
    wt_i = weighted_joint_torque(payload_torques(model, q_init, mm), cfg.w_tau)
    wt_f = weighted_joint_torque(payload_torques(model, q_final, mm), cfg.w_tau)
    t0, tf = cap.terms(q_init), cap.terms(q_final)
    metrics: dict = {
        f"weighted_torque_{mm:g}kg_initial_Nm": wt_i,
        f"weighted_torque_{mm:g}kg_final_Nm": wt_f,
        "weighted_torque_reduction": 1.0 - wt_f / wt_i,
    }
    for label in ("initial", "final"):
        for key, row in analyses[label]["per_mass"].items():
            if not row.get("reached"):
                metrics[f"max_torque_{key}_{label}_Nm"] = math.nan
                metrics[f"saturated_{key}_{label}"] = False
                metrics[f"held_{key}_{label}"] = False
                continue
            metrics[f"max_torque_{key}_{label}_Nm"] = row["max_torque_Nm"]
            metrics[f"max_torque_joint_{key}_{label}"] = row["max_torque_joint"]
            metrics[f"saturated_{key}_{label}"] = row["saturated"]
            metrics[f"held_{key}_{label}"] = row["held"]
            metrics[f"sag_{key}_{label}_m"] = row["sag_m"]
            if "weighted_torque_sim_Nm" in row:
                metrics[f"weighted_torque_{key}_{label}_sim_Nm"] = row["weighted_torque_sim_Nm"]
        metrics[f"hold_stopped_{label}_s"] = analyses[label]["stopped_at_s"]
    disp = q_final[:2] - q_init[:2]
    metrics.update(
        sigma_initial=t0.sigma, sigma_final=tf.sigma, sigma1_initial=t0.sigma1,
        sigma1_final=tf.sigma1, sigma2_initial=t0.sigma2, sigma2_final=tf.sigma2,
        opt_converged=res.converged, opt_time_s=float(res.t[-1]),
        tool_drift_max_m=float(res.pos_drift.max()), tool_rot_drift_max_rad=float(res.rot_drift.max()),
        base_displacement_m=float(np.linalg.norm(disp)), base_dx_m=float(disp[0]),
        base_dy_m=float(disp[1]), base_dyaw_rad=float(q_final[2] - q_init[2]),
        q_final=[float(x) for x in q_final],
        saturation_events={
            label: [dict(ev, payload_kg=float(key[:-2]))
                    for key, row in analyses[label]["per_mass"].items()
                    for ev in row.get("saturation_events", ())]
            for label in ("initial", "final")
        },
    )  # fmt: skip

    series = {
        "optimisation": _history_recording(res),
        "configurations": _configurations_recording(model, q_init, q_final, spec),
        "hold_initial": holds["initial"],
        "hold_final": holds["final"],
    }
    result = ExperimentResult(
        name=NAME, metrics=metrics, series=series, config=asdict(cfg),
        notes=_notes(cfg, metrics, quick),
    )  # fmt: skip
    from ..report.figures_capability import make_figures

    out_dir.mkdir(parents=True, exist_ok=True)
    result.figures = make_figures(series, cfg, limits, out_dir)
    write_outputs(result, out_dir)
    report(1.0, "done")
    return result


def _notes(cfg: CapabilityConfig, m: dict, quick: bool) -> list[str]:
    notes = [
        f"optimisation: k_N = {cfg.k_n:g} (paper 0.07; time scale only), "
        f"{m['opt_time_s']:.1f} s, converged = {m['opt_converged']}; base moved "
        f"{m['base_displacement_m']:.3f} m; tool drift max {m['tool_drift_max_m']:.2e} m",
        "weighted torques: static model (J_p^T m g at the payload point); *_sim_Nm: simulator "
        "torque increments (steady payload minus before)",
    ]
    if quick:
        notes.append("quick run: time-scaled optimisation, short holds")
    return notes
