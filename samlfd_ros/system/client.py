# Copyright 2026 The samlfd_ros Authors
# SPDX-License-Identifier: BSD-3-Clause
"""One typed client of the running system: the calls every user of the nodes makes.

It talks to the nodes only through their ROS interfaces (docs/ARCHITECTURE.md section 2,
names from :mod:`samlfd_ros.nodes.interfaces`), so the demo, the benchmarks, the
multi-process tests and the GUI are faithful users of the system. Its node lives in the
namespace it is given (the system's: ``namespace='/robot1'`` talks to nodes started
under /robot1), and every topic and service name resolves relative to it. It owns an rclpy
Context on the run's DDS domain (nothing is changed in this process's environment)
and spins its node in a background thread.

Waiting: every subscription callback and every finished call notifies one
condition; a wait sleeps on it until its predicate holds (or the deadline passes),
looking at the node processes (``alive``) at least every 0.1 s. Nothing waits a fixed
time. A service's availability is a graph event rclpy does not signal, so service
waits look again every 0.1 s.

Spinning: by default a background thread spins the node (a MultiThreadedExecutor),
so callers block only on their own waits. ``spin_in_caller=True`` (a latency
benchmark) has no thread: each wait spins a SingleThreadedExecutor itself, so an
answer is taken the moment it arrives, with no hand-over between threads.

The two 250 Hz streams (/joint_states, /tcp_pose) never go through an executor (most of
a core). Their intake threads (:class:`samlfd_ros.nodes.intake.TopicIntake`) take every
message only while someone needs them: a tool-pose log, or a wait whose predicate reads
a stream (it is woken by each sample); otherwise they are paused, and :meth:`tcp_pose`
and :meth:`joint_positions` take the newest sample when they are called. So the streams
cost an idle client (the demo waiting for its regions) only DDS's reception, and the
cores stay with the nodes.
"""
from dataclasses import dataclass
import threading
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
import numpy as np
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from samlfd_ros.core.reports import ExecutionResult, RegionsSummary, ReproductionInfo
from samlfd_ros.nodes import conversions as cv
from samlfd_ros.nodes import interfaces as names
from samlfd_ros.nodes.intake import TopicIntake
from samlfd_ros.nodes.common import BackgroundSpinner
from samlfd_ros.nodes.qos import COMMAND_QOS, EVENT_QOS, STATE_QOS, STREAM_QOS, with_depth
from samlfd_ros.nodes.service_queue import SERVICE_QOS

#: [s] of sim time: drive_hand stamps its targets this far ahead of the arm's clock, time
#: enough to deliver them on a loaded machine before they are due
HAND_LEAD_S = 0.3
_CLOCK_STALL_S = 5.0  # [s] of wall time: a simulation clock standing this long is dead
_LOOK_AGAIN_S = 0.1  # [s] longest sleep of a wait before it checks the processes again
_SERVICE_TYPES = {names.SET_FREEDRIVE: SetBool, names.REPRODUCE: GetPlan}


class SystemCallError(RuntimeError):
    """A call the system refused or did not answer; the message says which and why."""


@dataclass(frozen=True)
class Reproduction:
    """The answer of ~/reproduce: the plan (T, 3) [m] (empty when refused) and its report.

    stamp_ns: the plan's header stamp [ns], which its copy on /samlfd/reproduction carries
    too (the executor's state names the path it holds by it). joints: a joint-space
    skill's plan (K, n) [rad] in joint_names' order (its JointTrajectory on
    /samlfd/joint_reproduction, the same stamp), None for a tool path.
    """

    positions: np.ndarray
    quaternions: Optional[np.ndarray]
    info: ReproductionInfo
    stamp_ns: int = 0
    joints: Optional[np.ndarray] = None
    joint_names: Tuple[str, ...] = ()


class SystemClient:
    """Service calls, topic taps and the scripted hand, over one private rclpy Context."""

    def __init__(self, domain_id: int, name: str = 'samlfd_client',
                 alive: Optional[Callable[[], None]] = None, spin_in_caller: bool = False,
                 namespace: str = ''):
        self.alive = alive or (lambda: None)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=int(domain_id))
        self.node = Node(name, namespace=namespace, context=self.context)
        self._cond = threading.Condition()
        self._tcp_log: Optional[List[Tuple[float, np.ndarray]]] = None
        self._stream_users = 0               # tcp logs and stream waits (under _cond)
        self._local = threading.local()      # .read_streams: a predicate read a stream
        self._demo: Optional[Path] = None
        self._infos: List[DiagnosticStatus] = []
        self._results: List[DiagnosticStatus] = []
        self._executor_states: List[DiagnosticStatus] = []
        self._plans: List[Path] = []                  # on /samlfd/reproduction
        self._joint_plans: List[JointTrajectory] = []  # on /samlfd/joint_reproduction
        group = ReentrantCallbackGroup()
        # the two 250 Hz streams (module docstring): intake threads that take every sample
        # only while a log or a wait needs it, the newest one on demand otherwise
        self._joints = TopicIntake(self.node, JointState, names.JOINT_STATES, STREAM_QOS,
                                   on_message=self._on_stream, paused=True)
        self._tcp = TopicIntake(self.node, PoseStamped, names.TCP_POSE, STREAM_QOS,
                                on_message=self._on_tcp, paused=True)
        self._intakes = [self._joints, self._tcp]
        self.node.create_subscription(Path, names.DEMONSTRATION, self._on_demo, STATE_QOS,
                                      callback_group=group)
        self.node.create_subscription(DiagnosticStatus, names.REPRODUCTION_INFO,
                                      lambda m: self._append(self._infos, m), EVENT_QOS,
                                      callback_group=group)
        self.node.create_subscription(DiagnosticStatus, names.EXECUTION_RESULT,
                                      lambda m: self._append(self._results, m), EVENT_QOS,
                                      callback_group=group)
        # latched, and deep: every state change is kept (a wait looks for its plan's)
        self.node.create_subscription(DiagnosticStatus, names.EXECUTOR_STATE,
                                      lambda m: self._append(self._executor_states, m),
                                      with_depth(STATE_QOS, 100), callback_group=group)
        # the plans, latched: a joint-space skill's comes as both, with one stamp
        self.node.create_subscription(Path, names.REPRODUCTION,
                                      lambda m: self._append(self._plans, m), STATE_QOS,
                                      callback_group=group)
        self.node.create_subscription(JointTrajectory, names.JOINT_REPRODUCTION,
                                      lambda m: self._append(self._joint_plans, m),
                                      STATE_QOS, callback_group=group)
        self._hand_pub = self.node.create_publisher(PoseStamped, names.HAND_TARGET, COMMAND_QOS)
        self._trajectory_pub = self.node.create_publisher(JointTrajectory, names.TRAJECTORY,
                                                          COMMAND_QOS)
        self._clients: Dict[str, object] = {}
        self._service_types = dict(_SERVICE_TYPES)
        self._group = group
        if spin_in_caller:
            self._executor = SingleThreadedExecutor(context=self.context)
            self._executor.add_node(self.node)
            self._spinner = None
        else:
            executor = MultiThreadedExecutor(num_threads=4, context=self.context)
            executor.add_node(self.node)
            self._spinner = BackgroundSpinner(executor, name=f'{name}_spin')

    def close(self) -> None:
        """Stop spinning, destroy the node, shut the context down."""
        for intake in self._intakes:
            intake.close()
        if self._spinner is not None:
            self._spinner.close()
        else:
            self._executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()

    def __enter__(self) -> 'SystemClient':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- callbacks -------------------------------------------------------------------------
    def _notify(self, update: Callable[[], None]) -> None:
        with self._cond:
            update()
            self._cond.notify_all()

    def _on_stream(self, msg):
        self._notify(lambda: None)  # a stream wait looks again

    def _on_tcp(self, msg):
        def update():
            if self._tcp_log is not None:
                pos, _, _, stamp = cv.pose_stamped_to_arrays(msg)
                self._tcp_log.append((stamp, pos))
        self._notify(update)

    def _use_streams(self, use: bool) -> None:
        """Count a user of every stream sample in or out; the intakes run while any is."""
        with self._cond:
            self._stream_users += 1 if use else -1
            first, last = use and self._stream_users == 1, not use and self._stream_users == 0
        for intake in self._intakes:
            if first:
                intake.resume()
            elif last:
                intake.pause()

    def _reads_stream(self) -> None:
        self._local.read_streams = True

    def _on_demo(self, msg):
        self._notify(lambda: setattr(self, '_demo', msg))

    def _append(self, store, msg):
        self._notify(lambda: store.append(msg))

    # -- waiting ---------------------------------------------------------------------------
    def wait(self, predicate: Callable[[], bool], timeout: float, what: str) -> None:
        """Block until predicate() holds (evaluated under the lock); TimeoutError naming it.

        A predicate that reads a stream (tcp_pose, joint_positions) is woken by every
        sample while it waits.
        """
        self._local.read_streams = False
        with self._cond:
            if predicate():
                return
        if not self._local.read_streams:
            return self._wait(predicate, timeout, what)
        self._use_streams(True)
        try:
            self._wait(predicate, timeout, what)
        finally:
            self._use_streams(False)

    def _wait(self, predicate: Callable[[], bool], timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        if self._spinner is None:  # spin here until the predicate holds
            while True:
                with self._cond:
                    if predicate():
                        return
                self.alive()
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f'timed out after {timeout:g} s waiting for {what}')
                self._executor.spin_once(timeout_sec=min(left, _LOOK_AGAIN_S))
        with self._cond:
            while not predicate():
                self.alive()
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f'timed out after {timeout:g} s waiting for {what}')
                self._cond.wait(min(left, _LOOK_AGAIN_S))

    def _full(self, topic: str) -> str:
        """Return the full name a topic has for this client's node (its namespace)."""
        return self.node.resolve_topic_name(topic)

    def register_service_type(self, name: str, srv_type) -> None:
        """Say which type a service other than the package's own has (e.g. get_parameters)."""
        self._service_types[name] = srv_type

    def reproduction_infos(self) -> List[ReproductionInfo]:
        """Return every reproduction report received so far, decoded."""
        with self._cond:
            msgs = list(self._infos)
        return [ReproductionInfo.from_msg(m) for m in msgs]

    def _client(self, name: str):
        if name not in self._clients:
            srv_type = self._service_types.get(name, Trigger)
            # deep response history: answers to many requests in flight are all kept
            self._clients[name] = self.node.create_client(srv_type, name,
                                                          qos_profile=SERVICE_QOS,
                                                          callback_group=self._group)
        return self._clients[name]

    def wait_for_services(self, service_names: Sequence[str], timeout: float) -> None:
        """Block until every named service is offered."""
        deadline = time.monotonic() + timeout
        for name in service_names:
            client = self._client(name)
            self.wait(client.service_is_ready, max(0.0, deadline - time.monotonic()),
                      f'service {client.srv_name}')

    def wait_for_joint_states(self, timeout: float) -> None:
        """Block until /joint_states and /tcp_pose have both arrived."""
        def both():
            self._reads_stream()
            return self._joints.newest() is not None and self._tcp.newest() is not None
        self.wait(both, timeout,
                  f'{self._full(names.JOINT_STATES)} and {self._full(names.TCP_POSE)}')

    def wait_for_hand_subscriber(self, timeout: float) -> None:
        """Block until something subscribes to the hand target (sim_bridge)."""
        self.wait(lambda: self._hand_pub.get_subscription_count() > 0, timeout,
                  f'a subscriber of {self._full(names.HAND_TARGET)}')

    def demonstration(self, timeout: float) -> cv.PathArrays:
        """Wait for the latched demonstration and return it as arrays."""
        self.wait(lambda: self._demo is not None, timeout,
                  self._full(names.DEMONSTRATION))
        return cv.path_to_arrays(self._demo)

    # -- calls -----------------------------------------------------------------------------
    def call(self, name: str, request, timeout: float):
        """Call a service and return its response (waiting for the service first)."""
        client = self._client(name)
        deadline = time.monotonic() + timeout
        self.wait(client.service_is_ready, timeout, f'service {client.srv_name}')
        future = client.call_async(request)
        future.add_done_callback(lambda _: self._notify(lambda: None))
        self.wait(future.done, max(0.0, deadline - time.monotonic()),
                  f'the answer of {client.srv_name}')
        if future.exception() is not None:
            raise SystemCallError(f'{client.srv_name} raised {future.exception()!r}')
        return future.result()

    def call_read(self, name: str, request, timeout: float, attempt: float = 5.0):
        """Call a service that only reads (get_parameters, ...); send again if need be.

        The first answer of a service just discovered can be lost: the client sees the
        service ready once its request reaches the server, while the answer's way back
        may still be being matched. A read is safe to send again, so it is, each time
        ``attempt`` [s] passes without an answer, until ``timeout`` [s].
        """
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            try:
                return self.call(name, request, max(0.0, min(attempt, left)))
            except TimeoutError:
                if left <= attempt:
                    raise

    def trigger(self, name: str, timeout: float) -> Tuple[bool, str]:
        """Call a std_srvs/Trigger service; return (success, message)."""
        res = self.call(name, Trigger.Request(), timeout)
        return bool(res.success), str(res.message)

    def set_freedrive(self, on: bool, timeout: float) -> Tuple[bool, str]:
        """Turn sim_bridge's freedrive on or off; return (success, message)."""
        res = self.call(names.SET_FREEDRIVE, SetBool.Request(data=bool(on)), timeout)
        return bool(res.success), str(res.message)

    def teach(self, path: np.ndarray, quat: np.ndarray, speed: float, timeout: float,
              settle: float = 0.6) -> str:
        """Record one demonstration: the hand guides tool0 along ``path`` in freedrive.

        Freedrive on, ~/start, drive_hand(path (N, 3) [m], quat, speed [m/s], settle
        [s]), ~/stop, freedrive off. Returns the recorder's stop message (it names the
        bag); raises SystemCallError with the node's reason when a step is refused.
        """
        def step(ok_message: Tuple[bool, str], what: str) -> str:
            ok, message = ok_message
            if not ok:
                raise SystemCallError(f'{what} refused: {message}')
            return message
        step(self.set_freedrive(True, timeout), 'freedrive on')
        step(self.trigger(names.RECORD_START, timeout), 'recording start')
        self.drive_hand(path, quat, speed, settle=settle)
        stopped = step(self.trigger(names.RECORD_STOP, timeout), 'recording stop')
        step(self.set_freedrive(False, timeout), 'freedrive off')
        return stopped

    def compute_regions_when_ready(self, timeout: float, space: Optional[str] = None
                                   ) -> RegionsSummary:
        """Compute regions, asking again while the server has no demonstration yet.

        That this client has the latched demonstration does not mean the server has it
        (each subscription is matched on its own). space ('task' or 'joint'): ask again
        while the server's demonstration is of the other space; a joint skill's
        recording is two demonstrations on two topics, which keep no order between
        them, so for a moment the server may hold its tool path. Raises SystemCallError
        with the server's reason on any other failure, or at timeout.
        """
        deadline = time.monotonic() + timeout
        while True:
            ok, message = self.trigger(names.COMPUTE_REGIONS, max(0.1, deadline -
                                                                  time.monotonic()))
            summary = RegionsSummary.from_json(message) if ok else None
            learned = summary and summary.data.get('demonstration', {}).get('space', 'task')
            if summary is not None and space in (None, learned):
                return summary
            if summary is not None and time.monotonic() > deadline:
                raise SystemCallError(f'compute_regions computed a {learned}-space '
                                      f'demonstration for {timeout:g} s; expected {space}')
            if summary is None and ('no demonstration yet' not in message or
                                    time.monotonic() > deadline):
                raise SystemCallError(f'compute_regions failed: {message}')
            # the server will get the latched demonstration shortly: look again soon
            self._pause(_LOOK_AGAIN_S)

    def reproduce(self, start, goal=None, timeout: float = 30.0, start_quat=None,
                  joints: bool = False) -> Reproduction:
        """Ask ~/reproduce from a new start (3,) (and goal); the plan and its report.

        start_quat: the start pose's orientation x, y, z, w (a joint-space skill's start
        configuration is the pose's IK), None leaves it at the message's default. joints:
        a joint-space skill: also wait for its joint plan (the answer's stamp).
        """
        with self._cond:
            n_before = len(self._infos)
        req = GetPlan.Request()
        req.start = cv.arrays_to_pose_stamped(np.asarray(start, float), start_quat)
        req.goal = cv.arrays_to_pose_stamped(np.zeros(3) if goal is None
                                             else np.asarray(goal, float), None)
        res = self.call(names.REPRODUCE, req, timeout)
        self.wait(lambda: len(self._infos) > n_before, timeout,
                  self._full(names.REPRODUCTION_INFO))
        info = ReproductionInfo.from_msg(self._infos[n_before])
        stamp_ns = cv.to_nanoseconds(res.plan.header.stamp)
        if not res.plan.poses:
            return Reproduction(np.zeros((0, 3)), None, info, stamp_ns)
        arrays = cv.path_to_arrays(res.plan)
        if not joints:
            return Reproduction(arrays.positions, arrays.quaternions, info, stamp_ns)
        joint_plan = self._wait_stamped(self._joint_plans, stamp_ns, 0, timeout,
                                        self._full(names.JOINT_REPRODUCTION))
        names_, _, q, _ = cv.joint_trajectory_to_arrays(joint_plan)
        return Reproduction(arrays.positions, arrays.quaternions, info, stamp_ns, q,
                            tuple(names_))

    def reproduce_from_current(self, timeout: float = 30.0) -> Reproduction:
        """Ask ~/reproduce_from_current; the plan (tool path, joints) and its report.

        Raises SystemCallError with the server's reason when it refuses.
        """
        with self._cond:
            n_infos, n_joint_plans = len(self._infos), len(self._joint_plans)
        ok, message = self.trigger(names.REPRODUCE_FROM_CURRENT, timeout)
        if not ok:
            raise SystemCallError(f'reproduce_from_current refused: {message}')
        self.wait(lambda: len(self._infos) > n_infos and
                  len(self._joint_plans) > n_joint_plans, timeout,
                  f'{self._full(names.REPRODUCTION_INFO)} and '
                  f'{self._full(names.JOINT_REPRODUCTION)}')
        with self._cond:
            info = ReproductionInfo.from_msg(self._infos[n_infos])
            joint_plan = self._joint_plans[n_joint_plans]
        stamp_ns = cv.to_nanoseconds(joint_plan.header.stamp)
        plan = self._wait_stamped(self._plans, stamp_ns, 0, timeout,
                                  self._full(names.REPRODUCTION))
        arrays = cv.path_to_arrays(plan)
        names_, _, q, _ = cv.joint_trajectory_to_arrays(joint_plan)
        return Reproduction(arrays.positions, arrays.quaternions, info, stamp_ns, q,
                            tuple(names_))

    def _wait_stamped(self, msgs: list, stamp_ns: int, n_before: int, timeout: float,
                      topic: str):
        """Wait for the message of ``msgs`` (after n_before) stamped stamp_ns; return it."""
        def found():
            return next((m for m in msgs[n_before:]
                         if cv.to_nanoseconds(m.header.stamp) == stamp_ns), None)
        self.wait(lambda: found() is not None, timeout, f'the plan stamped {stamp_ns} ns on '
                  f'{topic}')
        with self._cond:
            return found()

    def move_joints(self, q, joint_names: Sequence[str], duration: float,
                    timeout: float, tolerance: float = 1e-3) -> np.ndarray:
        """Move the arm to q (n,) [rad] through the trajectory controller; the joints reached.

        One rest-to-rest point ``duration`` [s] from now (a zero stamp); waits until every
        joint is within tolerance [rad] of q (by name).
        """
        q = np.asarray(q, dtype=float)
        self._trajectory_pub.publish(cv.arrays_to_joint_trajectory(
            list(joint_names), [float(duration)], q[None, :], np.zeros((1, len(q)))))

        def there():
            names_, q_now = self.joint_positions()
            order = [names_.index(n) for n in joint_names]
            return bool(np.max(np.abs(q_now[order] - q)) <= tolerance)
        self.wait(there, timeout, f'the arm at {np.round(q, 4).tolist()} rad')
        names_, q_now = self.joint_positions()
        return q_now[[names_.index(n) for n in joint_names]]

    def n_execution_results(self) -> int:
        """Return how many execution results have arrived so far."""
        with self._cond:
            return len(self._results)

    def wait_for_execution_result(self, n_before: int, timeout: float) -> ExecutionResult:
        """Wait for the execution result after the first ``n_before``; return it."""
        self.wait(lambda: len(self._results) > n_before, timeout,
                  self._full(names.EXECUTION_RESULT))
        return ExecutionResult.from_msg(self._results[n_before])

    def executor_states(self) -> List[Dict[str, object]]:
        """Return the executor's states received so far (diagnostic_to_dict of each)."""
        with self._cond:
            msgs = list(self._executor_states)
        return [cv.diagnostic_to_dict(m) for m in msgs]

    def wait_for_plan_at_executor(self, stamp_ns: int, timeout: float,
                                  space: Optional[str] = None) -> Dict:
        """Wait until the executor's state says it holds the path stamped ``stamp_ns``.

        space: 'joint' waits for the joint plan of that stamp (a joint-space skill's plan
        comes as a tool path and a joint path with one stamp; the executor runs the joint
        one), None for any.

        Returns the first such state (diagnostic_to_dict): it says what the executor did
        with the path on arrival ('idle': stored; 'executing': run). The server publishes a
        plan after it answers, so a ~/execute sent at once could reach the executor before
        the plan and run the one before it.
        """
        stamp = str(int(stamp_ns))

        def held():
            return next((m for m in self._executor_states if any(
                v.key == 'plan_stamp_ns' and v.value == stamp for v in m.values) and (
                    space is None or any(v.key == 'plan_space' and v.value == space
                                         for v in m.values))), None)
        self.wait(lambda: held() is not None, timeout, f'the executor to hold the plan '
                  f'stamped {stamp} ns ({self._full(names.EXECUTOR_STATE)})')
        with self._cond:
            return cv.diagnostic_to_dict(held())

    def execute(self, timeout: float, plan: Optional[Reproduction] = None) -> ExecutionResult:
        """Run a plan through the executor's ~/execute; return its result.

        plan: a reproduction to run, waited for at the executor first (see
        wait_for_plan_at_executor); None runs whatever path the executor holds. The
        answer comes when the execution has ended (or was refused); the result is the
        report the executor published for it (every ~/execute answer has one, with the
        same message), however many other reports came meanwhile.
        """
        deadline = time.monotonic() + timeout
        if plan is not None:
            self.wait_for_plan_at_executor(plan.stamp_ns, timeout,
                                           'joint' if plan.joints is not None else None)
        with self._cond:
            n_before = len(self._results)
        _, message = self.trigger(names.EXECUTE, max(0.0, deadline - time.monotonic()))

        def reported():
            return next((m for m in self._results[n_before:] if m.message == message), None)
        self.wait(lambda: reported() is not None, max(0.0, deadline - time.monotonic()),
                  f'the {names.EXECUTION_RESULT} of ~/execute ({message})')
        with self._cond:
            return ExecutionResult.from_msg(reported())

    def _pause(self, seconds: float) -> None:
        """Let callbacks run for ``seconds`` (between two attempts of a retried call)."""
        if self._spinner is None:
            self._executor.spin_once(timeout_sec=seconds)
        else:
            with self._cond:
                self._cond.wait(seconds)

    # -- state -----------------------------------------------------------------------------
    def tcp_pose(self) -> Tuple[np.ndarray, np.ndarray]:
        """Return the latest tool0 pose: position (3,) [m], quaternion (4,) x, y, z, w.

        Raises SystemCallError before the first pose (wait_for_joint_states waits for it).
        """
        self._reads_stream()
        msg = self._tcp.newest()
        if msg is None:
            raise SystemCallError(f'no {self._full(names.TCP_POSE)} received yet')
        pos, quat, _, _ = cv.pose_stamped_to_arrays(msg)
        return pos, quat

    def joint_positions(self) -> Tuple[List[str], np.ndarray]:
        """Return the latest joint names and positions [rad] (SystemCallError before one)."""
        self._reads_stream()
        msg = self._joints.newest()
        if msg is None:
            raise SystemCallError(f'no {self._full(names.JOINT_STATES)} received yet')
        return list(msg.name), np.asarray(msg.position, float)

    def start_tcp_log(self) -> None:
        """Start recording /tcp_pose samples (every one that arrives from now on)."""
        with self._cond:
            if self._tcp_log is not None:
                return
            self._tcp_log = []
        self._use_streams(True)

    def stop_tcp_log(self, until: Optional[float] = None, timeout: float = 30.0) -> np.ndarray:
        """Stop recording; return the samples (N, 4): stamp [s], x, y, z [m].

        until [s]: first wait (TimeoutError after timeout [s]) for a sample stamped at or
        after it; the tool pose stream may lag the joint states drive_hand follows.
        """
        if until is not None:
            self.wait(lambda: bool(self._tcp_log) and self._tcp_log[-1][0] >= until,
                      timeout, f'a {self._full(names.TCP_POSE)} sample stamped {until:.3f} s')
        with self._cond:
            log, self._tcp_log = self._tcp_log, None
        if log is not None:
            self._use_streams(False)
        if not log:
            return np.zeros((0, 4))
        return np.array([[t, *p] for t, p in log])

    # -- the scripted hand -----------------------------------------------------------------
    def drive_hand(self, path: np.ndarray, quat: np.ndarray, speed: float,
                   settle: float = 0.6, hz: float = 100.0, sample: float = 0.01,
                   lead: float = HAND_LEAD_S) -> Tuple[float, float]:
        """Move the hand target along ``path`` (N, 3) at ``speed`` [m/s] of sim time.

        The hand moves on the simulation's clock: the path is sampled every ``sample``
        [s] of sim time and each sample is published stamped with the sim time it is
        for, ``lead`` [s] of sim time ahead of the arm's clock (its joint state stamps);
        sim_bridge applies a stamped target at its stamp, so the arm sees the same hand
        motion however slowly or late the machine simulates and delivers (a target
        arriving after its stamp would apply on arrival: ``lead`` covers the delivery).
        Publishes at ``hz`` of wall time (a look at the clock, not a wait for anything);
        the hand then holds the last target while the arm settles (``settle`` [s] of sim
        time), and drive_hand returns once the clock is past that. Returns the sim times
        [s] the hand began the path and the settling ended. Raises TimeoutError when the
        simulation clock stands still for ``_CLOCK_STALL_S`` of wall time.
        """
        seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
        t_path = np.concatenate([[0.0], np.cumsum(seg)]) / speed        # [s] sim time
        n_samples = int(np.ceil(t_path[-1] / sample)) + 1
        times = np.minimum(np.arange(n_samples) * sample, t_path[-1])   # ends on the end
        last = self.sim_clock()
        began = last + lead
        ended = began + t_path[-1] + settle
        moved_at = time.monotonic()
        tick = threading.Event()
        sent = 0
        while True:
            now = self.sim_clock()
            if now != last:
                last, moved_at = now, time.monotonic()
            elif time.monotonic() - moved_at > _CLOCK_STALL_S:
                raise TimeoutError(f'the simulation clock ({self._full(names.JOINT_STATES)} '
                                   f'stamps) stood still for {_CLOCK_STALL_S:g} s while '
                                   'driving the hand')
            while sent < n_samples and began + times[sent] <= now + lead:
                pos = np.array([np.interp(times[sent], t_path, path[:, d]) for d in range(3)])
                self._hand_pub.publish(cv.arrays_to_pose_stamped(
                    pos, quat, stamp=began + times[sent]))
                sent += 1
            if now >= ended:
                return began, ended
            self.alive()
            tick.wait(1.0 / hz)

    def sim_clock(self) -> float:
        """Return the stamp [s] of the newest joint state (SystemCallError before one)."""
        self._reads_stream()
        msg = self._joints.newest()
        if msg is None:
            raise SystemCallError(f'no {self._full(names.JOINT_STATES)} received yet')
        return cv.to_seconds(msg.header.stamp)
