"""The brake profile, the latch, the soft start, the re-grip gesture and the motion limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.robot.mecanum import MecanumKinematics
from wmm_assist.robot.spec import MecanumBase
from wmm_assist.safety import (
    BrakeParams,
    LatchedStop,
    MotionLimiter,
    Observation,
    RateLimiter,
    RegripReset,
    StopState,
    WalkerMotionLimits,
    WalkerSafety,
    parse_vector,
)

DT = 0.01
speeds = st.tuples(
    st.floats(-0.15, 0.6), st.floats(-0.2, 0.2), st.floats(-0.6, 0.6)
)  # inside the declared box


@given(speeds, st.sampled_from([0.002, 0.005, 0.01]))
@settings(max_examples=300, deadline=None)
def test_brake_profile_declared(v0, dt):
    b = BrakeParams()
    latch = LatchedStop(b)
    latch.trip(v0, emergency=True)
    T = b.stop_time(v0, dt)
    prev = v0
    t = 0.0
    while latch.state is StopState.BRAKING:
        v = latch.command(dt)
        t += dt
        for i in range(3):
            assert v[i] * v0[i] >= 0.0  # never reverses
            assert abs(v[i]) <= abs(prev[i]) + 1e-15  # monotone
            assert abs(v[i] - prev[i]) <= abs(v0[i]) * dt / T + 1e-12  # linear profile
        prev = v
    assert v == (0.0, 0.0, 0.0)
    assert t <= b.max_stop_time + dt + 1e-9  # commanded standstill within 100 ms
    lin = math.hypot(v0[0], v0[1])
    if lin / b.decel_linear <= b.max_stop_time and abs(v0[2]) / b.decel_yaw <= lin / b.decel_linear:
        # within the linear deceleration bound (decel_linear) up to the first tick
        assert T == pytest.approx(max(lin / b.decel_linear, dt))


def test_latch_stays_until_reset_then_soft_start():
    s = WalkerSafety()
    rng = np.random.default_rng(0)

    def person(t):
        ph = math.sin(2 * math.pi * t / 2.25)
        n = rng.normal(0, 0.2, 4)
        return (25.0 + 5 * ph + n[0], n[1], -(10 + 3 * ph) + n[2], n[3])

    from wmm_assist.control import WalkerVac

    vac = WalkerVac()
    vs = []
    for k in range(1500):
        t = k * DT
        w = (20.0, 0.0, -52.0, 0.0) if 500 <= k < 550 else person(t)
        obs = s.observe(t, w, t, False, (0.0, 0.0, 0.0), ())
        d = vac.step(DT, obs.wrench) if s.running else None
        if not s.running:
            vac.reset()
        if k == 1000:
            assert s.request_reset(t)
        vs.append(s.command(DT, d, t))
    v_before = vs[499].velocity[0]
    assert v_before > 0.1
    stopped = [c.state for c in vs[500:1000]]
    assert all(st in (StopState.BRAKING, StopState.LATCHED) for st in stopped)
    assert all(c.velocity == (0.0, 0.0, 0.0) for c in vs[510:1001])
    assert vs[500].emergency
    # the soft start: the speed rises at soft_factor * accel at most
    lim = s.params.limits
    rise = np.diff([c.velocity[0] for c in vs[1000:1300]])
    assert np.max(rise) <= lim.soft_factor * lim.accel_x * DT + 1e-12
    assert vs[1299].velocity[0] > 0.05


def test_reset_refused_while_braking():
    latch = LatchedStop()
    latch.trip((0.5, 0.0, 0.0), emergency=False)
    latch.command(DT)
    assert not latch.reset() and latch.state is StopState.BRAKING
    while latch.state is StopState.BRAKING:
        latch.command(DT)
    assert latch.reset() and latch.state is StopState.RESUMING


def _obs(t, w):
    return Observation(t=t, stamp=t, wrench=parse_vector(w, 4))


def test_regrip_gesture():
    g = RegripReset(dt=DT)
    rng = np.random.default_rng(1)
    t = 0.0
    fired = []
    for _ in range(20):  # still holding (no release first): nothing
        fired.append(g.update(_obs(t, (2.0, 0.0, -10.0, 0.0)), latched=True))
        t += DT
    for _ in range(40):  # let go for 0.4 s
        fired.append(g.update(_obs(t, tuple(rng.normal(0, 0.2, 4))), latched=True))
        t += DT
    assert not any(fired)
    hold = []
    for _ in range(120):  # take hold again and keep still
        w = (1.0 + rng.normal(0, 0.3), 0.0, -10.0 + rng.normal(0, 0.3), 0.0)
        hold.append(g.update(_obs(t, w), latched=True))
        t += DT
    k = hold.index(True)
    assert 99 <= k <= 101  # after hold_time = 1 s
    # a push while gripping is not "still": no reset
    g.reset()
    for _ in range(40):
        g.update(_obs(t, (0.0, 0.0, 0.0, 0.0)), latched=True)
        t += DT
    pushes = [
        g.update(_obs(t + j * DT, (20.0 * math.sin(j / 5), 0, -10, 0)), True) for j in range(200)
    ]
    assert not any(pushes)


@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5)), min_size=1,
                max_size=60))  # fmt: skip
@settings(max_examples=200, deadline=None)
def test_limiter_box_rate_and_wheels(desired):
    lim = WalkerMotionLimits()
    m = MotionLimiter(lim)
    kin = MecanumKinematics(MecanumBase())
    M = np.linalg.pinv(kin.F)  # body twist -> wheel rates
    prev = (0.0, 0.0, 0.0)
    for d in desired:
        v = m.step(DT, d, 0.0, wheel_map=M)
        assert lim.within(v, prev, DT)
        assert np.max(np.abs(M @ v)) <= lim.wheel_speed_max + 1e-9
        prev = v
    assert m.step(DT, (math.nan, 0, 0)) is None


def test_wheel_limit_binds_at_the_box_corner():
    lim = WalkerMotionLimits()
    kin = MecanumKinematics(MecanumBase())
    M = np.linalg.pinv(kin.F)
    corner = (lim.v_forward, lim.v_side, lim.yaw_rate)
    assert np.max(np.abs(M @ corner)) > lim.wheel_speed_max  # the axes alone would exceed it
    v = MotionLimiter(lim).target(corner, M)
    assert np.max(np.abs(M @ v)) == pytest.approx(lim.wheel_speed_max)


def test_limits_validate():
    with pytest.raises(ParameterError, match="v_forward"):
        WalkerMotionLimits(v_forward=0.0)
    with pytest.raises(ParameterError, match="soft_factor"):
        WalkerMotionLimits(soft_factor=1.5)
    with pytest.raises(ParameterError, match="max_stop_time"):
        BrakeParams(max_stop_time=-1)


def test_rate_limiter_keeps_direction():
    r = RateLimiter([13.1] * 4 + [1.3] * 7, [13.1] * 4 + [5.0] * 7)
    out = r.step(DT, [2358.0] * 4 + [0.0] * 7)
    assert np.allclose(out[:4], 0.131) and np.all(out[4:] == 0)
    assert np.all(r.step(DT, [math.nan] * 11) <= out)
