"""The simulator's sensor fault models (sim/faults.py), each against its definition."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from wmm_assist.core.errors import ConfigError, ParameterError
from wmm_assist.safety import WalkerSafety
from wmm_assist.sim.faults import FaultySensor, SensorFaultSpec, faults_from_dicts
from wmm_assist.sim.sensor import SensorConfig, SimulatedFTSensor

DT = 0.01
TRUE = np.array([15.0, 0.0, -10.0, 0.0, 0.0, 0.0])


def stream(faults, n=400, noise=0.2, rotation=None):
    s = FaultySensor(SimulatedFTSensor(SensorConfig(force_noise_N=noise)), faults, rotation)
    s.reset(0)
    out = []
    for k in range(n):
        t = k * DT
        if s.wants_sample(t):
            s.sample(t, TRUE)
        out.append((t, s.read(t + 0.002)))
    return out


def test_no_fault_is_the_plain_sensor():
    a = stream(())
    plain = SimulatedFTSensor()
    plain.reset(0)
    for t, smp in a:
        if plain.wants_sample(t):
            plain.sample(t, TRUE)
        ref = plain.read(t + 0.002)
        assert smp.stamp == ref.stamp and np.array_equal(smp.wrench, ref.wrench)


def test_freeze_keeps_values_with_fresh_stamps():
    out = stream([SensorFaultSpec("freeze", start=1.0, end=2.0)])
    inside = [s for t, s in out if 1.0 <= s.stamp < 2.0]
    assert len({tuple(s.wrench) for s in inside}) == 1
    assert len({s.stamp for s in inside}) == len(inside)  # fresh stamps
    after = [s for t, s in out if s.stamp >= 2.0]
    assert len({tuple(s.wrench) for s in after}) == len(after)


def test_dropout_holds_an_ageing_stamp():
    out = stream([SensorFaultSpec("dropout", start=1.0, end=1.5)])
    held = [(t, s) for t, s in out if 1.0 <= t < 1.5]
    assert all(s.stamp < 1.0 for _, s in held)
    assert held[-1][0] - held[-1][1].stamp > 0.4


def test_nan_burst_rate_and_length():
    out = stream([SensorFaultSpec("nan_burst", rate=0.1, length=3, seed=1)], n=3000)
    per_sample = {s.stamp: s for _, s in out}  # one entry per sample (a tick may repeat one)
    bad = np.array([np.isnan(s.wrench).all() for s in per_sample.values()])
    runs = [len(list(g)) for v, g in itertools.groupby(bad) if v]
    assert set(runs) <= {3, 6, 9, 12}  # bursts of 3 (back to back ones join)
    assert 0.15 < bad.mean() < 0.35  # 3 * 0.1 / (1 + 0.3 * ...) ~ 0.23


def test_saturate_sets_the_flag():
    out = stream([SensorFaultSpec("saturate", start=1.0, axis=2, magnitude=-2000.0)])
    s = [s for t, s in out if s.stamp >= 1.0][0]
    assert s.wrench[2] == -900.0 and s.out_of_range


def test_bias_drift_sign_flip_step_and_bag():
    out = stream([SensorFaultSpec("bias_drift", start=0.0, end=2.0, axis=2, magnitude=20.0)])
    mid = [s for t, s in out if abs(s.stamp - 1.0) < 1e-9][0]
    late = [s for t, s in out if s.stamp > 3.0][0]
    assert mid.wrench[2] == pytest.approx(-10.0 + 10.0, abs=1.0)
    assert late.wrench[2] == pytest.approx(-10.0 + 20.0, abs=1.0)
    flip = stream([SensorFaultSpec("sign_flip", axis=0)], noise=0.0)
    assert all(s.wrench[0] == -15.0 for _, s in flip)
    step = stream([SensorFaultSpec("step", axis=0, magnitude=200.0)], noise=0.0)
    assert all(s.wrench[0] == 215.0 for _, s in step)
    R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # sensor z = world x
    bag = stream([SensorFaultSpec("bag", magnitude=0.25)], noise=0.0, rotation=lambda: R)
    f_world = R @ (bag[-1][1].wrench[:3] - TRUE[:3])
    np.testing.assert_allclose(f_world, [0.0, 0.0, -9.81 * 0.25], atol=1e-12)


def test_config_list():
    fs = faults_from_dicts(
        [{"kind": "freeze", "start": 8.0, "end": 20.0}, {"kind": "bag", "magnitude": 0.25}]
    )
    assert fs[0].kind == "freeze" and fs[1].magnitude == 0.25
    with pytest.raises(ConfigError, match=r"sensor_faults\[0\]\.kind"):
        faults_from_dicts([{"kind": "gremlin"}])
    with pytest.raises(ConfigError, match=r"sensor_faults\[0\]\.when"):
        faults_from_dicts([{"kind": "freeze", "when": 3}])
    with pytest.raises(ParameterError, match="end"):
        SensorFaultSpec("bias_drift", start=0.0)


@pytest.mark.parametrize(
    "spec, code",
    [
        (SensorFaultSpec("nan_burst", start=3.0, rate=1.0), "non_finite"),
        (SensorFaultSpec("dropout", start=3.0), "stale"),
        (SensorFaultSpec("freeze", start=3.0), "frozen"),
        (SensorFaultSpec("saturate", start=3.0, axis=2, magnitude=2000.0), "out_of_range"),
        (SensorFaultSpec("step", start=3.0, axis=0, magnitude=200.0), "push_excess"),
    ],
)
def test_each_fault_model_trips_the_walker_safety(spec, code):
    """Sensor frame = base frame here (identity); the first fault the supervisor latches."""
    s = FaultySensor(SimulatedFTSensor(), [spec])
    s.reset(0)
    safety = WalkerSafety()
    rng = np.random.default_rng(0)
    for k in range(600):
        t = k * DT
        ph = math.sin(2 * math.pi * t / 2.25)
        if s.wants_sample(t):
            s.sample(t, np.array([15 + 5 * ph, 0.0, -(10 + 3 * ph), 0.0, 0.0, 0.0]))
        smp = s.read(t + 0.002)  # after the sensor's latency
        w = None if smp is None else (smp.wrench[0], smp.wrench[1], smp.wrench[2], smp.wrench[5])
        safety.observe(t, w, math.nan if smp is None else smp.stamp,
                       False if smp is None else smp.out_of_range)  # fmt: skip
        safety.command(DT, (0.1, 0.0, 0.0) if safety.running else None, t)
        rng.random()
    f = safety.supervisor.fault
    assert f is not None and f.code == code and f.t >= 3.0
    assert f.t <= 3.0 + 0.05 + 2 * DT + 1e-9  # detected within its window
