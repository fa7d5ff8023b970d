"""The walker experiments (Figs 6-11), quick versions: directions, metric keys, outputs."""

import json
import math

import numpy as np
import pytest

from wmm_assist.experiments import walker_coupling, walker_dmp, walker_emergency
from wmm_assist.experiments.base import Headline
from wmm_assist.io.config import from_mapping, to_mapping
from wmm_assist.learning.dmp.gait_model import GaitModel


@pytest.fixture(scope="module")
def coupling(tmp_path_factory):
    out = tmp_path_factory.mktemp("coupling")
    return walker_coupling.run(out_dir=out, quick=True), out


@pytest.fixture(scope="module")
def dmp(tmp_path_factory):
    out = tmp_path_factory.mktemp("dmp")
    return walker_dmp.run(out_dir=out, quick=True), out


@pytest.fixture(scope="module")
def emergency(tmp_path_factory):
    out = tmp_path_factory.mktemp("emergency")
    return walker_emergency.run(out_dir=out, quick=True), out


def check_outputs(result, out, module):
    metrics = json.loads((out / "metrics.json").read_text())
    run = json.loads((out / "run.json").read_text())
    assert run["experiment"] == result.name and run["config"]["quick"] is True
    for h in module.HEADLINES:
        assert isinstance(h, Headline)
        assert h.key in metrics
    for fig in result.figures:
        assert fig.exists() and fig.stat().st_size > 10_000
    for name in result.series:
        assert (out / f"{name}.parquet").exists()
    assert metrics["arm_rate_max_radps"] == 0.0  # arm rates exactly zero in every command
    for rec in result.series.values():
        for i in range(1, 8):
            assert np.all(rec[f"cmd_joint_{i}"] == 0.0)
        assert np.all(np.isfinite(rec["wheel_FL"]))
    return metrics


def test_coupling_directions(coupling):
    result, out = coupling
    m = check_outputs(result, out, walker_coupling)
    for k in (
        "proposed_speed_before_mps",
        "proposed_speed_after_mps",
        "conventional_speed_before_mps",
        "conventional_speed_after_mps",
    ):
        assert m[k] > 0.05
    assert m["proposed_speed_after_mps"] < m["proposed_speed_before_mps"]
    assert abs(m["conventional_speed_change"]) <= 0.05
    assert m["proposed_speed_change"] == pytest.approx(
        m["proposed_speed_after_mps"] / m["proposed_speed_before_mps"] - 1.0
    )


def test_dmp_learns_gait_and_reduces_force(dmp):
    result, out = dmp
    m = check_outputs(result, out, walker_dmp)
    assert abs(m["gait_period_s"] / 2.25 - 1.0) <= 0.05
    assert abs(m["gait_speed_mps"] / 0.1741 - 1.0) <= 0.05
    assert m["force_reduction"] > 0.0
    assert m["force_reduction"] == pytest.approx(1 - m["dmp_force_mean_N"] / m["vac_force_mean_N"])
    for k in ("vac_distance_m", "dmp_distance_m"):
        assert m[k] == pytest.approx(1.2, abs=0.02)  # both runs cover the same distance
    model = GaitModel.load(out / "gait_model.npz")
    assert model.t_demo == m["gait_period_s"]
    # the personalisation run with a given model reproduces the same effort metrics
    sim = walker_dmp.simulate_model(model, walker_dmp.DmpConfig().quick(), out / "sim")
    assert sim.metrics["dmp_force_mean_N"] == pytest.approx(m["dmp_force_mean_N"], rel=1e-9)
    assert (out / "sim" / "metrics.json").exists()
    # loop analysis (issue 15): the follow walker has its margin, eq 17 is near marginal
    assert m["loop_phase_margin_deg"] >= 45.0
    assert abs(m["loop_paper_phase_margin_deg"]) < 15.0
    assert m["loop_paper_period_s"] == pytest.approx(2 * math.pi / m["loop_paper_pole_imag"])
    # honest effort (issue 15) and the follow test
    assert m["pull_min_N"] >= -10.0 and m["pull_work_fraction"] <= 0.05
    assert m["power_peak_reduction"] > 0.0 and m["work_reduction"] > 0.0
    assert m["speed_tracking_error"] <= 0.10
    assert m["vac_distance_equal_time_m"] > 0.0 and m["equal_time_s"] > 0.0
    assert m["dmp_alt_distance_m"] == pytest.approx(1.2, abs=0.02)
    assert m["dmp_alt_force_reduction"] == pytest.approx(
        1 - m["dmp_alt_force_mean_N"] / m["vac_force_mean_N"]
    )


def test_loop_margins_analytic():
    # L = 1 / (s (s + 1)): |L| = 1 at w^2 = (sqrt 5 - 1) / 2, PM = 90 - atan(w_c)
    m = walker_dmp.loop_margins([1.0], [1.0, 1.0, 0.0])
    wc = math.sqrt((math.sqrt(5.0) - 1.0) / 2.0)
    assert m["crossover_radps"] == pytest.approx(wc, rel=1e-3)
    assert m["phase_margin_deg"] == pytest.approx(90.0 - math.degrees(math.atan(wc)), abs=0.05)
    assert m["gain_margin_db"] == math.inf
    # closed loop s^2 + s + 1: poles -1/2 +- j sqrt(3)/2, damping ratio 1/2
    assert m["pole_real"] == pytest.approx(-0.5)
    assert m["pole_imag"] == pytest.approx(math.sqrt(3.0) / 2.0)
    assert m["damping_ratio"] == pytest.approx(0.5)
    # L = K / (s + 1)^3: phase -180 deg at w = sqrt 3, |L| = K / 8 there
    m = walker_dmp.loop_margins([4.0], [1.0, 3.0, 3.0, 1.0])
    assert m["phase_crossover_radps"] == pytest.approx(math.sqrt(3.0), rel=1e-3)
    assert m["gain_margin_db"] == pytest.approx(20 * math.log10(2.0), abs=0.01)


def test_force_oscillation_recovers_a_sine():
    from wmm_assist.io.recording import Recording

    t = np.arange(0.0, 30.0, 0.01)
    fx = 5.0 + 12.0 * np.sin(2 * np.pi * t / 5.0) + 4.0 * np.sin(2 * np.pi * t / 2.25)
    rec = Recording({"t": t, "ctrl_fx_base": fx})
    osc = walker_dmp.force_oscillation(rec, 2.25)
    assert osc["osc_period_s"] == pytest.approx(5.0, abs=0.05)
    # the 2.25 s ripple is removed exactly; the 5 s sine is attenuated by sinc(2.25/5)
    gain = abs(np.sinc(2.25 / 5.0))
    assert osc["osc_amplitude_N"] == pytest.approx(12.0 * gain, rel=0.02)


def test_emergency_stops_and_drift_small(emergency):
    result, out = emergency
    m = check_outputs(result, out, walker_emergency)
    assert math.isfinite(m["reaction_time_s"]) and m["reaction_time_s"] > 0.0
    assert m["trigger_time_s"] >= 4.0  # not before the stumble
    rec = result.series["emergency"]
    t = rec["t"]
    stopped = (t >= m["stopped_time_s"]) & (t < m["stopped_time_s"] + 0.3)
    assert np.max(np.abs(rec["base_vx"][stopped])) < 0.02  # it stays stopped for a while
    assert np.nanmax(rec["ctrl_dmp_delta2"][t > m["trigger_time_s"]]) == 1.0
    assert 0.0 <= m["drift_after_release_m"] <= 0.25
    assert m["speed_at_end_mps"] < 0.01
    # the emergency brake: standing still within the ramp time + one tick + the sensor latency
    bound = m["speed_at_trigger_mps"] / m["emergency_decel_mps2"] + 0.01 + 0.002
    assert m["brake_stop_bound_s"] == pytest.approx(bound)
    assert m["reaction_time_s"] <= bound + 1e-9
    # the barrier alone (the paper's Algorithm 2) is much slower; informational metric
    assert m["reaction_time_barrier_only_s"] > m["reaction_time_s"]
    assert 0.0 <= m["drift_after_release_paper_m"] < 0.25
    # re-anchoring on contact loss (the default) never drifts more than the literal release
    assert m["drift_after_release_m"] <= m["drift_after_release_paper_m"] + 0.005
    for name, r in result.series.items():
        dv = np.diff(r["ctrl_cmd_vx"])
        assert np.all(np.isfinite(r["ctrl_cmd_vx"])), name
        assert np.all(np.abs(r["ctrl_cmd_vx"]) <= 1.0), name
        braking = (r["ctrl_brake"][1:] > 0.5) & (r["ctrl_brake"][:-1] > 0.5)
        # while braking the command only falls, by at most the emergency deceleration
        assert np.all(np.abs(dv[braking]) <= m["emergency_decel_mps2"] * 0.01 + 1e-9), name
    assert np.nanmax(result.series["emergency"]["ctrl_brake"]) == 1.0
    assert np.nanmax(result.series["emergency_barrier_only"]["ctrl_brake"]) == 0.0


def test_configs_validate_and_round_trip():
    for cls in (
        walker_coupling.CouplingConfig,
        walker_dmp.DmpConfig,
        walker_emergency.EmergencyConfig,
    ):
        cfg = cls()
        assert from_mapping(cls, to_mapping(cfg)) == cfg
    with pytest.raises(ValueError, match="duration"):
        walker_coupling.CouplingConfig(duration=5.0)
    with pytest.raises(ValueError, match="demo_seeds"):
        walker_dmp.DmpConfig(demo_seeds=())
    with pytest.raises(ValueError, match="go_time"):
        walker_emergency.EmergencyConfig(go_time=8.1)


def test_phase_sweep_config_is_validated():
    from wmm_assist.core.errors import ParameterError

    with pytest.raises(ParameterError, match="phase_sweep"):
        walker_dmp.DmpConfig(phase_sweep=(0.5, 1.2))
    assert walker_dmp.DmpConfig().quick().phase_sweep == ()


def test_dmp_reports_paper_clock_as_no_sync(dmp):
    result, _ = dmp
    m = result.metrics
    for key in ("force_reduction", "power_peak_reduction", "work_reduction", "distance_ratio"):
        assert math.isfinite(m[f"{key}_no_sync"])
    assert abs(m["distance_ratio_no_sync"] - 1.0) <= 0.05
    assert "personalise_dmp_no_sync" in result.series
    assert any("no phase synchronisation" in n for n in result.notes)
