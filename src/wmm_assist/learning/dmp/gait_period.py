"""The gait period of a walker recording and the gait boundaries at that period.

Method (docs/equations.md, "Gait period and segmentation"):

1. **Steady part.** A walk starts from standstill; the start transient (the walker accelerating
   to the person's speed) is not a gait. The steady part starts when the velocity first reaches
   ``steady_level`` times its median over the second half of the recording.
2. **Detrend.** A least-squares line is removed from the steady part (a slow speed drift, e.g.
   a walker still settling or fatigue, otherwise dominates the correlation at long lags).
3. **Period.** The normalised square difference function (NSDF) of McLeod & Wyvill (2005,
   "A smarter way to find pitch", Proc. ICMC) ``n(tau) = 2 r(tau) / m(tau)``, with
   ``r(tau) = sum_j x_j x_{j+tau}`` and ``m(tau) = sum_j (x_j^2 + x_{j+tau}^2)``, is in
   [-1, 1] at every lag (unlike the biased autocorrelation, which shrinks with the lag and
   so lets noise or a drift decide between the period and its multiples). Its key maxima (the
   highest point between a positive-going and the next negative-going zero crossing) with a lag
   in ``[min_period, max_period]`` are candidates; the period is the **smallest-lag** key
   maximum reaching ``harmonic_ratio`` times the highest one (a multiple ``2T`` of the period
   scores about as high as ``T`` and is never chosen over it), refined by a parabola.
4. **Boundaries.** The velocity minus its moving average over exactly one period (removes the
   mean and any drift, keeps the gait), lightly smoothed; its minima (or maxima) at least
   0.6 periods apart and with a prominence of ``prominence`` times this signal's own 5-95 %
   range over the steady part (relative to the person's velocity swing, not to the start
   transient) are the boundaries. A gait is complete when it starts in the steady part and
   lasts within ``period_tolerance`` of the period.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import find_peaks

from ...core.errors import LearningError


def steady_start(v: np.ndarray, level: float) -> int:
    """Index where the steady part of a walk starts: the first sample whose velocity reaches
    ``level`` times the median of the recording's second half (0 if it never does; shape (n,))."""
    v = np.asarray(v, dtype=float)
    ref = float(np.median(v[v.size // 2 :]))
    if not ref > 0.0:
        return 0
    hit = np.flatnonzero(v >= level * ref)
    return int(hit[0]) if hit.size else 0


def nsdf(x: np.ndarray) -> np.ndarray:
    """Normalised square difference function of ``x`` (shape (n,)) for lags 0..n-1, in [-1, 1]."""
    x = np.asarray(x, dtype=float)
    n = x.size
    spec = np.fft.rfft(x, 2 * n)
    r = np.fft.irfft(spec * np.conj(spec), 2 * n)[:n]
    cs = np.concatenate([[0.0], np.cumsum(x * x)])
    lags = np.arange(n)
    m = cs[n - lags] + (cs[n] - cs[lags])
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(m > 0.0, 2.0 * r / m, 0.0)
    return out


def period_clarity(
    x: np.ndarray,
    dt: float,
    min_period: float,
    max_period: float,
    harmonic_ratio: float = 0.5,
    max_fraction: float = 0.5,
) -> tuple[float, float]:
    """Period (s) of a detrended signal ``x`` (shape (n,), uniform step ``dt`` s) from its NSDF,
    and its clarity: the NSDF at the chosen key maximum (in [-1, 1]; 1 for a signal that repeats
    exactly at that lag), McLeod & Wyvill's measure of how periodic the signal is.

    Lags are searched in ``[min_period, min(max_period, max_fraction * duration)]``; the
    smallest-lag key maximum within ``harmonic_ratio`` of the highest is taken (module doc).
    """
    n = x.size
    duration = n * dt
    if not np.std(x) > 0.0:
        raise LearningError("the signal is constant: no gait to detect")
    hi_t = min(max_period, max_fraction * duration)
    lo = max(1, int(math.floor(min_period / dt)))
    hi = min(n - 2, int(math.ceil(hi_t / dt)))
    if hi <= lo:
        raise LearningError(
            f"the steady part of the recording ({duration:.2f} s) is too short to find a period"
            f" >= {min_period} s (it must last at least {min_period / max_fraction:.2f} s)"
        )
    d = nsdf(x)
    keys = _key_maxima(d, lo, hi)
    if not keys:
        raise LearningError(f"no periodic gait found with a period in [{min_period}, {hi_t:.2f}] s")
    best = max(d[k] for k in keys)
    k = next(k for k in keys if d[k] >= harmonic_ratio * best)
    return float((k + _parabola(d[k - 1], d[k], d[k + 1])) * dt), float(d[k])


def _key_maxima(d: np.ndarray, lo: int, hi: int) -> list[int]:
    """Key maxima of the NSDF ``d`` with a lag in [lo, hi]: the highest sample of each positive
    lobe (between a positive-going and the next negative-going zero crossing), the lobe
    starting after the first negative-going crossing (lag 0's own lobe is not a period)."""
    neg = np.flatnonzero((d[:-1] > 0.0) & (d[1:] <= 0.0))
    if neg.size == 0:
        return []
    keys = []
    i = int(neg[0]) + 1
    n = d.size
    while i < n - 1:
        pos = np.flatnonzero(d[i:] > 0.0)
        if pos.size == 0:
            break
        a = i + int(pos[0])
        end = np.flatnonzero(d[a:] <= 0.0)
        b = a + int(end[0]) if end.size else n - 1
        k = a + int(np.argmax(d[a:b]))
        if 0 < k < n - 1 and lo <= k <= hi and d[k] >= d[k - 1] and d[k] >= d[k + 1]:
            keys.append(k)
        if a > hi:
            break
        i = b + 1
    return keys


def find_boundaries(
    t: np.ndarray,
    v: np.ndarray,
    period: float,
    i0: int,
    *,
    boundary: str,
    smooth: float,
    prominence: float,
    tolerance: float,
) -> np.ndarray:
    """Complete gaits ``(start, end)`` (s), shape (k, 2), of the velocity ``v`` at ``period``
    (module doc, step 4); ``i0`` is the index where the steady part starts."""
    dt = t[1] - t[0]
    sign = 1.0 if boundary == "max" else -1.0
    y = sign * (v - moving_average(v, max(1, int(round(period / dt)))))
    w = max(1, int(round(smooth * period / dt)) | 1)
    if w > 1:
        y = moving_average(y, w)
    steady = y[i0:]
    span = float(np.percentile(steady, 95) - np.percentile(steady, 5)) if steady.size else 0.0
    if not span > 0.0:
        return np.empty((0, 2))
    idx, _ = find_peaks(y, distance=max(1, int(0.6 * period / dt)), prominence=prominence * span)
    idx = idx[(idx > 0) & (idx < y.size - 1)]
    tb = np.array([t[k] + dt * _parabola(y[k - 1], y[k], y[k + 1]) for k in idx])
    if tb.size < 2:
        return np.empty((0, 2))
    d = np.diff(tb)
    ok = (np.abs(d - period) <= tolerance * period) & (tb[:-1] >= t[i0])
    return np.column_stack([tb[:-1][ok], tb[1:][ok]])


def moving_average(y: np.ndarray, w: int) -> np.ndarray:
    """Centred moving average of ``y`` over ``w`` samples (odd-rounded), edges padded."""
    w = w | 1
    if w <= 1:
        return np.asarray(y, dtype=float)
    pad = w // 2
    return np.convolve(np.pad(y, pad, mode="edge"), np.ones(w) / w, mode="valid")


def _parabola(a: float, b: float, c: float) -> float:
    """Offset in (-0.5, 0.5) samples of the vertex of the parabola through (-1,a),(0,b),(1,c)."""
    den = a - 2.0 * b + c
    if den == 0.0:
        return 0.0
    return float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))
