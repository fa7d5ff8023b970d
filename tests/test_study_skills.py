"""The walker and comanip studies: their config checks, goal tables and prior hookup (fast),
and one real person each through the engine (slow)."""

from __future__ import annotations

import math

import pyarrow.parquet as pq
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.study import get_study, run_study
from wmm_assist.study.goals import COMANIP_GOALS, WALKER_GOALS

ISSUE15_KEYS = {
    "force_reduction", "power_peak_reduction", "work_reduction", "pull_work_fraction",
    "pull_min_N", "loop_phase_margin_deg", "speed_tracking_error", "reaction_time_s",
    "reaction_from_onset_s", "drift_after_release_m", "false_stops_per_gait",
    "gait_period_rel_error", "resume_speed_overshoot_rel",
}  # fmt: skip
ISSUE16_KEYS = {
    "target_error_max_rel", "force_mae_rel", "velocity_mae_rel", "step_boundary_error_s",
    "reached_by_skill",
}  # fmt: skip


def test_goal_tables_cover_the_issues():
    assert {g.metric for g in WALKER_GOALS} == ISSUE15_KEYS
    assert {g.metric for g in COMANIP_GOALS} == ISSUE16_KEYS


@pytest.mark.parametrize("kind", ["walker", "comanip"])
def test_unknown_config_key_is_refused(kind):
    with pytest.raises(ParameterError, match="config"):
        get_study(kind, {"no_such_key": 1})


def test_walker_prior_is_reproducible_and_per_person():
    study = get_study("walker", {})
    a, b = study.sample(0, 7), study.sample(0, 7)
    assert a == pytest.approx(b, nan_ok=True)
    assert study.sample(0, 8)["mean_speed"] != a["mean_speed"]
    assert study.sample(1, 7)["mean_speed"] != a["mean_speed"]


QUICK_WALKER = {
    "n_demos": 2, "demo_duration": 12.0, "walk_duration": 10.0, "settle_time": 3.0,
    "change_time": 3.0, "change_gaits": 5, "pause_time": 3.0, "pause_length": 2.0,
    "resume_window": 3.0, "turn_time": 2.0, "turn_duration": 3.0, "turn_tail": 2.0,
    "stumble_time": 3.0, "recover_after": 1.5, "release_after": 3.0, "release_tail": 2.0,
}  # fmt: skip


@pytest.mark.slow
def test_walker_study_one_person(tmp_path):
    s = run_study("walker", 1, 0, tmp_path, workers=0, progress=False, config=QUICK_WALKER,
                  n_worst=1)  # fmt: skip
    rows = pq.read_table(tmp_path / "results.parquet").to_pylist()
    assert [r["scenario"] for r in rows] == list(get_study("walker", QUICK_WALKER).scenarios)
    ok = {r["scenario"]: r for r in rows if r["status"] == "ok"}
    assert "vac_walk" in ok  # the VAC walk needs no learned gait
    for r in rows:
        assert r["status"] == "ok" or r["error"]
    if "learn" in ok:  # learned L, walked W, true T: |L - T| <= |L - W| + |W - T|
        e_lt, e_lw, e_wt = (ok["learn"][k] for k in (
            "gait_period_rel_error", "gait_period_walks_rel_error", "walked_period_rel_error"))  # fmt: skip
        assert e_lt <= e_lw * (1.0 + e_wt) + e_wt + 1e-12
        assert e_wt <= e_lt + e_lw * (1.0 + e_wt) + 1e-12
    if "dmp_walk" in ok:
        assert math.isfinite(ok["dmp_walk"]["force_reduction"])
        assert ok["dmp_walk"]["pull_min_N"] <= ok["dmp_walk"]["force_mean_abs_N"]
    assert s["n_people"] == 1
    assert (tmp_path / "report.html").stat().st_size > 10_000


@pytest.mark.slow
def test_comanip_study_one_person(tmp_path):
    s = run_study("comanip", 1, 0, tmp_path, workers=0, progress=False, config={"n_demos": 2},
                  report=False)  # fmt: skip
    rows = pq.read_table(tmp_path / "results.parquet").to_pylist()
    assert [r["scenario"] for r in rows] == list(get_study("comanip", {}).scenarios)
    rep = rows[-1]
    assert rep["status"] == "ok", rep["error"]
    assert 0.0 <= rep["reached_by_skill"] <= 1.0
    assert rep["target_error_max_rel"] >= 0.0
    assert 1.0 <= rep["object_mass"] <= 5.0
    assert s["step_boundary_error_s"]["n"] == 1
