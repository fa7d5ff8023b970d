"""The simulated lab: sensor, base execution, torque saturation, determinism, logs."""

import numpy as np
import pytest

from wmm_assist.backends.sim.robot import SimRobot
from wmm_assist.backends.sim.runner import Contact, Simulation
from wmm_assist.core.types import Command
from wmm_assist.io.recording import Recording
from wmm_assist.robot import presets
from wmm_assist.robot.mecanum import MecanumKinematics
from wmm_assist.sim.people.person import PersonOutput
from wmm_assist.sim.scene import ObjectConfig, Scene, SceneConfig
from wmm_assist.sim.sensor import SensorConfig, SimulatedFTSensor


class Hold:
    """A controller that sends a fixed command."""

    def __init__(self, cmd=None):
        self.cmd = cmd or Command()

    def step(self, dt, state):
        return self.cmd


def quiet_sensor():
    return SimulatedFTSensor(SensorConfig(force_noise_N=0.0, torque_noise_Nm=0.0))


@pytest.mark.parametrize("mass,arm_q", [(1.0, presets.COMANIP_ARM_Q), (3.0, presets.GEN3_HOME)])
def test_sensor_reads_weight_of_hanging_payload(mass, arm_q):
    scene = Scene(SceneConfig(end_effector="attachment"))
    robot = SimRobot(scene, quiet_sensor())
    sim = Simulation(robot)
    q0 = presets.q_full(arm_q)
    rec = sim.run(Hold(), 3.0, q0, schedule=[(0.0, lambda: scene.set_payload(mass))])
    fz = rec["fz"][-100:].mean()  # world frame, tool weight removed, applied-to-robot sign
    assert fz == pytest.approx(-mass * 9.81, rel=0.01)


def test_sensor_noise_latency_and_range():
    s = SimulatedFTSensor(SensorConfig(rate_hz=100.0, latency_s=0.02, force_noise_N=0.5))
    s.reset(1)
    assert s.read(0.0) is None
    s.sample(0.0, np.array([1000.0, 0, 0, 0, 0, 0]))
    assert s.read(0.01) is None  # not delivered before the latency
    out = s.read(0.02)
    assert out.out_of_range and out.wrench[0] == 500.0


def test_commanded_twist_executed_and_wheel_limits_respected():
    scene = Scene(SceneConfig(end_effector="walker"))
    robot = SimRobot(scene, quiet_sensor())
    kin = MecanumKinematics()
    wheels = kin.wheel_rates([0.3, -0.2, 0.4])
    rec = Simulation(robot).run(
        Hold(Command(wheels, np.zeros(7))), 3.0, presets.q_full(presets.WALKER_ARM_Q)
    )
    body = [rec["base_vx"][-1], rec["base_vy"][-1], rec["base_wz"][-1]]  # logged in {b}
    np.testing.assert_allclose(body, [0.3, -0.2, 0.4], atol=2e-3)
    # and the world pose integrates the body twist: speed in the world equals the body speed
    v_world = np.hypot(np.diff(rec["base_x"]), np.diff(rec["base_y"])) / np.diff(rec["t"])
    assert v_world[-1] == pytest.approx(np.hypot(0.3, -0.2), rel=0.02)
    fast = kin.wheel_rates([5.0, 0.0, 0.0])  # 65 rad/s asked, limit 13.1
    rec = Simulation(robot).run(Hold(Command(fast, np.zeros(7))), 2.0, np.zeros(10))
    v = np.hypot(rec["base_vx"], rec["base_vy"])
    limit = kin.base.wheel_speed_limit * kin.base.wheel_radius
    assert v.max() <= limit * 1.01
    # the acceleration limit: speed grows no faster than 1 m/s^2
    assert (
        np.max(np.diff(v) / np.diff(rec["t"]))
        <= kin.base.wheel_accel_limit * kin.base.wheel_radius * 1.05
    )


def test_arm_sags_and_saturates_beyond_torque_limit():
    scene = Scene(SceneConfig(end_effector="attachment"))
    robot = SimRobot(scene, quiet_sensor())
    q0 = presets.q_full(presets.COMANIP_ARM_Q)
    rec = Simulation(robot).run(Hold(), 3.0, q0, schedule=[(1.0, lambda: scene.set_payload(5.0))])
    tau2 = np.abs(rec["tau_2"])
    assert tau2.max() == pytest.approx(40.0, abs=1e-6)  # clamped at the limit
    assert abs(rec["joint_2"][-1] - q0[4]) > 0.05  # the arm sagged
    rec = Simulation(robot).run(Hold(), 2.0, q0, schedule=[(0.5, lambda: scene.set_payload(0.5))])
    assert np.abs(rec["tau_2"]).max() < 40.0
    assert abs(rec["joint_2"][-1] - q0[4]) < 0.02


class Pusher:
    """A person pushing with a constant force plus a seeded random jitter."""

    def __init__(self, f):
        self.f = np.asarray(f, float)

    def reset(self, seed):
        self.rng = np.random.default_rng(seed)

    def step(self, t, dt, state):
        from wmm_assist.sim.people.person import PersonOutput

        return PersonOutput(self.f + self.rng.normal(0, 1.0, 3), {"x": float(state.position[0])})


def run_pushed(seed):
    scene = Scene(SceneConfig(end_effector="walker"))
    robot = SimRobot(scene)
    sim = Simulation(
        robot, [Contact("user", Pusher([5.0, 0, -10.0]), "tool", ("handle_left", "handle_right"))]
    )
    kin = MecanumKinematics()
    return sim.run(
        Hold(Command(kin.wheel_rates([0.1, 0, 0]), np.zeros(7))),
        1.0,
        presets.q_full(presets.WALKER_ARM_Q),
        seed=seed,
    )


def test_same_seed_identical_logs_and_round_trip(tmp_path):
    a, b, c = run_pushed(3), run_pushed(3), run_pushed(4)
    for name in a.names:
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.array_equal(a["user_fx"], c["user_fx"])
    for fmt in ("parquet", "csv"):
        path = a.save(tmp_path / f"log.{fmt}")
        back = Recording.load(path)
        assert back == a


def test_person_force_reaches_sensor():
    rec = run_pushed(0)
    # user force (5, 0, -10) N plus noise reaches the sensor (world frame, tool weight removed)
    assert rec["fz"][20:].mean() == pytest.approx(-10.0, abs=1.0)


def test_object_scene_and_bad_config():
    scene = Scene(SceneConfig(end_effector="attachment", carried_object=ObjectConfig(mass=3.0)))
    assert scene.tool_side_mass() == pytest.approx(3.0 + 0.4, abs=1e-3)
    with pytest.raises(ValueError, match="object.mass"):
        ObjectConfig(mass=-1.0)
    with pytest.raises(ValueError, match="carried_object"):
        SceneConfig(end_effector="walker", carried_object=ObjectConfig())


class ShiftingLog:
    """A person with no force whose numeric log keys change for a while, then change back."""

    def reset(self, seed):
        self.n = 0

    def step(self, t, dt, state):
        self.n += 1
        if 50 <= self.n < 100:
            log = {"n": float(self.n), "b": 2.0, "events": ("x",) if self.n == 50 else ()}
        else:
            log = {"a": 1.0, "n": float(self.n), "flag": self.n % 2 == 0, "p": np.zeros(3)}
        return PersonOutput(np.zeros(3), log)


class CountingHold(Hold):
    """A fixed command with log signals; counts how often they are asked for."""

    calls = 0

    def signals(self):
        self.calls += 1
        return {"k": float(self.calls)}


def test_log_keeps_first_columns_when_person_keys_change():
    robot = SimRobot(Scene(SceneConfig(end_effector="walker")), quiet_sensor())
    ctrl = CountingHold()
    sim = Simulation(robot, [Contact("p", ShiftingLog(), "tool")])
    rec = sim.run(ctrl, 3.0, presets.q_full(presets.WALKER_ARM_Q))
    names = rec.names
    assert names[-7:] == ["p_fx", "p_fy", "p_fz", "p_a", "p_n", "p_flag", "ctrl_k"]
    assert "p_b" not in names and "p_p" not in names
    assert len(rec) == 300 and ctrl.calls == 300  # signals() once per tick
    np.testing.assert_array_equal(rec["ctrl_k"], np.arange(1, 301))
    np.testing.assert_array_equal(rec["p_n"], np.arange(1, 301))
    a = rec["p_a"]
    assert np.isnan(a[49:99]).all() and (a[:49] == 1.0).all() and (a[99:] == 1.0).all()
    flag = rec["p_flag"]
    assert np.isnan(flag[49:99]).all()
    np.testing.assert_array_equal(flag[99:], (np.arange(100, 301) % 2 == 0).astype(float))
    assert [e[1] for e in rec.events] == ["p:x"]


class NamedLog:
    def reset(self, seed):
        pass

    def step(self, t, dt, state):
        return PersonOutput(np.zeros(3), {"x": 7.0})


def test_log_column_named_like_a_robot_column_overwrites_it():
    robot = SimRobot(Scene(SceneConfig(end_effector="walker")), quiet_sensor())
    sim = Simulation(robot, [Contact("tool", NamedLog(), "tool")])
    rec = sim.run(Hold(), 0.5, presets.q_full(presets.WALKER_ARM_Q))
    assert rec.names.count("tool_x") == 1
    assert (rec["tool_x"] == 7.0).all()
    assert rec["tool_y"].std() >= 0.0 and np.isfinite(rec["tool_y"]).all()
