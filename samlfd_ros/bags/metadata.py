# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""What a bag is made of: its topics, its metadata.yaml, its errors.

A bag is a directory holding metadata.yaml (rosbag2_bagfile_information, version 9 as
Jazzy writes it) and one storage file, <name>.mcap or <name>.db3. build_metadata() makes
the mapping, written once by the bag writer's close() (write_metadata: temporary file,
fsync, rename) and read by read_metadata() only. A topic's definition and type hash come
from rosbags' Jazzy typestore (topic_info).
"""
from __future__ import annotations

from dataclasses import dataclass
import os
from pathlib import Path
from typing import Mapping, Optional, Sequence, Tuple

from rosbags.typesys import get_typestore, Stores
import yaml

from samlfd_ros.core.errors import DataFileError, InvalidInputError

#: Metadata version Jazzy's rosbag2 writes (v9: QoS profiles as a YAML list).
BAG_VERSION = 9
ROS_DISTRO = 'jazzy'
#: rosbag2 storage identifier -> suffix of its storage file.
STORAGES = {'mcap': '.mcap', 'sqlite3': '.db3'}
#: custom_data key set when a bag was closed because of an error.
INCOMPLETE_KEY = 'samlfd.incomplete'
#: custom_data key set when metadata.yaml was rebuilt from the storage file.
RECOVERED_KEY = 'samlfd.recovered'
_TYPESTORE = None  # the Jazzy typestore, built on first use (it takes ~0.1 s)
_ZERO = {'sec': 0, 'nsec': 0}  # rosbag2's 'unspecified' (the rmw default: infinite)


class BagError(DataFileError):
    """A bag or one of its files cannot be used; names the file and what is wrong."""

    def __init__(self, path, problem: str):
        self.path = Path(path)
        self.problem = problem
        super().__init__(f'{path}: {problem}')

    def __reduce__(self):
        return type(self), (self.path, self.problem)


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag, as the storage file records it.

    name:      topic name, e.g. '/joint_states'
    msgtype:   rosbag2 type name, e.g. 'sensor_msgs/msg/JointState'
    msgdef:    the message definition text (ros2msg, dependencies included)
    type_hash: REP 2016 type hash 'RIHS01_<hex>' ('' if unknown)
    qos:       offered QoS profiles, as dicts of metadata version 9
    """

    name: str
    msgtype: str
    msgdef: str = ''
    type_hash: str = ''
    qos: Tuple[Mapping, ...] = ()
    serialization_format: str = 'cdr'
    msgdef_encoding: str = 'ros2msg'


def typestore():
    """Return rosbags' typestore of ROS 2 Jazzy (message definitions, CDR, type hashes)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def topic_info(name: str, msgtype: Optional[str], qos: Sequence[Mapping] = ()) -> TopicInfo:
    """Return a topic of a Jazzy message type, its definition and hash from the typestore."""
    store = typestore()
    if msgtype not in store.types:
        raise InvalidInputError(f'topic {name!r}: message type {msgtype!r} is not a ROS 2 '
                                'Jazzy type known to rosbags (expected pkg/msg/Type)')
    msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
    return TopicInfo(name=name, msgtype=msgtype, msgdef=msgdef,
                     type_hash=store.hash_rihs01(msgtype), qos=tuple(dict(q) for q in qos))


def offered_qos(latched: bool = False) -> dict:
    """Return the offered-QoS dict (metadata version 9) of a reliable publisher.

    latched: transient local, depth 1; else volatile, depth 10 (rclpy's default profile).
    """
    return {'history': 'keep_last', 'depth': 1 if latched else 10, 'reliability': 'reliable',
            'durability': 'transient_local' if latched else 'volatile', 'deadline': _ZERO,
            'lifespan': _ZERO, 'liveliness': 'system_default',
            'liveliness_lease_duration': _ZERO, 'avoid_ros_namespace_conventions': False}


def qos_text(qos: Sequence[Mapping]) -> str:
    """Return offered QoS profiles as the YAML text the storage files carry."""
    return yaml.safe_dump([dict(q) for q in qos], sort_keys=False).strip()


def qos_list(text: str) -> Tuple[dict, ...]:
    """Return the QoS profiles of qos_text() output (() if it is not such a list)."""
    try:
        value = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return ()
    return tuple(v for v in value if isinstance(v, dict)) if isinstance(value, list) else ()


def build_metadata(storage: str, file_name: str, topics: Sequence[TopicInfo],
                   counts: Mapping[str, int], start_ns: Optional[int], end_ns: Optional[int],
                   custom_data: Mapping[str, str]) -> dict:
    """Return the rosbag2_bagfile_information mapping (stamps [ns], counts per topic)."""
    total = sum(counts.get(t.name, 0) for t in topics)
    start = int(start_ns) if total else 0
    duration = int(end_ns - start_ns) if total else 0
    return {
        'version': BAG_VERSION, 'storage_identifier': storage,
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': total,
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.name, 'type': t.msgtype,
                                'serialization_format': t.serialization_format,
                                'offered_qos_profiles': [dict(q) for q in t.qos],
                                'type_description_hash': t.type_hash},
             'message_count': counts.get(t.name, 0)} for t in topics],
        'compression_format': '', 'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': total}],
        'custom_data': {str(k): str(v) for k, v in custom_data.items()},
        'ros_distro': ROS_DISTRO,
    }


def metadata_text(info: Mapping, in_file: bool = True) -> str:
    """Return build_metadata()'s mapping as YAML.

    in_file: metadata.yaml's text; else the bare mapping the storage files keep a copy
    of (as rosbag2 does).
    """
    return yaml.safe_dump({'rosbag2_bagfile_information': dict(info)} if in_file
                          else dict(info), sort_keys=False, width=1000)


def write_metadata(directory: Path, info: Mapping) -> None:
    """Write directory/metadata.yaml atomically (temporary file, fsync, rename)."""
    tmp = Path(directory) / '.metadata.yaml.tmp'
    with open(tmp, 'w', encoding='utf-8') as stream:
        stream.write(metadata_text(info))
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, Path(directory) / 'metadata.yaml')


def read_metadata(directory) -> dict:
    """Return the rosbag2_bagfile_information of a bag; BagError naming what is wrong."""
    path = Path(directory) / 'metadata.yaml'
    rebuild = f'`samlfd bag reindex {directory}` rebuilds it from the storage file'
    try:
        document = yaml.safe_load(path.read_text(encoding='utf-8'))
    except FileNotFoundError:
        raise BagError(directory, 'is not a rosbag2 bag: it has no metadata.yaml') from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BagError(path, f'cannot be read: {exc}') from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        at = f' (line {mark.line + 1}, column {mark.column + 1})' if mark else ''
        raise BagError(path, f'is not valid YAML{at}: {getattr(exc, "problem", exc)}; '
                       f'{rebuild}') from None
    info = document.get('rosbag2_bagfile_information') if isinstance(document, dict) else None
    if not isinstance(info, dict):
        raise BagError(path, f'has no rosbag2_bagfile_information mapping; {rebuild}')
    for key, kind in (('storage_identifier', str), ('relative_file_paths', list),
                      ('topics_with_message_count', list)):
        if not isinstance(info.get(key), kind):
            raise BagError(path, f'has no valid {key!r} (expected a {kind.__name__}); '
                           f'{rebuild}')
    return info


def storage_file(directory, info: Optional[Mapping] = None) -> Path:
    """Return the storage file of a bag: the one metadata info names, else by suffix."""
    directory = Path(directory)
    files = [directory / str(p) for p in (info or {}).get('relative_file_paths', [])]
    if len(files) == 1 and files[0].is_file():
        return files[0]
    found = sorted(p for p in directory.iterdir() if p.suffix in STORAGES.values()
                   and p.is_file()) if directory.is_dir() else []
    if not found:
        raise BagError(directory, 'holds no storage file (*.mcap or *.db3)')
    if len(found) > 1:
        raise BagError(directory, f'holds {len(found)} storage files '
                       f'{[p.name for p in found]}; only single-file bags are rebuilt')
    return found[0]
