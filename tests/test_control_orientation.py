"""Orientation hold (Sec. 7.1): SO(3) log/exp against scipy, convergence, saturation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from wmm_assist.control import OrientationHold, OrientationHoldParams, so3_exp, so3_log
from wmm_assist.core.errors import ParameterError

seeds = st.integers(0, 2**32 - 1)


@settings(max_examples=100, deadline=None)
@given(seed=seeds)
def test_log_exp_agree_with_scipy(seed):
    rot = Rotation.random(random_state=seed)
    m = rot.as_matrix()
    w = so3_log(m)
    np.testing.assert_allclose(w, rot.as_rotvec(), atol=1e-9)
    np.testing.assert_allclose(so3_exp(w), m, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 1.0, math.pi - 1e-2, math.pi - 1e-7, math.pi])
def test_log_near_identity_and_pi(angle):
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    m = Rotation.from_rotvec(angle * axis).as_matrix()
    w = so3_log(m)
    assert np.linalg.norm(w) == pytest.approx(angle, abs=1e-8)
    np.testing.assert_allclose(so3_exp(w), m, atol=1e-9)
    if angle < math.pi:
        np.testing.assert_allclose(w, angle * axis, atol=1e-7)


def simulate(ctrl, r0, use_rate, dt=0.005, tau=0.05, t_end=8.0):
    """Tool with a first-order angular-velocity lag tau following the command."""
    r, omega = r0.copy(), np.zeros(3)
    angles, cmds = [], []
    for _ in range(int(t_end / dt)):
        cmd = ctrl.step(dt, r, omega if use_rate else None)
        cmds.append(np.linalg.norm(cmd))
        omega = omega + dt / tau * (cmd - omega)
        r = so3_exp(omega * dt) @ r  # world-frame angular velocity
        angles.append(np.linalg.norm(so3_log(ctrl.reference_ @ r.T)))
    return np.array(angles), np.array(cmds)


@settings(max_examples=25, deadline=None)
@given(ref_seed=seeds, off_seed=seeds, use_rate=st.booleans())
def test_converges_monotonically_from_random_rotations(ref_seed, off_seed, use_rate):
    ref = Rotation.random(random_state=ref_seed).as_matrix()
    off = Rotation.random(random_state=off_seed).as_rotvec()
    if np.linalg.norm(off) > 3.0:  # keep clear of the pi ambiguity for the monotonicity check
        off *= 3.0 / np.linalg.norm(off)
    r0 = Rotation.from_rotvec(off).as_matrix() @ ref
    ctrl = OrientationHold(OrientationHoldParams(kp=2.0, kd=0.2, omega_max=1.0), reference=ref)
    angles, cmds = simulate(ctrl, r0, use_rate)
    start = np.linalg.norm(off)
    assert angles[0] <= start + 1e-12
    assert np.all(np.diff(angles) <= 1e-12)
    assert angles[-1] < 1e-3 * max(start, 1.0)
    assert np.all(cmds <= 1.0 + 1e-12)


def test_small_error_gives_proportional_command_with_right_sign():
    ctrl = OrientationHold(OrientationHoldParams(kp=3.0, kd=0.0), reference=np.eye(3))
    r = Rotation.from_rotvec([0.0, 0.0, 0.1]).as_matrix()  # tool rotated +0.1 rad about z
    cmd = ctrl.step(0.01, r)
    np.testing.assert_allclose(cmd, [0.0, 0.0, -0.3], atol=1e-12)


def test_saturation_keeps_direction():
    ctrl = OrientationHold(OrientationHoldParams(kp=10.0, kd=0.0, omega_max=0.5), np.eye(3))
    r = Rotation.from_rotvec([0.6, -0.8, 0.0]).as_matrix()
    cmd = ctrl.step(0.01, r)
    assert np.linalg.norm(cmd) == pytest.approx(0.5)
    np.testing.assert_allclose(cmd / 0.5, [-0.6, 0.8, 0.0], atol=1e-12)


def test_damping_term_opposes_measured_rotation_rate():
    ctrl = OrientationHold(OrientationHoldParams(kp=1.0, kd=0.5), np.eye(3))
    cmd = ctrl.step(0.01, np.eye(3), [0.0, 0.4, 0.0])
    np.testing.assert_allclose(cmd, [0.0, -0.2, 0.0], atol=1e-15)


def test_reference_latches_on_first_step_and_reset():
    ctrl = OrientationHold()
    r0 = Rotation.from_rotvec([0.2, 0.1, -0.3]).as_matrix()
    np.testing.assert_allclose(ctrl.step(0.01, r0), 0.0, atol=1e-15)
    r1 = Rotation.from_rotvec([0.25, 0.1, -0.3]).as_matrix()
    assert np.linalg.norm(ctrl.step(0.01, r1)) > 0.0
    ctrl.reset()
    np.testing.assert_allclose(ctrl.step(0.01, r1), 0.0, atol=1e-15)
    ctrl.reset(reference=np.eye(3))
    assert np.linalg.norm(ctrl.step(0.01, np.eye(3))) == 0.0


def test_errors():
    with pytest.raises(ParameterError, match="OrientationHoldParams.kp"):
        OrientationHoldParams(kp=0.0)
    with pytest.raises(ParameterError, match="OrientationHoldParams.kd"):
        OrientationHoldParams(kd=-1.0)
    with pytest.raises(ParameterError, match="omega_max"):
        OrientationHoldParams(omega_max=math.inf)
    ctrl = OrientationHold()
    with pytest.raises(ParameterError, match="rotation"):
        ctrl.step(0.01, 2.0 * np.eye(3))
    with pytest.raises(ParameterError, match="rotation"):
        ctrl.step(0.01, np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ParameterError, match="rotation"):
        ctrl.step(0.01, np.full((3, 3), np.nan))
    with pytest.raises(ParameterError, match="angular_velocity"):
        ctrl.step(0.01, np.eye(3), [0.0, np.inf, 0.0])
    with pytest.raises(ParameterError, match="dt"):
        ctrl.step(-0.01, np.eye(3))
