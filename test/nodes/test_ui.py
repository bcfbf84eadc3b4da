# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""samlfd_ui against the running system, without a browser.

sim_bridge, demo_recorder, samlfd_server and executor run as OS processes (their console
scripts) on this module's domain; the GUI node runs in this process, so its page (viser's
server-side state: what every browser is sent) can be read from Python. The person is
played through UiProbe, a websocket client that sends what the browser sends (gizmo
drags, button clicks); the page's checkboxes and sliders are set from viser's Python side.
Every check compares with an independent source: the nodes' own services and topics
through a SystemClient (a direct ~/reproduce, the executor's parameters, the /samlfd/regions
markers, the tool pose). The tests run in order on one system (teach -> regions -> pick ->
execute -> errors); each waits on conditions, never a fixed time.
"""
import os
import time

from geometry_msgs.msg import PointStamped
import numpy as np
import pytest
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from visualization_msgs.msg import MarkerArray

from samlfd_ros.nodes import interfaces as names
from samlfd_ros.nodes.common import BackgroundSpinner
from samlfd_ros.nodes.qos import COMMAND_QOS, STATE_QOS
from samlfd_ros.nodes.ui import format_point, regions_from_markers, SamlfdUi
from samlfd_ros.robot.kinematics import fk_pose
from samlfd_ros.system import NodeProcesses, SystemClient
from samlfd_ros.system.ui_probe import UiProbe

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RATE_FACTOR = 2.0
GRID = 3
METRIC = 'hausdorff'
T = 60.0  # [s] longest wait of any one step


class System:
    """The node processes, a system client, the GUI node in this process and a probe."""

    def __init__(self, tmp):
        domain = int(os.environ['ROS_DOMAIN_ID'])
        self.procs = NodeProcesses(tmp / 'logs', domain)
        self.procs.start('sim_bridge', {'rate_factor': RATE_FACTOR})
        self.procs.start('demo_recorder', {'output_dir': str(tmp / 'bags')})
        self.procs.start('samlfd_server', {'auto_compute': False, 'metric': 'frechet',
                                           'points_per_dim': 4})
        self.procs.start('executor')  # auto_execute true, as configured: the GUI turns it off
        self.client = SystemClient(domain, 'ui_test', alive=self.procs.check_alive)
        self.client.register_service_type('/executor/get_parameters', GetParameters)
        self.client.register_service_type('/samlfd_server/get_parameters', GetParameters)
        self.regions = []
        self.client.node.create_subscription(MarkerArray, names.REGIONS, self.regions.append,
                                             STATE_QOS)
        self.clicked = self.client.node.create_publisher(PointStamped, names.CLICKED_POINT,
                                                         COMMAND_QOS)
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
        res = self.client.call(f'/{node}/get_parameters',
                               GetParameters.Request(names=list(param_names)), T)
        out = []
        for v in res.values:
            out.append({1: v.bool_value, 2: v.integer_value, 3: v.double_value,
                        4: v.string_value, 9: list(v.string_array_value)}.get(v.type))
        return out

    def wait(self, predicate, what, timeout=T):
        """Wait for predicate; a timeout says what the page showed meanwhile."""
        try:
            self.client.wait(predicate, timeout, what)
        except TimeoutError as exc:
            page = self.page
            raise TimeoutError(f'{exc}; the page says: message {page.message.content!r}, '
                               f'preview {page.preview_text.content!r}, '
                               f'status {page.status.content!r}') from None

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


def status_row(page, node):
    return next((line for line in page.status.content.splitlines()
                 if line.startswith(f'| {node} |')), '')


def test_status_shows_every_node_and_previews_never_move_the_arm(system):
    """The page lists the four pipeline nodes as up, and the GUI has turned the executor's
    auto_execute off (read back from the executor's own parameter service)."""
    system.client.wait_for_services([names.SET_FREEDRIVE, names.RECORD_START,
                                     names.COMPUTE_REGIONS, names.EXECUTE], T)
    for node in ('sim_bridge', 'demo_recorder', 'samlfd_server', 'executor'):
        system.wait(lambda: '| up |' in status_row(system.page, node), f'{node} up on the page')
    system.wait(lambda: system.parameters('executor', 'auto_execute') == [False],
                'auto_execute off')
    # the executor has the new value before the GUI has its answer: wait for the page
    system.wait(lambda: 'auto_execute turned off' in status_row(system.page, 'executor'),
                'the take-over on the page')
    # the settings the server runs with are shown (read from its parameters)
    system.wait(lambda: system.page.metric.value == 'frechet' and system.page.grid.value == 4,
                'the server settings on the page')


def test_teach_by_freedrive_with_the_hand_gizmo_and_record(system):
    """Freedrive on (the checkbox), the hand gizmo dragged 15 cm through the websocket
    pulls tool0 after it (the sim's /tcp_pose), and the recorder started and stopped by
    the page's buttons publishes a demonstration the page then draws."""
    c, page = system.client, system.page
    c.wait_for_joint_states(T)
    c.wait_for_hand_subscriber(T)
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
    system.probe.click('Stop recording')
    system.wait(lambda: 'bag' in page.teach_text.content, 'the recorder to name its bag')
    page.freedrive.value = False
    system.wait(lambda: not page.hand.visible, 'freedrive off')
    demo = c.demonstration(T).positions
    system.wait(lambda: page.demonstration is not None and
                len(page.demonstration.points) == len(demo) - 1, 'the demonstration drawn')
    drawn = np.asarray(page.demonstration.points, float).reshape(-1, 2, 3)[:, 0]
    np.testing.assert_allclose(drawn, demo[:-1], atol=1e-6)
    assert 0.12 < np.linalg.norm(demo[-1] - demo[0]) < 0.2


def test_compute_regions_with_the_page_settings(system):
    """The page's settings reach the server's parameters, and the regions drawn are the
    /samlfd/regions markers, class by class, point by point."""
    page = system.page
    page.metric.value = METRIC
    page.grid.value = GRID
    page.robust.value = 0.0
    n_regions = len(system.regions)
    system.probe.click('Compute regions')
    system.wait(lambda: f'over {GRID ** 3} grid points in' in page.regions_text.content,
                'regions computed', timeout=120.0)
    assert system.parameters('samlfd_server', 'metric', 'points_per_dim') == [METRIC, GRID]
    system.wait(lambda: len(system.regions) > n_regions, 'the regions markers')
    reference = regions_from_markers(system.regions[-1])
    system.wait(lambda: set(page.region_clouds) == set(reference), 'the clouds drawn')
    assert sum(len(p) for p, _, _ in reference.values()) == GRID ** 3
    for name, (points, colours, size) in reference.items():
        cloud = page.region_clouds[name]
        np.testing.assert_allclose(np.asarray(cloud.points, float), points, atol=1e-6)
        np.testing.assert_allclose(np.asarray(cloud.colors, float) / 255.0, colours,
                                   atol=1 / 255.0 + 1e-9)
        assert cloud.point_size == pytest.approx(size)
    assert all(name in page.legend.content.upper() for name in
               (n.upper() for n in reference if n in ('ja', 'lte', 'dmp')))


def grid_point(system, k=0):
    """A grid point of the last regions, away from the demonstration's start."""
    points = np.vstack([p for p, _, _ in regions_from_markers(system.regions[-1]).values()])
    start = system.client.demonstration(T).positions[0]
    order = np.argsort(-np.linalg.norm(points - start, axis=1))
    return points[order[k]]


def test_dragging_the_gizmo_previews_what_the_server_answers_there(system):
    """A drag of the start gizmo (as the browser sends it) ends with the page showing the
    reproduction from the last point and its representation and similarity, equal to a
    direct ~/reproduce from there; the browser is sent that path."""
    page, probe = system.page, system.probe
    target = grid_point(system, 1)
    start = np.array(page.picks['start'].position, float)
    n_sent = len(probe.messages)
    probe.drag('/pick/start', start + np.linspace(0.0, 1.0, 12)[:, None] * (target - start))
    system.wait(lambda: f'Preview from {format_point(target)}' in page.preview_text.content
                and 'similarity' in page.preview_text.content, 'the preview text')
    direct = system.client.reproduce(target, timeout=T)
    assert len(direct.positions) > 10, direct.info.message
    np.testing.assert_allclose(page.shown_path(), direct.positions, atol=1e-6)
    assert f'**{direct.info.representation.upper()}**' in page.preview_text.content
    assert f'similarity {direct.info.similarity:.3f}' in page.preview_text.content
    # what the browser was sent: a /reproduction line from the target
    sent = probe.wait(lambda: next(
        (m for _, m in probe.messages[n_sent:] if m.get('type') == 'LineSegmentsMessage'
         and m['name'] == '/reproduction' and np.allclose(
             m['props']['points'].reshape(-1, 3)[0], target, atol=1e-4)), None),
        T, 'the preview line at the browser')
    assert len(sent['props']['points']) == 6 * (len(direct.positions) - 1)
    assert not page.execute.disabled


def test_execute_runs_the_previewed_reproduction(system):
    """Execute (the button) runs the preview: the executor reports success, the page says
    so, and tool0 ends at the preview's last point; the previews before it moved nothing
    (the executor stored them: its log says so for each, with no result published)."""
    page, c = system.page, system.client
    log = system.procs.procs['executor'].log_path
    system.wait(lambda: 'stored a path' in log.read_text(errors='replace'),
                'the executor to store the preview')
    assert c.n_execution_results() == 0
    preview_end = page.shown_path()[-1]
    system.probe.click('Execute')
    result = c.wait_for_execution_result(0, 120.0)
    assert result.success, (result.message, system.procs.procs['sim_bridge'].log_tail(),
                            system.procs.procs['executor'].log_tail())
    system.wait(lambda: page.execution_text.content.startswith('Executed'), 'the page to say')
    assert f'{1000 * result.rms_error_m:.1f} mm' in page.execution_text.content
    names_q = c.joint_positions()
    q = np.array([dict(zip(*names_q))[j] for j in system.ui.robot.joint_names])
    assert np.linalg.norm(fk_pose(system.ui.robot, q)[0] - preview_end) < 0.005


def publish_click(system, point, frame='base_link'):
    msg = PointStamped()
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in point)
    system.clicked.publish(msg)


def test_clicked_point_from_rviz_is_a_pick_and_bad_ones_are_said(system):
    """A /clicked_point inside the grid moves the gizmo and previews from there; one in
    another frame and one outside the grid are said in words and ask nothing: the valid
    click after them is the only request the GUI made since."""
    page, ui = system.page, system.ui
    system.wait(lambda: system.clicked.get_subscription_count() > 0, 'the GUI subscribed')
    n_requests = ui.preview_requests
    publish_click(system, [0.1, 0.2, 0.3], frame='map')
    system.wait(lambda: "frame 'map'" in page.message.content, 'the frame refused')
    box_lo, box_hi = ui._grid_box
    outside = box_hi + 0.05
    publish_click(system, outside)
    system.wait(lambda: 'outside the regions grid' in page.message.content, 'outside said')
    assert page.execute.disabled
    inside = grid_point(system, 2)
    publish_click(system, inside)
    system.wait(lambda: f'Preview from {format_point(inside)}' in page.preview_text.content
                and 'similarity' in page.preview_text.content, 'the clicked preview')
    np.testing.assert_allclose(page.picks['start'].position, inside, atol=1e-9)
    assert ui.preview_requests == n_requests + 1


def test_refused_reproduction_is_said_with_the_servers_reason(system):
    """With a robust threshold of 1, a point where no representation reaches it is
    refused by the server; the page shows the server's reason and offers no Execute."""
    page = system.page
    page.robust.value = 1.0
    system.probe.click('Compute regions')
    system.wait(lambda: 'regions computed' in page.message.content and
                system.parameters('samlfd_server', 'robust_threshold') == [1.0],
                'the robust regions', timeout=120.0)
    system.wait(lambda: 'none' in regions_from_markers(system.regions[-1]), 'none points')
    target = regions_from_markers(system.regions[-1])['none'][0][0]
    direct = system.client.reproduce(target, timeout=T)
    assert len(direct.positions) == 0 and not direct.info.ok
    system.page.place_pick('start', target)
    system.ui.pick('start', target, source='test')
    system.wait(lambda: page.preview_text.content.startswith('No reproduction:'),
                'the refusal on the page')
    assert direct.info.message.split(':')[0] in page.preview_text.content
    assert 'refused the reproduction' in page.message.content
    assert page.execute.disabled


def test_a_node_that_is_down_is_said_in_words(system):
    """With the executor stopped, the page marks it down, and Execute says it is not
    running instead of failing silently; the GUI stays up."""
    page = system.page
    page.robust.value = 0.0
    system.probe.click('Compute regions')
    system.wait(lambda: system.parameters('samlfd_server', 'robust_threshold') == [0.0] and
                'regions computed' in page.message.content, 'regions again', timeout=120.0)
    inside = grid_point(system, 3)
    system.ui.pick('start', inside, source='test')
    system.wait(lambda: f'Preview from {format_point(inside)}' in page.preview_text.content
                and 'similarity' in page.preview_text.content, 'a preview')
    system.procs.interrupt('executor')
    system.procs.procs['executor'].popen.wait(timeout=10.0)
    system.procs.procs.pop('executor')  # stopped on purpose: not a node that died
    system.wait(lambda: '**down**' in status_row(page, 'executor'), 'executor down')
    started = time.monotonic()
    system.probe.click('Execute')
    system.wait(lambda: 'is not offered' in page.message.content, 'the page to say')
    assert '/executor/execute' in page.message.content
    assert time.monotonic() - started < T
    system.wait(lambda: not system.ui.busy('execute'), 'the GUI to be ready again')
    assert system.ui.pick('start', grid_point(system, 4), source='test')


def test_demo_ui_serves_the_gui_until_ctrl_c(tmp_path):
    """samlfd-demo --ui's last step: samlfd_ui starts beside the nodes, its URL is said,
    and Ctrl-C (SIGINT to the demo) ends the wait; the GUI then exits 0 within 2 s of
    its own SIGINT. `--ui` is a flag of the command line, not a demo setting."""
    import signal
    import threading
    from samlfd_ros.demo import build_parser, serve_ui, settings_from_args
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
