"""Lift / carry / lower: the three steps and the automatic split of a demonstration."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.errors import ParameterError, RecordingError
from ...core.validation import in_range, nonnegative, positive
from ...io.recording import Recording

STEPS = ("lift", "carry", "lower")
"""The three manipulation steps, in order (the paper's i = 1, 2, 3)."""


@dataclass(frozen=True)
class SplitParams:
    """Thresholds of :func:`split_demonstration` (SI units).

    Attributes
    ----------
    smooth : float
        Width of the centred moving average on the tool velocities, s.
    vertical_on, horizontal_on : float
        m/s; a step's core is where the vertical speed (lift, lower) or the horizontal speed
        (carry) exceeds this for at least ``min_duration``.
    fraction : float
        The step's onset and offset are where its speed falls to this fraction of its peak
        (the 5 %-of-peak movement criterion of the ground truth, docs/equations.md).
    noise_k : float
        The onset/offset threshold is never below ``noise_k`` times the noise floor (the std
        of the smoothed speed's noise, estimated from the sample-to-sample differences).
    min_duration : float
        s; shorter cores are ignored (the start-up settling of the arm).
    lower_share : float
        The lower is the last downward core whose drop is at least this share of the largest.
    """

    smooth: float = 0.2
    vertical_on: float = 0.02
    horizontal_on: float = 0.05
    fraction: float = 0.05
    noise_k: float = 4.0
    min_duration: float = 0.5
    lower_share: float = 0.7

    def __post_init__(self):
        nonnegative("smooth", self.smooth)
        positive("vertical_on", self.vertical_on)
        positive("horizontal_on", self.horizontal_on)
        in_range("fraction", self.fraction, 0.0, 0.5, low_open=True)
        nonnegative("noise_k", self.noise_k)
        nonnegative("min_duration", self.min_duration)
        in_range("lower_share", self.lower_share, 0.0, 1.0)


@dataclass(frozen=True)
class StepSplit:
    """Sample ranges ``[start, stop)`` and times (s) of the three steps of one recording."""

    lift: tuple[int, int]
    carry: tuple[int, int]
    lower: tuple[int, int]
    times: dict

    def bounds(self, step: str) -> tuple[int, int]:
        if step not in STEPS:
            raise ParameterError("step", step, f"one of {list(STEPS)}")
        return getattr(self, step)


def _velocity(rec: Recording, axis: str) -> np.ndarray:
    name = f"tool_v{axis}"
    if name in rec:
        return np.asarray(rec[name], dtype=float)
    return np.gradient(np.asarray(rec[f"tool_{axis}"], dtype=float), np.asarray(rec["t"]))


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    if n <= 1:
        return x
    kernel = np.ones(n) / n
    pad = n // 2
    xp = np.pad(x, (pad, n - 1 - pad), mode="edge")
    return np.convolve(xp, kernel, mode="valid")


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    m = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))


def _noise_std(v: np.ndarray, n: int) -> float:
    """Std of white noise on ``v`` after an ``n``-sample moving average: from the median
    absolute sample-to-sample difference (a smooth motion barely changes between samples)."""
    d = np.diff(v)
    sigma = 1.4826 * float(np.median(np.abs(d - np.median(d)))) / np.sqrt(2.0)
    return sigma / np.sqrt(max(n, 1))


def _crossing(t: np.ndarray, s: np.ndarray, thr: float, i: int, step: int) -> tuple[float, int]:
    """Walk from the peak sample ``i`` by ``step`` (+-1) while ``s > thr``; the crossing time
    (linearly interpolated) and the last sample above the threshold."""
    j = i
    while 0 <= j + step < s.size and s[j + step] > thr:
        j += step
    k = j + step
    if not 0 <= k < s.size:
        return float(t[j]), j
    w = (s[j] - thr) / (s[j] - s[k]) if s[j] != s[k] else 0.0
    return float(t[j] + w * (t[k] - t[j])), j


def _minjerk_phase(level: float) -> float:
    """Phase s in [0, 0.5) where a minimum-jerk speed is ``level`` of its peak."""
    return 0.5 * (1.0 - float(np.sqrt(1.0 - np.sqrt(level))))


def split_demonstration(rec: Recording, params: SplitParams | None = None) -> StepSplit:
    """Split a demonstration into lift / carry / lower from the measured tool motion.

    Uses only what the robot measures: the tool position and velocity (``tool_x..z``,
    ``tool_vx..vz``; velocities by differentiation when absent), world frame, z up.

    1. Cores: intervals of at least ``min_duration`` where the smoothed vertical velocity
       exceeds ``+vertical_on`` (up) or ``-vertical_on`` (down), or the horizontal speed
       exceeds ``horizontal_on``. The carry is the horizontal core of largest horizontal
       travel; the lift the upward core of largest rise that begins before the carry's peak;
       the lower the last downward core beginning after the carry's core begins whose drop
       is at least ``lower_share`` of the largest such drop.
    2. Each step's speed: the vertical velocity (lift), minus it (lower), the horizontal
       velocity along the carry core's chord (carry), smoothed over ``smooth`` s.
    3. Onset and offset: from the step's peak speed, backward and forward to where the speed
       falls to ``max(fraction * peak, noise_k * noise)`` (hysteresis: the step is entered by
       its core and left at the low threshold; a pause, where the speed stays below the
       threshold, belongs to neither step). Where the noise floor sets the threshold, the
       crossings are moved out to the ``fraction`` level along a minimum-jerk speed profile.
       Steps may overlap when one begins before the
       previous has settled.

    Raises
    ------
    RecordingError
        Missing columns, or one of the steps is not found.
    """
    params = params or SplitParams()
    for name in ("t", "tool_x", "tool_y", "tool_z"):
        rec[name]  # raises RecordingError naming the column
    t = np.asarray(rec["t"], dtype=float)
    if t.size < 10:
        raise RecordingError(f"recording has {t.size} rows: too short to split")
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(params.smooth / dt)))
    raw = {ax: _velocity(rec, ax) for ax in "xyz"}
    v = {ax: _smooth(raw[ax], n) for ax in "xyz"}
    vz, vh = v["z"], np.hypot(v["x"], v["y"])
    min_len = max(1, int(round(params.min_duration / dt)))

    def cores(mask, signal):
        out = []
        for a, b in _intervals(mask):
            if b - a >= min_len:
                out.append((a, b, float(np.sum(signal[a:b]) * dt)))
        return out

    carries = cores(vh > params.horizontal_on, vh)
    if not carries:
        raise RecordingError(f"{_label(rec)}: no carry (horizontal motion) found")
    ca, cb, _ = max(carries, key=lambda c: c[2])
    c_peak = ca + int(np.argmax(vh[ca:cb]))
    ups = [c for c in cores(vz > params.vertical_on, vz) if c[0] < c_peak]
    if not ups:
        raise RecordingError(f"{_label(rec)}: no lift (upward tool motion) before the carry")
    downs = [c for c in cores(vz < -params.vertical_on, -vz) if c[0] > ca]
    if not downs:
        raise RecordingError(f"{_label(rec)}: no lower (downward tool motion) after the carry")
    lift_c = max(ups, key=lambda c: c[2])
    # the lower sets the object down: the last large downward core (a dip while carrying,
    # before the object is lowered, is not the lower)
    big = max(c[2] for c in downs)
    lower_c = [c for c in downs if c[2] >= params.lower_share * big][-1]

    x, y = np.asarray(rec["tool_x"], dtype=float), np.asarray(rec["tool_y"], dtype=float)
    chord = np.array([x[cb - 1] - x[ca], y[cb - 1] - y[ca]])
    u = chord / max(float(np.linalg.norm(chord)), 1e-12)
    signals = {
        "lift": (vz, raw["z"], lift_c),
        "carry": (u[0] * v["x"] + u[1] * v["y"], u[0] * raw["x"] + u[1] * raw["y"], (ca, cb)),
        "lower": (-vz, -raw["z"], lower_c),
    }
    ranges, times = {}, {}
    for step, (speed, speed_raw, core) in signals.items():
        i = core[0] + int(np.argmax(speed[core[0] : core[1]]))
        peak = float(speed[i])
        thr = max(params.fraction * peak, params.noise_k * _noise_std(speed_raw, n))
        t0, a = _crossing(t, speed, thr, i, -1)
        t1, b = _crossing(t, speed, thr, i, +1)
        if thr > params.fraction * peak and thr < peak:
            # the noise floor raised the threshold: move the crossings out to the fraction
            # level along a minimum-jerk speed profile (16 s^2 (1 - s)^2 of the peak)
            s_h, s_f = _minjerk_phase(thr / peak), _minjerk_phase(params.fraction)
            shift = (s_h - s_f) * (t1 - t0) / (1.0 - 2.0 * s_h)
            t0, t1 = t0 - shift, t1 + shift
            a = max(int(np.searchsorted(t, t0)), 0)
            b = min(int(np.searchsorted(t, t1, side="right")) - 1, t.size - 1)
        ranges[step], times[step] = (a, b + 1), (t0, t1)
    return StepSplit(ranges["lift"], ranges["carry"], ranges["lower"], times)


def _label(rec: Recording) -> str:
    return f"recording {rec.path}" if getattr(rec, "path", None) else "recording"
