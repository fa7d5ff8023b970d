"""Co-manipulation metrics (experiments/comanip/metrics.py) with known answers: a velocity MAE
of a known offset, a force MAE of a known offset, resampled forces, carry profiles, split
timing errors; steps that never happen."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wmm_assist.experiments.comanip.metrics import (
    carry_profiles,
    force_mae_rel,
    reached_by_skill,
    reproduction_metrics,
    skill_metrics,
    split_errors,
    step_boundary_error_s,
    step_forces,
    target_error_max_rel,
    target_errors,
    velocity_mae_rel,
)
from wmm_assist.io.recording import Recording
from wmm_assist.skills.comanip import StepSplit

H, GOAL = 0.16, np.array([0.9, -1.35])
CFG = SimpleNamespace(targets=(H, GOAL[0], GOAL[1], H))
SPLIT = StepSplit((0, 200), (200, 1000), (1000, 1200), {})


def _mj(n):
    s = np.linspace(0.0, 1.0, n)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def demo():
    """Lift 2 s, carry 8 s (constant velocity), lower 2 s at 100 Hz; demonstrator force
    20 + 100 dz (lift), and 15 - 50 |dz| (lower)."""
    up, side, down = H * _mj(200), np.linspace(0.0, 1.0, 800), H * (1.0 - _mj(200))
    z = np.concatenate([up, np.full(800, H), down])
    xy = np.concatenate([np.zeros((200, 2)), side[:, None] * GOAL, np.tile(GOAL, (200, 1))])
    t = np.arange(z.size) * 0.01
    fz = np.concatenate([20.0 + 100.0 * up, np.full(800, 20.0 + 100.0 * H),
                         15.0 - 50.0 * (H - down)])  # fmt: skip
    return Recording({"t": t, "tool_x": xy[:, 0], "tool_y": xy[:, 1], "tool_z": z,
                      "tool_vx": np.gradient(xy[:, 0], t), "tool_vy": np.gradient(xy[:, 1], t),
                      "demonstrator_fz": fz})  # fmt: skip


def reproduction(v_offset=0.0, f_offset=0.0, modes=(1.0, 2.0, 3.0)):
    """The demonstration's motion replayed with the controller's columns; the measured
    velocity is off by ``v_offset`` m/s in x, f_est by ``f_offset`` N."""
    d = demo()
    mode = np.concatenate([np.full(200, modes[0]), np.full(800, modes[1]), np.full(200, modes[2])])
    up, down = d["tool_z"][:200], d["tool_z"][1000:]
    f_est = np.concatenate([20.0 + 100.0 * up, np.zeros(800), 15.0 - 50.0 * (H - down)])
    return Recording({**{k: d[k] for k in ("t", "tool_x", "tool_y", "tool_z", "tool_vy")},
                      "tool_vx": d["tool_vx"] + v_offset, "ctrl_vx_cmd": d["tool_vx"],
                      "ctrl_vy_cmd": d["tool_vy"], "ctrl_mode": mode,
                      "ctrl_f_est": f_est + f_offset})  # fmt: skip


CTL = SimpleNamespace(reached_={"lift": H, "carry": tuple(GOAL), "lower": H}, fault="")


def test_velocity_mae_of_a_known_offset():
    m = reproduction_metrics(CFG, [demo()], [SPLIT], reproduction(v_offset=0.01), CTL)
    vmax = float(np.max(np.abs(demo()["tool_vx"][200:1000])))
    assert m["velocity_mae_by_axis_mps"]["x"] == pytest.approx(0.01, rel=1e-6)
    assert m["velocity_mae_by_axis_mps"]["y"] == pytest.approx(0.0, abs=1e-9)
    assert m["velocity_mae_axis"] == "x"
    assert m["velocity_mae_rel"] == pytest.approx(0.01 / vmax, rel=1e-6)
    assert m["max_commanded_velocity_mps"]["x"] == pytest.approx(vmax)


def test_force_mae_of_a_known_offset_relative_to_the_maximal_support():
    m = reproduction_metrics(CFG, [demo()], [SPLIT], reproduction(f_offset=0.5), CTL)
    for step in ("lift", "lower"):
        assert m["force_mae_by_step_N"][step] == pytest.approx(0.5, abs=1e-3)
    peak = {"lift": 20.0 + 100.0 * H, "lower": 15.0}
    assert m["max_support_force_N"]["lift"] == pytest.approx(peak["lift"], rel=1e-3)
    assert m["max_support_force_N"]["lower"] == pytest.approx(peak["lower"], rel=1e-3)
    # the largest step MAE (N) over the scenario's maximal support force (the lift's peak)
    worst = m["force_mae_step"]
    assert m["force_mae_by_step_N"][worst] == max(m["force_mae_by_step_N"].values())
    assert m["force_mae_rel"] == pytest.approx(0.5 / peak["lift"], rel=1e-2)
    # each step over its own peak (0.5.0's reading): the same 0.5 N is more of the lower's 15 N
    assert m["force_mae_step_rel"] == pytest.approx(0.5 / 15.0, rel=1e-2)
    assert m["target_error_max_rel"] == 0.0 and m["fault"] == ""


def test_a_step_that_never_happens_gives_inf():
    m = reproduction_metrics(CFG, [demo()], [SPLIT], reproduction(modes=(1.0, 2.0, 0.0)), CTL)
    assert m["force_mae_by_step_N"]["lower"] == math.inf
    assert m["force_mae_rel"] == math.inf and m["force_mae_step"] == "lower"
    m = reproduction_metrics(CFG, [demo()], [SPLIT], reproduction(modes=(1.0, 0.0, 3.0)), CTL)
    assert m["velocity_mae_mps"] == math.inf and m["velocity_mae_rel"] == math.inf


def test_step_forces_resample_each_demo_onto_normalised_time():
    f = step_forces([demo(), demo()], [SPLIT, SPLIT], "lift")
    assert f.shape == (2, 101)
    z = H * _mj(200)
    expected = 20.0 + 100.0 * np.interp(np.linspace(0, 1, 101), np.linspace(0, 1, 200), z)
    assert np.allclose(f[0], expected) and np.array_equal(f[0], f[1])


def test_carry_profiles_of_a_constant_velocity_carry():
    n = 400
    t = np.arange(n) * 0.01
    v = np.array([0.1, -0.15])
    xy = t[:, None] * v
    rec = Recording({"tool_x": xy[:, 0], "tool_y": xy[:, 1],
                     "tool_vx": np.full(n, v[0]), "tool_vy": np.full(n, v[1])})  # fmt: skip
    sp = StepSplit((0, 1), (0, n), (n - 1, n), {})
    grid = np.linspace(0.05, 0.95, 11)
    prof = carry_profiles([rec], [sp], xy[-1], grid)
    assert prof.shape == (1, 11, 2)
    assert np.allclose(prof[0], v)


def test_split_errors_are_the_largest_boundary_offsets():
    truth = {"lift": (1.0, 3.0), "carry": (3.5, 10.0), "lower": (10.5, 12.0)}
    plan = SimpleNamespace(step_bounds=lambda s: truth[s])
    sp1 = SimpleNamespace(times={"lift": (1.1, 3.0), "carry": (3.5, 9.7), "lower": (10.5, 12.0)})
    sp2 = SimpleNamespace(times={"lift": (0.95, 3.0), "carry": (3.6, 10.0), "lower": (10.5, 12.4)})
    e = split_errors([sp1, sp2], [plan, plan])
    assert e["lift_s"] == pytest.approx(0.1)
    assert e["carry_s"] == pytest.approx(0.3)
    assert e["lower_s"] == pytest.approx(0.4)
    assert e["max_s"] == pytest.approx(0.4)
    assert split_errors([], []) == {"lift_s": 0.0, "carry_s": 0.0, "lower_s": 0.0, "max_s": 0.0}


def test_target_errors_of_known_displacements_and_a_missing_step():
    reached, rel, m = target_errors(CFG.targets, {"lift": 0.15, "carry": (0.99, -1.35),
                                                  "lower": 0.16})  # fmt: skip
    assert np.allclose(reached, [0.15, 0.99, -1.35, 0.16])
    assert rel == pytest.approx([0.01 / H, 0.1, 0.0, 0.0])
    # per axis the carry's x is worst; per step (distance over the step's length) the lift:
    # lift 0.01 / 0.16 against carry 0.09 / |(0.9, -1.35)|
    assert m["target_error_axis_max_rel"] == pytest.approx(0.1)
    assert m["target_error_step_rel"]["carry"] == pytest.approx(0.09 / math.hypot(0.9, 1.35))
    assert m["target_error_max_rel"] == pytest.approx(0.01 / H)
    _, rel, m = target_errors(CFG.targets, {"lift": 0.16})  # carry never ended
    assert math.isnan(rel[1]) and m["target_error_max_rel"] == math.inf


def test_skill_metrics_support_force_is_the_weight_share():
    skill = SimpleNamespace(targets=np.array([0.16, 0.9, -1.35, 0.16]),
                            info={"residual_rms_N": 0.3})  # fmt: skip
    m = skill_metrics(skill, 5.0, 0.37)
    assert m["stable_support_force_N"] == pytest.approx(0.37 * 5.0 * 9.81)
    assert m["demo_displacement_mean_m"] == [0.16, 0.9, -1.35, 0.16]
    assert m["stiffness_residual_rms_N"] == 0.3


def test_target_error_is_a_distance_over_the_step_length_not_per_axis():
    # a carry that is level in y and misses by 2 cm sideways: per axis the y error would divide
    # by 0; per step it is 0.02 / 0.9
    tg = (0.16, 0.9, 0.0, 0.16)
    got = target_error_max_rel(tg, {"lift": 0.16, "carry": (0.9, 0.02), "lower": 0.16})
    assert got == pytest.approx(0.02 / 0.9)
    # the table under the lower: table-aware against the table, printed against the target
    rec = {"lift": 0.16, "carry": (0.9, 0.0), "lower": 0.15, "lower_to_table": 0.15}
    assert target_error_max_rel(tg, rec) == pytest.approx(0.0)
    assert target_error_max_rel(tg, rec, table_aware=False) == pytest.approx(0.01 / 0.16)
    assert target_error_max_rel(tg, {"lift": 0.16}) == math.inf


def test_force_and_velocity_mae_rel_known_answers():
    f = np.array([1.0, 2.0, 3.0])
    assert force_mae_rel(f, f + np.array([1.0, -1.0, 1.0]), 10.0) == pytest.approx(0.1)
    assert force_mae_rel(f, f, 0.0) == math.inf and force_mae_rel([], [], 1.0) == math.inf
    v = np.array([[0.1, 0.0], [0.2, -0.1]])
    dv = np.array([[0.01, 0.03], [0.01, 0.03]])
    cmd = np.array([[0.2, -0.3], [0.1, 0.0]])
    # x: 0.01 / 0.2 = 0.05; y: 0.03 / 0.3 = 0.1 -> the worst axis
    assert velocity_mae_rel(v + dv, v, cmd) == pytest.approx(0.1)
    assert velocity_mae_rel(v, v, np.zeros((1, 2))) == math.inf


def test_step_boundary_error_and_reached_by_skill():
    truth = {"lift": (1.0, 4.0), "carry": (4.5, 12.0), "lower": (12.5, 15.5)}
    det = {"lift": (1.1, 3.95), "carry": (4.5, 12.3), "lower": (12.4, 15.5)}
    assert step_boundary_error_s(det, truth) == pytest.approx(0.3)
    assert step_boundary_error_s(truth, truth) == 0.0
    assert step_boundary_error_s({"lift": (1.0, 4.0)}, truth) == math.inf
    assert reached_by_skill({"lift": "reached", "carry": "reached", "lower": "reached"}) == 1.0
    assert reached_by_skill({"lift": "reached", "carry": "timeout", "lower": "table"}) == 1 / 3
    assert reached_by_skill({}) == 0.0
