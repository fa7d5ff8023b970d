"""Force capability (eqs 7-9), its gradient, the null-space optimiser (eq 6) and the Sec. 7.3
weighted joint torque."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.robot import WmmModel
from wmm_assist.robot.capability import (
    PAPER_W_TAU,
    CapabilityParams,
    ForceCapability,
    payload_torques,
    weighted_joint_torque,
)
from wmm_assist.robot.nullspace import (
    NullSpaceCapabilityController,
    NullSpaceParams,
    optimise_configuration,
)
from wmm_assist.robot.pinv import WeightedPinv
from wmm_assist.robot.presets import COMANIP_ARM_Q, q_full
from wmm_assist.robot.spec import ARM_TORQUE_LIMITS, ARM_VELOCITY_LIMITS

Q0 = q_full(COMANIP_ARM_Q)


@pytest.fixture(scope="module")
def model():
    return WmmModel(None, "attachment")


@pytest.fixture(scope="module")
def cap(model):
    return ForceCapability(model)


@pytest.fixture(scope="module")
def opt(cap):
    """The optimisation from the Fig 12a start, time-scaled (k_N = 8, 50 Hz, <= 40 s)."""
    c = ForceCapability(cap.model, CapabilityParams(k_n=8.0))
    ctl = NullSpaceCapabilityController(c)
    return optimise_configuration(ctl, Q0, duration=40.0, dt=0.02, tol=1e-6, window=1.25)


def random_q(rng, spread=0.6):
    q = Q0.copy()
    q[:3] = rng.normal(0.0, [1.0, 1.0, 1.0])
    q[3:] += rng.normal(0.0, spread, 7)
    return q


# -- parameters --------------------------------------------------------------------------------
def test_paper_w_tau_is_40_times_the_normalisation():
    p = CapabilityParams.from_torque_limits(ARM_TORQUE_LIMITS, scale=40.0)
    np.testing.assert_allclose(p.w_tau, PAPER_W_TAU, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "kw, name",
    [
        ({"w_tau": (1.0,) * 6 + (0.0,)}, "w_tau"),
        ({"u": (0.0, 0.0, 2.0)}, "u"),
        ({"rho": 0.0}, "rho"),
        ({"w1": 0.7, "w2": 0.4}, "w1 + w2"),
        ({"k_n": -1.0}, "k_n"),
        ({"u": (0.0, math.nan, 1.0)}, "u"),
    ],
)
def test_params_validation_names_the_parameter(kw, name):
    with pytest.raises(ParameterError) as exc:
        CapabilityParams(**kw)
    assert exc.value.name == name


def test_nullspace_params_validation():
    with pytest.raises(ParameterError):
        NullSpaceParams(W=(1.0,) * 10)
    with pytest.raises(ParameterError):
        NullSpaceParams(k_pose=-1.0)
    with pytest.raises(ParameterError):
        NullSpaceParams(velocity_scale=0.0)


def test_bad_frame_is_refused(model):
    with pytest.raises(ParameterError):
        ForceCapability(model, CapabilityParams(frame="nowhere"))


# -- eqs 7 and 8 -------------------------------------------------------------------------------
def test_sigma1_by_hand(cap, model):
    """sigma1 = 1 / sum_i (W_i J_zi)^2 for u = z."""
    Jz = model.arm_jacobian(Q0)[2]
    w = np.asarray(PAPER_W_TAU)
    assert cap.terms(Q0).sigma1 == pytest.approx(1.0 / np.sum((w * Jz) ** 2), rel=1e-12)


def test_sigma1_scales_with_w_tau(model):
    a = ForceCapability(model, CapabilityParams()).terms(Q0).sigma1
    b = ForceCapability(model, CapabilityParams.from_torque_limits(ARM_TORQUE_LIMITS)).terms(Q0)
    assert b.sigma1 == pytest.approx(40.0**2 * a, rel=1e-12)


def test_sigma1_is_force_per_normalised_torque(cap, model):
    """A vertical tool force F needs ||W_tau tau||^2 = F^2 / sigma1."""
    F = 7.0
    tau = model.external_wrench_torques(Q0, [0.0, 0.0, F])
    w = np.asarray(PAPER_W_TAU)
    assert np.sum((w * tau) ** 2) == pytest.approx(F**2 / cap.terms(Q0).sigma1, rel=1e-12)


def test_f_g_is_the_least_squares_force_of_the_gravity_torques(cap, model):
    """J_m^T f_g is the projection of tau_g on the range of J_m^T: residual orthogonal to it."""
    t = cap.terms(Q0)
    Jm = model.arm_jacobian(Q0)[:3]
    tau_g = model.gravity_torques(Q0)
    np.testing.assert_allclose(Jm @ (tau_g - Jm.T @ t.f_g), 0.0, atol=1e-10)
    assert t.sigma2 == pytest.approx(t.f_g @ t.f_g / 600.0, rel=1e-12)
    assert t.sigma == pytest.approx(0.6 * t.sigma1 - 0.4 * t.sigma2, rel=1e-12)


def test_costs_do_not_depend_on_the_base_pose(cap):
    """u = z: a base translation or yaw changes neither sigma1 nor sigma2."""
    q = Q0.copy()
    q[:3] = (1.3, -0.4, 0.9)
    a, b = cap.terms(Q0), cap.terms(q)
    assert b.sigma1 == pytest.approx(a.sigma1, rel=1e-10)
    assert b.sigma2 == pytest.approx(a.sigma2, rel=1e-10)


# -- gradient ----------------------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_closed_form_kinematics_match_mujoco(cap, model, seed):
    q = random_q(np.random.default_rng(seed))
    Jm, _, tau_g, _ = cap._kinematics(q)
    np.testing.assert_allclose(Jm, model.arm_jacobian(q)[:3], atol=1e-12)
    np.testing.assert_allclose(tau_g, model.gravity_torques(q), atol=1e-10)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_analytic_gradient_matches_finite_differences(cap, seed):
    q = random_q(np.random.default_rng(seed))
    g = cap.gradient(q)
    fd = cap.gradient_fd(q, step=1e-6)
    scale = max(1.0, float(np.abs(fd).max()))
    np.testing.assert_allclose(g, fd, rtol=0, atol=1e-6 * scale)


def test_fd_gradient_two_step_sizes_and_richardson(cap):
    """Two FD steps and their Richardson extrapolation agree with the analytic gradient."""
    h = 1e-3
    g1, g2 = cap.gradient_fd(Q0, h), cap.gradient_fd(Q0, h / 2)
    rich = (4.0 * g2 - g1) / 3.0
    np.testing.assert_allclose(rich, cap.gradient(Q0), rtol=0, atol=1e-8)
    np.testing.assert_allclose(g1, g2, rtol=0, atol=1e-5)


def test_directional_derivative(cap):
    """sigma(q + s d) - sigma(q - s d) / 2s along random arm directions = grad . d."""
    rng = np.random.default_rng(3)
    g = cap.gradient(Q0)
    for _ in range(5):
        d = np.concatenate((np.zeros(3), rng.normal(size=7)))
        s = 1e-5
        num = (cap.sigma(Q0 + s * d) - cap.sigma(Q0 - s * d)) / (2 * s)
        assert num == pytest.approx(g @ d[3:], rel=1e-6, abs=1e-9)


def test_null_velocity_is_eq_9(cap):
    v = cap.null_velocity(Q0)
    assert v.shape == (11,)
    np.testing.assert_array_equal(v[:4], 0.0)
    np.testing.assert_allclose(v[4:], 0.07 * cap.gradient(Q0), rtol=1e-15)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_projected_null_velocity_ascends_sigma(cap, model, seed):
    """With W = I the projector N is an orthogonal projection: grad . (N v_N)_arm >= 0."""
    q = random_q(np.random.default_rng(seed))
    J = model.jacobian(q)
    v = WeightedPinv(np.eye(11)).solve(J, np.zeros(6), cap.null_velocity(q))
    np.testing.assert_allclose(J @ v, 0.0, atol=1e-10)
    assert cap.gradient(q) @ v[4:] >= -1e-12


# -- weighted joint torque -----------------------------------------------------------------------
def test_weighted_torque_by_hand():
    tau = np.array([1.0, 2.0, 3.0, 4.0, 1.0, -1.0, 2.0])
    hand = math.sqrt((1 + 4 + 9 + 16 + 2.5 * (1 + 1 + 4)) / (4 + 3 * 2.5))
    assert weighted_joint_torque(tau) == pytest.approx(hand, rel=1e-14)
    # scale invariance in W_tau, as the formula is normalised by sum W
    w = 0.025 * np.asarray(PAPER_W_TAU)
    assert weighted_joint_torque(tau, w) == pytest.approx(hand, rel=1e-14)
    with pytest.raises(ParameterError):
        weighted_joint_torque(tau, (1.0,) * 6 + (-1.0,))


def test_payload_torque_of_joint_2_is_weight_times_lever(model):
    """Fig 12a start: joint 2's axis is horizontal; its torque from 1 kg at the payload point
    is m g times the horizontal distance of the point from the axis line."""
    model.fk(Q0)
    d = model.mj_data
    jid = model.mj_model.joint("joint_2").id
    axis, anchor = d.xaxis[jid].copy(), d.xanchor[jid].copy()
    assert abs(axis[2]) < 1e-6 and abs(abs(axis[1]) - 1.0) < 1e-3
    p = d.xpos[model.mj_model.body("payload").id].copy()
    r = p - anchor
    lever = abs(axis[0] * r[1] - axis[1] * r[0])  # horizontal distance to the axis line
    assert lever == pytest.approx(0.85, abs=0.01)  # tool 0.95 + 0.05 m ahead of the mount
    tau = payload_torques(model, Q0, 1.0)
    assert abs(tau[1]) == pytest.approx(9.81 * lever, rel=1e-9)
    # all joints: the increment of the model's gravity torques (1e-6 kg placeholder aside)
    inc = model.gravity_torques(Q0, 1.0) - model.gravity_torques(Q0, 0.0)
    np.testing.assert_allclose(tau, inc, rtol=2e-6, atol=1e-9)
    np.testing.assert_allclose(payload_torques(model, Q0, 3.0), 3.0 * tau, rtol=1e-12)


# -- controller and optimisation ---------------------------------------------------------------
def test_controller_step_is_a_null_space_motion(cap, model):
    ctl = NullSpaceCapabilityController(cap)
    v = ctl.step(0.01, Q0)
    assert np.isfinite(v).all()
    np.testing.assert_allclose(model.jacobian(Q0) @ v, 0.0, atol=1e-12)
    assert np.linalg.norm(v) > 0


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.01, 100.0))
def test_controller_respects_velocity_limits(model, seed, k_n):
    ctl = NullSpaceCapabilityController(ForceCapability(model, CapabilityParams(k_n=k_n)))
    rng = np.random.default_rng(seed)
    q = random_q(rng, 0.3)
    ctl.step(0.01, Q0)  # latch the start pose, then ask from elsewhere (large pose error)
    v = ctl.step(0.01, q)
    assert np.isfinite(v).all()
    lim = np.concatenate((np.full(4, model.spec.base.wheel_speed_limit), ARM_VELOCITY_LIMITS))
    assert np.all(np.abs(v) <= lim * (1 + 1e-12))


def test_joint_at_its_limit_is_frozen(cap, model):
    """A limited joint inside the margin and pushed outward does not move; the task holds."""
    ctl = NullSpaceCapabilityController(cap, NullSpaceParams(limit_margin=0.05))
    v_free = ctl.step(0.01, Q0)
    j = int(np.argmax(np.abs(v_free[4:]) * np.isfinite(model.q_upper)))
    q = Q0.copy()
    q[3 + j] = (model.q_upper[j] - 0.01) if v_free[4 + j] > 0 else (model.q_lower[j] + 0.01)
    ctl.reset()
    v = ctl.step(0.01, q)
    assert ctl.frozen[j]
    assert v[4 + j] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(model.jacobian(q) @ v, 0.0, atol=1e-9)


def test_optimisation_keeps_the_tool_pose(opt):
    assert opt.pos_drift.max() <= 1e-3  # m
    assert opt.rot_drift.max() <= 1e-3  # rad


def test_optimisation_raises_sigma_monotonically(opt):
    s = opt.sigma
    rise = s[-1] - s[0]
    assert rise > 1.0
    drawdown = float(np.max(np.maximum.accumulate(s) - s))
    assert drawdown <= 1e-3 * rise
    assert opt.converged


def test_optimisation_respects_joint_limits(opt, model):
    qm = opt.q[:, 3:]
    assert np.all(qm >= model.q_lower - 1e-9)
    assert np.all(qm <= model.q_upper + 1e-9)


def test_optimised_configuration_is_physically_sensible(opt, model):
    """The base comes toward the tool, the vertical load needs less torque, and 3 kg that
    saturates joint 2 at the start no longer saturates any joint."""
    q0, qf = opt.q[0], opt.q_final
    assert qf[0] - q0[0] > 0.2  # base moved forward (toward the tool at x = 0.95 m)
    assert opt.weighted_torque[-1] < 0.75 * opt.weighted_torque[0]
    lim = np.asarray(ARM_TORQUE_LIMITS)
    assert np.any(np.abs(model.gravity_torques(q0, 3.0)) > lim)
    assert np.all(np.abs(model.gravity_torques(qf, 3.0)) < lim)


def test_optimisation_end_point_does_not_depend_on_the_gain(opt, model):
    """k_N only sets the time scale of the gradient flow."""
    c = ForceCapability(model, CapabilityParams(k_n=16.0))
    other = optimise_configuration(
        NullSpaceCapabilityController(c), Q0, duration=20.0, dt=0.02, tol=1e-6, window=0.7
    )
    assert other.sigma[-1] == pytest.approx(opt.sigma[-1], rel=1e-3)
    np.testing.assert_allclose(other.q_final[:3], opt.q_final[:3], atol=2e-3)  # base pose
    assert other.weighted_torque[-1] == pytest.approx(opt.weighted_torque[-1], rel=1e-3)


def test_optimise_validates_arguments(cap):
    ctl = NullSpaceCapabilityController(cap)
    with pytest.raises(ParameterError):
        optimise_configuration(ctl, Q0[:9])
    with pytest.raises(ParameterError):
        optimise_configuration(ctl, Q0, dt=0.0)


def test_the_old_import_path_of_the_null_space_optimiser_still_works():
    from wmm_assist.robot import capability, nullspace

    assert capability.optimise_configuration is nullspace.optimise_configuration
    with pytest.raises(AttributeError, match="no_such_name"):
        capability.no_such_name  # noqa: B018
