"""A short co-manipulation run (1 kg, 2 demonstrations): the goals' directions, files, keys."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from wmm_assist.experiments.comanip import (
    HEADLINES,
    ComanipConfig,
    reproduction_metrics,
    run,
    target_errors,
)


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
    from wmm_assist.core.errors import ParameterError

    with pytest.raises(ParameterError, match="weight_shares"):
        ComanipConfig(masses=(1.0, 3.0), weight_shares=(0.5,))
    with pytest.raises(ParameterError, match="start"):
        ComanipConfig(start="best")


def _min_jerk(n: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def test_force_mae_compares_at_the_displacement_from_the_step_start():
    """Synthetic known answer: f_est equals the demonstrated force at the same displacement
    from the step's start, with a wait before the motion onset and a different pace, so the
    position-aligned MAE is ~0. Re-zeroing at the onset (4.8 mm) would cost several N here,
    because the force changes steeply at the start of the step."""
    from wmm_assist.io.recording import Recording
    from wmm_assist.skills.comanip import StepSplit

    def f_lift(z):  # N, steep at the start (like the demonstrator's force)
        return 20.0 + 30.0 * (1.0 - np.exp(-z / 0.01))

    def f_lower(z):  # by |dz|
        return 15.0 - 50.0 * (1.0 - np.exp(-z / 0.008))

    cfg = ComanipConfig()
    h, goal = 0.16, np.array([0.9, -1.35])
    # demonstration: lift 2 s, carry 8 s, lower 2 s at 100 Hz
    up, side, down = h * _min_jerk(200), _min_jerk(800), h * (1.0 - _min_jerk(200))
    z = np.concatenate([up, np.full(800, h), down])
    xy = np.concatenate([np.zeros((200, 2)), side[:, None] * goal, np.tile(goal, (200, 1))])
    t = np.arange(z.size) * 0.01
    fz = np.concatenate([f_lift(up), np.full(800, f_lift(h)), f_lower(h - down)])
    demo = Recording({"t": t, "tool_x": xy[:, 0], "tool_y": xy[:, 1], "tool_z": z,
                      "tool_vx": np.gradient(xy[:, 0], t), "tool_vy": np.gradient(xy[:, 1], t),
                      "demonstrator_fz": fz})  # fmt: skip
    split = StepSplit((0, 200), (200, 1000), (1000, 1200), {})
    # reproduction: each of lift and lower waits 0.5 s, then moves over 3 s
    rz_up = np.concatenate([np.zeros(50), h * _min_jerk(300)])
    rz_down = np.concatenate([np.full(50, h), h * (1.0 - _min_jerk(300))])
    rz = np.concatenate([rz_up, np.full(800, h), rz_down])
    rxy = np.concatenate([np.zeros((350, 2)), side[:, None] * goal, np.tile(goal, (350, 1))])
    rt = np.arange(rz.size) * 0.01
    mode = np.concatenate([np.full(350, 1.0), np.full(800, 2.0), np.full(350, 3.0)])
    f_est = np.concatenate([f_lift(rz_up), np.zeros(800), f_lower(h - rz_down)])
    vx, vy = np.gradient(rxy[:, 0], rt), np.gradient(rxy[:, 1], rt)
    rep = Recording({"t": rt, "tool_x": rxy[:, 0], "tool_y": rxy[:, 1], "tool_z": rz,
                     "tool_vx": vx, "tool_vy": vy, "ctrl_vx_cmd": vx, "ctrl_vy_cmd": vy,
                     "ctrl_mode": mode, "ctrl_f_est": f_est})  # fmt: skip
    ctl = SimpleNamespace(reached_={"lift": h, "carry": tuple(goal), "lower": h}, fault="")
    m = reproduction_metrics(cfg, [demo], [split], rep, ctl)
    for step in ("lift", "lower"):
        assert m["force_mae_by_step_N"][step] < 0.1
    assert m["max_support_force_N"]["lift"] == pytest.approx(f_lift(h), rel=1e-3)
    assert m["force_mae_rel"] < 0.005
    assert m["velocity_mae_rel"] < 0.01


def test_lower_error_is_measured_to_the_table_when_it_is_nearer():
    targets = (0.16, 0.9, -1.35, 0.16)
    rec = {"lift": 0.15, "carry": (0.9, -1.35), "lower": 0.146, "lower_to_table": 0.145}
    reached, rel, m = target_errors(targets, rec)
    assert reached[3] == 0.146 and m["lower_destination_m"] == 0.145
    assert rel[3] == pytest.approx(0.001 / 0.16)
    assert m["target_error_printed_rel"]["lower"] == pytest.approx(0.014 / 0.16)
    assert m["target_error_max_rel"] == pytest.approx(0.01 / 0.16)  # the lift's
    # no table, or a table farther than the target: the printed target
    for extra in ({}, {"lower_to_table": 0.5}):
        _, rel, m = target_errors(targets, {**rec, **{"lower_to_table": math.inf}, **extra})
        assert rel[3] == pytest.approx(0.014 / 0.16) and m["lower_destination_m"] == 0.16
    _, rel, m = target_errors(targets, {})
    assert m["target_error_max_rel"] == math.inf and np.all(np.isnan(rel))
