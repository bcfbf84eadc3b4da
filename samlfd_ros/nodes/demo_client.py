# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""The rclpy client the end-to-end demo (samlfd_ros.demo) uses to drive the node processes.

It talks to the nodes only through their public ROS interfaces (DESIGN.md section
4): services, the hand-target topic, and the published results, so the demo is a
faithful user of the system. Waits poll the graph; nothing uses a fixed sleep.
"""
import threading
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
import numpy as np
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from . import conversions as cv
from .common import LATCHED_QOS, RELIABLE_QOS

POLL = 0.02  # [s] how often waits look again


class DemoClient(Node):
    """Service calls, topic taps and the scripted hand for the demo."""

    def __init__(self, **kwargs):
        super().__init__('samlfd_demo', **kwargs)
        self._group = ReentrantCallbackGroup()
        self._lock = threading.Lock()
        self._joint_state: Optional[JointState] = None
        self._tcp: Optional[PoseStamped] = None
        self._tcp_log: Optional[List[Tuple[float, np.ndarray]]] = None
        self._demo: Optional[Path] = None
        self._info: List[DiagnosticStatus] = []
        self._results: List[DiagnosticStatus] = []
        # Joint states and tcp pose reliable, not sensor-data QoS: under rclpy's
        # MultiThreadedExecutor a best-effort subscription busy-loops (see executor.py);
        # sim_bridge publishes them reliable, as ros2_control's broadcaster does.
        self.create_subscription(JointState, '/joint_states', self._on_joints, RELIABLE_QOS,
                                 callback_group=self._group)
        self.create_subscription(PoseStamped, '/tcp_pose', self._on_tcp, RELIABLE_QOS,
                                 callback_group=self._group)
        # the demonstration is latched: a late subscriber still gets it
        self.create_subscription(Path, '/samlfd/demonstration', self._on_demo, LATCHED_QOS,
                                 callback_group=self._group)
        # results must not be dropped: reliable
        self.create_subscription(DiagnosticStatus, '/samlfd/reproduction_info',
                                 lambda m: self._append(self._info, m), RELIABLE_QOS,
                                 callback_group=self._group)
        self.create_subscription(DiagnosticStatus, '/samlfd/execution_result',
                                 lambda m: self._append(self._results, m), RELIABLE_QOS,
                                 callback_group=self._group)
        # the hand target is a command stream: reliable so no waypoint is skipped
        self._hand_pub = self.create_publisher(PoseStamped, '/teach/hand_target', RELIABLE_QOS)
        self._service_clients: Dict[str, object] = {}

    # -- subscriptions -----------------------------------------------------------------
    def _on_joints(self, msg):
        with self._lock:
            self._joint_state = msg

    def _on_tcp(self, msg):
        with self._lock:
            self._tcp = msg
            if self._tcp_log is not None:
                pos, _, _, stamp = cv.pose_stamped_to_arrays(msg)
                self._tcp_log.append((stamp, pos))

    def _on_demo(self, msg):
        with self._lock:
            self._demo = msg

    def _append(self, store, msg):
        with self._lock:
            store.append(msg)

    # -- waiting -----------------------------------------------------------------------
    def _wait(self, predicate: Callable[[], bool], timeout: float, what: str,
              alive: Optional[Callable[[], None]] = None):
        deadline = time.monotonic() + timeout
        while not predicate():
            if alive:
                alive()
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:.0f} s waiting for {what}')
            time.sleep(POLL)

    def _client(self, srv_type, name):
        if name not in self._service_clients:
            self._service_clients[name] = self.create_client(
                srv_type, name, callback_group=self._group)
        return self._service_clients[name]

    def wait_for_services(self, names: Sequence[str], timeout: float,
                          alive: Optional[Callable[[], None]] = None):
        """Block until every named service is offered (checking the processes live)."""
        types = {'set_freedrive': SetBool, 'reproduce': GetPlan}
        clients = [self._client(types.get(n.rsplit('/', 1)[-1], Trigger), n) for n in names]
        for name, c in zip(names, clients):
            self._wait(c.service_is_ready, timeout, f'service {name}', alive)

    def wait_for_joint_states(self, timeout: float):
        """Block until /joint_states and /tcp_pose have both arrived."""
        self._wait(lambda: self._joint_state is not None and self._tcp is not None, timeout,
                   '/joint_states and /tcp_pose')

    def wait_for_demonstration(self, timeout: float) -> Path:
        """Return the demonstration Path (latched on /samlfd/demonstration)."""
        self._wait(lambda: self._demo is not None, timeout, '/samlfd/demonstration')
        return self._demo

    # -- calls ---------------------------------------------------------------------------
    def _call(self, srv_type, name, request, timeout):
        client = self._client(srv_type, name)
        self._wait(client.service_is_ready, timeout, f'service {name}')
        future = client.call_async(request)
        self._wait(future.done, timeout, f'the answer of {name}')
        if future.exception() is not None:
            raise RuntimeError(f'{name} raised {future.exception()!r}')
        return future.result()

    def call_trigger(self, name: str, timeout: float) -> Tuple[bool, str]:
        """Call a std_srvs/Trigger service; (success, message)."""
        res = self._call(Trigger, name, Trigger.Request(), timeout)
        return bool(res.success), str(res.message)

    def call_set_bool(self, name: str, value: bool, timeout: float) -> Tuple[bool, str]:
        """Call a std_srvs/SetBool service; (success, message)."""
        res = self._call(SetBool, name, SetBool.Request(data=bool(value)), timeout)
        return bool(res.success), str(res.message)

    def reproduce(self, point, timeout: float) -> Tuple[np.ndarray, Dict[str, str]]:
        """Ask ~/reproduce from a new initial point (3,); (positions (T, 3), info values)."""
        n_before = len(self._info)
        req = GetPlan.Request()
        req.start = cv.arrays_to_pose_stamped(np.asarray(point, float), None)
        req.goal = cv.arrays_to_pose_stamped(np.zeros(3), None)
        res = self._call(GetPlan, '/samlfd_server/reproduce', req, timeout)
        self._wait(lambda: len(self._info) > n_before, 5.0, '/samlfd/reproduction_info')
        info = cv.diagnostic_to_dict(self._info[-1])
        values = dict(info.get('values', {}))
        values['message'] = info.get('message', '')
        values['level'] = info.get('level_name', '')
        if not res.plan.poses:
            return np.zeros((0, 3)), values
        return cv.path_to_arrays(res.plan).positions, values

    def n_execution_results(self) -> int:
        """How many /samlfd/execution_result messages have arrived so far."""
        with self._lock:
            return len(self._results)

    def wait_for_execution_result(self, n_before: int, timeout: float) -> Dict[str, str]:
        """Wait for an execution result newer than ``n_before``; its values and message."""
        self._wait(lambda: len(self._results) > n_before, timeout, '/samlfd/execution_result')
        d = cv.diagnostic_to_dict(self._results[-1])
        values = dict(d.get('values', {}))
        values['result_message'] = d.get('message', '')
        return values

    # -- state ---------------------------------------------------------------------------
    def tcp_pose(self) -> Tuple[np.ndarray, np.ndarray]:
        """Return the latest tool0 pose: position (3,) [m], quaternion (4,) x, y, z, w."""
        with self._lock:
            pos, quat, _, _ = cv.pose_stamped_to_arrays(self._tcp)
        return pos, quat

    def joint_positions(self) -> Tuple[List[str], np.ndarray]:
        """Return the latest joint names and positions [rad]."""
        with self._lock:
            msg = self._joint_state
        return list(msg.name), np.asarray(msg.position, float)

    def start_tcp_log(self):
        """Start recording /tcp_pose samples."""
        with self._lock:
            self._tcp_log = []

    def stop_tcp_log(self) -> np.ndarray:
        """Stop recording; the samples as (N, 4): stamp [s], x, y, z [m]."""
        with self._lock:
            log, self._tcp_log = self._tcp_log or [], None
        if not log:
            return np.zeros((0, 4))
        return np.array([[t, *p] for t, p in log])

    # -- the scripted hand -----------------------------------------------------------------
    def drive_hand(self, path: np.ndarray, quat: np.ndarray, speed: float,
                   rate_factor: float, settle: float = 0.6):
        """Move /teach/hand_target along ``path`` (N, 3) at ``speed`` [m/s] (sim time).

        Publishes at 100 Hz of wall time; then holds the last target while the arm
        settles (``settle`` seconds of sim time).
        """
        seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
        t_path = np.concatenate([[0.0], np.cumsum(seg)]) / speed        # [s] sim time
        t0 = time.monotonic()
        total = t_path[-1] + settle
        while True:
            t_sim = (time.monotonic() - t0) * rate_factor
            pos = np.array([np.interp(t_sim, t_path, path[:, d]) for d in range(3)])
            self._hand_pub.publish(cv.arrays_to_pose_stamped(pos, quat))
            if t_sim >= total:
                break
            time.sleep(0.01)
