"""Sec. 7.3 capability metrics (experiments/capability/metrics.py) on synthetic holds: known
torque steps, a saturation at a known time, a known sag, a run stopped early."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError, RecordingError
from wmm_assist.experiments.capability import CapabilityConfig
from wmm_assist.experiments.capability.metrics import analyse_hold, capability_metrics
from wmm_assist.robot.capability import PAPER_W_TAU

LIMITS = np.array([40.0, 40.0, 40.0, 40.0, 16.0, 16.0, 16.0])
CFG = CapabilityConfig(payload_ramp=0.0)  # windows (1 kg, 3-13 s), (3 kg, 18-28 s); end 31 s


def hold(t_end=31.0, sat_at=20.0):
    """tau_1 = 10 + 5 m Nm and tool z sagging by 5 mm per kg while a payload m hangs; joint 5
    reaches its 16 Nm limit at ``sat_at`` s (3 kg window)."""
    t = np.round(np.arange(0.0, t_end + 1e-9, 0.01), 10)
    mass = np.zeros_like(t)
    for m, on, off in CFG.payload_windows():
        mass[(t >= on) & (t < off)] = m
    cols = {"t": t}
    for i in range(1, 8):
        cols[f"tau_{i}"] = np.zeros_like(t)
    cols["tau_1"] = 10.0 + 5.0 * mass
    cols["tau_5"] = np.where(t >= sat_at, -16.0, 0.0) * (mass > 2)
    cols["tool_x"], cols["tool_y"] = np.full_like(t, 0.6), np.zeros_like(t)
    cols["tool_z"] = 0.8 - 0.005 * mass
    return cols


def test_analyse_hold_known_torques_sag_and_saturation():
    out = analyse_hold(hold(), CFG, LIMITS, PAPER_W_TAU)
    assert out["stopped_at_s"] is None
    one, three = out["per_mass"]["1kg"], out["per_mass"]["3kg"]
    assert one["max_torque_Nm"] == pytest.approx(15.0) and one["max_torque_joint"] == 1
    assert one["sag_m"] == pytest.approx(0.005)
    assert one["saturated"] is False and one["held"] is True
    w = np.asarray(PAPER_W_TAU, dtype=float)
    # steady increment [5, 0, ...]: sqrt(w1 25 / sum w)
    assert one["weighted_torque_sim_Nm"] == pytest.approx(math.sqrt(w[0] * 25.0 / w.sum()))
    assert three["max_torque_Nm"] == pytest.approx(25.0)
    assert three["sag_m"] == pytest.approx(0.015)
    assert three["saturated"] is True and three["held"] is False
    assert three["saturation_events"] == [{"joint": 5, "t_s": pytest.approx(20.0)}]


def test_a_run_stopped_early_is_not_held_and_unreached_windows_are_marked():
    out = analyse_hold(hold(t_end=20.5, sat_at=99.0), CFG, LIMITS, PAPER_W_TAU)
    assert out["stopped_at_s"] == pytest.approx(20.5)
    three = out["per_mass"]["3kg"]
    assert three["reached"] and three["saturated"] is False and three["held"] is False
    assert "weighted_torque_sim_Nm" not in three  # the window did not complete
    out = analyse_hold(hold(t_end=15.0), CFG, LIMITS, PAPER_W_TAU)
    assert out["per_mass"]["3kg"] == {"reached": False}
    with pytest.raises(RecordingError, match="no rows"):
        analyse_hold({k: v[:0] for k, v in hold().items()}, CFG, LIMITS, PAPER_W_TAU)


def test_capability_metrics_reduction_and_displacement():
    analyses = {label: analyse_hold(hold(), CFG, LIMITS, PAPER_W_TAU)
                for label in ("initial", "final")}  # fmt: skip
    terms0 = SimpleNamespace(sigma=1.0, sigma1=2.0, sigma2=3.0)
    terms1 = SimpleNamespace(sigma=1.5, sigma1=2.5, sigma2=3.5)
    opt = SimpleNamespace(converged=True, t=np.array([0.0, 12.5]),
                          pos_drift=np.array([0.0, 1e-4]), rot_drift=np.array([0.0, 2e-4]))  # fmt: skip
    q0 = np.zeros(10)
    q1 = np.array([0.3, -0.4, 0.1] + [0.0] * 7)
    m = capability_metrics(1.0, 1.2, 0.9, terms0, terms1, analyses, opt, q0, q1)
    assert m["weighted_torque_reduction"] == pytest.approx(0.25)
    assert m["weighted_torque_1kg_initial_Nm"] == 1.2
    assert m["base_displacement_m"] == pytest.approx(0.5)
    assert m["base_dyaw_rad"] == pytest.approx(0.1)
    assert m["opt_time_s"] == 12.5 and m["tool_drift_max_m"] == 1e-4
    assert m["saturated_3kg_initial"] is True and m["held_1kg_final"] is True
    assert m["max_torque_3kg_final_Nm"] == pytest.approx(25.0)
    assert m["saturation_events"]["initial"][0]["payload_kg"] == 3.0
    assert m["sigma_final"] == 1.5
    with pytest.raises(ParameterError, match="weighted_initial"):
        capability_metrics(1.0, 0.0, 0.9, terms0, terms1, analyses, opt, q0, q1)
