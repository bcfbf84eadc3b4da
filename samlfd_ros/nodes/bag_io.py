# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""rosbag2 bags written and read with `rosbags`, carrying messages serialized by rclpy.

The bags are ordinary rosbag2 (metadata version 9, as Jazzy writes), so on a full ROS
install `ros2 bag info` and `ros2 bag play` work on them; here, where rosbag2 is not
available, bag_replay plays them.

How a message gets in: rclpy serializes it to CDR (`serialize_message`), and the bytes go
to `rosbags.rosbag2.Writer` with the Jazzy message definition and RIHS01 type hash from the
rosbags typestore (the same hash rclpy advertises on the graph). Out: rosbags reads the
bytes, rclpy deserializes them into the message class named by the recorded type.

rclpy's `serialize_message` (Fast DDS typesupport) returns a buffer longer than the CDR
message, e.g. 8 bytes more on a JointState, and those tail bytes are not even zero (they
look like uninitialised memory). rosbags' own deserializer rejects more than 3 trailing
bytes. The writer therefore cuts each buffer after the last byte the CDR parser of the
rosbags typestore consumes (rounded up to DDS's 4-byte alignment), so the bags also read
with plain rosbags (no rclpy), e.g. in the offline core, and carry no stray memory.

Durability: a bag is written into a hidden sibling directory and renamed into place on
close, so a half-written bag never looks complete. On an exception inside the `with`
block the bag is still closed properly (rosbags' sqlite3 writer commits only on close,
its mcap writer writes the index only on close), marked incomplete in custom_data, and
moved into place, so every message written so far stays readable. A killed process
(SIGKILL, power loss) still loses the bag: nothing is flushed before close.
"""
from __future__ import annotations

from dataclasses import dataclass
import importlib
from pathlib import Path as FsPath
import shutil
from typing import Dict, Iterable, Iterator, Optional, Tuple, Union

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

__all__ = [
    'STORAGE_PLUGINS', 'BagTopic', 'BagWriter', 'read_bag', 'bag_info', 'bag_topics',
    'read_demonstration', 'message_type_name', 'message_class', 'qos_from_bag',
]

#: Storage plugins rosbags 0.11.9 can write, by the name rosbag2 uses for them.
STORAGE_PLUGINS = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}

#: Metadata version Jazzy's rosbag2 writes (v9: QoS profiles as a YAML list).
BAG_VERSION = 9

#: custom_data key set when the bag was closed because of an exception.
INCOMPLETE_KEY = 'samlfd.incomplete'

_TYPESTORE = None  # the Jazzy typestore, built on first use (it takes ~0.1 s)

PathLike = Union[str, FsPath]


def _typestore():
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


# --------------------------------------------------------------------------- type names

def message_type_name(msg_type) -> str:
    """'sensor_msgs/msg/JointState' for the rclpy class sensor_msgs.msg.JointState."""
    module = msg_type.__module__.split('.')
    if len(module) < 2 or module[1] != 'msg':
        raise ValueError(f'{msg_type!r} is not a ROS message class')
    return f'{module[0]}/msg/{msg_type.__name__}'


def message_class(type_name: str):
    """Return the rclpy message class for a rosbag2 type name like 'nav_msgs/msg/Path'.

    Written here because rosidl_runtime_py (whose get_message does this) has no PyPI wheel.
    """
    parts = type_name.split('/')
    if len(parts) == 2:  # the ROS 1 style 'pkg/Type' some tools write
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or parts[1] != 'msg':
        raise ValueError(f'not a message type name: {type_name!r} (expected pkg/msg/Type)')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ValueError(f'message type {type_name!r} is not installed') from exc


# --------------------------------------------------------------------------- QoS

_INFINITE_NS = 2**63 - 1


def _qos_time(duration: Duration) -> QosTime:
    # rosbag2 reads 0/0 as 'unspecified' = the rmw default (infinite for these policies)
    ns = duration.nanoseconds
    if ns <= 0 or ns >= _INFINITE_NS:
        return QosTime(0, 0)
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def _bag_qos(profile: QoSProfile) -> Qos:
    """Convert an rclpy profile to a rosbags Qos; the enum values are rmw's in both libraries."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def qos_from_bag(offered: Iterable[Qos], default_depth: int = 10) -> QoSProfile:
    """Return the rclpy profile to replay a topic with, from the QoS its publishers offered.

    As `ros2 bag play` adapts it: reliable only if every recorded publisher was reliable
    (a best-effort publisher would not have served a reliable subscriber), transient local
    only if every one was; depth the largest offered (default_depth if none said).
    """
    offered = list(offered)
    reliable = bool(offered) and all(
        q.reliability == QosReliability.RELIABLE for q in offered)
    latched = bool(offered) and all(
        q.durability == QosDurability.TRANSIENT_LOCAL for q in offered)
    depth = max([q.depth for q in offered if q.history == QosHistory.KEEP_LAST] or [0])
    if not offered:
        reliable = True  # nothing recorded (another tool's bag): rclpy's default profile
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth if depth > 0 else default_depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


# --------------------------------------------------------------------------- writing

def _trim_padding(raw: bytes, type_name: str) -> bytes:
    """Cut rclpy's over-long serialization buffer at the CDR end (4-byte aligned).

    The end is where the typestore's CDR parser stops; the type hash of the recorded
    definition equals the one rclpy advertises, so both parse the same bytes. If the
    typestore cannot parse the buffer, it is kept as it is.
    """
    store = _typestore()
    if len(raw) < 4 or raw[:2] not in (b'\x00\x00', b'\x00\x01'):
        return raw
    try:
        msgdef = store.get_msgdef(type_name)
        deserialize = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
        _, pos = deserialize(memoryview(raw)[4:], 0, msgdef.cls, store)
    except Exception:  # noqa: BLE001 - never lose a message over a tidy-up
        return raw
    end = 4 + (pos + 3) // 4 * 4
    return raw[:end] if end < len(raw) else raw


class BagWriter:
    """Write rclpy messages into a new rosbag2 bag (a directory).

    Use as a context manager::

        with BagWriter('out/demo_bag', storage='mcap') as bag:
            bag.add_topic('/joint_states', JointState)
            bag.add_topic('/samlfd/demonstration', Path, transient_local=True)
            bag.write('/joint_states', msg, stamp_ns)

    path must not exist yet. Messages go to a hidden sibling directory
    ('.<name>.partial/<name>') that close() renames to path.
    """

    def __init__(self, path: PathLike, storage: str = 'mcap'):
        if storage not in STORAGE_PLUGINS:
            raise ValueError(f'unknown storage plugin {storage!r}; valid: '
                             f'{sorted(STORAGE_PLUGINS)}')
        self.path = FsPath(path)
        self.storage = storage
        if self.path.exists():
            raise FileExistsError(f'bag {self.path} exists already, not overwriting it')
        self._staging_root = self.path.parent / f'.{self.path.name}.partial'
        if self._staging_root.exists():
            raise FileExistsError(
                f'{self._staging_root} is left from an interrupted recording; move it away '
                'or delete it first')
        self._writer: Optional[Writer] = None
        self._connections: Dict[str, object] = {}
        self._types: Dict[str, type] = {}
        self._counts: Dict[str, int] = {}
        self._open()

    def _open(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._staging_root.mkdir()
        writer = Writer(self._staging_root / self.path.name, version=BAG_VERSION,
                        storage_plugin=STORAGE_PLUGINS[self.storage])
        writer.open()
        self._writer = writer

    @property
    def is_open(self) -> bool:
        """True until close()."""
        return self._writer is not None

    @property
    def counts(self) -> Dict[str, int]:
        """Messages written so far, per topic."""
        return dict(self._counts)

    def add_topic(self, topic: str, msg_type, transient_local: bool = False,
                  qos: Optional[QoSProfile] = None) -> None:
        """Declare a topic before writing to it.

        msg_type:        the rclpy message class (e.g. sensor_msgs.msg.JointState)
        transient_local: record that the topic was latched (reliable, transient local,
                         depth 1), so `ros2 bag play` and bag_replay replay it latched
        qos:             the offered profile to record instead (overrides transient_local);
                         default: reliable, volatile, keep last 10, as rclpy's default
        """
        self._check_open()
        if topic in self._connections:
            raise ValueError(f'topic {topic!r} was added already')
        if qos is None:
            if transient_local:
                qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
            else:
                qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.VOLATILE)
        type_name = message_type_name(msg_type)
        self._connections[topic] = self._writer.add_connection(
            topic, type_name, typestore=_typestore(), offered_qos_profiles=[_bag_qos(qos)])
        self._types[topic] = msg_type
        self._counts[topic] = 0

    def write(self, topic: str, msg, stamp_ns: int) -> None:
        """Write msg (an instance of the topic's class) with the receive time stamp_ns [ns]."""
        self._check_open()
        if topic not in self._connections:
            raise ValueError(f'topic {topic!r} was not added; added: {sorted(self._connections)}')
        if not isinstance(msg, self._types[topic]):
            raise TypeError(f'topic {topic!r} carries {self._types[topic].__name__}, '
                            f'got {type(msg).__name__}')
        if int(stamp_ns) < 0:
            raise ValueError(f'stamp_ns must be >= 0, got {stamp_ns}')
        connection = self._connections[topic]
        raw = _trim_padding(serialize_message(msg), connection.msgtype)
        self._writer.write(connection, int(stamp_ns), raw)
        self._counts[topic] += 1

    def close(self, incomplete_reason: Optional[str] = None) -> FsPath:
        """Finish the bag (index, metadata.yaml), move it to path, and return path.

        incomplete_reason, if given, is recorded in the bag's custom_data.
        """
        if self._writer is None:
            return self.path
        writer, self._writer = self._writer, None
        if incomplete_reason:
            writer.set_custom_data(INCOMPLETE_KEY, incomplete_reason)
        try:
            writer.close()
        except BaseException:
            writer.abort()  # leave the staging directory for a post-mortem
            raise
        (self._staging_root / self.path.name).rename(self.path)
        shutil.rmtree(self._staging_root, ignore_errors=True)
        return self.path

    def _check_open(self) -> None:
        if self._writer is None:
            raise RuntimeError(f'bag {self.path} is closed')

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        # close (not abort) on errors too: aborting would throw away every message so far
        self.close(None if exc_type is None else f'{exc_type.__name__}: {exc}')
        return False

    def __del__(self):
        # a writer dropped without close() still gets its data flushed
        if getattr(self, '_writer', None) is not None:
            try:
                self.close('BagWriter was garbage-collected without close()')
            except Exception:  # noqa: BLE001 - nothing sensible to do in a finalizer
                pass


# --------------------------------------------------------------------------- reading

@dataclass(frozen=True)
class BagTopic:
    """One topic of a bag: rosbag2 type name, message count and replay QoS."""

    msgtype: str
    count: int
    qos: QoSProfile

    @property
    def transient_local(self) -> bool:
        """True if the topic was recorded latched (replayed to late subscribers)."""
        return self.qos.durability == DurabilityPolicy.TRANSIENT_LOCAL


def _check_bag(path: PathLike) -> FsPath:
    path = FsPath(path)
    if not (path / 'metadata.yaml').is_file():
        hint = ''
        partial = path.parent / f'.{path.name}.partial'
        if partial.exists():
            hint = f' ({partial} holds an unfinished recording)'
        raise FileNotFoundError(f'{path} is not a rosbag2 bag: no metadata.yaml{hint}')
    return path


def bag_topics(path: PathLike) -> Dict[str, BagTopic]:
    """{topic: BagTopic} for the bag at path (a bag directory)."""
    with Reader(_check_bag(path)) as reader:
        return {
            topic: BagTopic(
                msgtype=info.msgtype or '',
                count=info.msgcount,
                qos=qos_from_bag(q for c in info.connections
                                 for q in getattr(c.ext, 'offered_qos_profiles', [])),
            )
            for topic, info in reader.topics.items()
        }


def bag_info(path: PathLike) -> Dict[str, Tuple[str, int]]:
    """{topic: (msgtype, message count)}, the core of `ros2 bag info`."""
    return {topic: (t.msgtype, t.count) for topic, t in bag_topics(path).items()}


def read_bag(path: PathLike, topics: Optional[Iterable[str]] = None, raw: bool = False
             ) -> Iterator[Tuple[str, int, object]]:
    """Yield (topic, stamp_ns, message) in recorded time order.

    topics: only these (None = all); a topic not in the bag raises ValueError (when
            iteration starts: this is a generator).
    raw:    yield the serialized bytes instead of deserialized rclpy messages
            (what a replayer publishes without the round trip).
    """
    with Reader(_check_bag(path)) as reader:
        connections = reader.connections
        if topics is not None:
            wanted = set(topics)
            present = {c.topic for c in connections}
            if wanted - present:
                raise ValueError(f'topic(s) {sorted(wanted - present)} not in bag {path}; '
                                 f'it has {sorted(present)}')
            connections = [c for c in connections if c.topic in wanted]
            if not connections:
                return
        classes = {c.id: message_class(c.msgtype) for c in connections}
        for connection, stamp_ns, data in reader.messages(connections=connections):
            if raw:
                yield connection.topic, stamp_ns, bytes(data)
            else:
                yield (connection.topic, stamp_ns,
                       deserialize_message(bytes(data), classes[connection.id]))


def read_demonstration(path: PathLike, topic: str = '/samlfd/demonstration'):
    """Read the last nav_msgs/Path on topic in the bag (the recorder's final demonstration)."""
    topics = bag_topics(path)
    if topic not in topics:
        raise ValueError(f'bag {path} has no topic {topic!r}; it has {sorted(topics)}')
    if topics[topic].msgtype != 'nav_msgs/msg/Path':
        raise ValueError(f'{topic!r} in bag {path} carries {topics[topic].msgtype}, '
                         'not nav_msgs/msg/Path')
    last = None
    for _, _, msg in read_bag(path, [topic]):
        last = msg
    if last is None:
        raise ValueError(f'bag {path} has no message on {topic!r}')
    return last
