# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""rosbag2 bags without rclpy: writing that a crash loses little of, and recovery.

One module per job:
    metadata        a bag's topics (TopicInfo, from rosbags' typestore), metadata.yaml
                    (written once, at close), BagError (names the file and what is wrong)
    mcap_storage    the .mcap storage file on the `mcap` library: its Writer (CRC'd chunks,
                    flushed and fsync'd on the writer's schedule) and StreamReader (scan_mcap)
    sqlite3_storage the .db3 storage file (batched commits; why it stays: its docstring)
    writer          BagFileWriter: CDR messages into a bag, on disk within FLUSH_PERIOD;
                    staged while open (StagingLock); reopen() to extend or rebuild one
    recovery        reindex, recover_partial, diagnose (`samlfd bag reindex`)

Reading is rosbags' Reader (nodes/bag_io adds rclpy messages on top of all this).
"""
from samlfd_ros.bags.mcap_storage import MAX_CHUNK_BYTES, McapScan, scan_mcap
from samlfd_ros.bags.metadata import (BAG_VERSION, BagError, INCOMPLETE_KEY, offered_qos,
                                      read_metadata, RECOVERED_KEY, storage_file, STORAGES,
                                      topic_info, TopicInfo, typestore)
from samlfd_ros.bags.recovery import diagnose, find_partials, recover_partial, reindex, \
    ReindexReport
from samlfd_ros.bags.writer import BagFileWriter, FLUSH_PERIOD, staging_root, StagingLock

__all__ = [
    'BAG_VERSION', 'BagError', 'BagFileWriter', 'FLUSH_PERIOD', 'INCOMPLETE_KEY',
    'MAX_CHUNK_BYTES', 'McapScan', 'RECOVERED_KEY', 'ReindexReport', 'STORAGES',
    'StagingLock', 'TopicInfo', 'diagnose', 'find_partials', 'offered_qos', 'read_metadata',
    'recover_partial', 'reindex', 'scan_mcap', 'staging_root', 'storage_file', 'topic_info',
    'typestore',
]
