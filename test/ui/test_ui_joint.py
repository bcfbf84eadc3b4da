# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The GUI with a joint-space skill: regions at tool0 of the grid configurations, and
"reproduce from here (current joints)".

samlfd_ui runs in-process beside one test node that plays the rest of the system: the
robot description, joint states, a joint demonstration (latched), and a stand-in for
samlfd_server's ~/reproduce_from_current that answers and publishes a tool path, as the
server does for a joint-space skill.
"""
import threading

import numpy as np
import pytest
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from nav_msgs.msg import Path
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from samlfd_ros.core.demonstration import Demonstration
from samlfd_ros.core.framework import SAMLfD, SAMLfDConfig
from samlfd_ros.core.result_file import save_result
from samlfd_ros.nodes import conversions as cv
from samlfd_ros.nodes.common import BackgroundSpinner
from samlfd_ros.nodes.qos import ROBOT_DESCRIPTION_QOS, STATE_QOS, STREAM_QOS
from samlfd_ros.robot.kinematics import fk_pose
from samlfd_ros.robot.model import load_robot
from samlfd_ros.ui.joint import joint_region_clouds
from samlfd_ros.ui.node import SamlfdUi

from ui_waits import wait_for

pytestmark = [pytest.mark.ros]

ROBOT = load_robot('ur5e')


def _joint_demo(n=60):
    """A joint demonstration (n, 6) [rad] from home: every joint moves."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return ROBOT.home + s * np.array([0.3, -0.2, 0.4, 0.2, -0.3, 0.5])


class World:
    """samlfd_ui and a node standing in for the rest of the system, one executor."""

    def __init__(self, context):
        self.ui = SamlfdUi(context=context, parameter_overrides=[
            Parameter('port', value=0), Parameter('service_timeout', value=10.0)])
        self.other = rclpy.create_node('samlfd_server', context=context)
        self.calls = []
        self.answer = (True, 'lte, similarity 0.912, from the joints now')
        self.plan = _joint_demo(40) + 0.02
        self.plan_tool = np.array([fk_pose(ROBOT, q)[0] for q in self.plan])
        self.reproduction_pub = self.other.create_publisher(Path, 'samlfd/reproduction',
                                                            STATE_QOS)
        self.other.create_service(Trigger, '~/reproduce_from_current', self._from_current)
        self.description_pub = self.other.create_publisher(String, 'robot_description',
                                                           ROBOT_DESCRIPTION_QOS)
        self.description_pub.publish(String(data=ROBOT.urdf_path.read_text()))
        self.joints_pub = self.other.create_publisher(JointState, 'joint_states', STREAM_QOS)
        self.demo_pub = self.other.create_publisher(JointTrajectory,
                                                    'samlfd/joint_demonstration', STATE_QOS)
        executor = MultiThreadedExecutor(num_threads=4, context=context)
        executor.add_node(self.ui)
        executor.add_node(self.other)
        self.spinner = BackgroundSpinner(executor, name='ui_joint')
        self.stop = threading.Event()
        self.joints = threading.Thread(target=self._publish_joints, daemon=True)
        self.joints.start()

    def _publish_joints(self):
        while not self.stop.wait(0.02):
            self.joints_pub.publish(cv.arrays_to_joint_state(ROBOT.joint_names, ROBOT.home))

    def _from_current(self, request, response):
        self.calls.append(request)
        response.success, response.message = self.answer
        if response.success:
            msg = cv.arrays_to_path(self.plan_tool)
            msg.header.stamp.sec = len(self.calls)
            self.reproduction_pub.publish(msg)
        return response

    def close(self):
        self.stop.set()
        self.joints.join(1.0)
        self.spinner.close()
        self.ui.destroy_node()
        self.other.destroy_node()


@pytest.fixture
def world():
    context = rclpy.Context()
    rclpy.init(context=context)
    w = World(context)
    try:
        yield w
    finally:
        w.close()
        context.try_shutdown()


def _regions_of_a_joint_skill(tmp_path, demo):
    """A computed joint-space result (2^6 grid of configurations), saved; (model, file)."""
    model = SAMLfD(Demonstration(demo), SAMLfDConfig(
        metric='sse', points_per_dim=2, half_width=0.1))
    model.compute_regions()
    return model, save_result(model, tmp_path / 'joint.npz')


def test_joint_regions_are_drawn_at_the_tool_positions_of_the_grid(tmp_path):
    """Each grid configuration's dot lies at its tool0 position (the package's FK is the
    oracle), in the cloud of its class, every configuration once."""
    model, _ = _regions_of_a_joint_skill(tmp_path, _joint_demo())
    r = model.regions
    clouds = joint_region_clouds(lambda q: fk_pose(ROBOT, q)[0], r)
    classes = r.point_classes()
    assert sum(len(c[0]) for c in clouds.values()) == len(r.grid.points) == 64
    for name, (points, _, _) in clouds.items():
        want = np.array([fk_pose(ROBOT, q)[0] for q in r.grid.points[classes == name]])
        np.testing.assert_allclose(points, want, atol=1e-12)


def test_a_joint_skill_offers_reproduce_from_here_and_draws_its_regions(world, tmp_path):
    """A joint demonstration makes the page say so and offer 'Reproduce from here'; the
    button calls ~/reproduce_from_current once, shows the server's answer and draws the
    plan's tool path; the regions of a joint result are drawn at tool0 of each grid
    configuration."""
    page = world.ui.page
    assert page.from_current.disabled
    demo = _joint_demo()
    world.demo_pub.publish(cv.arrays_to_joint_trajectory(
        ROBOT.joint_names, 0.05 * np.arange(len(demo)), demo))
    assert wait_for(lambda: not page.from_current.disabled, 20.0), page.joint_text.content
    assert 'Joint-space skill: 60 configurations' in page.joint_text.content
    assert wait_for(lambda: world.ui.arm.view is not None, 20.0), 'no robot description'
    assert world.ui.reproduce_from_current()
    assert wait_for(lambda: 'From here' in page.from_current_text.content, 30.0), \
        (page.from_current_text.content, page.message.content)
    assert len(world.calls) == 1
    assert 'lte, similarity 0.912' in page.from_current_text.content
    np.testing.assert_allclose(page.shown_path(), world.plan_tool, atol=1e-6)
    assert not page.from_current_execute.disabled

    model, result_file = _regions_of_a_joint_skill(tmp_path, demo)
    assert world.ui.joint.show_regions(str(result_file))
    r = model.regions
    classes = r.point_classes()
    for name in set(classes):
        want = np.array([fk_pose(ROBOT, q)[0] for q in r.grid.points[classes == name]])
        cloud = np.asarray(page.region_clouds[name].points, dtype=float)
        np.testing.assert_allclose(cloud, want, atol=1e-6)
    lo, hi = world.ui.regions.box
    np.testing.assert_allclose(lo, np.array([fk_pose(ROBOT, q)[0]
                                             for q in r.grid.points]).min(axis=0), atol=1e-6)


def test_reproduce_from_here_refused_is_said(world):
    """A refused ~/reproduce_from_current is said with the server's reason; Execute from
    here stays off."""
    world.answer = (False, 'joint state out of limits: elbow_joint')
    page = world.ui.page
    demo = _joint_demo()
    world.demo_pub.publish(cv.arrays_to_joint_trajectory(
        ROBOT.joint_names, 0.05 * np.arange(len(demo)), demo))
    assert wait_for(lambda: not page.from_current.disabled, 20.0)
    assert world.ui.reproduce_from_current()
    # the step's text is set first, the page's message when the failed step returns
    assert wait_for(lambda: 'Refused' in page.from_current_text.content and
                    'elbow_joint' in page.message.content, 30.0), \
        (page.from_current_text.content, page.message.content)
    assert 'elbow_joint' in page.from_current_text.content
    assert page.from_current_execute.disabled


def test_the_compute_progress_counts_the_grid_of_the_skill(world):
    """A task skill's grid is points_per_dim^3; a joint skill's is the server's
    joint_points_per_dim per joint it varies (read from the server's parameters)."""
    regions = world.ui.regions
    assert regions.grid_points({'points_per_dim': 5}) == 125
    world.other.declare_parameter('joint_points_per_dim', 3)
    world.other.declare_parameter('joint_grid_joints', ['shoulder_pan_joint', 'elbow_joint'])
    demo = _joint_demo()
    world.demo_pub.publish(cv.arrays_to_joint_trajectory(
        ROBOT.joint_names, 0.05 * np.arange(len(demo)), demo))
    assert wait_for(lambda: world.ui.joint.active, 20.0)
    assert regions.grid_points({'points_per_dim': 5}) == 3 ** 2
