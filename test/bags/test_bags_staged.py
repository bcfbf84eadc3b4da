# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests for samlfd_ros.bags.BagFileWriter staged, writing CDR messages by type name (no rclpy).

Oracles: rosbags' Reader (messages, QoS), metadata.yaml read as plain YAML.
"""
import pytest
from rosbags.rosbag2 import Reader
import yaml

from samlfd_ros import bags
from samlfd_ros.bags import BagFileWriter

from bag_helpers import cdr, STORE, STRING, T0

POSE = 'geometry_msgs/msg/PoseStamped'


def pose_cdr(x):
    msg = STORE.types[POSE](
        header=STORE.types['std_msgs/msg/Header'](
            stamp=STORE.types['builtin_interfaces/msg/Time'](sec=1, nanosec=0), frame_id='b'),
        pose=STORE.types['geometry_msgs/msg/Pose'](
            position=STORE.types['geometry_msgs/msg/Point'](x=x, y=0.0, z=0.0),
            orientation=STORE.types['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0,
                                                                    w=1.0)))
    return bytes(STORE.serialize_cdr(msg, POSE))


def custom_data(bag):
    text = (bag / 'metadata.yaml').read_text(encoding='utf-8')
    return yaml.safe_load(text)['rosbag2_bagfile_information']['custom_data']


@pytest.mark.parametrize('storage', sorted(bags.STORAGES))
def test_cdr_messages_and_custom_data_land_in_the_bag(tmp_path, storage):
    """Messages written by topic and type name read back with rosbags in order; the
    custom_data given and added before close() are in metadata.yaml; a latched topic is
    offered transient local; the bag appears at path only once closed."""
    path = tmp_path / 'out' / 'lasa'
    with BagFileWriter(path, storage, staged=True,
                       custom_data={'samlfd.source': 'test'}) as bag:
        bag.add_topic('/samlfd/demonstration', 'nav_msgs/msg/Path', latched=True)
        for k in range(5):
            bag.write('/tcp_pose', T0 + k, pose_cdr(0.1 * k), POSE)
        bag.write('/chat', T0 + 9, cdr('hi'), STRING)
        bag.custom_data['samlfd.frame_offset'] = '0.4 0 0.3'
        assert not path.exists() and bag.staging_path.is_dir()
        assert bag.counts == {'/samlfd/demonstration': 0, '/tcp_pose': 5, '/chat': 1}
    assert not bags.staging_root(path).exists()
    assert custom_data(path) == {'samlfd.source': 'test', 'samlfd.frame_offset': '0.4 0 0.3'}
    with Reader(path) as reader:
        got = [(c.topic, t, STORE.deserialize_cdr(raw, c.msgtype)) for c, t, raw
               in reader.messages()]
        durability = {c.topic: c.ext.offered_qos_profiles[0].durability.name
                      for c in reader.connections}
    assert [(t, s) for t, s, _ in got] == [('/tcp_pose', T0 + k) for k in range(5)] + [
        ('/chat', T0 + 9)]
    assert [m.pose.position.x for _, _, m in got[:5]] == [0.1 * k for k in range(5)]
    assert durability == {'/samlfd/demonstration': 'TRANSIENT_LOCAL',
                          '/tcp_pose': 'VOLATILE', '/chat': 'VOLATILE'}


def test_refusals_and_an_error_inside_the_block(tmp_path):
    """A topic keeps its type, an unknown type is named, an existing path is refused; an
    exception inside the with block still closes the bag, marked incomplete."""
    path = tmp_path / 'bag'
    with pytest.raises(RuntimeError, match='boom'):
        with BagFileWriter(path, staged=True) as bag:
            bag.write('/chat', T0, cdr('a'), STRING)
            with pytest.raises(ValueError, match='carries std_msgs/msg/String'):
                bag.write('/chat', T0 + 1, pose_cdr(0.0), POSE)
            with pytest.raises(ValueError, match='not/msg/There'):
                bag.write('/other', T0 + 2, b'', 'not/msg/There')
            raise RuntimeError('boom')
    assert 'boom' in custom_data(path)[bags.INCOMPLETE_KEY]
    assert bag.counts == {'/chat': 1}
    with pytest.raises(FileExistsError, match='exists already'):
        BagFileWriter(path, staged=True)
    with pytest.raises(ValueError, match='zip'):
        BagFileWriter(tmp_path / 'other', storage='zip', staged=True)
