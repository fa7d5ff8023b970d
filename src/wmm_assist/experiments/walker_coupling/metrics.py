"""Fig 6 metrics (pure): the mean speed before and after the lean, per controller."""

from __future__ import annotations

from collections.abc import Mapping

from ...study.metrics_walker import effort_terms
from ..walker_metrics import arm_rates_max, relative_change, window_speed


def speed_change(rec, before: tuple[float, float], after: tuple[float, float]) -> dict:
    """Mean base speed (m/s) over the ``before`` and ``after`` windows (s) and its relative
    change; keys ``speed_before_mps``, ``speed_after_mps``, ``speed_change`` (NaN for a window
    outside the recording, or a zero speed before)."""
    v0 = window_speed(rec, *before)
    v1 = window_speed(rec, *after)
    return {"speed_before_mps": v0, "speed_after_mps": v1, "speed_change": relative_change(v0, v1)}


def coupling_metrics(
    recs: Mapping[str, object], before: tuple[float, float], after: tuple[float, float]
) -> dict[str, float]:
    """``{name}_speed_before_mps``, ``{name}_speed_after_mps``, ``{name}_speed_change`` per
    recording (keyed by controller name), the user's effort per run (issue 15's definitions,
    :func:`~wmm_assist.study.metrics_walker.effort_terms`: ``{name}_force_mean_abs_N``,
    ``{name}_power_peak_abs_W``, ``{name}_work_positive_J``, ``{name}_work_pull_J``,
    ``{name}_pull_min_N``, ``{name}_distance_m``, ``{name}_duration_s``) and
    ``arm_rate_max_radps`` over all of them."""
    metrics: dict[str, float] = {}
    for name, rec in recs.items():
        for key, value in speed_change(rec, before, after).items():
            metrics[f"{name}_{key}"] = value
        if "ctrl_fx_base" not in rec or "base_vx" not in rec:
            continue
        e = effort_terms(rec["t"], rec["ctrl_fx_base"], rec["base_vx"])
        for key, out in (("force_mean_abs", "force_mean_abs_N"),
                         ("power_peak_abs", "power_peak_abs_W"),
                         ("work_positive", "work_positive_J"), ("work_pull", "work_pull_J"),
                         ("force_min", "pull_min_N"), ("duration", "duration_s")):  # fmt: skip
            metrics[f"{name}_{out}"] = float(e[key])
        x = rec["base_x"]
        metrics[f"{name}_distance_m"] = float(x[-1] - x[0])
    metrics["arm_rate_max_radps"] = max(arm_rates_max(r) for r in recs.values())
    return metrics
