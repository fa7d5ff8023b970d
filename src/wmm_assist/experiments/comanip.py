"""Sec 7.3, Figs 15-20: heavy-object co-manipulation learned from demonstration.

Per object mass: ``n_demos`` simulated demonstrations (demonstrator at the tool, co-carrier at the
object's far end, robot under the 3-D admittance of Sec 7.3), the automatic lift/carry/lower
split, learning (GMM per step, virtual springs, GMR), and one reproduction with the demonstrator
removed (robot + co-carrier only). Metrics per mass under ``"1kg"``, ``"3kg"``, ``"5kg"``.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..backends.sim.robot import SimRobot
from ..backends.sim.runner import Contact, Simulation
from ..core.errors import ParameterError
from ..core.validation import finite_array, in_range, positive, positive_int
from ..io.recording import Recording
from ..robot.model import WmmModel
from ..robot.presets import COMANIP_ARM_Q, q_full
from ..sim.people.cocarrier import CoCarrier, CoCarrierParams
from ..sim.people.comanip_plan import ComanipTaskParams, TaskPlan
from ..sim.people.demonstrator import Demonstrator, DemonstratorParams
from ..sim.scene import ObjectConfig, Scene, SceneConfig
from ..skills.comanip import (
    STEPS,
    ComanipController,
    ComanipModel,
    ControlParams,
    LearnParams,
    ReproductionParams,
    split_demonstration,
)
from .base import ExperimentResult, Headline, Progress, write_outputs

__all__ = ["CONFIG_CLASS", "HEADLINES", "ComanipConfig", "run", "simulate_model"]

_GRID = 101


@dataclass(frozen=True)
class ComanipConfig:
    """Configuration of the co-manipulation experiment (SI units).

    Attributes
    ----------
    masses : tuple of float
        Object masses, kg (Sec 7.3: 1, 3, 5).
    weight_shares : tuple of float
        The demonstrator's (robot end's) share of the weight per mass; (0.50, 0.42, 0.37) give
        Sec 7.3's stable support forces 4.92, 12.32, 18.39 N. The co-carrier holds the rest.
    n_demos : int
        Demonstrations per mass (Sec 7.3: 4).
    n_components : tuple of 3 int
        K per step (10, 12, 10).
    targets : tuple of 4 float
        Reproduction targets (lift dz, carry dx, carry dy, lower |dz|), m (Sec 7.3).
    object_length : float
        m.
    demo_tail : float
        s simulated after the demonstrator's plan ends.
    repro_duration : float
        s, upper bound of a reproduction (it stops 1.5 s after the lower ends).
    repro_pause, repro_start_rest : float
        s, the co-carrier's pauses between steps and rest before the lift in the
        reproduction. The robot goes from one step to the next without pausing (it switches
        when a target is reached), so a user who keeps pace with it pauses 0 s; a user who
        lowers their end seconds after the robot does overloads the robot's wrist.
    demonstrator_stiffness, demonstrator_damping, cocarrier_stiffness, cocarrier_damping : float
        Hand spring (N/m) and damper (N s/m) of the two people.
    cocarrier_delay : float
        s.
    force_noise : float
        N, std of white noise on both people's forces.
    start : {"optimised", "initial"}
        Start configuration: the force-capability optimum (robot/capability.py, eqs 7-9) from
        COMANIP_ARM_Q, or COMANIP_ARM_Q itself.
    opt_duration, opt_k_n : float
        Null-space optimisation time (s) and gain for the start configuration.
    seed : int
    """

    masses: tuple[float, ...] = (1.0, 3.0, 5.0)
    weight_shares: tuple[float, ...] = (0.50, 0.42, 0.37)
    n_demos: int = 4
    n_components: tuple[int, int, int] = (10, 12, 10)
    targets: tuple[float, float, float, float] = (0.16, 0.9, -1.35, 0.16)
    object_length: float = 1.0
    demo_tail: float = 1.0
    repro_duration: float = 30.0
    repro_pause: float = 0.0
    repro_start_rest: float = 0.0
    demonstrator_stiffness: float = 400.0
    demonstrator_damping: float = 40.0
    cocarrier_stiffness: float = 300.0
    cocarrier_damping: float = 30.0
    cocarrier_delay: float = 0.1
    force_noise: float = 0.5
    start: str = "optimised"
    opt_duration: float = 20.0
    opt_k_n: float = 2.0
    seed: int = 0

    def __post_init__(self):
        m = finite_array("masses", self.masses, (None,))
        s = finite_array("weight_shares", self.weight_shares, (None,))
        if m.size == 0 or np.any(m <= 0) or np.any(m > 10):
            raise ParameterError("masses", self.masses, "1+ masses in (0, 10] kg")
        if s.shape != m.shape or np.any(s <= 0) or np.any(s >= 1):
            raise ParameterError(
                "weight_shares", self.weight_shares, "one share in (0, 1) per mass"
            )
        if positive_int("n_demos", self.n_demos) > 99:
            raise ParameterError("n_demos", self.n_demos, "an integer in [1, 99]")
        if len(self.n_components) != 3:
            raise ParameterError("n_components", self.n_components, "three ints")
        for i, k in enumerate(self.n_components):
            positive_int(f"n_components[{i}]", k)
        ReproductionParams(targets=self.targets)  # validates the targets
        in_range("object_length", self.object_length, 0.2, 3.0)
        in_range("demo_tail", self.demo_tail, 0.0, 10.0)
        in_range("repro_duration", self.repro_duration, 5.0, 120.0)
        in_range("repro_pause", self.repro_pause, 0.0, 10.0)
        in_range("repro_start_rest", self.repro_start_rest, 0.0, 10.0)
        for name in ("demonstrator_stiffness", "cocarrier_stiffness"):
            positive(name, getattr(self, name))
        for name in ("demonstrator_damping", "cocarrier_damping", "cocarrier_delay"):
            in_range(name, getattr(self, name), 0.0, 1e4)
        in_range("force_noise", self.force_noise, 0.0, 20.0)
        if self.start not in ("optimised", "initial"):
            raise ParameterError("start", self.start, "'optimised' or 'initial'")
        in_range("opt_duration", self.opt_duration, 0.0, 600.0)
        in_range("opt_k_n", self.opt_k_n, 0.0, 100.0)
        positive_int("seed", self.seed, minimum=0)

    def task(
        self, pause: float | None = None, start_rest: float | None = None
    ) -> ComanipTaskParams:
        tg = self.targets
        kw = {} if pause is None else {"pause_range": (pause, pause)}
        if start_rest is not None:
            kw["start_rest"] = start_rest
        return ComanipTaskParams(lift_height=tg[0], carry_xy=(tg[1], tg[2]), lower_height=tg[3],
                                 **kw)  # fmt: skip


CONFIG_CLASS = ComanipConfig


def _h(mass: str, key: str, label: str, paper, unit: str, goal: str, check=None) -> Headline:
    return Headline(f"{mass}.{key}", f"{label} ({mass})", paper, unit, goal, check)


HEADLINES: list[Headline] = []
for _m in ("1kg", "3kg", "5kg"):
    HEADLINES.append(_h(_m, "target_error_max_rel", "largest relative target error", 0.07, "",
                        "<= 0.07", lambda v: v <= 0.07))  # fmt: skip
    HEADLINES.append(_h(_m, "force_mae_rel", "force MAE / max support force", 0.0835, "",
                        "<= 0.0835", lambda v: v <= 0.0835))  # fmt: skip
    HEADLINES.append(_h(_m, "velocity_mae_rel", "carry velocity MAE / max commanded", 0.121, "",
                        "<= 0.121", lambda v: v <= 0.121))  # fmt: skip
_PAPER_REACHED = {
    "1kg": (0.16, 0.9, -1.26, 0.16),
    "3kg": (0.16, 0.9, -1.31, 0.16),
    "5kg": (0.156, 0.848, -1.35, 0.156),
}
for _m, _v in _PAPER_REACHED.items():
    for _k, _p in zip(("lift_reached_m", "carry_reached_x_m", "carry_reached_y_m",
                       "lower_reached_m"), _v, strict=True):  # fmt: skip
        HEADLINES.append(_h(_m, _k, _k.replace("_", " "), _p, "m", "(informational)"))
HEADLINES.append(_h("5kg", "force_mae_N", "force MAE", 2.84, "N", "(informational)"))
HEADLINES.append(_h("1kg", "velocity_mae_mps", "carry velocity MAE", 0.0057, "m/s",
                    "(informational)"))  # fmt: skip


# ============================================================================ simulation
@dataclass
class _Rig:
    scene: Scene
    robot: SimRobot


def _rig(config: ComanipConfig, mass: float) -> _Rig:
    obj = ObjectConfig(mass=mass, length=config.object_length)
    scene = Scene(SceneConfig(end_effector="attachment", carried_object=obj))
    return _Rig(scene, SimRobot(scene))


def start_configuration(config: ComanipConfig, model: WmmModel) -> tuple[np.ndarray, dict]:
    """The start q (10,): the force-capability optimum of robot/capability.py, or the preset."""
    q0 = q_full(COMANIP_ARM_Q)
    if config.start == "initial" or config.opt_duration <= 0:
        return q0, {"start": "initial (COMANIP_ARM_Q)"}
    from ..robot.capability import (
        CapabilityParams,
        ForceCapability,
        NullSpaceCapabilityController,
        optimise_configuration,
    )

    cap = ForceCapability(model, CapabilityParams(k_n=config.opt_k_n))
    res = optimise_configuration(
        NullSpaceCapabilityController(cap), q0, duration=config.opt_duration, dt=0.02
    )
    info = {
        "start": "optimised (robot/capability.py)",
        "sigma_initial": float(res.sigma[0]),
        "sigma_final": float(res.sigma[-1]),
        "weighted_torque_1kg_initial_Nm": float(res.weighted_torque[0]),
        "weighted_torque_1kg_final_Nm": float(res.weighted_torque[-1]),
        "q0": [float(v) for v in res.q_final],
    }
    return res.q_final, info


def _people(config: ComanipConfig, mass: float, share: float, task: ComanipTaskParams, *,
            follow: bool, plan: TaskPlan | None = None):  # fmt: skip
    demo = Demonstrator(
        DemonstratorParams(
            stiffness=config.demonstrator_stiffness, damping=config.demonstrator_damping,
            object_mass=mass, weight_share=share, support="always",
            force_noise=config.force_noise, task=task,
        )
    )  # fmt: skip
    co = CoCarrier(
        CoCarrierParams(
            stiffness=config.cocarrier_stiffness, damping=config.cocarrier_damping,
            object_mass=mass, weight_share=1.0 - share, support="always",
            delay=config.cocarrier_delay, force_noise=config.force_noise, task=task,
            follow_axes=(True, True, False) if follow else (False, False, False),
        ),
        plan=plan,
    )  # fmt: skip
    return demo, co


def demonstrate(config: ComanipConfig, rig: _Rig, model: WmmModel, q0, mass: float,
                share: float, seed: int) -> tuple[Recording, TaskPlan]:  # fmt: skip
    """One simulated demonstration; returns the recording and the plan (ground truth)."""
    demo, co = _people(config, mass, share, config.task(), follow=False)
    sim = Simulation(rig.robot, [Contact("demonstrator", demo, "tool"),
                                 Contact("cocarrier", co, "object_far_end")])  # fmt: skip
    ctl = ComanipController(model)
    demo.reset(seed)
    duration = demo.plan_.duration + config.demo_tail
    rec = sim.run(ctl, duration, q0, seed=seed,
                  metadata={"source": "sim", "phase": "demonstration", "mass": mass})  # fmt: skip
    return rec, demo.plan_


def reproduce(config: ComanipConfig, rig: _Rig, model: WmmModel, q0, skill: ComanipModel,
              mass: float, share: float, seed: int) -> tuple[Recording, ComanipController]:  # fmt: skip
    """Reproduction: robot + co-carrier (following in x, y, on their plan in z)."""
    task = config.task(pause=config.repro_pause, start_rest=config.repro_start_rest)
    _, co = _people(config, mass, share, task, follow=True, plan=TaskPlan.nominal(task))
    sim = Simulation(rig.robot, [Contact("cocarrier", co, "object_far_end")])
    ctl = ComanipController(model, ControlParams(), skill=skill,
                            reproduction=ReproductionParams(targets=config.targets))  # fmt: skip
    done_at = [math.inf]

    def stop(state) -> bool:
        if ctl.mode in ("done", "stop") and math.isinf(done_at[0]):
            done_at[0] = state.t
        return state.t > done_at[0] + 1.5

    rec = sim.run(ctl, config.repro_duration, q0, seed=seed, stop_when=stop,
                  metadata={"source": "sim", "phase": "reproduction", "mass": mass})  # fmt: skip
    return rec, ctl


# ============================================================================ metrics
def _resample(x: np.ndarray, n: int = _GRID) -> np.ndarray:
    s = np.linspace(0.0, 1.0, x.size)
    return np.interp(np.linspace(0.0, 1.0, n), s, x)


def _window(rec: Recording, mode: float, axis: str, target: float, onset: float = 0.03):
    """Samples of a reproduction step: in ``mode``, after the motion onset."""
    m = np.flatnonzero(rec["ctrl_mode"] == mode)
    if m.size == 0:
        return None
    pos = np.asarray(rec[f"tool_{axis}"])
    d = pos[m] - pos[m[0]]
    moved = np.flatnonzero(np.abs(d) > onset * abs(target))
    if moved.size == 0:
        return None
    return m[moved[0]], m[-1] + 1


def step_forces(demos: list[Recording], splits, step: str) -> np.ndarray:
    """Demonstrator force (N) over ``step``, each demo on normalised time, (n_demos, GRID)."""
    out = []
    for rec, sp in zip(demos, splits, strict=True):
        a, b = sp.bounds(step)
        out.append(_resample(np.asarray(rec["demonstrator_fz"][a:b])))
    return np.array(out)


def _progress_profile(vel: np.ndarray, d: np.ndarray, goal: np.ndarray, grid: np.ndarray):
    s = d @ goal / float(goal @ goal)
    s = np.maximum.accumulate(s)
    keep = np.concatenate(([True], np.diff(s) > 1e-9))
    return np.column_stack([np.interp(grid, s[keep], vel[keep, i]) for i in range(2)])


def carry_profiles(demos, splits, goal: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Demonstrated carry velocity (m/s) vs progress ``grid``, shape (n_demos, G, 2)."""
    out = []
    for rec, sp in zip(demos, splits, strict=True):
        a, b = sp.bounds("carry")
        pos = rec.stack(["tool_x", "tool_y"])[a:b]
        vel = rec.stack(["tool_vx", "tool_vy"])[a:b]
        out.append(_progress_profile(vel, pos - pos[0], goal, grid))
    return np.array(out)


TARGET_AXES = ("lift", "carry_x", "carry_y", "lower")


def target_errors(targets, reached_: dict) -> tuple[np.ndarray, np.ndarray, dict]:
    """Reached displacements (4,) m, their relative errors (4,) and the metrics entries.

    ``targets``: (lift dz, carry dx, carry dy, lower |dz|) m; ``reached_``: the controller's
    record. The lower's destination is the table when the table was nearer than the lower
    target at the start of the lower (``lower_to_table``): the object cannot go below it, so
    its error is measured to the table (relative to the lower target all the same).
    ``target_error_printed_rel`` keeps the error to the printed lower target.
    """
    tg = np.asarray(targets, dtype=float)
    reached = np.array([reached_.get("lift", math.nan),
                        *reached_.get("carry", (math.nan, math.nan)),
                        reached_.get("lower", math.nan)])  # fmt: skip
    printed = np.abs(reached - tg) / np.abs(tg)
    goal = tg.copy()
    to_table = reached_.get("lower_to_table", math.inf)
    goal[3] = min(tg[3], to_table)
    rel = np.abs(reached - goal) / np.abs(tg)

    def as_dict(v):
        return dict(zip(TARGET_AXES, (float(x) for x in v), strict=True))

    def worst(v):
        return float(np.max(v)) if np.all(np.isfinite(v)) else math.inf

    return (
        reached,
        rel,
        {
            "lower_destination_m": float(goal[3]),
            "target_error_rel": as_dict(rel),
            "target_error_max_rel": worst(rel),
            "target_error_printed_rel": as_dict(printed),
            "target_error_printed_max_rel": worst(printed),
        },
    )


def reproduction_metrics(config: ComanipConfig, demos, splits, rep: Recording,
                         ctl: ComanipController) -> dict:  # fmt: skip
    """Reached displacements, target errors, force and velocity MAE (see docs)."""
    tg = np.asarray(config.targets)
    reached, rel, errors = target_errors(tg, ctl.reached_)
    out = {
        "lift_reached_m": reached[0], "carry_reached_x_m": reached[1],
        "carry_reached_y_m": reached[2], "lower_reached_m": reached[3],
        **errors,
        "step_end": {s: ctl.reached_.get(f"{s}_end", "not reached") for s in STEPS},
        "fault": ctl.fault,
    }  # fmt: skip
    # force: reproduced f_est vs the mean demonstrated force at the same displacement (the
    # headline, eq 25 is a function of position); on normalised step time as well
    f_pos, f_time, f_rel, f_peak = {}, {}, {}, {}
    for step, code, target in (("lift", 1.0, tg[0]), ("lower", 3.0, tg[3])):
        w = _window(rep, code, "z", target)
        if w is None:
            f_pos[step] = f_time[step] = f_rel[step] = math.inf
            continue
        f_rep = np.asarray(rep["ctrl_f_est"][w[0] : w[1]])
        demo_t = step_forces(demos, splits, step).mean(axis=0)
        f_time[step] = float(np.mean(np.abs(_resample(f_rep) - demo_t)))
        # displacement from the step's start (where the controller's dz is zero), not from
        # the motion onset: f_est is eq 25 at that displacement
        z0 = rep["tool_z"][np.flatnonzero(rep["ctrl_mode"] == code)[0]]
        zr = np.abs(np.asarray(rep["tool_z"][w[0] : w[1]]) - z0)
        prof = []
        for rec, sp in zip(demos, splits, strict=True):
            a, b = sp.bounds(step)
            zd = np.abs(np.asarray(rec["tool_z"][a:b]) - rec["tool_z"][a])
            fd = np.asarray(rec["demonstrator_fz"][a:b])
            order = np.argsort(zd, kind="stable")
            prof.append(np.interp(zr, zd[order], fd[order]))
        demo_z = np.mean(prof, axis=0)
        f_pos[step] = float(np.mean(np.abs(f_rep - demo_z)))
        f_peak[step] = float(np.max(np.abs(demo_t)))
        f_rel[step] = f_pos[step] / f_peak[step]
    worst = max(f_rel, key=lambda k: f_rel[k])
    out.update(force_mae_N=f_pos[worst], force_mae_rel=f_rel[worst], force_mae_step=worst,
               force_mae_by_step_N=f_pos, force_mae_time_aligned_N=f_time,
               max_support_force_N=f_peak)  # fmt: skip
    # velocity: reproduced (measured) carry velocity vs the mean demonstrated, by progress
    goal = tg[1:3]
    w = _window(rep, 2.0, "x", tg[1])
    if w is None:
        out.update(velocity_mae_mps=math.inf, velocity_mae_rel=math.inf)
        return out
    pos = rep.stack(["tool_x", "tool_y"])
    d = pos[w[0] : w[1]] - pos[np.flatnonzero(rep["ctrl_mode"] == 2.0)[0]]
    s_end = float(np.max(d @ goal / float(goal @ goal)))
    grid = np.linspace(0.02, max(0.05, min(0.98, s_end - 0.02)), _GRID)
    demo_v = carry_profiles(demos, splits, goal, grid).mean(axis=0)
    rep_v = _progress_profile(rep.stack(["tool_vx", "tool_vy"])[w[0] : w[1]], d, goal, grid)
    cmd = rep.stack(["ctrl_vx_cmd", "ctrl_vy_cmd"])[w[0] : w[1]]
    mae = np.mean(np.abs(rep_v - demo_v), axis=0)
    vmax = np.max(np.abs(cmd), axis=0)
    relv = mae / vmax
    k = int(np.argmax(relv))
    out.update(
        velocity_mae_mps=float(mae[k]), velocity_mae_rel=float(relv[k]),
        velocity_mae_axis="xy"[k], velocity_mae_by_axis_mps={"x": mae[0], "y": mae[1]},
        max_commanded_velocity_mps={"x": vmax[0], "y": vmax[1]},
    )  # fmt: skip
    return out


def split_errors(splits, plans) -> dict:
    """Largest |detected - ground truth| boundary time per step (s), and overall."""
    errs = {s: 0.0 for s in STEPS}
    for sp, plan in zip(splits, plans, strict=True):
        for s in STEPS:
            a, b = plan.step_bounds(s)
            ta, tb = sp.times[s]
            errs[s] = max(errs[s], abs(ta - a), abs(tb - b))
    return {**{f"{s}_s": v for s, v in errs.items()}, "max_s": max(errs.values())}


# ============================================================================ run
def demo_seed(seed: int, mass: float, index: int) -> int:
    """Seed of demonstration ``index`` (0-based) of ``mass`` kg: it depends on the mass, not on
    which other masses run, so ``--mass 5`` repeats the 5 kg demonstrations of the full run."""
    return seed * 10_000_000 + round(mass * 1000) * 100 + index + 1


def run(config: ComanipConfig | None = None, out_dir: Path | str = "out/comanip", *,
        quick: bool = False, progress: Progress | None = None,
        masses: tuple[float, ...] | None = None) -> ExperimentResult:  # fmt: skip
    """Demonstrate, split, learn and reproduce for each mass; write metrics and figures."""
    config = config or ComanipConfig()
    out_dir = Path(out_dir)
    wall0 = time.perf_counter()
    if quick:
        config = replace(config, masses=config.masses[:1], weight_shares=config.weight_shares[:1],
                         n_demos=min(config.n_demos, 2), demo_tail=0.5,
                         opt_duration=min(config.opt_duration, 5.0))  # fmt: skip
    pairs = list(zip(config.masses, config.weight_shares, strict=True))
    if masses is not None:
        pairs = [(m, s) for m, s in pairs if any(abs(m - x) < 1e-9 for x in masses)]
        if not pairs:
            raise ParameterError("masses", masses, f"a subset of {list(config.masses)}")
    model = WmmModel(end_effector="attachment")
    _say(progress, 0.0, "start configuration")
    q0, start_info = start_configuration(config, model)
    metrics: dict = {}
    series: dict[str, Recording] = {}
    notes: list[str] = []
    learned: dict = {}
    n_jobs = len(pairs) * (config.n_demos + 1)
    done = 0
    for mass, share in pairs:
        key = f"{mass:g}kg"
        rig = _rig(config, mass)
        demos, plans = [], []
        for i in range(config.n_demos):
            _say(progress, done / n_jobs, f"{key}: demonstration {i + 1}")
            seed = demo_seed(config.seed, mass, i)
            rec, plan = demonstrate(config, rig, model, q0, mass, share, seed)
            demos.append(rec)
            plans.append(plan)
            done += 1
        splits = [split_demonstration(r) for r in demos]
        lp = LearnParams(n_components=tuple(config.n_components))
        skill = _learn(demos, lp)
        _say(progress, done / n_jobs, f"{key}: reproduction")
        rep, ctl = reproduce(config, rig, model, q0, skill, mass, share, config.seed + 7)
        done += 1
        m = reproduction_metrics(config, demos, splits, rep, ctl)
        m["split_error"] = split_errors(splits, plans)
        m["demo_displacement_mean_m"] = [float(v) for v in skill.targets]
        m["stable_support_force_N"] = float(share * mass * 9.81)
        m["stiffness_residual_rms_N"] = skill.info["residual_rms_N"]
        metrics[key] = m
        learned[key] = (skill, demos, splits, rep, ctl)
        series[f"demo_{key}_1"] = demos[0]
        series[f"reproduction_{key}"] = rep
        skill.save(out_dir / f"comanip_model_{key}.npz")
        _notes(notes, key, m)
    metrics["start"] = start_info
    figures = []
    _say(progress, 0.97, "figures")
    try:
        from ..report.figures_comanip import make_figures

        figures = make_figures(learned, config, out_dir)
    except ImportError as exc:  # matplotlib missing
        notes.append(f"figures skipped: {exc}")
    metrics["wall_time_s"] = time.perf_counter() - wall0
    if config.start == "optimised" and start_info.get("sigma_final", 0) <= start_info.get(
        "sigma_initial", 0
    ):
        notes.append("the capability optimisation did not raise sigma; started from COMANIP_ARM_Q")
    result = ExperimentResult("comanip", metrics, series, figures, notes,
                              config={**asdict(config), "quick": quick})  # fmt: skip
    write_outputs(result, out_dir)
    _say(progress, 1.0, "done")
    return result


def _learn(demos, lp: LearnParams) -> ComanipModel:
    from ..skills.comanip import learn_from_recordings

    return learn_from_recordings(demos, lp)


def _notes(notes: list[str], key: str, m: dict) -> None:
    if not m["target_error_max_rel"] <= 0.07:
        notes.append(f"{key}: a target was missed by more than 7 % "
                     f"({m['target_error_rel']}, step ends {m['step_end']})")  # fmt: skip
    elif not m["target_error_max_rel"] <= 0.02:
        notes.append(f"{key}: targets within 7 % but not the 2 % aim ({m['target_error_rel']})")
    if not m["force_mae_rel"] <= 0.0835:
        notes.append(
            f"{key}: force MAE {m['force_mae_N']:.2f} N ({m['force_mae_rel']:.3f} of the peak "
            f"support, {m['force_mae_step']}) above the paper's 8.35 %"
        )
    if not m.get("velocity_mae_rel", math.inf) <= 0.121:
        notes.append(f"{key}: carry velocity MAE {m.get('velocity_mae_rel'):.3f} of the max "
                     "commanded velocity, above the paper's 12.1 %")  # fmt: skip
    if m.get("fault"):
        notes.append(f"{key}: the reproduction stopped on a fault: {m['fault']}")


def _say(progress: Progress | None, frac: float, what: str) -> None:
    if progress is not None:
        progress(frac, what)


def simulate_model(model: ComanipModel | str | Path, config: ComanipConfig | None = None,
                   out_dir: Path | str = "out/comanip-sim", progress: Progress | None = None,
                   ) -> ExperimentResult:  # fmt: skip
    """Reproduce a saved model (``wmm-assist sim comanip``) with the first mass of ``config``.

    Writes the reproduction recording and ``metrics.json`` (reached displacements and target
    errors; no demonstrations, so no force/velocity comparison).
    """
    config = config or ComanipConfig()
    skill = model if isinstance(model, ComanipModel) else ComanipModel.load(model)
    out_dir = Path(out_dir)
    wmm = WmmModel(end_effector="attachment")
    _say(progress, 0.0, "start configuration")
    q0, start_info = start_configuration(config, wmm)
    mass, share = config.masses[0], config.weight_shares[0]
    _say(progress, 0.2, "reproduction")
    rep, ctl = reproduce(config, _rig(config, mass), wmm, q0, skill, mass, share, config.seed)
    reached, rel, errors = target_errors(config.targets, ctl.reached_)
    metrics = {
        "mass_kg": mass,
        "reached_m": [float(v) for v in reached],
        **errors,
        "step_end": {s: ctl.reached_.get(f"{s}_end", "not reached") for s in STEPS},
        "fault": ctl.fault,
        "start": start_info,
    }
    result = ExperimentResult("comanip-sim", metrics, {"reproduction": rep}, [], [],
                              config=asdict(config))  # fmt: skip
    write_outputs(result, out_dir)
    _say(progress, 1.0, "done")
    return result
