"""Gait segmentation, Algorithm 1 (learn_gait) and the gait model file."""

from __future__ import annotations

import numpy as np
import pytest

from wmm_assist.core.errors import LearningError, ModelFileError, ParameterError
from wmm_assist.io.modelfile import load_model, save_model
from wmm_assist.learning.dmp.gait import (
    GaitParams,
    SegmentParams,
    estimate_period,
    learn_gait,
    segment_gaits,
)
from wmm_assist.learning.dmp.gait_model import GaitModel


def walk(period, duration=20.0, dt=0.01, noise=0.01, seed=0, v_ave=0.174, jitter=0.0):
    """Synthetic walker recording: periodic velocity with slowly varying amplitude plus noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, dt)
    if jitter:
        t = t + rng.uniform(-jitter, jitter, t.size) * dt
    amp = 1.0 + 0.25 * np.sin(2 * np.pi * t / 13.7)
    ph = 2 * np.pi * t / period
    v = v_ave + amp * (0.08 * np.sin(ph) + 0.03 * np.sin(2 * ph + 0.5))
    v = v + rng.normal(0.0, noise, t.size)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    return {"t": t, "x": x, "x_dot": v}


@pytest.mark.parametrize("period", [1.2, 2.25, 3.1])
@pytest.mark.parametrize("seed", [0, 1])
def test_period_recovered_within_2_percent(period, seed):
    rec = walk(period, seed=seed)
    assert abs(estimate_period(rec["t"], rec["x_dot"]) - period) < 0.02 * period
    seg = segment_gaits(rec["t"], rec["x"], rec["x_dot"])
    assert seg.periods.size >= 4
    assert abs(seg.periods.mean() - period) < 0.02 * period
    assert np.all(np.abs(seg.periods - period) < 0.3 * period)


def test_segmentation_from_position_only_and_jittered_time():
    rec = walk(2.25, jitter=0.2, noise=0.003)
    seg = segment_gaits(rec["t"], rec["x"])
    assert abs(seg.periods.mean() - 2.25) < 0.02 * 2.25


def test_learn_gait_recovers_period_and_speed():
    model = learn_gait([walk(2.25, seed=3), walk(2.25, seed=4, duration=12.0)])
    assert abs(model.t_demo - 2.25) < 0.02 * 2.25
    assert abs(model.m_dot_ave - 0.174) < 0.02 * 0.174
    assert model.periods.size >= 8
    assert model.m_demo.size == round(model.t_demo / 0.01)
    assert model.weights.shape == (12,)


def test_multiple_recordings_pool_their_gaits():
    a, b = walk(2.25, seed=5), walk(2.25, seed=6, duration=10.0)
    na = segment_gaits(a["t"], a["x"], a["x_dot"]).periods.size
    nb = segment_gaits(b["t"], b["x"], b["x_dot"]).periods.size
    assert learn_gait([a, b]).periods.size == na + nb


def test_every_walk_counts_once_in_the_period():
    # walks of equal length at 1.8, 2.0 and 2.2 s: the fast walk has the most gaits, so the mean
    # gait duration is pulled below the walks' mean period; the walks' mean is not
    walks = [walk(p, duration=15.0, seed=s) for s, p in enumerate((1.8, 2.0, 2.2))]
    by_walk = learn_gait(walks)
    by_gait = learn_gait(walks, GaitParams(period="gaits"))
    acf = [segment_gaits(w["t"], w["x"], w["x_dot"]).period_acf for w in walks]
    assert by_walk.t_demo == pytest.approx(np.mean(acf), rel=1e-12)
    assert by_gait.t_demo == pytest.approx(by_gait.periods.mean(), rel=1e-12)
    assert abs(by_walk.t_demo - 2.0) < 0.005 * 2.0
    assert by_gait.t_demo < by_walk.t_demo - 0.01
    with pytest.raises(ParameterError, match="period"):
        GaitParams(period="median")


def test_manual_boundaries():
    rec = walk(2.0, noise=0.0)
    b = np.array([1.0, 3.0, 5.0, 7.0])
    seg = segment_gaits(rec["t"], rec["x"], boundaries=b)
    np.testing.assert_allclose(seg.periods, [2.0, 2.0, 2.0])
    np.testing.assert_allclose(
        seg.displacement,
        np.interp(b[1:], rec["t"], rec["x"]) - np.interp(b[:-1], rec["t"], rec["x"]),
    )
    model = learn_gait([rec], boundaries=[b])
    assert model.t_demo == pytest.approx(2.0)
    with pytest.raises(ParameterError, match="boundaries"):
        segment_gaits(rec["t"], rec["x"], boundaries=[3.0, 1.0])


def test_too_few_gaits_is_a_learning_error():
    rec = walk(2.25, duration=4.0, noise=0.0)
    with pytest.raises(LearningError, match="need at least 2"):
        learn_gait(rec)
    with pytest.raises(LearningError):
        learn_gait({"t": np.arange(0, 5, 0.01), "x": 0.1 * np.arange(0, 5, 0.01)})


def test_combine_all_matches_mean_on_clean_gaits():
    rec = walk(2.25, noise=0.0)
    rec["x_dot"] = None
    rec.pop("x_dot")
    clean = {"t": rec["t"], "x": 0.174 * rec["t"] + 0.03 * np.sin(2 * np.pi * rec["t"] / 2.25)}
    mean = learn_gait(clean)
    every = learn_gait(clean, GaitParams(combine="all"))
    f_m = mean.forcing(np.linspace(0, mean.t_demo, 50))
    f_a = every.forcing(np.linspace(0, mean.t_demo, 50))
    assert np.max(np.abs(f_m - f_a)) < 0.02 * np.ptp(f_m)


def test_attractor_final_fits_eq20_with_the_final_point():
    clean = {"t": np.arange(0, 12, 0.01)}
    clean["x"] = 0.174 * clean["t"] + 0.03 * np.sin(2 * np.pi * clean["t"] / 2.25)
    final = learn_gait(clean, GaitParams(attractor="final"))
    moving = learn_gait(clean)
    assert final.attractor == "final" and moving.attractor == "moving"
    # same gait, different g_demo: the two forcing terms differ by alpha beta (g_f - g_m(s))
    s = np.linspace(0.2, 2.0, 10)
    g_f = final.m_demo[-1]
    g_m = moving.m_dot_ave * (s + 1.0)
    diff = final.forcing(s) - moving.forcing(s)
    np.testing.assert_allclose(diff, -4.0 * (g_f - g_m), atol=0.03)


def test_segment_params_validation():
    with pytest.raises(ParameterError, match="max_period"):
        SegmentParams(min_period=2.0, max_period=1.0)
    with pytest.raises(ParameterError, match="combine"):
        GaitParams(combine="median")


def test_save_load_round_trip_exact(tmp_path):
    model = learn_gait(walk(2.25))
    path = model.save(tmp_path / "gait")
    assert path.suffix == ".npz"
    back = GaitModel.load(path)
    assert back == model
    for k in ("weights", "centres", "widths", "periods", "m_demo"):
        assert np.array_equal(getattr(back, k), getattr(model, k))
    assert back.t_demo == model.t_demo and back.params == model.params


def test_corrupt_or_mismatched_file_refused(tmp_path):
    model = learn_gait(walk(2.25))
    path = model.save(tmp_path / "gait.npz")
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(raw))
    with pytest.raises(ModelFileError):
        GaitModel.load(bad)
    other = save_model(tmp_path / "other.npz", "gmm", 1, {"a": np.zeros(2)})
    with pytest.raises(ModelFileError, match="gait-dmp"):
        GaitModel.load(other)
    arrays, params, _ = load_model(path, "gait-dmp")
    arrays["weights"] = arrays["weights"][:5]
    short = save_model(tmp_path / "short.npz", "gait-dmp", 1, arrays, params)
    with pytest.raises(ModelFileError, match="weights"):
        GaitModel.load(short)
    with pytest.raises(ModelFileError, match="does not exist"):
        GaitModel.load(tmp_path / "missing.npz")


def _ringing_walk(period=1.42, ring=1.2, duration=15.0, dt=0.01, seed=0, load_swing=1.6):
    """A stiff-armed person: the velocity rings at about ``ring`` s (stronger than the gait, its
    phase wandering as a ringing excited step by step does), the vertical load follows the
    gait."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, dt)
    ph = 2 * np.pi * t / period
    ring_phase = 2 * np.pi * t / ring + np.cumsum(rng.normal(0.0, 0.05, t.size))  # not locked
    v = 0.4 + 0.03 * np.sin(ph) + 0.09 * np.sin(ring_phase) + rng.normal(0, 0.005, t.size)
    fz = -7.0 - load_swing * np.sin(ph + 0.3) + rng.normal(0.0, 0.3, t.size)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)])
    return {"t": t, "x": x, "x_dot": v, "fz": fz}


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_clearer_load_channel_gives_the_period(seed):
    rec = _ringing_walk(seed=seed)
    alone = segment_gaits(rec["t"], rec["x"], rec["x_dot"])
    assert alone.period_acf == pytest.approx(1.2, rel=0.06)  # the ringing, not the gait
    both = segment_gaits(rec["t"], rec["x"], rec["x_dot"], load=rec["fz"])
    assert both.period_acf == pytest.approx(1.42, rel=0.02)
    # learn_gait reads the load from the recording's fz column: its gaits are checked against
    # the load's period (the cut itself stays at velocity minima, docs/equations.md)
    no_load = {k: v for k, v in rec.items() if k != "fz"}
    with_load, without = learn_gait([rec]), learn_gait([no_load])
    assert np.all(np.abs(with_load.periods - 1.42) < 0.3 * 1.42)
    assert np.all(np.abs(without.periods - 1.2) < 0.3 * 1.2)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_load_of_noise_leaves_the_velocity_period(seed):
    rec = walk(2.25, seed=seed)
    noise = np.random.default_rng(seed).normal(-10.0, 1.0, rec["t"].size)
    a = segment_gaits(rec["t"], rec["x"], rec["x_dot"])
    b = segment_gaits(rec["t"], rec["x"], rec["x_dot"], load=noise)
    assert b.period_acf == a.period_acf
    np.testing.assert_array_equal(a.bounds, b.bounds)


def test_load_of_the_wrong_length_is_refused():
    rec = walk(2.25)
    with pytest.raises(ParameterError, match="load"):
        segment_gaits(rec["t"], rec["x"], rec["x_dot"], load=np.zeros(5))
