"""Issue 15's honest effort metrics of the walker experiments on synthetic recordings whose
answers are known by hand (equal distance and equal time, the paper's readings beside them)."""

from __future__ import annotations

import numpy as np
import pytest

from wmm_assist.experiments.walker_dmp.metrics import effort_metrics, honest_effort

DT = 0.01


def rec(duration, speed, force):
    """A walk at constant ``speed`` (m/s) with the push ``force(t)`` (N)."""
    t = np.arange(0.0, duration + 1e-9, DT)
    r = {"t": t, "base_x": speed * t, "base_vx": np.full(t.size, speed),
         "ctrl_fx_base": np.array([force(x) for x in t])}  # fmt: skip
    for i in range(1, 8):
        r[f"cmd_joint_{i}"] = np.zeros(t.size)
    return r


VAC = rec(10.0, 0.2, lambda t: 20.0)
# the assisted walk: 8 s at 0.25 m/s, a light 5 N push, held back at -4 N for one second
DMP = rec(8.0, 0.25, lambda t: -4.0 if 2.0 <= t < 3.0 else 5.0)


def test_known_answers_at_equal_distance():
    m = effort_metrics(VAC, DMP)
    assert m["force_reduction"] == pytest.approx(1.0 - (7 * 5.0 + 1 * 4.0) / 8.0 / 20.0, abs=2e-3)
    assert m["power_peak_reduction"] == pytest.approx(1.0 - 1.25 / 4.0, abs=1e-12)
    assert m["work_reduction"] == pytest.approx(1.0 - 1.25 * 7.0 / 40.0, abs=3e-3)
    assert m["pull_work_fraction"] == pytest.approx(1.0 * 1.0 / 40.0, abs=1e-3)
    assert m["pull_min_N"] == -4.0
    assert m["vac_distance_m"] == pytest.approx(2.0)
    assert m["dmp_distance_m"] == pytest.approx(2.0)
    assert m["vac_duration_s"] == pytest.approx(10.0)
    assert m["dmp_duration_s"] == pytest.approx(8.0)
    assert m["duration_ratio"] == pytest.approx(0.8)
    # the paper's readings: peak of the signed power, signed work
    assert m["power_peak_reduction_paper"] == pytest.approx(1.0 - 1.25 / 4.0)
    assert m["work_reduction_paper"] == pytest.approx(1.0 - (1.25 * 7 - 1.0) / 40.0, abs=3e-3)


def test_known_answers_at_equal_time():
    m = effort_metrics(VAC, DMP)
    assert m["equal_time_s"] == pytest.approx(8.0)
    assert m["vac_distance_equal_time_m"] == pytest.approx(1.6)
    assert m["dmp_distance_equal_time_m"] == pytest.approx(2.0)
    assert m["distance_ratio_equal_time"] == pytest.approx(1.25)
    assert m["work_reduction_equal_time"] == pytest.approx(1.0 - 8.75 / 32.0, abs=3e-3)
    assert m["pull_work_fraction_equal_time"] == pytest.approx(1.0 / 32.0, abs=1e-3)


def test_a_walker_that_pulls_is_not_rewarded():
    """Being pulled (negative power) is effort: the signed reading calls a pulling walker a
    saving, the honest one does not."""
    pull = rec(10.0, 0.2, lambda t: -20.0 if int(t) % 2 else 20.0)
    m = honest_effort(VAC, pull)
    assert m["force_reduction"] == pytest.approx(0.0, abs=1e-9)
    assert m["power_peak_reduction"] == pytest.approx(0.0, abs=1e-9)
    assert m["pull_work_fraction"] == pytest.approx(0.5, abs=0.01)
    paper = effort_metrics(VAC, pull)["work_reduction_paper"]
    assert paper == pytest.approx(1.0, abs=0.02)  # the signed work: "all of it saved"


def test_coupling_experiment_reports_the_effort_of_each_run():
    from wmm_assist.experiments.walker_coupling.metrics import coupling_metrics

    m = coupling_metrics({"proposed": VAC, "conventional": DMP}, (1.0, 2.0), (5.0, 6.0))
    assert m["proposed_force_mean_abs_N"] == pytest.approx(20.0)
    assert m["proposed_power_peak_abs_W"] == pytest.approx(4.0)
    assert m["proposed_work_positive_J"] == pytest.approx(40.0)
    assert m["conventional_pull_min_N"] == -4.0
    assert m["conventional_work_pull_J"] == pytest.approx(1.0, abs=0.01)
    assert m["conventional_distance_m"] == pytest.approx(2.0)
    assert m["conventional_duration_s"] == pytest.approx(8.0)
