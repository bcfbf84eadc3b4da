# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""samlfd_ui: the paper's GUI in a browser (teach, see the regions, pick a point, execute).

A ROS node that serves a web page (viser, :mod:`samlfd_ros.nodes.ui_page`) on ``host``:
``port`` and talks to the running system only through its existing interfaces
(DESIGN.md section 4); it offers no interface of its own:

    subscribes  /joint_states            the arm drawn live (Pinocchio FK of the URDF)
                /samlfd/demonstration    the demonstration (latched)
                /samlfd/regions          grid points coloured by class (latched markers)
                /samlfd/reproduction     the latest reproduction (latched)
                /samlfd/reproduction_info, /samlfd/execution_result   what they were
                /clicked_point           RViz's Publish Point: a picked point
    publishes   /teach/hand_target       the hand gizmo, while freedrive is on
    calls       /sim_bridge/set_freedrive, /demo_recorder/start, /demo_recorder/stop,
                /samlfd_server/compute_regions, /samlfd_server/reproduce,
                /executor/execute, and the parameter services of samlfd_server
                (metric, representations, grid, point of interest, robust threshold)
                and executor (auto_execute)

Picking: a gizmo move (or a clicked point) inside the regions grid asks ~/reproduce
from there; moves coalesce (one request in flight, the newest point next, at least
``preview_interval`` apart), so a preview follows the gizmo within about two round
trips of its last move. The plan is drawn from the answer; which representation and
how similar comes with the server's report. Execute runs that plan: the executor runs
the last /samlfd/reproduction, so when the last one the page saw is not the picked
one, the page asks for it again first. The executor's auto_execute is turned off
(``manual_execute``), so a preview never moves the arm.

Bad input never raises out of a callback: a point outside the grid, a refused
reproduction, a node that is down, a failed execution are said on the page in words
(and logged).

Threads: ROS callbacks on the node's MultiThreadedExecutor; page callbacks on viser's
thread pool or event loop; each slow action (a service call) on a daemon thread of
its own, so nothing blocks the page or the executor. Positions (3,) or (N, 3) [m] in
base_link; quaternions x, y, z, w unless named wxyz.
"""
from __future__ import annotations

from collections import deque
import sys
import threading
import time
import traceback
from typing import Callable, Dict, List, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseStamped
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
import numpy as np
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import Marker, MarkerArray

from samlfd_ros.core import metrics as core_metrics
from samlfd_ros.core.errors import SamlfdError
from samlfd_ros.core.labels import colour_of, display_name, INCONCLUSIVE, NONE, TIED
from samlfd_ros.core.representations import available as available_representations
from samlfd_ros.nodes import conversions as cv
from samlfd_ros.nodes import interfaces
from samlfd_ros.nodes.common import run_node
from samlfd_ros.nodes.intake import LatestMessage
from samlfd_ros.nodes.params import (declare_params, FROM_CONFIG, node_specs, ParamSpec,
                                     read_settings, settings_class, validate_params)
from samlfd_ros.nodes.qos import COMMAND_QOS, EVENT_QOS, STATE_QOS, STREAM_QOS
from samlfd_ros.nodes.service_queue import NotByTheExecutor, SERVICE_QOS
from samlfd_ros.nodes.ui_page import PICKS, UiPage
from samlfd_ros.robot.kinematics import fk_pose
from samlfd_ros.robot.model import load_robot, ROBOTS
from samlfd_ros.robot.visuals import visual_shapes, VisualPoser
from samlfd_ros.system.results import ExecutionResult, RegionsSummary, ReproductionInfo

NODE_NAME = 'samlfd_ui'
SERVER, BRIDGE, RECORDER, EXECUTOR = 'samlfd_server', 'sim_bridge', 'demo_recorder', 'executor'
POINTS_OF_INTEREST = ('start', 'end', 'both')
GRID_TOLERANCE = 1e-6     # [m] a point this close outside the grid's box still counts inside
MATCH_TOLERANCE = 1e-6    # [m] a report or plan belongs to a request that starts this close
REDRAW_STEP = 1e-4        # [rad] the arm is redrawn when a joint moved more than this
PREVIEW_COLOUR = '#ff7f0e'   # until the report says which representation it is
_POLL_S = 0.1             # [s] longest wait of a call before it looks at the shutdown flag

PARAMS = [
    ParamSpec('host', FROM_CONFIG, 'Address the page is served on (127.0.0.1: this machine '
              'only; 0.0.0.0: every interface)', read_only=True),
    ParamSpec('port', FROM_CONFIG, 'TCP port of the page; when taken, the next free one; '
              '0 = any free port [-]', range=(0, 65535, 1), read_only=True),
    ParamSpec('robot', FROM_CONFIG, 'Arm drawn from its URDF', choices=tuple(ROBOTS),
              read_only=True),
    ParamSpec('frame_id', interfaces.BASE_FRAME, 'The frame of the scene and of every request',
              read_only=True),
    ParamSpec('joint_states_topic', interfaces.JOINT_STATES, 'Joint states (the arm drawn)',
              read_only=True),
    ParamSpec('demo_topic', interfaces.DEMONSTRATION, 'Demonstration (nav_msgs/Path, latched)',
              read_only=True),
    ParamSpec('regions_topic', interfaces.REGIONS, 'Regions map (MarkerArray, latched)',
              read_only=True),
    ParamSpec('reproduction_topic', interfaces.REPRODUCTION, 'Latest reproduction (latched)',
              read_only=True),
    ParamSpec('info_topic', interfaces.REPRODUCTION_INFO, 'Reproduction reports',
              read_only=True),
    ParamSpec('result_topic', interfaces.EXECUTION_RESULT, 'Execution results',
              read_only=True),
    ParamSpec('clicked_point_topic', interfaces.CLICKED_POINT, "RViz's Publish Point "
              '(geometry_msgs/PointStamped): a picked point', read_only=True),
    ParamSpec('hand_target_topic', interfaces.HAND_TARGET, 'Where the hand gizmo pulls tool0 '
              'in freedrive (geometry_msgs/PoseStamped)', read_only=True),
    ParamSpec('scene_rate', FROM_CONFIG, 'Redraws of the arm per second at most [Hz]',
              range=(1.0, 120.0, 0.0)),
    ParamSpec('preview_interval', FROM_CONFIG, 'Debounce of previews: least time between '
              'two ~/reproduce requests while a gizmo moves [s]', range=(0.0, 2.0, 0.0)),
    ParamSpec('service_timeout', FROM_CONFIG, 'Longest wait for a quick service answer [s]',
              range=(0.1, 600.0, 0.0)),
    ParamSpec('compute_timeout', FROM_CONFIG, 'Longest wait for ~/compute_regions [s]',
              range=(1.0, 86400.0, 0.0)),
    ParamSpec('execute_timeout', FROM_CONFIG, 'Longest wait for an execution [s]',
              range=(1.0, 3600.0, 0.0)),
    ParamSpec('status_period', FROM_CONFIG, 'How often the node status is looked at [s]',
              range=(0.05, 60.0, 0.0)),
    ParamSpec('manual_execute', FROM_CONFIG, "Turn the executor's auto_execute off, so "
              'previews never move the arm (the arm moves on Execute only)'),
    ParamSpec('grid_max', FROM_CONFIG, 'Largest grid points per dimension the page offers [-]',
              range=(2, 60, 1)),
]


class UiError(Exception):
    """Something the person asked for that cannot be done; the message says why, in words."""


class DirectClient:
    """A service client whose caller takes the answer itself, from a wait set of its own.

    Why: an answer taken by the node's MultiThreadedExecutor reaches the waiting thread
    30-60 ms later while the page is busy (GIL hand-overs between the executor's
    threads, viser's event loop and its thread pool); a preview must follow a drag. One
    call at a time (a lock); an answer to an earlier, abandoned call is dropped.
    """

    def __init__(self, node: Node, srv_type, name: str):
        self._node = node
        self.client = node.create_client(srv_type, name, qos_profile=SERVICE_QOS,
                                         callback_group=NotByTheExecutor())
        self.srv_name = self.client.srv_name
        self._lock = threading.Lock()

    def service_is_ready(self) -> bool:
        """Return True when the service is offered."""
        return self.client.service_is_ready()

    def call(self, request, timeout: float, closing: threading.Event):
        """Return the answer, or None when none came within timeout [s] or on closing."""
        client, context = self.client, self._node.context
        deadline = time.monotonic() + timeout
        with self._lock:
            with client.handle:
                sequence = client.handle.send_request(request)
            while not closing.is_set():
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                with client.handle, context.handle:
                    wait_set = _rclpy.WaitSet(0, 0, 0, 1, 0, 0, context.handle)
                    wait_set.clear_entities()
                    wait_set.add_client(client.handle)
                    wait_set.wait(int(min(left, _POLL_S) * 1e9))
                    while True:
                        header, response = client.handle.take_response(
                            client.srv_type.Response)
                        if header is None:
                            break
                        if header.request_id.sequence_number == sequence:
                            return response
        return None


def _pose_param(name: str, value) -> ParameterMsg:
    """Build an rcl_interfaces Parameter from a Python value (bool, int, float, str, [str])."""
    v = ParameterValue()
    if isinstance(value, bool):
        v.type, v.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        v.type, v.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        v.type, v.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, str):
        v.type, v.string_value = ParameterType.PARAMETER_STRING, value
    else:
        v.type, v.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, list(value)
    return ParameterMsg(name=name, value=v)


def _param_value(v: ParameterValue):
    """Return the Python value of an rcl_interfaces ParameterValue (None when not set)."""
    return {ParameterType.PARAMETER_BOOL: lambda: v.bool_value,
            ParameterType.PARAMETER_INTEGER: lambda: v.integer_value,
            ParameterType.PARAMETER_DOUBLE: lambda: v.double_value,
            ParameterType.PARAMETER_STRING: lambda: v.string_value,
            ParameterType.PARAMETER_STRING_ARRAY: lambda: list(v.string_array_value),
            }.get(v.type, lambda: None)()


def regions_from_markers(msg: MarkerArray) -> Dict[str, Tuple[np.ndarray, np.ndarray, float]]:
    """Return {class: (points (k, 3) [m], colours (k, 3) in [0, 1], diameter [m])}.

    One SPHERE_LIST per class (namespace = class name), as samlfd_server publishes;
    a DELETEALL clears what came before it in the same array.
    """
    out: Dict[str, Tuple[np.ndarray, np.ndarray, float]] = {}
    for m in msg.markers:
        if m.action == Marker.DELETEALL:
            out.clear()
            continue
        if m.action != Marker.ADD or not m.points:
            continue
        pts = np.array([(p.x, p.y, p.z) for p in m.points], dtype=float)
        if len(m.colors) == len(m.points):
            rgb = np.array([(c.r, c.g, c.b) for c in m.colors], dtype=float)
        else:
            rgb = np.tile([m.color.r, m.color.g, m.color.b], (len(pts), 1))
        if m.ns in out:
            p0, c0, s0 = out[m.ns]
            pts, rgb = np.vstack([p0, pts]), np.vstack([c0, rgb])
        out[m.ns] = (pts, rgb, float(m.scale.x))
    return out


def info_text(info: ReproductionInfo) -> str:
    """Say which representation a report chose and how similar, in one line of markdown."""
    if not info.ok:
        return f'refused: {info.message}'
    others = ', '.join(f'{display_name(k)} {v:.2f}' for k, v in info.similarities.items())
    region = display_name(info.region) if info.region else '?'
    agreed = '' if info.classifier_agreed else f' (exact best: {display_name(info.exact_best)})'
    return (f'**{display_name(info.representation)}**, similarity {info.similarity:.3f}; '
            f'region {region}{agreed}; all: {others}')


def format_point(point) -> str:
    """Return '(0.512, 0.031, 0.402) m' for a point (3,) [m], as the page writes it."""
    return '(' + ', '.join(f'{v:.3f}' for v in np.asarray(point, float)) + ') m'


class SamlfdUi(Node):
    """The GUI node; see the module docstring. kwargs go to Node (context, overrides)."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._specs = node_specs(NODE_NAME, PARAMS)
        declare_params(self, self._specs)
        self._settings_class = settings_class('UiSettings', self._specs)
        self.settings = read_settings(self, self._settings_class, self._specs)
        self.add_on_set_parameters_callback(lambda ps: validate_params(self._specs, ps))
        self.add_post_set_parameters_callback(self._on_parameters_set)
        st = self.settings
        self.robot = load_robot(st.robot)
        visuals = visual_shapes(self.robot.urdf_path)
        self._poser = VisualPoser(self.robot, visuals.shapes)

        self._lock = threading.Condition()
        self._closing = threading.Event()
        self._q: Optional[np.ndarray] = None           # latest joint angles [rad]
        self._q_time = 0.0                              # [s] monotonic, when it came
        self._q_drawn: Optional[np.ndarray] = None
        self._demo: Optional[np.ndarray] = None
        self._regions: Dict[str, Tuple[np.ndarray, np.ndarray, float]] = {}
        self._grid_box: Optional[Tuple[np.ndarray, np.ndarray]] = None
        self._mode = 'start'                            # the server's point_of_interest
        self._pick = {w: None for w in PICKS}           # the picked points (3,)
        self._wanted: Optional[Tuple[int, np.ndarray, np.ndarray]] = None  # seq, start, goal
        self._move_seq = 0
        self._sent_seq = 0
        self._last_sent = 0.0
        self._preview: Optional[dict] = None   # the request answered last: seq, start, goal,
        #                                        positions (or None), info, t_sent
        self._shown: Optional[np.ndarray] = None        # the reproduction drawn (T, 3)
        self._latest_repro: Optional[np.ndarray] = None  # last /samlfd/reproduction (T, 3)
        self._infos: deque = deque(maxlen=200)          # (t_arrival, ReproductionInfo)
        self._results: List[ExecutionResult] = []
        self.preview_requests = 0                       # ~/reproduce calls made
        self._busy: Dict[str, bool] = {}                # action -> running
        self._activity = {BRIDGE: '', RECORDER: 'idle', SERVER: 'no regions yet',
                          EXECUTOR: 'idle'}
        self._freedrive = False
        self._hand_quat = np.array([0.0, 0.0, 0.0, 1.0])
        self._compute_started: Optional[float] = None
        self._last_compute: Optional[Tuple[int, float]] = None   # (grid points, seconds)
        self._seen_up: Dict[str, bool] = {}
        self._quiet = 0                                 # >0: page updates we make ourselves

        group = ReentrantCallbackGroup()
        self._group = group
        # The joint stream at the control rate (the publisher's reliable profile, qos.py),
        # read at the scene rate when the arm is drawn: taking all 250-500 messages a
        # second through the executor cost this process a third of a core for nothing.
        self._joints = LatestMessage(self, JointState, st.joint_states_topic, STREAM_QOS)
        self._joints_msg = None                         # the last one turned into _q
        # Demonstration, regions and the last reproduction are latched state: get them late.
        self.create_subscription(Path, st.demo_topic, self._on_demo, STATE_QOS,
                                 callback_group=group)
        self.create_subscription(MarkerArray, st.regions_topic, self._on_regions, STATE_QOS,
                                 callback_group=group)
        self.create_subscription(Path, st.reproduction_topic, self._on_reproduction,
                                 STATE_QOS, callback_group=group)
        # Reports are events, one per request: every one of a burst.
        self.create_subscription(DiagnosticStatus, st.info_topic, self._on_info, EVENT_QOS,
                                 callback_group=group)
        self.create_subscription(DiagnosticStatus, st.result_topic, self._on_result, EVENT_QOS,
                                 callback_group=group)
        # RViz's Publish Point tool publishes reliable, volatile, depth 10: a command.
        self.create_subscription(PointStamped, st.clicked_point_topic, self._on_clicked_point,
                                 COMMAND_QOS, callback_group=group)
        # Every hand target must arrive, in order (sim_bridge subscribes with this too).
        self._hand_pub = self.create_publisher(PoseStamped, st.hand_target_topic, COMMAND_QOS)

        svc = interfaces.service
        # Deep response history (service_queue.SERVICE_QOS): no answer is ever dropped.
        self._svc = {
            'freedrive': self._client(SetBool, interfaces.SET_FREEDRIVE),
            'record_start': self._client(Trigger, interfaces.RECORD_START),
            'record_stop': self._client(Trigger, interfaces.RECORD_STOP),
            'compute': self._client(Trigger, interfaces.COMPUTE_REGIONS),
            'reproduce': DirectClient(self, GetPlan, interfaces.REPRODUCE),
            'execute': self._client(Trigger, interfaces.EXECUTE),
            'server_set': self._client(SetParameters, svc(SERVER, 'set_parameters')),
            'server_get': self._client(GetParameters, svc(SERVER, 'get_parameters')),
            'executor_set': self._client(SetParameters, svc(EXECUTOR, 'set_parameters')),
            'executor_get': self._client(GetParameters, svc(EXECUTOR, 'get_parameters')),
        }

        reps = available_representations()
        metrics = core_metrics.available_metrics()
        self.page = UiPage(st.host, st.port, visuals.shapes, reps, metrics,
                           POINTS_OF_INTEREST, (2, int(st.grid_max)))
        self._wire_page()
        self._preview_thread = threading.Thread(target=self._preview_loop, daemon=True,
                                                name='samlfd_ui_preview')
        self._preview_thread.start()
        self.create_timer(1.0 / st.scene_rate, self._draw_arm, callback_group=group)
        self.create_timer(st.status_period, self._look_at_nodes, callback_group=group)
        self.url = self.page.url(st.host)
        self.get_logger().info(f'the GUI is at {self.url} (open it in a browser)')
        self.page.say(f'Page served at {self.url}. Waiting for the nodes.')

    # ------------------------------------------------------------------ plumbing
    def _client(self, srv_type, name: str):
        return self.create_client(srv_type, name, qos_profile=SERVICE_QOS,
                                  callback_group=self._group)

    def _on_parameters_set(self, params) -> None:
        self.settings = read_settings(self, self._settings_class, self._specs)

    def _call(self, key: str, request, timeout: float, what: str, appear: float = 0.0):
        """Call a service and return its answer; UiError in words when it cannot.

        appear [s]: how long the service may take to be offered (a node just started
        shows in the graph before its services are discovered); 0 = it must be now.
        """
        client = self._svc[key]
        until = time.monotonic() + appear
        while not client.service_is_ready():
            if time.monotonic() >= until or self._closing.wait(_POLL_S):
                raise UiError(f'{what}: {client.srv_name} is not offered (is that node '
                              'running?)')
        if isinstance(client, DirectClient):
            answer = client.call(request, timeout, self._closing)
            if answer is None:
                raise UiError(f'{what}: {client.srv_name} did not answer within {timeout:g} s'
                              if not self._closing.is_set() else
                              f'{what}: the GUI is shutting down')
            return answer
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        deadline = time.monotonic() + timeout
        while not done.wait(_POLL_S):
            if self._closing.is_set():
                raise UiError(f'{what}: the GUI is shutting down')
            if time.monotonic() > deadline:
                client.remove_pending_request(future)
                raise UiError(f'{what}: {client.srv_name} did not answer within {timeout:g} s')
        if future.exception() is not None:
            raise UiError(f'{what}: {client.srv_name} failed: {future.exception()!r}')
        return future.result()

    def _run(self, action: str, job: Callable[[], None]) -> bool:
        """Run job on a daemon thread unless the same action is still running."""
        with self._lock:
            if self._busy.get(action):
                self.page.say(f'{action} is still running; wait for it to finish', 'warn')
                return False
            self._busy[action] = True

        def work():
            try:
                job()
            except UiError as exc:
                self.page.say(str(exc), 'error')
                self.get_logger().warning(str(exc))
            except Exception as exc:  # noqa: BLE001 - a bug must not take the page down
                self.page.say(f'{action} failed: internal error {exc!r}', 'error')
                self.get_logger().error(f'{action}:\n{traceback.format_exc()}')
            finally:
                with self._lock:
                    self._busy[action] = False
        threading.Thread(target=work, daemon=True, name=f'samlfd_ui_{action}').start()
        return True

    def busy(self, action: str) -> bool:
        """Return True while an action (e.g. 'execute', 'compute') runs."""
        with self._lock:
            return bool(self._busy.get(action))

    # ------------------------------------------------------------------ the page's controls
    def _wire_page(self) -> None:
        p = self.page

        def quiet(cb):
            def wrapped(_event):
                if self._quiet == 0:
                    cb()
            return wrapped

        p.freedrive.on_update(quiet(lambda: self.set_freedrive(bool(p.freedrive.value))))
        p.record_start.on_click(lambda _: self.record(True))
        p.record_stop.on_click(lambda _: self.record(False))
        p.compute.on_click(lambda _: self.compute_regions())
        p.execute.on_click(lambda _: self.execute())

        for which, handle in p.picks.items():
            async def moved(event, which=which):  # on the event loop: keep the order
                if event.phase == 'update':
                    self.pick(which, np.array(event.target.position, float), source='gizmo')
            handle.on_update(moved)

        async def hand_moved(event):
            if event.phase == 'update':
                self.move_hand(np.array(event.target.position, float))
        p.hand.on_update(hand_moved)

    def _set_quietly(self, handle, value) -> None:
        with self._lock:
            self._quiet += 1
        try:
            handle.value = value
        finally:
            with self._lock:
                self._quiet -= 1

    # ------------------------------------------------------------------ teach
    def set_freedrive(self, on: bool) -> bool:
        """Turn sim_bridge's freedrive on or off (the page's checkbox)."""
        def job():
            try:
                res = self._call('freedrive', SetBool.Request(data=bool(on)),
                                 self.settings.service_timeout, 'freedrive')
                if not res.success:
                    raise UiError(f'sim_bridge refused freedrive {"on" if on else "off"}: '
                                  f'{res.message}')
            except UiError:
                self._set_quietly(self.page.freedrive, not on)
                raise
            with self._lock:
                self._freedrive = bool(on)
                q = self._q
            if on and q is not None:
                pos, quat = fk_pose(self.robot, q)
                self._hand_quat = quat
                self.page.place_hand(pos)
            elif not on:
                self.page.place_hand(None)
            self._activity[BRIDGE] = 'freedrive on' if on else 'servos holding'
            self.page.teach_text.content = ('Freedrive on: drag the hand gizmo at tool0.'
                                            if on else 'Freedrive off: the arm holds still.')
            self.page.say(res.message, 'ok')
        return self._run('freedrive', job)

    def move_hand(self, position: np.ndarray) -> None:
        """Publish where the hand pulls tool0 (the hand gizmo), while freedrive is on."""
        with self._lock:
            on = self._freedrive
        if not on:
            return
        self._hand_pub.publish(cv.arrays_to_pose_stamped(
            position, self._hand_quat, frame_id=self.settings.frame_id))

    def record(self, start: bool) -> bool:
        """Start or stop the demo_recorder (the page's buttons)."""
        def job():
            key = 'record_start' if start else 'record_stop'
            res = self._call(key, Trigger.Request(), self.settings.service_timeout,
                             'start recording' if start else 'stop recording')
            if not res.success:
                raise UiError(f'demo_recorder: {res.message}')
            self.page.record_start.disabled = start
            self.page.record_stop.disabled = not start
            self._activity[RECORDER] = (f'recording since {time.strftime("%H:%M:%S")}'
                                        if start else f'idle; {res.message}')
            self.page.teach_text.content = res.message
            self.page.say(res.message, 'ok')
        return self._run('record', job)

    # ------------------------------------------------------------------ regions
    def settings_from_page(self) -> Dict[str, object]:
        """Return the server parameters the page's Regions controls say."""
        p = self.page
        reps = [name for name, box in p.use.items() if box.value]
        return {'metric': str(p.metric.value), 'representations': reps,
                'points_per_dim': int(p.grid.value),
                'point_of_interest': str(p.point_of_interest.value),
                'robust_threshold': float(p.robust.value)}

    def compute_regions(self) -> bool:
        """Set the server's parameters from the page, then compute regions (progress shown)."""
        def job():
            values = self.settings_from_page()
            if not values['representations']:
                raise UiError('choose at least one representation to compare')
            self._set_server_params(values)
            self._mode = str(values['point_of_interest'])
            n_points = int(values['points_per_dim']) ** 3
            self._compute_started = time.monotonic()
            self._activity[SERVER] = f'computing regions over {n_points} grid points'
            self.page.progress.value = 0.0
            self.page.progress.visible = True
            self.page.regions_text.content = (
                f'Computing {values["metric"]} regions over {n_points} grid points ...')
            try:
                ok, text = self._compute(n_points)
                # The page has the latched demonstration; the server gets it on its own
                # subscription, maybe a moment later: ask again while it has none yet.
                deadline = time.monotonic() + self.settings.service_timeout
                while not ok and 'no demonstration yet' in text and \
                        self._demo is not None and time.monotonic() < deadline and \
                        not self._closing.wait(_POLL_S):
                    ok, text = self._compute(n_points)
            finally:
                self.page.progress.visible = False
                self._compute_started = None
            if not ok:
                self._activity[SERVER] = 'compute failed'
                raise UiError(f'samlfd_server could not compute regions: {text}')
            summary = RegionsSummary.from_json(text)
            self._last_compute = (int(summary.grid_points), float(summary.wall_time_s))
            shares = ', '.join(f'{display_name(k)} {100 * v:.0f} %'
                               for k, v in summary.untied_shares.items() if v > 0)
            self.page.regions_text.content = (
                f'{summary.metric} regions over {summary.grid_points} grid points in '
                f'{summary.wall_time_s:.1f} s: {shares}; inconclusive (10 % rule) '
                f'{100 * summary.inconclusive_share:.0f} %')
            self._activity[SERVER] = f'regions: {summary.grid_points} points ({summary.metric})'
            self.page.say('regions computed; drag the gizmo to pick a point', 'ok')
        return self._run('compute', job)

    def _set_server_params(self, values: Dict[str, object]) -> None:
        request = SetParameters.Request(parameters=[_pose_param(k, v)
                                                    for k, v in values.items()])
        res = self._call('server_set', request, self.settings.service_timeout,
                         'setting the regions parameters')
        refused = [f'{k}: {r.reason}' for k, r in zip(values, res.results) if not r.successful]
        if refused:
            raise UiError('samlfd_server refused ' + '; '.join(refused))

    def _compute(self, n_points: int) -> Tuple[bool, str]:
        """Call ~/compute_regions, updating the progress bar (an estimate) while it runs."""
        client = self._svc['compute']
        if not client.service_is_ready():
            raise UiError(f'compute regions: {client.srv_name} is not offered '
                          '(is samlfd_server running?)')
        future = client.call_async(Trigger.Request())
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        started = time.monotonic()
        expected = None
        if self._last_compute and self._last_compute[0] > 0:
            expected = self._last_compute[1] * n_points / self._last_compute[0]
        while not done.wait(0.25):
            elapsed = time.monotonic() - started
            if self._closing.is_set():
                raise UiError('compute regions: the GUI is shutting down')
            if elapsed > self.settings.compute_timeout:
                client.remove_pending_request(future)
                raise UiError(f'compute regions: no answer within '
                              f'{self.settings.compute_timeout:g} s')
            if expected:
                self.page.progress.value = float(min(95.0, 100.0 * elapsed / expected))
                self.page.regions_text.content = (
                    f'Computing regions over {n_points} grid points: {elapsed:.0f} s of about '
                    f'{expected:.0f} s (estimated from the last compute)')
            else:
                self.page.progress.value = float(min(95.0, 100.0 * (1 - np.exp(-elapsed / 20))))
                self.page.regions_text.content = (f'Computing regions over {n_points} grid '
                                                  f'points: {elapsed:.0f} s so far')
        if future.exception() is not None:
            raise UiError(f'compute regions failed: {future.exception()!r}')
        res = future.result()
        self.page.progress.value = 100.0
        return bool(res.success), str(res.message)

    def _read_server_settings(self) -> None:
        """Show the server's current regions parameters in the page's controls."""
        names = ['metric', 'representations', 'points_per_dim', 'point_of_interest',
                 'robust_threshold']
        res = self._call('server_get', GetParameters.Request(names=names),
                         self.settings.service_timeout, 'reading the server parameters',
                         appear=self.settings.service_timeout)
        values = dict(zip(names, (_param_value(v) for v in res.values)))
        p = self.page
        if values.get('metric') in p.metric.options:
            self._set_quietly(p.metric, values['metric'])
        for name, box in p.use.items():
            self._set_quietly(box, name in (values.get('representations') or []))
        if values.get('points_per_dim') is not None:
            self._set_quietly(p.grid, int(min(max(values['points_per_dim'], p.grid.min),
                                              p.grid.max)))
        if values.get('point_of_interest') in POINTS_OF_INTEREST:
            self._set_quietly(p.point_of_interest, values['point_of_interest'])
            self._mode = values['point_of_interest']
        if values.get('robust_threshold') is not None:
            self._set_quietly(p.robust, float(values['robust_threshold']))
        self._show_picks()

    def _take_over_execution(self) -> None:
        """Turn the executor's auto_execute off, so previews never move the arm."""
        res = self._call('executor_get', GetParameters.Request(names=['auto_execute']),
                         self.settings.service_timeout, 'reading the executor parameters',
                         appear=self.settings.service_timeout)
        if not res.values or _param_value(res.values[0]) is not True:
            self._activity[EXECUTOR] = 'idle (runs a reproduction on Execute)'
            return
        res = self._call('executor_set', SetParameters.Request(
            parameters=[_pose_param('auto_execute', False)]), self.settings.service_timeout,
            'turning auto_execute off')
        if not res.results or not res.results[0].successful:
            raise UiError('the executor refused auto_execute:=false: previews would move the '
                          f'arm ({res.results[0].reason if res.results else "no answer"})')
        self._activity[EXECUTOR] = 'idle (auto_execute turned off: runs on Execute)'
        self.page.say('executor: auto_execute turned off, so previews do not move the arm; '
                      'Execute runs the picked reproduction')

    # ------------------------------------------------------------------ picking
    def _show_picks(self) -> None:
        mode = self._mode
        visible = {'start': mode in ('start', 'both'), 'end': mode in ('end', 'both')}
        for which in PICKS:
            point = self._pick[which]
            if point is not None:
                self.page.place_pick(which, point, visible[which])

    def inside_grid(self, point: np.ndarray) -> bool:
        """Return True when point (3,) lies in the box of the regions grid."""
        box = self._grid_box
        if box is None:
            return False
        lo, hi = box
        return bool(np.all(point >= lo - GRID_TOLERANCE) and np.all(point <= hi + GRID_TOLERANCE))

    def pick(self, which: str, point, source: str = 'page') -> bool:
        """Take a picked start (or end) point (3,) [m]: check it, then ask for a preview.

        Returns True when a preview was asked for; False (and the page says why) when the
        point is not finite, there are no regions yet, or it lies outside the grid.
        """
        point = np.asarray(point, dtype=float).reshape(-1)
        if which not in PICKS:
            raise ValueError(f'which must be one of {PICKS}, got {which!r}')
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            self.page.say(f'the picked point {point.tolist()} is not three finite numbers',
                          'error')
            return False
        with self._lock:
            self._pick[which] = point
            box = self._grid_box
        self.page.pick_text.content = f'{which} point {format_point(point)} (from the {source})'
        if box is None:
            self.page.say('no regions yet: compute regions first, then pick a point', 'warn')
            return False
        checked = 'end' if self._mode == 'end' else 'start'
        if which == checked and not self.inside_grid(point):
            lo, hi = box
            self.page.execute.disabled = True  # before the words: who reads them sees it
            self.page.say(f'the {which} point {format_point(point)} is outside the regions grid '
                          f'{format_point(lo)} .. {format_point(hi)}: pick one inside it', 'error')
            return False
        start = self._pick['start'] if self._pick['start'] is not None else point
        goal = self._pick['end'] if self._pick['end'] is not None else point
        with self._lock:
            self._move_seq += 1
            self._wanted = (self._move_seq, start.copy(), goal.copy())
            self._lock.notify_all()
        return True

    def _preview_loop(self) -> None:
        """Send the newest wanted preview, one request in flight, preview_interval apart."""
        while not self._closing.is_set():
            with self._lock:
                while not self._closing.is_set() and (
                        self._wanted is None or self._wanted[0] == self._sent_seq):
                    self._lock.wait(0.5)
                if self._closing.is_set():
                    return
                wait = self._last_sent + self.settings.preview_interval - time.monotonic()
                if wait > 0:  # debounce: moves meanwhile replace the wanted point
                    self._lock.wait(wait)
                    continue
                seq, start, goal = self._wanted
                self._sent_seq = seq
                self._last_sent = time.monotonic()
            try:
                self._request_preview(seq, start, goal)
            except UiError as exc:
                self.page.say(str(exc), 'error')
            except Exception as exc:  # noqa: BLE001 - the loop must go on
                self.page.say(f'preview failed: internal error {exc!r}', 'error')
                self.get_logger().error(f'preview:\n{traceback.format_exc()}')

    def _request_preview(self, seq: int, start: np.ndarray, goal: np.ndarray) -> None:
        request = GetPlan.Request()
        request.start = cv.arrays_to_pose_stamped(start, None, frame_id=self.settings.frame_id)
        request.goal = cv.arrays_to_pose_stamped(goal, None, frame_id=self.settings.frame_id)
        t_sent = time.monotonic()
        self.preview_requests += 1
        res = self._call('reproduce', request, self.settings.service_timeout, 'preview')
        positions = cv.path_to_arrays(res.plan).positions if res.plan.poses else None
        with self._lock:
            self._preview = {'seq': seq, 'start': start, 'goal': goal, 'positions': positions,
                             'info': None, 't_sent': t_sent}
            newest = self._wanted is not None and self._wanted[0] == seq
        if positions is not None:
            self._show(positions, PREVIEW_COLOUR)
            self.page.preview_text.content = f'Preview from {format_point(positions[0])}: ...'
            self.page.execute.disabled = not newest
        else:
            self.page.execute.disabled = True
            self.page.preview_text.content = 'No reproduction from there (waiting for the reason)'
        self._match_infos()

    def _show(self, positions: np.ndarray, colour: str) -> None:
        self._shown = positions
        self.page.show_reproduction(positions, colour)

    def _match_infos(self) -> None:
        """Give the last preview its report: the first after it was sent that matches it."""
        with self._lock:
            preview = self._preview
            if preview is None or preview['info'] is not None:
                return
            found = None
            for t_arrival, info in self._infos:
                if t_arrival < preview['t_sent']:
                    continue
                if preview['positions'] is None:
                    if not info.ok:
                        found = info
                        break
                elif info.ok and self._report_matches(info, preview):
                    found = info
                    break
            if found is None:
                return
            preview['info'] = found
        if preview['positions'] is None:
            # the message first, the preview line last: a reader of the line sees both
            self.page.say(f'samlfd_server refused the reproduction: {found.message}', 'error')
            self.page.preview_text.content = f'No reproduction: {found.message}'
            return
        self._show(preview['positions'], colour_of(found.representation,
                                                   self.page.representations))
        self.page.say(f'preview: {display_name(found.representation)}, similarity '
                      f'{found.similarity:.3f}; Execute runs it', 'ok')
        self.page.preview_text.content = (f'Preview from {format_point(preview["positions"][0])}: '
                                          + info_text(found))

    def _report_matches(self, info: ReproductionInfo, preview: dict) -> bool:
        key = preview['goal'] if self._mode == 'end' else preview['start']
        got = info.final if self._mode == 'end' else info.initial
        return got is not None and got.shape == (3,) and bool(
            np.all(np.abs(got - key) < MATCH_TOLERANCE))

    # ------------------------------------------------------------------ execute
    def execute(self) -> bool:
        """Execute the previewed reproduction (the page's Execute button)."""
        def job():
            with self._lock:
                preview = self._preview
            if preview is None or preview['positions'] is None:
                raise UiError('nothing to execute: pick a point inside the regions first')
            self._make_last(preview)
            n_before = len(self._results)
            self._activity[EXECUTOR] = 'executing'
            self.page.execution_text.content = 'Executing ...'
            try:
                res = self._call('execute', Trigger.Request(), self.settings.execute_timeout,
                                 'execute')
            finally:
                self._activity[EXECUTOR] = 'idle'
            with self._lock:
                self._lock.wait_for(lambda: len(self._results) > n_before, 2.0)
                result = self._results[n_before] if len(self._results) > n_before else None
            if not res.success:
                self.page.execution_text.content = f'Execution failed: {res.message}'
                raise UiError(f'the execution failed: {res.message}')
            text = res.message
            if result is not None and np.isfinite(result.rms_error_m):
                text = (f'done in {result.duration_s:.1f} s, tool0 RMS error '
                        f'{1000 * result.rms_error_m:.1f} mm, max '
                        f'{1000 * result.max_error_m:.1f} mm')
            self._activity[EXECUTOR] = f'idle; last: success, {text}'
            self.page.execution_text.content = f'Executed: {text}'
            self.page.say(f'executed: {text}', 'ok')
        return self._run('execute', job)

    def _make_last(self, preview: dict) -> None:
        """Make the preview the last /samlfd/reproduction (what ~/execute runs)."""
        def is_last() -> bool:
            last = self._latest_repro
            return last is not None and last.shape == preview['positions'].shape and bool(
                np.all(np.abs(last - preview['positions']) < MATCH_TOLERANCE))

        with self._lock:
            if self._lock.wait_for(is_last, 0.5):
                return
        request = GetPlan.Request()
        request.start = cv.arrays_to_pose_stamped(preview['start'], None,
                                                  frame_id=self.settings.frame_id)
        request.goal = cv.arrays_to_pose_stamped(preview['goal'], None,
                                                 frame_id=self.settings.frame_id)
        res = self._call('reproduce', request, self.settings.service_timeout, 'execute')
        if not res.plan.poses:
            raise UiError('samlfd_server no longer gives a reproduction from the picked '
                          'point (were the regions recomputed?): pick it again')
        preview['positions'] = cv.path_to_arrays(res.plan).positions
        with self._lock:
            if not self._lock.wait_for(is_last, self.settings.service_timeout):
                raise UiError('the reproduction did not come back on '
                              f'{self.settings.reproduction_topic}; not executing')

    # ------------------------------------------------------------------ topics
    def _on_joints(self, msg: JointState) -> None:
        try:
            q, _, _ = cv.joint_state_to_arrays(msg, self.robot.joint_names)
        except ValueError as exc:
            self.get_logger().warning(f'joint state ignored: {exc}', throttle_duration_sec=5.0)
            return
        if np.all(np.isfinite(q)):
            with self._lock:
                self._q, self._q_time = q, time.monotonic()

    def _pull_joints(self) -> None:
        """Take the newest joint state, if a new one came, into _q (at the scene rate)."""
        msg = self._joints.latest
        if msg is not None and msg is not self._joints_msg:
            self._joints_msg = msg
            self._on_joints(msg)

    def _draw_arm(self) -> None:
        self._pull_joints()
        with self._lock:
            q = self._q
        # a standing arm's joint states still jitter: redrawing them would keep every
        # browser rendering at the scene rate for nothing
        if q is None or (self._q_drawn is not None and
                         np.max(np.abs(q - self._q_drawn)) <= REDRAW_STEP):
            return
        self._q_drawn = q
        positions, quats = self._poser.poses(q)
        self.page.set_arm(positions, quats)

    def _on_demo(self, msg: Path) -> None:
        try:
            positions = cv.path_to_arrays(msg).positions
        except ValueError as exc:
            self.page.say(f'the demonstration could not be read: {exc}', 'error')
            return
        if len(positions) < 2:
            return
        with self._lock:
            self._demo = positions
            self._pick = {'start': positions[0].copy(), 'end': positions[-1].copy()}
        self.page.show_demonstration(positions)
        self._show_picks()
        self.page.say(f'demonstration of {len(positions)} samples received')

    def _on_regions(self, msg: MarkerArray) -> None:
        clouds = regions_from_markers(msg)
        order = list(self.page.representations) + [TIED, INCONCLUSIVE, NONE]
        points = [c[0] for c in clouds.values()]
        with self._lock:
            self._regions = clouds
            stacked = np.vstack(points) if points else None
            self._grid_box = ((stacked.min(axis=0), stacked.max(axis=0)) if points else None)
        self.page.show_regions(clouds, order)
        n = sum(len(p) for p in points)
        if self._activity[SERVER].startswith('no regions'):
            self._activity[SERVER] = f'regions: {n} points'
        self._show_picks()

    def _on_reproduction(self, msg: Path) -> None:
        positions = cv.path_to_arrays(msg).positions if msg.poses else None
        with self._lock:
            self._latest_repro = positions
            self._lock.notify_all()
            shown = self._shown
        if positions is None:
            return
        if shown is not None and shown.shape == positions.shape and np.all(
                np.abs(shown - positions) < MATCH_TOLERANCE):
            return
        self._show(positions, PREVIEW_COLOUR)  # someone else's: the report gives its colour

    def _on_info(self, msg: DiagnosticStatus) -> None:
        try:
            info = ReproductionInfo.from_msg(msg)
        except (ValueError, KeyError) as exc:
            self.get_logger().warning(f'unreadable reproduction report: {exc}')
            return
        with self._lock:
            self._infos.append((time.monotonic(), info))
            shown = self._shown
            preview = self._preview
        self._match_infos()
        if preview is not None and preview['info'] is info:
            return
        if info.ok and shown is not None and info.initial is not None and \
                info.initial.shape == (3,) and np.all(np.abs(info.initial - shown[0]) <
                                                      MATCH_TOLERANCE):
            self._show(shown, colour_of(info.representation, self.page.representations))
            if preview is None or preview['positions'] is None or \
                    preview['positions'].shape != shown.shape or \
                    np.any(np.abs(preview['positions'] - shown) > MATCH_TOLERANCE):
                self.page.preview_text.content = ('Latest reproduction (another client): '
                                                  + info_text(info))

    def _on_result(self, msg: DiagnosticStatus) -> None:
        result = ExecutionResult.from_msg(msg)
        with self._lock:
            self._results.append(result)
            self._lock.notify_all()
        if not result.success and not self.busy('execute'):
            self.page.execution_text.content = f'An execution failed: {result.message}'

    def _on_clicked_point(self, msg: PointStamped) -> None:
        frame = msg.header.frame_id
        if frame not in ('', self.settings.frame_id):
            self.page.say(f'the point clicked in RViz is in frame {frame!r}; the GUI takes '
                          f'points in {self.settings.frame_id!r} only (set the RViz fixed frame '
                          f'to {self.settings.frame_id})', 'error')
            return
        point = np.array([msg.point.x, msg.point.y, msg.point.z], dtype=float)
        which = 'end' if self._mode == 'end' else 'start'
        if np.all(np.isfinite(point)):
            self.page.place_pick(which, point)
        self.pick(which, point, source='RViz Publish Point')

    # ------------------------------------------------------------------ status
    def _look_at_nodes(self) -> None:
        try:
            names = set(self.get_node_names())
        except Exception:  # noqa: BLE001 - the context may be shutting down
            return
        rows = []
        for node in interfaces.NODES:
            if not node.in_pipeline:
                continue
            up = node.node_name in names
            was = self._seen_up.get(node.node_name, False)
            self._seen_up[node.node_name] = up
            if up and not was:
                self._came_up(node.node_name)
            rows.append((node.node_name, up, self._doing(node.node_name) if up else
                         'not running'))
        self.page.set_status(rows)

    def _came_up(self, name: str) -> None:
        """Read the server's settings, or take over the executor's runs, once it is up."""
        def once(job):
            def run():
                try:
                    job()
                except UiError:
                    self._seen_up[name] = False  # look again at the next status round
                    raise
            return run

        if name == SERVER:
            self._run('read settings', once(self._read_server_settings))
        elif name == EXECUTOR and self.settings.manual_execute:
            self._run('take over execution', once(self._take_over_execution))

    def _doing(self, name: str) -> str:
        if name == BRIDGE:
            age = time.monotonic() - self._q_time if self._q is not None else None
            stream = ('no joint states yet' if age is None else
                      'joint states streaming' if age < 1.0 else
                      f'no joint state for {age:.0f} s')
            return f'{self._activity[BRIDGE] or "servos holding"}; {stream}'
        if name == SERVER and self._compute_started is not None:
            return (f'{self._activity[SERVER]} for '
                    f'{time.monotonic() - self._compute_started:.0f} s')
        return self._activity.get(name, '')

    # ------------------------------------------------------------------ shutdown
    def destroy_node(self):
        """Stop the preview thread and the web server, then destroy the ROS entities."""
        self._closing.set()
        with self._lock:
            self._lock.notify_all()
        self._preview_thread.join(1.0)
        self._joints.close()
        try:
            self.page.close()
        except Exception as exc:  # noqa: BLE001 - shutting down anyway
            self.get_logger().warning(f'stopping the web server: {exc!r}')
        return super().destroy_node()


def main(args=None) -> int:
    """Console script `samlfd_ui`."""
    try:
        return run_node(SamlfdUi, args, num_threads=4)
    except (SamlfdError, ValueError, OSError, InvalidParameterValueException) as exc:
        print(f'samlfd_ui: {exc}', file=sys.stderr)
        return 1


__all__ = ['SamlfdUi', 'UiError', 'format_point', 'regions_from_markers', 'info_text', 'main',
           'PARAMS']

if __name__ == '__main__':
    sys.exit(main())
