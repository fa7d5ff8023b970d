"""Sensor fault models selected in the study configs: the fault reaches the results rows and
stops the robot; bad fault configs name the key; the default adds nothing (docs/study.md)."""

from __future__ import annotations

import math

import pyarrow.parquet as pq
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.safety.supervisor import FAULT_CODES
from wmm_assist.study import comanip as study_comanip
from wmm_assist.study import run_study
from wmm_assist.study import walker as study_walker
from wmm_assist.study.sensor_faults import FaultPlan, raised

SHORT_WALKER = {
    "n_demos": 2, "demo_duration": 12.0, "walk_duration": 10.0, "settle_time": 1.0,
    "change_time": 3.0, "change_gaits": 2, "pause_time": 3.0, "pause_length": 2.0,
    "resume_window": 3.0, "turn_time": 2.0, "turn_duration": 2.0, "turn_tail": 2.0,
    "stumble_time": 3.0, "recover_after": 1.0, "release_after": 2.0, "release_tail": 1.0,
}  # fmt: skip


def _rows(out):
    return pq.read_table(out / "results.parquet").to_pylist()


def test_bad_fault_configs_name_the_key():
    with pytest.raises(ParameterError, match=r"sensor_faults\[0\]\.kind"):
        study_walker.build({"sensor_faults": [{"kind": "gremlin"}]})
    with pytest.raises(ParameterError, match=r"sensor_faults\[0\]\.when"):
        study_comanip.build({"sensor_faults": [{"kind": "freeze", "when": 3.0}]})
    with pytest.raises(ParameterError, match="sensor_faults"):
        study_walker.build({"sensor_faults": {"kind": "freeze"}})
    with pytest.raises(ParameterError, match="sensor_fault_scenarios"):
        study_walker.build({"sensor_faults": [{"kind": "freeze"}], "sensor_fault_scenarios": ["x"]})
    with pytest.raises(ParameterError, match="cocarrier_release_time"):
        study_comanip.build({"cocarrier_release_time": -1.0})


def test_fault_codes_from_events_and_default_plan_adds_nothing():
    ev = [(0.0, "comanip:lift", ""), (2.5, "safety:stale", "staleness: 60 ms"),
          (2.5, "comanip:stop", "stale"), (1.0, "safety:torque_range", "flag"),
          (3.0, "safety:reset", "")]  # fmt: skip
    assert raised(ev) == (["stale"], 2.5)
    assert raised([(1.0, "comanip:stop", "non_finite_wrench")]) == (["non_finite_wrench"], 1.0)
    codes, t = raised([])
    assert codes == [] and math.isnan(t)
    plan = FaultPlan.from_config({}, study_walker.SCENARIOS, ("learn",))
    assert not plan.applies(*study_walker.SCENARIOS)
    assert plan.columns(None, "dmp_walk") == {}


@pytest.mark.slow
def test_walker_study_with_a_frozen_sensor_stops_the_robot(tmp_path):
    cfg = {**SHORT_WALKER, "sensor_faults": [{"kind": "freeze", "start": 4.0}],
           "sensor_fault_scenarios": ["dmp_walk"]}  # fmt: skip
    run_study("walker", 1, seed=1000, out_dir=tmp_path / "s", progress=False, config=cfg,
              report=False)  # fmt: skip
    rows = {r["scenario"]: r for r in _rows(tmp_path / "s")}
    dmp = rows["dmp_walk"]
    assert dmp["status"] == "ok", dmp.get("error")
    assert dmp["sensor_faults_configured"] == 1.0
    assert dmp["fault_frozen"] == 1.0 and dmp["faults_raised"] >= 1.0
    assert dmp["first_fault_code"] == FAULT_CODES["frozen"]
    assert 4.0 < dmp["first_fault_time_s"] <= 4.0 + 0.2  # 50 ms window, sensor rate, a tick
    # the robot stopped at the fault and stayed stopped: at least the time after it
    after = (SHORT_WALKER["walk_duration"] - 4.2) / (SHORT_WALKER["walk_duration"] - 1.0)
    assert dmp["stopped_fraction"] >= after
    assert math.isnan(rows["vac_walk"]["faults_raised"])  # not a faulted scenario


@pytest.mark.slow
def test_comanip_study_with_a_sensor_dropout_stops_the_reproduction(tmp_path):
    cfg = {"n_demos": 2, "sensor_faults": [{"kind": "dropout", "start": 5.0}]}
    run_study("comanip", 1, seed=1000, out_dir=tmp_path / "c", progress=False, config=cfg,
              report=False)  # fmt: skip
    rows = {r["scenario"]: r for r in _rows(tmp_path / "c")}
    rep = rows["reproduction"]
    assert rep["status"] == "ok", rep.get("error")
    assert rep["first_fault_code"] == FAULT_CODES["stale"] and rep["fault_stale"] == 1.0
    assert 5.0 < rep["first_fault_time_s"] <= 5.0 + 0.15  # 50 ms staleness + sample period
    assert rep["faulted"] == 1.0
    assert rows["lift"]["first_fault_code"] == FAULT_CODES["stale"]
    assert math.isnan(rows["demonstrations"]["faults_raised"])
