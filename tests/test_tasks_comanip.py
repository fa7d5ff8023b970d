"""Co-manipulation task: split vs ground truth, learning, model file, controller safety."""

from __future__ import annotations

import numpy as np
import pytest

from wmm_assist.core.errors import ModelFileError, ParameterError, RecordingError
from wmm_assist.core.types import RobotState
from wmm_assist.io.recording import Recording
from wmm_assist.robot.model import WmmModel
from wmm_assist.robot.presets import COMANIP_ARM_Q, q_full
from wmm_assist.sim.people.comanip_plan import ComanipTaskParams, TaskPlan, tool_motion_bounds
from wmm_assist.skills.comanip import (
    STEPS,
    ComanipController,
    ControlParams,
    LearnParams,
    ReproductionParams,
    learn_from_recordings,
    split_demonstration,
    step_data,
)

DT = 0.01


def plan_recording(
    seed: int, noise: float = 0.002, lag: float = 0.0, weight: bool = True
) -> tuple[Recording, TaskPlan]:
    """A recording whose tool follows a sampled plan (plus velocity noise), with the
    demonstrator force of an anticipating demonstrator: share * m g + Upsilon v + Lambda a
    (``weight=False``: Upsilon v + Lambda a alone, and the sensor reads it as it is)."""
    rng = np.random.default_rng(seed)
    plan = TaskPlan.sample(ComanipTaskParams(), rng)
    t = np.arange(0.0, plan.duration + 1.0, DT)
    ref = [plan.reference(tt - lag) for tt in t]
    p = np.array([r[0] for r in ref]) + np.array([0.95, 0.0, 0.70])
    v = np.array([r[1] for r in ref]) + noise * rng.standard_normal((t.size, 3))
    a = np.array([r[2] for r in ref])
    f = np.array([100.0, 100.0, 200.0]) * a + np.array([200.0, 200.0, 400.0]) * v
    g = 9.81 if weight else 0.0
    f[:, 2] += 0.5 * 1.0 * g
    cols = {"t": t}
    for i, ax in enumerate("xyz"):
        cols[f"tool_{ax}"] = p[:, i]
        cols[f"tool_v{ax}"] = v[:, i]
        cols[f"demonstrator_f{ax}"] = f[:, i]
        cols[f"f{ax}"] = f[:, i] - (g if ax == "z" else 0.0)
    return Recording(cols), plan


def true_bounds(rec: Recording, plan: TaskPlan) -> dict[str, tuple[float, float]]:
    """The segmentation's truth: the noise-free tool motion of the plan (5 % of peak speed)."""
    v = np.array([plan.reference(tt)[1] for tt in rec["t"]])
    return tool_motion_bounds(plan, rec["t"], v)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_split_matches_the_true_tool_motion(seed):
    rec, plan = plan_recording(seed)
    sp = split_demonstration(rec)
    truth = true_bounds(rec, plan)
    for step in STEPS:
        t0, t1 = truth[step]
        a, b = sp.times[step]
        assert abs(a - t0) <= 0.2, (step, a, t0)
        assert abs(b - t1) <= 0.2, (step, b, t1)
        # and the truth itself sits inside the plan's step
        p0, p1 = plan.step_bounds(step)
        assert p0 - 1e-9 <= t0 < t1 <= p1 + 1e-9
    # the steps are ordered
    assert sp.lift[0] < sp.carry[0] < sp.lower[0]


def test_split_labels_agree_sample_by_sample():
    rec, plan = plan_recording(7)
    sp = split_demonstration(rec)
    t = rec["t"]
    truth = np.full(t.size, "rest", dtype=object)
    for s, (a, b) in true_bounds(rec, plan).items():
        truth[(t >= a) & (t < b)] = s
    got = np.full(t.size, "rest", dtype=object)
    for s in STEPS:
        a, b = sp.bounds(s)
        got[a:b] = s
    assert np.mean(got == truth) > 0.95


def test_split_refuses_recordings_without_steps():
    t = np.arange(0, 5, DT)
    rec = Recording({"t": t, "tool_x": 0 * t, "tool_y": 0 * t, "tool_z": 0 * t})
    with pytest.raises(RecordingError, match="no (lift|carry|lower)"):
        split_demonstration(rec)
    with pytest.raises(RecordingError, match="tool_x"):
        split_demonstration(Recording({"t": t}))


@pytest.fixture(scope="module")
def model():
    recs = [plan_recording(s)[0] for s in range(3)]
    return learn_from_recordings(recs), recs


def test_learned_targets_and_force_model(model):
    skill, recs = model
    # mean displacements within the +-3 % jitter of the plan
    np.testing.assert_allclose(skill.targets, [0.16, 0.9, -1.35, 0.16], rtol=0.04)
    assert skill.lift_gmm.n_components == 10 and skill.carry_gmm.n_components == 12
    # eq 25 with widened weights reproduces the demonstrated force by position
    for step in ("lift", "lower"):
        err = []
        for rec in recs:
            X = step_data(rec, split_demonstration(rec), step)
            f = np.array([skill.f_est(step, z) for z in X[:, 0]])
            err.append(np.mean(np.abs(f - X[:, 2])))
        assert np.mean(err) < 0.1 * np.max(np.abs(X[:, 2]))
    # GMR carry velocity points along the carry in the middle of the path
    v = skill.carry_velocity(0.5 * skill.targets[1:3])
    assert v @ skill.targets[1:3] > 0.0
    assert np.linalg.norm(v) > 0.1


def test_lab_force_column_equals_known_force(model):
    _, recs = model
    lab = learn_from_recordings(recs, LearnParams(force_column="f", static_load=(0.0, 0.0, -9.81)))
    # the simulator's ground truth (checking only): equal where the F/T force is exact
    sim = learn_from_recordings(recs, LearnParams(force_column="demonstrator"))
    np.testing.assert_allclose(lab.lift_stiffness, sim.lift_stiffness, rtol=1e-6, atol=1e-6)


def test_model_file_round_trip_and_corruption(model, tmp_path):
    skill, _ = model
    path = skill.save(tmp_path / "m")
    back = type(skill).load(path)
    for z in (0.0, 0.05, 0.12):
        assert back.f_est("lift", z) == pytest.approx(skill.f_est("lift", z), rel=1e-12)
    np.testing.assert_allclose(back.carry_velocity([0.3, -0.4]), skill.carry_velocity([0.3, -0.4]))
    np.testing.assert_array_equal(back.targets, skill.targets)
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(raw))
    with pytest.raises(ModelFileError):
        type(skill).load(bad)


def test_f_est_is_bounded_outside_the_data(model):
    skill, _ = model
    lo, hi = skill.spring_ranges[0]
    assert skill.f_est("lift", hi + 1.0) == skill.f_est("lift", hi)
    assert skill.f_est("lift", lo - 1.0) == skill.f_est("lift", lo)


def _state(t, q, wrench, pos=(0.95, 0.0, 0.70), vel=None):
    m = WmmModel(end_effector="attachment")
    p, R = m.fk(q)
    return RobotState(
        t=t, q=q, q_dot=np.zeros(10), wheel_rates=np.zeros(4), arm_torque=np.zeros(7),
        wrench=None, wrench_world=None if wrench is None else np.asarray(wrench, dtype=float),
        sensor_rot=np.eye(3), tool_pos=p, tool_rot=R, tool_vel=np.zeros(6) if vel is None else vel,
    )  # fmt: skip


@pytest.fixture(scope="module")
def wmm():
    return WmmModel(end_effector="attachment")


def test_demonstration_controller_follows_force_and_stops_on_nan(wmm):
    ctl = ComanipController(wmm, ControlParams(null_space=False))
    q = q_full(COMANIP_ARM_Q)
    J = wmm.jacobian(q)
    w = np.array([20.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    cmd = None
    for k in range(20):
        cmd = ctl.step(DT, _state(k * DT, q, w))
        v = np.concatenate((cmd.wheel_rates, cmd.arm_rates))
        assert np.isfinite(v).all()
    tool = J @ v
    # eq 3 (x axis): after 0.2 s under 20 N the admittance velocity is positive and below f/Upsilon
    assert 0.0 < tool[0] <= 20.0 / 200.0 + 1e-9
    assert abs(tool[1]) < 1e-6 and abs(tool[2]) < 1e-3
    assert np.all(np.abs(v) <= ctl.velocity_limits + 1e-12)
    # a NaN wrench: controlled ramp to zero, never NaN, stays stopped
    last = np.abs(v).max()
    bad = np.array([np.nan, 0, 0, 0, 0, 0])
    norms = []
    for k in range(40):
        cmd = ctl.step(DT, _state(1.0 + k * DT, q, bad if k < 3 else w))
        vv = np.concatenate((cmd.wheel_rates, cmd.arm_rates))
        assert np.isfinite(vv).all()
        norms.append(np.abs(vv).max())
    assert ctl.mode == "stop" and ctl.fault == "non_finite_wrench"
    assert norms[0] <= last + 1e-12 and norms[-1] == 0.0
    assert all(b <= a + 1e-12 for a, b in zip(norms[:-1], norms[1:], strict=True))


def test_table_absorbs_downward_load(wmm):
    ctl = ComanipController(wmm, ControlParams(null_space=False))
    q = q_full(COMANIP_ARM_Q)
    for k in range(30):
        cmd = ctl.step(DT, _state(k * DT, q, [0, 0, -50.0, 0, 0, 0]))
    tool = wmm.jacobian(q) @ np.concatenate((cmd.wheel_rates, cmd.arm_rates))
    assert abs(tool[2]) < 1e-9 and ctl.signals()["table"] == 1.0
    # without the table the same load drives the tool down
    ctl2 = ComanipController(wmm, ControlParams(null_space=False, table=False))
    for k in range(30):
        cmd = ctl2.step(DT, _state(k * DT, q, [0, 0, -50.0, 0, 0, 0]))
    tool = wmm.jacobian(q) @ np.concatenate((cmd.wheel_rates, cmd.arm_rates))
    assert tool[2] < -0.01


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="reach_tolerance"):
        ReproductionParams(reach_tolerance=0.0)
    with pytest.raises(ParameterError, match="targets"):
        ReproductionParams(targets=(0.16, 0.0, 0.0, 0.16))
    with pytest.raises(ParameterError, match="velocity_scale"):
        ControlParams(velocity_scale=1.5)
    with pytest.raises(ParameterError, match="n_components"):
        LearnParams(n_components=(10, 0, 10))
