# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The whole pipeline as four OS processes talking over Fast DDS: teach, record, learn,
reproduce from a new start, execute.

sim_bridge, demo_recorder, samlfd_server and executor are started from their console
scripts (the virtual environment's bin, as `ros2 run` would start the installed ones) on
this module's own ROS_DOMAIN_ID. The test plays the person: it turns freedrive on and
moves the virtual hand along a ~25 cm path while the recorder records; the server learns
the recorded (latched) demonstration, computes regions on a 3x3x3 grid and answers a
GetPlan from a start 3 cm from the demonstration's; the executor drives the arm along that
reproduction and reports on /samlfd/execution_result. Readiness is polled (services,
topics), never assumed after a fixed sleep.
"""
import json
import os
from pathlib import Path as FsPath
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

# Own DDS domain for this module (the processes inherit it); localhost-only discovery.

rclpy = pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from nav_msgs.srv import GetPlan  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from samlfd_ros.nodes import conversions as cv  # noqa: E402
from samlfd_ros.nodes.common import BackgroundSpinner, LATCHED_QOS, RELIABLE_QOS  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RATE_FACTOR = 2.0  # simulated seconds per wall second: quicker, yet the hand keeps up
HAND_PUBLISH_HZ = 50.0  # [Hz] wall
TEACH_WALL_S = 2.5      # [s] wall time the hand takes along the path


def _script(name: str) -> str:
    """The console script of this environment (sys.prefix/bin), else the one on PATH."""
    exe = FsPath(sys.prefix) / 'bin' / name
    found = str(exe) if exe.exists() else shutil.which(name)
    if found is None:
        pytest.skip(f'console script {name} is not installed')
    return found


class Client:
    """The test's own node: subscriptions, service clients and waits."""

    def __init__(self, context):
        self.node = rclpy.create_node('multiprocess_test', context=context)
        self.lock = threading.Lock()
        self.tcp = None
        self.results = []
        self.demos = []
        # reliable: rclpy's MultiThreadedExecutor busy-loops on best-effort subscriptions
        self.node.create_subscription(PoseStamped, '/tcp_pose', self._on_tcp, RELIABLE_QOS)
        self.node.create_subscription(DiagnosticStatus, '/samlfd/execution_result',
                                      self._on_result, RELIABLE_QOS)
        self.node.create_subscription(Path, '/samlfd/demonstration', self._on_demo,
                                      LATCHED_QOS)
        self.hand_pub = self.node.create_publisher(PoseStamped, '/teach/hand_target',
                                                   RELIABLE_QOS)
        self.clients = {
            'freedrive': self.node.create_client(SetBool, '/sim_bridge/set_freedrive'),
            'start': self.node.create_client(Trigger, '/demo_recorder/start'),
            'stop': self.node.create_client(Trigger, '/demo_recorder/stop'),
            'compute': self.node.create_client(Trigger, '/samlfd_server/compute_regions'),
            'reproduce': self.node.create_client(GetPlan, '/samlfd_server/reproduce'),
            'execute': self.node.create_client(Trigger, '/executor/execute'),
        }

    def _on_tcp(self, msg):
        with self.lock:
            self.tcp = cv.pose_stamped_to_arrays(msg)

    def _on_result(self, msg):
        with self.lock:
            self.results.append(cv.diagnostic_to_dict(msg))

    def _on_demo(self, msg):
        with self.lock:
            self.demos.append(cv.path_to_arrays(msg))

    def wait(self, predicate, timeout, what, procs):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            _check_alive(procs)
            with self.lock:
                if predicate():
                    return
            time.sleep(0.05)
        raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')

    def call(self, name, request, timeout=60.0):
        client = self.clients[name]
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert future.done(), f'{client.srv_name} did not answer within {timeout:g} s'
        return future.result()


def _check_alive(procs):
    for name, proc in procs.items():
        if proc.poll() is not None:
            raise AssertionError(f'{name} exited with {proc.returncode}:\n'
                                 + _output(proc)[-3000:])


def _output(proc):
    try:
        out, _ = proc.communicate(timeout=5)
    except (subprocess.TimeoutExpired, ValueError):
        return ''
    return out or ''


def _start(name, args, cwd, env):
    return subprocess.Popen([_script(name), '--ros-args'] + args, cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _stop_all(procs):
    """SIGINT (a clean shutdown: the recorder closes its bag), then terminate, then kill."""
    for proc in procs.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    for proc in procs.values():
        for action in (None, proc.terminate, proc.kill):
            if action is not None and proc.poll() is None:
                action()
            try:
                proc.wait(timeout=5)
                break
            except subprocess.TimeoutExpired:
                continue


def test_teach_record_learn_reproduce_execute_across_processes(tmp_path):
    """Four processes, one demonstration: the hand moves the arm in freedrive, the
    recorder writes a bag and publishes the demonstration, the server computes 3x3x3
    regions and plans from a start 3 cm away, and the executor tracks that plan with
    tool0 RMS error under 5 mm, reported with success on /samlfd/execution_result."""
    started = time.monotonic()
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    procs = {}
    context = rclpy.Context()
    rclpy.init(context=context)
    client = Client(context)
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    executor.add_node(client.node)
    spinner = BackgroundSpinner(executor)
    try:
        procs['sim_bridge'] = _start('sim_bridge', ['-p', f'rate_factor:={RATE_FACTOR}'],
                                     tmp_path, env)
        procs['demo_recorder'] = _start(
            'demo_recorder', ['-p', f'output_dir:={tmp_path / "bags"}'], tmp_path, env)
        procs['samlfd_server'] = _start(
            'samlfd_server', ['-p', 'points_per_dim:=3', '-p', 'auto_compute:=false'],
            tmp_path, env)
        procs['executor'] = _start('executor', [], tmp_path, env)

        # ready: every service answers and the arm streams its pose
        for name, c in client.clients.items():
            deadline = time.monotonic() + 60.0
            while not c.wait_for_service(timeout_sec=0.2):
                _check_alive(procs)
                assert time.monotonic() < deadline, f'{c.srv_name} never appeared'
        client.wait(lambda: client.tcp is not None, 30.0, '/tcp_pose', procs)
        while client.hand_pub.get_subscription_count() == 0:
            _check_alive(procs)
            time.sleep(0.05)
        ready_s = time.monotonic() - started

        # teach: freedrive, record, move the hand ~25 cm
        with client.lock:
            pos0, quat0, _, _ = client.tcp
        assert client.call('freedrive', SetBool.Request(data=True)).success
        answer = client.call('start', Trigger.Request())
        assert answer.success, answer.message
        n_targets = int(TEACH_WALL_S * HAND_PUBLISH_HZ)
        s = np.linspace(0.0, 1.0, n_targets)
        hand = pos0 + np.column_stack([0.18 * s, 0.08 * np.sin(np.pi * s), -0.12 * s])
        for target in list(hand) + [hand[-1]] * int(0.5 * HAND_PUBLISH_HZ):
            client.hand_pub.publish(cv.arrays_to_pose_stamped(target, quat0))
            time.sleep(1.0 / HAND_PUBLISH_HZ)
        client.wait(lambda: np.linalg.norm(client.tcp[0] - hand[-1]) < 0.01, 20.0,
                    'tool0 to follow the hand', procs)
        answer = client.call('stop', Trigger.Request())
        assert answer.success, answer.message
        bag = re.search(r'bag: (\S+)$', answer.message)
        assert bag and FsPath(bag.group(1)).is_dir(), answer.message
        assert client.call('freedrive', SetBool.Request(data=False)).success
        client.wait(lambda: client.demos, 20.0, 'the latched demonstration', procs)
        with client.lock:
            demo = client.demos[-1]
        assert 0.2 < np.sum(np.linalg.norm(np.diff(demo.positions, axis=0), axis=1)) < 0.35

        # learn: the server got the demonstration from the recorder's latched topic
        deadline = time.monotonic() + 60.0
        while True:
            answer = client.call('compute', Trigger.Request(), timeout=120.0)
            if answer.success or time.monotonic() > deadline:
                break
            assert 'no demonstration' in answer.message, answer.message
            time.sleep(0.2)
        assert answer.success, answer.message
        assert json.loads(answer.message)['grid_points'] == 27, answer.message

        # reproduce from a start 3 cm from the demonstration's; execute automatically
        new_start = demo.positions[0] + np.array([0.0, 0.021, 0.021])
        request = GetPlan.Request()
        request.start = cv.arrays_to_pose_stamped(new_start, demo.quaternions[0])
        request.goal = cv.arrays_to_pose_stamped(demo.positions[-1], demo.quaternions[-1])
        n_results = len(client.results)
        plan = client.call('reproduce', request).plan
        assert len(plan.poses) > 10, 'empty plan'
        plan_arrays = cv.path_to_arrays(plan)
        np.testing.assert_allclose(plan_arrays.positions[0], new_start, atol=1e-3)
        client.wait(lambda: len(client.results) > n_results, 90.0, 'an execution result',
                    procs)
        with client.lock:
            result = client.results[n_results]
        values = result['values']
        assert result['level_name'] == 'OK', result['message']
        assert values['success'] == 'True'
        rms = float(values['rms_error'])
        assert rms < 0.005, result['message']
        with client.lock:
            tool0 = client.tcp[0]
        assert np.linalg.norm(tool0 - plan_arrays.positions[-1]) < 0.005
        total_s = time.monotonic() - started
        print(f'\nmultiprocess: ready after {ready_s:.1f} s, total {total_s:.1f} s; '
              f'{result["message"]}')
    finally:
        _stop_all(procs)
        spinner.close()
        client.node.destroy_node()
        context.try_shutdown()
