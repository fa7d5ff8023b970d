"""Fig 11: emergency handling of the cooperative DMP (Algorithm 2, Steps 7-10), Sec. 7.2.

Personalisation phase with a gait learned as in :mod:`.walker_dmp`. The user stumbles at
``stumble_time`` (presses down with ``stumble_force``, about 52 N), recovers (``go``) and later
lets go of the handles (``release``). Measured from the F/T sensor and the base:

- ``reaction_time_s``: from the first sample with ``f_z < -f_z_lim`` (base frame, sensor) to the
  first tick with base speed < 0.01 m/s;
- ``distance_after_trigger_m``: distance travelled over that interval;
- ``drift_after_release_m``: distance travelled after the user lets go.

The scenario runs with the default controller (cooperative DMP + emergency brake + re-anchoring
on contact loss, the headline numbers) and, for information, twice more: with the brake off (the
paper's barrier alone, ``reaction_time_barrier_only_s``, ``distance_after_trigger_barrier_only_m``)
and with Algorithm 2's literal release (g frozen, ``drift_after_release_paper_m``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..backends.sim.robot import SimRobot
from ..core.errors import ParameterError
from ..core.validation import positive
from ..io.config import to_mapping
from ..report import figures_walker as figs
from .base import ExperimentResult, Headline, Progress, write_outputs
from .walker_common import STILL_SPEED, WalkerLab, arm_rates_max, first_time, sub_progress
from .walker_dmp import DmpConfig, learn


@dataclass(frozen=True)
class EmergencyConfig:
    """Set-up of the Fig 11 experiment.

    Parameters
    ----------
    setup : DmpConfig
        User, controllers and the learning phase (the gait is learned first).
    stumble_time, stumble_force, stumble_duration : float
        The stumble: at 8 s, 52 N, held 0.5 s (s, N, s).
    go_time, release_time, duration : float
        The user walks on at ``go_time``, lets go at ``release_time``; run length (s).
    seed : int
    compare_variants : bool
        Also run the barrier-only and literal-release variants (informational metrics).
    release_sweep : tuple of float
        Extra release times (s, each after ``go_time``): the scenario is rerun letting go at
        each, with the default re-anchoring and the paper's literal release, for the spread of the drift
        (``drift_sweep_*`` metrics, informational); ``()`` skips it.
    """

    setup: DmpConfig = field(default_factory=DmpConfig)
    stumble_time: float = 8.0
    stumble_force: float = 52.0
    stumble_duration: float = 0.5
    go_time: float = 10.0
    release_time: float = 18.0
    duration: float = 24.0
    seed: int = 5
    compare_variants: bool = True
    release_sweep: tuple[float, ...] = (16.0, 17.0, 18.0, 19.0, 20.0)

    def __post_init__(self):
        for name in ("stumble_time", "stumble_force", "stumble_duration", "go_time",
                     "release_time", "duration"):  # fmt: skip
            positive(name, getattr(self, name))
        if not self.stumble_time + self.stumble_duration < self.go_time < self.release_time:
            raise ParameterError(
                "go_time", self.go_time, "after the stumble ends and before release_time"
            )
        if not self.release_time + 2.0 <= self.duration:
            raise ParameterError("duration", self.duration, ">= release_time + 2 s")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")
        sweep = tuple(float(r) for r in self.release_sweep)
        if any(not (r > self.go_time and r < 1e4) for r in sweep):
            raise ParameterError(
                "release_sweep", self.release_sweep, f"times > go_time={self.go_time} s"
            )
        object.__setattr__(self, "release_sweep", sweep)

    def quick(self) -> EmergencyConfig:
        """Short horizons for tests."""
        return replace(
            self, setup=self.setup.quick(), stumble_time=4.0, go_time=6.0, release_time=9.0,
            duration=12.0, release_sweep=(8.0,),
        )  # fmt: skip


CONFIG_CLASS = EmergencyConfig

HEADLINES: list[Headline] = [
    Headline("reaction_time_s", "emergency reaction time (f_z threshold -> standing still)",
             0.15, "s", "<= 0.15 (aim 0.1)", lambda v: v <= 0.15),
    Headline("distance_after_trigger_m", "distance travelled after the trigger", None, "m",
             "info"),
    Headline("drift_after_release_m", "drift after the user lets go", 0.10, "m",
             "<= 0.10 (aim 0.03)", lambda v: v <= 0.10),
    Headline("drift_sweep_max_m", "worst drift over the release-time sweep", 0.10, "m",
             "<= 0.10", lambda v: v <= 0.10),
    Headline("reaction_time_barrier_only_s", "reaction time, DMP barrier alone (no brake)",
             0.15, "s", "info"),
]  # fmt: skip


def emergency_metrics(rec, config: EmergencyConfig, f_z_lim: float, accel_limit: float) -> dict:
    """Fig 11 metrics from one run (see the module docstring)."""
    t = rec["t"]
    x = rec["base_x"]
    fz = rec["ctrl_fz_base"]
    speed = np.hypot(rec["base_vx"], rec["base_vy"])
    crossed = np.nan_to_num(fz, nan=0.0) < -f_z_lim
    t_trig = first_time(t, crossed, config.stumble_time - 0.5)
    m: dict[str, float] = {"trigger_time_s": t_trig}
    if math.isfinite(t_trig):
        i = int(np.searchsorted(t, t_trig))
        t_stop = first_time(t, speed < STILL_SPEED, t_trig)
        m["speed_at_trigger_mps"] = float(speed[i])
        m["min_stop_time_s"] = float(speed[i]) / accel_limit
        latched = np.nan_to_num(rec["ctrl_dmp_delta2"]) > 0.5
        m["dmp_latch_delay_s"] = first_time(t, latched, t_trig) - t_trig
        cmd_still = np.abs(rec["ctrl_cmd_vx"]) < STILL_SPEED
        m["command_reaction_time_s"] = first_time(t, cmd_still, t_trig) - t_trig
        m["stopped_time_s"] = t_stop
        m["reaction_time_s"] = t_stop - t_trig
        if math.isfinite(t_stop):
            j = int(np.searchsorted(t, t_stop))
            m["distance_after_trigger_m"] = float(x[j] - x[i])
        else:
            m["distance_after_trigger_m"] = math.nan
    else:
        for k in ("reaction_time_s", "distance_after_trigger_m", "speed_at_trigger_mps"):
            m[k] = math.nan
    k = int(np.searchsorted(t, config.release_time))
    m["release_time_s"] = float(t[min(k, t.size - 1)])
    kk = min(k, t.size - 1)
    # the distance moved after the user let go, either way (backwards counts too)
    m["drift_after_release_m"] = float(abs(x[-1] - x[kk]))
    m["speed_at_release_mps"] = float(speed[kk])
    gm = rec["ctrl_dmp_g"][kk] - rec["ctrl_dmp_m"][kk] if "ctrl_dmp_g" in rec else math.nan
    m["tracking_error_at_release_m"] = float(gm)
    m["speed_at_end_mps"] = float(speed[-1])
    m["standstill_after_release_s"] = first_time(t, speed < STILL_SPEED, config.release_time)
    m["distance_m"] = float(x[-1] - x[0])
    m["arm_rate_max_radps"] = arm_rates_max(rec)
    return m


def run(
    config: EmergencyConfig | None = None,
    out_dir: Path | str = "walker-emergency",
    *,
    quick: bool = False,
    progress: Progress | None = None,
) -> ExperimentResult:
    """Learn the gait, then walk with a stumble, a recovery and a release; Fig 11."""
    config = config or EmergencyConfig()
    if quick:
        config = config.quick()
    out_dir = Path(out_dir)
    wall = time.perf_counter()
    lab = WalkerLab()
    setup = config.setup
    _, model = learn(setup, lab, progress, 0.0, 0.5)
    tl = [
        (config.stumble_time, "stumble",
         {"force": config.stumble_force, "duration": config.stumble_duration}),
        (config.go_time, "go"),
        (config.release_time, "release"),
    ]  # fmt: skip
    opts = setup.options
    variants = [("default", opts)]
    if config.compare_variants:
        variants += [
            ("barrier_only", replace(opts, emergency_brake=False)),
            ("paper_release", replace(opts, anchor_on_release=False)),
        ]
    accel = _base_accel_limit(lab.robot)
    runs = {}
    for k, (name, options) in enumerate(variants):
        ctrl = lab.controller(
            "dmp", vac_params=setup.vac, model=model, dmp_params=setup.dmp, dmp_options=options
        )
        lo = 0.5 + 0.45 * k / len(variants)
        hi = 0.5 + 0.45 * (k + 1) / len(variants)
        rec_k = lab.run(
            ctrl, setup.user, tl, duration=config.duration, seed=config.seed,
            progress=sub_progress(progress, lo, hi, f"stumble and release ({name})"),
            metadata={"experiment": "walker-emergency", "variant": name},
        )  # fmt: skip
        runs[name] = (rec_k, emergency_metrics(rec_k, config, setup.dmp.f_z_lim, accel))
    rec, metrics = runs["default"]
    metrics["emergency_decel_mps2"] = opts.emergency_decel if opts.emergency_brake else math.nan
    metrics["brake_stop_bound_s"] = _brake_bound(metrics, opts, lab.robot)
    if "barrier_only" in runs:
        b = runs["barrier_only"][1]
        metrics["reaction_time_barrier_only_s"] = b["reaction_time_s"]
        metrics["distance_after_trigger_barrier_only_m"] = b["distance_after_trigger_m"]
        metrics["drift_after_release_barrier_only_m"] = b["drift_after_release_m"]
    if "paper_release" in runs:
        a = runs["paper_release"][1]
        metrics["drift_after_release_paper_m"] = a["drift_after_release_m"]
        metrics["reaction_time_paper_release_s"] = a["reaction_time_s"]
    if config.release_sweep:
        metrics.update(_release_sweep(config, lab, model, accel))
    notes = _notes(metrics, accel)
    fig = figs.fig11_emergency(
        rec, out_dir / "fig11_emergency.png", metrics["trigger_time_s"],
        metrics.get("stopped_time_s", math.nan), config.release_time,
        barrier_only=runs["barrier_only"][0] if "barrier_only" in runs else None,
    )  # fmt: skip
    notes.append(f"wall time {time.perf_counter() - wall:.1f} s")
    series = {"emergency": rec}
    series.update({f"emergency_{k}": r for k, (r, _) in runs.items() if k != "default"})
    result = ExperimentResult(
        name="walker-emergency", metrics=metrics, series=series, figures=[fig],
        notes=notes, config={**to_mapping(config), "quick": quick},
    )  # fmt: skip
    write_outputs(result, out_dir)
    if progress is not None:
        progress(1.0, "done")
    return result


def _base_accel_limit(robot: SimRobot) -> float:
    """Straight-line acceleration limit of the simulated base (m/s^2)."""
    base = robot.scene.config.spec.base
    return float(base.wheel_accel_limit * base.wheel_radius)


def _release_sweep(config: EmergencyConfig, lab, model, accel: float) -> dict[str, float]:
    """Drift after release for each time of ``config.release_sweep``, default and literal."""
    setup = config.setup
    tail = config.duration - config.release_time
    drifts: dict[str, list[float]] = {"default": [], "paper": []}
    for r in config.release_sweep:
        cfg = replace(config, release_time=r, duration=r + tail, release_sweep=())
        tl = [
            (cfg.stumble_time, "stumble",
             {"force": cfg.stumble_force, "duration": cfg.stumble_duration}),
            (cfg.go_time, "go"),
            (cfg.release_time, "release"),
        ]  # fmt: skip
        for name, anchor in (("default", True), ("paper", False)):
            opts = replace(setup.options, anchor_on_release=anchor)
            ctrl = lab.controller(
                "dmp", vac_params=setup.vac, model=model, dmp_params=setup.dmp, dmp_options=opts
            )
            rec = lab.run(ctrl, setup.user, tl, duration=cfg.duration, seed=cfg.seed)
            m = emergency_metrics(rec, cfg, setup.dmp.f_z_lim, accel)
            drifts[name].append(m["drift_after_release_m"])
    out: dict[str, float] = {"drift_sweep_count": float(len(config.release_sweep))}
    for name, vals in drifts.items():
        a = np.asarray(vals)
        key = "drift_sweep" if name == "default" else "drift_sweep_paper"
        out[f"{key}_min_m"] = float(a.min())
        out[f"{key}_mean_m"] = float(a.mean())
        out[f"{key}_max_m"] = float(a.max())
    return out


def _brake_bound(m: dict, options, robot: SimRobot) -> float:
    """Upper bound of the braked reaction time (s): the brake ramp from the speed at the
    trigger, one control tick (0.01 s) and the sensor latency."""
    if not options.emergency_brake:
        return math.nan
    radius = robot.scene.config.spec.base.wheel_radius
    decel = min(options.emergency_decel, robot.emergency_accel_limit * radius)
    cfg = robot.sensor.config
    return m.get("speed_at_trigger_mps", math.nan) / decel + 0.01 + cfg.latency_s


def _notes(m: dict, accel: float) -> list[str]:
    notes = []
    r = m.get("reaction_time_s", math.nan)
    if math.isfinite(m.get("emergency_decel_mps2", math.nan)):
        notes.append(
            f"emergency brake: when Delta2 rises the forward command ramps to zero at "
            f"{m['emergency_decel_mps2']:.1f} m/s^2 (the base's protective-stop deceleration; "
            f"normal limit {accel:.1f} m/s^2), the smaller in magnitude of the DMP's command and "
            f"the ramp; reaction {r:.3f} s, {m.get('distance_after_trigger_m', math.nan):.3f} m "
            f"after the trigger"
        )
    if "reaction_time_barrier_only_s" in m:
        notes.append(
            "barrier alone (brake off, Algorithm 2 as printed): reaction "
            f"{m['reaction_time_barrier_only_s']:.3f} s, "
            f"{m['distance_after_trigger_barrier_only_m']:.3f} m after the trigger: m_L = g + "
            "delta_g lies ahead of the walker by the tracking error and the DMP (omega = 2 "
            "rad/s) approaches it asymptotically (informational)"
        )
    if "drift_after_release_paper_m" in m:
        notes.append(
            f"drift after release {m['drift_after_release_m']:.3f} m with the default "
            "re-anchoring (g = m, n = 0 when contact is lost, the paper's intent that the walker "
            "is not driven without the user's force); Algorithm 2 step 5 literally (g frozen, the "
            "walker closes the tracking error g - m, the paper's ~0.10 m): "
            f"{m['drift_after_release_paper_m']:.3f} m (informational); that drift follows the "
            "tracking error at the moment of release, so it depends on when the user lets go"
        )
    if "drift_sweep_mean_m" in m:
        notes.append(
            f"drift after release over {int(m['drift_sweep_count'])} release times: default "
            f"{m['drift_sweep_min_m']:.3f} .. {m['drift_sweep_max_m']:.3f} m (mean "
            f"{m['drift_sweep_mean_m']:.3f}); literal release {m['drift_sweep_paper_min_m']:.3f} "
            f".. {m['drift_sweep_paper_max_m']:.3f} m (mean {m['drift_sweep_paper_mean_m']:.3f})"
        )
    if not (math.isfinite(r) and r <= 0.15):
        notes.append(
            f"reaction time {r:.3f} s misses the 0.15 s goal. The DMP latches the emergency "
            f"{m.get('dmp_latch_delay_s', math.nan):.3f} s after the sensor crossing, but "
            "Algorithm 2 puts the limit at m_L = g + delta_g, and g runs ahead of the walker "
            "(tracking error), so the walker travels on towards m_L "
            f"({m.get('distance_after_trigger_m', math.nan):.3f} m), and the barrier A ~ "
            "1/(m_L - m)^3 slows it asymptotically (the DMP command itself takes "
            f"{m.get('command_reaction_time_s', math.nan):.3f} s to fall below 0.01 m/s); "
            "besides, "
            f"the base's {accel:.2f} m/s^2 acceleration limit alone needs "
            f"{m.get('min_stop_time_s', math.nan):.3f} s to stop from "
            f"{m.get('speed_at_trigger_mps', math.nan):.3f} m/s"
        )
    d = m["drift_after_release_m"]
    if not d <= 0.10:
        notes.append(
            f"drift after release {d:.3f} m misses the 0.10 m goal (paper ~0.10 m): after the "
            "user lets go Delta1 = 0 freezes g, and the walker still closes the tracking error "
            "g - m under the DMP spring (alpha_n = 4, beta_n = 1)"
        )
    elif d > 0.03:
        notes.append(f"drift after release {d:.3f} m: within 0.10 m, above the 0.03 m aim")
    return notes
