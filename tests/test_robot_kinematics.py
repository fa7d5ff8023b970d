"""Robot model and velocity kinematics (eqs 1, 2, 6)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.robot import WeightedPinv, WmmModel, base_only_weights
from wmm_assist.robot.ik import rotation_error

MODEL = WmmModel(None, "walker")
MODEL_ATT = WmmModel(None, "attachment")


def random_q(rng):
    q = np.concatenate((rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1), np.zeros(7)))
    q[3:] = rng.uniform(np.maximum(MODEL.q_lower, -3), np.minimum(MODEL.q_upper, 3))
    return q


def fd_jacobian(model, q, frame, eps=1e-6):
    """Central differences of the tool pose along q_dot(v) for each input v = e_i."""
    J = np.zeros((6, 11))
    _, R0 = model.fk(q, frame)
    for i in range(11):
        v = np.zeros(11)
        v[i] = 1.0
        qd = model.q_dot(q, v)
        p1, R1 = model.fk(q + eps * qd, frame)
        p2, R2 = model.fk(q - eps * qd, frame)
        J[:3, i] = (p1 - p2) / (2 * eps)
        J[3:, i] = (rotation_error(R2, R1)) / (2 * eps)
    return J


@pytest.mark.parametrize("frame", ["tool", "ft_sensor", "handle_left"])
def test_jacobian_matches_finite_differences(frame):
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = random_q(rng)
        err = np.abs(MODEL.jacobian(q, frame) - fd_jacobian(MODEL, q, frame)).max()
        assert err <= 1e-6


def test_jacobian_attachment_tool():
    rng = np.random.default_rng(3)
    q = random_q(rng)
    assert np.abs(MODEL_ATT.jacobian(q) - fd_jacobian(MODEL_ATT, q, "tool")).max() <= 1e-6


def test_flange_at_zero_in_arm_base_frame():
    p, _ = MODEL.fk(np.zeros(10), "flange")
    mount = np.array(MODEL.spec.mount_xyz)
    np.testing.assert_allclose(p - mount, [0.0, -0.02485, 1.187385], atol=1e-6)


def _dh(alpha, d, theta):
    ca, sa, ct, st_ = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st_ * ca, st_ * sa, 0.0],
            [st_, ct * ca, -ct * sa, 0.0],
            [0, sa, ca, d],
            [0, 0, 0, 1],
        ]
    )


def dh_flange(q_arm):
    """Classical DH table of the Gen3 user guide (kinova_gen3_7dof.md §3), independent of spec."""
    T = _dh(np.pi, 0.0, 0.0)
    ds = (-0.2848, -0.0118, -0.4208, -0.0128, -0.3143, 0.0, -0.1674)
    alphas = (np.pi / 2,) * 6 + (np.pi,)
    offs = (0.0,) + (np.pi,) * 6
    for i in range(7):
        T = T @ _dh(alphas[i], ds[i], q_arm[i] + offs[i])
    return T


def test_fk_agrees_with_dh_table():
    rng = np.random.default_rng(11)
    mount = np.array(MODEL.spec.mount_xyz)
    for _ in range(20):
        q = np.zeros(10)
        q[3:] = rng.uniform(-2.0, 2.0, 7)
        p, R = MODEL.fk(q, "flange")
        T = dh_flange(q[3:])
        assert np.linalg.norm(p - mount - T[:3, 3]) <= 1e-3
        assert np.linalg.norm(rotation_error(R, T[:3, :3])) <= 2e-3


def test_base_pose_moves_tool_rigidly():
    q = np.zeros(10)
    q[3:] = [0.3, 0.5, -0.2, 1.0, 0.1, 0.4, 0.0]
    p0, R0 = MODEL.fk(q)
    q2 = q.copy()
    q2[:3] = [1.0, -2.0, 0.7]
    p1, R1 = MODEL.fk(q2)
    c, s = np.cos(0.7), np.sin(0.7)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(p1, Rz @ p0 + [1.0, -2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(R1, Rz @ R0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_pinv_identity_and_null_space(seed):
    rng = np.random.default_rng(seed)
    q = random_q(rng)
    J = MODEL.jacobian(q)
    w = rng.uniform(0.1, 3.0, 11)
    P = WeightedPinv(np.diag(w))
    Jp = P.pinv(J)
    np.testing.assert_allclose(J @ Jp, np.eye(6), atol=1e-9)
    vn = rng.normal(size=11)
    v = P.solve(J, np.zeros(6), vn)
    assert np.abs(J @ v).max() <= 1e-9
    x = rng.normal(size=6)
    np.testing.assert_allclose(J @ P.solve(J, x, vn), x, atol=1e-9)


def test_identity_weight_is_minimum_norm():
    rng = np.random.default_rng(5)
    J = MODEL.jacobian(random_q(rng))
    x = rng.normal(size=6)
    v = WeightedPinv(np.eye(11)).solve(J, x)
    np.testing.assert_allclose(v, np.linalg.pinv(J) @ x, atol=1e-10)


def test_base_only_weight_gives_zero_arm_motion():
    rng = np.random.default_rng(9)
    q = random_q(rng)
    J = MODEL.jacobian(q)[[0, 1, 5]]  # planar task of the walker: x, y, yaw
    P = WeightedPinv(base_only_weights())
    x = np.array([0.2, -0.1, 0.3])
    v = P.solve(J, x)
    assert np.all(v[4:] == 0.0)
    np.testing.assert_allclose(J @ v, x, atol=1e-12)


def test_damped_pinv_bounded_at_singularity():
    q = np.zeros(10)  # arm straight up: singular for the arm alone
    Jm = MODEL.jacobian(q)[:, 4:]
    P = WeightedPinv(np.eye(7), damping=0.05, epsilon=1e-2)
    Jp = P.pinv(Jm)
    assert np.all(np.isfinite(Jp))
    assert np.abs(Jp).max() < 1e3


def test_bad_inputs_name_the_argument():
    with pytest.raises(ParameterError, match="q.shape"):
        MODEL.jacobian(np.zeros(9))
    with pytest.raises(ParameterError, match="q = .*finite"):
        MODEL.fk(np.full(10, np.nan))
    with pytest.raises(ParameterError, match="frame = 'gripper'.*one of"):
        MODEL.fk(np.zeros(10), "gripper")
    with pytest.raises(ParameterError, match="W = .*PSD"):
        WeightedPinv(np.diag([1.0] * 10 + [-1.0]))
    with pytest.raises(ParameterError, match="W = .*symmetric"):
        W = np.eye(11)
        W[0, 1] = 0.5
        WeightedPinv(W)
    with pytest.raises(ParameterError, match="J.shape"):
        WeightedPinv(np.eye(11)).pinv(np.zeros((6, 10)))
    with pytest.raises(ParameterError, match="x_dot"):
        WeightedPinv(np.eye(11)).solve(MODEL.jacobian(np.zeros(10)), [np.inf] * 6)


def test_jacobian_result_owned_by_caller_and_any_array_like_accepted():
    rng = np.random.default_rng(5)
    q1, q2 = random_q(rng), random_q(rng)
    J1 = MODEL.jacobian(q1)
    keep = J1.copy()
    J2 = MODEL.jacobian(q2)
    np.testing.assert_array_equal(J1, keep)  # the second call did not overwrite the first result
    assert not np.shares_memory(J1, J2)
    J1[:] = 0.0  # and writing into a result does not change the model
    np.testing.assert_array_equal(MODEL.jacobian(q1), keep)
    np.testing.assert_array_equal(MODEL.jacobian(q1.tolist()), keep)


@pytest.mark.parametrize(
    "bad,match",
    [
        (np.r_[np.zeros(9), np.inf], "q = .*finite"),
        (np.r_[np.nan, np.zeros(9)], "q = .*finite"),
        (np.zeros((2, 10)), "q.shape"),
        ("abc", "q = .*real numbers"),
        ([None] * 10, "q = .*finite"),
        ([[0.0]] * 10, "q.shape"),
    ],
)
def test_jacobian_rejects_bad_q(bad, match):
    for fn in (MODEL.jacobian, MODEL.jacobian_q, MODEL.fk):
        with pytest.raises(ParameterError, match=match):
            fn(bad)
