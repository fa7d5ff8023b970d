"""ROS bag import: the test writes ROS 1 and ROS 2 bags with rosbags, then reads the values back."""

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

from wmm_assist.core.errors import ParameterError, RecordingError
from wmm_assist.io.recording_files import load_recording
from wmm_assist.io.rosbag_import import GEN3_JOINT_NAMES, import_bag

T0 = 1_700_000_000 * 10**9  # an epoch-like start, ns
WRENCH_DT = 10_000_000  # 100 Hz
N_WRENCH = 101  # 0 .. 1 s


class BagWriter:
    """Just enough of a ROS 1 / ROS 2 bag writer for these tests."""

    def __init__(self, path, kind):
        self.ros1 = kind == "ros1"
        self.ts = get_typestore(Stores.ROS1_NOETIC if self.ros1 else Stores.ROS2_HUMBLE)
        if self.ros1:
            self.writer = Writer1(path)
        else:
            plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
            self.writer = Writer2(path, version=9, storage_plugin=plugin)
        self.conns = {}

    def __enter__(self):
        self.writer.open()
        return self

    def __exit__(self, *exc):
        self.writer.close()

    def msg(self, msgtype, /, **kw):
        return self.ts.types[msgtype](**kw)

    def header(self, stamp_ns, frame):
        stamp = self.msg(
            "builtin_interfaces/msg/Time", sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9
        )
        extra = {"seq": 0} if self.ros1 else {}
        return self.msg("std_msgs/msg/Header", stamp=stamp, frame_id=frame, **extra)

    def vec(self, x=0.0, y=0.0, z=0.0):
        return self.msg("geometry_msgs/msg/Vector3", x=float(x), y=float(y), z=float(z))

    def write(self, topic, msgtype, log_ns, message):
        if topic not in self.conns:
            self.conns[topic] = self.writer.add_connection(topic, msgtype, typestore=self.ts)
        ser = self.ts.serialize_ros1 if self.ros1 else self.ts.serialize_cdr
        self.writer.write(self.conns[topic], log_ns, ser(message, msgtype))

    def wrench(self, topic, stamp_ns, f, tq, log_ns=None):
        w = self.msg("geometry_msgs/msg/Wrench", force=self.vec(*f), torque=self.vec(*tq))
        m = self.msg(
            "geometry_msgs/msg/WrenchStamped", header=self.header(stamp_ns, "ft"), wrench=w
        )
        self.write(topic, m.__msgtype__, stamp_ns + 1000 if log_ns is None else log_ns, m)

    def quat(self, q_xyzw):
        x, y, z, w = (float(v) for v in q_xyzw)
        return self.msg("geometry_msgs/msg/Quaternion", x=x, y=y, z=z, w=w)

    def odom(self, topic, stamp_ns, xy, q_xyzw, twist):
        p = self.msg("geometry_msgs/msg/Point", x=float(xy[0]), y=float(xy[1]), z=0.0)
        pose = self.msg("geometry_msgs/msg/Pose", position=p, orientation=self.quat(q_xyzw))
        tw = self.msg(
            "geometry_msgs/msg/Twist",
            linear=self.vec(twist[0], twist[1]),
            angular=self.vec(z=twist[2]),
        )
        m = self.msg(
            "nav_msgs/msg/Odometry",
            header=self.header(stamp_ns, "odom"),
            child_frame_id="base_link",
            pose=self.msg(
                "geometry_msgs/msg/PoseWithCovariance", pose=pose, covariance=np.zeros(36)
            ),
            twist=self.msg(
                "geometry_msgs/msg/TwistWithCovariance", twist=tw, covariance=np.zeros(36)
            ),
        )
        self.write(topic, m.__msgtype__, stamp_ns + 2000, m)

    def joints(self, topic, stamp_ns, names, positions):
        n = len(names)
        m = self.msg(
            "sensor_msgs/msg/JointState",
            header=self.header(stamp_ns, ""),
            name=list(names),
            position=np.ascontiguousarray(positions, dtype=float),
            velocity=np.zeros(n),
            effort=np.zeros(n),
        )
        self.write(topic, m.__msgtype__, stamp_ns + 3000, m)

    def pose(self, topic, stamp_ns, xyz, q_xyzw):
        p = self.msg("geometry_msgs/msg/Point", x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))
        pose = self.msg("geometry_msgs/msg/Pose", position=p, orientation=self.quat(q_xyzw))
        m = self.msg(
            "geometry_msgs/msg/PoseStamped", header=self.header(stamp_ns, "world"), pose=pose
        )
        self.write(topic, m.__msgtype__, stamp_ns + 4000, m)


def yaw_of(t):
    return 3.0 + 1.5 * t  # crosses +pi at t ~ 0.09 s, so the stored yaw wraps


def joint_pos(t):
    return np.array([0.1 * (i + 1) + (i - 3) * 0.2 * t for i in range(7)])


def write_lab_bag(path, kind, odom_start=-0.1, odom_end=1.1):
    """Wrench at 100 Hz over 0..1 s; odometry at 20 Hz and joints at 40 Hz spanning it."""
    with BagWriter(path, kind) as bag:
        for k in range(N_WRENCH):
            s = T0 + k * WRENCH_DT
            bag.wrench("/wrench", s, (k, -k, 10.0 + 0.5 * k), (0.01 * k, 0.0, -0.02 * k))
        for t in np.arange(odom_start, odom_end + 1e-9, 0.05):
            q = Rotation.from_euler("z", yaw_of(t)).as_quat()  # wraps into (-pi, pi]
            bag.odom("/odom", T0 + round(t * 1e9), (0.5 * t, -0.2 * t), q, (0.5, -0.2, 1.5))
        names = list(GEN3_JOINT_NAMES)[::-1]  # a different order than joint_names
        for t in np.arange(-0.1, 1.1 + 1e-9, 0.025):
            pos = joint_pos(t)[::-1]
            bag.joints("/joint_states", T0 + round(t * 1e9), names, pos)
            # a gripper publishing on the same topic: skipped
            bag.joints("/joint_states", T0 + round(t * 1e9) + 5, ["finger_joint"], [0.3])
    return path


KINDS = ["ros1", "sqlite3", "mcap"]


def _path(tmp_path, kind):
    return tmp_path / ("lab.bag" if kind == "ros1" else f"lab_{kind}")


@pytest.mark.parametrize("kind", KINDS)
def test_reads_back_the_values_written(tmp_path, kind):
    path = write_lab_bag(_path(tmp_path, kind), kind)
    rec = import_bag(path)
    k = np.arange(N_WRENCH)
    t = k * WRENCH_DT * 1e-9
    np.testing.assert_allclose(rec["t"], t, rtol=0, atol=1e-12)
    # the reference topic's values are copied exactly
    np.testing.assert_array_equal(rec["fx"], k.astype(float))
    np.testing.assert_array_equal(rec["fy"], -k.astype(float))
    np.testing.assert_array_equal(rec["fz"], 10.0 + 0.5 * k)
    np.testing.assert_array_equal(rec["tz"], -0.02 * k)
    # the others are linear in t, so linear interpolation is exact (to rounding)
    np.testing.assert_allclose(rec["base_x"], 0.5 * t, atol=1e-9)
    np.testing.assert_allclose(rec["base_y"], -0.2 * t, atol=1e-9)
    np.testing.assert_allclose(rec["base_yaw"] - rec["base_yaw"][0], 1.5 * t, atol=1e-9)
    assert abs(np.remainder(rec["base_yaw"][0] - 3.0 + np.pi, 2 * np.pi) - np.pi) < 1e-9
    np.testing.assert_allclose(rec["base_vx"], 0.5)
    np.testing.assert_allclose(rec["base_wz"], 1.5)
    expected = np.array([joint_pos(x) for x in t])
    for i in range(7):
        np.testing.assert_allclose(rec[f"joint_{i + 1}"], expected[:, i], atol=1e-9)
    src = rec.metadata["source"]
    assert src["path"] == str(path)
    assert src["format"] == ("ROS 1" if kind == "ros1" else "ROS 2")
    assert src["topics"] == {"wrench": "/wrench", "joints": "/joint_states", "odom": "/odom"}
    assert src["reference_topic"] == "/wrench"
    assert src["t0_ns"] == T0
    # every gripper message was skipped, every arm message used
    assert src["joint_messages_skipped"] == src["message_counts"]["/joint_states"] == 49
    assert src["frames"]["/wrench"] == "ft" and src["odom_child_frame"] == "base_link"
    assert src["cropped_rows"] == {"start": 0, "end": 0}


def test_ros2_storage_file_directly(tmp_path):
    folder = write_lab_bag(tmp_path / "lab", "mcap")
    (mcap,) = folder.glob("*.mcap")
    a, b = import_bag(folder), import_bag(mcap)
    for n in a.names:
        np.testing.assert_array_equal(a[n], b[n])


def test_yaw_agrees_with_scipy_for_tilted_orientations(tmp_path):
    rng = np.random.default_rng(7)
    rot = Rotation.from_euler(
        "ZYX", np.column_stack([rng.uniform(-3, 3, 12), rng.uniform(-0.4, 0.4, (12, 2))])
    )
    path = tmp_path / "tilt.bag"
    with BagWriter(path, "ros1") as bag:
        for i, q in enumerate(rot.as_quat()):
            bag.odom("/odom", T0 + i * 10**8, (0.0, 0.0), q, (0, 0, 0))
    rec = import_bag(path, wrench_topic=None, joint_topic=None)
    assert rec.metadata["source"]["reference_topic"] == "/odom"
    want = np.unwrap(rot.as_euler("ZYX")[:, 0])
    np.testing.assert_allclose(rec["base_yaw"], want, atol=1e-12)


def test_tool_pose_quaternion_sign_is_made_continuous(tmp_path):
    path = tmp_path / "pose"
    with BagWriter(path, "sqlite3") as bag:
        for k in range(N_WRENCH):
            bag.wrench("/wrench", T0 + k * WRENCH_DT, (0, 0, 0), (0, 0, 0))
        for j, t in enumerate(np.arange(0.0, 1.0 + 1e-9, 0.1)):
            q = Rotation.from_euler("x", 0.5 * t).as_quat() * (-1) ** j  # alternating sign
            bag.pose("/tool", T0 + round(t * 1e9), (t, 2 * t, 0.5), q)
    rec = import_bag(path, joint_topic=None, odom_topic=None, tool_pose_topic="/tool")
    q = rec.stack(["tool_qw", "tool_qx", "tool_qy", "tool_qz"])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert np.all(np.sum(q[1:] * q[:-1], axis=1) > 0.99)  # no sign jumps
    angle = Rotation.from_quat(q[:, [1, 2, 3, 0]]).magnitude()
    np.testing.assert_allclose(angle, 0.5 * rec["t"], atol=2e-3)  # nlerp ~ slerp
    np.testing.assert_allclose(rec["tool_y"], 2 * rec["t"], atol=1e-9)


def test_missing_topic_names_it_and_lists_present(tmp_path):
    path = write_lab_bag(tmp_path / "lab.bag", "ros1")
    with pytest.raises(RecordingError) as err:
        import_bag(path, odom_topic="/base/odom")
    msg = str(err.value)
    assert "has no topic '/base/odom' (pass odom_topic=None to skip it" in msg
    assert "/joint_states (sensor_msgs/msg/JointState)" in msg
    assert "/wrench (geometry_msgs/msg/WrenchStamped)" in msg


def test_wrong_message_type(tmp_path):
    path = write_lab_bag(tmp_path / "lab.bag", "ros1")
    with pytest.raises(RecordingError, match="topic '/odom' holds nav_msgs/msg/Odometry, expected"):
        import_bag(path, wrench_topic="/odom", odom_topic=None)


def test_missing_joint_names(tmp_path):
    path = write_lab_bag(tmp_path / "lab.bag", "ros1")
    with pytest.raises(
        RecordingError,
        match=r"^bag .*lab\.bag: topic '/joint_states': a JointState message lacks joints "
        r"\['shoulder'\]",
    ):
        import_bag(path, joint_names=["joint_1", "shoulder"])
    with pytest.raises(RecordingError, match="no messages holding .'elbow'.; names seen: .'finger"):
        import_bag(path, joint_names=["elbow"])
    with pytest.raises(ParameterError, match="joint_names"):
        import_bag(path, joint_names=[f"j{i}" for i in range(8)])


def test_crop_and_nan_outside_other_topics(tmp_path):
    path = write_lab_bag(tmp_path / "late.bag", "ros1", odom_start=0.2, odom_end=0.9)
    rec = import_bag(path)
    assert rec.metadata["source"]["cropped_rows"] == {"start": 20, "end": 10}
    assert len(rec) == N_WRENCH - 30
    assert rec["t"][0] == 0.0 and rec.metadata["source"]["t0_ns"] == T0 + 20 * WRENCH_DT
    np.testing.assert_array_equal(rec["fx"], np.arange(20, 91, dtype=float))
    np.testing.assert_allclose(rec["base_x"], 0.5 * (rec["t"] + 0.2), atol=1e-9)
    full = import_bag(path, outside="nan")
    assert len(full) == N_WRENCH
    assert np.isnan(full["base_x"][:20]).all() and np.isnan(full["base_x"][91:]).all()
    assert np.isfinite(full["base_x"][20:91]).all()


def test_no_overlap(tmp_path):
    path = write_lab_bag(tmp_path / "apart.bag", "ros1", odom_start=2.0, odom_end=3.0)
    with pytest.raises(RecordingError, match="do not overlap in time"):
        import_bag(path)


def test_clock_choice_and_zero_header_stamps(tmp_path):
    path = tmp_path / "clock.bag"
    with BagWriter(path, "ros1") as bag:
        for k in range(5):
            # header stamps unset (0); receive times 20 ms apart
            bag.wrench("/wrench", 0, (k, 0, 0), (0, 0, 0), log_ns=T0 + k * 20_000_000)
    rec = import_bag(path, joint_topic=None, odom_topic=None)
    np.testing.assert_allclose(rec["t"], 0.02 * np.arange(5), atol=1e-12)
    assert rec.metadata["source"]["clock"]["/wrench"].startswith("bag (header stamps are all zero")
    path2 = tmp_path / "clock2.bag"
    with BagWriter(path2, "ros1") as bag:
        for k in range(5):
            bag.wrench(
                "/wrench", T0 + k * 10**7, (k, 0, 0), (0, 0, 0), log_ns=T0 + 5 + k * 3 * 10**7
            )
    np.testing.assert_allclose(
        import_bag(path2, joint_topic=None, odom_topic=None, clock="bag")["t"], 0.03 * np.arange(5)
    )


def test_duplicate_stamps_are_refused(tmp_path):
    path = tmp_path / "dup.bag"
    with BagWriter(path, "ros1") as bag:
        for k in range(4):
            bag.wrench("/wrench", T0 + (k // 2) * 10**7, (k, 0, 0), (0, 0, 0))
    with pytest.raises(
        RecordingError, match="topic '/wrench' has 2 messages repeating an earlier stamp"
    ):
        import_bag(path, joint_topic=None, odom_topic=None)


def test_missing_and_unreadable_bags(tmp_path):
    with pytest.raises(RecordingError, match=r"nothing\.bag does not exist"):
        import_bag(tmp_path / "nothing.bag")
    bad = tmp_path / "broken.bag"
    bad.write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 50)
    with pytest.raises(RecordingError, match=r"broken\.bag is not readable"):
        import_bag(bad)


def test_imported_recording_saves_and_loads(tmp_path):
    rec = import_bag(write_lab_bag(tmp_path / "lab.bag", "ros1"))
    back = load_recording(rec.save(tmp_path / "lab.parquet"))
    assert back == rec


def write_wrench_only_bag(path, kind="ros1", topic="/wrench"):
    with BagWriter(path, kind) as w:
        for i in range(N_WRENCH):
            w.wrench(topic, T0 + i * WRENCH_DT, (float(i), 0.0, -1.0), (0.0, 0.0, 0.1))
    return path


@pytest.mark.parametrize("kind", ["ros1", "mcap"])
def test_absent_optional_topics_are_skipped_with_a_notice(tmp_path, kind):
    path = write_wrench_only_bag(tmp_path / ("w.bag" if kind == "ros1" else "w"), kind)
    rec = import_bag(path, optional=("/joint_states", "/odom"))
    assert rec.names == ["t", "fx", "fy", "fz", "tx", "ty", "tz"]
    np.testing.assert_allclose(rec["t"], np.arange(N_WRENCH) * WRENCH_DT * 1e-9, atol=1e-12)
    assert rec["fx"].tolist() == [float(i) for i in range(N_WRENCH)]
    src = rec.metadata["source"]
    assert sorted(src["skipped_topics"]) == ["/joint_states", "/odom"]
    for notice in src["skipped_topics"].values():
        assert "/wrench (geometry_msgs/msg/WrenchStamped)" in notice
    assert src["topics"] == {"wrench": "/wrench"} and src["reference_topic"] == "/wrench"
    # a topic that is not optional is still an error, with the Python hint
    with pytest.raises(RecordingError, match="pass odom_topic=None to skip it"):
        import_bag(path, optional=("/joint_states",))


def test_reference_falls_back_to_the_first_topic_present(tmp_path):
    path = write_wrench_only_bag(tmp_path / "w.bag", topic="/ft")
    rec = import_bag(path, optional=("/wrench", "/joint_states", "/odom"), wrench_topic="/ft")
    assert rec.metadata["source"]["reference_topic"] == "/ft"
    with pytest.raises(RecordingError, match="has none of the topics") as err:
        import_bag(path, optional=("/wrench", "/joint_states", "/odom"))
    assert "/ft (geometry_msgs/msg/WrenchStamped)" in str(err.value)


def _cli(*args):
    from wmm_assist import cli

    with pytest.raises(SystemExit) as exc:
        cli.main([str(a) for a in args])
    return exc.value.code or 0


def test_cli_imports_a_wrench_only_bag_and_speaks_cli_words(tmp_path, capsys):
    path = write_wrench_only_bag(tmp_path / "w.bag")
    out = tmp_path / "r.csv"
    code = _cli("import-bag", path, "--out", out)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "notice: topic /joint_states not in the bag, skipped" in captured.err
    assert "notice: topic /odom not in the bag" in captured.err
    assert load_recording(out)["fx"].tolist() == [float(i) for i in range(N_WRENCH)]
    # a topic named on the command line must be there; the hint is in the CLI's words
    code = _cli("import-bag", path, "--out", tmp_path / "r2.csv", "--odom-topic", "/base/odom")
    err = capsys.readouterr().err
    assert code == RecordingError.exit_code
    assert "pass --odom-topic '' to skip it" in err and "odom_topic=None" not in err
    assert "/wrench (geometry_msgs/msg/WrenchStamped)" in err
    assert not (tmp_path / "r2.csv").exists()
