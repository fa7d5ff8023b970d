"""Closed-form base-only IK (robot/base_ik.py) against eq 2 with W = diag(I_4, 0_7)."""

import math

import numpy as np
import pytest

from wmm_assist.core.errors import ParameterError
from wmm_assist.robot import WeightedPinv, WmmModel, base_only_weights
from wmm_assist.robot.base_ik import BaseOnlyIK, planar_wheel_map

MODELS = {"walker": WmmModel(None, "walker"), "attachment": WmmModel(None, "attachment")}
PLANAR_ROWS = (0, 1, 5)


def random_q(rng, model):
    q = np.concatenate((rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi, 1), np.zeros(7)))
    q[3:] = rng.uniform(np.maximum(model.q_lower, -3), np.minimum(model.q_upper, 3))
    return q


def rot(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.mark.parametrize("ee", ["walker", "attachment"])
@pytest.mark.parametrize("frame", ["tool", "ft_sensor"])
def test_wheel_map_equals_weighted_pinv(ee, frame):
    model = MODELS[ee]
    ik = BaseOnlyIK(model, frame)
    pinv = WeightedPinv(base_only_weights())
    rng = np.random.default_rng(3)
    for _ in range(100):
        q = random_q(rng, model)
        J = model.jacobian(q, frame)[PLANAR_ROWS, :]
        expected = pinv.pinv(J)[:4] @ rot(q[2])
        got = ik.wheel_map(q)
        assert got.shape == (4, 3)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
        v = rng.normal(size=3)
        np.testing.assert_allclose(ik.wheel_rates(q, v), expected @ v, rtol=0, atol=1e-12)


def test_wheel_rates_reproduce_the_twist():
    """The wheel rates move the frame with the commanded twist (eq 1, arm still), and they
    satisfy the mecanum no-slip condition (the minimum-norm solution of eq 2)."""
    model = MODELS["walker"]
    ik = BaseOnlyIK(model)
    rng = np.random.default_rng(5)
    for _ in range(50):
        q = random_q(rng, model)
        v_base = rng.normal(size=3)
        w = ik.wheel_rates(q, v_base)
        J = model.jacobian(q, "tool")[PLANAR_ROWS, :4]
        np.testing.assert_allclose(J @ w, rot(q[2]) @ v_base, rtol=0, atol=1e-12)
        assert abs(model.base.slip(w)) < 1e-12


def test_lever_is_the_frame_position_in_the_base_frame():
    model = MODELS["walker"]
    ik = BaseOnlyIK(model)
    q = random_q(np.random.default_rng(9), model)
    p, _ = model.fk(q, "tool")
    lx, ly = ik.lever(q)
    d = rot(q[2]).T @ (p - np.array([q[0], q[1], 0.0]))
    np.testing.assert_allclose((lx, ly), d[:2], rtol=0, atol=1e-12)


def test_pure_translation_at_the_axis_is_the_mecanum_inverse():
    """A zero lever leaves the mecanum inverse kinematics H / r."""
    model = MODELS["walker"]
    np.testing.assert_allclose(
        planar_wheel_map(0.0, 0.0, model.spec.base.wheel_radius, model.spec.base.k),
        model.base.H / model.spec.base.wheel_radius,
        rtol=0,
        atol=1e-15,
    )


def test_bad_input_is_rejected():
    with pytest.raises(ParameterError, match="model"):
        BaseOnlyIK("not a model")
    with pytest.raises(ParameterError, match="frame"):
        BaseOnlyIK(MODELS["walker"], "elbow")
    with pytest.raises(ParameterError, match="q"):
        BaseOnlyIK(MODELS["walker"]).wheel_map(np.full(10, np.nan))


def test_kinematics_cache_follows_q():
    """The model reuses its kinematics only for the same q bit for bit."""
    model = WmmModel(None, "walker")
    rng = np.random.default_rng(11)
    q1, q2 = random_q(rng, model), random_q(rng, model)
    fresh = WmmModel(None, "walker")
    p1 = model.fk(q1)[0]
    p2 = model.fk(q2)[0]
    np.testing.assert_array_equal(model.fk(q1)[0], p1)
    np.testing.assert_array_equal(p2, fresh.fk(q2)[0])
    q3 = q1.copy()
    q3[5] = np.nextafter(q3[5], np.inf)  # one ulp away: recomputed
    np.testing.assert_array_equal(model.jacobian(q3), fresh.jacobian(q3))
    model.gravity_torques(q2, payload_mass=5.0)  # changes masses and restores them
    np.testing.assert_array_equal(model.jacobian(q2), fresh.jacobian(q2))
    model.invalidate()
    np.testing.assert_array_equal(model.fk(q2)[0], p2)
