"""Import ROS bags (ROS 1 ``.bag``; ROS 2 folders, ``.mcap`` or ``.db3``) into a Recording.

Reads, with the ``rosbags`` library (no ROS installation needed):

- ``geometry_msgs/msg/WrenchStamped`` -> ``fx, fy, fz, tx, ty, tz`` (N, N m), as recorded;
- ``sensor_msgs/msg/JointState`` -> ``joint_1 .. joint_k`` positions (rad), picked by name;
- ``nav_msgs/msg/Odometry`` -> ``base_x, base_y`` (m), ``base_yaw`` (rad, from the quaternion,
  unwrapped), ``base_vx, base_vy, base_wz`` (twist, child/base frame);
- optionally ``geometry_msgs/msg/PoseStamped`` -> ``tool_x, tool_y, tool_z``,
  ``tool_qw .. tool_qz``.

Topics listed in ``optional`` that the bag lacks are skipped; the recording's metadata
(``source.skipped_topics``) names them and lists what the bag has. All topics are put on one
time base, the stamps of the reference topic (the wrench topic by default, else the first topic
imported): the reference topic's values are copied, the others are linearly interpolated (yaw is
unwrapped first; quaternions are sign-aligned, interpolated and renormalised). The metadata names
the bag, the topics, their message types and frames, the clock used and any rows cropped.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..core.errors import ParameterError, RecordingError
from .recording import Recording

WRENCH = "geometry_msgs/msg/WrenchStamped"
JOINT_STATE = "sensor_msgs/msg/JointState"
ODOMETRY = "nav_msgs/msg/Odometry"
POSE = "geometry_msgs/msg/PoseStamped"

#: Joint names of the Kinova Gen3 (7 DoF) as published by ros_kortex.
GEN3_JOINT_NAMES: tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, 8))


class MissingTopicError(RecordingError):
    """A topic named for import is not in the bag.

    ``key`` is which source it was (``"wrench"``, ``"joints"``, ``"odom"``, ``"tool_pose"``),
    ``topic`` its name and ``present`` the listing ``"topic (type), ..."`` of what the bag has;
    the message's hint names the Python argument (``odom_topic=None``); the command line
    rewords it with :meth:`hint`.
    """

    def __init__(self, path: Path, key: str, topic: str, present: str):
        self.path, self.key, self.topic, self.present = path, key, topic, present
        super().__init__(self.message(f"pass {_arg(key)}=None to skip it"))

    def message(self, hint: str) -> str:
        """The error text with ``hint`` (how to skip the topic) in the parentheses."""
        return (
            f"bag {self.path} has no topic {self.topic!r} ({hint} or name another topic); "
            f"topics present: {self.present}"
        )


@dataclass
class _Series:
    """Samples of one topic: stamps (ns) and named value columns."""

    topic: str
    msgtype: str
    bag: str = ""
    stamps: list[int] = field(default_factory=list)
    log_stamps: list[int] = field(default_factory=list)
    values: dict[str, list[float]] = field(default_factory=dict)
    header_stamps_zero: int = 0
    frame: str = ""
    child_frame: str = ""
    skipped: int = 0
    seen_names: set[str] = field(default_factory=set)

    def add(self, stamp: int, row: dict[str, float]) -> None:
        self.stamps.append(stamp)
        for k, v in row.items():
            self.values.setdefault(k, []).append(float(v))


def import_bag(
    path: str | Path,
    *,
    wrench_topic: str | None = "/wrench",
    joint_topic: str | None = "/joint_states",
    odom_topic: str | None = "/odom",
    tool_pose_topic: str | None = None,
    joint_names: Sequence[str] = GEN3_JOINT_NAMES,
    reference: str | None = None,
    clock: Literal["header", "bag"] = "header",
    outside: Literal["crop", "nan"] = "crop",
    optional: Collection[str] = (),
) -> Recording:
    """Read a ROS bag into a :class:`Recording` on one time base.

    Parameters
    ----------
    path : path
        A ROS 1 ``.bag`` file, a ROS 2 bag folder, or a ROS 2 ``.mcap`` / ``.db3`` file.
    wrench_topic, joint_topic, odom_topic, tool_pose_topic : str or None
        Topic names; None skips that source. A named topic missing from the bag is an error
        (:class:`MissingTopicError`) unless it is listed in ``optional``.
    joint_names : sequence of str, length 1..7
        JointState names mapped, in order, to columns ``joint_1 .. joint_k``. Messages that hold
        none of them (e.g. a gripper's own joint states) are skipped and counted in the metadata.
    reference : str, optional
        Topic whose stamps become ``t``; default ``wrench_topic`` (else the first topic
        imported).
    clock : {"header", "bag"}
        Use the messages' header stamps, or the bag's receive times. A topic whose header stamps
        are all zero falls back to receive times; the metadata says so.
    outside : {"crop", "nan"}
        Reference rows outside another topic's time span are cut off ("crop") or filled with
        NaN ("nan"). The number of rows cropped is recorded.
    optional : collection of str
        Topic names that may be absent: they are skipped, and ``meta["source"]["skipped_topics"]``
        maps each to a notice naming the topics the bag has. At least one topic must remain.

    Returns
    -------
    Recording
        ``t`` (s, from 0 at the first reference stamp) plus the columns above.

    Raises
    ------
    RecordingError
        Missing or unreadable bag; a missing topic (naming it and listing the topics present);
        a topic of another message type; missing joint names; repeated stamps; no time overlap.
    """
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    wanted = {
        "wrench": (wrench_topic, WRENCH),
        "joints": (joint_topic, JOINT_STATE),
        "odom": (odom_topic, ODOMETRY),
        "tool_pose": (tool_pose_topic, POSE),
    }
    wanted = {k: v for k, v in wanted.items() if v[0] is not None}
    if not wanted:
        raise ParameterError("topics", None, "at least one topic name that is not None")
    names = tuple(joint_names)
    if joint_topic is not None and not 1 <= len(names) <= 7:
        raise ParameterError("joint_names", names, "1 to 7 joint names")
    if clock not in ("header", "bag"):
        raise ParameterError("clock", clock, "'header' or 'bag'")
    if outside not in ("crop", "nan"):
        raise ParameterError("outside", outside, "'crop' or 'nan'")
    topics = [t for t, _ in wanted.values()]
    if reference is not None and reference not in topics:
        raise ParameterError("reference", reference, f"one of the imported topics {topics}")
    optional = frozenset(optional)
    if not path.exists():
        raise RecordingError(f"bag {path} does not exist")

    is_ros1 = path.suffix == ".bag"
    store = get_typestore(Stores.ROS1_NOETIC if is_ros1 else Stores.ROS2_HUMBLE)
    series: dict[str, _Series] = {}
    skipped: dict[str, str] = {}
    try:
        with AnyReader([path], default_typestore=store) as reader:
            present = reader.topics
            listing = _listing(present)
            for key, (topic, msgtype) in list(wanted.items()):
                if topic not in present and topic in optional:
                    skipped[topic] = f"not in the bag, skipped; the bag has: {listing}"
                    del wanted[key]
                    continue
                _check_topic(path, topic, msgtype, present, key)
            if not wanted:
                raise RecordingError(
                    f"bag {path} has none of the topics {topics}; topics present: {listing}"
                )
            topics = [t for t, _ in wanted.values()]
            ref = reference if reference is not None else topics[0]
            if ref not in topics:
                raise RecordingError(f"bag {path}: the reference topic {ref!r} is not in the bag")
            conns = [c for c in reader.connections if c.topic in topics]
            for topic, msgtype in wanted.values():
                series[topic] = _Series(topic, msgtype, bag=str(path))
            for conn, log_ns, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                _read_message(series[conn.topic], msg, log_ns, clock, names)
    except RecordingError:
        raise
    except AnyReaderError as exc:
        raise RecordingError(f"bag {path} is not readable ({exc})") from exc
    except (OSError, ValueError, KeyError) as exc:
        raise RecordingError(f"bag {path} is not readable ({type(exc).__name__}: {exc})") from exc

    for s in series.values():
        if not s.stamps:
            detail = ""
            if s.msgtype == JOINT_STATE:
                detail = f" holding {list(names)}; names seen: {sorted(s.seen_names)}"
            raise RecordingError(f"bag {path}: topic {s.topic!r} has no messages{detail}")
    rec = _align(path, series, ref, outside, clock, is_ros1, wanted, names)
    rec.metadata["source"]["skipped_topics"] = skipped
    return rec


def _listing(present: dict) -> str:
    text = ", ".join(f"{t} ({info.msgtype})" for t, info in sorted(present.items()))
    return text or "(none)"


def _check_topic(path: Path, topic: str, msgtype: str, present: dict, key: str) -> None:
    if topic not in present:
        raise MissingTopicError(path, key, topic, _listing(present))
    have = present[topic].msgtype
    if have != msgtype:
        raise RecordingError(f"bag {path}: topic {topic!r} holds {have}, expected {msgtype}")


def _arg(key: str) -> str:
    return {"joints": "joint_topic", "odom": "odom_topic"}.get(key, f"{key}_topic")


def _stamp(s: _Series, msg: Any, log_ns: int, clock: str) -> int:
    stamp = msg.header.stamp
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    if ns == 0:
        s.header_stamps_zero += 1
    s.frame = s.frame or str(msg.header.frame_id)
    s.log_stamps.append(int(log_ns))
    return ns if clock == "header" else int(log_ns)


def _read_message(s: _Series, msg: Any, log_ns: int, clock: str, names: tuple[str, ...]) -> None:
    if s.msgtype == JOINT_STATE:
        msg_names = list(msg.name)
        hits = [n for n in names if n in msg_names]
        if not hits:
            s.skipped += 1
            s.seen_names.update(msg_names)
            return
        if len(hits) != len(names):
            missing = [n for n in names if n not in msg_names]
            raise RecordingError(
                f"bag {s.bag}: topic {s.topic!r}: a JointState message lacks joints {missing}; "
                f"it names {msg_names} (set joint_names)"
            )
        pos = np.asarray(msg.position, dtype=float)
        if pos.shape[0] != len(msg_names):
            raise RecordingError(
                f"bag {s.bag}: topic {s.topic!r}: a JointState message has {len(msg_names)} names "
                f"but {pos.shape[0]} positions"
            )
        row = {f"joint_{i + 1}": pos[msg_names.index(n)] for i, n in enumerate(names)}
    elif s.msgtype == WRENCH:
        f, t = msg.wrench.force, msg.wrench.torque
        row = {"fx": f.x, "fy": f.y, "fz": f.z, "tx": t.x, "ty": t.y, "tz": t.z}
    elif s.msgtype == ODOMETRY:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        v, w = msg.twist.twist.linear, msg.twist.twist.angular
        yaw = np.arctan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        row = {
            "base_x": p.x,
            "base_y": p.y,
            "base_yaw": yaw,
            "base_vx": v.x,
            "base_vy": v.y,
            "base_wz": w.z,
        }
        s.child_frame = str(msg.child_frame_id)
    else:  # POSE
        p, q = msg.pose.position, msg.pose.orientation
        row = {
            "tool_x": p.x,
            "tool_y": p.y,
            "tool_z": p.z,
            "tool_qw": q.w,
            "tool_qx": q.x,
            "tool_qy": q.y,
            "tool_qz": q.z,
        }
    s.add(_stamp(s, msg, log_ns, clock), row)


def _arrays(path: Path, s: _Series, clock: str) -> tuple[np.ndarray, dict[str, np.ndarray], str]:
    """Sorted stamps (ns) and columns of one topic, with the clock actually used."""
    used = clock
    stamps = np.asarray(s.stamps, dtype=np.int64)
    if clock == "header" and s.header_stamps_zero == len(s.stamps):
        stamps = np.asarray(s.log_stamps, dtype=np.int64)
        used = "bag (header stamps are all zero)"
    order = np.argsort(stamps, kind="stable")
    stamps = stamps[order]
    cols = {k: np.asarray(v, dtype=float)[order] for k, v in s.values.items()}
    dup = np.flatnonzero(np.diff(stamps) <= 0)
    if dup.size:
        raise RecordingError(
            f"bag {path}: topic {s.topic!r} has {dup.size} messages repeating an earlier stamp "
            f"(first at {stamps[dup[0]]} ns); try clock='bag' or remove the duplicates"
        )
    if "base_yaw" in cols:
        cols["base_yaw"] = np.unwrap(cols["base_yaw"])
    if "tool_qw" in cols:
        q = np.column_stack([cols[k] for k in ("tool_qw", "tool_qx", "tool_qy", "tool_qz")])
        flips = np.concatenate([[1.0], np.sign(np.sum(q[1:] * q[:-1], axis=1))])
        flips[flips == 0] = 1.0
        q *= np.cumprod(flips)[:, None]
        for i, k in enumerate(("tool_qw", "tool_qx", "tool_qy", "tool_qz")):
            cols[k] = q[:, i]
    return stamps, cols, used


def _align(
    path: Path,
    series: dict[str, _Series],
    ref: str,
    outside: str,
    clock: str,
    is_ros1: bool,
    wanted: dict[str, tuple[str, str]],
    names: tuple[str, ...],
) -> Recording:
    data = {topic: _arrays(path, s, clock) for topic, s in series.items()}
    ref_ns = data[ref][0]
    keep = np.ones(ref_ns.shape[0], dtype=bool)
    for stamps, _, _ in data.values():
        keep &= (ref_ns >= stamps[0]) & (ref_ns <= stamps[-1])
    if outside == "crop":
        if not keep.any():
            spans = ", ".join(
                f"{t} {(d[0][0] - ref_ns[0]) * 1e-9:.3f}..{(d[0][-1] - ref_ns[0]) * 1e-9:.3f} s"
                for t, d in data.items()
            )
            raise RecordingError(f"bag {path}: the topics do not overlap in time ({spans})")
        first, last = np.flatnonzero(keep)[[0, -1]]
        cropped = {"start": int(first), "end": int(ref_ns.shape[0] - 1 - last)}
        ref_ns = ref_ns[first : last + 1]
    else:
        first, cropped = 0, {"start": 0, "end": 0}
    t0 = int(ref_ns[0])
    t = (ref_ns - t0).astype(np.float64) * 1e-9
    columns: dict[str, np.ndarray] = {"t": t}
    for topic, (stamps, cols, _) in data.items():
        ts = (stamps - t0).astype(np.float64) * 1e-9
        for name, values in cols.items():
            if topic == ref:
                columns[name] = values[first : first + t.shape[0]]
            else:
                nan = np.nan if outside == "nan" else None
                columns[name] = np.interp(t, ts, values, left=nan, right=nan)
        if "tool_qw" in cols and topic != ref:
            keys = ("tool_qw", "tool_qx", "tool_qy", "tool_qz")
            norm = np.sqrt(sum(columns[k] ** 2 for k in keys))
            for k in keys:
                columns[k] = columns[k] / norm
    meta = {
        "source": {
            "kind": "rosbag",
            "path": str(path),
            "format": "ROS 1" if is_ros1 else "ROS 2",
            "topics": {k: topic for k, (topic, _) in wanted.items()},
            "msgtypes": {topic: mt for topic, mt in wanted.values()},
            "message_counts": {topic: len(s.stamps) for topic, s in series.items()},
            "frames": {topic: s.frame for topic, s in series.items()},
            "reference_topic": ref,
            "clock": {topic: d[2] for topic, d in data.items()},
            "t0_ns": t0,
            "outside": outside,
            "cropped_rows": cropped,
            "interpolation": "linear onto the reference stamps; yaw unwrapped first; "
            "quaternions sign-aligned and renormalised",
        }
    }
    src = meta["source"]
    if "joints" in wanted:
        s = series[wanted["joints"][0]]
        src["joint_names"] = list(names)
        src["joint_messages_skipped"] = s.skipped
    if "odom" in wanted:
        src["odom_child_frame"] = series[wanted["odom"][0]].child_frame
    if "wrench" in wanted:
        frame = series[wanted["wrench"][0]].frame
        src["note"] = (
            f"wrench copied as recorded, in frame {frame!r}; the recording schema expects the "
            "wrench the person applies to the robot in the world frame"
        )
    return Recording(columns, meta)
