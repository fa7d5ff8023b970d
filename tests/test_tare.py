"""The F/T tare (runtime/tare.py) on the simulated WMM: a sensor bias is removed within the noise,
a push or a moving robot during the tare is refused, the model's load matches the MJCF."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wmm_assist.backends.sim import SimRobot
from wmm_assist.core.errors import ParameterError
from wmm_assist.core.types import Command
from wmm_assist.robot import presets
from wmm_assist.robot.model import WmmModel
from wmm_assist.robot.spec import RobotSpec
from wmm_assist.runtime.tare import (
    TaredRobot,
    TareError,
    TareParams,
    load_wrench,
    residual,
    tare,
    tool_load,
)
from wmm_assist.sim.scene import Scene, SceneConfig
from wmm_assist.sim.sensor import SensorConfig, SimulatedFTSensor

BIAS = np.array([1.5, -2.0, 20.0, 0.3, -0.2, 0.1])  # N, Nm, sensor frame


def _rig(end_effector="walker", bias=BIAS, noise=True):
    scene = Scene(SceneConfig(end_effector=end_effector))
    cfg = (
        SensorConfig(bias=tuple(bias))
        if noise
        else SensorConfig(bias=tuple(bias), force_noise_N=0.0, torque_noise_Nm=0.0)
    )
    robot = SimRobot(scene, SimulatedFTSensor(cfg, scene.config.spec.sensor))
    arm = presets.WALKER_ARM_Q if end_effector == "walker" else presets.COMANIP_ARM_Q
    robot.reset(presets.q_full(arm), seed=3)
    # let the arm settle on its servo for 0.5 s
    for _ in range(50):
        robot.send(Command())
        robot.advance(robot.model.opt.timestep, 10)
    return robot


def _advance(robot, push=None):
    """wait() for the tare: 10 ms of physics, a push (t -> world force on the left handle)."""
    h = robot.model.opt.timestep

    def wait():
        robot.clear_forces()
        if push is not None:
            robot.apply_force("handle_left", push(robot.t))
        robot.advance(h, 10)

    return wait


@pytest.mark.parametrize("end_effector", ["walker", "attachment"])
def test_tool_load_matches_the_mjcf_tool_body(end_effector):
    m, c = tool_load(RobotSpec(), end_effector)
    model = WmmModel(end_effector=end_effector)
    body = model.mj_model.body("tool")
    assert m == pytest.approx(float(model.mj_model.body_mass[body.id]))
    np.testing.assert_allclose(c, model.mj_model.body_ipos[body.id], atol=1e-12)
    # a payload moves the centre of mass toward it, by the lever rule
    m2, c2 = tool_load(RobotSpec(), end_effector, payload_mass=m, payload_com=(0.0, 0.0, 1.0))
    assert m2 == pytest.approx(2 * m)
    np.testing.assert_allclose(c2, (c + [0.0, 0.0, 1.0]) / 2)


def test_load_wrench_is_the_weight_in_the_sensor_frame():
    # sensor z down (flange down): the weight pulls along +z of the sensor
    R = np.diag([1.0, -1.0, -1.0])
    w = load_wrench(R, 2.0, (0.1, 0.0, 0.0))
    np.testing.assert_allclose(w[:3], [0.0, 0.0, 2.0 * 9.81])
    np.testing.assert_allclose(w[3:], np.cross([0.1, 0.0, 0.0], w[:3]))
    # rotation invariance of the magnitude and of r . f = 0 for a lever along the force
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        q *= np.sign(np.linalg.det(q))
        w = load_wrench(q, 1.0, (0.0, 0.0, 0.2))
        assert np.linalg.norm(w[:3]) == pytest.approx(9.81)
        np.testing.assert_allclose(q @ w[:3], [0.0, 0.0, -9.81], atol=1e-12)


@pytest.mark.parametrize("end_effector", ["walker", "attachment"])
def test_a_sensor_bias_is_removed_within_the_noise(end_effector):
    robot = _rig(end_effector)
    p = TareParams(duration_s=2.0)
    result = tare(robot, p, end_effector=end_effector, wait=_advance(robot))
    assert result.n >= 200
    sigma_mean = p.sigma / np.sqrt(result.n)
    # the estimate is the configured bias, within a few standard errors of the mean (plus a
    # small allowance for the physics' own settling, 0.02 N / 0.002 Nm)
    tol = 5 * sigma_mean + np.array([0.02] * 3 + [0.002] * 3)
    np.testing.assert_array_less(np.abs(result.bias - BIAS), tol)
    # the noise estimate is the sensor's
    np.testing.assert_allclose(result.std, p.sigma, rtol=0.2)
    # without the tare the bias is in wrench_world; with it, hands off reads zero
    raw = robot.read().wrench_world
    assert np.linalg.norm(raw[:3]) > 15.0
    tared = TaredRobot(robot, result)
    wait = _advance(robot)
    ww, ws = [], []
    for _ in range(200):
        tared.send(Command())
        wait()
        s = tared.read()
        ww.append(s.wrench_world)
        ws.append(robot.read().wrench.wrench)
    ww = np.array(ww)
    np.testing.assert_array_less(np.abs(ww.mean(axis=0)), tol + 5 * sigma_mean)
    # the spread is the sensor's noise: the tare does not add any
    assert ww[:, :3].std(axis=0).max() < 1.3 * p.force_noise_N
    # the hands-off check of the bias later: residual within noise
    res = residual(result, np.array(ws))
    np.testing.assert_array_less(np.abs(res), tol + 5 * sigma_mean)


@pytest.mark.parametrize(
    "amplitude, match",
    [(4.0, "arm moves|touching"), (1.5, "touching")],  # a push; a hand resting on the handle
)
def test_a_push_during_the_tare_is_refused(amplitude, match):
    robot = _rig()

    def push(t):  # forward with a 1 Hz sway, and some weight on the handle
        return np.array([amplitude * (1.0 + np.sin(2 * np.pi * t)), 0.0, -0.5 * amplitude])

    with pytest.raises(TareError, match=match):
        tare(robot, TareParams(), wait=_advance(robot, push))


def test_a_slow_lean_during_the_tare_is_refused():
    robot = _rig()
    t0 = robot.t

    def lean(t):  # 1 N/s more and more weight on the handle: slow, but not the sensor
        return np.array([0.0, 0.0, -1.0 * (t - t0)])

    with pytest.raises(TareError, match="touching"):
        tare(robot, TareParams(), wait=_advance(robot, lean))


class _Drifting:
    """A robot whose base keeps rolling whatever it is told (a driver that ignores zero)."""

    def __init__(self, robot):
        self.robot = robot
        self.w = robot.base.wheel_rates([0.05, 0.0, 0.0])

    @property
    def t(self):
        return self.robot.t

    def read(self):
        return self.robot.read()

    def send(self, cmd):
        self.robot.send(Command(self.w, np.zeros(7)))


def test_a_moving_robot_is_refused():
    robot = _rig()
    drifting = _Drifting(robot)
    with pytest.raises(TareError, match="base moves"):
        tare(drifting, TareParams(), wait=_advance(robot))


def test_a_silent_sensor_and_a_huge_bias_are_refused():
    robot = _rig(bias=(0.0, 0.0, 150.0, 0.0, 0.0, 0.0))
    with pytest.raises(TareError, match="f_z bias"):
        tare(robot, TareParams(duration_s=0.5), wait=_advance(robot))

    class Silent(_Drifting):
        def read(self):
            s = self.robot.read()
            s.wrench = None
            return s

        def send(self, cmd):
            self.robot.send(cmd)

    clock = iter(np.arange(0.0, 100.0, 0.01))
    with pytest.raises(TareError, match="is the sensor publishing"):
        tare(Silent(robot), TareParams(duration_s=0.5, timeout_s=1.0), wait=_advance(robot),
             clock=lambda: float(next(clock)))  # fmt: skip


def test_parameters_are_validated():
    with pytest.raises(ParameterError, match="duration_s"):
        TareParams(duration_s=0.0)
    with pytest.raises(ParameterError, match="noise_factor"):
        TareParams(noise_factor=1.0)
    with pytest.raises(ParameterError, match="timeout_s"):
        TareParams(duration_s=2.0, timeout_s=1.0)
    with pytest.raises(ParameterError, match="end_effector"):
        tool_load(None, "gripper")


def test_the_sensor_site_is_the_tool_body_frame():
    # tool_load gives the centre of mass in the sensor frame: valid because the ft_sensor site
    # sits at the tool body's origin with the body's axes
    model = WmmModel(end_effector="walker")
    site = model.mj_model.site("ft_sensor")
    assert int(site.bodyid[0]) == model.mj_model.body("tool").id
    np.testing.assert_allclose(site.pos, 0.0)
    np.testing.assert_allclose(site.quat, [1.0, 0.0, 0.0, 0.0])
    assert mujoco.mj_name2id(model.mj_model, mujoco.mjtObj.mjOBJ_BODY, "payload") >= 0
