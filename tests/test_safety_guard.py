"""Input safety guard: bad samples -> controlled stop within stop_time, limits, recovery."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.control import Admittance, AdmittanceParams, WalkerVac
from wmm_assist.core.errors import ParameterError
from wmm_assist.safety import AXIA80_RANGE, Fault, Mode, SafetyGuard, SafetyLimits

DT = 0.01
GOOD = (40.0, -20.0, -10.0, 4.0)


def walker_guard(**overrides):
    return SafetyGuard(WalkerVac(), SafetyLimits.walker(**overrides))


def drive(guard, wrench, n, t0=0.0, age=0.0):
    cmds = []
    for k in range(n):
        now = t0 + k * DT
        cmds.append(guard.step(DT, wrench, now, now - age))
    return cmds, t0 + n * DT


BAD = {
    "nan": ((math.nan, 0.0, 0.0, 0.0), 0.0, Fault.NON_FINITE),
    "inf": ((0.0, 0.0, -math.inf, 0.0), 0.0, Fault.NON_FINITE),
    "range_fx": ((500.5, 0.0, 0.0, 0.0), 0.0, Fault.OUT_OF_RANGE),
    "range_fz": ((0.0, 0.0, -901.0, 0.0), 0.0, Fault.OUT_OF_RANGE),
    "range_tz": ((0.0, 0.0, 0.0, 25.0), 0.0, Fault.OUT_OF_RANGE),
    "stale": (GOOD, 0.2, Fault.STALE),
    "future": (GOOD, -0.5, Fault.STALE),
    "short": ((1.0, 2.0, 3.0), 0.0, Fault.MALFORMED),
    "text": (("a", 0.0, 0.0, 0.0), 0.0, Fault.MALFORMED),
    "none": (None, 0.0, Fault.MALFORMED),
}


@pytest.mark.parametrize("case", list(BAD))
@pytest.mark.parametrize("stop_time", [0.2, 0.05, 0.333])
def test_bad_sample_stops_within_stop_time(case, stop_time):
    wrench, age, reason = BAD[case]
    guard = walker_guard(stop_time=stop_time)
    cmds, t = drive(guard, GOOD, 300)
    v_run = cmds[-1].velocity
    assert cmds[-1].mode is Mode.RUNNING and abs(v_run[0]) > 0.1
    cmds, _ = drive(guard, wrench, 100, t0=t, age=age)
    n_stop = math.ceil(stop_time / DT - 1e-9)
    for k, c in enumerate(cmds):
        assert all(math.isfinite(v) for v in c.velocity)
        assert c.reason is reason
        if k + 1 >= n_stop:
            assert c.velocity == (0.0, 0.0, 0.0) and c.mode is Mode.STOPPED
        else:
            assert c.mode is Mode.STOPPING
            frac = 1.0 - (k + 1) * DT / stop_time
            np.testing.assert_allclose(c.velocity, [frac * v for v in v_run], atol=1e-12)
    assert str(cmds[0].reason) == reason.value


def test_numpy_wrench_is_accepted():
    guard = walker_guard()
    c = guard.step(DT, np.array(GOOD), 1.0, 1.0)
    assert c.mode is Mode.RUNNING and c.velocity[0] > 0.0
    c = guard.step(DT, np.array([[1.0, 2.0, 3.0, 4.0]]), 1.0, 1.0)
    assert c.reason is Fault.MALFORMED


def test_velocity_and_acceleration_limits():
    guard = walker_guard()
    cmds, _ = drive(guard, (400.0, -400.0, 0.0, 20.0), 400)
    v = np.array([c.velocity for c in cmds])
    assert np.all(np.abs(v) <= np.array([1.0, 1.0, 1.0]) + 1e-15)
    acc = np.abs(np.diff(np.vstack([np.zeros(3), v]), axis=0)) / DT
    assert np.all(acc <= np.array([1.5, 1.5, 3.0]) + 1e-9)
    assert v[-1, 0] == 1.0 and v[-1, 1] == -1.0  # saturated
    assert acc[0, 0] == pytest.approx(1.5)  # rate-limited start


def test_resume_after_n_good_samples_only():
    guard = walker_guard(resume_after=5, stop_time=0.05)
    _, t = drive(guard, GOOD, 100)
    _, t = drive(guard, (math.nan,) * 4, 10, t0=t)
    assert guard.mode is Mode.STOPPED
    cmds, t = drive(guard, GOOD, 4, t0=t)
    assert all(c.mode is Mode.STOPPED and c.reason is Fault.NON_FINITE for c in cmds)
    _, t = drive(guard, (0.0, 0.0, 0.0, 99.0), 1, t0=t)  # a bad one restarts the count
    cmds, t = drive(guard, GOOD, 5, t0=t)
    assert [c.mode for c in cmds] == [Mode.STOPPED] * 4 + [Mode.RUNNING]
    assert cmds[-1].reason is Fault.NONE
    # restarted from rest: the first command equals a fresh controller's first step (rate-limited)
    fresh = walker_guard().step(DT, GOOD, 0.0, 0.0)
    assert cmds[-1].velocity == fresh.velocity


def test_no_resume_before_ramp_finishes():
    guard = walker_guard(resume_after=1, stop_time=0.2)
    _, t = drive(guard, GOOD, 200)
    _, t = drive(guard, GOOD, 1, t0=t, age=1.0)
    cmds, _ = drive(guard, GOOD, 30, t0=t)
    modes = [c.mode for c in cmds]
    assert modes[:18] == [Mode.STOPPING] * 18
    assert modes[19] is Mode.RUNNING


def test_manual_rearm_mode():
    guard = walker_guard(resume_after=None, stop_time=0.05)
    _, t = drive(guard, GOOD, 50)
    _, t = drive(guard, GOOD, 1, t0=t, age=10.0)
    cmds, t = drive(guard, GOOD, 200, t0=t)
    assert cmds[-1].mode is Mode.STOPPED and cmds[-1].reason is Fault.STALE
    guard.rearm()
    _, t = drive(guard, (math.inf,) * 4, 1, t0=t)  # a bad sample cancels the re-arm
    cmds, t = drive(guard, GOOD, 3, t0=t)
    assert cmds[-1].mode is Mode.STOPPED
    guard.rearm()
    cmds, t = drive(guard, GOOD, 1, t0=t)
    assert cmds[0].mode is Mode.RUNNING and cmds[0].velocity[0] > 0.0
    guard.step(DT, (math.nan,) * 4, t, t)
    guard.reset()
    assert guard.mode is Mode.RUNNING and guard.reason is Fault.NONE


class NanController:
    n_inputs = 4
    n_outputs = 3

    def __init__(self):
        self.k = 0

    def reset(self):
        self.k = 0

    def step(self, dt, wrench):
        self.k += 1
        return (0.1 * self.k, math.nan if self.k > 10 else 0.0, 0.0)


def test_bad_controller_output_stops():
    guard = SafetyGuard(NanController(), SafetyLimits.walker(resume_after=None))
    cmds, _ = drive(guard, GOOD, 40)
    assert cmds[9].mode is Mode.RUNNING
    assert cmds[10].reason is Fault.BAD_OUTPUT and cmds[10].mode is Mode.STOPPING
    assert all(all(math.isfinite(v) for v in c.velocity) for c in cmds)
    assert cmds[-1].velocity == (0.0, 0.0, 0.0)


def test_generic_path_with_six_axis_admittance():
    params = AdmittanceParams((10.0,) * 6, (20.0,) * 6)
    limits = SafetyLimits(AXIA80_RANGE, velocity_max=(0.3,) * 6, accel_max=(0.5,) * 6)
    guard = SafetyGuard(Admittance(params), limits)
    cmds, t = drive(guard, (100.0, -100.0, 5.0, 1.0, -1.0, 0.0), 200)
    v = np.array([c.velocity for c in cmds])
    assert np.all(np.abs(v) <= 0.3 + 1e-15)
    assert np.all(np.abs(np.diff(v, axis=0)) <= 0.5 * DT + 1e-12)
    assert v[-1, 0] == 0.3 and v[-1, 1] == -0.3
    cmds, _ = drive(guard, (0.0, 0.0, 0.0, 21.0, 0.0, 0.0), 30, t0=t)
    assert cmds[0].reason is Fault.OUT_OF_RANGE and cmds[-1].velocity == (0.0,) * 6


samples = st.one_of(
    st.tuples(
        st.floats(-600.0, 600.0),
        st.floats(-600.0, 600.0),
        st.floats(-1000.0, 1000.0),
        st.floats(-25.0, 25.0),
    ),
    st.tuples(*[st.floats(allow_nan=True, allow_infinity=True)] * 4),
)


@settings(max_examples=120, deadline=None)
@given(
    seq=st.lists(st.tuples(samples, st.floats(-0.01, 0.1)), min_size=1, max_size=80),
    resume=st.sampled_from([1, 3, None]),
)
def test_never_nan_never_over_limits_and_stop_bounded(seq, resume):
    limits = SafetyLimits.walker(resume_after=resume, stop_time=0.05)
    guard = SafetyGuard(WalkerVac(), limits)
    vmax = np.array(limits.velocity_max)
    amax = np.array(limits.accel_max)
    prev = np.zeros(3)
    stop_started = None
    for k, (w, age) in enumerate(seq):
        now = k * DT
        c = guard.step(DT, w, now, now - age)
        v = np.array(c.velocity)
        assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= vmax)
        if c.mode is Mode.RUNNING:
            assert c.reason is Fault.NONE
            assert np.all(np.abs(v - prev) <= amax * DT + 1e-12)
            stop_started = None
        else:
            assert c.reason is not Fault.NONE
            if stop_started is None:
                stop_started = k
            if (k - stop_started + 1) * DT >= limits.stop_time - 1e-12:
                assert np.all(v == 0.0)
            assert np.all(np.abs(v) <= np.abs(prev) + 1e-15)
        bad = guard.check(w, now, now - age) is not Fault.NONE
        if bad:
            assert c.mode is not Mode.RUNNING
        prev = v


def test_limit_validation():
    with pytest.raises(ParameterError, match=r"SafetyLimits.velocity_max\[1\]"):
        SafetyLimits.walker(velocity_max=(1.0, -1.0, 1.0))
    with pytest.raises(ParameterError, match="SafetyLimits.accel_max"):
        SafetyLimits.walker(accel_max=(1.0, 1.0))
    with pytest.raises(ParameterError, match="SafetyLimits.stop_time"):
        SafetyLimits.walker(stop_time=0.0)
    with pytest.raises(ParameterError, match="SafetyLimits.max_age"):
        SafetyLimits.walker(max_age=math.nan)
    with pytest.raises(ParameterError, match="SafetyLimits.resume_after"):
        SafetyLimits.walker(resume_after=0)
    with pytest.raises(ParameterError, match="limits.sensor_range"):
        SafetyGuard(WalkerVac(), SafetyLimits(AXIA80_RANGE, (1.0,) * 3, (1.0,) * 3))
    with pytest.raises(ParameterError, match="limits.velocity_max"):
        SafetyGuard(WalkerVac(), SafetyLimits.walker(velocity_max=(1.0,) * 2, accel_max=(1,) * 2))
    with pytest.raises(ParameterError, match="controller"):
        SafetyGuard(object(), SafetyLimits.walker())
    guard = walker_guard()
    for dt in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ParameterError, match="dt"):
            guard.step(dt, GOOD, 0.0, 0.0)


def test_resume_on_the_tick_the_stop_ramp_ends_is_rate_limited():
    """Found by the property test: a stale sample, the ramp ends on the next tick and the guard
    resumes on that same tick; the first running command obeys the rate limit from the last
    command sent, not from the ramp's zero."""
    limits = SafetyLimits.walker(resume_after=1, stop_time=0.05)
    guard = SafetyGuard(WalkerVac(), limits)
    amax = np.array(limits.accel_max)
    zero = (0.0, 0.0, 0.0, 0.0)
    seq = [(zero, 0.0)] * 5 + [((0.0, 42.0, 0.0, 0.0), 0.0), (zero, 0.0625)]
    seq += [(zero, 0.0)] * 3 + [((0.0, -42.0, 0.0, 0.0), 0.0)] + [(zero, 0.0)] * 5
    prev = np.zeros(3)
    for k, (w, age) in enumerate(seq):
        now = k * DT
        c = guard.step(DT, w, now, now - age)
        v = np.array(c.velocity)
        if c.mode is Mode.RUNNING:
            assert np.all(np.abs(v - prev) <= amax * DT + 1e-12)
        prev = v
