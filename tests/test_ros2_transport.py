"""The ROS 2 backend over real DDS, on the loopback interface only.

Every test writes a Cyclone DDS configuration (interface 127.0.0.1, multicast off, 127.0.0.1 the
only peer), points ``CYCLONEDDS_URI`` at it and uses a domain id no other test of this run uses.
Waits are bounded (``wait_until`` with a timeout, subprocess timeouts); no test asserts a time.
"""

from __future__ import annotations

import json
import math
import os
import struct
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

pytest.importorskip("cyclonedds", exc_type=ImportError)  # absent, or its libddsc fails

from rosbags.typesys import Stores, get_typestore  # noqa: E402

from wmm_assist.backends.ros2 import convert  # noqa: E402
from wmm_assist.backends.ros2 import messages as M  # noqa: E402
from wmm_assist.backends.ros2.config import QosConfig, Ros2Config  # noqa: E402
from wmm_assist.backends.ros2.robot import Ros2Robot, StateUnavailable  # noqa: E402
from wmm_assist.backends.ros2.transport import Node, encode, loopback_config, wait_until  # noqa: E402
from wmm_assist.core.errors import ParameterError  # noqa: E402
from wmm_assist.core.types import Command  # noqa: E402

TS = get_typestore(Stores.ROS2_HUMBLE)
RELIABLE = QosConfig("reliable", 1)
TIMEOUT = 20.0  # s, the bound on every wait (never reached when things work)


@pytest.fixture
def domain(domain_id, tmp_path, monkeypatch):
    """A fresh domain id with CYCLONEDDS_URI pointing at a loopback-only configuration (which
    also traces Cyclone's network set-up to ``tmp_path / 'dds.log'``)."""
    xml = loopback_config().replace(
        "    <Discovery>",
        "    <Tracing><Category>config</Category>"
        f"<OutputFile>{tmp_path / 'dds.log'}</OutputFile></Tracing>\n    <Discovery>",
    )
    assert "127.0.0.1" in xml and "<AllowMulticast>false</AllowMulticast>" in xml
    path = tmp_path / "cyclonedds.xml"
    path.write_text(xml)
    monkeypatch.setenv("CYCLONEDDS_URI", path.as_uri())
    return domain_id


def _pad(data: bytes) -> bytes:
    return data + b"\x00" * (-len(data) % 4)


class Capture:
    """Records the raw payloads a reader of ``msg_type`` hands to the decoder (the bytes that
    arrived over the wire)."""

    def __init__(self, monkeypatch, msg_type):
        self.payloads: list[bytes] = []
        original = msg_type.deserialize.__func__

        def deserialize(cls, data, *args, **kwargs):
            if cls is msg_type:
                self.payloads.append(bytes(data))
            return original(cls, data, *args, **kwargs)

        monkeypatch.setattr(msg_type, "deserialize", classmethod(deserialize))


def test_the_configuration_keeps_dds_on_loopback(domain, tmp_path):
    with Node(domain):
        pass
    log = (tmp_path / "dds.log").read_text()
    selected = [line for line in log.splitlines() if "selected interfaces:" in line]
    assert selected and all("lo " in line or "lo0 " in line for line in selected)
    assert all(line.count("index") == 1 for line in selected)  # one interface only
    assert "ownip: udp/127.0.0.1" in log
    assert "AllowMulticast/#text: false" in log


def test_round_trip_in_one_process_with_wire_bytes_equal_to_rosbags(domain, monkeypatch):
    capture = Capture(monkeypatch, M.JointState)
    names = ["joint_1", "j\u00e9", ""]
    msg = M.JointState(
        header=M.Header(stamp=M.Time(sec=12, nanosec=345), frame_id="base_link"),
        name=names,
        position=[1.5, -0.0, math.nan],
        velocity=[],
        effort=[math.inf, 2.0**-1074, -1e300],
    )
    with Node(domain) as a, Node(domain) as b:
        writer = a.writer("/joint_states", M.JointState, RELIABLE)
        reader = b.reader("/joint_states", M.JointState, QosConfig("best_effort", 1))
        assert wait_until(lambda: writer.matched() and reader.matched(), TIMEOUT)
        got: list = []

        def arrived():
            writer.publish(msg)
            got.extend(reader.poll())
            return bool(got)

        assert wait_until(arrived, TIMEOUT)
    theirs = TS.types["sensor_msgs/msg/JointState"](
        header=TS.types["std_msgs/msg/Header"](
            stamp=TS.types["builtin_interfaces/msg/Time"](sec=12, nanosec=345),
            frame_id="base_link",
        ),
        name=names,
        position=np.array(msg.position),
        velocity=np.array([], dtype=float),
        effort=np.array(msg.effort),
    )
    reference = _pad(bytes(TS.serialize_cdr(theirs, "sensor_msgs/msg/JointState")))
    assert capture.payloads and all(p == reference for p in capture.payloads)
    assert encode(got[0]) == reference  # NaN and the subnormal kept bit for bit


def test_every_used_topic_type_crosses_dds(domain):
    """One message of each type the backend publishes or subscribes, over real DDS."""
    samples = {
        "/joint_states": convert.joint_state(1.25, ["a", "b"], [1, 2], [3, 4], []),
        "/odom": convert.odometry(2.5, [1.0, -2.0, 0.5], [0.1, 0.2, 0.3]),
        "/ft_sensor/wrench": convert.wrench_stamped(3.75, [1, 2, 3, 4, 5, 6], "ft_sensor"),
        "/cmd_vel": convert.planar_twist([0.1, -0.2, 0.3]),
        "/forward_velocity_controller/commands": convert.joint_rates(np.arange(7.0)),
    }
    with Node(domain) as a, Node(domain) as b:
        pairs = [
            (a.writer(t, type(m), RELIABLE), b.reader(t, type(m), RELIABLE), m)
            for t, m in samples.items()
        ]
        for writer, reader, msg in pairs:
            got: list = []

            def arrived(writer=writer, reader=reader, msg=msg, got=got):
                writer.publish(msg)
                got.extend(reader.poll())
                return bool(got)

            assert wait_until(arrived, TIMEOUT), writer.ros_topic
            assert got[0] == msg


def test_robot_reads_newest_valid_messages_and_drops_bad_ones(domain):
    cfg = Ros2Config(domain_id=domain)
    names = cfg.arm_joint_names
    with Node(domain) as drv:
        js = drv.writer("/joint_states", M.JointState, RELIABLE)
        odom = drv.writer("/odom", M.Odometry, RELIABLE)
        ft = drv.writer("/ft_sensor/wrench", M.WrenchStamped, RELIABLE)
        robot = Ros2Robot(cfg)
        try:
            with pytest.raises(StateUnavailable, match="/joint_states"):
                robot.read()
            assert wait_until(lambda: robot.matched()["wrench"] and ft.matched(), TIMEOUT)
            q_arm = np.array([0.1, 0.4, -0.2, 1.6, 0.3, 0.9, -0.5])
            dq_arm = np.array([0.01, -0.02, 0.03, 0.0, 0.05, -0.06, 0.07])
            # reversed order and an extra joint: picked by name
            order = [*reversed(range(7))]
            good_js = convert.joint_state(
                10.0,
                [names[i] for i in order] + ["gripper"],
                [*q_arm[order], 9.0],
                [*dq_arm[order], 9.0],
                [*(-q_arm[order]), 9.0],
            )
            bad_js = convert.joint_state(11.0, names[:6], q_arm[:6], dq_arm[:6], [])
            yaw = 0.7
            twist = np.array([0.2, -0.1, 0.3])
            good_odom = convert.odometry(10.0, [1.0, 2.0, yaw], twist)
            bad_odom = convert.odometry(11.0, [5.0, 5.0, 0.0], [0, 0, 0], frame_id="map")
            w = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3])
            good_ft = convert.wrench_stamped(10.0, w, "ft_sensor")
            bad_ft = convert.wrench_stamped(11.0, 2 * w, "tool0")

            def received_good():
                for writer, m in ((js, good_js), (odom, good_odom), (ft, good_ft)):
                    writer.publish(m)
                return robot.ready() and set(robot.stamps().values()) == {10.0}

            assert wait_until(received_good, TIMEOUT)

            def dropped_bad():  # newer but invalid: counted, and the older valid ones kept
                for writer, m in ((js, bad_js), (odom, bad_odom), (ft, bad_ft)):
                    writer.publish(m)
                robot.poll()
                return min(robot.dropped.values()) > 0

            assert wait_until(dropped_bad, TIMEOUT)
            s = robot.read()
            np.testing.assert_array_equal(s.q, [1.0, 2.0, yaw, *q_arm])
            c, sn = math.cos(yaw), math.sin(yaw)
            world = [c * twist[0] - sn * twist[1], sn * twist[0] + c * twist[1], twist[2]]
            np.testing.assert_allclose(s.q_dot, [*world, *dq_arm], atol=1e-15)
            np.testing.assert_array_equal(s.arm_torque, -q_arm)
            # the wheel rates realise the odometry twist (forward kinematics gives it back)
            np.testing.assert_allclose(
                robot.kinematics.body_twist(s.wheel_rates), twist, atol=1e-12
            )
            assert s.wrench.stamp == 10.0 and not s.wrench.out_of_range
            np.testing.assert_array_equal(s.wrench.wrench, w)
            assert robot.stamps() == {"joint_states": 10.0, "odometry": 10.0, "wrench": 10.0}
            # tool pose and velocity from the model at q, q_dot
            pos, rot = robot.model.fk(s.q, "tool")
            np.testing.assert_allclose(s.tool_pos, pos)
            np.testing.assert_allclose(s.tool_rot, rot)
            np.testing.assert_allclose(s.tool_vel, robot.model.jacobian_q(s.q) @ s.q_dot)
            # a NaN and an out-of-range wrench reach the caller flagged, for the safety layer
            nan_ft = convert.wrench_stamped(12.0, [math.nan, 0, 0, 0, 0, 0], "ft_sensor")
            big_ft = convert.wrench_stamped(13.0, [0, 0, 900.0, 0, 0, 0], "ft_sensor")
            ft.publish(nan_ft)
            assert wait_until(lambda: robot.poll() or robot.stamps()["wrench"] == 12.0, TIMEOUT)
            assert np.isnan(robot.read().wrench.wrench[0])
            ft.publish(big_ft)
            assert wait_until(lambda: robot.poll() or robot.stamps()["wrench"] == 13.0, TIMEOUT)
            assert robot.read().wrench.out_of_range
        finally:
            robot.close(stop=False)


def test_send_publishes_the_forward_kinematics_twist_and_the_arm_rates(domain):
    cfg = Ros2Config(domain_id=domain)
    with Node(domain) as drv:
        twists = drv.reader("/cmd_vel", M.Twist, RELIABLE)
        rates = drv.reader("/forward_velocity_controller/commands", M.Float64MultiArray, RELIABLE)
        robot = Ros2Robot(cfg)
        try:
            assert wait_until(lambda: robot.matched()["base_command"] and rates.matched(), TIMEOUT)
            kin = robot.kinematics
            wheels = kin.wheel_rates([0.3, -0.1, 0.2])
            arm = np.linspace(-0.5, 0.5, 7)
            got_t: list = []
            got_r: list = []

            def arrived():
                robot.send(Command(wheels, arm))
                got_t.extend(twists.poll())
                got_r.extend(rates.poll())
                return bool(got_t and got_r)

            assert wait_until(arrived, TIMEOUT)
            t = got_t[-1]
            np.testing.assert_allclose([t.linear.x, t.linear.y, t.angular.z], [0.3, -0.1, 0.2])
            assert (t.linear.z, t.angular.x, t.angular.y) == (0.0, 0.0, 0.0)
            assert got_r[-1].data == arm.tolist()
            # too fast: scaled uniformly to the limits (direction kept)
            limit = robot.model.spec.base.wheel_speed_limit
            got_t.clear()
            got_r.clear()
            wheels, arm = 10 * limit * np.array([1.0, 1.0, 1.0, 1.0]), np.full(7, 100.0)
            assert wait_until(arrived, TIMEOUT)
            t = got_t[-1]
            np.testing.assert_allclose(t.linear.x, limit * kin.base.wheel_radius)
            sent = np.array(got_r[-1].data)
            assert max(abs(sent) / robot._arm_limits) == pytest.approx(1.0)
            np.testing.assert_allclose(sent / sent[0], np.ones(7))
            # NaN: refused, nothing published
            n_before = robot._twist.sent
            with pytest.raises(ParameterError, match="command.arm_rates"):
                robot.send(Command(np.zeros(4), np.array([0, 0, math.nan, 0, 0, 0, 0])))
            assert robot._twist.sent == n_before
        finally:
            robot.close(stop=False)


# -- the served simulator --------------------------------------------------------------------
def _sim_robot(noise: bool):
    from wmm_assist.backends.sim import SimRobot
    from wmm_assist.sim.scene import Scene
    from wmm_assist.sim.sensor import SensorConfig, SimulatedFTSensor

    scene = Scene()
    sensor = SimulatedFTSensor(
        SensorConfig() if noise else SensorConfig(force_noise_N=0.0, torque_noise_Nm=0.0),
        scene.config.spec.sensor,
    )
    return SimRobot(scene, sensor)


Q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 1.5, 0.0, 1.0, 0.0])


def test_served_sim_in_process_state_push_and_watchdog(domain):
    from wmm_assist.backends.ros2.serve import ServeConfig, serve_sim

    cfg = Ros2Config(domain_id=domain)
    sim = _sim_robot(noise=False)
    push = np.array([10.0, 0.0, 0.0])  # N, world frame, on the left handle

    def hook(robot, t, dt):
        robot.apply_force("handle_left", push)

    stop = threading.Event()
    out: dict = {}
    server = threading.Thread(
        target=lambda: out.update(
            stats=serve_sim(sim, cfg, ServeConfig(), q0=Q0, contacts=[hook], stop=stop)
        )
    )
    server.start()
    robot = Ros2Robot(cfg)
    try:
        assert robot.wait_until_ready(TIMEOUT)
        # at rest with the push: the compensated wrench is the push (static equilibrium)
        assert wait_until(
            lambda: robot.read().wrench is not None and robot.read().q[0] != 0, TIMEOUT
        )
        assert wait_until(lambda: abs(robot.read().wrench_world[0] - push[0]) < 0.5, TIMEOUT)
        s = robot.read()
        np.testing.assert_allclose(s.wrench_world[:3], push, atol=0.5)
        ref = sim.read()  # the simulator's own view at (nearly) the same instant
        np.testing.assert_allclose(s.q[3:], ref.q[3:], atol=1e-3)
        np.testing.assert_allclose(s.tool_pos, ref.tool_pos, atol=1e-3)
        np.testing.assert_allclose(s.sensor_rot, ref.sensor_rot, atol=1e-3)
        # drive: base forward, joint 1 positive
        kin = robot.kinematics
        cmd = Command(kin.wheel_rates([0.2, 0.0, 0.0]), np.array([0.2, 0, 0, 0, 0, 0, 0]))
        q1_start = s.q[3]

        def moving():
            robot.send(cmd)
            st = robot.read()
            return st.q_dot[0] > 0.15 and st.q[3] > q1_start + 0.01

        assert wait_until(moving, TIMEOUT, period=0.01)
        # no more commands: the watchdog stops the base and the arm
        assert wait_until(lambda: abs(robot.read().q_dot[0]) < 1e-3, TIMEOUT)
        assert wait_until(lambda: abs(robot.read().q_dot[3]) < 1e-3, TIMEOUT)
    finally:
        stop.set()
        server.join(TIMEOUT)
        robot.close(stop=False)
    assert not server.is_alive()
    stats = out["stats"]
    assert stats.watchdog_trips["base_command"] >= 1 and stats.watchdog_trips["arm_command"] >= 1
    assert any("watchdog:timeout" in e for _, e, _ in stats.events)
    assert stats.received["base_command"] > 0 and stats.dropped == {
        "base_command": 0,
        "arm_command": 0,
    }


SERVER = textwrap.dedent(
    """
    import json, sys, pathlib
    import numpy as np
    from wmm_assist.backends.ros2 import Ros2Config, ServeConfig, serve_sim
    from wmm_assist.backends.sim import SimRobot
    from wmm_assist.sim.scene import Scene

    domain, stop_file = int(sys.argv[1]), pathlib.Path(sys.argv[2])
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 1.5, 0.0, 1.0, 0.0])
    stats = serve_sim(
        SimRobot(Scene()),
        Ros2Config(domain_id=domain),
        ServeConfig(duration_s=60.0),
        q0=q0,
        stop=stop_file.exists,
    )
    print(json.dumps({"trips": stats.watchdog_trips, "received": stats.received,
                      "published": stats.published}))
    """
)


def test_served_sim_in_another_process(domain, tmp_path, monkeypatch):
    capture = Capture(monkeypatch, M.JointState)
    stop_file = tmp_path / "stop"
    server = subprocess.Popen(
        [sys.executable, "-c", SERVER, str(domain), str(stop_file)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
    )
    robot = Ros2Robot(Ros2Config(domain_id=domain))
    try:
        assert robot.wait_until_ready(60.0), "the served simulator did not come up"
        s = robot.read()
        np.testing.assert_allclose(s.q[3:], Q0[3:], atol=1e-3)
        kin = robot.kinematics
        cmd = Command(kin.wheel_rates([0.0, 0.15, 0.0]), np.zeros(7))

        def moving():
            robot.send(cmd)
            return robot.read().q_dot[1] > 0.1

        assert wait_until(moving, TIMEOUT, period=0.01)
        assert wait_until(lambda: abs(robot.read().q_dot[1]) < 1e-3, TIMEOUT)
        assert robot.read().q[1] > 0.01
    finally:
        stop_file.touch()
        try:
            out, err = server.communicate(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            server.kill()
            out, err = server.communicate()
        robot.close(stop=False)
    assert server.returncode == 0, err
    stats = json.loads(out.strip().splitlines()[-1])
    assert stats["trips"]["base_command"] >= 1
    assert stats["received"]["base_command"] > 0
    # what came over the wire from the other process is what rosbags makes of its content
    assert capture.payloads
    for payload in capture.payloads[-5:]:
        decoded = TS.deserialize_cdr(payload, "sensor_msgs/msg/JointState")
        assert _pad(bytes(TS.serialize_cdr(decoded, "sensor_msgs/msg/JointState"))) == payload
        assert list(decoded.name) == list(Ros2Config().arm_joint_names)
        assert struct.unpack_from("<I", payload, 4)[0] == decoded.header.stamp.sec
