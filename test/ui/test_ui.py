# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""samlfd_ui against the running system, without a browser.

sim_bridge, demo_recorder, samlfd_server and executor run as OS processes (their console
scripts) on this module's domain; the GUI node runs in this process, so its page (viser's
server-side state: what every browser is sent) can be read from Python. The person is
played through UiProbe, a websocket client that sends what the browser sends (gizmo
drags, button clicks); the page's checkboxes and sliders are set from viser's Python side.
Every check compares with an independent source: the nodes' own services and topics
through a SystemClient (a direct ~/reproduce, the executor's parameters, the
/samlfd/regions markers, the tool pose).

The processes are shared by the module, but no test rides on another's state: a test that
needs regions asks the ``regions`` fixture, which publishes the module's demonstration and
computes them through the page; a test that stops a node starts it again.
"""
import os
import time

from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path as PathMsg
import numpy as np
import pytest
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter, parameter_value_to_python
from visualization_msgs.msg import MarkerArray

from samlfd_ros.nodes import conversions as cv
from samlfd_ros.nodes import interfaces as names
from samlfd_ros.nodes.common import BackgroundSpinner
from samlfd_ros.nodes.qos import COMMAND_QOS, STATE_QOS
from samlfd_ros.robot.kinematics import fk_pose
from samlfd_ros.robot.model import load_robot
from samlfd_ros.system import NodeProcesses, SystemClient
from samlfd_ros.system.ui_probe import UiProbe
from samlfd_ros.ui.markers import regions_from_markers
from samlfd_ros.ui.node import SamlfdUi
from samlfd_ros.ui.page import format_point

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RATE_FACTOR = 2.0
GRID = 3
METRIC = 'hausdorff'
T = 60.0  # [s] longest wait of any one step
EXECUTOR_PARAMS = {'auto_execute': True}  # on, so that the GUI has it to turn off


def reach_demo():
    """A 25 cm reach from the UR5e's home tool pose: positions (150, 3), the message."""
    robot = load_robot('ur5e')
    p0, q0 = fk_pose(robot, robot.home)
    s = np.linspace(0.0, 1.0, 150)[:, None]
    positions = p0 + np.hstack([0.18 * s, 0.08 * np.sin(np.pi * s), -0.12 * s])
    stamps = 10.0 + 3.0 * s[:, 0]
    return positions, cv.arrays_to_path(positions, np.tile(q0, (len(positions), 1)), stamps,
                                        stamp=float(stamps[-1]))


class System:
    """The node processes, a system client, the GUI node in this process and a probe."""

    def __init__(self, tmp):
        domain = int(os.environ['ROS_DOMAIN_ID'])
        self.procs = NodeProcesses(tmp / 'logs', domain)
        self.procs.start('sim_bridge', {'rate_factor': RATE_FACTOR})
        self.procs.start('demo_recorder', {'output_dir': str(tmp / 'bags')})
        self.procs.start('samlfd_server', {'auto_compute': False, 'metric': 'frechet',
                                           'points_per_dim': 4})
        self.procs.start('executor', EXECUTOR_PARAMS)
        self.client = SystemClient(domain, 'ui_test', alive=self.procs.check_alive)
        self.client.register_service_type('/executor/get_parameters', GetParameters)
        self.client.register_service_type('/samlfd_server/get_parameters', GetParameters)
        self.regions = []
        self.client.node.create_subscription(MarkerArray, names.REGIONS, self.regions.append,
                                             STATE_QOS)
        self.clicked = self.client.node.create_publisher(PointStamped, names.CLICKED_POINT,
                                                         COMMAND_QOS)
        self.demo_pub = self.client.node.create_publisher(PathMsg, names.DEMONSTRATION,
                                                          STATE_QOS)
        self.demos = []   # every demonstration published, this module's and the recorder's
        self.client.node.create_subscription(PathMsg, names.DEMONSTRATION, self.demos.append,
                                             STATE_QOS)
        self.plans = self.client.node.create_publisher(PathMsg, names.REPRODUCTION, STATE_QOS)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.ui = SamlfdUi(context=self.context, parameter_overrides=[
            Parameter('port', value=0), Parameter('status_period', value=0.2)])
        executor = MultiThreadedExecutor(num_threads=4, context=self.context)
        executor.add_node(self.ui)
        self.spinner = BackgroundSpinner(executor, name='ui_test_spin')
        self.page = self.ui.page
        self.probe = UiProbe(self.ui.url)

    def parameters(self, node, *param_names):
        res = self.client.call_read(f'/{node}/get_parameters',
                                    GetParameters.Request(names=list(param_names)), T)
        return [parameter_value_to_python(v) for v in res.values]

    def wait(self, predicate, what, timeout=T):
        """Wait for predicate; a timeout says what the page showed meanwhile, how often
        the GUI looked at the graph then, and what the GUI's and the client's graphs list."""
        looks = self.ui.status.looks
        try:
            self.client.wait(predicate, timeout, what)
        except TimeoutError as exc:
            page = self.page
            errors = [m['updates']['_markdown'] for _, m in list(self.probe.messages)
                      if m.get('type') == 'GuiUpdateMessage' and
                      str(m.get('updates', {}).get('_markdown', '')).startswith('Error')]
            graph, parameters = {}, {}
            for who, node in (('the GUI', self.ui), ('the test client', self.client.node)):
                graph[who] = sorted(node.get_node_names_and_namespaces())
                parameters[who] = sorted(s for s, _ in node.get_service_names_and_types()
                                         if s.endswith('/get_parameters'))
            raise TimeoutError(f'{exc}; the page says: message {page.message.content!r}, '
                               f'preview {page.preview_text.content!r}, '
                               f'status {page.status.content!r}; errors said: '
                               f'{errors}; the status was looked at '
                               f'{self.ui.status.looks - looks} times meanwhile; the graphs '
                               f'list the nodes {graph} and the parameter services '
                               f'{parameters}') from None

    def close(self):
        self.probe.close()
        self.spinner.close()
        self.ui.destroy_node()
        self.context.try_shutdown()
        self.client.close()
        return self.procs.stop()


@pytest.fixture(scope='module')
def system(tmp_path_factory):
    s = System(tmp_path_factory.mktemp('ui'))
    yield s
    report = s.close()
    assert not report.killed, report


@pytest.fixture
def taken_over(system):
    """The executor is up and the GUI has turned its auto_execute off (read back)."""
    system.client.wait_for_services([names.EXECUTE], T)
    system.wait(lambda: system.parameters('executor', 'auto_execute') == [False],
                'auto_execute off')
    # the executor has the new value before the GUI has its answer: wait for the page
    system.wait(lambda: 'auto_execute turned off' in status_row(system.page, 'executor'),
                'the take-over on the page')


def compute_on_page(system, robust=0.0):
    """Compute regions through the page's controls; return the markers the GUI drew."""
    page, ui = system.page, system.ui
    system.wait(lambda: not ui.busy('compute'), 'an earlier compute to end')
    page.metric.value = METRIC
    page.grid.value = GRID
    page.robust.value = robust
    page.point_of_interest.value = 'start'
    n_regions, said = len(system.regions), page.message.content
    system.probe.click('Compute regions')
    system.wait(lambda: len(system.regions) > n_regions or (
        page.message.content != said and page.message.content.startswith('Error')),
        'regions computed', timeout=120.0)
    assert len(system.regions) > n_regions, page.message.content
    system.wait(lambda: not ui.busy('compute'), 'the compute to end')
    assert f'over {GRID ** 3} grid points in' in page.regions_text.content, \
        page.message.content
    markers = system.regions[-1]
    reference = regions_from_markers(markers)
    system.wait(lambda: set(ui.regions.clouds) == set(reference) and all(
        np.array_equal(ui.regions.clouds[k][0], reference[k][0]) for k in reference),
        'the GUI to draw the new regions')
    return markers


@pytest.fixture
def regions(system, taken_over):
    """The module's demonstration on the server and the page, and regions computed for it.

    Returns (demonstration positions (150, 3) [m], the /samlfd/regions markers).
    """
    positions, msg = reach_demo()
    publish_demo(system, msg)
    system.wait(lambda: system.page.demonstration is not None and np.allclose(
        np.asarray(system.page.demonstration.points, float).reshape(-1, 2, 3)[0, 0],
        positions[0], atol=1e-9), 'the page to draw the demonstration')
    return positions, compute_on_page(system)


def publish_demo(system, msg):
    """Publish a demonstration; return once the server has learnt it (its log says)."""
    log = system.procs.procs['samlfd_server'].log_path
    n_learnt = log.read_text(errors='replace').count('from the demonstration topic')
    system.demo_pub.publish(msg)
    system.wait(lambda: log.read_text(errors='replace').count(
        'from the demonstration topic') > n_learnt, 'the server to learn the demonstration')


def status_row(page, node):
    return next((line for line in page.status.content.splitlines()
                 if line.startswith(f'| {node} |')), '')


def grid_point(markers, demo, k=0):
    """The k-th grid point of the markers farthest from the demonstration's start."""
    points = np.vstack([p for p, _, _ in regions_from_markers(markers).values()])
    order = np.argsort(-np.linalg.norm(points - demo[0], axis=1))
    return points[order[k]]


def preview_shown(page, point):
    """True once the page shows a preview from point with its report."""
    return (f'Preview from {format_point(point)}' in page.preview_text.content
            and 'similarity' in page.preview_text.content)


def test_status_shows_every_node_and_previews_never_move_the_arm(system, taken_over):
    """The page lists the four pipeline nodes as up, and the GUI has turned the executor's
    auto_execute off (read back from the executor's own parameter service); the page
    says the arm moves on Execute only."""
    system.client.wait_for_services([names.SET_FREEDRIVE, names.RECORD_START,
                                     names.COMPUTE_REGIONS, names.EXECUTE], T)
    for node in ('sim_bridge', 'demo_recorder', 'samlfd_server', 'executor'):
        system.wait(lambda: '| up |' in status_row(system.page, node), f'{node} up on the page')
    assert 'auto_execute turned off' in status_row(system.page, 'executor')
    assert 'the arm moves when you press Execute' in system.page.pick_help.content


def test_the_server_settings_are_shown_when_it_comes_up(system):
    """The settings the server runs with are shown in the Regions controls (read from its
    parameters when it came up, before anyone touched them)."""
    values = dict(zip(('metric', 'points_per_dim'),
                      system.parameters('samlfd_server', 'metric', 'points_per_dim')))
    system.wait(lambda: system.page.metric.value == values['metric'] and
                system.page.grid.value == values['points_per_dim'],
                'the server settings on the page')


def test_teach_by_freedrive_with_the_hand_gizmo_and_record(system):
    """Freedrive on (the checkbox), the hand gizmo dragged 15 cm through the websocket
    pulls tool0 after it (the sim's /tcp_pose), and the recorder started and stopped by
    the page's buttons publishes a demonstration the page then draws."""
    c, page = system.client, system.page
    c.wait_for_joint_states(T)
    c.wait_for_hand_subscriber(T)
    system.wait(lambda: system.ui.arm.tool_pose() is not None, 'the arm model and joints')
    page.freedrive.value = True  # what the browser's checkbox does, from viser's Python side
    system.wait(lambda: page.hand.visible, 'the hand gizmo')
    tool0, _ = c.tcp_pose()
    np.testing.assert_allclose(page.hand.position, tool0, atol=0.005)
    system.probe.click('Start recording')
    system.wait(lambda: 'recording' in page.teach_text.content.lower(), 'recording started')
    s = np.linspace(0.0, 1.0, 60)[:, None]
    path = tool0 + s * np.array([0.10, 0.08, -0.08])
    system.probe.drag('/teach/hand', path, pace=0.04)  # a person's pace: 2.4 s
    c.wait(lambda: np.linalg.norm(c.tcp_pose()[0] - path[-1]) < 0.01, T,
           'tool0 to follow the hand gizmo')
    n_demos = len(system.demos)
    system.probe.click('Stop recording')
    system.wait(lambda: 'bag' in page.teach_text.content, 'the recorder to name its bag')
    page.freedrive.value = False
    system.wait(lambda: not page.hand.visible, 'freedrive off')
    system.wait(lambda: len(system.demos) > n_demos, 'the recorded demonstration')
    demo = cv.path_to_arrays(system.demos[-1]).positions
    system.wait(lambda: page.demonstration is not None and
                len(page.demonstration.points) == len(demo) - 1 and np.allclose(
                    np.asarray(page.demonstration.points, float).reshape(-1, 2, 3)[:, 0],
                    demo[:-1], atol=1e-6), 'the recorded demonstration drawn')
    assert 0.12 < np.linalg.norm(demo[-1] - demo[0]) < 0.2


def test_the_arm_is_drawn_from_the_robot_description_at_the_joint_state(system):
    """The arm's shapes are those of the URDF sim_bridge publishes, posed at the joint
    state: each shape's pose equals the visual poses of the package's UR5e model at the
    joints the system client reads."""
    from samlfd_ros.robot.visuals import visual_shapes, VisualPoser
    page, c = system.page, system.client
    c.wait_for_joint_states(T)
    robot = load_robot('ur5e')
    shapes = visual_shapes(robot.urdf_path).shapes
    system.wait(lambda: len(page.robot_shapes) == len(shapes) and
                all(h.visible for h in page.robot_shapes), 'the arm drawn')
    joint_names, q_all = c.joint_positions()
    q = np.array([dict(zip(joint_names, q_all))[j] for j in robot.joint_names])
    positions, _ = VisualPoser(robot, shapes).poses(q)
    # the arm stands still: the drawn pose is the pose now, within a redraw step
    drawn = np.array([h.position for h in page.robot_shapes])
    np.testing.assert_allclose(drawn, positions, atol=2e-3)
    assert [h.color for h in page.robot_shapes] == [
        tuple(int(round(255 * v)) for v in s.rgba[:3]) for s in shapes]


def test_compute_regions_with_the_page_settings(system, taken_over):
    """The page's settings reach the server's parameters, and the regions drawn are the
    /samlfd/regions markers, class by class, point by point."""
    page = system.page
    publish_demo(system, reach_demo()[1])
    reference = regions_from_markers(compute_on_page(system))
    assert system.parameters('samlfd_server', 'metric', 'points_per_dim') == [METRIC, GRID]
    assert sum(len(p) for p, _, _ in reference.values()) == GRID ** 3
    for name, (points, colours, size) in reference.items():
        cloud = page.region_clouds[name]
        np.testing.assert_allclose(np.asarray(cloud.points, float), points, atol=1e-6)
        np.testing.assert_allclose(np.asarray(cloud.colors, float) / 255.0, colours,
                                   atol=1 / 255.0 + 1e-9)
        assert cloud.point_size == pytest.approx(size)
    assert all(name in page.legend.content.upper() for name in
               (n.upper() for n in reference if n in ('ja', 'lte', 'dmp')))


def check_drag_preview(system, demo, markers, k):
    """Drag the start gizmo to grid point k in 12 moves; check text, path and Execute."""
    page, probe = system.page, system.probe
    target = grid_point(markers, demo, k)
    start = np.array(page.picks['start'].position, float)
    n_sent = len(probe.messages)
    probe.drag('/pick/start', start + np.linspace(0.0, 1.0, 12)[:, None] * (target - start))
    system.wait(lambda: preview_shown(page, target), 'the preview text')
    # one snapshot of the page: the text, the drawn path and what Execute would run
    with system.page._scene_lock:
        text, shown = page.preview_text.content, page.shown_path()
        offered = not page.execute.disabled
    preview, newest = system.ui.previews.current()
    direct = system.client.reproduce(target, timeout=T)
    assert len(direct.positions) > 10, direct.info.message
    np.testing.assert_allclose(shown, direct.positions, atol=1e-6)
    np.testing.assert_allclose(preview.plan, direct.positions, atol=1e-6)
    assert newest and offered
    assert f'**{direct.info.representation.upper()}**' in text
    assert f'similarity {direct.info.similarity:.3f}' in text
    # what the browser was sent: a /reproduction line from the target
    sent = probe.wait(lambda: next(
        (m for _, m in probe.messages[n_sent:] if m.get('type') == 'LineSegmentsMessage'
         and m['name'] == '/reproduction' and np.allclose(
             m['props']['points'].reshape(-1, 3)[0], target, atol=1e-4)), None),
        T, 'the preview line at the browser')
    assert len(sent['props']['points']) == 6 * (len(direct.positions) - 1)


def test_dragging_the_gizmo_previews_what_the_server_answers_there(system, regions):
    """A drag of the start gizmo (as the browser sends it) ends with the page showing the
    reproduction from the last point, its representation and similarity, equal to a
    direct ~/reproduce from there, with Execute offered; the browser is sent that path."""
    demo, markers = regions
    check_drag_preview(system, demo, markers, 1)


@pytest.mark.stress
def test_twenty_drags_in_a_row_preview_what_the_server_answers_under_two_cpu_hogs(
        system, regions, cpu_hogs):
    """Twenty drags to different grid points, with two CPU hogs running: after each, the
    text, the drawn path and the plan Execute would run all answer the last point."""
    demo, markers = regions
    n_points = sum(len(p) for p, _, _ in regions_from_markers(markers).values())
    for k in range(20):
        check_drag_preview(system, demo, markers, k % n_points)


def test_late_copies_of_other_plans_and_reports_change_nothing_shown(system, regions):
    """After a preview, an older plan arriving on /samlfd/reproduction (another client's,
    or a late copy of an earlier preview) and a report of another point change neither
    the path drawn nor the text; Execute stays offered for the preview."""
    demo, markers = regions
    page, ui = system.page, system.ui
    first, target = grid_point(markers, demo, 2), grid_point(markers, demo, 3)
    ui.pick('start', first, source='test')
    system.wait(lambda: preview_shown(page, first), 'the first preview')
    old = system.client.reproduce(first, timeout=T)
    ui.pick('start', target, source='test')
    system.wait(lambda: preview_shown(page, target), 'the second preview')
    text, shown = page.preview_text.content, page.shown_path()
    n_infos = len(ui.previews._infos)
    # the old plan, newly stamped, as a late copy or another client would publish it
    late = cv.arrays_to_path(old.positions, None, None, stamp=12345.0)
    system.plans.publish(late)
    system.wait(lambda: ui.execution._last_stamp == (12345, 0), 'the GUI to get the plan')
    system.client.reproduce(first, timeout=T)  # its report reaches the GUI too
    system.wait(lambda: len(ui.previews._infos) > n_infos, 'the GUI to get the report')
    assert page.preview_text.content == text
    np.testing.assert_allclose(page.shown_path(), shown, atol=0.0)
    assert not page.execute.disabled


def test_execute_runs_the_previewed_reproduction(system, regions):
    """Execute (the button) runs the preview: the executor reports success, the page says
    so, and tool0 ends at the preview's last point; the preview moved nothing (the
    executor stored its plan, its log says, and published no result)."""
    demo, markers = regions
    page, c = system.page, system.client
    log = system.procs.procs['executor'].log_path
    n_stored = log.read_text(errors='replace').count('stored a path')
    n_results = c.n_execution_results()
    target = grid_point(markers, demo, 0)
    system.ui.pick('start', target, source='test')
    system.wait(lambda: preview_shown(page, target), 'the preview')
    system.wait(lambda: log.read_text(errors='replace').count('stored a path') > n_stored,
                'the executor to store the preview')
    assert c.n_execution_results() == n_results
    preview_end = page.shown_path()[-1]
    system.probe.click('Execute')
    result = c.wait_for_execution_result(n_results, 120.0)
    assert result.success, (result.message, system.procs.procs['sim_bridge'].log_tail(),
                            system.procs.procs['executor'].log_tail())
    system.wait(lambda: page.execution_text.content.startswith('Executed'), 'the page to say')
    assert f'{1000 * result.rms_error_m:.1f} mm' in page.execution_text.content
    joint_names, q_all = c.joint_positions()
    robot = load_robot('ur5e')
    q = np.array([dict(zip(joint_names, q_all))[j] for j in robot.joint_names])
    assert np.linalg.norm(fk_pose(robot, q)[0] - preview_end) < 0.005


def publish_click(system, point, frame='base_link'):
    msg = PointStamped()
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in point)
    system.clicked.publish(msg)


def test_clicked_point_from_rviz_is_a_pick_and_bad_ones_are_said(system, regions):
    """A /clicked_point inside the grid moves the gizmo and previews from there; one in
    another frame and one outside the grid are said in words and ask nothing: the valid
    click after them is the only request the GUI made since."""
    demo, markers = regions
    page, ui = system.page, system.ui
    system.wait(lambda: system.clicked.get_subscription_count() > 0, 'the GUI subscribed')
    n_requests = ui.previews.requests
    publish_click(system, [0.1, 0.2, 0.3], frame='map')
    system.wait(lambda: "frame 'map'" in page.message.content, 'the frame refused')
    box_lo, box_hi = ui.regions.box
    outside = box_hi + 0.05
    publish_click(system, outside)
    system.wait(lambda: 'outside the regions grid' in page.message.content, 'outside said')
    assert page.execute.disabled
    inside = grid_point(markers, demo, 2)
    publish_click(system, inside)
    system.wait(lambda: preview_shown(page, inside), 'the clicked preview')
    np.testing.assert_allclose(page.picks['start'].position, inside, atol=1e-9)
    assert ui.previews.requests == n_requests + 1


def test_refused_reproduction_is_said_with_the_servers_reason(system, regions):
    """With a robust threshold of 1, a point where no representation reaches it is
    refused by the server; the page shows the server's reason and offers no Execute."""
    page = system.page
    markers = compute_on_page(system, robust=1.0)
    assert system.parameters('samlfd_server', 'robust_threshold') == [1.0]
    clouds = regions_from_markers(markers)
    assert 'none' in clouds, sorted(clouds)
    target = clouds['none'][0][0]
    direct = system.client.reproduce(target, timeout=T)
    assert len(direct.positions) == 0 and not direct.info.ok
    system.page.place_pick('start', target)
    system.ui.pick('start', target, source='test')
    system.wait(lambda: page.preview_text.content.startswith('No reproduction:'),
                'the refusal on the page')
    assert direct.info.message.split(':')[0] in page.preview_text.content
    assert 'refused the reproduction' in page.message.content
    assert page.execute.disabled


def test_a_node_that_is_down_is_said_in_words(system, regions):
    """With the executor stopped, the page marks it down, and Execute says it is not
    running instead of failing silently; the GUI stays up (the executor is started
    again after)."""
    demo, markers = regions
    page = system.page
    inside = grid_point(markers, demo, 3)
    system.ui.pick('start', inside, source='test')
    system.wait(lambda: preview_shown(page, inside), 'a preview')
    system.procs.interrupt('executor')
    system.procs.procs['executor'].popen.wait(timeout=10.0)
    system.procs.procs.pop('executor')  # stopped on purpose: not a node that died
    try:
        system.wait(lambda: '**down**' in status_row(page, 'executor'), 'executor down')
        started = time.monotonic()
        system.probe.click('Execute')
        system.wait(lambda: 'is not offered' in page.message.content, 'the page to say')
        assert '/executor/execute' in page.message.content
        assert time.monotonic() - started < T
        system.wait(lambda: not system.ui.busy('execute'), 'the GUI to be ready again')
        assert system.ui.pick('start', grid_point(markers, demo, 4), source='test')
    finally:
        system.procs.start('executor', EXECUTOR_PARAMS)


def test_demo_ui_serves_the_gui_until_ctrl_c(tmp_path):
    """samlfd-demo --ui's last step: samlfd_ui starts beside the nodes, its URL is said,
    and Ctrl-C (SIGINT to the demo) ends the wait; the GUI then exits 0 within 2 s of
    its own SIGINT. `--ui` is a flag of the command line, not a demo setting."""
    import signal
    import threading
    from samlfd_ros.demo import serve_ui
    from samlfd_ros.demo_settings import build_parser, settings_from_args
    assert build_parser().parse_args(['--ui']).ui
    assert not hasattr(settings_from_args(['--ui']), 'ui')
    domain = int(os.environ['ROS_DOMAIN_ID'])
    said = []

    def say(text):
        said.append(text)
        if 'the GUI is at' in text:  # the person reads the URL, later presses Ctrl-C
            threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGINT)).start()

    # Ctrl-C raises KeyboardInterrupt, as in a terminal, even where this test runner was
    # started with SIGINT ignored (a background job of a shell without job control)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with NodeProcesses(tmp_path / 'logs', domain) as procs, \
                SystemClient(domain, 'ui_demo_test', alive=procs.check_alive) as client:
            serve_ui(procs, client, say=say)
            assert any(t.startswith('the GUI is at http://127.0.0.1:') for t in said), said
            assert said[-1] == 'Ctrl-C: stopping the nodes'
            report = procs.stop()
    finally:
        signal.signal(signal.SIGINT, previous)
    assert report.exit_codes == {'samlfd_ui': 0} and not report.killed, report
    assert report.seconds['samlfd_ui'] < 2.0
