"""The ``capability`` experiment (Sec. 7.3, Figs 12-13), quick run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.experiments import registry
from wmm_assist.experiments.capability import (
    HEADLINES,
    CapabilityConfig,
    ZeroRateHold,
    chain_points,
    run,
)
from wmm_assist.io.recording import Recording
from wmm_assist.robot import WmmModel
from wmm_assist.robot.presets import COMANIP_ARM_Q, q_full

KEYS = [
    "weighted_torque_1kg_initial_Nm",
    "weighted_torque_1kg_final_Nm",
    "weighted_torque_reduction",
    "max_torque_1kg_initial_Nm",
    "max_torque_3kg_initial_Nm",
    "max_torque_3kg_final_Nm",
    "saturated_3kg_initial",
    "saturated_3kg_final",
    "held_3kg_final",
    "sigma_initial",
    "sigma_final",
    "tool_drift_max_m",
    "base_displacement_m",
]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("capability")
    calls = []
    result = run(CapabilityConfig(), out, quick=True, progress=lambda f, m: calls.append((f, m)))
    return result, out, calls


def test_goal_directions(quick_run):
    m = quick_run[0].metrics
    assert m["weighted_torque_reduction"] > 0
    assert m["weighted_torque_1kg_final_Nm"] < m["weighted_torque_1kg_initial_Nm"]
    assert m["saturated_3kg_initial"] is True
    assert m["saturated_3kg_final"] is False
    assert m["held_3kg_final"] is True
    assert m["held_1kg_initial"] is True  # 1 kg is fine in both, as in the paper
    assert m["max_torque_3kg_final_Nm"] < 40.0
    assert m["max_torque_3kg_initial_Nm"] == pytest.approx(40.0, abs=1e-6)  # clamped at the limit
    assert m["sigma_final"] > m["sigma_initial"]
    assert m["tool_drift_max_m"] <= 1e-3
    ev = m["saturation_events"]
    assert ev["final"] == []
    assert {(e["joint"], e["payload_kg"]) for e in ev["initial"]} == {(2, 3.0)}  # as the paper


def test_metrics_file_has_the_keys(quick_run):
    result, out, _ = quick_run
    data = json.loads((out / "metrics.json").read_text())
    for k in KEYS:
        assert k in data, k
    for h in HEADLINES:
        assert h.key in data, h.key
        v = data[h.key]
        assert isinstance(v, bool) or math.isfinite(v)
    run_doc = json.loads((out / "run.json").read_text())
    assert run_doc["experiment"] == "capability"
    for name in ("optimisation", "configurations", "hold_initial", "hold_final"):
        assert (out / f"{name}.parquet").exists()
        assert name in result.series


def test_figures_written(quick_run):
    result, out, _ = quick_run
    assert len(result.figures) == 3
    for p in result.figures:
        assert p.exists() and p.stat().st_size > 10_000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_series_consistency(quick_run):
    result, out, _ = quick_run
    hist = Recording.load(out / "optimisation.parquet")
    m = result.metrics
    assert hist["sigma"][0] == pytest.approx(m["sigma_initial"], rel=1e-12)
    assert hist["sigma"][-1] == pytest.approx(m["sigma_final"], rel=1e-12)
    assert hist["weighted_torque"][-1] == pytest.approx(m["weighted_torque_1kg_final_Nm"], rel=1e-9)
    hold = result.series["hold_final"]
    assert hold["payload_kg"].max() == pytest.approx(3.0)
    # the simulator's torque increment agrees with the static model at 1 kg
    assert m["weighted_torque_1kg_final_sim_Nm"] == pytest.approx(
        m["weighted_torque_1kg_final_Nm"], rel=0.02
    )
    # the initial hold stopped (3 kg sags the arm), as the paper's task did
    assert m["hold_stopped_initial_s"] is not None
    assert m["hold_stopped_final_s"] is None


def test_progress_reports(quick_run):
    calls = quick_run[2]
    fr = [f for f, _ in calls]
    assert fr[0] == 0.0 and fr[-1] == 1.0
    assert all(b >= a for a, b in zip(fr, fr[1:], strict=False))


def test_registry_finds_the_experiment():
    exp = registry.get("capability")
    assert exp.config_class is CapabilityConfig
    assert len(exp.headlines) == len(HEADLINES)


def test_headline_checks():
    by_key = {h.key: h for h in HEADLINES}
    assert by_key["weighted_torque_reduction"].met(0.3) is True
    assert by_key["weighted_torque_reduction"].met(0.2) is False
    assert by_key["saturated_3kg_initial"].met(True) is True
    assert by_key["held_3kg_final"].met(False) is False
    assert by_key["max_torque_1kg_initial_Nm"].met(30.0) is None


@pytest.mark.parametrize(
    "kw",
    [
        {"payload_masses": ()},
        {"payload_masses": (1.0, -3.0)},
        {"k_n": -1.0},
        {"w1": 0.5, "w2": 0.4},
        {"control_hz": 1.0},
        {"held_sag": 0.2, "stop_sag": 0.1},
        {"payload_ramp": 20.0},
        {"arm_q0": (0.0,) * 6},
        {"wheel_weight": 0.0},
        {"wheel_weight": float("nan")},
    ],
)
def test_config_validation(kw):
    with pytest.raises(ParameterError):
        CapabilityConfig(**kw)


def test_wheel_weight_readings_of_w():
    literal = CapabilityConfig().nullspace_params().W
    assert literal == (1.0,) * 11
    r = WmmModel().spec.base.wheel_radius
    rim = CapabilityConfig(wheel_weight=None).nullspace_params().W
    assert rim[:4] == pytest.approx((1.0 / r**2,) * 4) and rim[4:] == (1.0,) * 7


def test_payload_windows_and_quick():
    c = CapabilityConfig()
    w = c.payload_windows()
    assert [m for m, _, _ in w] == [1.0, 3.0]
    assert w[0][1] == c.settle and w[1][1] == pytest.approx(c.settle + c.hold + c.gap)
    assert c.hold_duration() > w[-1][2]
    q = c.quick()
    # same gradient flow: gain x duration unchanged
    assert q.k_n * q.opt_duration == pytest.approx(c.k_n * c.opt_duration)


def test_chain_points_end_at_the_tool():
    model = WmmModel(None, "attachment")
    q = q_full(COMANIP_ARM_Q)
    pts = chain_points(model, q)
    assert pts.shape == (13, 3)
    np.testing.assert_allclose(pts[-2], model.fk(q)[0], atol=1e-12)
    np.testing.assert_allclose(pts[0], [0.0, 0.0, 0.0], atol=1e-12)


def test_zero_rate_hold_sends_zero():
    cmd = ZeroRateHold().step(0.01, None)
    assert np.all(cmd.wheel_rates == 0) and np.all(cmd.arm_rates == 0)
