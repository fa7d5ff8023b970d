"""The walker experiments (Figs 6-11), quick versions: directions, metric keys, outputs."""

import json
import math

import numpy as np
import pytest

from wmm_assist.experiments import walker_coupling, walker_dmp, walker_emergency
from wmm_assist.experiments.base import Headline
from wmm_assist.io.config import from_mapping, to_mapping
from wmm_assist.learning.gait_model import GaitModel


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
