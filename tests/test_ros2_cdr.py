"""Byte-level interoperability of the ROS 2 backend's messages with rosbags' ROS 2 CDR codec.

For every message type: the payload the backend hands to DDS (:func:`encode`) is rosbags'
``serialize_cdr`` of the same message plus the zero padding to a multiple of 4 that DDS puts in
the RTPS payload; rosbags' bytes decode to the same message (floats compared bit for bit, NaN
payloads included); and rosbags decodes the backend's bytes, padding included.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

pytest.importorskip("cyclonedds", exc_type=ImportError)  # absent, or its libddsc fails
pytest.importorskip("rosbags")

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from wmm_assist.backends.ros2 import convert  # noqa: E402
from wmm_assist.backends.ros2 import messages as M  # noqa: E402
from wmm_assist.backends.ros2.config import dds_topic_name  # noqa: E402
from wmm_assist.backends.ros2.transport import CDR_LE_HEADER, decode, encode  # noqa: E402
from wmm_assist.core.errors import ParameterError  # noqa: E402

TS = get_typestore(Stores.ROS2_HUMBLE)

# -- strategies: one random content, built as ours and as rosbags' ----------------------------
#: any 64-bit pattern as a double (NaNs with payloads, infinities, subnormals, -0.0)
any_double = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(0, 2**64 - 1).map(lambda i: struct.unpack("<d", struct.pack("<Q", i))[0]),
)
ros_text = st.text(
    alphabet=st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)), max_size=12
)
int32 = st.integers(-(2**31), 2**31 - 1)
uint32 = st.integers(0, 2**32 - 1)


def doubles(max_size=8):
    return st.lists(any_double, max_size=max_size)


def _rb(ros_type: str, /, **kw):
    return TS.types[ros_type](**kw)


def _arr(values):
    return np.array(values, dtype=np.float64)


@st.composite
def time_pair(draw):
    sec, nanosec = draw(int32), draw(uint32)
    return M.Time(sec=sec, nanosec=nanosec), _rb(
        "builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec
    )


@st.composite
def header_pair(draw):
    t, rt = draw(time_pair())
    frame = draw(ros_text)
    return M.Header(stamp=t, frame_id=frame), _rb("std_msgs/msg/Header", stamp=rt, frame_id=frame)


@st.composite
def joint_state_pair(draw):
    h, rh = draw(header_pair())
    names = draw(st.lists(ros_text, max_size=5))
    pos, vel, eff = draw(doubles()), draw(doubles()), draw(doubles())
    ours = M.JointState(header=h, name=names, position=pos, velocity=vel, effort=eff)
    theirs = _rb(
        "sensor_msgs/msg/JointState",
        header=rh,
        name=list(names),
        position=_arr(pos),
        velocity=_arr(vel),
        effort=_arr(eff),
    )
    return ours, theirs


@st.composite
def vector3_pair(draw, kind="Vector3"):
    x, y, z = draw(any_double), draw(any_double), draw(any_double)
    return getattr(M, kind)(x=x, y=y, z=z), _rb(f"geometry_msgs/msg/{kind}", x=x, y=y, z=z)


@st.composite
def wrench_pair(draw):
    (f, rf), (t, rt) = draw(vector3_pair()), draw(vector3_pair())
    return M.Wrench(force=f, torque=t), _rb("geometry_msgs/msg/Wrench", force=rf, torque=rt)


@st.composite
def wrench_stamped_pair(draw):
    (h, rh), (w, rw) = draw(header_pair()), draw(wrench_pair())
    return M.WrenchStamped(header=h, wrench=w), _rb(
        "geometry_msgs/msg/WrenchStamped", header=rh, wrench=rw
    )


@st.composite
def quaternion_pair(draw):
    x, y, z, w = (draw(any_double) for _ in range(4))
    return M.Quaternion(x=x, y=y, z=z, w=w), _rb("geometry_msgs/msg/Quaternion", x=x, y=y, z=z, w=w)


@st.composite
def pose_pair(draw):
    (p, rp), (q, rq) = draw(vector3_pair("Point")), draw(quaternion_pair())
    return M.Pose(position=p, orientation=q), _rb(
        "geometry_msgs/msg/Pose", position=rp, orientation=rq
    )


@st.composite
def twist_pair(draw):
    (a, ra), (b, rb) = draw(vector3_pair()), draw(vector3_pair())
    return M.Twist(linear=a, angular=b), _rb("geometry_msgs/msg/Twist", linear=ra, angular=rb)


@st.composite
def pose_cov_pair(draw):
    p, rp = draw(pose_pair())
    cov = draw(st.lists(any_double, min_size=36, max_size=36))
    return M.PoseWithCovariance(pose=p, covariance=cov), _rb(
        "geometry_msgs/msg/PoseWithCovariance", pose=rp, covariance=_arr(cov)
    )


@st.composite
def twist_cov_pair(draw):
    t, rt = draw(twist_pair())
    cov = draw(st.lists(any_double, min_size=36, max_size=36))
    return M.TwistWithCovariance(twist=t, covariance=cov), _rb(
        "geometry_msgs/msg/TwistWithCovariance", twist=rt, covariance=_arr(cov)
    )


@st.composite
def odometry_pair(draw):
    h, rh = draw(header_pair())
    child = draw(ros_text)
    (p, rp), (t, rt) = draw(pose_cov_pair()), draw(twist_cov_pair())
    ours = M.Odometry(header=h, child_frame_id=child, pose=p, twist=t)
    theirs = _rb("nav_msgs/msg/Odometry", header=rh, child_frame_id=child, pose=rp, twist=rt)
    return ours, theirs


@st.composite
def dim_pair(draw):
    label, size, stride = draw(ros_text), draw(uint32), draw(uint32)
    return M.MultiArrayDimension(label=label, size=size, stride=stride), _rb(
        "std_msgs/msg/MultiArrayDimension", label=label, size=size, stride=stride
    )


@st.composite
def layout_pair(draw):
    dims = draw(st.lists(dim_pair(), max_size=3))
    offset = draw(uint32)
    return M.MultiArrayLayout(dim=[d for d, _ in dims], data_offset=offset), _rb(
        "std_msgs/msg/MultiArrayLayout", dim=[r for _, r in dims], data_offset=offset
    )


@st.composite
def float64_array_pair(draw):
    (lay, rlay), data = draw(layout_pair()), draw(doubles(20))
    return M.Float64MultiArray(layout=lay, data=data), _rb(
        "std_msgs/msg/Float64MultiArray", layout=rlay, data=_arr(data)
    )


@st.composite
def clock_pair(draw):
    t, rt = draw(time_pair())
    return M.Clock(clock=t), _rb("rosgraph_msgs/msg/Clock", clock=rt)


PAIRS = {
    "builtin_interfaces/msg/Time": time_pair(),
    "std_msgs/msg/Header": header_pair(),
    "sensor_msgs/msg/JointState": joint_state_pair(),
    "geometry_msgs/msg/Vector3": vector3_pair(),
    "geometry_msgs/msg/Point": vector3_pair("Point"),
    "geometry_msgs/msg/Quaternion": quaternion_pair(),
    "geometry_msgs/msg/Wrench": wrench_pair(),
    "geometry_msgs/msg/WrenchStamped": wrench_stamped_pair(),
    "geometry_msgs/msg/Pose": pose_pair(),
    "geometry_msgs/msg/PoseWithCovariance": pose_cov_pair(),
    "geometry_msgs/msg/Twist": twist_pair(),
    "geometry_msgs/msg/TwistWithCovariance": twist_cov_pair(),
    "nav_msgs/msg/Odometry": odometry_pair(),
    "std_msgs/msg/MultiArrayDimension": dim_pair(),
    "std_msgs/msg/MultiArrayLayout": layout_pair(),
    "std_msgs/msg/Float64MultiArray": float64_array_pair(),
    "rosgraph_msgs/msg/Clock": clock_pair(),
}


# -- bitwise comparison ------------------------------------------------------------------------
def bits(value):
    """A message (ours or rosbags') as nested tuples; floats as their 8 bytes (NaN payloads count)."""
    if isinstance(value, float | np.floating):
        return struct.pack("<d", float(value))
    if isinstance(value, bool | int | np.integer | str):
        return value
    if isinstance(value, np.ndarray | list | tuple):
        return tuple(bits(v) for v in value)
    fields = getattr(value, "__dataclass_fields__", None)
    assert fields is not None, f"unexpected {type(value)}"
    return tuple((k, bits(getattr(value, k))) for k in fields if k != "__msgtype__")


def _pad(data: bytes) -> bytes:
    return data + b"\x00" * (-len(data) % 4)


# -- tests -------------------------------------------------------------------------------------
def test_every_message_type_is_covered_and_named_as_ros2_names_it():
    assert set(PAIRS) == set(M.MESSAGES)
    for ros_name, cls in M.MESSAGES.items():
        pkg, _, name = ros_name.split("/")
        assert cls.__idl__.idl_transformed_typename == f"{pkg}::msg::dds_::{name}_"
        # the same fields, in the same order, as the ROS 2 message definition
        theirs = [f for f in TS.types[ros_name].__dataclass_fields__ if f != "__msgtype__"]
        assert list(cls.__dataclass_fields__) == theirs


def test_dds_names():
    assert M.dds_type_name("sensor_msgs/msg/JointState") == "sensor_msgs::msg::dds_::JointState_"
    assert M.dds_type_name("std_msgs/Header") == "std_msgs::msg::dds_::Header_"
    assert dds_topic_name("/joint_states") == "rt/joint_states"
    assert dds_topic_name("/ft_sensor/wrench") == "rt/ft_sensor/wrench"
    with pytest.raises(ValueError):
        M.dds_type_name("JointState")
    with pytest.raises(ParameterError):
        dds_topic_name("joint_states")


@pytest.mark.parametrize("ros_name", sorted(PAIRS))
@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_wire_bytes_equal_rosbags_and_decode_both_ways(ros_name, data):
    ours, theirs = data.draw(PAIRS[ros_name])
    reference = bytes(TS.serialize_cdr(theirs, ros_name))
    wire = encode(ours)
    assert wire[:4] == CDR_LE_HEADER == reference[:4]
    assert len(wire) % 4 == 0
    assert wire == _pad(reference)
    # rosbags' bytes (unpadded and padded) decode to our message, bit for bit
    assert bits(decode(type(ours), reference)) == bits(ours)
    assert bits(decode(type(ours), _pad(reference))) == bits(ours)
    # rosbags decodes what goes on the wire to its own message, bit for bit
    assert bits(TS.deserialize_cdr(wire, ros_name)) == bits(theirs)


def test_empty_and_default_messages_match_rosbags():
    """Zero-length strings and sequences (the default message of every type)."""
    for ros_name, cls in M.MESSAGES.items():
        ours = cls()
        theirs = TS.deserialize_cdr(encode(ours), ros_name)
        assert bits(theirs) == bits(ours)
        assert encode(ours) == _pad(bytes(TS.serialize_cdr(theirs, ros_name)))


def test_known_bytes_of_a_joint_state():
    """An independent check of the layout: header, then 4-byte lengths, strings with NUL, and
    doubles aligned to 8 counted from the start of the body (after the 4-byte header)."""
    msg = M.JointState(
        header=M.Header(stamp=M.Time(sec=1, nanosec=2), frame_id="ab"),
        name=["j1"],
        position=[1.0],
        velocity=[],
        effort=[],
    )
    expected = (
        CDR_LE_HEADER
        + struct.pack("<iI", 1, 2)
        + struct.pack("<I", 3)
        + b"ab\x00"
        + b"\x00"  # pad to 4
        + struct.pack("<I", 1)
        + struct.pack("<I", 3)
        + b"j1\x00"
        + b"\x00"
        + struct.pack("<I", 1)  # body offset 28: the double starts at 32, already aligned
        + struct.pack("<d", 1.0)
        + struct.pack("<I", 0)
        + struct.pack("<I", 0)
    )
    assert encode(msg) == expected


def test_known_bytes_of_a_clock():
    """/clock: header, then sec (int32) and nanosec (uint32), nothing else."""
    msg = convert.clock(12.5)
    assert encode(msg) == CDR_LE_HEADER + struct.pack("<iI", 12, 500_000_000)
    assert convert.from_time(decode(M.Clock, encode(msg)).clock) == 12.5


def test_decode_refuses_a_non_cdr_header():
    with pytest.raises(ParameterError, match="data"):
        decode(M.Time, b"\x00\x07\x00\x00" + bytes(8))


# -- conversions ---------------------------------------------------------------------------------
@given(st.floats(-1e9, 1e9, allow_nan=False))
def test_stamp_round_trip_to_the_nanosecond(stamp):
    t = convert.to_time(stamp)
    assert 0 <= t.nanosec < 1_000_000_000
    assert abs(convert.from_time(t) - stamp) <= 1e-9 + 1e-15 * abs(stamp)


def test_stamp_refuses_nan_and_overflow():
    with pytest.raises(ParameterError, match="stamp"):
        convert.to_time(math.nan)
    with pytest.raises(ParameterError, match="stamp"):
        convert.to_time(2.0**40)


@given(st.floats(-math.pi + 1e-9, math.pi - 1e-9))
def test_yaw_quaternion_round_trip_and_against_rotation_matrix(yaw):
    q = convert.yaw_quaternion(yaw)
    assert math.isclose(convert.yaw_of(q), yaw, abs_tol=1e-12)
    # the rotation matrix of the quaternion is the rotation about z by yaw
    R = np.array(
        [
            [1 - 2 * (q.y**2 + q.z**2), 2 * (q.x * q.y - q.z * q.w)],
            [2 * (q.x * q.y + q.z * q.w), 1 - 2 * (q.x**2 + q.z**2)],
        ]
    )
    c, s = math.cos(yaw), math.sin(yaw)
    np.testing.assert_allclose(R, [[c, -s], [s, c]], atol=1e-12)


def test_pick_joints_by_name_in_any_order_and_refuse_incomplete():
    names = [f"joint_{i}" for i in range(1, 8)]
    order = [3, 0, 6, "gripper", 1, 5, 2, 4]
    sent = [names[i] if isinstance(i, int) else "gripper_joint" for i in order]
    pos = [10.0 * k for k in range(8)]
    msg = convert.joint_state(0.0, sent, pos, [-p for p in pos], [])
    q, dq, tau = convert.pick_joints(msg, names)
    for j, name in enumerate(names):
        assert q[j] == pos[sent.index(name)]
        assert dq[j] == -pos[sent.index(name)]
    assert np.isnan(tau).all()  # no efforts sent
    missing = convert.joint_state(0.0, names[:6], pos[:6], pos[:6], pos[:6])
    assert convert.pick_joints(missing, names) is None
    short_vel = convert.joint_state(0.0, names, pos[:7], pos[:6], [])
    assert convert.pick_joints(short_vel, names) is None


def test_rates_and_twist_refuse_bad_content():
    assert convert.rates_of(convert.joint_rates(np.arange(7.0)), 7).tolist() == list(range(7))
    assert convert.rates_of(convert.joint_rates(np.arange(6.0)), 7) is None
    assert convert.rates_of(convert.joint_rates([0, 0, 0, math.nan, 0, 0, 0]), 7) is None
    assert convert.twist_of(convert.planar_twist([0.1, -0.2, 0.3])).tolist() == [0.1, -0.2, 0.3]
    assert convert.twist_of(convert.planar_twist([0.1, math.inf, 0.3])) is None
