# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""Tests for the executor node, in-process with an in-process sim_bridge: tool paths (IK)
and joint paths (no IK)."""
import contextlib
import threading
import time

import numpy as np
import pytest

# Own DDS domain per test module, set before rclpy initialises any context (rcl reads it
# at init); localhost-only discovery keeps the tests off the network.

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Path
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from samlfd_ros.nodes import conversions as cv
from samlfd_ros.nodes.common import BackgroundSpinner
from samlfd_ros.nodes.qos import (COMMAND_QOS, EVENT_QOS, REPRODUCTION_LIVE_QOS, STATE_QOS,
                                  STREAM_QOS)
from samlfd_ros.nodes.executor import _carried_forward, PathExecutor
from samlfd_ros.nodes.intake import TopicIntake
from samlfd_ros.nodes.sim_bridge import SimBridge
from samlfd_ros.robot import kinematics
from samlfd_ros.robot.model import load_robot

from node_waits import future_result, wait_for

pytestmark = pytest.mark.ros

ROBOT = load_robot('ur5e')
HOME_POS, HOME_QUAT = kinematics.fk_pose(ROBOT, ROBOT.home)


def _arc(n=120, offset=(0.0, 0.0, 0.0)):
    """A 20 cm planar arc (bulging 5 cm) starting near the home tool0 position, (n, 3)."""
    s = np.linspace(0.0, 1.0, n)
    return HOME_POS + np.asarray(offset) + np.column_stack(
        [0.2 * s, 0.05 * np.sin(np.pi * s), -0.03 * s])


class Harness:
    """sim_bridge + executor + a client node, all spun by one MultiThreadedExecutor."""

    def __init__(self, context, executor_params=None):
        # 100 Hz of sim time at 3x: three nodes share one GIL here, and the monitor needs
        # samples, not a dense stream
        self.sim = SimBridge(context=context, parameter_overrides=[
            Parameter('rate_factor', value=3.0), Parameter('publish_rate', value=100.0)])
        # In-process the simulation can fall well below real time (one GIL for three
        # nodes); tracking is judged on sim time, so only the wall-clock allowance grows.
        # These tests send paths and wait for their results: auto_execute on (the
        # configured default is off, test_a_reproduce_is_a_query_... checks it).
        params = dict({'timeout_margin': 90.0, 'auto_execute': True},
                      **(executor_params or {}))
        self.node = PathExecutor(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        self.client = rclpy.create_node('client', context=context)
        self.lock = threading.Condition()  # every callback notifies it; waits sleep on it
        self.results = []
        self.joint_states = []
        self.joint_stamps = []
        self.joint_velocities = []
        self.client.create_subscription(DiagnosticStatus, '/samlfd/execution_result',
                                        self._on_result, EVENT_QOS)
        # taken on an intake thread, as the nodes do: through the executor this stream
        # cost the process most of a core and starved the in-process simulation
        self.joint_intake = TopicIntake(self.client, JointState, '/joint_states', STREAM_QOS,
                                        on_message=self._on_js)
        # latched, like samlfd_server's reproduction publisher
        self.path_pub = self.client.create_publisher(Path, '/samlfd/reproduction',
                                                     STATE_QOS)
        # joint paths: latched (as the server's) and plain volatile (as ros2 topic pub)
        self.joint_pub = self.client.create_publisher(
            JointTrajectory, '/samlfd/joint_reproduction', STATE_QOS)
        self.joint_live_pub = self.client.create_publisher(
            JointTrajectory, '/samlfd/joint_reproduction', REPRODUCTION_LIVE_QOS)
        self.sent = []  # trajectories on the controller's topic, as sent
        self.client.create_subscription(
            JointTrajectory, '/scaled_joint_trajectory_controller/joint_trajectory',
            self._on_sent, COMMAND_QOS)
        self.states = []  # the executor's state messages, decoded
        self.client.create_subscription(DiagnosticStatus, '/samlfd/executor_state',
                                        self._on_state, STATE_QOS)
        self.execute = self.client.create_client(Trigger, '/executor/execute')
        self.traj_pub = self.client.create_publisher(
            JointTrajectory, '/scaled_joint_trajectory_controller/joint_trajectory',
            COMMAND_QOS)
        executor = MultiThreadedExecutor(num_threads=6, context=context)
        for node in (self.sim, self.node, self.client):
            executor.add_node(node)
        self.spinner = BackgroundSpinner(executor)

    def _on_result(self, msg):
        with self.lock:
            self.results.append(cv.diagnostic_to_dict(msg))
            self.lock.notify_all()

    def _on_sent(self, msg):
        with self.lock:
            self.sent.append(msg)
            self.lock.notify_all()

    def _on_state(self, msg):
        with self.lock:
            self.states.append(cv.diagnostic_to_dict(msg))
            self.lock.notify_all()

    def _on_js(self, msg):
        q, dq, _ = cv.joint_state_to_arrays(msg, ROBOT.joint_names)
        with self.lock:
            self.joint_states.append(q)
            self.joint_stamps.append(cv.to_seconds(msg.header.stamp))
            self.joint_velocities.append(dq)
            self.lock.notify_all()

    def wait(self, predicate, timeout=120.0, what='condition'):
        """Wait until predicate() holds, looked at on every joint state and result."""
        with self.lock:
            if not self.lock.wait_for(predicate, timeout):
                raise AssertionError(f'timed out waiting for {what}')

    def wait_sim_time(self, seconds, timeout=120.0):
        """Wait until the joint states' clock has advanced ``seconds`` from now."""
        with self.lock:
            t = self.joint_stamps[-1] + seconds
        self.wait(lambda: self.joint_stamps[-1] >= t, timeout, f'sim time {t:.3f} s')

    def publish(self, msg, pub=None):
        pub = pub or (self.joint_pub if isinstance(msg, JointTrajectory) else self.path_pub)
        wait_for(lambda: pub.get_subscription_count() > 0, 5.0)
        pub.publish(msg)

    def next_result(self, n_before, timeout=120.0):
        self.wait(lambda: len(self.results) > n_before, timeout, 'an execution result')
        with self.lock:
            return self.results[n_before]

    def wait_idle(self, timeout=120.0):
        """Wait until the executor runs nothing (an earlier test's plan may still run)."""
        self.wait(lambda: not self.node._busy.locked(), timeout, 'the executor idle')

    def q(self):
        with self.lock:
            return self.joint_states[-1].copy()


@contextlib.contextmanager
def harness(executor_params=None):
    context = rclpy.Context()
    rclpy.init(context=context)
    h = Harness(context, executor_params)
    try:
        h.wait(lambda: len(h.joint_states) > 5 and h.node._latest is not None,
               what='joint states')
        yield h
    finally:
        h.joint_intake.close()
        h.spinner.close()
        for node in (h.node, h.sim, h.client):
            node.destroy_node()
        context.try_shutdown()


@pytest.fixture(scope='module')
def h():
    """One harness for the module (building MuJoCo and discovery cost seconds)."""
    with harness() as running:
        yield running


def _float(result, key):
    return float(result['values'][key])


def test_reachable_arc_is_executed_within_5_mm(h):
    """A 20 cm arc 2 cm from the home tool0 pose (at its orientation) is executed with
    success: an approach, then the arc with tool0 RMS error under 5 mm and the end
    within goal_tolerance; the measured joint velocities stay within speed_scale (0.5)
    of the limits (3 % slack for the servo)."""
    positions = _arc(offset=(0.0, 0.0, 0.02))
    n_before = len(h.results)
    n_js = len(h.joint_states)
    h.publish(cv.arrays_to_path(positions, np.tile(HOME_QUAT, (len(positions), 1))))
    result = h.next_result(n_before)
    assert result['level_name'] == 'OK', result['message']
    assert result['values']['success'] == 'True'
    assert _float(result, 'rms_error') < 0.005
    assert _float(result, 'final_error') < 0.005
    assert _float(result, 'approach_duration') > 0.0
    assert int(result['values']['n_waypoints']) == len(positions)
    assert int(result['values']['n_samples']) > 30
    tool0, _ = kinematics.fk_pose(ROBOT, h.q())
    assert np.linalg.norm(tool0 - positions[-1]) < 0.005
    with h.lock:
        speeds = np.abs(np.array(h.joint_velocities[n_js:]))
    assert np.max(speeds / ROBOT.limits.velocity) <= 0.5 * 1.03


def test_clock_now_follows_the_simulation_clock_at_its_rate(h):
    """The executor's estimate of the joint states' clock now (the latest stamp carried
    forward at the measured rate) agrees with the simulation's own clock, read in the same
    instant, within 0.1 s of simulation time (rate_factor 3, less when the machine slows
    it); a latest joint state that waited 0.5 s of wall time is carried forward by 0.5 s
    times the rate."""
    node = h.node
    h.wait(lambda: node._rate_anchor is not None and
           node._rate_anchor is not node._latest and node._clock_rate != 1.0,
           what='a measured rate')
    gaps = []
    for _ in range(20):
        gaps.append(node.clock_now() - h.sim.sim_time())
    assert np.median(np.abs(gaps)) < 0.1, gaps
    latest = node._latest
    now = latest.received_s + 0.5
    assert _carried_forward(latest, 2.5, now, 2.0) == pytest.approx(latest.stamp_s + 1.25)
    # a stream that stopped is not extrapolated (the execution is refused then anyway)
    assert _carried_forward(latest, 2.5, now + 2.0, 2.0) == latest.stamp_s


@pytest.mark.parametrize('gap', [0.002, 0.01, 0.04])
def test_arm_a_few_mrad_from_the_first_waypoint_executes(h, gap):
    """With the arm 2, 10 or 40 mrad from the path's first configuration (a two-sample
    approach, which used to take 1e299 s and be refused by the trajectory conversion)
    the path is executed with success and a short approach."""
    positions = _arc(n=40, offset=(0.0, 0.0, 0.02))
    quats = np.tile(HOME_QUAT, (40, 1))
    first = kinematics.path_ik(ROBOT, positions[:1], quats[:1], h.q()).q[0]
    target = first + gap
    h.traj_pub.publish(cv.arrays_to_joint_trajectory(
        ROBOT.joint_names, [1.0], [target], [np.zeros(6)]))
    h.wait(lambda: np.max(np.abs(h.joint_states[-1] - target)) < 2e-4
           and np.max(np.abs(h.node._latest.q_rad - target)) < 2e-4, what='the arm there')
    n_before = len(h.results)
    h.publish(cv.arrays_to_path(positions, quats))
    result = h.next_result(n_before)
    assert result['level_name'] == 'OK', result['message']
    assert 0.0 < _float(result, 'approach_duration') < 1.0


def test_unreachable_path_is_refused_before_moving(h):
    """A path 2 m away is refused with a reason naming its first waypoint, and the joint
    states do not change."""
    q0 = h.q()
    n_before = len(h.results)
    positions = _arc(n=30, offset=(2.0, 0.0, 0.0))
    h.publish(cv.arrays_to_path(positions, np.tile(HOME_QUAT, (30, 1))))
    result = h.next_result(n_before)
    assert result['level_name'] == 'ERROR'
    assert 'waypoint 0 of 30 unreachable' in result['message']
    # a trajectory sent would start start_delay (0.5 s) of sim time later: wait past it
    h.wait_sim_time(h.node.settings.start_delay + 0.5)
    np.testing.assert_allclose(h.q(), q0, atol=1e-4)


@pytest.mark.parametrize('kind, reason', [
    ('empty', 'empty'),
    ('nan', 'NaN'),
    ('frame', "frame 'world'"),
    ('zero quaternions', 'not a unit quaternion'),
])
def test_bad_paths_are_refused_with_a_reason(h, kind, reason):
    """Empty, NaN, wrong-frame and orientation-less paths are refused with a reason, the
    arm stays where it is and the node keeps serving."""
    positions = _arc(n=20)
    quats = np.tile(HOME_QUAT, (20, 1))
    frame = 'base_link'
    if kind == 'empty':
        positions, quats = positions[:0], quats[:0]
    elif kind == 'nan':
        positions[5, 1] = np.nan
    elif kind == 'frame':
        frame = 'world'
    elif kind == 'zero quaternions':
        quats = np.zeros((20, 4))
    msg = cv.arrays_to_path(np.zeros((len(positions), 3)), None, frame_id=frame) \
        if kind == 'nan' else cv.arrays_to_path(positions, quats, frame_id=frame)
    if kind == 'nan':
        for pose, p, q in zip(msg.poses, positions, quats):
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = p
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = q
    _refused(h, msg, reason)


def _refused(h, msg, reason):
    """Publish a plan that must be refused naming ``reason``; the arm must not move."""
    q0 = h.q()
    n_before = len(h.results)
    h.publish(msg)
    result = h.next_result(n_before)
    assert result['level_name'] == 'ERROR'
    assert reason in result['message'], result['message']
    np.testing.assert_allclose(h.q(), q0, atol=1e-4)
    return result


def test_execute_service_runs_the_last_path_and_answers_when_done(h):
    """With auto_execute off a path is only stored; ~/execute then runs it (slerp mode,
    from the path's first to last orientation) and answers success after completion,
    while joint states keep flowing."""
    assert all(r.successful for r in h.node.set_parameters([
        Parameter('auto_execute', value=False), Parameter('orientation_mode', value='slerp')]))
    try:
        positions = _arc(n=60, offset=(0.0, -0.03, 0.0))
        quats = np.tile(HOME_QUAT, (60, 1))
        n_before = len(h.results)
        h.publish(cv.arrays_to_path(positions, quats))
        h.wait(lambda: h.node._last_plan is not None and h.node._last_plan.n_points == 60,
               10.0, 'the path stored')
        assert h.execute.wait_for_service(timeout_sec=10.0)
        n_js = len(h.joint_states)
        answer = future_result(h.execute.call_async(Trigger.Request()), 40.0)
        assert answer is not None and answer.success, answer
        # stored, not executed: an execution on arrival would have reported first (one
        # publisher, in order), so the first result since is the service's own
        h.wait(lambda: any(r['message'] == answer.message for r in h.results[n_before:]),
               10.0, "the service's result")
        assert h.results[n_before]['message'] == answer.message
        assert 'RMS' in answer.message
        assert len(h.joint_states) > n_js + 50  # not blocked by the waiting service
        tool0, _ = kinematics.fk_pose(ROBOT, h.q())
        assert np.linalg.norm(tool0 - positions[-1]) < 0.005
    finally:
        h.node.set_parameters([Parameter('auto_execute', value=True),
                               Parameter('orientation_mode', value='path')])


def test_latched_path_from_before_start_up_is_stored_not_run(h):
    """An executor started after a latched path was published receives it but does not
    run it by itself (a restarted executor must not replay an old motion)."""
    n_before = len(h.results)
    h.publish(cv.arrays_to_path(np.zeros((0, 3))))  # refused by the running executor
    h.next_result(n_before)
    # in its own namespace (no joint path of another test reaches it), but on this test's
    # plan and result topics
    late = PathExecutor(context=h.node.context, namespace='/late', parameter_overrides=[
        Parameter('auto_execute', value=True),
        Parameter('reproduction_topic', value='/samlfd/reproduction'),
        Parameter('result_topic', value='/samlfd/execution_result'),
        Parameter('joint_states_topic', value='/joint_states')])
    h.spinner.executor.add_node(late)
    try:
        h.wait(lambda: late._last_plan is not None, 10.0, 'the latched path')
        # ~/execute runs the stored path now (refused: it is empty); had the latched path
        # run on arrival, its refusal would have come first (one publisher, in order)
        execute = h.client.create_client(Trigger, '/late/executor/execute')
        assert execute.wait_for_service(timeout_sec=10.0)
        answer = future_result(execute.call_async(Trigger.Request()), 30.0)
        assert answer is not None and not answer.success and 'empty' in answer.message
        h.wait(lambda: any(r['message'] == answer.message for r in h.results[n_before + 1:]),
               10.0, "the late executor's result")
        assert h.results[n_before + 1]['message'] == answer.message  # it did not run
    finally:
        h.spinner.executor.remove_node(late)
        late.destroy_node()


def test_a_path_before_the_first_joint_state_waits_for_it_then_refuses(h):
    """An executor that has no joint state yet (here: its stream remapped to a topic nobody
    publishes) does not refuse a path at once: it waits joint_state_timeout for the stream
    to match, then refuses with the reason. The wait is what an executor started together
    with the driver needs."""
    h.publish(cv.arrays_to_path(_arc(n=20), np.tile(HOME_QUAT, (20, 1))))  # latched
    lone = PathExecutor(context=h.node.context, namespace='/lone', parameter_overrides=[
        Parameter('auto_execute', value=False), Parameter('joint_state_timeout', value=0.5),
        Parameter('reproduction_topic', value='/samlfd/reproduction'),
        Parameter('joint_states_topic', value='nobody_publishes')])
    h.spinner.executor.add_node(lone)
    try:
        h.wait(lambda: lone._last_plan is not None, 10.0, 'the latched path')
        execute = h.client.create_client(Trigger, '/lone/executor/execute')
        assert execute.wait_for_service(timeout_sec=10.0)
        t0 = time.monotonic()
        answer = future_result(execute.call_async(Trigger.Request()), 30.0)
        waited = time.monotonic() - t0
        assert answer is not None and not answer.success
        assert 'no joint state in the last 0.5 s' in answer.message, answer.message
        assert waited >= 0.5, waited
    finally:
        h.spinner.executor.remove_node(lone)
        lone.destroy_node()


# --------------------------------------------------------------------------- joint paths

def _joint_msg(q_path, names=None, stamp_ns=0):
    """A JointTrajectory of q_path (K, n) [rad] 0.05 s apart, stamped stamp_ns."""
    names = list(ROBOT.joint_names) if names is None else names
    msg = cv.arrays_to_joint_trajectory(names, 0.05 * np.arange(len(q_path)), q_path)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 10 ** 9)
    return msg


def _distance_to_polyline(points, line):
    """(P,) Euclidean distance of each point (P, n) to the polyline through line (M, n)."""
    a, ab = line[:-1], np.diff(line, axis=0)
    t = np.einsum('pmn,mn->pm', points[:, None] - a[None], ab) / np.maximum(
        np.einsum('mn,mn->m', ab, ab), 1e-18)
    nearest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)


def _flipped_wrist_path(q_now, n=60):
    """A joint path (n, 6) near q_now but on the other wrist branch: every joint moves.

    The UR wrist flip (wrist_1 + pi, -wrist_2, wrist_3 + pi) keeps every tool pose, so its
    tool path is one that IK seeded from q_now solves on q_now's branch instead: a plan
    through task space could not give these joints.
    """
    s = np.linspace(0.0, 1.0, n)[:, None]
    flipped = q_now + s * np.array([0.2, -0.1, 0.25, 0.15, 0.1, 0.3])
    flipped[:, 3] += np.pi
    flipped[:, 4] *= -1.0
    flipped[:, 5] += np.pi
    return flipped


def test_a_joint_path_moves_the_arm_along_it_without_ik(h, monkeypatch):
    """A joint path on the other wrist branch than the arm's (task-space IK from the arm's
    joints puts its tool path on the arm's branch) is executed with no IK call (a spy
    counts them): the trajectory sent is the approach and then the path's own points; the
    arm's measured path passes within 0.01 rad of every waypoint, ends within
    joint_goal_tolerance of the last, and the result is judged in joint space and reported
    in rad and tool0 mm. The
    latched plan, delivered on both subscriptions, runs once (a second copy would have
    been refused as busy before the execution's result)."""
    h.wait_idle()
    q_now = h.q()
    q_path = _flipped_wrist_path(q_now)
    poses = [kinematics.fk_pose(ROBOT, q) for q in q_path]
    by_ik = kinematics.path_ik(ROBOT, np.array([p for p, _ in poses]),
                               np.array([q for _, q in poses]), q_now)
    assert by_ik.success and np.min(np.max(np.abs(by_ik.q - q_path), axis=1)) > 1.0
    for q_ik, (p, _) in zip(by_ik.q, poses):  # the same tool path, on the arm's branch
        np.testing.assert_allclose(kinematics.fk_pose(ROBOT, q_ik)[0], p, atol=1e-6)
    calls = []
    for name in ('ik', 'path_ik'):
        real = getattr(kinematics, name)
        monkeypatch.setattr(kinematics, name, lambda *a, _real=real, _name=name, **k: (
            calls.append(_name), _real(*a, **k))[1])
    n_before, n_sent, n_js = len(h.results), len(h.sent), len(h.joint_states)
    h.publish(_joint_msg(q_path, stamp_ns=5_000_000_005))
    result = h.next_result(n_before)
    assert result['level_name'] == 'OK', result['message']
    assert calls == []
    assert result['values']['space'] == 'joint'
    assert _float(result, 'max_joint_error') < h.node.settings.joint_path_tolerance
    assert _float(result, 'final_joint_error') < h.node.settings.joint_goal_tolerance
    assert _float(result, 'rms_error') < 0.01  # [m] tool0, reported too
    assert 'rad' in result['message'] and 'mm' in result['message']
    assert '\n' not in result['message']
    with h.lock:
        sent = h.sent[n_sent:]
        measured = np.array(h.joint_states[n_js:])
        assert len(h.results) == n_before + 1, h.results[n_before:]
    assert len(sent) == 1
    _, times, positions_sent, _ = cv.joint_trajectory_to_arrays(sent[0])
    path_start = _float(result, 'approach_duration')
    np.testing.assert_array_equal(positions_sent[times >= path_start - 1e-9], q_path)
    # to the measured path between samples: a loaded stream may drop some (best effort)
    gaps = _distance_to_polyline(q_path, measured)
    assert np.max(gaps) < 0.01, gaps
    np.testing.assert_allclose(h.q(), q_path[-1], atol=h.node.settings.joint_goal_tolerance)


@pytest.mark.parametrize('kind, reason', [
    ('wrong names', "names joints ['gripper_joint'"),
    ('missing joint', 'expected each of'),
    ('nan', 'NaN'),
    ('out of limits', 'elbow_joint at 3.5 rad is outside its limits'),
])
def test_bad_joint_paths_are_refused_with_one_line(h, kind, reason):
    """Joint paths naming a joint the arm lacks, lacking one, holding NaN or beyond a
    joint limit are refused with a one-line reason; the arm stays where it is."""
    h.wait_idle()
    q_path = np.tile(h.q(), (10, 1))
    q_path[:, 1] += np.linspace(0.0, 0.1, 10)
    names = list(ROBOT.joint_names)
    if kind == 'wrong names':
        names[0] = 'gripper_joint'
    elif kind == 'missing joint':
        names, q_path = names[:5], q_path[:, :5]
    elif kind == 'out of limits':
        q_path[4:, 2] = 3.5
    msg = _joint_msg(q_path, names)
    if kind == 'nan':
        msg.points[3].positions[2] = float('nan')
    result = _refused(h, msg, reason)
    assert result['message'].startswith('refused') and '\n' not in result['message']


def test_execute_runs_the_latest_plan_of_either_kind(h):
    """With auto_execute off, executor_state names the kind of the plan held; the Path of
    a joint plan's stamp (its FK, as the server sends it) does not replace it, a later
    Path does, and ~/execute runs that tool path; a joint plan from a plain volatile
    publisher then replaces it and ~/execute runs the joint plan."""
    h.wait_idle()
    assert h.node.set_parameters([Parameter('auto_execute', value=False)])[0].successful
    try:
        assert h.execute.wait_for_service(timeout_sec=10.0)
        q_path = np.tile(h.q(), (20, 1))
        q_path[:, 0] += np.linspace(0.0, 0.15, 20)
        fk = np.array([kinematics.fk_pose(ROBOT, q)[0] for q in q_path])

        def held(stamp_ns):
            with h.lock:
                return [st for st in h.states
                        if st['values']['plan_stamp_ns'] == str(stamp_ns)]

        h.publish(_joint_msg(q_path, stamp_ns=6_000_000_006))
        h.wait(lambda: held(6_000_000_006), 10.0, 'the joint plan held')
        assert held(6_000_000_006)[-1]['values']['plan_space'] == 'joint'
        fk_path = cv.arrays_to_path(fk, np.tile(HOME_QUAT, (20, 1)))
        fk_path.header.stamp.sec, fk_path.header.stamp.nanosec = 6, 6
        h.publish(fk_path)
        far = cv.arrays_to_path(_arc(n=30, offset=(2.0, 0.0, 0.0)),
                                np.tile(HOME_QUAT, (30, 1)))
        far.header.stamp.sec, far.header.stamp.nanosec = 7, 7
        h.publish(far)  # same publisher, after the FK path: held once the FK path was seen
        h.wait(lambda: held(7_000_000_007), 10.0, 'the later path held')
        assert held(7_000_000_007)[-1]['values']['plan_space'] == 'task'
        assert all(st['values']['plan_space'] == 'joint' for st in held(6_000_000_006))
        answer = future_result(h.execute.call_async(Trigger.Request()), 40.0)
        assert not answer.success and 'waypoint 0 of 30 unreachable' in answer.message

        q_path = np.tile(h.q(), (20, 1))
        q_path[:, 5] += np.linspace(0.0, 0.3, 20)
        h.publish(_joint_msg(q_path, stamp_ns=8_000_000_008), h.joint_live_pub)
        h.wait(lambda: held(8_000_000_008), 10.0, 'the volatile joint plan held')
        assert held(8_000_000_008)[-1]['values']['plan_space'] == 'joint'
        n_before = len(h.results)
        answer = future_result(h.execute.call_async(Trigger.Request()), 40.0)
        assert answer.success, answer.message
        assert 'joint waypoints' in answer.message
        h.wait(lambda: len(h.results) > n_before, 10.0, 'the result')
        assert h.results[n_before]['values']['space'] == 'joint'
        np.testing.assert_allclose(h.q(), q_path[-1], atol=5e-3)
    finally:
        h.node.set_parameters([Parameter('auto_execute', value=True)])


# --------------------------------------------------------------- a joint plan's FK path first

@contextlib.contextmanager
def _twin_executor(h):
    """An auto-executing executor in /twin on the harness's arm, whose joint states come
    only through a relay the test opens (relay.set()), and the publishers of its plans."""
    lone = PathExecutor(context=h.node.context, namespace='/twin', parameter_overrides=[
        Parameter('auto_execute', value=True), Parameter('joint_state_timeout', value=60.0),
        Parameter('timeout_margin', value=90.0),
        Parameter('trajectory_topic',
                  value='/scaled_joint_trajectory_controller/joint_trajectory'),
        Parameter('result_topic', value='/samlfd/execution_result')])
    relay = threading.Event()
    out = h.client.create_publisher(JointState, '/twin/joint_states', STREAM_QOS)
    intake = TopicIntake(h.client, JointState, '/joint_states', STREAM_QOS,
                         on_message=lambda msg: relay.is_set() and out.publish(msg))
    pubs = (h.client.create_publisher(Path, '/twin/samlfd/reproduction', STATE_QOS),
            h.client.create_publisher(JointTrajectory, '/twin/samlfd/joint_reproduction',
                                      STATE_QOS))
    h.spinner.executor.add_node(lone)
    try:
        yield lone, relay, pubs
    finally:
        relay.set()  # a job still waiting for a joint state ends
        h.wait(lambda: not lone._busy.locked(), 120.0, 'the /twin executor idle')
        h.spinner.executor.remove_node(lone)
        intake.close()
        lone.destroy_node()


def _joint_plan_and_fk(q_now, stamp_ns):
    """A joint plan near q_now (joint 0 turns 0.15 rad) and its FK Path, both stamped."""
    q_path = np.tile(q_now, (20, 1))
    q_path[:, 0] += np.linspace(0.0, 0.15, 20)
    poses = [kinematics.fk_pose(ROBOT, q) for q in q_path]
    fk_path = cv.arrays_to_path(np.array([p for p, _ in poses]),
                                np.array([quat for _, quat in poses]))
    fk_path.header.stamp.sec, fk_path.header.stamp.nanosec = divmod(stamp_ns, 10 ** 9)
    return q_path, _joint_msg(q_path, stamp_ns=stamp_ns), fk_path


def test_a_joint_plan_after_its_fk_path_is_executed_in_its_place(h):
    """With auto_execute, the FK Path of a joint plan can come first (topics keep no order
    between them) and start an execution; its joint plan, arriving while that execution
    waits for a joint state, is executed instead: one result, judged in joint space, and no
    'busy' refusal."""
    h.wait_idle()
    with _twin_executor(h) as (lone, relay, (path_pub, joint_pub)):
        q_path, joints, fk_path = _joint_plan_and_fk(h.q(), 9_000_000_009)
        n_before = len(h.results)
        h.publish(fk_path, path_pub)
        h.wait(lambda: lone._busy.locked(), 10.0, 'the FK path to start a job')
        h.publish(joints, joint_pub)
        h.wait(lambda: lone._last_plan.space == 'joint', 10.0, 'the joint plan held')
        relay.set()
        result = h.next_result(n_before)
        assert result['level_name'] == 'OK', result['message']
        assert result['values']['space'] == 'joint'
        h.wait(lambda: not lone._busy.locked(), 30.0, 'the job to end')
        with h.lock:
            assert len(h.results) == n_before + 1, h.results[n_before:]
        np.testing.assert_allclose(h.q(), q_path[-1], atol=h.node.settings.joint_goal_tolerance)


def test_a_joint_plan_after_its_fk_path_was_sent_is_held_not_refused(h):
    """A joint plan arriving once its FK Path's trajectory was sent (the arm runs that
    same reproduction) is held for ~/execute, not refused as busy: the Path's execution
    is the one result (a refusal would have come before it, on the same topic)."""
    h.wait_idle()
    with _twin_executor(h) as (lone, relay, (path_pub, joint_pub)):
        relay.set()
        h.wait(lambda: lone._latest is not None, 10.0, 'joint states through the relay')
        _, joints, fk_path = _joint_plan_and_fk(h.q(), 9_100_000_009)
        n_before, n_sent = len(h.results), len(h.sent)
        h.publish(fk_path, path_pub)
        h.wait(lambda: len(h.sent) > n_sent, 30.0, 'the FK path sent to the arm')
        h.publish(joints, joint_pub)
        result = h.next_result(n_before)
        assert result['level_name'] == 'OK', result['message']
        assert result['values']['space'] == 'task'
        assert lone._last_plan.space == 'joint' and lone._last_plan.stamp_ns == 9_100_000_009
        h.wait(lambda: not lone._busy.locked(), 30.0, 'the job to end')
        with h.lock:
            assert len(h.results) == n_before + 1, h.results[n_before:]
