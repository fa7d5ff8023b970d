"""The fuzz campaign: long seeded streams of faults through the walker's safety layer and VAC.

Every fault class drives :class:`WalkerSafety` + :class:`WalkerVac` tick by tick (no MuJoCo)
over a synthetic walk with fault episodes at random times and API resets after each latch.
Per tick: no exception escapes, the command is finite and inside the declared limits (box;
rate while running; the declared brake profile while braking), a fault that is detectable is
detected on that tick, the command is exactly zero within 100 ms of the trip, and a latched
stop never resumes without a reset. The default suite runs 2e4 ticks per class; the slow
suite (``pytest -m slow``) runs 1e5 per class.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.control import WalkerVac
from wmm_assist.safety import StopState, WalkerSafety

DT = 0.01
RANGE = (500.0, 500.0, 900.0, 20.0)
STOPPED = (StopState.BRAKING, StopState.LATCHED)
CLASSES = (
    "nan_inf",
    "beyond_range",
    "frozen",
    "dropout",
    "malformed",
    "sign_flip",
    "bias_drift",
    "step_200N",
    "random_walk",
    "bag",
    "pull_back",
    "side_push",
    "stumble",
    "nan_joint_state",
)


def walking(t, rng):
    """A person walking at the handle: push and load with the gait ripple, sensor noise."""
    ph = math.sin(2.0 * math.pi * t / 2.25)
    n = rng.normal(0.0, 0.2, 4)
    return [15.0 + 5.0 * ph + n[0], n[1], -(10.0 + 3.0 * ph) + n[2], 0.05 * n[3]]


def run_stream(cls: str, n_ticks: int, seed: int):
    rng = np.random.default_rng(seed)
    safety = WalkerSafety()
    vac = WalkerVac()
    lim = safety.params.limits
    brake = safety.params.brake
    lo, hi, acc = lim.lower, lim.upper, lim.accel
    prev_v = (0.0, 0.0, 0.0)
    prev_state = StopState.RUNNING
    resets_seen = 0
    ep_start = rng.uniform(2.0, 5.0)  # next fault episode
    ep_end = -1.0
    ep = {}
    trip_t = math.nan
    brake_v0 = None
    latched_since = math.nan
    last_good_stamp = 0.0
    bias = 0.0
    detect_due: float = math.nan  # time by which the current episode must be detected
    n_trips = 0
    n_missed = 0
    prev_raw: object = None
    for k in range(n_ticks):
        t = k * DT
        if t >= ep_start and ep_end < ep_start:
            ep_end = t + rng.uniform(0.2, 1.5)
            ep = {"comp": int(rng.integers(0, 4)), "sign": float(rng.choice((-1.0, 1.0)))}
            ep["frozen"] = None
            detect_due = math.nan
        in_ep = ep_start <= t < ep_end
        w = walking(t, rng)
        raw: object = w
        stamp = t
        oor = False
        vel = (prev_v[0], prev_v[1], prev_v[2])
        q = (0.0,) * 10
        if cls == "bias_drift":
            bias = 20.0 * min(1.0, t / 60.0)
            if (t % 8.0) > 6.5:  # the user lets go for 1.5 s every 8 s
                w = [float(x) for x in rng.normal(0.0, 0.2, 4)]
            w[2] += bias
            raw = w
        elif cls == "bag":
            raw = [rng.normal(0, 0.2), rng.normal(0, 0.2), -2.5 + rng.normal(0, 0.2), 0.0]
            if in_ep:  # a heavier bag
                raw[2] = -9.8 + rng.normal(0, 0.2)
        elif cls == "random_walk":
            if "rw" not in ep:
                ep["rw"] = np.array(w)
            ep["rw"] = np.clip(
                ep["rw"] + rng.normal(0.0, 5.0, 4), -1.1 * np.array(RANGE), 1.1 * np.array(RANGE)
            )
            raw = ep["rw"].tolist()
            oor = bool(np.any(np.abs(ep["rw"]) > RANGE))
        elif in_ep:
            c = ep["comp"]
            if cls == "nan_inf":
                w[c] = float(rng.choice((math.nan, math.inf, -math.inf)))
                due = t
            elif cls == "beyond_range":
                v = ep["sign"] * RANGE[c] * rng.uniform(0.951, 1.5)
                oor = abs(v) >= RANGE[c]
                w[c] = max(-RANGE[c], min(RANGE[c], v))
                due = t
            elif cls == "frozen":
                if ep["frozen"] is None:
                    ep["frozen"] = list(prev_raw) if isinstance(prev_raw, list) else w
                    ep["frozen_t"] = t - DT
                w = list(ep["frozen"])
                due = ep["frozen_t"] + 0.05 + 1e-9
            elif cls == "dropout":
                w = list(prev_raw) if isinstance(prev_raw, list) else w
                stamp = last_good_stamp
                due = last_good_stamp + 0.05 + DT + 1e-9
            elif cls == "malformed":
                raw = [
                    w[:3],
                    w + [0.0],
                    None,
                    "fx fy fz tz",
                    np.array([w, w]),
                    {"fx": 1.0},
                    [1.0, "a", 0.0, 0.0],
                    np.array(w, dtype=object),
                    3.0,
                ][int(rng.integers(0, 9))]
                due = t
            elif cls == "sign_flip":
                w[0] = -w[0] * rng.uniform(1.0, 2.5)
                due = t if w[0] < -25.0 else math.nan
            elif cls == "step_200N":
                w[0] += 200.0
                due = t
            elif cls == "pull_back":
                w[0] = -60.0
                w[2] = -30.0
                due = t
            elif cls == "side_push":
                w[1] = 80.0 * ep["sign"]
                due = t
            elif cls == "stumble":
                w[2] = -52.0
                due = t
            elif cls == "nan_joint_state":
                if ep["comp"] % 2:
                    vel = (math.nan, 0.0, 0.0)
                else:
                    q = (0.0,) * 5 + (math.nan,) + (0.0,) * 4
                due = t
            if cls not in ("malformed",):
                raw = w
            if math.isnan(detect_due) and not math.isnan(due):
                detect_due = due
        if not in_ep and cls not in ("dropout",):
            last_good_stamp = stamp
        elif cls == "dropout" and not in_ep:
            last_good_stamp = t
        prev_raw = raw

        # the operator resets 0.5 s after the latch once the input is clean again
        st = safety.supervisor.state
        if st is StopState.LATCHED:
            if math.isnan(latched_since):
                latched_since = t
            if t - latched_since >= 0.5 and not in_ep and t > ep_end + 0.5:
                safety.request_reset(t)
        else:
            latched_since = math.nan
        # one tick, as the walker controller runs it
        obs = safety.observe(t, raw, stamp, oor, vel, q)
        if safety.running:
            f = obs.wrench if obs.hands_on else (0.0, 0.0, 0.0, 0.0)
            desired = vac.step(DT, f)
        else:
            vac.reset()
            desired = None
        cmd = safety.command(DT, desired, t)
        v = cmd.velocity

        # -- invariants ---------------------------------------------------------------
        assert len(v) == 3 and all(math.isfinite(x) for x in v), (cls, k, v)
        assert all(lo[i] - 1e-9 <= v[i] <= hi[i] + 1e-9 for i in range(3)), (cls, k, v)
        state = cmd.state
        resets = safety.supervisor.resets
        if prev_state in STOPPED and state not in STOPPED:
            assert resets > resets_seen, f"{cls}: resumed without a reset at t={t}"
        resets_seen = resets
        if state in STOPPED:
            if prev_state not in STOPPED:
                trip_t = t
                brake_v0 = prev_v
                n_trips += 1
                T = brake.stop_time(brake_v0, DT)
                assert T <= brake.max_stop_time + 1e-12
            # the declared profile: same direction, never growing, zero by 100 ms
            for i in range(3):
                assert v[i] * brake_v0[i] >= 0.0, (cls, k, "reversed")
                assert abs(v[i]) <= abs(prev_v[i]) + 1e-12
            if t - trip_t >= 0.1 - 1e-9:
                assert v == (0.0, 0.0, 0.0), (cls, t, trip_t, v)
        elif prev_state not in STOPPED:
            for i in range(3):
                assert abs(v[i] - prev_v[i]) <= acc[i] * DT + 1e-9, (cls, k, v, prev_v)
        if not math.isnan(detect_due) and t >= detect_due:
            # a detectable fault: stopped on this tick at the latest
            if state not in STOPPED:
                n_missed += 1
            detect_due = math.nan
        if in_ep is False and ep_end >= ep_start and t >= ep_end:
            ep_start = t + rng.uniform(3.0, 6.0)
        prev_v, prev_state = v, state
    return n_trips, n_missed, safety


@pytest.mark.parametrize("cls", CLASSES)
def test_fuzz_stream(cls):
    trips, missed, safety = run_stream(cls, 20_000, seed=CLASSES.index(cls))
    assert missed == 0
    if cls in ("random_walk", "bag", "sign_flip"):
        return
    assert trips >= 10  # every episode trips, each is reset and the walk goes on
    for t, name, detail in safety.events:
        assert name.startswith("safety:") and isinstance(t, float) and detail


@pytest.mark.slow
@pytest.mark.parametrize("cls", CLASSES)
def test_fuzz_stream_long(cls):
    trips, missed, _ = run_stream(cls, 100_000, seed=100 + CLASSES.index(cls))
    assert missed == 0


def test_bag_on_the_handle_never_moves():
    _, _, safety = run_stream("bag", 5_000, seed=3)
    assert not safety.obs.hands_on
    assert safety.supervisor.limiter.prev == (0.0, 0.0, 0.0)


def test_bias_drift_is_caught_while_hands_are_off():
    _, _, safety = run_stream("bias_drift", 6_000, seed=4)
    codes = [name for _, name, _ in safety.events]
    assert "safety:bias_drift" in codes
    t_first = next(t for t, name, _ in safety.events if name == "safety:bias_drift")
    assert t_first < 60.0 * 4.0 / 20.0 + 8.0  # by the first hands-off window past 4 N of bias
