"""Mecanum base kinematics with the signs of mecanum_base.md."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wmm_assist.core.errors import ParameterError
from wmm_assist.robot import MecanumKinematics

K = MecanumKinematics()
r, k = K.base.wheel_radius, K.base.k
finite = st.floats(-3, 3, allow_nan=False)


@given(finite, finite, finite)
def test_forward_inverse_round_trip_and_no_slip(vx, vy, wz):
    tw = np.array([vx, vy, wz])
    w = K.wheel_rates(tw)
    np.testing.assert_allclose(K.body_twist(w), tw, atol=1e-12)
    assert abs(K.slip(w)) <= 1e-12


def test_straight_strafe_spin_signs():
    w = K.wheel_rates([1.0, 0.0, 0.0])
    np.testing.assert_allclose(w, np.full(4, 1.0 / r))
    w = K.wheel_rates([0.0, 1.0, 0.0])  # FL, RR backward; FR, RL forward
    np.testing.assert_allclose(w, np.array([-1, 1, 1, -1]) / r)
    w = K.wheel_rates([0.0, 0.0, 1.0])  # CCW: left wheels back, right wheels forward
    np.testing.assert_allclose(w, np.array([-k, k, -k, k]) / r)


def test_slip_detects_inconsistent_rates():
    assert K.slip([1.0, 0.0, 0.0, 0.0]) == pytest.approx(1.0)


@given(st.floats(-np.pi, np.pi), finite, finite, finite)
def test_G_maps_wheels_to_world_velocity(yaw, vx, vy, wz):
    w = K.wheel_rates([vx, vy, wz])
    world = K.G(yaw) @ w
    c, s = np.cos(yaw), np.sin(yaw)
    np.testing.assert_allclose(world, [c * vx - s * vy, s * vx + c * vy, wz], atol=1e-12)
    np.testing.assert_allclose(K.world_to_body(yaw, world), [vx, vy, wz], atol=1e-12)


def test_limit_wheel_rates_keeps_direction():
    w = K.wheel_rates([3.0, 1.0, 0.5])
    lim = K.limit_wheel_rates(w)
    assert np.max(np.abs(lim)) <= K.base.wheel_speed_limit + 1e-12
    np.testing.assert_allclose(lim / np.linalg.norm(lim), w / np.linalg.norm(w))


def test_bad_twist():
    with pytest.raises(ParameterError, match="twist.shape"):
        K.wheel_rates([1.0, 2.0])
    with pytest.raises(ParameterError, match="yaw"):
        K.G(float("nan"))
