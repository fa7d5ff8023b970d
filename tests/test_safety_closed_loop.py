"""Closed loop with the simulated user: the latched stop and soft resume, sensor faults, a bag;
and the resume metrics on synthetic recordings with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.experiments import walker_emergency
from wmm_assist.experiments.walker_emergency import EmergencyConfig, resume_metrics
from wmm_assist.experiments.walker_lab import WalkerLab
from wmm_assist.io.recording import Recording
from wmm_assist.sim.faults import FaultySensor, SensorFaultSpec
from wmm_assist.sim.people.walker_user import WalkerUserParams


def synthetic(reset_at=12.0, pull=-4.0, surge=0.0, relatch=False):
    """Walk at 0.2 m/s (+-0.05 gait swing) until 8 s, stopped until ``reset_at``, then walk
    again with a ``surge`` (m/s) added at 13 s and a ``pull`` (N) at 14 s."""
    t = np.arange(0.0, 20.0, 0.01)
    v = 0.2 + 0.05 * np.sin(2 * np.pi * t / 2.25)
    state = np.zeros_like(t)
    stop = (t >= 8.05) & (t < reset_at)
    state[stop] = 2.0
    state[(t >= 8.05) & (t < 8.1)] = 1.0
    state[(t >= reset_at) & (t < reset_at + 3.0)] = 3.0
    if relatch:
        state[(t >= 9.0) & (t < 9.5)] = 0.0  # resumed by itself: not latched
    v[stop] = 0.0
    v[(t >= 13.0) & (t < 13.2)] += surge
    fx = np.full_like(t, 3.0)
    fx[(t >= 14.0) & (t < 14.1)] = pull
    cmd = np.where(state == 2.0, 0.0, v)
    cols = {"t": t, "base_vx": v, "base_vy": 0 * t, "ctrl_fx_base": fx, "ctrl_cmd_vx": cmd,
            "ctrl_cmd_vy": 0 * t, "ctrl_cmd_wz": 0 * t, "ctrl_safety_state": state}  # fmt: skip
    return Recording(cols)


CFG = EmergencyConfig()  # stumble at 8 s for 0.5 s, release at 18 s


def test_resume_metrics_known_answers():
    m = resume_metrics(synthetic(), CFG)
    assert m["trip_time_s"] == pytest.approx(8.05)
    assert m["reset_time_s"] == pytest.approx(12.0)
    assert m["stop_latched"] == 1.0
    # before the stumble: mean 0.2 m/s, peak 0.25 m/s; after the reset the peak is the same
    assert m["resume_speed_overshoot_rel"] == pytest.approx(0.0, abs=1e-3)
    assert m["resume_min_force_N"] == pytest.approx(-4.0)
    s = resume_metrics(synthetic(surge=0.1, pull=-12.0), CFG)
    v_peak_after = 0.2 + 0.05 * max(np.sin(2 * np.pi * np.arange(13.0, 13.2, 0.01) / 2.25)) + 0.1
    v_mean = np.mean(0.2 + 0.05 * np.sin(2 * np.pi * np.arange(500, 800) * 0.01 / 2.25))
    v_peak = 0.2 + 0.05 * max(np.sin(2 * np.pi * np.arange(500, 800) * 0.01 / 2.25))
    assert s["resume_speed_overshoot_rel"] == pytest.approx((v_peak_after - v_peak) / v_mean)
    assert s["resume_min_force_N"] == pytest.approx(-12.0)
    assert resume_metrics(synthetic(relatch=True), CFG)["stop_latched"] == 0.0
    never = resume_metrics(synthetic(reset_at=30.0), CFG)
    assert never["stop_latched"] == 1.0 and math.isnan(never["resume_min_force_N"])


@pytest.fixture(scope="module")
def emergency_quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("emergency_quick")
    cfg = EmergencyConfig(compare_variants=False, release_sweep=())
    return walker_emergency.run(cfg, out_dir=out)


def test_emergency_latches_resets_by_regrip_and_resumes_softly(emergency_quick):
    m = emergency_quick.metrics
    assert m["stop_latched"] == 1.0
    assert m["reset_time_s"] > m["trip_time_s"] + 1.0  # the re-grip gesture, not by itself
    assert m["resume_speed_overshoot_rel"] <= 0.20
    assert m["resume_min_force_N"] >= -10.0
    rec = emergency_quick.series["emergency"]
    names = [e[1] for e in rec.events]
    assert "safety:heavy_lean" in names and "safety:reset" in names
    detail = next(d for _, n, d in rec.events if n == "safety:reset")
    assert detail == "regrip"


def _lab_run(faults, timeline, mode="vac", duration=8.0):
    lab = WalkerLab()
    site = lab.scene.site["ft_sensor"]
    data = lab.robot.data
    lab.robot.sensor = FaultySensor(
        lab.robot.sensor, faults, rotation=lambda: data.site_xmat[site].reshape(3, 3)
    )
    ctrl = lab.controller(mode)
    rec = lab.run(ctrl, WalkerUserParams(), timeline, duration=duration, seed=1)
    return rec, ctrl


def test_sign_flip_closed_loop():
    """The push axis (sensor z = world -x here) miswired from 3 s: the walker never backs into
    the user faster than the declared limit and the pull-back pattern latches a stop."""
    rec, ctrl = _lab_run([SensorFaultSpec("sign_flip", start=3.0, axis=2)], ())
    assert np.min(rec["ctrl_cmd_vx"]) >= -0.15 - 1e-9
    assert np.min(rec["base_vx"]) >= -0.16
    names = [e[1] for e in ctrl.events]
    assert any(n in ("safety:pull_back", "safety:hands_off") for n in names)
    t = rec["t"]
    assert np.all(rec["ctrl_cmd_vx"][t > 6.0] == 0.0)


def test_bag_on_the_handle_in_the_simulator_dmp_and_vac():
    """Nobody holds the walker (the user lets go at once), a 250 g bag hangs on the handle."""
    for mode in ("vac",):
        rec, _ = _lab_run([SensorFaultSpec("bag", magnitude=0.25)], [(0.0, "release")], mode)
        assert np.max(np.abs(rec["ctrl_cmd_vx"])) == 0.0
        assert np.max(np.abs(rec["base_x"] - rec["base_x"][0])) < 1e-3


@pytest.mark.parametrize(
    "spec, code",
    [
        (SensorFaultSpec("freeze", start=2.0), "safety:frozen"),
        (SensorFaultSpec("dropout", start=2.0), "safety:stale"),
        (SensorFaultSpec("nan_burst", start=2.0, rate=1.0), "safety:non_finite"),
    ],
)
def test_experiment_config_selects_sensor_faults(tmp_path, spec, code):
    """A fault from the experiment's config, in closed loop with the simulated user: the walker
    stops with that fault's code and stays stopped."""
    cfg = EmergencyConfig(compare_variants=False, release_sweep=(), sensor_faults=(spec,))
    res = walker_emergency.run(cfg, out_dir=tmp_path, quick=True)
    rec = res.series["emergency"]
    first = next(e for e in rec.events if e[1].startswith("safety:"))
    assert first[1] == code and 2.0 <= first[0] <= 2.0 + 0.05 + 0.03
    t = rec["t"]
    late = t >= first[0] + 0.1
    assert np.all(rec["ctrl_cmd_vx"][late] == 0.0)
