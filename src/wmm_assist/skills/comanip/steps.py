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
        Width of the moving-average filter on the velocities, s.
    vertical_on, horizontal_on : float
        m/s; a step is detected where the vertical speed (lift, lower) or the horizontal speed
        (carry) exceeds this.
    edge_fraction, end_fraction : float
        The detected interval is extended backward while the speed stays above
        ``edge_fraction`` of the interval's peak speed, and forward while it stays above
        ``end_fraction`` of it (hysteresis: the "off" thresholds are low; the end one is
        higher because a step ends with a slow settling creep, the onset is crisp).
    min_duration : float
        s; shorter detections are ignored.
    """

    smooth: float = 0.05
    vertical_on: float = 0.02
    horizontal_on: float = 0.05
    edge_fraction: float = 0.01
    end_fraction: float = 0.01
    min_duration: float = 0.5

    def __post_init__(self):
        nonnegative("smooth", self.smooth)
        positive("vertical_on", self.vertical_on)
        positive("horizontal_on", self.horizontal_on)
        in_range("edge_fraction", self.edge_fraction, 0.0, 0.5, low_open=True)
        in_range("end_fraction", self.end_fraction, 0.0, 0.5, low_open=True)
        nonnegative("min_duration", self.min_duration)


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


def _grow(speed: np.ndarray, a: int, b: int, low: float, high: float) -> tuple[int, int]:
    while a > 0 and speed[a - 1] > low:
        a -= 1
    while b < speed.size and speed[b] > high:
        b += 1
    return a, b


def split_demonstration(rec: Recording, params: SplitParams | None = None) -> StepSplit:
    """Split a demonstration into lift / carry / lower from the tool velocity.

    The lift is the first interval of upward vertical speed above ``vertical_on`` (lasting at
    least ``min_duration``), the carry the first interval of horizontal speed above
    ``horizontal_on`` after it, the lower the first downward vertical interval after the carry.
    Each is then grown outward while the speed exceeds ``edge_fraction`` of its peak (so the
    boundaries sit at the motion's onset and end, not at the detection threshold).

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
    vz = _smooth(_velocity(rec, "z"), n)
    vh = _smooth(np.hypot(_velocity(rec, "x"), _velocity(rec, "y")), n)
    min_len = int(round(params.min_duration / dt))

    def core(speed, mask, after):
        for a, b in _intervals(mask):
            if a >= after and b - a >= min_len:
                return a, b
        return None

    def grow(speed, c):
        peak = float(speed[c[0] : c[1]].max())
        return _grow(speed, c[0], c[1], params.edge_fraction * peak, params.end_fraction * peak)

    avz = np.abs(vz)
    lift_c = core(avz, (vz > 0) & (avz > params.vertical_on), 0)
    if lift_c is None:
        raise RecordingError(f"{_label(rec)}: no lift (upward tool motion) found")
    carry_c = core(vh, vh > params.horizontal_on, lift_c[1])
    if carry_c is None:
        raise RecordingError(f"{_label(rec)}: no carry (horizontal motion) after the lift")
    lower_c = core(avz, (vz < 0) & (avz > params.vertical_on), carry_c[1])
    if lower_c is None:
        raise RecordingError(f"{_label(rec)}: no lower (downward tool motion) after the carry")
    lift, carry, lower = grow(avz, lift_c), grow(vh, carry_c), grow(avz, lower_c)
    # neighbouring steps never overlap: a slow creep at the end of one step (or a drift before
    # the next) belongs to it only until the neighbour's detected core begins
    lift = (lift[0], min(lift[1], carry[0], carry_c[0]))
    carry = (max(carry[0], lift[1], lift_c[1]), min(carry[1], lower[0], lower_c[0]))
    lower = (max(lower[0], carry[1], carry_c[1]), lower[1])
    times = {
        s: (float(t[a]), float(t[min(b, t.size - 1)]))
        for s, (a, b) in zip(STEPS, (lift, carry, lower), strict=True)
    }
    return StepSplit(lift, carry, lower, times)


def _label(rec: Recording) -> str:
    return f"recording {rec.path}" if getattr(rec, "path", None) else "recording"
