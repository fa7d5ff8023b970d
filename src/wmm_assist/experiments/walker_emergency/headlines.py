"""What the report shows for Fig 11: headline rows and notes (prose that reads the metrics)."""

from __future__ import annotations

import math

from ..base import Headline

HEADLINES: list[Headline] = [
    Headline("reaction_time_s", "emergency reaction time (f_z threshold -> standing still)",
             0.15, "s", "<= 0.15 (aim 0.1)", lambda v: v <= 0.15),
    Headline("distance_after_trigger_m", "distance travelled after the trigger", None, "m",
             "info"),
    Headline("drift_after_release_m", "drift after the user lets go", 0.10, "m",
             "<= 0.10 (aim 0.03)", lambda v: v <= 0.10),
    Headline("drift_sweep_max_m", "worst drift over the release-time sweep", 0.10, "m",
             "<= 0.10", lambda v: v <= 0.10),
    Headline("stop_latched", "the emergency stop stays latched until the re-grip reset",
             None, "", "true", lambda v: v == 1.0),
    Headline("resume_speed_overshoot_rel",
             "speed overshoot after the reset (relative to the walking speed)", None, "",
             "<= 0.20", lambda v: v <= 0.20),
    Headline("resume_min_force_N", "lowest handle force after the reset (pull)", None, "N",
             ">= -10", lambda v: v >= -10.0),
    Headline("reaction_time_barrier_only_s",
             "paper-literal: reaction time, DMP barrier alone (no brake)", 0.15, "s",
             "<= 0.15 (paper)", lambda v: v <= 0.15, variant=True),
    Headline("reaction_time_paper_release_s",
             "paper-literal: reaction time, literal release (g frozen)", 0.15, "s",
             "<= 0.15 (paper)", lambda v: v <= 0.15, variant=True),
    Headline("drift_after_release_paper_m",
             "paper-literal: drift after release, literal release (g frozen)", 0.10, "m",
             "<= 0.10 (paper)", lambda v: v <= 0.10, variant=True),
]  # fmt: skip


def notes(m: dict, accel: float) -> list[str]:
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
