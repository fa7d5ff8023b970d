"""The user leads (issue 15): the speed follower against a simulated body and arm (no MuJoCo):
after a +-30 % change of intent the walker matches the new speed from the 4th gait; a walker
whose feed-forward would lead yields and never pulls below -10 N; after a pause it waits and
restarts with the user."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.learning.dmp.follower import FollowerParams, SpeedFollower
from wmm_assist.study.metrics_walker import interval_speeds, speed_tracking_error


def walk(intent, duration, *, k=400.0, c=30.0, m=70.0, tau_p=0.5, t_i=2.5, dt=0.01,
         lead=None, v0=None, period=1.6, amplitude=0.2, seed=0):  # fmt: skip
    """A body that walks by its own PI propulsion toward ``intent(t)`` (m/s, with a gait ripple
    of ``amplitude`` at ``period``), holding the walker through a spring-damper arm; the walker
    moves at the follower's command (an ideal base). ``lead(t)``: an extra feed-forward (m/s)
    added to the walker's command, a walker that would run ahead. Returns t, f, v, v_int."""
    fol = SpeedFollower(FollowerParams())
    rng = np.random.default_rng(seed)
    n = int(round(duration / dt))
    u = v = 0.0 if v0 is None else v0
    if v0 is not None:
        fol.v_hat = v0
    gap = integ = 0.0
    out = {key: np.zeros(n) for key in ("t", "f", "v", "v_int")}
    p = m / tau_p
    for i in range(n):
        t = i * dt
        vi = intent(t) * (1.0 + amplitude * math.sin(2.0 * math.pi * t / period))
        f = k * gap + c * (u - v) + rng.normal(0.0, 0.5)
        integ += (vi - u) * dt
        du = (p * (vi - u) + p / t_i * integ - f) / m
        cmd = fol.step(dt, f) + (lead(t) if lead is not None else 0.0)
        for key, val in (("t", t), ("f", f), ("v", v), ("v_int", vi)):
            out[key][i] = val
        u += du * dt
        v = cmd
        gap += (u - v) * dt
    return out


@pytest.mark.parametrize("factor", [1.3, 0.7])
@pytest.mark.parametrize("k", [150.0, 800.0])
def test_walker_follows_a_speed_change_within_three_gaits(factor, k):
    period, tc, v = 1.6, 10.0, 0.4
    res = walk(lambda t: v * (factor if t >= tc else 1.0), tc + 8 * period, k=k, period=period)
    x = np.cumsum(res["v"]) * 0.01
    err = speed_tracking_error(res["t"], x, tc, factor * v, period, from_gait=4)
    assert err <= 0.10
    # and it did change: before the change the walker walked at the old speed
    before = interval_speeds(res["t"], x, tc - 2 * period, period)[:2]
    assert np.all(np.abs(before / v - 1.0) <= 0.10)
    keep = res["t"] >= 3.0
    assert res["f"][keep].min() >= -10.0


def test_the_mean_push_settles_at_the_light_reference():
    res = walk(lambda t: 0.5, 30.0)
    keep = res["t"] >= 15.0
    assert abs(np.mean(res["f"][keep]) - FollowerParams().force_ref) < 1.0


def test_a_walker_that_would_lead_does_not_pull():
    """A feed-forward that runs 0.15 m/s ahead of a slow user (a gait learned at a faster
    pace): the speed estimate yields, the handle force stays above -10 N, and the walker's mean
    speed stays the user's."""
    v = 0.25
    res = walk(lambda t: v, 30.0, lead=lambda t: 0.15 if t >= 5.0 else 0.0)
    keep = res["t"] >= 5.0
    assert res["f"][keep].min() >= -10.0
    late = res["t"] >= 20.0
    assert abs(np.mean(res["v"][late]) - v) < 0.02


def test_pause_waits_and_restarts_with_the_user():
    def intent(t):
        return 0.0 if 8.0 <= t < 12.0 else 0.35

    res = walk(intent, 20.0, amplitude=0.0)
    t, v = res["t"], res["v"]
    x = np.cumsum(v) * 0.01
    at = lambda s: x[np.searchsorted(t, s)]  # noqa: E731
    # waits: no creep ahead while the user stands (it yields a few cm to the arms instead)
    assert at(12.0) - at(9.5) <= 0.01
    assert at(12.0) - at(9.5) > -0.10
    assert res["f"][t >= 3.0].min() >= -10.0  # the stop does not pull the user
    assert np.mean(v[t >= 16.0]) == pytest.approx(0.35, rel=0.1)  # restarts with them


def test_release_forgets_the_speed_and_reset_is_at_rest():
    fol = SpeedFollower(FollowerParams(), period=1.5)
    for _ in range(500):
        fol.step(0.01, 12.0)
    assert fol.v_hat > 0.3
    fol.release()
    assert fol.v_hat == 0.0
    assert fol.step(0.01, math.nan) == pytest.approx(fol.u)  # a NaN push is no push
    fol.reset()
    assert (fol.v_hat, fol.u, fol.v) == (0.0, 0.0, 0.0)


def test_speed_estimate_never_drives_backwards():
    fol = SpeedFollower(FollowerParams())
    for _ in range(300):
        fol.step(0.01, -20.0)
    assert fol.v_hat == 0.0
    assert fol.v == pytest.approx(fol.u) and fol.u < 0.0  # only the admittance yields


def test_period_estimate_from_the_clock_rate():
    fol = SpeedFollower(FollowerParams(), period=2.0)
    for _ in range(400):
        fol.observe_clock(0.01, 1.25)
    assert fol.period == pytest.approx(1.6, rel=1e-9)


def test_parameters_are_checked():
    with pytest.raises(ParameterError, match="yield_factor"):
        FollowerParams(yield_factor=0.5)
    with pytest.raises(ParameterError, match="damping"):
        FollowerParams(damping=0.0)
    with pytest.raises(ParameterError, match="dt"):
        SpeedFollower().step(0.0, 1.0)


def test_phase_sync_reference_lead_picks_the_quadrature():
    """A push in phase with the ripple's derivative (what a damper-like walker feels when the
    clone lags) is invisible to the spring detector (lead 0) and drives the clock at lead 90."""
    from wmm_assist.learning.dmp.phase_sync import PhaseSync, PhaseSyncParams

    T, n = 2.0, 201
    tg = np.linspace(0.0, T, n)
    w = 2.0 * math.pi / T
    m_demo = 0.2 * tg - 0.05 / w * np.cos(w * tg)  # velocity 0.2 + 0.05 sin(w t)
    rates = {}
    for lead in (0.0, 90.0):
        ps = PhaseSync(PhaseSyncParams(acquire=False, reference_lead=lead), T, m_demo)
        s = u = 0.0
        for _ in range(400):
            f = 5.0 + 4.0 * math.cos(w * s)  # ~ the ripple's derivative (cos), not the ripple
            u, _ = ps.update(0.01, f, s)
            s = (s + 0.01) % T
        rates[lead] = u
    assert abs(rates[0.0]) < 0.02
    assert abs(rates[90.0]) > 0.2
    with pytest.raises(ParameterError, match="reference_lead"):
        PhaseSyncParams(reference_lead=120.0)


def test_the_estimate_does_not_wind_up_while_the_walker_is_held_back():
    """Conditional integration: while the command sent falls short of the follower's output
    (the acceleration limit holds the walker back) a push does not raise ``v_hat``; while the
    walker was sent more than the output, a pull does not lower it; unknown (NaN) or within
    ``windup_tol``: the plain integration."""
    dt, f = 0.01, 30.0
    held, free, plain = SpeedFollower(), SpeedFollower(), SpeedFollower()
    for _ in range(50):
        held.step(dt, f, sent=0.0)  # the walker did not move
        free.step(dt, f, sent=free.v)  # it went exactly as asked
        plain.step(dt, f)
    k = FollowerParams().adapt_gain
    one = dt * k * (f - FollowerParams().force_ref)
    assert held.v_hat == pytest.approx(one)  # the first tick only (nothing sent yet to miss)
    assert free.v_hat == pytest.approx(50 * one) and plain.v_hat == free.v_hat
    ahead = SpeedFollower()
    ahead.v_hat = 0.3
    ahead.step(dt, 0.0, sent=0.0)
    v0 = ahead.v_hat
    for _ in range(20):
        ahead.step(dt, -20.0, sent=ahead.v + 0.2)  # a pull while the walker ran ahead of it
    assert ahead.v_hat == v0
    off = SpeedFollower(FollowerParams(windup_tol=math.inf))
    for _ in range(50):
        off.step(dt, f, sent=0.0)
    assert off.v_hat == pytest.approx(50 * one)
    with pytest.raises(ParameterError, match="windup_tol"):
        FollowerParams(windup_tol=0.0)


@pytest.mark.parametrize("v_max", [0.3, 0.45, 0.6])
def test_the_speed_limit_holds_the_estimate_like_the_acceleration_limit(v_max):
    """At the forward speed limit the walker sends ``v_max``: while the output is more than
    ``windup_tol`` above it a push does not raise ``v_hat`` (0.7.0 let it rise to the limit,
    where a fast walker's slow half-stride met a walker at full speed); within the tolerance
    the estimate rises as before, and never above ``v_max``."""
    p = FollowerParams(v_max=v_max)
    dt, tol = 0.01, p.windup_tol
    for f in (10.0, 30.0, 60.0):  # the admittance's share f / Upsilon_a, m/s
        fol = SpeedFollower(p)
        fol.v_hat, fol.u = v_max - 0.2, f / p.damping  # the admittance settled on the push
        fol.v = fol.v_hat + fol.u
        sent = min(fol.v, v_max)
        for _ in range(3000):
            fol.step(dt, f, sent=sent)
            sent = min(fol.v, v_max)  # the safety layer's speed limit (no acceleration limit)
        u = fol.u
        if u > 0.2 + tol:  # above the limit by more than tol from the start: never raised
            assert fol.v_hat == pytest.approx(v_max - 0.2, abs=1e-12)
        else:  # raised until the output reached the limit plus the tolerance, or the cap
            assert fol.v_hat <= v_max + 1e-12
            assert fol.v_hat == pytest.approx(min(v_max, v_max + tol - u), abs=2e-3)
