# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""BagFileWriter: serialized (CDR) messages into a rosbag2 bag, on disk within a period.

The one writer of bags: the recorder uses it through nodes/bag_io, an importer
(`samlfd bag import`) directly::

    from samlfd_ros.bags import BagFileWriter

    with BagFileWriter('out/lasa-angle', 'mcap', staged=True,
                       custom_data={'samlfd.frame_offset': '0.4 0.0 0.3'}) as bag:
        bag.add_topic('/samlfd/demonstration', 'nav_msgs/msg/Path', latched=True)
        for stamp_ns, cdr in poses:
            bag.write('/tcp_pose', stamp_ns, cdr, 'geometry_msgs/msg/PoseStamped')

Messages (CDR bytes with their encapsulation header, as rclpy's serialize_message and
rosbags' serialize_cdr return them) go to the storage file (mcap_storage or
sqlite3_storage) as they come, and reach the disk (an fsync'd mcap chunk, an sqlite3
commit) once the oldest of them has waited flush_period: checked at every write() and
flush_if_due() (next_flush_at says when), so a crash loses at most the last
flush_period. close() finishes the storage file and writes metadata.yaml, once.

staged: the bag is written into '.<name>.partial/<name>' beside path, which a
StagingLock holds while it is open, and renamed to path by close(), so a half-written
bag never looks complete (recovery.recover_partial rebuilds one a crash left). Leaving
the `with` block by an exception closes the bag marked incomplete (INCOMPLETE_KEY).
reopen() takes an existing bag, closed or left by a crash, to add messages and close it
again.
"""
from __future__ import annotations

import errno
import fcntl
import os
from pathlib import Path
import shutil
import time
from typing import Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

from samlfd_ros.bags.mcap_storage import MAX_CHUNK_BYTES, McapStorage, scan_mcap
from samlfd_ros.bags.metadata import (BagError, build_metadata, INCOMPLETE_KEY, metadata_text,
                                      offered_qos, read_metadata, storage_file, STORAGES,
                                      topic_info, TopicInfo, write_metadata)
from samlfd_ros.bags.sqlite3_storage import Sqlite3Storage
from samlfd_ros.core.errors import InvalidInputError

#: [s] longest time a written message waits in memory before it is flushed to disk.
FLUSH_PERIOD = 0.25
#: [bytes] a cut longer than this is more than a crash of this writer leaves behind.
CRASH_TAIL_LIMIT = 2 * MAX_CHUNK_BYTES + (1 << 16)


def staging_root(path) -> Path:
    """Return the hidden sibling '.<name>.partial' a staged bag at path is written in."""
    path = Path(path)
    return path.parent / f'.{path.name}.partial'


class StagingLock:
    """An exclusive flock(2) on a staging directory, held while a recording is open.

    No lock file: the kernel drops the lock when the process dies, SIGKILL too, so a
    staging directory whose lock can be taken belongs to no running recorder. BagError
    if another process holds it.
    """

    def __init__(self, root):
        self.root = Path(root)
        self._fd = os.open(self.root, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(self._fd)
            self._fd = None
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise BagError(self.root, 'is being recorded by a running process') from None
            raise

    def release(self) -> None:
        """Unlock (idempotent)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class BagFileWriter:
    """Write a new rosbag2 bag at path (it must not exist); see the module docstring.

    storage:      'mcap' or 'sqlite3'
    staged:       write beside path and rename on close() (the module docstring)
    flush_period: [s] a written message is on disk at most this long after write(), given
                  that write() or flush_if_due() is called
    chunk_bytes:  [bytes] an mcap chunk is written once it holds this much
    clock:        monotonic time source [s] (injectable for tests)
    custom_data:  {str: str} entries for metadata.yaml (read by close())
    """

    def __init__(self, path, storage: str = 'mcap', *, staged: bool = False,
                 flush_period: float = FLUSH_PERIOD, chunk_bytes: int = MAX_CHUNK_BYTES,
                 clock: Callable[[], float] = time.monotonic,
                 custom_data: Optional[Mapping[str, str]] = None, _store=None):
        if not flush_period > 0:
            raise InvalidInputError(f'flush_period must be > 0 s, got {flush_period}')
        if storage not in STORAGES:
            raise BagError(path, f'unknown storage plugin {storage!r}; valid: '
                           f'{sorted(STORAGES)}')
        self.path, self.storage, self._lock = Path(path), storage, None
        self.directory = self.path
        if _store is None:
            if self.path.exists():
                raise FileExistsError(f'bag {self.path} exists already, not overwriting it')
            if staged:
                self._stage()
            file = self.directory / (self.directory.name + STORAGES[storage])
            try:
                self.directory.mkdir(parents=False, exist_ok=False)
                _store = McapStorage(file, chunk_bytes) if storage == 'mcap' else \
                    Sqlite3Storage(file)
            except BaseException:
                self._unstage()
                raise
        self._store, self._flush_period, self._clock = _store, float(flush_period), clock
        self.storage_path = _store.final_path
        self._topics: Dict[str, Tuple[int, TopicInfo]] = {
            t.name: (i, t) for i, t in _store.topics}
        self._counts = {t.name: _store.counts.get(i, 0) for i, t in _store.topics}
        self._start_ns, self._end_ns = _store.start_ns, _store.end_ns
        self._pending_since: Optional[float] = None
        self.custom_data: Dict[str, str] = dict(custom_data or {})
        self.problems, self.dropped_bytes, self.tail_reason = [], 0, ''

    def _stage(self) -> None:
        root = staging_root(self.path)
        if root.exists():
            raise FileExistsError(
                f'{root} is left from an interrupted recording; recover it with '
                f'`samlfd bag reindex {root}`, or delete it first')
        root.mkdir(parents=True)
        self._lock, self.directory = StagingLock(root), root / self.path.name

    def _unstage(self, remove: bool = True) -> None:
        if self._lock is not None:
            self._lock.release()
            if remove:
                shutil.rmtree(self._lock.root, ignore_errors=True)
            self._lock = None

    @classmethod
    def reopen(cls, directory, *, flush_period: float = FLUSH_PERIOD,
               clock: Callable[[], float] = time.monotonic, force: bool = False
               ) -> 'BagFileWriter':
        """Open an existing bag (closed, or left by a crash) to add messages, then close().

        An mcap file is rebuilt from its good chunks (force is needed to drop a tail longer
        than a crash of this writer leaves, which would rather be damage); an sqlite3
        database rolls back what was not committed. custom_data of a readable
        metadata.yaml is kept. problems, dropped_bytes and tail_reason say what was found.
        """
        try:
            info = read_metadata(directory)
        except BagError:
            info = {}
        path = storage_file(directory, info)
        scan = scan_mcap(path) if path.suffix == STORAGES['mcap'] else None
        if scan is not None and scan.dropped_bytes > CRASH_TAIL_LIMIT and not force:
            raise BagError(path, f'rebuilding it would cut {scan.dropped_bytes} bytes from '
                           f'byte {scan.append_offset} on ({scan.tail_reason}), more than a '
                           'crash leaves: the file looks damaged; force (--force) cuts them '
                           'anyway')
        store = Sqlite3Storage(path, resume=True) if scan is None else \
            McapStorage.rebuild(path, scan)
        custom = info.get('custom_data')
        self = cls(directory, 'sqlite3' if scan is None else 'mcap', flush_period=flush_period,
                   clock=clock, _store=store, custom_data={
                       str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict)
                   else None)
        if scan is not None:
            self.problems, self.dropped_bytes = list(scan.problems), scan.dropped_bytes
            self.tail_reason = scan.tail_reason
        return self

    staging_path = property(lambda self: self.directory,
                            doc='The directory the bag is written into until close().')
    is_open = property(lambda self: self._store is not None, doc='True until close().')
    topics = property(lambda self: {name: t for name, (_, t) in self._topics.items()},
                      doc='{topic name: TopicInfo} of the bag.')
    counts = property(lambda self: dict(self._counts), doc='Messages written, per topic.')
    pending = property(lambda self: self._store.pending if self._store is not None else 0,
                       doc='Messages written but not yet on disk.')

    @property
    def next_flush_at(self) -> Optional[float]:
        """Clock time [s] at which flush_if_due() will flush (None: nothing waits)."""
        return None if self._pending_since is None else self._pending_since + self._flush_period

    def add_topic(self, topic: Union[TopicInfo, str], msgtype: Optional[str] = None, *,
                  latched: bool = False, qos: Optional[Sequence[Mapping]] = None) -> None:
        """Declare a topic; a topic of that name must not exist.

        topic: a TopicInfo, or a name with msgtype, a ROS 2 Jazzy type name ('pkg/msg/Type'),
        whose definition and RIHS01 hash come from rosbags' typestore; qos the offered
        profiles to record (default offered_qos(latched): latched is transient local,
        depth 1, so a replay latches it).
        """
        if not isinstance(topic, TopicInfo):
            topic = topic_info(topic, msgtype, qos or (offered_qos(latched),))
        if topic.name in self._topics:
            raise InvalidInputError(f'topic {topic.name!r} was added already')
        self._topics[topic.name] = (self._open().add_topic(topic), topic)
        self._counts[topic.name] = 0

    def write(self, topic: str, stamp_ns: int, data: bytes,
              msgtype: Optional[str] = None) -> None:
        """Write one serialized message received at stamp_ns [ns] on topic.

        msgtype, if given, declares the topic at its first message (add_topic's default
        QoS) and must match the type it has after.
        """
        store = self._open()
        known = self._topics.get(topic)
        if known is None and msgtype is not None:
            self.add_topic(topic, msgtype)
        elif known is None:
            raise InvalidInputError(f'topic {topic!r} was not added; added: '
                                    f'{sorted(self._topics)}')
        elif msgtype is not None and known[1].msgtype != msgtype:
            raise InvalidInputError(f'topic {topic!r} carries {known[1].msgtype}, got {msgtype}')
        stamp_ns = int(stamp_ns)
        if not 0 <= stamp_ns < 2 ** 63:
            raise InvalidInputError(f'stamp_ns must be in [0, 2^63) ns, got {stamp_ns}')
        store.write(self._topics[topic][0], stamp_ns, bytes(data))
        self._counts[topic] += 1
        first = self._start_ns is None
        self._start_ns = stamp_ns if first else min(self._start_ns, stamp_ns)
        self._end_ns = stamp_ns if first else max(self._end_ns, stamp_ns)
        now = self._clock()
        if store.pending == 0:
            self._pending_since = None  # the write filled a chunk, which went to disk
        elif self._pending_since is None:
            self._pending_since = now
        self.flush_if_due(now)

    def flush_if_due(self, now: Optional[float] = None) -> bool:
        """Flush if the oldest message not on disk has waited flush_period; True if so."""
        due = self.next_flush_at
        if self._store is None or due is None or \
                (self._clock() if now is None else now) < due:
            return False
        self.flush()
        return True

    def flush(self) -> None:
        """Put everything written so far on disk (mcap: a chunk; sqlite3: a commit)."""
        self._open().flush()
        self._pending_since = None

    def close(self, incomplete_reason: Optional[str] = None) -> Path:
        """Finish the storage file and metadata.yaml (a staged bag moves to path); return path.

        incomplete_reason, if given, is recorded in custom_data (INCOMPLETE_KEY). Closing a
        closed bag does nothing.
        """
        if self._store is None:
            return self.path
        store, self._store = self._store, None
        if incomplete_reason:
            self.custom_data[INCOMPLETE_KEY] = incomplete_reason
        topics = [t for _, t in sorted(self._topics.values(), key=lambda x: x[0])]
        info = build_metadata(self.storage, self.storage_path.name, topics, self._counts,
                              self._start_ns, self._end_ns, self.custom_data)
        try:
            store.close(metadata_text(info, in_file=False).strip())
            write_metadata(self.directory, info)
        except BaseException:
            store.abort()  # a staged bag stays for `samlfd bag reindex`
            self._unstage(remove=False)
            raise
        if self._lock is not None:
            self.directory.rename(self.path)
            self._unstage()
        return self.path

    def abort(self) -> None:
        """Close the storage file as it is, without summary or metadata.yaml.

        A staged bag stays in its staging directory, for `samlfd bag reindex`.
        """
        store, self._store = self._store, None
        if store is not None:
            store.abort()
        self._unstage(remove=False)

    def _open(self):
        if self._store is None:
            raise InvalidInputError(f'bag {self.path} is closed')
        return self._store

    def __enter__(self) -> 'BagFileWriter':
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        # close (not abort) on errors too: aborting would throw away every message so far
        self.close(None if exc_type is None else f'{exc_type.__name__}: {exc}')
        return False

    def __del__(self):
        if getattr(self, '_store', None) is not None and self._lock is not None:
            try:
                self.close('the bag writer was garbage-collected without close()')
            except Exception:  # noqa: BLE001 - nothing sensible to do in a finalizer
                pass
