"""Gait period and segmentation on walks like the population's: short periods, noise, stride to
stride variability, a start transient, a drift; the period within 5 %, never a multiple of it."""

from __future__ import annotations

import numpy as np
import pytest

from wmm_assist.core.errors import LearningError
from wmm_assist.io.recording import Recording
from wmm_assist.learning.dmp.gait import estimate_period, learn_gait, segment_gaits
from wmm_assist.learning.dmp.gait_period import nsdf, steady_start
from wmm_assist.skills.walker.learner import learn_from_recordings

DT = 0.01


def walk(
    period,
    seed=0,
    duration=15.0,
    v_ave=0.3,
    swing=0.2,
    stride_cv=0.04,
    rho=0.6,
    noise=0.01,
    rise=0.8,
    drift=0.0,
    start=0.0,
):
    """A walker velocity (m/s) that starts from standstill (first-order rise ``rise`` s from
    ``start`` s), strides of AR(1) durations ``T (1 + cv e_k)``, a gait swing of ``swing`` times
    the speed with a second harmonic, white noise and a linear drift (m/s per s).

    Returns the recording columns and the true stride durations (s)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, DT)
    e, strides = rng.standard_normal(), []
    while sum(strides) < duration + 2 * period:
        strides.append(period * (1.0 + stride_cv * e))
        e = rho * e + np.sqrt(1 - rho * rho) * rng.standard_normal()
    edges = np.concatenate([[0.0], np.cumsum(strides)]) - rng.uniform(0, period)
    phase = np.interp(t, edges, np.arange(edges.size))
    ph = 2 * np.pi * phase
    gait = np.sin(ph) + 0.35 * np.sin(2 * ph + 0.7)
    ramp = np.where(t > start, 1.0 - np.exp(-(t - start) / rise), 0.0)
    v = ramp * (v_ave + drift * (t - duration / 2)) * (1.0 + swing * gait)
    v = v + rng.normal(0.0, noise, t.size)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * DT)])
    inside = (edges[:-1] >= 0) & (edges[1:] <= duration)
    return {"t": t, "x": x, "x_dot": v}, np.asarray(strides)[inside]


CASES = [  # period (s), keyword arguments of walk
    (1.6, {}),
    (1.8, {"noise": 0.03}),
    (2.0, {"stride_cv": 0.05, "rho": 0.9}),
    (2.1, {"swing": 0.08}),  # a small swing: the start ramp is much larger
    (1.7, {"drift": 0.01, "rise": 2.5}),  # a walker still settling for several seconds
    (1.2, {"v_ave": 0.6, "start": 1.0}),
    (2.6, {"v_ave": 0.12}),
    (3.1, {"v_ave": 0.1, "duration": 15.0}),
]


@pytest.mark.parametrize("period,kw", CASES)
@pytest.mark.parametrize("seed", range(4))
def test_period_within_5_percent_never_doubled(period, kw, seed):
    rec, strides = walk(period, seed=seed, **kw)
    p = estimate_period(rec["t"], rec["x_dot"])
    # against the strides this walk actually has (a few of them, AR(1): their mean wanders)
    assert abs(p - strides.mean()) < 0.05 * strides.mean(), (p, strides.mean())
    seg = segment_gaits(rec["t"], rec["x"], rec["x_dot"])
    assert seg.periods.size >= 2
    # the gaits are single strides: their mean matches the strides actually walked
    assert abs(seg.periods.mean() - strides.mean()) < 0.05 * strides.mean()
    assert np.all(seg.periods < 1.5 * period)


def test_three_walks_of_a_short_period_person_learn_the_period():
    recs = [walk(1.65, seed=s, noise=0.02, stride_cv=0.05)[0] for s in range(3)]
    model = learn_gait(recs)
    assert abs(model.t_demo - 1.65) < 0.05 * 1.65
    assert model.periods.size >= 15


def test_the_start_transient_is_not_a_gait():
    rec, _ = walk(2.0, seed=3, rise=1.5, start=0.5)
    seg = segment_gaits(rec["t"], rec["x"], rec["x_dot"])
    i0 = steady_start(rec["x_dot"], 0.9)
    assert rec["t"][i0] > 1.5  # the walker is still accelerating before that
    assert np.all(seg.bounds[:, 0] >= rec["t"][i0])
    # every complete gait covers a full stride's distance, none the slow start
    assert np.all(seg.displacement > 0.8 * 0.3 * 2.0)


def test_nsdf_matches_its_definition():
    x = np.random.default_rng(0).standard_normal(64)
    d = nsdf(x)
    for tau in (0, 1, 7, 30, 63):
        a, b = x[: x.size - tau], x[tau:]
        assert d[tau] == pytest.approx(2 * np.sum(a * b) / np.sum(a * a + b * b), abs=1e-12)
    assert np.all(np.abs(d) <= 1 + 1e-12)


def test_a_walk_too_short_for_its_period_is_an_error_naming_it():
    rec, _ = walk(3.0, duration=6.0)
    with pytest.raises(LearningError, match="too short|no periodic"):
        estimate_period(rec["t"], rec["x_dot"])


def _recording(rec, stop_at=None):
    t = rec["t"]
    emergency = np.zeros_like(t) if stop_at is None else (t >= stop_at).astype(float)
    v = rec["x_dot"] * (1.0 - emergency)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * DT)])
    cols = {"t": t, "base_x": x, "base_vx": v, "fx": 10 + 0 * t, "fz": -20 + 0 * t}
    cols["ctrl_safety_emergency"] = emergency
    return Recording(cols)


def test_the_learner_learns_only_the_walking_before_a_safety_stop():
    good = [_recording(walk(1.8, seed=s)[0]) for s in range(2)]
    stopped = _recording(walk(1.8, seed=5, duration=15.0)[0], stop_at=9.0)
    model = learn_from_recordings([*good, stopped])
    assert abs(model.t_demo - 1.8) < 0.05 * 1.8
    alone = learn_from_recordings([_recording(walk(1.8, seed=5)[0], stop_at=9.0)])
    assert alone.periods.size < model.periods.size
    # a walker stopped from the start has no gait to learn: an error that says why
    with pytest.raises(LearningError, match="safety layer stopped the walker"):
        learn_from_recordings([_recording(walk(1.8, seed=6)[0], stop_at=0.3)])
