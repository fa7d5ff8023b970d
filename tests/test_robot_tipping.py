"""The tip-over deceleration (robot/tipping.py) and the protective stop that respects it.

The closed form is checked against analytic cases and, over random inputs, against an
independent formulation: the zero-moment point (ZMP) of the braking robot, which lies on the
edge of the support rectangle exactly at the tip-over deceleration."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm_assist.backends.sim.robot import SimRobot
from wmm_assist.core.constants import GRAVITY
from wmm_assist.core.errors import ParameterError
from wmm_assist.core.types import Command
from wmm_assist.robot import presets
from wmm_assist.robot.tipping import TIP_MARGIN, tip_over_decel
from wmm_assist.safety.limits import EMERGENCY_DECEL
from wmm_assist.sim.scene import Scene, SceneConfig

LX, LY = 0.22, 0.20


def zmp(com, u, a):
    """The ZMP on the floor of a robot decelerating at a along the unit direction u: the
    d'Alembert force m a u at height c_z moves the centre of pressure by c_z a / g along u."""
    return np.asarray(com[:2]) + com[2] * a / GRAVITY * np.asarray(u)


def test_analytic_cases():
    h = 0.3
    assert tip_over_decel((0, 0, h), (1, 0), LX, LY) == pytest.approx(GRAVITY * LX / h)
    assert tip_over_decel((0, 0, h), (-2, 0), LX, LY) == pytest.approx(GRAVITY * LX / h)
    assert tip_over_decel((0, 0, h), (0, 1), LX, LY) == pytest.approx(GRAVITY * LY / h)
    # a centre of mass ahead of the centre: less margin forward, more backward
    assert tip_over_decel((0.1, 0, h), (1, 0), LX, LY) == pytest.approx(GRAVITY * 0.12 / h)
    assert tip_over_decel((0.1, 0, h), (-1, 0), LX, LY) == pytest.approx(GRAVITY * 0.32 / h)
    # diagonal: the y edge is nearer for a square-ish footprint; |u_y| = 1/sqrt(2)
    a = tip_over_decel((0, 0, h), (1, 1), LX, LY)
    assert a == pytest.approx(GRAVITY * LY / (h / math.sqrt(2)))
    assert tip_over_decel((0, 0, h), (0, 0), LX, LY) == math.inf


@settings(max_examples=200, deadline=None)
@given(
    cx=st.floats(-0.2, 0.2),
    cy=st.floats(-0.18, 0.18),
    cz=st.floats(0.05, 1.5),
    angle=st.floats(-math.pi, math.pi),
)
def test_zmp_reaches_the_support_edge_exactly_at_the_tip_over_deceleration(cx, cy, cz, angle):
    com, u = (cx, cy, cz), (math.cos(angle), math.sin(angle))
    a = tip_over_decel(com, u, LX, LY)
    p = zmp(com, u, a)
    assert max(abs(p[0]) / LX, abs(p[1]) / LY) == pytest.approx(1.0, abs=1e-9)
    q = zmp(com, u, 0.99 * a)  # below it the ZMP is strictly inside: all wheels stay down
    assert abs(q[0]) < LX and abs(q[1]) < LY


@pytest.mark.parametrize(
    ("com", "direction", "name"),
    [
        ((0, 0, 0.0), (1, 0), "com\\[2\\]"),
        ((0, 0, math.nan), (1, 0), "com\\[2\\]"),
        ((0.3, 0, 0.2), (1, 0), "com"),
        ((0, 0, 0.2), (math.inf, 0), "direction"),
    ],
)
def test_bad_input_is_refused(com, direction, name):
    with pytest.raises(ParameterError, match=name):
        tip_over_decel(com, direction, LX, LY)


def _robot(end_effector, q, payload=0.0):
    robot = SimRobot(Scene(SceneConfig(end_effector=end_effector)))
    robot.reset(presets.q_full(q))
    robot.scene.set_payload(payload)
    return robot


def _drive(robot, vx):
    """Reach the body speed vx (m/s) straight ahead, a command every 10 ms."""
    r = robot.scene.config.spec.base.wheel_radius
    h = robot.model.opt.timestep
    for _ in range(150):
        robot.send(Command(wheel_rates=np.full(4, vx / r)))
        robot.advance(h, 10)
    return h


def _model_tip_decel(robot, direction):
    """The tip-over deceleration from the model's own centre of mass (base at yaw 0)."""
    b = robot.scene.config.spec.base
    com = robot.data.subtree_com[robot.scene.body["base"]].copy()
    com[:2] -= robot.data.qpos[:2]
    return tip_over_decel(com, direction, b.half_wheelbase, b.half_track)


def test_walker_pose_brakes_at_the_full_emergency_deceleration():
    robot = _robot("walker", presets.WALKER_ARM_Q)
    _drive(robot, 0.6)
    a_tip = _model_tip_decel(robot, (1.0, 0.0))
    assert a_tip / TIP_MARGIN >= EMERGENCY_DECEL  # the walker keeps its margin at full braking
    assert robot.protective_decel() == pytest.approx(EMERGENCY_DECEL)


def test_heavy_payload_reaching_forward_lowers_the_protective_stop():
    robot = _robot("attachment", presets.COMANIP_ARM_Q, payload=5.0)
    h = _drive(robot, 0.3)
    a_tip = _model_tip_decel(robot, (1.0, 0.0))
    assert a_tip / TIP_MARGIN < EMERGENCY_DECEL
    expected = max(a_tip / TIP_MARGIN, robot.wheel_accel_limit * robot._radius)
    assert robot.protective_decel() == pytest.approx(expected)
    # and the base really brakes at it: one tick of the protective stop
    r = robot.scene.config.spec.base.wheel_radius
    v0 = robot.read().wheel_rates.mean() * r
    robot.send(Command(wheel_rates=np.zeros(4), emergency=True))
    robot.advance(h, 10)
    v1 = robot.read().wheel_rates.mean() * r
    assert (v0 - v1) / (10 * h) == pytest.approx(expected, rel=1e-6)
    # driving backwards the rear edge is far from the forward-shifted centre of mass
    _drive(robot, -0.3)
    assert robot.protective_decel() == pytest.approx(EMERGENCY_DECEL)


def test_tip_margin_is_validated():
    with pytest.raises(ParameterError, match="tip_margin"):
        SimRobot(Scene(SceneConfig(end_effector="walker")), tip_margin=0.0)


def test_centre_of_mass_outside_the_wheels_gets_only_the_normal_limit():
    robot = _robot("walker", presets.WALKER_ARM_Q)
    _drive(robot, 0.3)
    robot.data.subtree_com[robot.scene.body["base"]] = (robot.data.qpos[0] + 0.5, 0.0, 0.3)
    r = robot.scene.config.spec.base.wheel_radius
    assert robot.protective_decel() == pytest.approx(robot.wheel_accel_limit * r)
