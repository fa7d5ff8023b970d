"""Fig 11: emergency handling of the cooperative DMP (Algorithm 2, Steps 7-10), Sec. 7.2.

Personalisation phase with a gait learned as in :mod:`.walker_dmp`. The user stumbles at
``stumble_time`` (presses down with ``stumble_force``, about 52 N), recovers (``go``) and later
lets go of the handles (``release``). Measured from the F/T sensor and the base:

- ``reaction_time_s``: from the first sample with ``f_z < -f_z_lim`` (base frame, sensor) to the
  first tick with base speed < 0.01 m/s;
- ``distance_after_trigger_m``: distance travelled over that interval;
- ``drift_after_release_m``: distance travelled after the user lets go.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..io.config import to_mapping
from ..report import figures_walker as figs
from ..sim.robot_iface import SimRobot
from ..validation import positive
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
    """

    setup: DmpConfig = field(default_factory=DmpConfig)
    stumble_time: float = 8.0
    stumble_force: float = 52.0
    stumble_duration: float = 0.5
    go_time: float = 10.0
    release_time: float = 18.0
    duration: float = 24.0
    seed: int = 5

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

    def quick(self) -> EmergencyConfig:
        """Short horizons for tests."""
        return replace(
            self, setup=self.setup.quick(), stumble_time=4.0, go_time=6.0, release_time=9.0,
            duration=12.0,
        )  # fmt: skip


CONFIG_CLASS = EmergencyConfig

HEADLINES: list[Headline] = [
    Headline("reaction_time_s", "emergency reaction time (f_z threshold -> standing still)",
             0.15, "s", "<= 0.15 (aim 0.1)", lambda v: v <= 0.15),
    Headline("distance_after_trigger_m", "distance travelled after the trigger", None, "m",
             "info"),
    Headline("drift_after_release_m", "drift after the user lets go", 0.10, "m",
             "<= 0.10 (aim 0.03)", lambda v: v <= 0.10),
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
    m["drift_after_release_m"] = float(x[-1] - x[min(k, t.size - 1)])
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
    ctrl = lab.controller("dmp", vac_params=setup.vac, model=model, dmp_params=setup.dmp)
    rec = lab.run(
        ctrl, setup.user, tl, duration=config.duration, seed=config.seed,
        progress=sub_progress(progress, 0.5, 0.95, "stumble and release"),
        metadata={"experiment": "walker-emergency"},
    )  # fmt: skip
    accel = _base_accel_limit(lab.robot)
    metrics = emergency_metrics(rec, config, setup.dmp.f_z_lim, accel)
    notes = _notes(metrics, accel)
    fig = figs.fig11_emergency(
        rec, out_dir / "fig11_emergency.png", metrics["trigger_time_s"],
        metrics.get("stopped_time_s", math.nan), config.release_time,
    )  # fmt: skip
    notes.append(f"wall time {time.perf_counter() - wall:.1f} s")
    result = ExperimentResult(
        name="walker-emergency", metrics=metrics, series={"emergency": rec}, figures=[fig],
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


def _notes(m: dict, accel: float) -> list[str]:
    notes = []
    r = m.get("reaction_time_s", math.nan)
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
