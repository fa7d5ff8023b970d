"""Fig 6 metrics (experiments/walker_coupling/metrics.py) on synthetic walks of known speed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_assist.experiments.walker_coupling import CouplingConfig
from wmm_assist.experiments.walker_coupling.metrics import coupling_metrics, speed_change


def walk(v_before, v_after, t_lean=9.8, t_end=20.0, arm=0.0):
    """Base at ``v_before`` m/s until ``t_lean``, then ``v_after`` (exact positions)."""
    t = np.arange(0.0, t_end + 0.005, 0.01)
    x = np.where(t < t_lean, v_before * t, v_before * t_lean + v_after * (t - t_lean))
    cols = {"t": t, "base_x": x}
    for i in range(1, 8):
        cols[f"cmd_joint_{i}"] = np.zeros_like(t)
    cols["cmd_joint_3"][5] = arm
    return cols


def test_speed_change_of_a_known_slow_down():
    before, after = CouplingConfig().windows()
    assert before == (3.0, 9.8) and after == (12.3, 20.0)
    m = speed_change(walk(0.18, 0.135), before, after)
    assert m["speed_before_mps"] == pytest.approx(0.18)
    assert m["speed_after_mps"] == pytest.approx(0.135)
    assert m["speed_change"] == pytest.approx(-0.25)


def test_coupling_metrics_keys_per_controller_and_arm_rate():
    before, after = (3.0, 9.8), (12.3, 20.0)
    m = coupling_metrics(
        {"proposed": walk(0.2, 0.1, arm=-0.05), "conventional": walk(0.2, 0.2)}, before, after
    )
    assert m["proposed_speed_change"] == pytest.approx(-0.5)
    assert m["conventional_speed_change"] == pytest.approx(0.0, abs=1e-12)
    assert m["conventional_speed_before_mps"] == pytest.approx(0.2)
    assert m["arm_rate_max_radps"] == pytest.approx(0.05)


def test_windows_outside_the_run_and_standing_still_give_nan():
    m = speed_change(walk(0.2, 0.1, t_end=11.0), (3.0, 9.8), (12.3, 20.0))
    assert m["speed_before_mps"] == pytest.approx(0.2)
    assert math.isnan(m["speed_after_mps"]) and math.isnan(m["speed_change"])
    m = speed_change(walk(0.0, 0.1), (3.0, 9.8), (12.3, 20.0))
    assert m["speed_before_mps"] == 0.0 and math.isnan(m["speed_change"])
