# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""rosbag2 bags of rclpy messages: written with samlfd_ros.bags, read with `rosbags`.

The bags are ordinary rosbag2 (metadata version 9, as Jazzy writes), so on a full ROS
install `ros2 bag info` and `ros2 bag play` work on them; here, where rosbag2 is not
available, bag_replay plays them.

How a message gets in: rclpy serializes it to CDR (`serialize_message`), and the bytes go
to bags.BagFileWriter (the `mcap` library's writer, or sqlite3), which records the Jazzy
message definition and RIHS01 type hash from the rosbags typestore (the same hash rclpy
advertises on the graph). Out: rosbags reads
the bytes, rclpy deserializes them into the message class named by the recorded type.

rclpy's `serialize_message` (Fast DDS typesupport) returns a buffer longer than the CDR
message, e.g. 8 bytes more on a JointState, and those tail bytes are not even zero (they
look like uninitialised memory). rosbags' own deserializer rejects more than 3 trailing
bytes. The writer therefore cuts each buffer after the last byte the CDR parser of the
rosbags typestore consumes (rounded up to DDS's 4-byte alignment), so the bags also read
with plain rosbags (no rclpy), e.g. in the offline core, and carry no stray memory.

Durability (bags.BagFileWriter, staged): a bag is recorded in a hidden sibling
'.<name>.partial/<name>', locked while open, and renamed into place on close, so a
half-written bag never looks complete. What is written reaches the disk within
bags.FLUSH_PERIOD (mcap: a chunk with a CRC; sqlite3: a commit), so a killed process
(SIGKILL, power loss) loses at most that, and `samlfd bag reindex`
(bags.recover_partial) turns the staging directory into a bag again, marked recovered.
On an exception inside the `with` block the bag is closed properly, marked incomplete
in custom_data, and moved into place.

Reading: every problem with a bag is a bags.BagError naming the file and what is
wrong (garbage metadata.yaml, a missing or truncated storage file, a damaged chunk);
check_bag() also reads every message, and lists messages that are missing or do not
deserialize (flipped bytes) instead of skipping them silently.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field
import importlib
from pathlib import Path as FsPath
from typing import (Callable, Dict, FrozenSet, Iterable, Iterator, List, Optional, Tuple,
                    Union)

from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.interfaces import QosDurability, QosHistory, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from samlfd_ros import bags
from samlfd_ros.bags import BagError, INCOMPLETE_KEY, RECOVERED_KEY
from samlfd_ros.nodes import interfaces

__all__ = [
    'STORAGE_PLUGINS', 'BagError', 'BagTopic', 'BagWriter', 'BagCheck', 'read_bag',
    'bag_info', 'bag_topics', 'check_bag', 'read_demonstration', 'append_messages',
    'message_type_name', 'message_class', 'qos_from_bag', 'INCOMPLETE_KEY', 'RECOVERED_KEY',
]

#: The rosbag2 storage plugins bags are written with.
STORAGE_PLUGINS = tuple(sorted(bags.STORAGES))

#: Metadata version Jazzy's rosbag2 writes (v9: QoS profiles as a YAML list).
BAG_VERSION = bags.BAG_VERSION

PathLike = Union[str, FsPath]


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
_POLICY_NAMES = {
    'history': {HistoryPolicy.SYSTEM_DEFAULT: 'system_default',
                HistoryPolicy.KEEP_LAST: 'keep_last', HistoryPolicy.KEEP_ALL: 'keep_all'},
    'reliability': {ReliabilityPolicy.SYSTEM_DEFAULT: 'system_default',
                    ReliabilityPolicy.RELIABLE: 'reliable',
                    ReliabilityPolicy.BEST_EFFORT: 'best_effort'},
    'durability': {DurabilityPolicy.SYSTEM_DEFAULT: 'system_default',
                   DurabilityPolicy.TRANSIENT_LOCAL: 'transient_local',
                   DurabilityPolicy.VOLATILE: 'volatile'},
    'liveliness': {LivelinessPolicy.SYSTEM_DEFAULT: 'system_default',
                   LivelinessPolicy.AUTOMATIC: 'automatic',
                   LivelinessPolicy.MANUAL_BY_TOPIC: 'manual_by_topic'},
}


def _qos_time(duration: Duration) -> dict:
    # rosbag2 reads 0/0 as 'unspecified' = the rmw default (infinite for these policies)
    ns = duration.nanoseconds
    if ns <= 0 or ns >= _INFINITE_NS:
        return {'sec': 0, 'nsec': 0}
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def _bag_qos(profile: QoSProfile) -> dict:
    """Convert an rclpy profile to the offered-QoS dict of rosbag2 metadata version 9."""
    return {
        'history': _POLICY_NAMES['history'].get(profile.history, 'unknown'),
        'depth': int(profile.depth),
        'reliability': _POLICY_NAMES['reliability'].get(profile.reliability, 'unknown'),
        'durability': _POLICY_NAMES['durability'].get(profile.durability, 'unknown'),
        'deadline': _qos_time(profile.deadline),
        'lifespan': _qos_time(profile.lifespan),
        'liveliness': _POLICY_NAMES['liveliness'].get(profile.liveliness, 'unknown'),
        'liveliness_lease_duration': _qos_time(profile.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def qos_from_bag(offered: Iterable, default_depth: int = 10) -> QoSProfile:
    """Return the rclpy profile to replay a topic with, from the QoS its publishers offered.

    offered: rosbags Qos objects (as its Reader parses them). As `ros2 bag play` adapts
    it: reliable only if every recorded publisher was reliable (a best-effort publisher
    would not have served a reliable subscriber), transient local only if every one was;
    depth the largest offered (default_depth if none said).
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
    if len(raw) < 4 or raw[:2] not in (b'\x00\x00', b'\x00\x01'):
        return raw
    store = bags.typestore()
    try:
        msgdef = store.get_msgdef(type_name)
        deserialize = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
        _, pos = deserialize(memoryview(raw)[4:], 0, msgdef.cls, store)
    except Exception:  # noqa: BLE001 - never lose a message over a tidy-up
        return raw
    end = 4 + (pos + 3) // 4 * 4
    return raw[:end] if end < len(raw) else raw


def _cdr(msg, type_name: str) -> bytes:
    return _trim_padding(serialize_message(msg), type_name)


class BagWriter:
    """Write rclpy messages into a new rosbag2 bag (a directory), on bags.BagFileWriter (staged).

    Use as a context manager::

        with BagWriter('out/demo_bag', storage='mcap') as bag:
            bag.add_topic('/joint_states', JointState)
            bag.add_topic('/samlfd/demonstration', Path, transient_local=True)
            bag.write('/joint_states', msg, stamp_ns)

    add_topic() also serializes a default message of the type once, so the first
    write() does not pay for building the typestore's parser.
    """

    def __init__(self, path: PathLike, storage: str = 'mcap',
                 flush_period: Optional[float] = None):
        kwargs = {} if flush_period is None else {'flush_period': flush_period}
        self._bag = bags.BagFileWriter(path, storage, staged=True, **kwargs)
        self.path, self.storage = self._bag.path, storage
        self._types: Dict[str, type] = {}

    is_open = property(lambda self: self._bag.is_open, doc='True until close().')
    staging_path = property(lambda self: self._bag.staging_path,
                            doc='The directory the bag is written into until close().')
    counts = property(lambda self: self._bag.counts, doc='Messages written so far, per topic.')
    next_flush_at = property(lambda self: self._bag.next_flush_at,
                             doc='time.monotonic() [s] at which flush_if_due() flushes.')

    def flush_if_due(self) -> bool:
        """Put what was written on disk if the oldest of it has waited flush_period."""
        return self._bag.flush_if_due()

    def flush(self) -> None:
        """Put everything written so far on disk now."""
        self._bag.flush()

    def add_topic(self, topic: str, msg_type, transient_local: bool = False,
                  qos: Optional[QoSProfile] = None) -> None:
        """Declare a topic before writing to it.

        msg_type:        the rclpy message class (e.g. sensor_msgs.msg.JointState)
        transient_local: record that the topic was latched (reliable, transient local,
                         depth 1), so `ros2 bag play` and bag_replay replay it latched
        qos:             the offered profile to record instead (overrides transient_local);
                         default: reliable, volatile, keep last 10, as rclpy's default
        """
        if topic in self._types:
            raise ValueError(f'topic {topic!r} was added already')
        type_name = message_type_name(msg_type)
        self._bag.add_topic(topic, type_name, latched=transient_local,
                            qos=None if qos is None else (_bag_qos(qos),))
        self._types[topic] = msg_type
        _cdr(msg_type(), type_name)

    def write(self, topic: str, msg, stamp_ns: int) -> None:
        """Write msg (an instance of the topic's class) with the receive time stamp_ns [ns]."""
        if not self._bag.is_open:
            raise RuntimeError(f'bag {self.path} is closed')
        if topic not in self._types:
            raise ValueError(f'topic {topic!r} was not added; added: {sorted(self._types)}')
        if not isinstance(msg, self._types[topic]):
            raise TypeError(f'topic {topic!r} carries {self._types[topic].__name__}, '
                            f'got {type(msg).__name__}')
        type_name = message_type_name(self._types[topic])
        self._bag.write(topic, int(stamp_ns), _cdr(msg, type_name))

    def close(self, incomplete_reason: Optional[str] = None) -> FsPath:
        """Finish the bag (index, metadata.yaml), move it to path, and return path.

        incomplete_reason, if given, is recorded in the bag's custom_data.
        """
        return self._bag.close(incomplete_reason)

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        return self._bag.__exit__(exc_type, exc, tb)


def append_messages(path: PathLike, messages: Iterable[Tuple[str, object, int]]) -> int:
    """Add (topic, rclpy message, stamp_ns) to an existing bag on its existing topics.

    The bag's storage file is rebuilt with them and its metadata.yaml written again
    (custom_data kept). Returns the number of messages added.
    """
    writer = bags.BagFileWriter.reopen(path)
    n = 0
    try:
        for topic, msg, stamp_ns in messages:
            if topic not in writer.topics:
                raise BagError(path, f'has no topic {topic!r}; it has {sorted(writer.topics)}')
            type_name = writer.topics[topic].msgtype
            if message_type_name(type(msg)) != type_name:
                raise TypeError(f'topic {topic!r} carries {type_name}, got '
                                f'{message_type_name(type(msg))}')
            writer.write(topic, int(stamp_ns), _cdr(msg, type_name))
            n += 1
    finally:
        writer.close()
    return n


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


def _storage_files(path: FsPath, info: dict) -> List[FsPath]:
    return [path / FsPath(str(p)).name for p in info['relative_file_paths']]


@contextmanager
def _open_reader(path: PathLike):
    """Open a bag with rosbags' Reader; every failure is a BagError naming the file."""
    path = FsPath(path)
    if not path.is_dir():
        partial = bags.staging_root(path)
        hint = (f' ({partial} holds an unfinished recording: `samlfd bag reindex {partial}` '
                'recovers it)' if partial.exists() else '')
        raise BagError(path, f'is not a rosbag2 bag: no such directory{hint}')
    if not (path / 'metadata.yaml').is_file():
        partial = bags.staging_root(path)
        if partial.exists():
            hint = (f' ({partial} holds an unfinished recording: `samlfd bag reindex '
                    f'{partial}` recovers it)')
        elif any(p.suffix in bags.STORAGES.values() for p in path.iterdir()):
            hint = f' (it holds a storage file: `samlfd bag reindex {path}` rebuilds it)'
        else:
            hint = ''
        raise BagError(path, f'is not a rosbag2 bag: no metadata.yaml{hint}')
    info = bags.read_metadata(path)
    files = _storage_files(path, info)
    for file in files:
        if not file.is_file():
            raise BagError(path / 'metadata.yaml', f'names the storage file {file.name}, '
                           f'which is missing from {path}')
    reader = Reader(path)
    try:
        reader.open()
    except ReaderError as exc:
        file = files[0] if len(files) == 1 else path
        raise BagError(file, f'{bags.diagnose(file) if file != path else exc} '
                       f'(reader: {exc})') from None
    try:
        yield reader, files
    finally:
        reader.close()


def bag_topics(path: PathLike) -> Dict[str, BagTopic]:
    """{topic: BagTopic} for the bag at path (a bag directory), counts from metadata.yaml."""
    with _open_reader(path) as (reader, _):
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


def _raw_messages(reader, files, connections) -> Iterator[Tuple[object, int, bytes]]:
    """Yield rosbags' messages(), its ReaderErrors turned into BagErrors naming the file."""
    try:
        for connection, stamp_ns, data in reader.messages(connections=connections):
            yield connection, stamp_ns, data
    except ReaderError as exc:
        file = files[0] if len(files) == 1 else reader.path
        raise BagError(file, f'{exc} {bags.diagnose(file)}'.strip()) from None


def _select(reader, path, topics) -> list:
    connections = reader.connections
    if topics is None:
        return list(connections)
    wanted = set(topics)
    present = {c.topic for c in connections}
    if wanted - present:
        raise ValueError(f'topic(s) {sorted(wanted - present)} not in bag {path}; '
                         f'it has {sorted(present)}')
    return [c for c in connections if c.topic in wanted]


def read_bag(path: PathLike, topics: Optional[Iterable[str]] = None, raw: bool = False
             ) -> Iterator[Tuple[str, int, object]]:
    """Yield (topic, stamp_ns, message) in recorded time order.

    topics: only these (None = all); a topic not in the bag raises ValueError (when
            iteration starts: this is a generator).
    raw:    yield the serialized bytes instead of deserialized rclpy messages
            (what a replayer publishes without the round trip).
    A message that does not deserialize raises BagError naming the file, topic and stamp.
    """
    with _open_reader(path) as (reader, files):
        connections = _select(reader, path, topics)
        if not connections:
            return
        classes = {c.id: message_class(c.msgtype) for c in connections}
        for connection, stamp_ns, data in _raw_messages(reader, files, connections):
            if raw:
                yield connection.topic, stamp_ns, bytes(data)
                continue
            try:
                msg = deserialize_message(bytes(data), classes[connection.id])
            except Exception as exc:  # noqa: BLE001 - rclpy raises several kinds
                raise BagError(files[0], f'a message on {connection.topic} at {stamp_ns} ns '
                               f'does not deserialize as {connection.msgtype} (damaged '
                               f'bytes): {exc}') from None
            yield connection.topic, stamp_ns, msg


@dataclass(frozen=True)
class BagCheck:
    """What check_bag() found: problems (sentences naming the file) and bad messages.

    skip: (topic, k) for the k-th message (0-based, time order) of a topic that does not
          deserialize; a replayer leaves these out.
    """

    problems: Tuple[str, ...] = ()
    skip: FrozenSet[Tuple[str, int]] = field(default_factory=frozenset)
    counts: Dict[str, int] = field(default_factory=dict)


def check_bag(path: PathLike, topics: Optional[Iterable[str]] = None,
              stop: Callable[[], bool] = lambda: False) -> BagCheck:
    """Read every message of the bag (or of topics) once; say what is wrong with it.

    Raises BagError when the bag cannot be read at all (metadata.yaml, a missing or cut
    storage file, a damaged mcap chunk); returns the problems a reader can play around:
    messages metadata.yaml lists but the storage file does not hold (rosbags skips a
    message whose record header was damaged, without a word), and messages that do not
    deserialize. stop() is polled between messages (returns what was read so far).
    """
    with _open_reader(path) as (reader, files):
        connections = _select(reader, path, topics)
        listed = {}
        for c in connections:
            listed[c.topic] = listed.get(c.topic, 0) + c.msgcount
        classes = {c.id: message_class(c.msgtype) for c in connections}
        counts = {t: 0 for t in listed}
        problems: List[str] = []
        skip = set()
        if connections:
            for connection, stamp_ns, data in _raw_messages(reader, files, connections):
                if stop():
                    return BagCheck(tuple(problems), frozenset(skip), counts)
                k = counts[connection.topic]
                counts[connection.topic] = k + 1
                try:
                    deserialize_message(bytes(data), classes[connection.id])
                except Exception as exc:  # noqa: BLE001 - rclpy raises several kinds
                    skip.add((connection.topic, k))
                    problems.append(
                        f'{files[0]}: message {k} on {connection.topic} (at {stamp_ns} ns) '
                        f'does not deserialize as {connection.msgtype}: the bytes are '
                        f'damaged ({exc})')
        for topic, n in listed.items():
            if counts[topic] < n:
                problems.append(
                    f'{files[0]}: metadata.yaml lists {n} messages on {topic}, the storage '
                    f'file yields {counts[topic]}: {n - counts[topic]} cannot be read (the '
                    'file is damaged)')
            elif counts[topic] > n:
                problems.append(
                    f'{path}/metadata.yaml lists {n} messages on {topic}, the storage file '
                    f'holds {counts[topic]}: metadata.yaml is stale (`samlfd bag reindex '
                    f'{path}` rebuilds it)')
        return BagCheck(tuple(problems), frozenset(skip), counts)


def read_demonstration(path: PathLike, topic: str = interfaces.DEMONSTRATION,
                       namespace: str = '/', msgtype: str = 'nav_msgs/msg/Path'):
    """Read the last message on topic in the bag (the recorder's final demonstration).

    topic is a reader's name in ``namespace``, matched to the bag's by interfaces.bag_topic;
    msgtype is what it must carry (a nav_msgs/Path, or trajectory_msgs/msg/JointTrajectory
    for a joint-space demonstration).
    """
    topics = bag_topics(path)
    name, topic = topic, interfaces.bag_topic(topics, topic, namespace)
    if topic is None:
        raise ValueError(f'bag {path} has no topic {interfaces.resolve(name, namespace)!r}; '
                         f'it has {sorted(topics)}')
    if topics[topic].msgtype != msgtype:
        raise ValueError(f'{topic!r} in bag {path} carries {topics[topic].msgtype}, '
                         f'not {msgtype}')
    last = None
    for _, _, msg in read_bag(path, [topic]):
        last = msg
    if last is None:
        raise ValueError(f'bag {path} has no message on {topic!r}')
    return last


def has_topic(path: PathLike, topic: str, namespace: str = '/') -> bool:
    """Return whether the bag holds the topic a reader in ``namespace`` reads as ``topic``."""
    return interfaces.bag_topic(bag_topics(path), topic, namespace) is not None
