"""Walker study metrics (issue 15's goal table), pure functions: arrays in, numbers out.

Signals: ``t`` (s), ``fx`` the handle force along the walking direction in the base frame (N,
positive = the user pushes; NaN on ticks without a sensor sample), ``vx`` the base speed along
it (m/s), ``x``/``y`` base positions (m), ``speed`` the base's planar speed (m/s). Power
``p = fx vx`` (W): positive when the user does work on the walker, negative when the walker
pulls the user (does work on them).
"""

from __future__ import annotations

import math

import numpy as np

#: Base speed (m/s) below which the walker counts as standing still.
STILL_SPEED = 0.01


def _window(t, *cols, t_from=-math.inf, t_to=math.inf):
    t = np.asarray(t, dtype=float)
    arrs = [np.asarray(c, dtype=float) for c in cols]
    ok = (t >= t_from) & (t <= t_to)
    for a in arrs:
        ok &= np.isfinite(a)
    return t[ok], [a[ok] for a in arrs]


def effort_terms(t, fx, vx, t_from: float = -math.inf, t_to: float = math.inf) -> dict:
    """The user's effort over ``[t_from, t_to]``.

    Returns ``force_mean_abs`` (mean |fx|, N), ``power_peak_abs`` (max |fx vx|, W: power spent
    being pulled counts), ``work_positive`` (J, the user's positive work, integral of
    max(p, 0)), ``work_pull`` (J, the walker's work on the user, integral of max(-p, 0)),
    ``force_min`` (N, the most negative handle force), ``duration`` (s). NaN without samples.
    """
    tt, (f, v) = _window(t, fx, vx, t_from=t_from, t_to=t_to)
    if tt.size < 2:
        return dict.fromkeys(
            ("force_mean_abs", "power_peak_abs", "work_positive", "work_pull", "force_min"),
            math.nan,
        ) | {"duration": 0.0}
    p = f * v
    return {
        "force_mean_abs": float(np.mean(np.abs(f))),
        "power_peak_abs": float(np.max(np.abs(p))),
        "work_positive": float(np.trapezoid(np.maximum(p, 0.0), tt)),
        "work_pull": float(np.trapezoid(np.maximum(-p, 0.0), tt)),
        "force_min": float(np.min(f)),
        "duration": float(tt[-1] - tt[0]),
    }


def _red(before: float, after: float) -> float:
    if not (math.isfinite(before) and math.isfinite(after)) or before == 0.0:
        return math.nan
    return float(1.0 - after / before)


def assistance(vac: dict, dmp: dict) -> dict:
    """Issue 15's effort metrics of an assisted run (``dmp``) against the VAC baseline
    (``vac``), both :func:`effort_terms` over the same time window (equal time, not distance).

    ``force_reduction`` = 1 - mean|f|_dmp / mean|f|_vac; ``power_peak_reduction`` from the peaks
    of |f v|; ``work_reduction`` from the user's positive work; ``pull_work_fraction`` = the
    walker's work on the user in the assisted run over the VAC's positive work; ``pull_min_N``
    = the assisted run's most negative handle force.
    """
    return {
        "force_reduction": _red(vac["force_mean_abs"], dmp["force_mean_abs"]),
        "power_peak_reduction": _red(vac["power_peak_abs"], dmp["power_peak_abs"]),
        "work_reduction": _red(vac["work_positive"], dmp["work_positive"]),
        "pull_work_fraction": (
            float(dmp["work_pull"] / vac["work_positive"])
            if vac["work_positive"] and math.isfinite(vac["work_positive"])
            else math.nan
        ),
        "pull_min_N": float(dmp["force_min"]),
    }


def interval_speeds(t, x, t_start: float, period: float) -> np.ndarray:
    """Mean speed (m/s, displacement / period) over the consecutive gait intervals
    ``[t_start + k T, t_start + (k + 1) T]`` that lie inside the recording, shape (n,)."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if not period > 0 or t.size < 2:
        return np.zeros(0)
    n = int(math.floor((t[-1] - t_start) / period + 1e-9))
    edges = t_start + period * np.arange(n + 1)
    edges = edges[edges >= t[0] - 1e-12]
    if edges.size < 2:
        return np.zeros(0)
    return np.diff(np.interp(edges, t, x)) / period


def speed_tracking_error(
    t, x, t_change: float, v_target: float, period: float, from_gait: int = 4
) -> float:
    """After an intent change at ``t_change`` to ``v_target`` (m/s): the mean over gaits
    ``from_gait``, ``from_gait + 1``, ... (1-based, gaits of ``period`` s from the change) of
    |gait mean speed - v_target| / v_target. NaN if the recording ends before gait
    ``from_gait`` does."""
    v = interval_speeds(t, x, t_change, period)[from_gait - 1 :]
    if v.size == 0 or v_target == 0:
        return math.nan
    return float(np.mean(np.abs(v - v_target)) / abs(v_target))


def first_still(t, speed, t_from: float, still: float = STILL_SPEED) -> float:
    """First time at or after ``t_from`` with ``speed < still`` (NaN if never)."""
    t = np.asarray(t, dtype=float)
    idx = np.flatnonzero((np.asarray(speed, dtype=float) < still) & (t >= t_from))
    return float(t[idx[0]]) if idx.size else math.nan


def reaction_time(t, speed, t_event: float, still: float = STILL_SPEED) -> float:
    """Seconds from ``t_event`` (the detector firing, or the stumble's onset) to the base
    measured still (NaN if it never stops, or the event never happened)."""
    if not math.isfinite(t_event):
        return math.nan
    return first_still(t, speed, t_event, still) - t_event


def drift_after(t, x, y, t_release: float) -> float:
    """Largest planar distance (m) of the base from where it was at ``t_release``, after it."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    after = t >= t_release
    if not after.any() or not math.isfinite(t_release):
        return math.nan
    x0, y0 = np.interp(t_release, t, x), np.interp(t_release, t, y)
    return float(np.max(np.hypot(x[after] - x0, y[after] - y0)))


def handle_drop(z) -> float:
    """How far (m) the handle sank below its height at the first sample (>= 0; the arm giving
    way under the user's lean, :mod:`wmm_assist.robot.support`); NaN without samples."""
    z = np.asarray(z, dtype=float)
    if z.size == 0 or not np.isfinite(z[0]):
        return math.nan
    return float(max(z[0] - np.nanmin(z), 0.0))


def rising_edges(flag, t=None, t_from: float = -math.inf, t_to: float = math.inf) -> int:
    """Number of False -> True transitions of ``flag`` inside ``[t_from, t_to]`` (a flag
    already True at the window's start does not count)."""
    f = np.asarray(flag, dtype=bool)
    if t is not None:
        tt = np.asarray(t, dtype=float)
        f = f[(tt >= t_from) & (tt <= t_to)]
    return int(np.count_nonzero(f[1:] & ~f[:-1])) if f.size > 1 else 0


def false_stops_per_gait(t, stop_flag, period: float, t_from: float, t_to: float) -> float:
    """Stops of the safety layer during normal walking (no event that warrants one) per gait
    cycle of ``period`` s over ``[t_from, t_to]``."""
    gaits = (t_to - t_from) / period
    if not gaits > 0:
        return math.nan
    return rising_edges(stop_flag, t, t_from, t_to) / gaits


def rel_error(value: float, truth: float) -> float:
    """|value - truth| / |truth| (NaN if truth is 0 or a value is not finite)."""
    if not (math.isfinite(value) and math.isfinite(truth)) or truth == 0:
        return math.nan
    return float(abs(value - truth) / abs(truth))


def resume_overshoot(t, vx, t_resume: float, v_intended: float, t_to: float = math.inf) -> float:
    """``max(0, max vx / v_intended - 1)`` over ``[t_resume, t_to]``: how far the walker
    surges past the user's intended speed after a resume (NaN without samples)."""
    tt, (v,) = _window(t, vx, t_from=t_resume, t_to=t_to)
    if tt.size == 0 or v_intended <= 0:
        return math.nan
    return float(max(0.0, np.max(v) / v_intended - 1.0))


def walked_period(recordings) -> float:
    """The mean period (s) of the gait cycles the simulated person completed in ``recordings``
    (each with columns ``t`` and ``user_gait_cycle``): the time from each walk's first to its
    last cycle start, over the number of cycles between them, pooled. It is the reference an
    estimator from those walks can reach: the person's true mean period differs from it by
    their own walk-to-walk and stride-to-stride variability. NaN if no walk has two starts."""
    total, cycles = 0.0, 0
    for rec in recordings:
        t = np.asarray(rec["t"], dtype=float)
        starts = np.flatnonzero(np.diff(np.asarray(rec["user_gait_cycle"], dtype=float)) > 0) + 1
        if starts.size > 1:
            total += float(t[starts[-1]] - t[starts[0]])
            cycles += starts.size - 1
    return total / cycles if cycles else math.nan
