"""Each safety monitor on its own: its hazard detected, its normal case passed, its params."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.safety import (
    Action,
    BiasDrift,
    FallParams,
    FallPatterns,
    FrozenSignal,
    HandsOffTimeout,
    HandsOnDetector,
    MeasuredMotion,
    Observation,
    SampleValidity,
    SensorRange,
    SensorRangeParams,
    Staleness,
    Supervisor,
    UserProfile,
    parse_vector,
)

DT = 0.01
RANGE = (500.0, 500.0, 900.0, 20.0)


def obs(t=0.0, w=(0.0, 0.0, 0.0, 0.0), **kw):
    o = Observation(t=t, stamp=kw.pop("stamp", t), raw=w, wrench=parse_vector(w, 4), **kw)
    return o


anything = st.one_of(
    st.none(),
    st.text(max_size=5),
    st.floats(allow_nan=True),
    st.lists(
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.text(max_size=2),
            st.none(),
            st.booleans(),
        ),
        max_size=6,
    ),  # fmt: skip
    st.dictionaries(st.text(max_size=2), st.floats(), max_size=3),
    st.builds(lambda n, m: np.zeros((n, m)), st.integers(0, 3), st.integers(0, 5)),
)


@given(anything)
@settings(max_examples=300, deadline=None)
def test_parse_vector_never_raises(raw):
    out = parse_vector(raw, 4)
    assert out is None or (len(out) == 4 and all(isinstance(v, float) for v in out))


@given(anything)
@settings(max_examples=300, deadline=None)
def test_every_walker_monitor_survives_any_input(raw):
    from wmm_assist.safety import WalkerSafety

    s = WalkerSafety()
    for k in range(3):
        o = s.observe(k * DT, raw, k * DT, False, (0.0, 0.0, 0.0), ())
        cmd = s.command(DT, (0.1, 0.0, 0.0) if s.running else None, k * DT)
        assert all(math.isfinite(v) for v in cmd.velocity)
    if o.wrench is None:
        assert s.supervisor.fault.code == "malformed"


def test_sample_validity():
    m = SampleValidity()
    assert m.check(obs(w=(1.0, 2.0, 3.0, 4.0))) is None
    assert m.check(obs(w=(1.0, 2.0, 3.0))).code == "malformed"
    assert m.check(obs(w=(math.nan, 0.0, 0.0, 0.0))).code == "non_finite"
    assert m.check(obs(w=(0.0, 0.0, -math.inf, 0.0))).code == "non_finite"


def test_range_is_strict_and_reads_the_flag():
    m = SensorRange(SensorRangeParams(RANGE, margin=0.95))
    assert m.check(obs(w=(474.9, 0.0, 0.0, 0.0))) is None
    assert m.check(obs(w=(475.0, 0.0, 0.0, 0.0))).code == "out_of_range"  # margin, strict
    assert m.check(obs(w=(500.0, 0.0, 0.0, 0.0))).code == "out_of_range"  # clipped at range
    assert m.check(obs(w=(0.0, 0.0, 0.0, -19.0))).code == "out_of_range"
    assert m.check(obs(w=(1.0, 0.0, 0.0, 0.0), out_of_range=True)).code == "out_of_range"
    exact = SensorRange(SensorRangeParams(RANGE, margin=1.0))
    assert exact.check(obs(w=(0.0, 0.0, 900.0, 0.0))) is not None  # |w| = range is a fault
    with pytest.raises(ParameterError, match="margin"):
        SensorRangeParams(RANGE, margin=1.2)


def test_staleness():
    m = Staleness()
    assert m.check(obs(t=1.0, stamp=0.96)) is None
    assert m.check(obs(t=1.0, stamp=0.949)).code == "stale"
    assert m.check(obs(t=1.0, stamp=1.01)).code == "stale"  # from the future
    assert m.check(obs(t=1.0, stamp=math.nan)).code == "stale"
    assert m.check(obs(t=1.0, stamp=0.955)).code == "stale"  # stamp went back from 0.96


@pytest.mark.parametrize("noise", [0.2, 0.05])
def test_frozen_signal_detected_and_live_noise_passes(noise):
    rng = np.random.default_rng(0)
    m = FrozenSignal()
    for k in range(2000):  # a live sensor: never a false alarm
        w = tuple((np.array([15.0, 0.0, -10.0, 0.0]) + rng.normal(0, noise, 4)).tolist())
        assert m.check(obs(t=k * DT, w=w)) is None
    frozen = w
    hits = [m.check(obs(t=(2000 + j) * DT, w=frozen)) for j in range(10)]
    first = next(j for j, h in enumerate(hits) if h is not None)
    # the last live sample is the reference: 50 ms after it, the fault
    assert first == 4 and hits[first].code == "frozen"


def test_bias_drift_hands_off_only():
    m = BiasDrift(dt=DT)
    rng = np.random.default_rng(1)
    for k in range(100):  # hands on: not checked
        w = (10.0 + rng.normal(0, 0.2), 0.0, -10.0, 0.0)
        assert m.check(obs(t=k * DT, w=w, hands_on=True)) is None
    for k in range(100):  # hands off, tared: fine
        w = tuple(rng.normal(0, 0.2, 4).tolist())
        assert m.check(obs(t=k * DT, w=w)) is None
    hits = []
    for k in range(100):  # hands off, +5 N of f_x bias
        w = tuple((rng.normal(0, 0.2, 4) + [5.0, 0, 0, 0]).tolist())
        hits.append(m.check(obs(t=k * DT, w=w)))
    assert any(h is not None and h.code == "bias_drift" for h in hits)
    m.reset()
    up = [m.check(obs(t=k * DT, w=(0.0, 0.0, 4.0 + rng.normal(0, 0.2), 0.0))) for k in range(60)]
    assert up[-1] is not None and "upward" in up[-1].detail


def _person(t, rng, push=15.0, load=10.0):
    ph = math.sin(2 * math.pi * t / 2.25)
    n = rng.normal(0, 0.2, 4)
    return (push + 5 * ph + n[0], n[1], -(load + 3 * ph) + n[2], n[3])


def test_hands_on_person_yes_bag_and_tare_error_no():
    rng = np.random.default_rng(2)
    cases = {
        "person": lambda t: _person(t, rng),
        "bag_250g": lambda t: (rng.normal(0, 0.2), rng.normal(0, 0.2), -2.5 + rng.normal(0, 0.2), 0.0),
        "bag_2kg": lambda t: (rng.normal(0, 0.2), rng.normal(0, 0.2), -19.6 + rng.normal(0, 0.2), 0.0),
        "tare_fx_8N": lambda t: (8.0 + rng.normal(0, 0.2), 0.0, rng.normal(0, 0.2), 0.0),
    }  # fmt: skip
    for name, gen in cases.items():
        d = HandsOnDetector(dt=DT)
        on = [d.update(obs(t=k * DT, w=gen(k * DT))) for k in range(500)]
        if name == "person":
            assert all(on[60:]), name
        else:
            assert not any(on), name


def test_hands_off_timeout_only_while_moving():
    m = HandsOffTimeout()
    for k in range(100):  # standing, nobody holding: fine
        assert m.check(obs(t=k * DT)) is None
    hits = [m.check(obs(t=1.0 + k * DT, command=(0.1, 0.0, 0.0))) for k in range(60)]
    first = next(k for k, h in enumerate(hits) if h is not None)
    assert first == 50 and hits[first].code == "hands_off"


@pytest.mark.parametrize(
    "w, code",
    [
        ((20.0, 0.0, -52.0, 0.0), "heavy_lean"),
        ((499.0, 0.0, -10.0, 0.0), "push_excess"),
        ((-60.0, 0.0, -30.0, 0.0), "pull_back"),
        ((10.0, 80.0, -10.0, 0.0), "side_push"),
        ((10.0, -46.0, -10.0, 0.0), "side_push"),
    ],
)
def test_fall_patterns(w, code):
    f = FallPatterns().check(obs(w=w))
    assert f is not None and f.code == code and f.action is Action.EMERGENCY


def test_normal_walking_and_leaning_raise_no_fall():
    m = FallPatterns()
    rng = np.random.default_rng(3)
    for k in range(5000):
        assert m.check(obs(t=k * DT, w=_person(k * DT, rng), velocity=(0.2, 0, 0))) is None
    assert m.check(obs(w=(20.0, 0.0, -35.0, 0.0))) is None  # the Fig 6 lean


def test_load_loss_while_moving_not_at_rest():
    m = FallPatterns()
    m.check(obs(t=0.0, w=(10.0, 0.0, -12.0, 0.0), velocity=(0.2, 0, 0)))
    f = m.check(obs(t=0.01, w=(0.0, 0.0, -0.5, 0.0), velocity=(0.2, 0, 0)))
    assert f is not None and f.code == "load_loss"
    m.reset()
    m.check(obs(t=0.0, w=(10.0, 0.0, -12.0, 0.0)))
    assert m.check(obs(t=0.01, w=(0.0, 0.0, -0.5, 0.0))) is None  # standing: a normal let-go


def test_thresholds_relative_to_the_user_within_floor_and_hard():
    p = FallParams()
    assert p.thresholds(None) == {"lean": 40.0, "push": 40.0, "pull": 25.0, "side": 45.0}
    strong = UserProfile(push_p99=45.0, pull_p01=-5.0, side_p99=4.0, load_p99=30.0, load_mean=25)
    th = p.thresholds(strong)
    assert th["push"] == pytest.approx(1.5 * 45 + 10)  # a stiff-armed user pushes harder
    assert th["lean"] == pytest.approx(50.0)
    huge = UserProfile(push_p99=400.0, pull_p01=-100.0, side_p99=100.0, load_p99=300.0)
    assert p.thresholds(huge) == {"lean": 60.0, "push": 120.0, "pull": 40.0, "side": 60.0}
    m = FallPatterns(profile=huge)
    assert m.check(obs(w=(499.0, 0.0, -10.0, 0.0))).code == "push_excess"  # hard limit stays


def test_profile_from_walks():
    rng = np.random.default_rng(4)
    t = np.arange(0, 30, DT)
    fx = 15 + 5 * np.sin(2 * np.pi * t / 2.25) + rng.normal(0, 0.2, t.size)
    fz = -(10 + 3 * np.sin(2 * np.pi * t / 2.25))
    prof = UserProfile.from_walks(fx, np.zeros_like(fx), fz)
    assert prof.push_p99 == pytest.approx(20.0, abs=0.6)
    assert prof.load_p99 == pytest.approx(13.0, abs=0.2)
    assert prof.pull_p01 == 0.0
    with pytest.raises(ParameterError, match="fx.size"):
        UserProfile.from_walks(fx[:10], fx[:10], fz[:10])


def test_measured_motion():
    m = MeasuredMotion()
    assert m.check(obs(velocity=(math.nan, 0, 0))).code == "bad_state"
    o = obs(velocity=(0.1, 0, 0))
    o.extra["q"] = (0.0, math.nan)
    assert m.check(o).code == "bad_state"
    m.reset()
    assert m.check(obs(velocity=(1.0, 0, 0))).code == "overspeed"
    m.reset()
    hits = [m.check(obs(t=k * DT, velocity=(0.04 * k, 0, 0))) for k in range(8)]
    assert any(h is not None and h.code == "overaccel" for h in hits)  # 4 m/s^2


def test_supervisor_reports_a_raising_monitor_as_a_fault():
    class Broken:
        name = "broken"

        def reset(self):
            pass

        def check(self, o):
            raise RuntimeError("boom")

    sup = Supervisor([Broken()])
    f = sup.observe(obs(t=0.5))
    assert f.code == "monitor_error" and f.monitor == "broken" and "boom" in f.detail
    assert sup.events == [(0.5, "safety:monitor_error", "broken: RuntimeError: boom")]
    assert not sup.running


def test_comanip_tool_force_and_step():
    from wmm_assist.safety import ToolForceLimit

    m = ToolForceLimit()
    o = Observation(t=0.0, stamp=0.0, wrench=(0.0, 0.0, -29.4))
    o.extra["static_force"] = (0.0, 0.0, -29.4)  # a 3 kg object's weight is not a fault
    assert m.check(o) is None
    o2 = Observation(t=0.01, stamp=0.01, wrench=(200.0, 0.0, -29.4))
    assert m.check(o2).code == "tool_force"
    m.reset()
    m.check(Observation(t=0.0, stamp=0.0, wrench=(0.0, 0.0, 0.0)))
    f = m.check(Observation(t=0.01, stamp=0.01, wrench=(100.0, 0.0, 0.0)))
    assert f.code == "force_step"


def test_comanip_grip_loss():
    from wmm_assist.safety import GripLoss

    m = GripLoss()
    seq = [12.0] * 50 + [0.5] * 40
    hits = []
    for k, h in enumerate(seq):
        o = Observation(t=k * DT)
        o.extra["human_force"] = h
        hits.append(m.check(o))
    first = next(k for k, h in enumerate(hits) if h is not None)
    assert first == 50 + 30 and hits[first].code == "grip_loss"
    m.reset()  # never held: a force near 0 is not a grip loss
    o = Observation(t=0.0)
    o.extra["human_force"] = 0.0
    assert all(m.check(o) is None for _ in range(100))


def test_comanip_torque_saturation():
    from wmm_assist.safety import TorqueSaturation

    m = TorqueSaturation()
    tau = np.array([39.5, 0, 0, 0, 0, 0, 0.0])
    hits = [m.check(Observation(t=k * DT, joint_torque=tau)) for k in range(30)]
    first = next(k for k, h in enumerate(hits) if h is not None)
    assert first == 20 and "joint 1" in hits[first].detail
    m.reset()
    ok = np.array([30.0, 30, 30, 30, 12, 12, 12])
    assert all(m.check(Observation(t=k * DT, joint_torque=ok)) is None for k in range(100))
    assert m.check(Observation(t=0, joint_torque=np.full(7, np.nan))).code == "bad_state"


def test_push_of_a_fast_steady_walk_is_not_a_fall():
    """A user walking at 0.6 m/s pushes the VAC with about 45 N: not an emergency, while the
    same push on a walker that stands still (a fall onto it) is one, and the hard limit stays."""
    m = FallPatterns()
    fast = Observation(t=1.0, wrench=(46.0, 0.0, -10.0, 0.0), velocity=(0.6, 0.0, 0.0))
    assert m.check(fast) is None
    still = Observation(t=1.0, wrench=(46.0, 0.0, -10.0, 0.0), velocity=(0.0, 0.0, 0.0))
    assert m.check(still).code == "push_excess"
    hard = Observation(t=1.0, wrench=(125.0, 0.0, -10.0, 0.0), velocity=(5.0, 0.0, 0.0))
    assert m.check(hard).code == "push_excess"
    backwards = Observation(t=1.0, wrench=(46.0, 0.0, -10.0, 0.0), velocity=(-0.6, 0.0, 0.0))
    assert m.check(backwards).code == "push_excess"


def test_a_steady_heavy_support_load_is_not_a_fall_but_a_stumble_on_it_is():
    m = FallPatterns()
    dt = 0.01
    # 38 N of steady support with a +-6 N gait swing for 10 s: no fault
    for k in range(1000):
        t = k * dt
        fz = -(38.0 + 6.0 * math.sin(2 * math.pi * t / 1.2))
        assert m.check(Observation(t=t, wrench=(10.0, 0.0, fz, 0.0))) is None, t
    # a stumble: the load rises by 25 N within 0.2 s -> heavy lean before it ends
    hits = []
    for k in range(1000, 1030):
        t = k * dt
        fz = -(38.0 + min(25.0, 25.0 * (t - 10.0) / 0.2))
        hits.append(m.check(Observation(t=t, wrench=(10.0, 0.0, fz, 0.0))))
    codes = [h.code for h in hits if h is not None]
    assert codes and codes[0] == "heavy_lean"
    # the hard limit stays whatever the average
    m2 = FallPatterns()
    for k in range(2000):
        m2.check(Observation(t=k * dt, wrench=(0.0, 0.0, -55.0, 0.0)))
    assert m2.check(Observation(t=20.0, wrench=(0.0, 0.0, -61.0, 0.0))).code == "heavy_lean"
