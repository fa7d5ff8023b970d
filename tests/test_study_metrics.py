"""The study metrics on synthetic recordings whose answer is known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.study import metrics_comanip as mc
from wmm_assist.study import metrics_walker as mw

DT = 1e-3


def _t(T):
    return np.arange(0.0, T + DT / 2, DT)


def test_effort_terms_constant_push():
    t = _t(10.0)
    e = mw.effort_terms(t, np.full_like(t, 12.0), np.full_like(t, 0.25))
    assert e["force_mean_abs"] == pytest.approx(12.0)
    assert e["power_peak_abs"] == pytest.approx(3.0)
    assert e["work_positive"] == pytest.approx(30.0)
    assert e["work_pull"] == 0.0 and e["force_min"] == 12.0


def test_effort_terms_sine_force_pull_half_the_time():
    # f = 10 sin(2 pi t), v = 0.2: positive and negative work both 0.2 * 10 / pi per second
    t = _t(5.0)
    fx = 10.0 * np.sin(2 * np.pi * t)
    fx[::7] = np.nan  # ticks without a sensor sample are skipped
    e = mw.effort_terms(t, fx, np.full_like(t, 0.2))
    assert e["work_positive"] == pytest.approx(5 * 2.0 / np.pi, rel=2e-3)
    assert e["work_pull"] == pytest.approx(5 * 2.0 / np.pi, rel=2e-3)
    assert e["force_mean_abs"] == pytest.approx(20.0 / np.pi, rel=1e-3)
    assert e["force_min"] == pytest.approx(-10.0, abs=1e-3)
    assert e["power_peak_abs"] == pytest.approx(2.0, abs=1e-4)


def test_assistance_ratios():
    t = _t(4.0)
    v = np.full_like(t, 0.2)
    vac = mw.effort_terms(t, np.full_like(t, 10.0), v)
    f_dmp = np.where(t < 1.0, -5.0, 4.0)  # pulls at -5 N for the first second
    dmp = mw.effort_terms(t, f_dmp, v)
    a = mw.assistance(vac, dmp)
    assert a["force_reduction"] == pytest.approx(1 - (5 * 1 + 4 * 3) / 4 / 10, abs=2e-3)
    assert a["power_peak_reduction"] == pytest.approx(0.5)
    assert a["work_reduction"] == pytest.approx(1 - (0.8 * 3) / 8.0, abs=2e-3)
    assert a["pull_work_fraction"] == pytest.approx(1.0 / 8.0, abs=2e-3)
    assert a["pull_min_N"] == -5.0


def test_speed_tracking_error_known_offset():
    t = _t(40.0)
    period, v_new, t_change = 2.0, 0.3, 10.0
    # before the change 0.2 m/s; after it the walker settles at 1.05 v_new from the 3rd gait
    v = np.where(t < t_change, 0.2, np.where(t < t_change + 2 * period, 0.2, 1.05 * v_new))
    x = np.concatenate([[0.0], np.cumsum(v[1:] * DT)])
    err = mw.speed_tracking_error(t, x, t_change, v_new, period, from_gait=4)
    assert err == pytest.approx(0.05, abs=1e-3)
    # from the 1st gait: gaits 1-2 lag by a third, gaits 3-15 are 5 % fast
    all_gaits = mw.speed_tracking_error(t, x, t_change, v_new, period, from_gait=1)
    assert all_gaits == pytest.approx((2 / 3 + 13 * 0.05) / 15, abs=1e-3)
    assert math.isnan(mw.speed_tracking_error(t, x, 38.0, v_new, period))


def test_interval_speeds_constant():
    t = _t(10.0)
    v = mw.interval_speeds(t, 0.4 * t, 1.0, 2.0)
    assert v.shape == (4,) and np.allclose(v, 0.4)


def test_reaction_time_linear_deceleration():
    t = _t(3.0)
    speed = np.clip(0.3 - 1.0 * np.clip(t - 1.0, 0, None), 0, None)  # 1 m/s^2 from t = 1 s
    assert mw.reaction_time(t, speed, 1.0) == pytest.approx(0.29, abs=2 * DT)
    assert mw.reaction_time(t, speed, 0.8) == pytest.approx(0.49, abs=2 * DT)
    assert math.isnan(mw.reaction_time(t, np.full_like(t, 0.3), 1.0))
    assert math.isnan(mw.reaction_time(t, speed, math.nan))


def test_drift_after_release():
    t = _t(4.0)
    x = np.where(t < 2.0, 0.1 * t, 0.2 + np.minimum(0.06, 0.1 * (t - 2.0)))
    y = np.where(t < 2.0, 0.0, np.minimum(0.08, 0.1 * (t - 2.0)))
    assert mw.drift_after(t, x, y, 2.0) == pytest.approx(0.1, abs=1e-9)


@given(st.floats(0.8, 1.2), st.floats(0.0, 0.3), st.floats(0.5, 5.0))
@settings(max_examples=30, deadline=None)
def test_handle_drop_is_the_sag_below_the_start(z0, sag, rise):
    t = _t(4.0)
    z = z0 - sag * np.sin(np.pi * t / 4.0) ** 2  # sinks by sag at 2 s, back at 4 s
    assert mw.handle_drop(z) == pytest.approx(sag, abs=1e-6)
    # a handle that only rises above its start has not dropped (two-sided: never negative)
    assert mw.handle_drop(z0 + rise * t) == 0.0
    assert math.isnan(mw.handle_drop([])) and math.isnan(mw.handle_drop([np.nan, 1.0]))


def test_rising_edges_and_false_stops():
    flag = np.array([1, 1, 0, 1, 1, 0, 0, 1, 0, 1], dtype=bool)
    assert mw.rising_edges(flag) == 3
    t = np.arange(flag.size, dtype=float)
    assert mw.rising_edges(flag, t, 4.0, 9.0) == 2
    assert mw.false_stops_per_gait(t, flag, 2.0, 0.0, 8.0) == pytest.approx(2 / 4)


def test_rel_error_and_overshoot():
    assert mw.rel_error(2.25 * 2, 2.25) == pytest.approx(1.0)  # a doubled period
    assert math.isnan(mw.rel_error(1.0, 0.0))
    t = _t(5.0)
    v = 0.2 + 0.04 * np.exp(-((t - 3.0) ** 2) / 0.1)  # a 20 % surge at t = 3 s
    assert mw.resume_overshoot(t, v, 2.0, 0.2) == pytest.approx(0.2, abs=1e-6)
    assert mw.resume_overshoot(t, np.full_like(t, 0.1), 0.0, 0.2) == 0.0


def test_comanip_target_errors_are_distances_over_step_length():
    targets = mc.step_vectors(0.1, 0.3, 0.4, 0.1)
    reached = mc.step_vectors(0.098, 0.3, 0.4 - 0.01, 0.1)
    e = mc.target_errors(reached, targets)
    assert e["target_error_lift_rel"] == pytest.approx(0.02)
    assert e["target_error_carry_rel"] == pytest.approx(0.01 / 0.5)
    assert e["target_error_lower_rel"] == pytest.approx(0.0)
    assert e["target_error_max_rel"] == pytest.approx(0.02)
    # a level axis (dy = 0): a 4 mm sideways miss counts against the 0.5 m step, not against 0
    flat_t = mc.step_vectors(0.1, 0.5, 0.0, 0.1)
    flat_r = flat_t | {"carry": np.array([0.49, 0.004])}
    err = mc.target_errors(flat_r, flat_t)["target_error_carry_rel"]
    assert err == pytest.approx(math.hypot(0.01, 0.004) / 0.5)
    never = mc.target_errors(reached | {"lower": np.array([math.nan])}, targets)
    assert never["target_error_max_rel"] == math.inf


def test_comanip_table_aware_goal():
    targets = mc.step_vectors(0.1, 0.3, 0.0, 0.1)
    goals = targets | {"lower": np.array([0.08])}  # the table is 8 cm below the lower's start
    reached = targets | {"lower": np.array([0.08])}
    assert mc.target_errors(reached, targets, goals)["target_error_lower_rel"] == pytest.approx(0)
    assert mc.target_errors(reached, targets)["target_error_lower_rel"] == pytest.approx(0.2)


def test_reached_by_skill():
    assert mc.reached_by_skill({"lift_end": "x", "lift": "reached", "carry": "timeout"}) == 1 / 3
    assert mc.reached_by_skill({s: "reached" for s in mc.STEPS}) == 1.0


@settings(max_examples=30, deadline=None)
@given(
    periods=st.lists(st.floats(0.8, 3.0), min_size=2, max_size=4),
    lead=st.floats(0.0, 2.0),
)
def test_walked_period_pools_the_completed_cycles(periods, lead):
    """Walks with known cycle lengths: the pooled mean of the cycles between first and last
    cycle start, whatever the lead-in before the first start."""
    dt = 0.01
    recs, cycles = [], []
    for k, T in enumerate(periods):
        n_cycles = 3 + k  # walks of different lengths: pooled by cycles, not by walk
        t = np.arange(0.0, lead + n_cycles * T + 0.5, dt)
        cyc = np.floor(np.clip(t - lead, 0.0, None) / T + 1e-9)
        cyc[t < lead] = 0.0
        recs.append({"t": t, "user_gait_cycle": cyc})
        starts = np.flatnonzero(np.diff(cyc) > 0) + 1
        cycles.append((t[starts[-1]] - t[starts[0]], starts.size - 1))
    expected = sum(a for a, _ in cycles) / sum(b for _, b in cycles)
    got = mw.walked_period(recs)
    assert got == pytest.approx(expected, rel=1e-12)
    # and it is the weighted mean of the true periods up to the 0.01 s sampling
    true = sum(T * n for T, (_, n) in zip(periods, cycles, strict=True)) / sum(n for _, n in cycles)
    assert abs(got - true) <= 2 * dt
    assert math.isnan(mw.walked_period([{"t": np.arange(3.0), "user_gait_cycle": np.zeros(3)}]))
