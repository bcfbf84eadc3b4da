# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests for the bag_replay node: order, timing, QoS and the process entry point."""
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

# Own DDS domain per test process, set before rclpy initialises any context (rcl reads
# it at init); localhost-only discovery keeps the tests off the network.

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from samlfd_ros.nodes import bag_io  # noqa: E402
from samlfd_ros.nodes import conversions as cv  # noqa: E402
from samlfd_ros.nodes.bag_replay import BagReplay  # noqa: E402
from samlfd_ros.nodes.common import (BackgroundSpinner, CLOCK_QOS, LATCHED_QOS,  # noqa: E402
                                     RELIABLE_QOS)

pytestmark = pytest.mark.ros

JOINTS = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
          'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint']
DEMO = '/samlfd/demonstration'
T0_NS = 1_000_000_000_000
# irregular gaps [s] between consecutive recorded messages
GAPS = [0.0, 0.04, 0.10, 0.02, 0.06, 0.08, 0.03, 0.12, 0.05, 0.04]


class Spinner:
    """Spin nodes in a background thread for the length of a with block."""

    def __init__(self, context, *nodes):
        self.executor = SingleThreadedExecutor(context=context)
        for node in nodes:
            self.executor.add_node(node)
        self._spinner = None

    def __enter__(self):
        self._spinner = BackgroundSpinner(self.executor)
        return self

    def __exit__(self, *exc):
        self._spinner.close()


def _write_bag(path):
    """A bag alternating /joint_states and /tcp_pose at GAPS, then a latched demonstration."""
    rng = np.random.default_rng(4)
    written = []
    stamp_ns = T0_NS
    with bag_io.BagWriter(path, storage='mcap') as bag:
        bag.add_topic('/joint_states', JointState)
        bag.add_topic('/tcp_pose', PoseStamped)
        bag.add_topic(DEMO, Path, transient_local=True)
        for k, gap in enumerate(GAPS):
            stamp_ns += int(gap * 1e9)
            if k % 2 == 0:
                topic, msg = '/joint_states', cv.arrays_to_joint_state(JOINTS, rng.normal(size=6))
            else:
                topic, msg = '/tcp_pose', cv.arrays_to_pose_stamped(rng.normal(size=3))
            bag.write(topic, msg, stamp_ns)
            written.append((topic, stamp_ns, msg))
        demo = cv.arrays_to_path(rng.normal(size=(30, 3)), stamps=np.arange(30) * 0.01)
        bag.write(DEMO, demo, stamp_ns + 1)
        written.append((DEMO, stamp_ns + 1, demo))
    return path, written


def _replay_node(ctx, bag, **params):
    overrides = [Parameter('bag', value=str(bag))] + [
        Parameter(k, value=v) for k, v in params.items()]
    return BagReplay(context=ctx, parameter_overrides=overrides)


def test_subscriber_gets_every_message_in_order_with_scaled_timing(ctx, tmp_path):
    """Every message arrives once, in recorded order, with gaps = recorded gaps / rate."""
    bag, written = _write_bag(tmp_path / 'bag')
    rate = 2.0
    replay = _replay_node(ctx, bag, rate=rate)
    listener = rclpy.create_node('listener', context=ctx)
    received = []
    for topic, msg_type, qos in (('/joint_states', JointState, RELIABLE_QOS),
                                 ('/tcp_pose', PoseStamped, RELIABLE_QOS),
                                 (DEMO, Path, LATCHED_QOS)):
        listener.create_subscription(
            msg_type, topic,
            lambda msg, topic=topic: received.append((topic, time.monotonic(), msg)), qos)
    try:
        with Spinner(ctx, listener):
            assert replay.wait_for_subscribers(timeout=5.0), replay.subscriber_counts()
            assert replay.replay_once() == len(written)
            deadline = time.monotonic() + 3.0
            while len(received) < len(written) and time.monotonic() < deadline:
                time.sleep(0.01)
    finally:
        replay.destroy_node()
        listener.destroy_node()
    assert [t for t, _, _ in received] == [t for t, _, _ in written]
    assert all(got == sent for (_, _, got), (_, _, sent) in zip(received, written))
    recv_gaps = np.diff([t for _, t, _ in received])
    want_gaps = np.diff([s for _, s, _ in written]) * 1e-9 / rate
    # a generous 25 ms per gap: a loaded CI machine schedules threads late, not early
    np.testing.assert_allclose(recv_gaps, want_gaps, atol=0.025)
    span = received[-1][1] - received[0][1]
    assert abs(span - want_gaps.sum()) < 0.04, (span, want_gaps.sum())


def test_latched_demonstration_reaches_late_subscriber(ctx, tmp_path):
    """The transient-local demonstration is received by a subscriber created after replay."""
    bag, written = _write_bag(tmp_path / 'bag')
    replay = _replay_node(ctx, bag, rate=10.0, topics=[DEMO, '/joint_states'])
    assert replay.topics == [DEMO, '/joint_states']
    assert replay.replay_once() == 1 + sum(t == '/joint_states' for t, _, _ in written)
    late = rclpy.create_node('late_listener', context=ctx)
    got = []
    late.create_subscription(Path, DEMO, got.append, LATCHED_QOS)
    try:
        with Spinner(ctx, late):
            deadline = time.monotonic() + 5.0
            while not got and time.monotonic() < deadline:
                time.sleep(0.01)
    finally:
        replay.destroy_node()
        late.destroy_node()
    assert len(got) == 1
    assert got[0] == written[-1][2]


def test_clock_follows_the_bag_timeline_and_holds_while_paused(ctx, tmp_path):
    """clock:=200 publishes the bag's time on /clock: nothing before the first message,
    never backwards, advancing at `rate` x real time, held while paused, and at the last
    stamp once the bag has ended (what ros2 bag play --clock does)."""
    bag, written = _write_bag(tmp_path / 'bag')
    rate = 2.0
    replay = _replay_node(ctx, bag, rate=rate, clock=200.0)
    listener = rclpy.create_node('clock_listener', context=ctx)
    ticks = []  # (monotonic s when received, bag time ns)
    listener.create_subscription(
        Clock, '/clock',
        lambda m: ticks.append((time.monotonic(), m.clock.sec * 10 ** 9 + m.clock.nanosec)),
        CLOCK_QOS)
    first_ns, last_ns = written[0][1], written[-1][1]
    try:
        with Spinner(ctx, replay, listener):
            deadline = time.monotonic() + 5.0
            while replay._clock_pub.get_subscription_count() == 0:
                assert time.monotonic() < deadline, 'no /clock subscriber matched'
                time.sleep(0.01)
            time.sleep(0.1)
            assert ticks == []  # no bag time before the first message
            player = threading.Thread(target=replay.replay_once)
            player.start()
            time.sleep(0.12)  # inside the bag (0.27 s long at rate 2)
            before_pause = len(ticks)
            replay.set_parameters([Parameter('paused', value=True)])
            time.sleep(0.1)  # let the player see the pause
            held_from = len(ticks)
            time.sleep(0.3)
            held = [ns for _, ns in ticks[held_from:]]
            replay.set_parameters([Parameter('paused', value=False)])
            player.join(timeout=10.0)
            time.sleep(0.1)
    finally:
        replay.destroy_node()
        listener.destroy_node()
    stamps = np.array([ns for _, ns in ticks])
    assert stamps.size > 20
    assert stamps.min() >= first_ns and stamps.max() == last_ns
    assert np.all(np.diff(stamps) >= 0), 'the bag clock went backwards'
    assert stamps[-1] == last_ns  # held at the end
    assert len(held) > 20 and max(held) - min(held) == 0, 'the clock moved while paused'
    # while playing (before the pause) the bag time advances at rate x real time
    playing = [(t, ns) for t, ns in ticks[:before_pause] if ns > first_ns]
    assert len(playing) > 5
    t, ns = np.array(playing).T
    slope = np.polyfit(t - t[0], (ns - ns[0]) * 1e-9, 1)[0]
    assert abs(slope - rate) < 0.3 * rate, slope


def test_bad_configuration_is_refused(ctx, tmp_path):
    """Empty bag path, unknown topics and out-of-range rates are refused with a reason."""
    bag, _ = _write_bag(tmp_path / 'bag')
    with pytest.raises(ValueError, match='"bag" is empty'):
        BagReplay(context=ctx)
    with pytest.raises(ValueError, match='/nope'):
        _replay_node(ctx, bag, topics=['/nope'])
    with pytest.raises(FileNotFoundError, match='not a rosbag2 bag'):
        _replay_node(ctx, tmp_path)
    replay = _replay_node(ctx, bag)
    try:
        result = replay.set_parameters([Parameter('rate', value=0.0)])[0]
        assert not result.successful and 'rate' in result.reason
        assert replay.set_parameters([Parameter('rate', value=3.0)])[0].successful
    finally:
        replay.destroy_node()


def test_console_script_in_another_process(ctx, tmp_path):
    """`python -m samlfd_ros.nodes.bag_replay` plays the bag to a subscriber in this process.

    This is real inter-process DDS: the latched demonstration arrives and the process
    exits 0 by itself after start_delay + the bag + linger.
    """
    bag, written = _write_bag(tmp_path / 'bag')
    listener = rclpy.create_node('process_listener', context=ctx)
    got = []
    listener.create_subscription(Path, DEMO, got.append, LATCHED_QOS)
    cmd = [sys.executable, '-m', 'samlfd_ros.nodes.bag_replay', '--ros-args',
           '-p', f'bag:={bag}', '-p', 'rate:=5.0', '-p', 'start_delay:=1.0',
           '-p', 'linger:=0.5']
    try:
        with Spinner(ctx, listener):
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=30,
                                  env=dict(os.environ))
            deadline = time.monotonic() + 2.0
            while not got and time.monotonic() < deadline:
                time.sleep(0.01)
    finally:
        listener.destroy_node()
    assert proc.returncode == 0, proc.stderr
    assert 'published 11 of 11 messages' in proc.stderr + proc.stdout
    assert got and got[-1] == written[-1][2]
