"""Fig 11 metrics (experiments/walker_emergency/metrics.py) on a synthetic stumble: a known
trigger time, a linear brake ramp, a known drift after release; edge cases."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError, RecordingError
from wmm_assist.experiments.walker_emergency.metrics import (
    brake_stop_bound,
    drift_sweep_summary,
    emergency_metrics,
    variant_metrics,
)

CFG = SimpleNamespace(stumble_time=4.0, release_time=8.0)
V0, DECEL, V_DRIFT = 0.2, 0.4, 0.05  # m/s, m/s^2, m/s


def stumble(trigger=True, nan_fz=False):
    """Walk at V0; at 4.0 s f_z = -60 N (limit 40) and the base brakes at DECEL to rest; at
    8.0 s the user lets go and the base creeps at V_DRIFT. Exact positions."""
    t = np.round(np.arange(0.0, 10.0 + 1e-9, 0.01), 10)
    tb = np.clip(t - 4.0, 0.0, V0 / DECEL)
    v = np.where(t < 4.0, V0, np.maximum(V0 - DECEL * (t - 4.0), 0.0))
    v = np.where(t >= 8.0, V_DRIFT, v)
    x = V0 * np.minimum(t, 4.0) + V0 * tb - 0.5 * DECEL * tb**2
    x = x + V_DRIFT * np.clip(t - 8.0, 0.0, None)
    fz = np.full_like(t, -20.0)
    if trigger:
        fz[(t >= 4.0) & (t < 4.5)] = -60.0
    if nan_fz:  # no sample at 4.00 s, nor on every third tick
        fz[::3] = np.nan
        fz[np.isclose(t, 4.0)] = np.nan
    cols = {"t": t, "base_x": x, "base_vx": v, "base_vy": np.zeros_like(t),
            "ctrl_fz_base": fz, "ctrl_cmd_vx": v,
            "ctrl_dmp_delta2": (t >= 4.05).astype(float) * (t < 8.0),
            "ctrl_dmp_g": x + 0.03, "ctrl_dmp_m": x}  # fmt: skip
    for i in range(1, 8):
        cols[f"cmd_joint_{i}"] = np.zeros_like(t)
    return cols


def test_reaction_time_and_distance_of_a_known_brake_ramp():
    m = emergency_metrics(stumble(), CFG, f_z_lim=40.0, accel_limit=1.0)
    assert m["trigger_time_s"] == pytest.approx(4.0)
    assert m["speed_at_trigger_mps"] == pytest.approx(V0)
    # speed < 0.01 m/s first at 4.48 s (V0 - DECEL t < 0.01 for t > 0.475 s, 10 ms grid)
    assert m["reaction_time_s"] == pytest.approx(0.48, abs=1e-9)
    assert m["command_reaction_time_s"] == pytest.approx(0.48, abs=1e-9)
    assert m["distance_after_trigger_m"] == pytest.approx(V0 * 0.48 - 0.5 * DECEL * 0.48**2)
    assert m["dmp_latch_delay_s"] == pytest.approx(0.05, abs=1e-9)
    assert m["min_stop_time_s"] == pytest.approx(V0 / 1.0)
    # release at 8 s, creep for 2 s
    assert m["drift_after_release_m"] == pytest.approx(V_DRIFT * 2.0)
    assert m["speed_at_release_mps"] == pytest.approx(V_DRIFT)
    assert m["tracking_error_at_release_m"] == pytest.approx(0.03)
    assert m["speed_at_end_mps"] == pytest.approx(V_DRIFT)
    assert math.isnan(m["standstill_after_release_s"])  # it never stops again
    assert m["arm_rate_max_radps"] == 0.0


def test_sensor_nans_never_trigger_and_no_crossing_gives_nan():
    m = emergency_metrics(stumble(nan_fz=True), CFG, 40.0, 1.0)
    assert m["trigger_time_s"] == pytest.approx(4.01)  # 4.00 is a NaN row; 4.01 is the first
    m = emergency_metrics(stumble(trigger=False), CFG, 40.0, 1.0)
    for key in ("trigger_time_s", "reaction_time_s", "distance_after_trigger_m",
                "speed_at_trigger_mps"):  # fmt: skip
        assert math.isnan(m[key])
    assert m["drift_after_release_m"] == pytest.approx(0.1)  # still measured


def test_release_after_the_end_is_measured_at_the_last_row():
    m = emergency_metrics(stumble(), SimpleNamespace(stumble_time=4.0, release_time=50.0), 40, 1)
    assert m["release_time_s"] == pytest.approx(10.0) and m["drift_after_release_m"] == 0.0


def test_empty_recording_raises():
    empty = {k: np.array([]) for k in stumble()}
    with pytest.raises(RecordingError, match="no rows"):
        emergency_metrics(empty, CFG, 40.0, 1.0)


def test_brake_stop_bound():
    assert brake_stop_bound(0.2, 2.0, 0.01, 0.002) == pytest.approx(0.112)
    assert math.isnan(brake_stop_bound(math.nan, 2.0, 0.01, 0.002))
    with pytest.raises(ParameterError, match="decel"):
        brake_stop_bound(0.2, 0.0, 0.01, 0.0)


def test_variant_and_sweep_summaries():
    base = {"reaction_time_s": 0.4, "distance_after_trigger_m": 0.05, "drift_after_release_m": 0.2}
    m = variant_metrics({"barrier_only": base, "paper_release": {**base, "reaction_time_s": 0.1}})
    assert m["reaction_time_barrier_only_s"] == 0.4
    assert m["reaction_time_paper_release_s"] == 0.1
    assert m["drift_after_release_paper_m"] == 0.2
    assert variant_metrics({}) == {}
    s = drift_sweep_summary({"default": [0.01, 0.03, 0.02], "paper": [0.1, 0.05, 0.09]})
    assert s["drift_sweep_count"] == 3.0
    assert s["drift_sweep_max_m"] == 0.03 and s["drift_sweep_min_m"] == 0.01
    assert s["drift_sweep_mean_m"] == pytest.approx(0.02)
    assert s["drift_sweep_paper_mean_m"] == pytest.approx(0.08)
    for bad in (
        {"default": [], "paper": []},
        {"default": [0.1]},
        {"default": [1], "paper": [1, 2]},
    ):
        with pytest.raises(ParameterError, match="drifts"):
            drift_sweep_summary(bad)
