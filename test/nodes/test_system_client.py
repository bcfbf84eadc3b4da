# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""SystemClient.call_read: a read whose answer does not come is sent again; and
compute_regions_when_ready asks until the server holds a demonstration of its space.

A real rclpy service in this process (its own context, the module's domain) whose first
request is answered only after the client has given up on it: call_read sends the
request again and returns the answer to that one; call waits for the first alone.
"""
import json
import os
import threading

import pytest
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger

from samlfd_ros.nodes.common import BackgroundSpinner
from samlfd_ros.system import SystemCallError, SystemClient

pytestmark = pytest.mark.ros

LONG = 60.0  # [s] a wait that must end by something else long before this


@pytest.fixture
def slow_first(ctx):
    """A Trigger service answering 'answer <k>'; the first one only once released."""
    node = Node('slow_first', context=ctx)
    release, count = threading.Event(), []

    def answer(request, response):
        count.append(len(count) + 1)
        k = count[-1]
        if k == 1:
            release.wait(LONG)
        response.success, response.message = True, f'answer {k}'
        return response

    node.create_service(Trigger, '/slow_first/read', answer,
                        callback_group=ReentrantCallbackGroup())  # the next runs meanwhile
    executor = MultiThreadedExecutor(num_threads=2, context=ctx)
    executor.add_node(node)
    spinner = BackgroundSpinner(executor)
    yield release, count
    release.set()
    spinner.close()
    node.destroy_node()


def test_a_read_without_an_answer_is_sent_again(slow_first):
    """The first request hangs: after `attempt` seconds call_read sends a second and
    returns the answer to one sent again; call (one request) gives up at its timeout."""
    release, count = slow_first
    with SystemClient(int(os.environ['ROS_DOMAIN_ID']), 'read_again') as client:
        with pytest.raises(TimeoutError):
            client.call('/slow_first/read', Trigger.Request(), 0.5)
        assert count == [1]
        answer = client.call_read('/slow_first/read', Trigger.Request(), LONG, attempt=0.5)
        # the answer to a request sent again (a loaded machine may have needed more
        # than one more), while the first still waits
        assert answer.message in {f'answer {k}' for k in count[1:]}, (answer, count)
        assert not release.is_set()
        release.set()
        assert rclpy.ok(context=client.context)


@pytest.fixture
def server_learning_late(ctx):
    """A stand-in of samlfd_server's ~/compute_regions (a real rclpy service): it has no
    demonstration at the first call, the joint skill's tool path (task space) at the
    second, and the joint demonstration from the third on."""
    node = Node('compute_stand_in', context=ctx)
    calls = []

    def answer(request, response):
        calls.append(len(calls) + 1)
        if len(calls) == 1:
            response.success, response.message = False, 'no demonstration yet'
        else:
            space = 'task' if len(calls) == 2 else 'joint'
            response.success = True
            response.message = json.dumps({'demonstration': {'space': space},
                                           'call': len(calls)})
        return response

    node.create_service(Trigger, '/samlfd_server/compute_regions', answer)
    executor = MultiThreadedExecutor(num_threads=2, context=ctx)
    executor.add_node(node)
    spinner = BackgroundSpinner(executor)
    yield calls
    spinner.close()
    node.destroy_node()


def test_compute_asks_again_until_the_demonstration_of_its_space(server_learning_late):
    """compute_regions_when_ready asks again while the server has no demonstration, and,
    given space, while it holds one of the other space; without space it takes the
    first summary."""
    calls = server_learning_late
    with SystemClient(int(os.environ['ROS_DOMAIN_ID']), 'compute_again') as client:
        summary = client.compute_regions_when_ready(LONG, space='joint')
        assert summary.data == {'demonstration': {'space': 'joint'}, 'call': 3}
        assert calls == [1, 2, 3]
        assert client.compute_regions_when_ready(LONG).data['call'] == 4
        with pytest.raises(SystemCallError, match='joint-space demonstration for 0.2 s; '
                                                  'expected task'):
            client.compute_regions_when_ready(0.2, space='task')
