# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""A recorded skill into a bag: placed in the arm's reach and written without rclpy.

:func:`import_skill` is ``samlfd bag import`` (bag_cli) and the first step of
``samlfd-demo --skill``: the demonstration of a source (``samlfd_ros.core.io``) is placed
by ``samlfd_ros.core.placement`` and stored as one latched nav_msgs/Path on
/samlfd/demonstration, each pose stamped with its time, serialised by
nodes.cdr.arrays_to_path_cdr and written by bags.BagFileWriter; the placement goes into
the bag's custom_data.
"""
from pathlib import Path
from typing import Optional

from samlfd_ros import bags
from samlfd_ros.core.errors import InvalidInputError
from samlfd_ros.core.io import load_demonstration
from samlfd_ros.core.placement import place, Placement, Rule
from samlfd_ros.nodes import interfaces
from samlfd_ros.nodes.cdr import arrays_to_path_cdr

#: The bag's storage plugin (what Jazzy's ros2 bag records by default).
IMPORT_STORAGE = 'mcap'


def import_skill(source: str, out, rule: Optional[Rule] = None,
                 frame_id: str = 'base_link') -> Placement:
    """Write the demonstration of ``source``, placed by ``rule``, into a new bag at ``out``.

    rule None: the placement rule of the data's dimension (placement.default_rule).
    Returns the Placement written. Raises DataFileError / InvalidInputError naming the
    source or the bag (an unreadable source, a bag that exists already).
    """
    placement = place(load_demonstration(source), rule)
    out = Path(out)
    topic = interfaces.resolve(interfaces.DEMONSTRATION, '/')
    stamp = float(placement.times[-1])
    cdr = arrays_to_path_cdr(placement.positions, placement.quaternions, placement.times,
                             frame_id=frame_id, stamp=stamp)
    try:
        writer = bags.BagFileWriter(out, IMPORT_STORAGE, staged=True,
                                    custom_data=placement.metadata())
    except FileExistsError as exc:
        raise InvalidInputError(f'{exc}; choose another OUT') from None
    with writer:
        writer.add_topic(topic, 'nav_msgs/msg/Path', latched=True)
        writer.write(topic, int(round(stamp * 1e9)), cdr)
    return placement


__all__ = ['IMPORT_STORAGE', 'import_skill']
