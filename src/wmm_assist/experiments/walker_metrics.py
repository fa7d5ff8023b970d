"""Pure metrics shared by the walker experiments (Figs 6-11): recordings in, numbers out.

No simulation, no file IO. A recording is anything indexable by column name (a
:class:`~wmm_assist.io.recording.Recording`, or a dict of equal-length arrays) with, where used:
``t`` (s), ``base_x`` (m, world x), ``base_vx`` (m/s), ``ctrl_fx_base`` (N, F/T sensor in the
base frame; NaN on ticks without a sample) and ``cmd_joint_1..7`` (rad/s).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import RecordingError

#: Base speed (m/s) below which the walker counts as standing still.
STILL_SPEED = 0.01


def window_speed(rec, t0: float, t1: float) -> float:
    """Mean base speed along x over ``[t0, t1]`` (m/s): displacement / duration.

    Returns NaN when the window is empty (``t0 >= t1``) or not inside the recording's time span.
    """
    t = np.asarray(rec["t"], dtype=float)
    x = np.asarray(rec["base_x"], dtype=float)
    if t.size == 0 or not (t[0] <= t0 < t1 <= t[-1] + 1e-9):
        return math.nan
    return float((np.interp(t1, t, x) - np.interp(t0, t, x)) / (t1 - t0))


def relative_change(before: float, after: float) -> float:
    """``(after - before) / before``; NaN when ``before`` is 0 (NaN inputs give NaN)."""
    return (after - before) / before if before else math.nan


def arm_rates_max(rec) -> float:
    """Largest |commanded arm joint rate| in a run (rad/s); 0 for a base-only walker.

    NaN when a command column holds NaN (a NaN command must not hide behind a max).

    Raises
    ------
    RecordingError
        The recording has no rows.
    """
    cols = [np.asarray(rec[f"cmd_joint_{i}"], dtype=float) for i in range(1, 8)]
    if cols[0].size == 0:
        raise RecordingError("arm_rates_max: the recording has no rows")
    return float(np.max(np.abs(np.column_stack(cols))))


def effort(rec, t_from: float = 0.0) -> dict[str, float]:
    """The user's effort from the F/T sensor: base-frame push ``f_x`` (N), the power
    ``p = f_x v_x`` (W) with ``v_x`` the base speed along x, and the work ``int p dt`` (J).

    Rows before ``t_from`` and rows without a sensor sample (NaN ``f_x``) are left out of the
    force, power and work; ``distance``, ``duration`` and ``speed_mean`` (distance over the
    whole recording's time span) use every row.

    Returns
    -------
    dict
        ``force_mean`` (mean |f_x|), ``force_signed_mean``, ``force_peak`` (max f_x),
        ``force_min``, ``power_peak`` (max p), ``work`` (signed, trapezoid), ``work_positive``
        (p > 0 only), ``distance`` (m), ``duration`` (s, of the rows used), ``speed_mean`` (m/s).

    Raises
    ------
    RecordingError
        Fewer than two rows, or no sensor sample at or after ``t_from``.
    """
    t_all = np.asarray(rec["t"], dtype=float)
    x_all = np.asarray(rec["base_x"], dtype=float)
    if t_all.size < 2 or not t_all[-1] > t_all[0]:
        raise RecordingError("effort: the recording needs at least two rows spanning time > 0")
    fx = np.asarray(rec["ctrl_fx_base"], dtype=float)
    v = np.asarray(rec["base_vx"], dtype=float)
    ok = np.isfinite(fx) & (t_all >= t_from)
    if not ok.any():
        raise RecordingError(f"effort: no sensor sample (finite ctrl_fx_base) at t >= {t_from} s")
    t, fx, v = t_all[ok], fx[ok], v[ok]
    p = fx * v
    return {
        "force_mean": float(np.mean(np.abs(fx))),
        "force_signed_mean": float(np.mean(fx)),
        "force_peak": float(np.max(fx)),
        "force_min": float(np.min(fx)),
        "power_peak": float(np.max(p)),
        "work": float(np.trapezoid(p, t)),
        "work_positive": float(np.trapezoid(np.maximum(p, 0.0), t)),
        "distance": float(x_all[-1] - x_all[0]),
        "duration": float(t[-1] - t[0]),
        "speed_mean": float((x_all[-1] - x_all[0]) / (t_all[-1] - t_all[0])),
    }


def reduction(before: float, after: float) -> float:
    """Relative reduction ``1 - after / before`` (NaN when ``before`` is 0 or not finite)."""
    if not (math.isfinite(before) and math.isfinite(after)) or before == 0.0:
        return math.nan
    return float(1.0 - after / before)


def first_time(t: np.ndarray, mask: np.ndarray, t_from: float = -math.inf) -> float:
    """First time at or after ``t_from`` where ``mask`` holds (NaN if never, or if empty)."""
    t = np.asarray(t, dtype=float)
    idx = np.flatnonzero(np.asarray(mask, dtype=bool) & (t >= t_from))
    return float(t[idx[0]]) if idx.size else math.nan


def stats(values) -> dict[str, float]:
    """``min``, ``max`` and ``mean`` of a non-empty sequence of numbers.

    Raises
    ------
    ValueError
        ``values`` is empty.
    """
    vals = [float(v) for v in values]
    if not vals:
        raise ValueError("stats: no values")
    return {"min": min(vals), "max": max(vals), "mean": sum(vals) / len(vals)}
