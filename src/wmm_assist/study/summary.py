"""The study's summary: per-metric statistics over the population, and the goals checked.

For each metric (every float column of ``results.parquet``), over the non-NaN values of the
rows with ``status == "ok"`` of the scenarios that report the metric: ``median``, ``mean``,
``p10``, ``p90``, ``p95``, ``p99`` (numpy's linear interpolation between order statistics; an
interpolation that touches an infinite value is that infinity), ``min``, ``max``, ``n`` (values
used), ``n_inf`` (of them infinite: e.g. the target error of a step that never ended, which must
fail a "max" goal, not vanish from it) and ``n_nan`` (rows where the metric is NaN, i.e.
undefined for that person).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pyarrow as pa

from .spec import RESERVED, Goal

PERCENTILES = {"p10": 10.0, "p90": 90.0, "p95": 95.0, "p99": 99.0}


def metric_stats(values: Sequence[float] | np.ndarray) -> dict[str, float | int]:
    """Statistics of the non-NaN entries of ``values``, infinities included (module docstring;
    NaN statistics and ``n = 0`` if none)."""
    x = np.asarray(values, dtype=float)
    used = np.sort(x[~np.isnan(x)])
    out: dict[str, float | int] = {}
    if used.size == 0:
        for key in ("median", "mean", *PERCENTILES, "min", "max"):
            out[key] = math.nan
    else:
        out["median"] = _quantile(used, 50.0)
        with np.errstate(invalid="ignore"):  # +inf and -inf together: NaN, undefined
            out["mean"] = float(np.mean(used))
        for key, q in PERCENTILES.items():
            out[key] = _quantile(used, q)
        out["min"] = float(used[0])
        out["max"] = float(used[-1])
    out["n"] = int(used.size)
    out["n_inf"] = int(np.count_nonzero(np.isinf(used)))
    out["n_nan"] = int(np.count_nonzero(np.isnan(x)))
    return out


def _quantile(sorted_values: np.ndarray, q: float) -> float:
    """numpy's linear percentile of sorted values, with inf where it touches an infinity."""
    pos = q / 100.0 * (sorted_values.size - 1)
    lo, hi = sorted_values[math.floor(pos)], sorted_values[math.ceil(pos)]
    if math.isinf(lo) or math.isinf(hi):
        return float(lo if math.isinf(lo) else hi)
    return float(np.percentile(sorted_values, q))


def metric_names(results: pa.Table) -> list[str]:
    """The metric columns of a results table, in table order."""
    return [n for n in results.column_names if n not in RESERVED]


def summarize(
    results: pa.Table,
    goals: Sequence[Goal] = (),
    extra: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The summary dict: ``{metric: stats, ..., "n_people", "n_failed_people", "goals", **extra}``."""
    status = np.asarray(results.column("status").to_pylist(), dtype=object)
    ok = status == "ok"
    person = np.asarray(results.column("person").to_numpy())
    scenario = np.asarray(results.column("scenario").to_pylist(), dtype=object)
    out: dict[str, Any] = {}
    for name in metric_names(results):
        col = results.column(name).to_numpy(zero_copy_only=False).astype(float)
        # the rows of the scenarios that report this metric (a finite value for someone)
        reports = np.isin(scenario, np.unique(scenario[ok & np.isfinite(col)]))
        out[name] = metric_stats(col[ok & reports])
    out["n_people"] = int(np.unique(person).size)
    out["n_failed_people"] = int(np.unique(person[~ok]).size)
    out["goals"] = check_goals(out, goals)
    out.update(extra or {})
    return out


def check_goals(summary: Mapping[str, Any], goals: Sequence[Goal]) -> list[dict[str, Any]]:
    """Each goal with the actual statistic and whether it is met (``null`` when the metric is
    not computed by this study)."""
    out = []
    for g in goals:
        stats = summary.get(g.metric)
        actual = stats.get(g.stat, math.nan) if isinstance(stats, Mapping) else math.nan
        out.append(
            {
                "metric": g.metric,
                "stat": g.stat,
                "op": g.op,
                "value": g.value,
                "actual": None if math.isnan(actual) else actual,  # inf stays (null in JSON)
                "met": g.met(actual) if isinstance(stats, Mapping) and stats["n"] else None,
            }
        )
    return out


def json_safe(obj: Any) -> Any:
    """Replace NaN/inf by ``None`` so the summary is strict JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    return obj
