"""Fig 11: emergency handling of the cooperative DMP (Algorithm 2, Steps 7-10), Sec. 7.2.

Personalisation phase with a gait learned as in :mod:`..walker_dmp`. The user stumbles at
``stumble_time`` (presses down with ``stumble_force``, about 52 N) and stops; the safety layer's
emergency stop latches. At ``regrip_time`` the user re-grips the handles and holds still (the
reset gesture, docs/safety.md), walks on (``go``) and later lets go of the handles
(``release``); the metrics are in :mod:`.metrics` (reaction, latch, soft resume, drift).

The scenario runs with the default controller (cooperative DMP + every safety monitor, with the
fall thresholds learned from the user's learning walks: the headline numbers) and, for
information, twice more as the paper printed Algorithm 2 (the safety layer's fall patterns off,
so that the DMP's own emergency rule acts): with the brake off (the barrier alone,
``reaction_time_barrier_only_s``, ``distance_after_trigger_barrier_only_m``) and with the
literal release (g frozen, ``drift_after_release_paper_m``).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

from ...backends.sim.robot import SimRobot
from ...io.config import to_mapping
from ...report import figures_walker as figs
from ...safety.walker import WalkerSafetyParams
from ...sim.faults import FaultySensor
from ...skills.walker import learn_user_profile
from ..base import ExperimentResult, Progress, write_outputs
from ..walker_dmp.run import learn
from ..walker_lab import WalkerLab, sub_progress
from .config import EmergencyConfig
from .headlines import notes as make_notes
from .metrics import (
    brake_stop_bound,
    drift_sweep_summary,
    emergency_metrics,
    resume_metrics,
    variant_metrics,
)

#: The paper-literal variants run Algorithm 2's own emergency rule (fall patterns off).
PAPER_SAFETY = WalkerSafetyParams(falls_check=False)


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
    demos, model = learn(setup, lab, progress, 0.0, 0.5)
    profile = learn_user_profile(demos)
    if config.sensor_faults:  # the learning walks ran with a healthy sensor
        _with_sensor_faults(lab, config.sensor_faults)
    tl = config.timeline()
    opts = setup.options
    variants = [("default", opts, None)]
    if config.compare_variants:
        variants += [
            ("barrier_only", replace(opts, emergency_brake=False), PAPER_SAFETY),
            ("paper_release", replace(opts, anchor_on_release=False), PAPER_SAFETY),
        ]
    accel = _base_accel_limit(lab.robot)
    runs = {}
    for k, (name, options, safety) in enumerate(variants):
        ctrl = lab.controller(
            "dmp", vac_params=setup.vac, model=model, dmp_params=setup.dmp, dmp_options=options,
            safety=safety, profile=profile if safety is None else None,
        )  # fmt: skip
        lo = 0.5 + 0.45 * k / len(variants)
        hi = 0.5 + 0.45 * (k + 1) / len(variants)
        rec_k = lab.run(
            ctrl, setup.user, tl, duration=config.duration, seed=config.seed,
            progress=sub_progress(progress, lo, hi, f"stumble and release ({name})"),
            metadata={"experiment": "walker-emergency", "variant": name},
        )  # fmt: skip
        runs[name] = (rec_k, emergency_metrics(rec_k, config, setup.dmp.f_z_lim, accel))
    rec, metrics = runs["default"]
    metrics.update(resume_metrics(rec, config))
    metrics.update({f"fall_threshold_{k}_N": v for k, v in sorted(profile_thresholds(profile))})
    metrics["emergency_decel_mps2"] = opts.emergency_decel if opts.emergency_brake else math.nan
    metrics["brake_stop_bound_s"] = _brake_bound(metrics, opts, lab.robot)
    metrics.update(variant_metrics({k: m for k, (_, m) in runs.items() if k != "default"}))
    if config.release_sweep:
        metrics.update(release_sweep(config, lab, model, accel))
    notes = make_notes(metrics, accel)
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


def _with_sensor_faults(lab: WalkerLab, faults) -> None:
    """Put the fault models between the simulated F/T sensor and the robot state."""
    site = lab.scene.site["ft_sensor"]
    data = lab.robot.data
    lab.robot.sensor = FaultySensor(
        lab.robot.sensor, faults, rotation=lambda: data.site_xmat[site].reshape(3, 3)
    )


def profile_thresholds(profile) -> list[tuple[str, float]]:
    """The fall patterns' thresholds (N) the default run uses for this user."""
    return list(WalkerSafetyParams().falls.thresholds(profile).items())


def _base_accel_limit(robot: SimRobot) -> float:
    """Straight-line acceleration limit of the simulated base (m/s^2)."""
    base = robot.scene.config.spec.base
    return float(base.wheel_accel_limit * base.wheel_radius)


def release_sweep(config: EmergencyConfig, lab, model, accel: float) -> dict[str, float]:
    """Drift after release for each time of ``config.release_sweep``, default and literal."""
    setup = config.setup
    tail = config.duration - config.release_time
    drifts: dict[str, list[float]] = {"default": [], "paper": []}
    for r in config.release_sweep:
        cfg = replace(config, release_time=r, duration=r + tail, release_sweep=())
        tl = cfg.timeline()
        for name, anchor in (("default", True), ("paper", False)):
            opts = replace(setup.options, anchor_on_release=anchor)
            ctrl = lab.controller(
                "dmp", vac_params=setup.vac, model=model, dmp_params=setup.dmp, dmp_options=opts,
                safety=None if anchor else PAPER_SAFETY,
            )  # fmt: skip
            rec = lab.run(ctrl, setup.user, tl, duration=cfg.duration, seed=cfg.seed)
            m = emergency_metrics(rec, cfg, setup.dmp.f_z_lim, accel)
            drifts[name].append(m["drift_after_release_m"])
    return drift_sweep_summary(drifts)


def _brake_bound(m: dict, options, robot: SimRobot) -> float:
    """Upper bound of the braked reaction time (s): the brake ramp from the speed at the
    trigger, one control tick (0.01 s) and the sensor latency."""
    if not options.emergency_brake:
        return math.nan
    decel = min(options.emergency_decel, robot.protective_decel(direction=(1.0, 0.0)))
    latency = robot.sensor.config.latency_s
    return brake_stop_bound(m.get("speed_at_trigger_mps", math.nan), decel, 0.01, latency)
