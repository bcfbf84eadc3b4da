# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests for samlfd_ros.nodes.bag_io (rosbag2 bags via rosbags + rclpy serialization)."""
import numpy as np
import pytest

pytest.importorskip('rclpy')

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: E402
from rosbags.interfaces import QosDurability  # noqa: E402
from rosbags.rosbag2 import Reader  # noqa: E402
from rosbags.typesys import get_typestore, Stores  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from samlfd_ros.nodes import bag_io  # noqa: E402
from samlfd_ros.nodes import conversions as cv  # noqa: E402

pytestmark = pytest.mark.ros

JOINTS = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
          'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint']
T0_NS = 1_700_000_000_000_000_000
DEMO = '/samlfd/demonstration'


def _messages():
    """A deterministic mix: 20 joint states, 10 tcp poses, 2 demonstrations (topic order mixed)."""
    rng = np.random.default_rng(3)
    out = []
    for i in range(20):
        stamp_ns = T0_NS + i * 10_000_000
        out.append(('/joint_states', stamp_ns, cv.arrays_to_joint_state(
            JOINTS, rng.normal(size=6), rng.normal(size=6), stamp=stamp_ns * 1e-9)))
        if i % 2 == 0:
            out.append(('/tcp_pose', stamp_ns + 1, cv.arrays_to_pose_stamped(
                rng.normal(size=3), [0, 0, 0, 1.0], stamp=stamp_ns * 1e-9)))
    for k in (1, 2):
        out.append((DEMO, T0_NS + 300_000_000 + k, cv.arrays_to_path(
            rng.normal(size=(5 * k, 3)), stamps=np.arange(5 * k) * 0.1)))
    return out


def _write(path, storage, messages):
    with bag_io.BagWriter(path, storage=storage) as bag:
        bag.add_topic('/joint_states', JointState)
        bag.add_topic('/tcp_pose', PoseStamped)
        bag.add_topic(DEMO, Path, transient_local=True)
        for topic, stamp_ns, msg in messages:
            bag.write(topic, msg, stamp_ns)
    return path


@pytest.mark.parametrize('storage', sorted(bag_io.STORAGE_PLUGINS))
def test_bag_round_trip_checked_by_rosbags_reader(tmp_path, storage):
    """A written bag has the right topics, types, counts, QoS, stamps and contents.

    Checked twice: independently with rosbags' own Reader and typestore deserializer
    (which also proves the bag reads without rclpy), then with read_bag, exactly.
    """
    messages = _messages()
    path = _write(tmp_path / 'bag', storage, messages)
    assert not (tmp_path / '.bag.partial').exists()
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        topics = reader.topics
        assert {t: (i.msgtype, i.msgcount) for t, i in topics.items()} == {
            '/joint_states': ('sensor_msgs/msg/JointState', 20),
            '/tcp_pose': ('geometry_msgs/msg/PoseStamped', 10),
            DEMO: ('nav_msgs/msg/Path', 2),
        }
        assert reader.message_count == len(messages)
        qos = {t: i.connections[0].ext.offered_qos_profiles[0] for t, i in topics.items()}
        assert qos[DEMO].durability == QosDurability.TRANSIENT_LOCAL
        assert qos[DEMO].depth == 1
        assert qos['/joint_states'].durability == QosDurability.VOLATILE
        stored = [(c.topic, t, store.deserialize_cdr(raw, c.msgtype))
                  for c, t, raw in reader.messages()]
    expected = sorted(messages, key=lambda m: m[1])
    assert [(t, s) for t, s, _ in stored] == [(t, s) for t, s, _ in expected]
    for (topic, _, theirs), (_, _, ours) in zip(stored, expected):
        if topic == '/joint_states':
            assert list(theirs.name) == list(ours.name)
            np.testing.assert_array_equal(theirs.position, ours.position)
            np.testing.assert_array_equal(theirs.velocity, ours.velocity)
            assert theirs.header.stamp.nanosec == ours.header.stamp.nanosec
        elif topic == '/tcp_pose':
            assert theirs.pose.position.x == ours.pose.position.x
        else:
            assert [p.pose.position.z for p in theirs.poses] == \
                [p.pose.position.z for p in ours.poses]
    back = list(bag_io.read_bag(path))
    assert [(t, s) for t, s, _ in back] == [(t, s) for t, s, _ in expected]
    assert all(a == b for (_, _, a), (_, _, b) in zip(back, expected))


def test_bag_info_topics_and_filter(tmp_path):
    """bag_info counts per topic; bag_topics gives the replay QoS; read_bag filters topics."""
    path = _write(tmp_path / 'bag', 'mcap', _messages())
    assert bag_io.bag_info(path) == {
        '/joint_states': ('sensor_msgs/msg/JointState', 20),
        '/tcp_pose': ('geometry_msgs/msg/PoseStamped', 10),
        DEMO: ('nav_msgs/msg/Path', 2),
    }
    topics = bag_io.bag_topics(path)
    assert topics[DEMO].transient_local
    assert topics[DEMO].qos.reliability == ReliabilityPolicy.RELIABLE
    assert topics['/joint_states'].qos.durability == DurabilityPolicy.VOLATILE
    assert {t for t, _, _ in bag_io.read_bag(path, ['/tcp_pose'])} == {'/tcp_pose'}
    assert list(bag_io.read_bag(path, [])) == []
    with pytest.raises(ValueError, match='/nope'):
        list(bag_io.read_bag(path, ['/nope']))


def test_read_demonstration_returns_last_path(tmp_path):
    """read_demonstration gives the last Path on the topic, equal to what was written."""
    messages = _messages()
    path = _write(tmp_path / 'bag', 'sqlite3', messages)
    demo = bag_io.read_demonstration(path)
    assert demo == messages[-1][2]
    assert len(demo.poses) == 10
    with pytest.raises(ValueError, match='no topic'):
        bag_io.read_demonstration(path, topic='/other')
    with pytest.raises(ValueError, match='not nav_msgs/msg/Path'):
        bag_io.read_demonstration(path, topic='/tcp_pose')


@pytest.mark.parametrize('storage', sorted(bag_io.STORAGE_PLUGINS))
def test_failing_write_keeps_messages_so_far(tmp_path, storage):
    """An exception inside the with block still leaves a readable bag, marked incomplete."""
    path = tmp_path / 'bag'
    with pytest.raises(RuntimeError, match='sensor died'):
        with bag_io.BagWriter(path, storage=storage) as bag:
            bag.add_topic('/joint_states', JointState)
            for i in range(3):
                bag.write('/joint_states', cv.arrays_to_joint_state(JOINTS, np.full(6, i)), i)
            raise RuntimeError('sensor died')
    assert bag_io.bag_info(path) == {'/joint_states': ('sensor_msgs/msg/JointState', 3)}
    assert [m.position[0] for _, _, m in bag_io.read_bag(path)] == [0.0, 1.0, 2.0]
    assert 'sensor died' in (path / 'metadata.yaml').read_text()


def test_writer_refuses_bad_use(tmp_path):
    """Existing paths, unknown plugins, unknown topics and wrong types are refused clearly."""
    (tmp_path / 'exists').mkdir()
    with pytest.raises(FileExistsError, match='exists already'):
        bag_io.BagWriter(tmp_path / 'exists')
    with pytest.raises(ValueError, match='valid'):
        bag_io.BagWriter(tmp_path / 'b', storage='rosbag1')
    with bag_io.BagWriter(tmp_path / 'c') as bag:
        bag.add_topic('/js', JointState)
        with pytest.raises(ValueError, match='was not added'):
            bag.write('/other', JointState(), 0)
        with pytest.raises(TypeError, match='carries JointState'):
            bag.write('/js', Path(), 0)
        with pytest.raises(ValueError, match='added already'):
            bag.add_topic('/js', JointState)
    with pytest.raises(RuntimeError, match='closed'):
        bag.write('/js', JointState(), 0)
    with pytest.raises(FileNotFoundError, match='not a rosbag2 bag'):
        bag_io.bag_info(tmp_path / 'exists')


def test_type_names():
    """Type names map to rclpy classes and back; unknown names say so."""
    assert bag_io.message_type_name(JointState) == 'sensor_msgs/msg/JointState'
    assert bag_io.message_class('nav_msgs/msg/Path') is Path
    assert bag_io.message_class('nav_msgs/Path') is Path
    with pytest.raises(ValueError, match='not installed'):
        bag_io.message_class('no_such_msgs/msg/Thing')
