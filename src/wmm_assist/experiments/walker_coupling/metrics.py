"""Fig 6 metrics (pure): the mean speed before and after the lean, per controller."""

from __future__ import annotations

from collections.abc import Mapping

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
    recording (keyed by controller name) and ``arm_rate_max_radps`` over all of them."""
    metrics: dict[str, float] = {}
    for name, rec in recs.items():
        for key, value in speed_change(rec, before, after).items():
            metrics[f"{name}_{key}"] = value
    metrics["arm_rate_max_radps"] = max(arm_rates_max(r) for r in recs.values())
    return metrics
