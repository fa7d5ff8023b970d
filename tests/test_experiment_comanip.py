"""A short co-manipulation run (1 kg, 2 demonstrations): the goals' directions, files, keys."""

from __future__ import annotations

import json
import math

import pytest

from wmm_assist.experiments.comanip import HEADLINES, ComanipConfig, run


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("comanip")
    return run(ComanipConfig(), out, quick=True), out


def test_quick_run_reaches_targets(result):
    res, _ = result
    m = res.metrics["1kg"]
    assert m["target_error_max_rel"] <= 0.07
    for k in ("lift_reached_m", "lower_reached_m"):
        assert m[k] == pytest.approx(0.16, rel=0.07)
    assert m["carry_reached_x_m"] == pytest.approx(0.9, rel=0.07)
    assert m["carry_reached_y_m"] == pytest.approx(-1.35, rel=0.07)
    assert m["force_mae_rel"] < 0.15
    assert math.isfinite(m["velocity_mae_mps"]) and m["velocity_mae_rel"] < 0.3
    assert m["fault"] == ""


def test_outputs_and_metric_keys(result):
    res, out = result
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("lift_reached_m", "carry_reached_x_m", "carry_reached_y_m", "lower_reached_m",
                "target_error_max_rel", "force_mae_N", "force_mae_rel", "velocity_mae_mps",
                "velocity_mae_rel"):  # fmt: skip
        assert key in metrics["1kg"]
    run_doc = json.loads((out / "run.json").read_text())
    assert run_doc["experiment"] == "comanip" and run_doc["config"]["quick"] is True
    assert len(res.figures) == 6 and all(p.exists() and p.stat().st_size > 0 for p in res.figures)
    assert (out / "comanip_model_1kg.npz").exists()
    for h in HEADLINES:
        mass, key = h.key.split(".")
        if mass == "1kg":
            assert key in metrics["1kg"]


def test_config_validation():
    from wmm_assist.errors import ParameterError

    with pytest.raises(ParameterError, match="weight_shares"):
        ComanipConfig(masses=(1.0, 3.0), weight_shares=(0.5,))
    with pytest.raises(ParameterError, match="start"):
        ComanipConfig(start="best")
