"""A DDS participant that speaks ROS 2: ``rt/`` topics, ROS 2 type names, XCDR1 little endian.

- :class:`Node`: one Cyclone DDS participant in a domain; makes :class:`Writer` and
  :class:`Reader` objects for ROS 2 topic names.
- :func:`encode` / :func:`decode`: the exact bytes a :class:`Writer` hands to DDS (4-byte
  encapsulation header ``00 01 00 00`` = CDR little endian, the body, zero padding to a multiple
  of 4, as Cyclone and rmw_cyclonedds put it in the RTPS payload).
- :func:`loopback_config`: a Cyclone DDS configuration (XML) that keeps every packet on this
  machine: the 127.0.0.1 interface only, multicast off, 127.0.0.1 the only discovery peer.
- :class:`Waiter`: blocks (bounded) until one of some readers has a sample (a DDS wait set), for
  the lock-step mode, where each side waits for the other's message.

Network settings come from Cyclone's usual configuration (``CYCLONEDDS_URI``), as for any ROS 2
node on rmw_cyclonedds; :class:`Node` also takes the XML directly.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Generic, TypeVar

from cyclonedds._clayer import ddspy_write
from cyclonedds.core import (
    DDSException,
    InstanceState,
    ReadCondition,
    SampleState,
    ViewState,
    WaitSet,
)
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl._support import Endianness
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from ...core.errors import ParameterError
from .config import MAX_DOMAIN_ID, QosConfig, dds_topic_name

M = TypeVar("M", bound=IdlStruct)

#: the RTPS encapsulation header ROS 2 uses: CDR (XCDR1), little endian, no options
CDR_LE_HEADER = b"\x00\x01\x00\x00"

# Cyclone's Python binding fails ("Non specific error") when two threads create topics of one
# type at the same time; every entity of this module is created under this lock
_CREATE = threading.RLock()


def encode(message: IdlStruct) -> bytes:
    """The serialized payload of ``message`` as it goes on the wire (header, body, padding)."""
    data = message.serialize(use_version_2=False, endianness=Endianness.Little)
    return data + b"\x00" * (-len(data) % 4)


def decode(msg_type: type[M], data: bytes) -> M:
    """A message from a serialized payload (header included; trailing padding ignored)."""
    if bytes(data[:2]) not in (b"\x00\x00", b"\x00\x01"):
        raise ParameterError("data[:2]", bytes(data[:2]), "a plain CDR header (00 00 or 00 01)")
    return msg_type.deserialize(bytes(data))


def loopback_config(max_participants: int = 20) -> str:
    """Cyclone DDS XML for any domain: interface 127.0.0.1 only, no multicast, unicast
    discovery to 127.0.0.1 for participant indices 0 .. ``max_participants - 1``."""
    n = int(max_participants)
    if not 1 <= n <= 120:
        raise ParameterError("max_participants", max_participants, "an integer in [1, 120]")
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<CycloneDDS xmlns="https://cdds.io/config">\n'
        '  <Domain Id="any">\n'
        "    <General>\n"
        '      <Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>\n'
        "      <AllowMulticast>false</AllowMulticast>\n"
        "    </General>\n"
        "    <Discovery>\n"
        "      <ParticipantIndex>auto</ParticipantIndex>\n"
        f"      <MaxAutoParticipantIndex>{n - 1}</MaxAutoParticipantIndex>\n"
        '      <Peers><Peer Address="127.0.0.1"/></Peers>\n'
        "    </Discovery>\n"
        "  </Domain>\n"
        "</CycloneDDS>\n"
    )


def dds_qos(qos: QosConfig) -> Qos:
    """The Cyclone QoS of a ROS 2 endpoint: reliability, KEEP_LAST depth, volatile, XCDR1."""
    reliability = (
        Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100))
        if qos.reliability == "reliable"
        else Policy.Reliability.BestEffort
    )
    return Qos(
        reliability,
        Policy.History.KeepLast(qos.depth),
        Policy.Durability.Volatile,
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


def _dispose(entity) -> None:
    # cyclonedds keeps every entity in a class-level table until it is deleted explicitly
    entity.__del__()


class Writer(Generic[M]):
    """Publishes one message type on one ROS 2 topic."""

    def __init__(self, node: Node, ros_topic: str, msg_type: type[M], qos: QosConfig):
        self.ros_topic = ros_topic
        self.msg_type = msg_type
        with _CREATE:
            self.topic = node.topic(ros_topic, msg_type)
            self.writer = DataWriter(node.participant, self.topic, qos=dds_qos(qos))
        node._own(self.writer)
        self.sent = 0

    def publish(self, message: M) -> None:
        """Write ``message`` as :func:`encode` makes it (the bytes of the RTPS payload)."""
        if not isinstance(message, self.msg_type):
            raise ParameterError("message", message, f"a {self.msg_type.__name__}")
        ret = ddspy_write(self.writer._ref, encode(message))
        if ret < 0:
            raise DDSException(ret, f"writing on {self.ros_topic}")
        self.sent += 1

    def matched(self) -> int:
        """Number of matched subscriptions (remote or local readers)."""
        return len(self.writer.get_matched_subscriptions())


class Reader(Generic[M]):
    """Receives one message type on one ROS 2 topic; :meth:`poll` keeps the newest sample."""

    def __init__(self, node: Node, ros_topic: str, msg_type: type[M], qos: QosConfig):
        self.ros_topic = ros_topic
        self.msg_type = msg_type
        with _CREATE:
            self.topic = node.topic(ros_topic, msg_type)
            self.reader = DataReader(node.participant, self.topic, qos=dds_qos(qos))
        node._own(self.reader)
        self._batch = max(qos.depth, 1)
        self.received = 0

    def poll(self) -> list[M]:
        """Every sample that arrived since the last call (oldest first; non-blocking)."""
        out: list[M] = []
        while True:
            got = self.reader.take(N=self._batch)
            out.extend(s for s in got if isinstance(s, self.msg_type))
            if len(got) < self._batch:
                break
        self.received += len(out)
        return out

    def matched(self) -> int:
        """Number of matched publications."""
        return len(self.reader.get_matched_publications())


class Waiter:
    """Blocks until one of ``readers`` holds a sample (not yet taken) or a timeout passes."""

    def __init__(self, node: Node, readers: list[Reader]):
        if not readers:
            raise ParameterError("readers", readers, "at least one Reader")
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        with _CREATE:
            self.waitset = WaitSet(node.participant)
            node._own(self.waitset)
            for r in readers:
                cond = ReadCondition(r.reader, mask)
                node._own(cond)
                self.waitset.attach(cond)

    def wait(self, timeout: float) -> bool:
        """Wait up to ``timeout`` s (wall clock, >= 0); True when a sample is there."""
        ns = max(0, int(float(timeout) * 1e9))
        return self.waitset.wait(ns) > 0


class Node:
    """A DDS participant in ``domain_id`` (0 .. 232) with ROS 2 naming.

    ``config_xml``: a Cyclone configuration for this domain (default: ``CYCLONEDDS_URI`` or
    Cyclone's built-in defaults), e.g. :func:`loopback_config`. Close it with :meth:`close`
    (or use it as a context manager).
    """

    def __init__(self, domain_id: int = 0, config_xml: str | None = None):
        if isinstance(domain_id, bool) or not isinstance(domain_id, int):
            raise ParameterError("domain_id", domain_id, f"an integer in [0, {MAX_DOMAIN_ID}]")
        if not 0 <= domain_id <= MAX_DOMAIN_ID:
            raise ParameterError("domain_id", domain_id, f"an integer in [0, {MAX_DOMAIN_ID}]")
        self.domain_id = domain_id
        self._entities: list = []
        with _CREATE:
            self._domain = Domain(domain_id, config_xml) if config_xml is not None else None
            self.participant = DomainParticipant(domain_id)
        self._topics: dict[str, Topic] = {}
        self.closed = False

    def _own(self, entity) -> None:
        self._entities.append(entity)

    def topic(self, ros_topic: str, msg_type: type[IdlStruct]) -> Topic:
        name = dds_topic_name(ros_topic)
        t = self._topics.get(name)
        if t is None:
            with _CREATE:
                t = Topic(self.participant, name, msg_type)
            self._topics[name] = t
            self._own(t)
        elif t.data_type is not msg_type:
            raise ParameterError("ros_topic", ros_topic, f"a topic not already of {t.data_type}")
        return t

    def writer(self, ros_topic: str, msg_type: type[M], qos: QosConfig) -> Writer[M]:
        return Writer(self, ros_topic, msg_type, qos)

    def reader(self, ros_topic: str, msg_type: type[M], qos: QosConfig) -> Reader[M]:
        return Reader(self, ros_topic, msg_type, qos)

    def waiter(self, *readers: Reader) -> Waiter:
        return Waiter(self, list(readers))

    def close(self) -> None:
        """Delete the readers, writers, topics and the participant (idempotent)."""
        if self.closed:
            return
        self.closed = True
        with _CREATE:
            for entity in reversed(self._entities):
                _dispose(entity)
            self._entities.clear()
            self._topics.clear()
            _dispose(self.participant)
            if self._domain is not None:
                _dispose(self._domain)

    def __enter__(self) -> Node:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def wait_until(
    condition: Callable[[], bool], timeout: float, period: float = 0.005, clock=time.monotonic
) -> bool:
    """Poll ``condition`` every ``period`` s until it holds (True) or ``timeout`` s pass (False)."""
    end = clock() + timeout
    while True:
        if condition():
            return True
        if clock() >= end:
            return False
        time.sleep(period)
