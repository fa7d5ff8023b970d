"""Shared walker metrics (experiments/walker_metrics.py) on synthetic recordings with known
answers: constant and sinusoidal push, known speeds, a step at a known time, edge cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.core.errors import RecordingError
from wmm_assist.experiments.walker_metrics import (
    STILL_SPEED,
    arm_rates_max,
    effort,
    first_time,
    reduction,
    relative_change,
    stats,
    window_speed,
)
from wmm_assist.io.recording import Recording

DT = 0.01


def walk(fx, v, t_end=5.0, x0=0.0):
    """A recording at 100 Hz with push ``fx(t)`` (N) and speed ``v(t)`` (m/s); ``base_x`` is
    the exact integral of a constant ``v`` or given by ``x(t)`` when ``v`` is a pair."""
    t = np.arange(0.0, t_end + DT / 2, DT)
    fxv = np.broadcast_to(np.asarray(fx(t), dtype=float), t.shape).copy()
    if isinstance(v, tuple):
        vel, pos = v
        vv, x = np.asarray(vel(t), dtype=float), np.asarray(pos(t), dtype=float)
    else:
        vv = np.full_like(t, float(v))
        x = x0 + float(v) * t
    cols = {"t": t, "base_x": x, "base_vx": vv, "ctrl_fx_base": fxv}
    for i in range(1, 8):
        cols[f"cmd_joint_{i}"] = np.zeros_like(t)
    return Recording(cols)


def test_effort_of_a_constant_push_at_constant_speed():
    e = effort(walk(lambda t: 10.0, 0.2))
    assert e["force_mean"] == pytest.approx(10.0)
    assert e["force_signed_mean"] == pytest.approx(10.0)
    assert e["force_peak"] == e["force_min"] == pytest.approx(10.0)
    assert e["power_peak"] == pytest.approx(2.0)  # 10 N * 0.2 m/s
    assert e["work"] == pytest.approx(10.0)  # 2 W * 5 s
    assert e["work_positive"] == pytest.approx(10.0)
    assert e["distance"] == pytest.approx(1.0)
    assert e["duration"] == pytest.approx(5.0)
    assert e["speed_mean"] == pytest.approx(0.2)


def test_effort_counts_a_pull_as_effort_and_its_work_as_negative():
    e = effort(walk(lambda t: -8.0, 0.1))
    assert e["force_mean"] == pytest.approx(8.0)  # mean |f_x|
    assert e["force_signed_mean"] == pytest.approx(-8.0)
    assert e["work"] == pytest.approx(-8.0 * 0.1 * 5.0)
    assert e["work_positive"] == 0.0
    assert e["power_peak"] == pytest.approx(-0.8)


def test_effort_of_a_sinusoid_peak_power_and_mean_abs_force():
    # f = A sin(w t), v = B sin(w t): p = A B sin^2, peak A B at t = T/4 (on the grid),
    # work over whole periods A B t_end / 2, mean |f| = 2 A / pi
    a, b, period = 12.0, 0.3, 2.0
    w = 2.0 * math.pi / period
    rec = walk(lambda t: a * np.sin(w * t), (lambda t: b * np.sin(w * t),
                                             lambda t: b / w * (1.0 - np.cos(w * t))), 10.0)  # fmt: skip
    e = effort(rec)
    assert e["power_peak"] == pytest.approx(a * b, rel=1e-12)
    assert e["work"] == pytest.approx(a * b * 10.0 / 2.0, rel=1e-9)
    assert e["force_mean"] == pytest.approx(2.0 * a / math.pi, rel=2e-3)  # sampled mean
    assert e["force_peak"] == pytest.approx(a) and e["force_min"] == pytest.approx(-a)
    assert e["distance"] == pytest.approx(0.0, abs=1e-12)  # whole periods: back to the start


def test_effort_skips_rows_without_a_sample_and_before_t_from():
    def fx(t):
        f = np.where(t < 2.0, 100.0, 5.0)
        f[::7] = np.nan
        return f

    e = effort(walk(fx, 0.2), t_from=2.0)
    assert e["force_mean"] == pytest.approx(5.0)
    assert e["power_peak"] == pytest.approx(1.0)
    assert e["duration"] == pytest.approx(3.0, abs=DT)
    # distance and mean speed are over the whole recording
    assert e["distance"] == pytest.approx(1.0) and e["speed_mean"] == pytest.approx(0.2)


def test_effort_without_sensor_samples_or_rows_raises():
    with pytest.raises(RecordingError, match="no sensor sample"):
        effort(walk(lambda t: np.full_like(t, np.nan), 0.2))
    with pytest.raises(RecordingError, match="no sensor sample"):
        effort(walk(lambda t: 1.0, 0.2), t_from=99.0)
    with pytest.raises(RecordingError, match="two rows"):
        effort(Recording({"t": np.zeros(1), "base_x": np.zeros(1), "base_vx": np.zeros(1),
                          "ctrl_fx_base": np.ones(1)}))  # fmt: skip


def test_window_speed_of_a_known_speed_change():
    # 0.2 m/s until 5 s, then 0.1 m/s
    rec = walk(lambda t: 0.0, (lambda t: np.where(t < 5, 0.2, 0.1),
                               lambda t: np.where(t < 5, 0.2 * t, 1.0 + 0.1 * (t - 5))), 10.0)  # fmt: skip
    assert window_speed(rec, 1.0, 5.0) == pytest.approx(0.2)
    assert window_speed(rec, 6.0, 10.0) == pytest.approx(0.1)
    assert window_speed(rec, 4.0, 6.0) == pytest.approx(0.15)
    # empty or outside windows: NaN
    for t0, t1 in ((3.0, 3.0), (4.0, 2.0), (-1.0, 2.0), (8.0, 10.5)):
        assert math.isnan(window_speed(rec, t0, t1))
    assert math.isnan(window_speed({"t": np.array([]), "base_x": np.array([])}, 0.0, 1.0))


def test_relative_change_and_reduction():
    assert relative_change(0.2, 0.15) == pytest.approx(-0.25)
    assert math.isnan(relative_change(0.0, 0.1))
    assert math.isnan(relative_change(math.nan, 0.1))
    assert reduction(17.9, 7.6) == pytest.approx(1.0 - 7.6 / 17.9)
    assert reduction(2.0, 3.0) == pytest.approx(-0.5)  # an increase is a negative reduction
    for before, after in ((0.0, 1.0), (math.nan, 1.0), (1.0, math.inf), (math.inf, 1.0)):
        assert math.isnan(reduction(before, after))


def test_arm_rates_max():
    rec = walk(lambda t: 0.0, 0.1)
    assert arm_rates_max(rec) == 0.0
    cols = {k: np.asarray(rec[k]).copy() for k in rec.names}
    cols["cmd_joint_4"][10] = -0.7
    cols["cmd_joint_6"][20] = 0.3
    assert arm_rates_max(cols) == pytest.approx(0.7)
    cols["cmd_joint_2"][5] = np.nan
    assert math.isnan(arm_rates_max(cols))  # a NaN command does not hide behind the max
    with pytest.raises(RecordingError, match="no rows"):
        arm_rates_max({f"cmd_joint_{i}": np.array([]) for i in range(1, 8)})


def test_first_time_of_a_step_at_a_known_time():
    t = np.arange(0.0, 10.0, DT)
    speed = np.where(t < 4.37, 0.2, 0.0)
    assert first_time(t, speed < STILL_SPEED) == pytest.approx(4.37)
    assert first_time(t, speed < STILL_SPEED, t_from=6.0) == pytest.approx(6.0)
    assert math.isnan(first_time(t, speed > 1.0))
    assert math.isnan(first_time(np.array([]), np.array([], dtype=bool)))


def test_stats():
    assert stats([3.0, 1.0, 2.0]) == {"min": 1.0, "max": 3.0, "mean": 2.0}
    with pytest.raises(ValueError, match="no values"):
        stats([])
