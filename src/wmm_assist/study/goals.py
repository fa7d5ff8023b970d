"""The goal tables of issues 15 (walker) and 16 (co-manipulation), as :class:`~.spec.Goal`
lines: what the studies' reports draw and check (summary.json keys)."""

from __future__ import annotations

from .spec import Goal

WALKER_GOALS = (
    Goal("force_reduction", "median", ">=", 0.575),
    Goal("force_reduction", "p10", ">=", 0.40),
    Goal("power_peak_reduction", "median", ">=", 0.54),
    Goal("power_peak_reduction", "p10", ">=", 0.35),
    Goal("work_reduction", "median", ">=", 0.65),
    Goal("work_reduction", "p10", ">=", 0.45),
    Goal("pull_work_fraction", "max", "<=", 0.05),
    Goal("pull_min_N", "min", ">=", -10.0, "N"),
    Goal("loop_phase_margin_deg", "min", ">=", 45.0, "deg"),
    Goal("speed_tracking_error", "p90", "<=", 0.10),
    Goal("reaction_time_s", "p99", "<=", 0.10, "s"),
    Goal("reaction_time_s", "max", "<=", 0.15, "s"),
    Goal("reaction_from_onset_s", "p99", "<=", 0.20, "s"),
    Goal("drift_after_release_m", "max", "<=", 0.10, "m"),
    Goal("false_stops_per_gait", "mean", "<=", 0.001),
    Goal("gait_period_rel_error", "max", "<=", 0.05),
    Goal("resume_speed_overshoot_rel", "max", "<=", 0.20),
)

COMANIP_GOALS = (
    Goal("target_error_max_rel", "p90", "<=", 0.05),
    Goal("target_error_max_rel", "max", "<=", 0.07),
    Goal("target_error_max_rel", "median", "<=", 0.02),
    Goal("force_mae_rel", "p90", "<=", 0.0835),
    Goal("velocity_mae_rel", "p90", "<=", 0.121),
    Goal("step_boundary_error_s", "p95", "<=", 0.2, "s"),
    Goal("reached_by_skill", "mean", ">=", 0.99),
)
