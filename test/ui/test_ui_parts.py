# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The GUI's parts one by one: parameters, markers, the robot description, preview tags,
the node status.

Each against an independent source: a real node's own parameters, the server's marker
builder, the package's robot model and visual poses loaded from the URDF file.
"""
import threading

import numpy as np
import pytest
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rcl_interfaces.msg import ParameterDescriptor

from samlfd_ros.nodes.common import BackgroundSpinner
from samlfd_ros.nodes.markers import regions_marker_array
from samlfd_ros.robot.kinematics import fk_pose
from samlfd_ros.robot.model import load_robot
from samlfd_ros.robot.visuals import visual_shapes, VisualPoser
from samlfd_ros.core.reports import ReproductionInfo
from samlfd_ros.ui.calls import Calls, relative, UiError
from samlfd_ros.ui.markers import grid_box, inside, regions_from_markers
from samlfd_ros.ui.parameters import add_parameter_clients, get_parameters, set_parameters
from samlfd_ros.ui.preview import Preview, PreviewRequest
from samlfd_ros.ui.robot_description import RobotView
from samlfd_ros.ui.status import Activity, EXECUTOR, NOT_REACHABLE, SERVER, Status

from ui_waits import wait_for

pytestmark = [pytest.mark.ros]

VALUES = {'flag': True, 'count': 7, 'rate': 2.5, 'metric': 'dtw',
          'representations': ['ja', 'lte']}


@pytest.fixture
def parameter_pair():
    """In /robot1: a node with parameters of every kind the GUI sets, and the GUI's Calls."""
    context = rclpy.Context()
    rclpy.init(context=context)
    target = Node('target', namespace='/robot1', context=context)
    for name, value in VALUES.items():
        target.declare_parameter(name, value)
    target.declare_parameter('frozen', 1.0, ParameterDescriptor(read_only=True))
    asker = Node('asker', namespace='/robot1', context=context)
    calls = Calls(asker, lambda text, level: None, threading.Event(), lambda: 10.0)
    add_parameter_clients(calls, 'target', None)
    executor = MultiThreadedExecutor(num_threads=2, context=context)
    executor.add_node(target)
    executor.add_node(asker)
    spinner = BackgroundSpinner(executor, name='parameter_pair')
    yield target, calls
    spinner.close()
    target.destroy_node()
    asker.destroy_node()
    context.try_shutdown()


def test_parameters_are_read_and_set_through_the_nodes_services(parameter_pair):
    """Through the namespace's parameter services, get_parameters returns the node's
    own values as Python values; set_parameters changes them (read back from the node
    itself); a refused one is named with the node's reason, and asking for an
    undeclared one is said."""
    target, calls = parameter_pair
    got = get_parameters(calls, 'target', list(VALUES), 10.0)
    assert got == VALUES and [type(v) for v in got.values()] == \
        [type(v) for v in VALUES.values()]
    with pytest.raises(UiError, match=r'answered 0 values for the 2 parameters'):
        get_parameters(calls, 'target', ['count', 'nothing'], 10.0)
    new = {'flag': False, 'count': 3, 'rate': 0.5, 'metric': 'sse',
           'representations': ['dmp']}
    set_parameters(calls, 'target', new, 10.0, 'setting')
    assert {k: target.get_parameter(k).value for k in new} == new
    with pytest.raises(UiError, match=r'target refused frozen: .*read-only'):
        set_parameters(calls, 'target', {'rate': 1.5, 'frozen': 2.0}, 10.0, 'setting')


def test_a_missing_service_is_said_with_its_name(parameter_pair):
    """A call to a service nobody offers fails at once, naming it resolved in the
    namespace."""
    _, calls = parameter_pair
    add_parameter_clients(calls, 'nobody', None)
    assert calls.srv_name('nobody.get') == '/robot1/nobody/get_parameters'
    with pytest.raises(UiError, match='/robot1/nobody/get_parameters is not offered'):
        get_parameters(calls, 'nobody', ['x'], 1.0)


def test_names_are_relative_to_the_namespace():
    """The contract's absolute names lose their root; relative ones stay."""
    assert relative('/samlfd_server/reproduce') == 'samlfd_server/reproduce'
    assert relative('joint_states') == 'joint_states'


def test_regions_are_read_back_from_the_servers_markers():
    """The markers the server builds decode to its points and classes, point for point,
    with the colours it gave them; the box and the inside test follow the points."""
    rng = np.random.default_rng(3)
    points = rng.uniform(-0.2, 0.4, (40, 3))
    labels = np.array(['ja', 'lte', 'tied', 'none'])[rng.integers(0, 4, 40)]
    similarity = rng.uniform(0, 1, 40)
    msg = regions_marker_array(points, labels, similarity, scale=0.02)
    clouds = regions_from_markers(msg)
    assert set(clouds) == set(labels)
    for name, (pts, rgb, size) in clouds.items():
        np.testing.assert_allclose(pts, points[labels == name])
        expected = [(c.r, c.g, c.b) for m in msg.markers if m.ns == name for c in m.colors]
        np.testing.assert_allclose(rgb, expected)
        assert size == pytest.approx(0.02)
    lo, hi = grid_box(clouds)
    np.testing.assert_allclose(lo, points.min(axis=0))
    np.testing.assert_allclose(hi, points.max(axis=0))
    assert inside((lo, hi), points[5]) and not inside((lo, hi), hi + 1e-3)
    assert grid_box({}) is None and not inside(None, points[0])


def test_the_robot_is_built_from_the_description_text():
    """A RobotView of the URDF's text has the UR5e's joints, its forward kinematics and
    its visual poses (the package's model loaded from the file is the oracle)."""
    robot = load_robot('ur5e')
    view = RobotView(robot.urdf_path.read_text(), 'base_link', 'tool0')
    try:
        assert view.joint_names == robot.joint_names
        shapes = visual_shapes(robot.urdf_path).shapes
        assert [(s.link, s.kind, s.size, s.rgba) for s in view.shapes] == \
            [(s.link, s.kind, s.size, s.rgba) for s in shapes]
        for got, want in zip(view.shapes, shapes):
            np.testing.assert_array_equal(got.origin, want.origin)
        oracle = VisualPoser(robot, shapes)
        rng = np.random.default_rng(0)
        for q in rng.uniform(robot.limits.lower, robot.limits.upper, (5, robot.n_joints)):
            pos, quat = view.tool_pose(q)
            want_pos, want_quat = fk_pose(robot, q)
            np.testing.assert_allclose(pos, want_pos, atol=1e-12)
            np.testing.assert_allclose(quat, want_quat, atol=1e-12)
            for got, want in zip(view.poses(q), oracle.poses(q)):
                np.testing.assert_allclose(got, want, atol=1e-12)
    finally:
        view.close()


@pytest.mark.parametrize('text, reason', [
    ('not xml at all', 'not a URDF'),
    ('<robot name="r"><link name="base_link"/></robot>', 'no movable joint'),
])
def test_a_bad_description_is_refused_with_its_reason(text, reason):
    """Text that is no URDF, or a URDF without joints, raises ValueError saying why."""
    with pytest.raises(ValueError, match=reason):
        RobotView(text, 'base_link', 'tool0')


def test_a_description_without_the_tool_frame_is_refused():
    """The UR5e's URDF asked for a frame it lacks names that frame."""
    text = load_robot('ur5e').urdf_path.read_text()
    with pytest.raises(ValueError, match='no frame .flange9'):
        RobotView(text, 'base_link', 'flange9')


def info(ok=True, initial=None, final=None):
    return ReproductionInfo(ok=ok, level='OK' if ok else 'ERROR', message='m',
                            initial=None if initial is None else np.asarray(initial, float),
                            final=None if final is None else np.asarray(final, float))


def test_a_report_is_taken_only_by_its_own_request():
    """A preview takes the first report after it was sent that names its point of
    interest (start, end, or both): not an earlier one, not another point's, not a
    second one; a refusal that names no point is taken by a refused preview only."""
    a, b = np.array([0.1, 0.2, 0.3]), np.array([0.4, 0.5, 0.6])
    plan = np.zeros((5, 3))
    start = Preview(PreviewRequest(1, a, b, 'start', t_sent=10.0), plan, (1, 0))
    assert start.takes(info(initial=a, final=b), 10.5)
    assert not start.takes(info(initial=a, final=b), 9.5)           # before it was sent
    assert not start.takes(info(initial=a + 1e-5, final=b), 10.5)   # another point
    assert not start.takes(info(ok=False, initial=a), 10.5)         # a refusal, yet planned
    end = Preview(PreviewRequest(2, a, b, 'end', t_sent=10.0), plan, (1, 0))
    assert end.takes(info(initial=a + 1.0, final=b), 11.0)
    assert not end.takes(info(initial=a, final=a), 11.0)
    both = Preview(PreviewRequest(3, a, b, 'both', t_sent=10.0), plan, (1, 0))
    assert both.takes(info(initial=a, final=b), 11.0)
    assert not both.takes(info(initial=a, final=a), 11.0)
    refused = Preview(PreviewRequest(4, a, b, 'start', t_sent=10.0), None, (1, 0))
    assert refused.takes(info(ok=False), 11.0)
    assert refused.takes(info(ok=False, initial=a), 11.0)
    assert not refused.takes(info(ok=False, initial=b), 11.0)
    assert not refused.takes(info(ok=True, initial=a), 11.0)
    taken = Preview(start.request, plan, (1, 0), info(initial=a))
    assert not taken.takes(info(initial=a), 11.0)                    # it has its report


class StatusTable:
    """The page's node table, as Status sets it: {name: (up, doing)}."""

    def __init__(self):
        self.rows = {}

    def set_status(self, rows):
        self.rows = {name: (up, doing) for name, up, doing in rows}


def test_a_node_is_up_only_while_the_graph_lists_it_and_its_services_are_reachable():
    """A node the graph lists but whose parameter services cannot be reached (what the
    graph can keep of a process that has exited) is down, and hides no node of that
    name whose services can; that one is up (handed to came_up once) until it is
    destroyed. Only the GUI's namespace counts."""
    ns = '/robot1'
    gui_context, other_context = rclpy.Context(), rclpy.Context()
    rclpy.init(context=gui_context)
    rclpy.init(context=other_context)
    gui = Node('samlfd_ui', namespace=ns, context=gui_context)
    listed_only = Node(EXECUTOR, namespace=ns, context=gui_context,
                       start_parameter_services=False)
    elsewhere = Node(SERVER, context=other_context)   # in the root namespace
    table, came_up, looks = StatusTable(), [], []
    status = Status(gui, table, Activity(), lambda: None, came_up.append)

    def shows(up):
        status.look()
        looks.append(1)
        return table.rows[EXECUTOR][0] == up

    real = None
    try:
        assert wait_for(lambda: (EXECUTOR, ns) in gui.get_node_names_and_namespaces())
        assert wait_for(lambda: '/samlfd_server/get_parameters' in dict(
            gui.get_service_names_and_types()))
        assert shows(False)
        assert table.rows[EXECUTOR] == (False, NOT_REACHABLE)
        assert table.rows[SERVER] == (False, 'not running')
        assert came_up == []
        real = Node(EXECUTOR, namespace=ns, context=other_context)
        assert wait_for(lambda: shows(True))
        assert table.rows[EXECUTOR] == (True, 'idle') and came_up == [EXECUTOR]
        real.destroy_node()
        real = None
        assert wait_for(lambda: shows(False))
        assert table.rows[EXECUTOR] == (False, NOT_REACHABLE)
        assert came_up == [EXECUTOR] and status.looks == len(looks)
    finally:
        for node in (real, elsewhere, listed_only, gui):
            if node is not None:
                node.destroy_node()
        gui_context.try_shutdown()
        other_context.try_shutdown()
